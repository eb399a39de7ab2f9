"""The command line's replays: ``quadawc animate``, ``quadawc view``, and what ``run`` and ``paper`` add.

:mod:`quadawc.cli` registers these commands with :func:`add_view_commands` and calls
:func:`write_run_views` and :func:`write_paper_views`; they live here, beside the code they
drive. Errors are ValueErrors (one line and exit status 2 in the command line).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from quadawc.plots.flight import SCENE_SUFFIX, write_scene

__all__ = ["add_view_commands", "write_run_views", "write_paper_views", "have_viewer", "need_viewer"]


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def have_viewer() -> bool:
    """Whether the ``view`` extra (plotly, imageio-ffmpeg) is installed."""
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("plotly", "imageio_ffmpeg"))


def need_viewer(what: str) -> None:
    if not have_viewer():
        raise ValueError(f"{what} needs plotly and imageio-ffmpeg: pip install 'quadawc[view]'")


def _animate(results, path: Path, speed: float = 1.0, fps: float | None = None, progress: bool = True) -> str:
    from quadawc.plots.replay import animate

    done = animate(results, path, speed=speed, fps=fps, progress=progress)
    return (f"{path} ({done.frames} frames at {done.fps:g} fps, {done.video_duration_s:.2f} s of video for "
            f"{done.flight_duration_s:.2f} s flown, {done.bytes / 1e6:.1f} MB, {done.render_s:.1f} s to render)")


def _view(results, path: Path, title: str = "quadawc flights") -> str:
    from quadawc.plots.viewer import view

    start = time.perf_counter()
    page = view(results, path, title=title)
    return (f"{path} ({page.flights} flight{'s' * (page.flights > 1)}, {page.frames} frames, "
            f"{page.bytes / 1e6:.1f} MB, {time.perf_counter() - start:.1f} s)")


def write_run_views(result, out: Path, animate: bool = False) -> list[str]:
    """``quadawc run``'s scene file (always) and, with ``animate``, its replay ``replay.mp4``."""
    written = [write_scene(result, out / f"timeseries{SCENE_SUFFIX}").name]
    if animate:
        need_viewer("--animate")
        _say("animating " + _animate(result, out / "replay.mp4"))
        written.append("replay.mp4")
    return written


def write_paper_views(results: dict, out: Path, animate: bool = False) -> list[str]:
    """``quadawc paper``'s ``view.html`` of all its cases and, with ``animate``, ``replay.mp4`` of them side by side.

    ``results``: {label: Result}. Without the ``view`` extra the page is skipped with a note
    (the paper's tables and figures do not need it); ``--animate`` then fails.
    """
    written = []
    if animate:
        need_viewer("--animate")
    if have_viewer():
        _say("wrote " + _view(results, out / "view.html", title="quadawc paper: the three cases"))
        written.append("view.html")
    else:
        _say("view.html skipped: pip install 'quadawc[view]' for the flight viewer page")
    if animate:
        _say("wrote " + _animate(results, out / "replay.mp4"))
        written.append("replay.mp4")
    return written


def _cmd_animate(args: argparse.Namespace) -> int:
    need_viewer("quadawc animate")
    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"--out: expected a .mp4 or .gif file name, got {args.out!r}")
    if args.speed <= 0 or not args.speed < float("inf"):
        raise ValueError(f"--speed: expected a positive number, got {args.speed!r}")
    from quadawc.plots.flight import load_flights
    from quadawc.plots.replay import frame_count

    items = load_flights(args.result)
    frame_count(items, out, args.speed, args.fps, names=("--speed", "--fps"), where=args.result)  # before drawing
    print("wrote " + _animate(items, out, speed=args.speed, fps=args.fps, progress=not args.quiet))

    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    need_viewer("quadawc view")
    out = Path(args.out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"--out: expected an .html file name, got {args.out!r}")
    from quadawc.plots.flight import load_flights

    items = [f for result in args.results for f in load_flights(result)]
    print("wrote " + _view(items, out, title=args.title))
    return 0


def add_view_commands(subparsers) -> None:
    """Register ``quadawc animate`` and ``quadawc view`` (docs/viewer.md)."""
    p = subparsers.add_parser("animate", help="an MP4 or GIF replay of a flight or of the paper's cases",
                              description="Replay a flight in 3-D beside its propeller speeds, thrust, torques and "
                                          "deadzone, at real time by default (docs/viewer.md).")
    p.add_argument("result", help="a quadawc run folder, a quadawc paper folder (its cases side by side), or a "
                                  "time-series .parquet/.csv file")
    p.add_argument("--out", required=True, help="output file, .mp4 or .gif")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per second of video (default 1)")
    p.add_argument("--fps", type=float, default=None, help="frames per second (default 30 for MP4, 12 for GIF)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_animate)

    p = subparsers.add_parser("view", help="an interactive HTML page of one or several flights",
                              description="One self-contained HTML page: a 3-D scene, a time slider and play button, "
                                          "linked plots and each run's summary (docs/viewer.md).")
    p.add_argument("results", nargs="+", help="quadawc run or paper folders, or time-series files")
    p.add_argument("--out", required=True, help="output .html file")
    p.add_argument("--title", default="quadawc flights", help="the page's heading")
    p.set_defaults(func=_cmd_view)
