"""`quadawc paper`: the paper's three cases, Table 1 and Figures 6-14, reproduced.

Case 3 is flown under both readings of the AWC's deadzone (:mod:`quadawc.control.awc`): the box of
fixed channel limits the paper's theory draws (the default reading, Table 1's row "3"), and
the coupled propeller deadzone of Remark 4.2, always shown beside it. Each case flies until
it arrives, or for at most ``max_duration_s`` (60 s by default), so that a slow case still
reaches the destination; the table says whether it arrived within
the paper's 15 s. Path lengths are measured until the run ends.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Callable, Sequence

from quadawc.plots.flight import SCENE_SUFFIX, write_scene
from quadawc.plots.figures import (plot_distance, plot_euler_angles, plot_propeller_speeds, plot_trajectories,
                                   plot_velocities)
from quadawc.scenario.scenario import PAPER_CASES, Gains
from quadawc.scenario.paper import PAPER_LAYOUTS, PAPER_PATH_LENGTHS_M, paper
from quadawc.sim.runner import simulate
from quadawc.sim.result import Result

__all__ = ["CASES", "LABELS", "DEFAULT_READING", "case_scenario", "run_cases", "table1", "format_table1",
           "write_paper_outputs", "layout_sensitivity", "format_layouts"]

PAPER_HORIZON_S = 15.0
#: The flights of ``quadawc paper``: Cases 1 and 2, and Case 3 under each reading of the AWC's deadzone.
CASES = ("1", "2", "3-box", "3-propeller")
#: The reading Table 1's plain "3" row (and ``cases["3"]`` of table1.json) reports.
DEFAULT_READING = "box"
CASE_NAMES = {case: PAPER_CASES[int(case[0])].name for case in CASES}
READINGS = {"3-box": "box", "3-propeller": "propeller"}
#: Each flight's name in legends, panels and progress lines.
LABELS = {"1": "Case 1", "2": "Case 2", "3-box": "Case 3, box", "3-propeller": "Case 3, propeller"}


def case_scenario(case: str, *, layout: str = "default", max_duration_s: float = 60.0, gains: Gains | None = None):
    """The scenario of one of :data:`CASES` (the paper's, flown up to ``max_duration_s``)."""
    if case not in CASES:
        raise ValueError(f"case: expected one of {', '.join(CASES)}, got {case!r}")
    scenario = paper(int(case[0]), layout=layout, duration_s=max_duration_s)
    if case in READINGS:
        scenario = dataclasses.replace(scenario, awc_deadzone=READINGS[case],
                                       name=f"{scenario.name}-{READINGS[case]}")
    if gains is not None:
        scenario = dataclasses.replace(scenario, gains=gains)
    return scenario


def run_cases(*, layout: str = "default", max_duration_s: float = 60.0, gains: Gains | dict | None = None,
              progress: Callable[[str], None] | None = None) -> dict[str, Result]:
    """Fly :data:`CASES`; returns {case: Result}.

    ``gains``: one :class:`Gains` for every case, or a dict of them by case (cases not in it
    keep the paper's gains).
    """
    results = {}
    for case in CASES:
        case_gains = gains.get(case) if isinstance(gains, dict) else gains
        scenario = case_scenario(case, layout=layout, max_duration_s=max_duration_s, gains=case_gains)
        start = time.perf_counter()
        results[case] = simulate(scenario)
        if progress is not None:
            r = results[case]
            progress(f"{LABELS[case]} ({CASE_NAMES[case]}): {r.termination.label} after {r.duration_s:.2f} s, "
                     f"path {r.path_length_m:.3f} m [{time.perf_counter() - start:.2f} s wall]")
    return results


def _row(r: Result, case: str) -> dict:
    paper_case = int(case[0])
    row = {
        "path_length_m": r.path_length_m,
        "paper_path_length_m": PAPER_PATH_LENGTHS_M[paper_case],
        "max_commanded_propeller_speed_rad_s": r.max_commanded_propeller_speed_rad_s,
        "max_delivered_propeller_speed_rad_s": r.max_delivered_propeller_speed_rad_s,
        "final_distance_m": r.final_distance_m,
        "termination": r.termination.label,
        "duration_s": r.duration_s,
        "arrived_within_15_s": bool(r.reached and r.duration_s <= PAPER_HORIZON_S),
        "max_awc_residual": r.max_awc_residual,
        "time_saturated_s": r.metrics["time_saturated_s"],
    }
    if case in READINGS:
        gains = r.scenario.gains
        row.update({"reading": READINGS[case], "awc_deadzone": r.scenario.awc_deadzone,
                    "awc_loop": r.scenario.awc_loop, "k_A": gains.k_A, "k_a": list(gains.k_a)})
    return row


def _verdict(results: dict[str, Result], case3: str) -> dict:
    """The ordering Case 1 < Case 3 < Case 2 (all arriving) and Case 2 / Case 3 for one reading."""
    trio = [results["1"], results["2"], results[case3]]
    reached = all(r.reached for r in trio)
    one, two, three = (r.path_length_m for r in trio)
    return {
        "reading": READINGS[case3],
        "ordering_case1_lt_case3_lt_case2": bool(reached and one < three < two),
        "all_reached": bool(reached),
        "ratio_case2_to_case3": two / three if reached and three > 0 else None,  # None: a flight did not arrive
    }


def table1(results: dict[str, Result]) -> dict:
    """Table 1 as the JSON-ready dict written to ``table1.json``.

    ``cases`` has "1", "2", "3" (the default reading, :data:`DEFAULT_READING`), "3-box" and
    "3-propeller"; ``readings`` the ordering verdict and Case 2 / Case 3 of each reading; the
    top-level verdict keys are those of the default reading.
    """
    cases = {case: _row(r, case) for case, r in results.items()}
    default = f"3-{DEFAULT_READING}"
    cases = {"1": cases["1"], "2": cases["2"], "3": dict(cases[default]), **{c: cases[c] for c in READINGS}}
    readings = {READINGS[c]: _verdict(results, c) for c in READINGS}
    chosen = readings[DEFAULT_READING]
    return {
        "cases": cases,
        "default_reading": DEFAULT_READING,
        "readings": readings,
        "ordering_case1_lt_case3_lt_case2": chosen["ordering_case1_lt_case3_lt_case2"],
        "all_reached": chosen["all_reached"],
        "ratio_case2_to_case3": chosen["ratio_case2_to_case3"],
        "paper_ratio_case2_to_case3": PAPER_PATH_LENGTHS_M[2] / PAPER_PATH_LENGTHS_M[3],
    }


def format_table1(table: dict) -> str:
    """Table 1 beside the paper's values, as Markdown: rows 1, 2, 3 (box), 3 (propeller)."""
    lines = [
        "| case | path length (m) | paper (m) | max commanded speed (rad/s) | max delivered (rad/s) "
        "| final distance (m) | ended | at (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = [(c, table["cases"][c]) for c in CASES]
    for case, row in rows:
        label = case if case not in READINGS else f"3, {READINGS[case]}"
        lines.append(
            f"| {label} ({CASE_NAMES[case]}) | {row['path_length_m']:.4f} | {row['paper_path_length_m']:.4f} "
            f"| {row['max_commanded_propeller_speed_rad_s']:.1f} | {row['max_delivered_propeller_speed_rad_s']:.1f} "
            f"| {row['final_distance_m']:.3f} | {row['termination']} | {row['duration_s']:.2f} |"
        )
    lines.append("")
    paper_ratio = table["paper_ratio_case2_to_case3"]
    for reading, verdict in table["readings"].items():
        ratio = verdict["ratio_case2_to_case3"]
        default = " (the default reading)" if reading == table["default_reading"] else ""
        ratio_text = f"{ratio:.2f}" if ratio is not None else "n/a (a flight did not arrive)"
        lines.append(
            f"Case 3, {reading} deadzone{default}: ordering Case 1 < Case 3 < Case 2 (all arriving) "
            f"{'holds' if verdict['ordering_case1_lt_case3_lt_case2'] else 'does NOT hold'}; "
            f"Case 2 / Case 3 = {ratio_text} (paper {paper_ratio:.2f})."
        )
    for case, row in rows:
        if row["termination"] == "reached" and not row["arrived_within_15_s"]:
            lines.append(f"{LABELS[case]} needed {row['duration_s']:.2f} s to arrive, more than the paper's 15 s: "
                         "it was flown until it arrived.")
        elif row["termination"] != "reached":
            lines.append(f"{LABELS[case]} did not arrive: it ended as {row['termination']} at "
                         f"{row['duration_s']:.2f} s.")
    return "\n".join(lines)


def write_paper_outputs(results: dict[str, Result], out: Path, *, time_series_format: str = "parquet",
                        suffix: str = "", workers: int | None = None, beside: Sequence = ()) -> dict:
    """Write table1.json/.md, Figures 6-14 and each flight's time series and scene into ``out``.

    Figures 6 and 10 draw all four flights; Figures 9, 13 and 14 draw Case 3 under both
    readings (one panel each). The figures and files are independent: with ``workers`` > 1
    (default: 2 where the machine has two cores or more; on Linux, which forks safely), a
    forked process draws Figures 10-14 while this one draws Figures 6-9 and writes the
    time series. ``beside``, jobs ``(function, args)`` (``quadawc paper``'s view page), runs
    meanwhile in a third process, or after the figures without forking.
    """
    out.mkdir(parents=True, exist_ok=True)
    table = table1(results)
    (out / f"table1{suffix}.json").write_text(json.dumps(table, indent=2) + "\n")
    (out / f"table1{suffix}.md").write_text("# Table 1: distance travelled\n\n" + format_table1(table) + "\n")
    ordered = [results[c] for c in CASES]
    labels = [LABELS[c] for c in CASES]
    threes = [results[c] for c in READINGS]
    three_labels = [LABELS[c] for c in READINGS]
    here = [(plot_trajectories, (ordered, labels, out / f"fig06_trajectories{suffix}.png", "Figure 6: trajectories"))]
    for case, number in (("1", 7), ("2", 8)):
        here.append((plot_propeller_speeds, (results[case], out / f"fig{number:02d}_propeller_speeds_case{case}{suffix}.png",
                                             f"Figure {number}: propeller speeds, Case {case} ({CASE_NAMES[case]})")))
    here.append((plot_propeller_speeds, (threes, out / f"fig09_propeller_speeds_case3{suffix}.png",
                                         "Figure 9: propeller speeds, Case 3 (saturation with AWC), both readings "
                                         "(dashed: commanded)", three_labels)))
    for case, result in results.items():
        here.append((result.save, (out / f"case{case}{suffix}.{time_series_format}",)))
        # Its scene beside it (obstacles, w_max, summary): what quadawc animate and view read back.
        here.append((write_scene, (result, out / f"case{case}{suffix}{SCENE_SUFFIX}", LABELS[case])))
    there = [(plot_distance, (ordered, labels, out / f"fig10_distance{suffix}.png", "Figure 10: distance to the destination"))]
    there.append((plot_velocities, (results["1"], out / f"fig11_velocities_case1{suffix}.png",
                                    "Figure 11: translational velocities, Case 1")))
    there.append((plot_euler_angles, (results["1"], out / f"fig12_euler_angles_case1{suffix}.png",
                                      "Figure 12: Euler angles, Case 1")))
    there.append((plot_velocities, (threes, out / f"fig13_velocities_case3{suffix}.png",
                                    "Figure 13: translational velocities, Case 3, both readings", three_labels)))
    there.append((plot_euler_angles, (threes, out / f"fig14_euler_angles_case3{suffix}.png",
                                      "Figure 14: Euler angles, Case 3, both readings", three_labels)))
    _run_jobs(here, [there, list(beside)], workers)
    return table


def _run_all(jobs) -> None:
    for function, args in jobs:
        function(*args)


def _run_jobs(here: list, others: list[list], workers: int | None) -> None:
    """Run each list of ``others`` in a forked process of its own while this one runs ``here`` (or all here)."""
    import multiprocessing
    import os
    import sys

    others = [jobs for jobs in others if jobs]
    if workers is None:
        workers = 2 if (os.cpu_count() or 1) > 1 else 1
    # Forking is safe on Linux; elsewhere (macOS system libraries) it is not assured.
    if workers < 2 or not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods():
        _run_all(here + [job for jobs in others for job in jobs])
        return
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=len(others), mp_context=multiprocessing.get_context("fork")) as pool:
        futures = [pool.submit(_run_all, jobs) for jobs in others]
        _run_all(here)
        for future in futures:
            future.result()  # re-raises an error of another process here


def layout_sensitivity(layouts=None, *, max_duration_s: float = 60.0, gains: Gains | dict | None = None,
                       progress=None) -> list[dict]:
    """Table 1 over several obstacle layouts: one row per layout and flight of :data:`CASES`.

    Each row of a Case 3 reading carries that reading's ordering verdict; rows of Cases 1
    and 2 carry the default reading's.
    """
    rows = []
    for layout in layouts or list(PAPER_LAYOUTS):
        results = run_cases(layout=layout, max_duration_s=max_duration_s, gains=gains)
        table = table1(results)
        for case in CASES:
            row = table["cases"][case]
            reading = READINGS.get(case, DEFAULT_READING)
            rows.append({"layout": layout, "case": case, **row,
                         "ordering_holds": table["readings"][reading]["ordering_case1_lt_case3_lt_case2"]})
        if progress is not None:
            progress(f"layout {layout}: " + ", ".join(
                f"{LABELS[c]} {table['cases'][c]['path_length_m']:.2f} m {table['cases'][c]['termination']}"
                for c in CASES))
    return rows


def format_layouts(rows: list[dict]) -> str:
    """The layout sensitivity as Markdown, with the ordering verdict of each reading."""
    lines = ["| layout | case 1 (m) | case 2 (m) | case 3 box (m) | case 3 propeller (m) | 1 < 3 < 2, box "
             "| 1 < 3 < 2, propeller |", "|---|---|---|---|---|---|---|"]
    for layout in dict.fromkeys(r["layout"] for r in rows):
        cells = {r["case"]: r for r in rows if r["layout"] == layout}

        def cell(c: str) -> str:
            r = cells[c]
            return f"{r['path_length_m']:.3f}" + ("" if r["termination"] == "reached" else f" ({r['termination']})")

        verdicts = " | ".join("yes" if cells[c]["ordering_holds"] else "no" for c in READINGS)
        lines.append(f"| {layout} | {cell('1')} | {cell('2')} | {cell('3-box')} | {cell('3-propeller')} | {verdicts} |")
    return "\n".join(lines)
