"""`quadawc paper`: the paper's three cases, Table 1 and Figures 6-14, reproduced.

Each case flies until it arrives, or for at most ``max_duration_s`` (60 s by default), so
that a slow case still reaches the destination; the table says whether it arrived within
the paper's 15 s. Path lengths are measured until the run ends.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Callable

from .plots import plot_distance, plot_euler_angles, plot_propeller_speeds, plot_trajectories, plot_velocities
from .scenario import Gains
from .scenarios import PAPER_LAYOUTS, PAPER_PATH_LENGTHS_M, paper
from .runner import simulate
from .simulator import Result

__all__ = ["run_cases", "table1", "format_table1", "write_paper_outputs", "layout_sensitivity", "format_layouts"]

PAPER_HORIZON_S = 15.0
CASE_NAMES = {1: "no saturation", 2: "saturation, no AWC", 3: "saturation with AWC"}


def run_cases(*, layout: str = "default", max_duration_s: float = 60.0, gains: Gains | None = None,
              progress: Callable[[str], None] | None = None) -> dict[int, Result]:
    """Fly the paper's three cases; returns {case: Result}."""
    results = {}
    for case in (1, 2, 3):
        scenario = paper(case, layout=layout, duration_s=max_duration_s)
        if gains is not None:
            scenario = dataclasses.replace(scenario, gains=gains)
        start = time.perf_counter()
        results[case] = simulate(scenario)
        if progress is not None:
            r = results[case]
            progress(f"case {case} ({CASE_NAMES[case]}): {r.termination.label} after {r.duration_s:.2f} s, "
                     f"path {r.path_length_m:.3f} m [{time.perf_counter() - start:.2f} s wall]")
    return results


def table1(results: dict[int, Result]) -> dict:
    """Table 1 as the JSON-ready dict written to ``table1.json``."""
    cases = {}
    for case, r in results.items():
        cases[str(case)] = {
            "path_length_m": r.path_length_m,
            "paper_path_length_m": PAPER_PATH_LENGTHS_M[case],
            "max_propeller_speed_rad_s": r.max_commanded_propeller_speed_rad_s,
            "max_delivered_propeller_speed_rad_s": r.max_delivered_propeller_speed_rad_s,
            "final_distance_m": r.final_distance_m,
            "termination": r.termination.label,
            "duration_s": r.duration_s,
            "arrived_within_15_s": bool(r.reached and r.duration_s <= PAPER_HORIZON_S),
            "max_awc_residual": r.max_awc_residual,
        }
    lengths = {c: r.path_length_m for c, r in results.items()}
    all_reached = all(r.reached for r in results.values())
    ordering = all_reached and lengths[1] < lengths[3] < lengths[2]
    return {
        "cases": cases,
        "ordering_case1_lt_case3_lt_case2": bool(ordering),
        "all_reached": bool(all_reached),
        "ratio_case2_to_case3": lengths[2] / lengths[3] if lengths[3] > 0 else None,
        "paper_ratio_case2_to_case3": PAPER_PATH_LENGTHS_M[2] / PAPER_PATH_LENGTHS_M[3],
    }


