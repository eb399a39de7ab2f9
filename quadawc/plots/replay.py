"""Animated replays of flights as MP4 or GIF: ``quadawc animate`` and :func:`animate`.

A frame shows, on the left, the 3-D scene: the obstacles, each flight's trail, the vehicle
drawn as its frame (its rotors, 4 to 8, on arms: the quad-X's two crossing arms, or one arm
from the centre to each rotor of another layout; a rotor's colour is how close its propeller
is to w_max, a red ring marks one the saturation holds at w_max), the points a scan from the
current pose hits, and the wind force as an arrow while it blows; on the right, one column
of linked time-series panels per flight (propeller speeds with the w_max line, thrust and
torques commanded (dashed) against delivered (solid), the deadzone of eq. (2)) with a
cursor at the current time; the simulated time and each flight's termination are written
on it. Several flights share the scene (overlaid) and get their panels side by side.

Frames are drawn by Matplotlib without pyplot (Agg, no display), blitted (what does not
move is drawn once), and written through :mod:`matplotlib.animation`'s writers, encoded by
the ffmpeg that the
``imageio-ffmpeg`` package ships (MP4, H.264) or by Pillow (GIF): nothing to install
outside the package registry. Frame k shows the simulated time k T / (n - 1), with
n = round(T fps / speed) frames for the longest flight's duration T: at ``speed`` 1 the
video lasts the flight.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from quadawc.plots.figures import PROPELLER_COLORS, STYLE, cube_limits, draw_obstacles, literal
from quadawc.plots.flight import Flight, decimate, flights as as_flights, frame_times
from quadawc.validate import LIMITS, within

__all__ = ["animate", "Animation", "VIDEO_SUFFIXES"]

VIDEO_SUFFIXES = (".mp4", ".gif")
#: Default frames per second: MP4, GIF (a GIF's size grows with every frame).
DEFAULT_FPS = {".mp4": 30, ".gif": 12}
#: How many times its real size the vehicle's frame is drawn (a 0.12 m arm is a dot in a 5 m scene).
VEHICLE_SCALE = 3.0
#: Colours of propellers 1 to 8 (a quad's four first; those of :mod:`quadawc.plots.figures`).
_CLOSENESS = matplotlib.colormaps["plasma"]
_MOST_PANEL_SAMPLES = 1500
#: The most memory the frames of a GIF may take (bytes): Pillow holds every frame, as RGB, until
#: it writes the file (a 960 x 720 frame, one flight at dpi 100, is 2.1 MB: about 770 frames).
#: An MP4 streams its frames to ffmpeg: :attr:`~quadawc.validate.Limits.video_frames` bounds them.
GIF_MEMORY_BYTES = 1.5 * 1024**3


@dataclass(frozen=True)
class Animation:
    """What :func:`animate` wrote: the file, its frames, rate and length, and how long it took."""

    path: Path
    frames: int
    fps: float
    flight_duration_s: float
    speed: float
    render_s: float

    @property
    def video_duration_s(self) -> float:
        return self.frames / self.fps

    @property
    def bytes(self) -> int:
        return self.path.stat().st_size


def _check(path: Path, speed: float, fps: float | None, dpi: int = 100, names=("speed", "fps")) -> float:
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"{path}: expected a .mp4 or .gif file name")
    if isinstance(speed, bool) or not (isinstance(speed, (int, float)) and 0 < speed < float("inf")):
        raise ValueError(f"{names[0]}: expected a positive number, got {speed!r}")
    fps = DEFAULT_FPS[path.suffix.lower()] if fps is None else fps
    if isinstance(fps, bool) or not (isinstance(fps, (int, float)) and 1 <= fps <= 120):
        raise ValueError(f"{names[1]}: expected a number from 1 to 120, got {fps!r}")
    if isinstance(dpi, bool) or not (isinstance(dpi, int) and 10 <= dpi <= 300):
        raise ValueError(f"dpi: expected an integer from 10 to 300, got {dpi!r}")
    return float(fps)


def _frame_pixels(n_flights: int, dpi: int) -> tuple[int, int]:
    """Width and height (pixels) of a frame of ``n_flights`` side by side (even: H.264 in yuv420p needs them)."""
    return 2 * round((6.4 + 3.2 * n_flights) * dpi / 2), 2 * round(7.2 * dpi / 2)


def frame_count(items: list[Flight], path: str | Path, speed: float = 1.0, fps: float | None = None, dpi: int = 100,
                names: tuple[str, str] = ("speed", "fps"), where: str = "") -> int:
    """How many frames :func:`animate` writes, round(T fps / speed), checked before any is drawn.

    Raises a one-line ValueError, naming ``names`` (the options) and ``where`` (the input), when
    the count exceeds :attr:`~quadawc.validate.Limits.video_frames` (an MP4's render time) or,
    for a GIF, when its frames would take more than :data:`GIF_MEMORY_BYTES` of memory.
    """
    path = Path(path)
    fps = _check(path, speed, fps, dpi, names)
    end = max(f.duration_s for f in items)
    count = end * fps / speed  # a float: inf for a subnormal speed, never an int of 1e300 digits
    prefix = f"{where}: " if where else ""
    flown = f"frames for the {end:.3g} s flown at {names[0]} {speed:g} and {names[1]} {fps:g}"
    fix = f"raise {names[0]} or lower {names[1]}"
    within(f"{prefix}{names[0]}, {names[1]}", count, LIMITS.video_frames, flown, fix)
    if path.suffix.lower() == ".gif":
        width, height = _frame_pixels(len(items), dpi)
        within(f"{prefix}{names[0]}, {names[1]}", count, GIF_MEMORY_BYTES // (3 * width * height),
               flown + f" (a GIF holds every {width} x {height} frame in memory, "
                       f"{GIF_MEMORY_BYTES / 1024**3:g} GB at most)", fix + ", or write an .mp4")
    return max(int(round(count)), 2)


def animate(results, path: str | Path, *, speed: float = 1.0, fps: float | None = None, dpi: int = 100,
            labels=None, progress: bool = True, sensed_points: bool = True) -> Animation:
    """Write an animated replay of one or several flights to ``path`` (.mp4 or .gif).

    Parameters
    ----------
    results : Result, Flight, str or Path, or a list or dict of them
        The flights: :class:`~quadawc.sim.result.Result` objects (a dict's keys are their
        labels), or a ``quadawc run`` or ``quadawc paper`` folder, or a time-series file.
    path : str or Path
        Output file, ``.mp4`` (H.264 by imageio-ffmpeg's ffmpeg) or ``.gif`` (Pillow).
    speed : float
        Simulated seconds per second of video (1: real time; 0.25: four times slower).
    fps : float, optional
        Frames per second (default 30 for MP4, 12 for GIF).
    dpi : int
        Pixels per inch of the 12.8 in wide (one flight) frame.
    labels : list of str, optional
        Names of the flights (default: from the results' scenarios or scene files).
    progress : bool
        Show a progress bar on standard error.
    sensed_points : bool
        Draw the points of a scan from each frame's pose.

    Returns
    -------
    Animation
    """
    path = Path(path)
    fps = _check(path, speed, fps, dpi)
    items = as_flights(results, labels)
    start = time.perf_counter()
    end = max(f.duration_s for f in items)
    count = frame_count(items, path, speed, fps, dpi)
    times = frame_times(items, count)
    with matplotlib.rc_context({**STYLE, "animation.ffmpeg_path": _ffmpeg()}):
        replay = _Replay(items, times, dpi, sensed_points, speed)
        _save(replay, path, fps, dpi, count, progress)
    return Animation(path, count, fps, end, float(speed), time.perf_counter() - start)


def _ffmpeg() -> str:
    try:
        import imageio_ffmpeg
    except ImportError:  # pragma: no cover - the 'view' extra installs it
        raise ValueError("animations need imageio-ffmpeg: pip install 'quadawc[view]'") from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def _save(replay: "_Replay", path: Path, fps: float, dpi: int, count: int, progress: bool) -> None:
    from matplotlib.animation import FFMpegWriter, PillowWriter
    from tqdm import tqdm

    class CanvasFFMpegWriter(FFMpegWriter):
        """Pipes the canvas as :meth:`_Replay.update` left it (no second, full redraw by savefig)."""

        def grab_frame(self, **savefig_kwargs):
            self._proc.stdin.write(self.fig.canvas.buffer_rgba())

    class CanvasPillowWriter(PillowWriter):
        """Keeps the canvas as :meth:`_Replay.update` left it, as one GIF frame."""

        def grab_frame(self, **savefig_kwargs):
            from PIL import Image

            self._frames.append(Image.frombuffer("RGBA", self.frame_size, bytes(self.fig.canvas.buffer_rgba()),
                                                 "raw", "RGBA", 0, 1).convert("RGB"))

    if path.suffix.lower() == ".mp4":
        writer = CanvasFFMpegWriter(fps=fps, codec="libx264", bitrate=-1,
                                    extra_args=["-pix_fmt", "yuv420p", "-preset", "veryfast", "-crf", "26"])
    else:
        writer = CanvasPillowWriter(fps=fps)
    # The writer's documented frame loop (MovieWriter.saving, grab_frame), not Animation.save:
    # that one redraws the whole figure after every frame, which would undo the blitting.
    with writer.saving(replay.figure, str(path), dpi):
        for index in tqdm(range(count), unit="frame", desc=path.name, disable=not progress, file=sys.stderr,
                          leave=False):
            replay.update(index)
            writer.grab_frame()


class _Replay:
    """The figure of a replay and the artists each frame moves."""

    def __init__(self, items: list[Flight], times: np.ndarray, dpi: int, sensed: bool, speed: float = 1.0) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        self.flights, self.times, self.sensed, self.speed = items, times, sensed, speed
        n = len(items)
        width, height = (v / dpi for v in _frame_pixels(n, dpi))
        self.figure = figure = Figure(figsize=(width, height), dpi=dpi)
        FigureCanvasAgg(figure)
        grid = figure.add_gridspec(4, 1 + n, width_ratios=[max(2.0, 0.8 * n)] + [1.0] * n, left=0.01, right=0.985, top=0.93,
                                   bottom=0.07, wspace=0.32, hspace=0.38)
        self.ax3d = figure.add_subplot(grid[:, 0], projection="3d")
        self.cursors = []
        for column, flight in enumerate(items):
            axes = [figure.add_subplot(grid[row, 1 + column]) for row in range(4)]
            for ax in axes[1:]:
                ax.sharex(axes[0])
            self._panels(axes, flight)
            self.cursors += [ax.axvline(0.0, color="k", lw=0.9, alpha=0.8) for ax in axes]
        self.clock = figure.text(0.01, 0.965, "", fontsize=12, weight="bold", va="center")
        self._scene()
        # Blitting: the panels, the obstacles and the 3-D axes (the view does not turn) are drawn
        # once into a background; each frame restores it and draws only what moves, on top:
        # 30 times faster than drawing the whole figure again.
        for artist in self._moving():
            artist.set_animated(True)
        self.background = None

    def _moving(self) -> list:
        moving = [self.clock, self.status, *self.cursors]
        for art in self.artists:
            moving += [art["trail"], *art["arms"], art["rotors"], art["rings"], art["seen"]]
            if art["wind"] is not None:
                moving.append(art["wind"])
        return moving

    # ------------------------------------------------------------- static parts
    def _panels(self, axes, flight: Flight) -> None:
        rows = decimate(len(flight.data), _MOST_PANEL_SAMPLES)
        t = flight.time[rows]
        w_max = flight.max_speed_rad_s
        speeds, commanded = flight.speeds[rows], flight.commanded_speeds[rows]
        ax = axes[0]
        for start, end in flight.gust_intervals:
            for a in axes:
                a.axvspan(start, min(end, flight.duration_s), color="0.85", alpha=0.6, lw=0, zorder=0)
        for i in range(flight.rotors):
            if flight.scene.get("saturation", True):
                ax.plot(t, commanded[:, i], color=PROPELLER_COLORS[i], lw=0.6, ls="--", alpha=0.6)
            ax.plot(t, speeds[:, i], color=PROPELLER_COLORS[i], lw=1.0, label=f"$\\omega_{i + 1}$")
        ax.axhline(w_max, color="k", ls="--", lw=0.9)
        finite = commanded[np.isfinite(commanded)]
        ax.set_ylim(0, min(max(float(np.max(finite, initial=w_max)), w_max), 2 * w_max) * 1.08)
        ax.set_ylabel("speed (rad/s)", fontsize=8)
        ax.set_title(f"{literal(flight.label)}: {flight.termination} at {flight.duration_s:.2f} s", fontsize=9,
                     color=flight.color)
        ax.legend(ncol=4, fontsize=6, loc="lower right", handlelength=1.0, columnspacing=0.6)
        ax.text(0.01, 0.97, f"$\\bar\\omega$ = {w_max:g}", transform=ax.transAxes, fontsize=7, va="top")
        ax = axes[1]
        ax.plot(t, flight.column("thrust_cmd")[rows], color="C0", lw=0.8, ls="--", label="commanded")
        ax.plot(t, flight.column("thrust_delivered")[rows], color="C0", lw=1.1, label="delivered")
        ax.set_ylabel("thrust (N)", fontsize=8)
        ax.legend(fontsize=6, loc="upper right")
        ax = axes[2]
        for i, color in zip((1, 2, 3), ("C1", "C2", "C4")):
            ax.plot(t, flight.column(f"tau{i}_cmd")[rows], color=color, lw=0.7, ls="--")
            ax.plot(t, flight.column(f"tau{i}_delivered")[rows], color=color, lw=1.0, label=f"$\\tau_{i}$")
        ax.set_ylabel("torque (N m)", fontsize=8)
        ax.legend(ncol=3, fontsize=6, loc="upper right")
        _robust_ylim(ax, [flight.column(f"tau{i}_{k}")[rows] for i in (1, 2, 3) for k in ("cmd", "delivered")])
        ax = axes[3]
        for name, color, label in (("dz_thrust", "C0", "T"), ("dz_tau1", "C1", "$\\tau_1$"),
                                   ("dz_tau2", "C2", "$\\tau_2$"), ("dz_tau3", "C4", "$\\tau_3$")):
            ax.plot(t, flight.column(name)[rows], color=color, lw=0.9, label=label)
        ax.set_ylabel("deadzone (N, N m)", fontsize=8)
        ax.set_xlabel("time (s)", fontsize=8)
        ax.legend(ncol=4, fontsize=6, loc="upper right")
        _robust_ylim(ax, [flight.column(n)[rows] for n in ("dz_thrust", "dz_tau1", "dz_tau2", "dz_tau3")])
        end = max(f.duration_s for f in self.flights)
        for a in axes:
            a.set_xlim(0, end if end > 0 else 1.0)  # a flight of one sample: a 1 s axis, not a singular one
            a.tick_params(labelsize=7)

    def _scene(self) -> None:
        ax = self.ax3d
        first = self.flights[0]
        start, goal = first.scene.get("start_m"), first.scene.get("destination_m")
        points = [f.positions for f in self.flights]
        if start is not None:
            ax.scatter(start[0], start[1], -start[2], color="k", s=30, marker="o")
            points.append(np.array([start], dtype=float))
        if goal is not None:
            ax.scatter(goal[0], goal[1], -goal[2], color="gold", edgecolor="k", s=110, marker="*")
            points.append(np.array([goal], dtype=float))
        note = draw_obstacles(ax, first.obstacles, np.concatenate(points))
        if note:
            ax.text2D(0.02, 0.02, note, transform=ax.transAxes, fontsize=7, color="0.3")
        span = cube_limits(ax, np.concatenate(points))

        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=28, azim=-115)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("altitude -z (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        self.span = span
        self.artists = []
        for flight in self.flights:
            p = flight.positions
            ax.plot(p[:, 0], p[:, 1], -p[:, 2], color=flight.color, lw=0.6, alpha=0.25)  # the whole path, faint
            trail, = ax.plot([], [], [], color=flight.color, lw=2.0, label=literal(flight.label))
            n_arms = len(flight.arms(*flight.frame(0)))  # 2 for the quad-X, N for another layout
            arms = [ax.plot([], [], [], color="0.15", lw=2.2)[0] for _ in range(n_arms)]
            zeros = np.zeros(flight.rotors)
            rotors = ax.scatter(zeros, zeros, zeros, s=60, c=zeros, cmap=_CLOSENESS,
                                vmin=0.0, vmax=1.0, edgecolors="none", depthshade=False, zorder=5)
            rings = ax.scatter([], [], [], s=170, facecolors="none", edgecolors="red", linewidths=1.6,
                               depthshade=False)
            seen = ax.scatter([], [], [], s=4, color=flight.color, alpha=0.6, depthshade=False)
            self.artists.append({"trail": trail, "arms": arms, "rotors": rotors, "rings": rings, "seen": seen,
                                 "wind": None})
        ax.legend(loc="upper right", fontsize=8)
        self.status = ax.text2D(0.02, 0.93, "", transform=ax.transAxes, fontsize=8, va="top", family="monospace")
        colorbar = self.figure.colorbar(matplotlib.cm.ScalarMappable(cmap=_CLOSENESS), ax=ax, shrink=0.35,
                                        pad=0.02, location="bottom", aspect=30)
        colorbar.set_label("rotor: propeller speed / $\\bar\\omega$ (red ring: saturated)", fontsize=7)
        colorbar.ax.tick_params(labelsize=6)

    # ------------------------------------------------------------- per frame
    def update(self, index: int):
        now = float(self.times[index])
        lines = []
        for flight, art in zip(self.flights, self.artists):
            row = int(flight.rows_at([now])[0])
            p = flight.positions[: row + 1]
            art["trail"].set_data_3d(p[:, 0], p[:, 1], -p[:, 2])
            centre, rotors = flight.frame(row, VEHICLE_SCALE)
            for arm, (a, b) in zip(art["arms"], flight.arms(centre, rotors)):
                arm.set_data_3d([a[0], b[0]], [a[1], b[1]], [-a[2], -b[2]])
            closeness = np.clip(flight.speeds[row] / flight.max_speed_rad_s, 0.0, 1.0)
            art["rotors"]._offsets3d = (rotors[:, 0], rotors[:, 1], -rotors[:, 2])
            art["rotors"].set_array(closeness)
            held = flight.saturated(np.array([row]))[0]
            art["rings"]._offsets3d = (rotors[held, 0], rotors[held, 1], -rotors[held, 2])
            if self.sensed:
                seen = flight.sensed_points(row)
                art["seen"]._offsets3d = (seen[:, 0], seen[:, 1], -seen[:, 2])
            self._wind(flight, art, row, centre)
            over = now >= flight.duration_s
            seen_count = int(np.nan_to_num(flight.column("sensed_points")[row]))
            state = f"{flight.termination} at {flight.duration_s:.2f} s" if over else \
                f"at w_max: {int(held.sum())}/{flight.rotors}, sees {seen_count} pts"
            lines.append(f"{literal(flight.label[:22]):<22} {state}")
        self.status.set_text("\n".join(lines))
        self.clock.set_text(f"t = {now:6.2f} s   (simulated; video at {self.speed:g}x real time)")
        for cursor in self.cursors:
            cursor.set_xdata([now, now])
        canvas = self.figure.canvas
        if self.background is None:
            canvas.draw()
            self.background = canvas.copy_from_bbox(self.figure.bbox)
        canvas.restore_region(self.background)
        for artist in self._moving():
            if hasattr(artist, "do_3d_projection"):
                artist.do_3d_projection()  # with the axes' projection of the background's draw
            self.figure.draw_artist(artist)
        return ()

    def _wind(self, flight: Flight, art: dict, row: int, centre: np.ndarray) -> None:
        if art["wind"] is not None:
            art["wind"].remove()
            art["wind"] = None
        force = np.array([flight.column(n)[row] for n in ("wind_x", "wind_y", "wind_z")])
        magnitude = float(np.linalg.norm(force)) if np.all(np.isfinite(force)) else 0.0
        if magnitude > 1e-9:
            arrow = force / magnitude * 0.35 * self.span  # a fixed length: the direction is what it shows
            art["wind"] = self.ax3d.quiver(centre[0] - arrow[0], centre[1] - arrow[1], -(centre[2] - arrow[2]),
                                           arrow[0], arrow[1], -arrow[2], color="teal", lw=2.0,
                                           arrow_length_ratio=0.3, animated=True)


def _robust_ylim(ax, series) -> None:
    """Limits that hold the series' 0.5 to 99.5 percentiles: one spike must not flatten the rest."""
    values = np.concatenate([s[np.isfinite(s)] for s in series])
    if values.size == 0:
        return
    lo, hi = np.percentile(values, [0.5, 99.5])
    pad = max(hi - lo, 1e-3) * 0.1
    ax.set_ylim(lo - pad, hi + pad)
