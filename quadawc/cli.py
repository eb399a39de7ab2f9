"""The command line: ``quadawc paper``, ``run``, ``design``, ``compare``, ``sweep``, ``report``, ``animate``, ``view``,
``vehicles``.

Every error a user can cause (a missing or invalid file, a bad value, an infeasible
design) ends the program with one line on standard error and exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from quadawc import __version__
from quadawc.validate import path as file_name

__all__ = ["main"]


def _progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _output_folder(path: str) -> Path:
    """``path`` as an output folder, created now: a name that is empty or a file fails before any work."""
    if not path:
        raise ValueError("--out: expected a folder name, got an empty string")
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _check_time_series(scenarios, where: str) -> None:
    """Refuse flights whose full time series would exceed the budget, before anything flies or is printed.

    The same bound as :func:`quadawc.simulate` applies when it starts a flight; here it names
    the file or option that sets the size.
    """
    from quadawc.sim.pack import log_bytes
    from quadawc.validate import LIMITS, within

    for scenario in scenarios:
        within(f"{where}: log", log_bytes(scenario), LIMITS.log_bytes_per_flight, "bytes of time series",
               "raise simulation.log_every or shorten the flight")


def _cmd_paper(args: argparse.Namespace) -> int:
    from quadawc.analysis.reproduce import format_layouts, format_table1, layout_sensitivity, run_cases, write_paper_outputs

    out = _output_folder(args.out)
    if args.design or args.solver is not None:
        from quadawc.design import check_solver

        check_solver(args.solver or "CLARABEL")  # before any flight
    if not (args.max_duration > 0 and args.max_duration < float("inf")):
        raise ValueError(f"--max-duration: must be a positive number of seconds, got {args.max_duration!r}")
    from quadawc.analysis.reproduce import CASES, case_scenario

    try:  # each case's flight (its steps, its time series) is checked before the first one flies
        _check_time_series([case_scenario(case, max_duration_s=args.max_duration) for case in CASES], "paper")
    except ValueError as error:
        raise ValueError(f"--max-duration {args.max_duration:g}: {error}") from None
    start = time.perf_counter()
    _progress(f"flying the paper's three cases, Case 3 under both readings of the AWC's deadzone "
              f"(up to {args.max_duration:g} s each)...")
    from quadawc.analysis.reproduce import LABELS
    from quadawc.plots.commands import need_viewer, write_paper_views

    if args.animate:
        need_viewer("--animate")  # before any flight
    results = run_cases(max_duration_s=args.max_duration, progress=_progress)
    # view.html (and replay.mp4) drawn beside the figures, in a process of its own.
    views = (write_paper_views, ({LABELS[c]: r for c, r in results.items()}, out, args.animate))
    table = write_paper_outputs(results, out, time_series_format=args.format, beside=[views])
    print("Table 1 (paper gains):")
    print(format_table1(table))
    designed_gains = None
    if args.design:
        designed_gains, description = _designed(args)
        _progress(f"designed gains: {description}")
        designed = run_cases(max_duration_s=args.max_duration, gains=designed_gains, progress=_progress)
        designed_table = write_paper_outputs(designed, out, time_series_format=args.format, suffix="_designed")
        print("\nTable 1 (designed gains: " + description + "):")
        print(format_table1(designed_table))
    if args.layouts:
        _progress("layout sensitivity...")
        for suffix, gains in (("", None), ("_designed", designed_gains)):
            if suffix and gains is None:
                continue
            rows = layout_sensitivity(max_duration_s=args.max_duration, gains=gains, progress=_progress)
            (out / f"layouts{suffix}.json").write_text(json.dumps(rows, indent=2) + "\n")
            text = format_layouts(rows)
            kind = "paper gains" if not suffix else "designed gains"
            (out / f"layouts{suffix}.md").write_text(f"# Table 1 over obstacle layouts ({kind})\n\n" + text + "\n")
            print(f"\nPath length over obstacle layouts ({kind}):")
            print(text)
    print(f"\nwrote {out}/ (table1.json, table1.md, Figures 6-14, time series) in {time.perf_counter() - start:.1f} s")
    return 0


def _designed(args: argparse.Namespace):
    """The gains of ``--design``: by case (saturation design, one per reading) or one set (the LMI objectives)."""
    solver = args.solver or "CLARABEL"
    if args.objective == "saturation":
        from quadawc.design import saturation_designed_gains

        gains, parts = {}, []
        for case, reading in (("3-box", "box"), ("3-propeller", "propeller")):
            gains[case], description, _ = saturation_designed_gains(deadzone=reading, solver=solver)
            parts.append(description)
        return gains, "; ".join(parts)
    from quadawc.design import designed_gains

    return designed_gains(objective=args.objective, solver=solver)


def _cmd_run(args: argparse.Namespace) -> int:
    from quadawc.scenario.config import load_scenario
    from quadawc.plots.figures import plot_distance, plot_euler_angles, plot_propeller_speeds, plot_trajectories, plot_velocities
    from quadawc.sim.runner import simulate

    scenario = load_scenario(args.scenario)
    _check_time_series([scenario], f"{args.scenario}: simulation")
    from quadawc.campaign.store import check_not_in_results

    check_not_in_results(args.out, "--out")  # runs/ and timeseries/ of sweep results hold their Parquet files only
    out = _output_folder(args.out)
    _progress(f"flying {scenario.name} (up to {scenario.simulation.duration_s:g} s)...")
    result = simulate(scenario)
    summary = {"scenario": scenario.name, "case": scenario.case, "strategy": scenario.strategy if scenario.saturation
               else None, "awc_deadzone": scenario.awc_deadzone, "awc_loop": scenario.awc_loop, **result.summary()}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    result.save(out / f"timeseries.{args.format}")
    from quadawc.plots.commands import write_run_views

    write_run_views(result, out, animate=args.animate)  # timeseries.scene.json, replay.mp4
    label = [scenario.name]
    plot_trajectories([result], label, out / "trajectory.png", f"Trajectory: {scenario.name}")
    plot_propeller_speeds(result, out / "propeller_speeds.png")
    plot_distance([result], label, out / "distance.png")
    plot_velocities(result, out / "velocities.png")
    plot_euler_angles(result, out / "euler_angles.png")
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/ (summary.json, timeseries.{args.format}, figures)")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from quadawc.analysis.compare import format_comparison, format_layout_gusts, write_comparison
    from quadawc.scenario.config import load_scenario
    from quadawc.scenario.paper import PAPER_LAYOUTS, paper

    if args.gust_step <= 0 or args.gust_max < 0:
        raise ValueError("--gust-step must be positive and --gust-max non-negative")
    if args.scenario and args.layout:
        raise ValueError("--layout applies to the paper's scenario; give --scenario or --layout, not both")
    layouts = [None]
    if args.layout:
        layouts = list(PAPER_LAYOUTS) if args.layout == "all" else [args.layout]
        for layout in layouts:
            if layout not in PAPER_LAYOUTS:
                raise ValueError(f"--layout: expected all or one of {', '.join(PAPER_LAYOUTS)}, got {layout!r}")
    if args.strategies is not None and not args.strategies.strip(", "):
        raise ValueError("--strategies: expected comma-separated names, got an empty list")
    strategies = [name.strip() for name in args.strategies.split(",") if name.strip()] if args.strategies else None
    out = _output_folder(args.out)
    tables = {}
    for layout in layouts:
        if args.scenario:
            scenario = load_scenario(args.scenario)
        else:
            scenario = paper(3, layout=layout or "default", duration_s=60.0)
        if args.duration is not None:
            try:
                simulation = dataclasses.replace(scenario.simulation, duration_s=args.duration)
            except ValueError as error:
                raise ValueError(f"--duration {args.duration:g}: {error}") from None
            scenario = dataclasses.replace(scenario, simulation=simulation)
        where = out if len(layouts) == 1 else out / layout
        tables[layout or "default"] = table = write_comparison(
            scenario, where, strategies=strategies, gust_max_n=args.gust_max, gust_step_n=args.gust_step,
            progress=_progress)
        print(format_comparison(table))
    if len(layouts) > 1:
        text = format_layout_gusts(tables)
        (out / "largest_gust_by_layout.md").write_text("# Largest gust survived, by layout\n\n" + text + "\n")
        (out / "largest_gust_by_layout.json").write_text(json.dumps(
            {layout: {n: row["largest_gust_survived_n"] for n, row in t["strategies"].items()}
             for layout, t in tables.items()}, indent=2) + "\n")
        print("\nLargest gust survived (N), by layout:")
        print(text)
    print(f"\nwrote {out}/ (compare.json, compare.md, gust_sweep.json, trajectories.png, gust_sweep.png, "
          "largest_gust.png" + (", per layout, and largest_gust_by_layout.md" if len(layouts) > 1 else "") + ")")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from quadawc.design import main_design
    from quadawc.model.vehicle import Vehicle

    vehicle = Vehicle()
    if args.vehicle is not None:
        from quadawc.scenario.config import load_vehicle

        vehicle = load_vehicle(args.vehicle)
    if args.awc_gains:
        from quadawc.design import check_solver, format_awc_design, saturation_designed_gains

        check_solver(args.solver or "CLARABEL")  # before any progress line
        readings = ("box", "propeller") if args.deadzone == "both" else (args.deadzone,)
        report = {}
        for reading in readings:
            _progress(f"analysing the {reading} reading's saturation map...")
            gains, description, (chosen, attitude, velocity, loop) = saturation_designed_gains(
                vehicle, reading, solver=args.solver or "CLARABEL")
            report[reading] = {"k_A": chosen.k_A, "k_a": chosen.k_a, "torque_survival": chosen.torque_survival,
                               "worst_thrust_given_away_mg": chosen.worst_thrust_given_away,
                               "thrust_margin_mg": chosen.thrust_margin,
                               "paper_torque_survival": chosen.paper_torque_survival,
                               "clip_torque_survival": chosen.clip_torque_survival, "commands": chosen.commands,
                               "lmi20_max_eigenvalue": attitude.max_eigenvalue,
                               "lmi36_max_eigenvalue": velocity.max_eigenvalue,
                               "loop_min_minor": loop.min_minor}
            if not args.json:
                print(format_awc_design(chosen))
                print(f"  certificates: LMI (20) eigenvalues {np.round(attitude.eigenvalues, 6).tolist()}, "
                      f"LMI (36) {np.round(velocity.eigenvalues, 6).tolist()} (<= 0: non-strict); "
                      f"loop well-posed, min det(I + G Delta) = {loop.min_minor:.4g}")
        if args.json:
            print(json.dumps(report, indent=2))
        return 0
    return main_design(vehicle, args.solver, args.json)


def _cmd_vehicles(args: argparse.Namespace) -> int:
    from quadawc.model.presets import format_presets, preset_rows

    print(json.dumps(preset_rows(), indent=2) if args.json else format_presets())
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from quadawc.campaign.execute import SweepInterrupted, run_sweep
    from quadawc.campaign.store import arrival_table

    file_name("--out", args.out)  # "" would be the current folder
    executor = "dask" if args.dask is not None else "local"
    try:
        summary = run_sweep(args.spec, args.out, executor=executor, dask_address=args.dask,
                            batch_size=args.batch_size, workers=args.workers, progress=not args.quiet,
                            dask_timeout_s=args.dask_timeout)
    except SweepInterrupted as stopped:
        print(f"quadawc sweep: {stopped.summary.message()}", file=sys.stderr, flush=True)
        return 130
    print(summary.message())
    print(arrival_table(Path(args.out)))
    print(f"read with pandas.read_parquet('{Path(args.out) / 'runs'}'); summarise with quadawc report {args.out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from quadawc.analysis.report import report

    file_name("results", args.results)  # "" would be the current folder
    if args.out is not None:
        file_name("--out", args.out)
    written = report(args.results, args.out, heatmap=tuple(args.heatmap) if args.heatmap else None)
    print(written["summary_markdown"])
    print(f"wrote {written['out']}/ ({', '.join(Path(p).name for p in written['files'])})")
    if args.html:
        from quadawc.analysis.report_html import write_report_html

        print(f"wrote {write_report_html(written['out'])}")
    return 0


def _add_campaign_commands(subparsers) -> None:
    """``quadawc sweep`` and ``quadawc report`` (docs/sweep.md)."""
    from quadawc.campaign.execute import DEFAULT_BATCH_SIZE

    p = subparsers.add_parser("sweep", help="run a Monte Carlo campaign from a sweep TOML file (docs/sweep.md)",
                              description="Fly every run of a sweep specification into a results folder; running "
                                          "the same command again resumes and skips the runs already done.")
    p.add_argument("spec", help="sweep TOML file (see examples/sweep-gusts.toml)")
    p.add_argument("--out", required=True, help="results folder (campaign.json, spec.toml, runs/*.parquet)")
    p.add_argument("--dask", metavar="ADDRESS|local", default=None,
                   help="run on a Dask scheduler at ADDRESS, or on a LocalCluster started here with 'local'")
    p.add_argument("--dask-timeout", type=float, default=5.0, metavar="S",
                   help="seconds a scheduler given by --dask has to answer (default 5)")
    p.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, metavar="N",
                   help=f"runs per batch, task and Parquet part (default {DEFAULT_BATCH_SIZE})")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="threads here, or LocalCluster worker processes (default: all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = subparsers.add_parser("report", help="summary tables and figures of a sweep's results",
                              description="Arrival rate against gust magnitude per strategy, path-length "
                                          "distributions, a heat map over two axes, summary.md and summary.json.")
    p.add_argument("results", help="results folder written by quadawc sweep")
    p.add_argument("--out", default=None, help="output folder (default: RESULTS/report)")
    p.add_argument("--heatmap", nargs=2, metavar=("AXIS_X", "AXIS_Y"), default=None,
                   help="columns for the heat map (default: the spec's first two axes)")
    p.add_argument("--html", action="store_true", help="also write report.html: the tables (sortable) and figures")
    p.set_defaults(func=_cmd_report)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2, like every other error here."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="quadawc",
        description="Guidance and control of quadrotors with saturating propellers and static anti-windup.",
    )
    parser.add_argument("--version", action="version", version=f"quadawc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("paper", help="reproduce the paper's three cases, Table 1 and Figures 6-14")
    p.add_argument("--out", default="paper-out", help="output folder (default: paper-out)")
    p.add_argument("--max-duration", type=float, default=60.0, metavar="S",
                   help="longest flight per case in seconds; cases stop on arrival (default 60)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="time-series file format")
    p.add_argument("--layouts", action="store_true", help="also run Table 1 over other plausible obstacle layouts")
    p.add_argument("--design", action="store_true",
                   help="also fly designed gains and show their Table 1 (and layouts with --layouts)")
    p.add_argument("--objective", choices=("saturation", "paper", "max_margin"), default="saturation",
                   help="design for --design: saturation (default: AWC gains from the coupled saturation, one set "
                        "per reading; see quadawc design --awc-gains), or an LMI objective of quadawc design")
    p.add_argument("--solver", default=None, help="conic solver for --design (default CLARABEL)")
    p.add_argument("--animate", action="store_true", help="also write replay.mp4 of the cases side by side")
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("run", help="fly one scenario from a TOML file")
    p.add_argument("scenario", help="scenario TOML file (see examples/paper.toml)")
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="time-series file format")
    p.add_argument("--animate", action="store_true", help="also write replay.mp4")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("compare", help="every saturation-handling strategy on a scenario, and a gust sweep")
    p.add_argument("--scenario", help="scenario TOML file (default: the paper's, flown up to 60 s)")
    p.add_argument("--out", default="compare-out", help="output folder (default: compare-out)")
    p.add_argument("--strategies", help="comma-separated names, each a strategy with optional :box, :propeller, "
                   ":exact, :delayed, :open, :designed for the AWC (default: every strategy and the AWC's readings)")
    p.add_argument("--layout", help="the paper's scenario on this obstacle layout, or 'all' for every layout")
    p.add_argument("--duration", type=float, help="longest flight in seconds (default: the scenario's)")
    p.add_argument("--gust-max", type=float, default=20.0, metavar="N", help="largest gust of the sweep (N)")
    p.add_argument("--gust-step", type=float, default=1.0, metavar="N", help="step of the sweep (N)")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("vehicles", help="the vehicle presets: mass, thrust-to-weight, hover speed, margins, sources")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=_cmd_vehicles)

    _add_campaign_commands(sub)  # quadawc sweep, quadawc report
    from quadawc.plots.commands import add_view_commands

    add_view_commands(sub)  # quadawc animate, quadawc view

    p = sub.add_parser("design", help="design controller and AWC gains by the LMIs of Theorems 3.1 and 3.2")
    p.add_argument("--vehicle", help="TOML file with a [vehicle] table (default: the paper's vehicle)")
    p.add_argument("--solver", default=None, help="conic solver: CLARABEL (default), SCS, or another installed one")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--awc-gains", action="store_true",
                   help="choose K_A, K_a from the coupled saturation (docs/design.md) and certify them by the LMIs")
    p.add_argument("--deadzone", choices=("box", "propeller", "both"), default="both",
                   help="the AWC deadzone reading --awc-gains designs for (default: both)")
    p.set_defaults(func=_cmd_design)
    return parser


def _one_line(message) -> str:
    """``message`` on one line: a message of several lines (a parser's, a library's) joined by "; "."""
    return "; ".join(line.strip() for line in str(message).splitlines() if line.strip())


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    import warnings

    parser = build_parser()
    args = parser.parse_args(argv)
    # A warning is one line on standard error, like an error, never a source line of quadawc's.
    show = warnings.showwarning
    warnings.showwarning = lambda message, category, *rest, **kw: print(
        f"quadawc {args.command}: warning: {_one_line(message)}", file=sys.stderr, flush=True)
    try:
        return args.func(args)
    except ValueError as error:  # ConfigError, DesignError and validation errors are ValueErrors
        print(f"quadawc {args.command}: error: {_one_line(error)}", file=sys.stderr)
        return 2
    except OSError as error:
        print(f"quadawc {args.command}: error: {_one_line(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"quadawc {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