def format_table1(table: dict) -> str:
    """Table 1 beside the paper's values, as Markdown."""
    lines = [
        "| case | path length (m) | paper (m) | max commanded speed (rad/s) | max delivered (rad/s) "
        "| final distance (m) | ended | at (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, row in table["cases"].items():
        lines.append(
            f"| {case} ({CASE_NAMES[int(case)]}) | {row['path_length_m']:.4f} | {row['paper_path_length_m']:.4f} "
            f"| {row['max_propeller_speed_rad_s']:.1f} | {row['max_delivered_propeller_speed_rad_s']:.1f} "
            f"| {row['final_distance_m']:.3f} | {row['termination']} | {row['duration_s']:.2f} |"
        )
    ratio = table["ratio_case2_to_case3"]
    lines.append("")
    lines.append(
        f"Ordering Case 1 < Case 3 < Case 2 (all arriving): {'holds' if table['ordering_case1_lt_case3_lt_case2'] else 'does NOT hold'}; "
        f"Case 2 / Case 3 = {ratio:.2f} (paper {table['paper_ratio_case2_to_case3']:.2f})."
    )
    for case, row in table["cases"].items():
        if row["termination"] == "reached" and not row["arrived_within_15_s"]:
            lines.append(f"Case {case} needed {row['duration_s']:.2f} s to arrive, more than the paper's 15 s: "
                         "it was flown until it arrived.")
        elif row["termination"] != "reached":
            lines.append(f"Case {case} did not arrive: it ended as {row['termination']} at {row['duration_s']:.2f} s.")
    return "\n".join(lines)


def write_paper_outputs(results: dict[int, Result], out: Path, *, time_series_format: str = "parquet",
                        suffix: str = "", workers: int | None = None) -> dict:
    """Write table1.json/.md, Figures 6-14 and each case's time series into ``out``.

    The figures and files are independent: with ``workers`` > 1 (default: 2 where the
    machine has two cores or more; on Linux, which forks safely), a forked process draws
    Figures 10-14 while this one draws Figures 6-9 and writes the time series.
    """
    out.mkdir(parents=True, exist_ok=True)
    table = table1(results)
    (out / f"table1{suffix}.json").write_text(json.dumps(table, indent=2) + "\n")
    (out / f"table1{suffix}.md").write_text("# Table 1: distance travelled\n\n" + format_table1(table) + "\n")
    ordered = [results[c] for c in (1, 2, 3)]
    labels = [f"Case {c}" for c in (1, 2, 3)]
    here = [(plot_trajectories, (ordered, labels, out / f"fig06_trajectories{suffix}.png", "Figure 6: trajectories"))]
    for case, number in ((1, 7), (2, 8), (3, 9)):
        here.append((plot_propeller_speeds, (results[case], out / f"fig{number:02d}_propeller_speeds_case{case}{suffix}.png",
                                             f"Figure {number}: propeller speeds, Case {case} ({CASE_NAMES[case]})")))
    for case, result in results.items():
        here.append((result.save, (out / f"case{case}{suffix}.{time_series_format}",)))
    there = [(plot_distance, (ordered, labels, out / f"fig10_distance{suffix}.png", "Figure 10: distance to the destination"))]
    for case, (fv, fe) in ((1, (11, 12)), (3, (13, 14))):
        there.append((plot_velocities, (results[case], out / f"fig{fv}_velocities_case{case}{suffix}.png",
                                        f"Figure {fv}: translational velocities, Case {case}")))
        there.append((plot_euler_angles, (results[case], out / f"fig{fe}_euler_angles_case{case}{suffix}.png",
                                          f"Figure {fe}: Euler angles, Case {case}")))
    _run_jobs(here, there, workers)
    return table


def _run_all(jobs) -> None:
    for function, args in jobs:
        function(*args)


def _run_jobs(here: list, there: list, workers: int | None) -> None:
    """Run ``there`` in a forked process while this one runs ``here`` (or both here)."""
    import multiprocessing
    import os
    import sys

    if workers is None:
        workers = 2 if (os.cpu_count() or 1) > 1 else 1
    # Forking is safe on Linux; elsewhere (macOS system libraries) it is not assured.
    if workers < 2 or not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods():
        _run_all(here + there)
        return
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork")) as pool:
        future = pool.submit(_run_all, there)
        _run_all(here)
        future.result()  # re-raises an error of the other process here


def layout_sensitivity(layouts=None, *, max_duration_s: float = 60.0, progress=None) -> list[dict]:
    """Table 1 over several obstacle layouts: one row per layout and case."""
    rows = []
    for layout in layouts or list(PAPER_LAYOUTS):
        results = run_cases(layout=layout, max_duration_s=max_duration_s)
        table = table1(results)
        for case, row in table["cases"].items():
            rows.append({"layout": layout, "case": int(case), **row,
                         "ordering_holds": table["ordering_case1_lt_case3_lt_case2"]})
        if progress is not None:
            progress(f"layout {layout}: " + ", ".join(
                f"case {c} {r['path_length_m']:.2f} m {r['termination']}" for c, r in table["cases"].items()))
    return rows


def format_layouts(rows: list[dict]) -> str:
    """The layout sensitivity as Markdown."""
    lines = ["| layout | case 1 (m) | case 2 (m) | case 3 (m) | ordering holds |", "|---|---|---|---|---|"]
    for layout in dict.fromkeys(r["layout"] for r in rows):
        cells = {r["case"]: r for r in rows if r["layout"] == layout}

        def cell(c: int) -> str:
            r = cells[c]
            return f"{r['path_length_m']:.3f}" + ("" if r["termination"] == "reached" else f" ({r['termination']})")

        lines.append(f"| {layout} | {cell(1)} | {cell(2)} | {cell(3)} | "
                     f"{'yes' if cells[1]['ordering_holds'] else 'no'} |")
    return "\n".join(lines)
