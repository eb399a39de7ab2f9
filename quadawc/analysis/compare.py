"""`quadawc compare`: every saturation-handling strategy on one scenario, and the gust each survives.

:func:`compare_strategies` flies the scenario once per strategy; :func:`gust_sweep` flies it
for gust magnitudes from 0 upwards, per strategy, in one batch, and :func:`largest_gust`
refines, by bisection, the largest magnitude up to which every gust tried was survived
(the vehicle arrived). The gust swept is the scenario's first rectangular gust, or, if it
has none, the paper's (along +j, from 1 s to 3 s).

An entry is a strategy with ``:`` options: the AWC's reading (:data:`READING_VARIANTS`) and
the nominal controller (:data:`CONTROLLER_VARIANTS`): ``:px4-cascade`` flies PX4's cascade,
``:paper-controller`` the paper's controller (without either, the scenario's own), and
``:no-freeze`` switches PX4's integrator anti-windup off. So "paper-static" (the paper's
controller and AWC), "px4" (the paper's controller, PX4's allocator) and "px4:px4-cascade"
(PX4's cascade and allocator) are rows of one table.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from quadawc.sim.pack import log_bytes
from quadawc.sim.runner import simulate_batch
from quadawc.scenario.scenario import AWC_DEADZONES, AWC_LOOPS, ControllerOptions, Scenario
from quadawc.sim.result import Result
from quadawc.strategies import STRATEGIES
from quadawc.validate import LIMITS, number, shown, within
from quadawc.model.wind import RectangularGust

__all__ = ["compare_strategies", "comparison_row", "gust_sweep", "largest_gust", "write_comparison",
           "format_layout_gusts", "READING_VARIANTS", "CONTROLLER_VARIANTS", "CONTROLLER_OPTIONS", "DEFAULT_ENTRIES"]


#: The static AWC's readings compared by default beside the strategies: ``NAME:OPTION:...``
#: with options a deadzone ("box", "propeller"), a loop ("exact", "delayed", "open") or
#: "designed" (K_A, K_a from :func:`quadawc.design.gains.saturation_designed_gains` for that deadzone).
READING_VARIANTS = ("paper-static:box", "paper-static:propeller", "paper-static:box:designed",
                    "paper-static:propeller:designed")
#: The controller's options of an entry: the controller it flies, and PX4's anti-windup off.
CONTROLLER_OPTIONS = {"px4-cascade": {"controller": "px4"}, "paper-controller": {"controller": "paper"},
                      "no-freeze": {"controller_options": ControllerOptions(saturation_freeze=False,
                                                                            velocity_anti_windup=False)}}
#: PX4's cascade beside the paper's controller: with PX4's allocator, with and without its freezing.
CONTROLLER_VARIANTS = ("px4:px4-cascade", "px4:px4-cascade:no-freeze")
DEFAULT_ENTRIES = tuple(STRATEGIES) + READING_VARIANTS + CONTROLLER_VARIANTS


@functools.lru_cache(maxsize=None)
def _designed_gains(vehicle, deadzone: str, base):
    from quadawc.design import saturation_designed_gains

    return saturation_designed_gains(vehicle, deadzone, base=base)[0]


def _with_strategy(scenario: Scenario, entry: str) -> Scenario:
    """``scenario`` flown by ``entry``: a strategy name, optionally with ``:`` options (see READING_VARIANTS)."""
    name, *options = entry.split(":")
    if name not in STRATEGIES:
        raise ValueError(f"strategy: expected one of {', '.join(STRATEGIES)} (with :box, :propeller, :exact, "
                         f":delayed, :open or :designed for the AWC's reading, :px4-cascade, :paper-controller or "
                         f":no-freeze for the controller), got {shown(entry)}")
    changes = {"saturation": True, "strategy": name}
    designed = False
    for option in options:
        if option in AWC_DEADZONES:
            changes["awc_deadzone"] = option
        elif option in AWC_LOOPS:
            changes["awc_loop"] = option
        elif option == "designed":
            designed = True
        elif option in CONTROLLER_OPTIONS:
            changes.update(CONTROLLER_OPTIONS[option])
        else:
            raise ValueError(f"strategy {shown(entry)}: unknown option {shown(option)}; expected one of "
                             f"{', '.join((*AWC_DEADZONES, *AWC_LOOPS, 'designed', *CONTROLLER_OPTIONS))}")
    flown = dataclasses.replace(scenario, **changes)
    if designed:
        flown = dataclasses.replace(flown, gains=_designed_gains(flown.vehicle, flown.awc_deadzone, flown.gains))
    return flown


def compare_strategies(scenario: Scenario, strategies: Sequence[str] | None = None) -> dict[str, Result]:
    """Fly ``scenario`` with each entry (:data:`DEFAULT_ENTRIES` by default: every strategy and the AWC's readings).

    Every entry is checked before the first flight."""
    names = list(strategies or DEFAULT_ENTRIES)
    flown = [_with_strategy(scenario, n) for n in names]  # a bad entry fails before any flight
    results = simulate_batch(flown, log="full")
    return dict(zip(names, results))


def comparison_row(result: Result) -> dict:
    """The comparison table's numbers for one flight (SI units; angles in degrees)."""
    m = result.metrics
    return {
        "termination": result.termination.label,
        "path_length_m": result.path_length_m,
        "time_to_destination_s": result.duration_s if result.reached else None,
        "max_tilt_deg": math.degrees(m["max_tilt_rad"]),
        "time_saturated_s": m["time_saturated_s"],
        "min_clearance_m": m["min_clearance_m"] if math.isfinite(m["min_clearance_m"]) else None,
        "duration_s": result.duration_s,
        "final_distance_m": m["final_distance_m"] if math.isfinite(m["final_distance_m"]) else None,
    }


def _gust_template(scenario: Scenario) -> tuple[int | None, RectangularGust]:
    for i, model in enumerate(scenario.wind):
        if isinstance(model, RectangularGust):
            return i, model
    return None, RectangularGust(0.0, (0.0, 1.0, 0.0), 1.0, 3.0)


def with_gust(scenario: Scenario, magnitude_n: float) -> Scenario:
    """``scenario`` with its swept gust set to ``magnitude_n`` (N)."""
    index, gust = _gust_template(scenario)
    gust = dataclasses.replace(gust, magnitude_n=float(magnitude_n))
    wind = list(scenario.wind)
    if index is None:
        wind.append(gust)
    else:
        wind[index] = gust
    return dataclasses.replace(scenario, wind=tuple(wind))


def gust_sweep(scenario: Scenario, strategies: Sequence[str], magnitudes: Sequence[float]) -> list[dict]:
    """One row per strategy and gust magnitude: did the vehicle arrive, and how."""
    runs = [(s, float(g)) for s in strategies for g in magnitudes]
    results = simulate_batch([with_gust(_with_strategy(scenario, s), g) for s, g in runs], log="summary")
    return [{"strategy": s, "gust_n": g, "reached": r.reached, "termination": r.termination.label,
             "path_length_m": r.path_length_m, "duration_s": r.duration_s} for (s, g), r in zip(runs, results)]


def largest_gust(scenario: Scenario, strategies: Sequence[str], sweep: list[dict], *, tolerance_n: float = 0.02,
                 ) -> dict[str, float | None]:
    """Largest gust (N) up to which every swept magnitude arrived, refined by bisection.

    None where even the smallest magnitude fails; the largest swept value where none fails.
    The bisection's flights are appended to ``sweep`` (with ``"refined": True``).
    """
    bounds = {}
    for s in strategies:
        rows = sorted((r for r in sweep if r["strategy"] == s), key=lambda r: r["gust_n"])
        ok = None
        fail = None
        for r in rows:
            if r["reached"]:
                ok = r["gust_n"]
            else:
                fail = r["gust_n"]
                break
        bounds[s] = (ok, fail)
    # Bisection, all strategies in one batch per round.
    while True:
        pending = {s: (lo, hi) for s, (lo, hi) in bounds.items() if lo is not None and hi is not None
                   and hi - lo > tolerance_n}
        if not pending:
            break
        mids = {s: 0.5 * (lo + hi) for s, (lo, hi) in pending.items()}
        results = simulate_batch([with_gust(_with_strategy(scenario, s), g) for s, g in mids.items()], log="summary")
        for (s, g), r in zip(mids.items(), results):
            lo, hi = bounds[s]
            bounds[s] = (g, hi) if r.reached else (lo, g)
            sweep.append({"strategy": s, "gust_n": g, "reached": r.reached, "termination": r.termination.label,
                          "path_length_m": r.path_length_m, "duration_s": r.duration_s, "refined": True})
    return {s: lo for s, (lo, hi) in bounds.items()}


def write_comparison(scenario: Scenario, out: Path, *, strategies: Sequence[str] | None = None,
                     gust_max_n: float = 20.0, gust_step_n: float = 1.0,
                     progress: Callable[[str], None] | None = None) -> dict:
    """Run the comparison and the gust sweep; write compare.json/.md, gust_sweep.json and the figures."""
    from quadawc.plots.figures import plot_largest_gust, plot_strategy_trajectories, plot_gust_sweep

    # Everything is checked before the first flight: the sweep's size, the entries, the time series.
    number("gust_max_n", gust_max_n, minimum=0.0)
    number("gust_step_n", gust_step_n, minimum=0.0, strict=True)
    within("gust_max_n / gust_step_n", gust_max_n / gust_step_n + 1, LIMITS.gust_points, "gust magnitudes",
           "take a larger step or a smaller maximum")
    names = list(strategies or DEFAULT_ENTRIES)
    flown = [_with_strategy(scenario, n) for n in names]
    within(f"{scenario.name}: log", sum(log_bytes(s, "full") for s in flown), LIMITS.log_bytes_per_batch,
           f"bytes of time series for {len(flown)} flights", "shorten the flights")
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda message: None)
    say(f"flying {len(names)} strategies on {scenario.name}...")
    results = compare_strategies(scenario, names)
    table = {"scenario": scenario.name, "strategies": {n: comparison_row(r) for n, r in results.items()}}
    for n, r in results.items():
        table["strategies"][n].update({"awc_deadzone": r.scenario.awc_deadzone, "awc_loop": r.scenario.awc_loop,
                                       "k_A": r.scenario.gains.k_A, "k_a": list(r.scenario.gains.k_a),
                                       "controller": r.scenario.controller,
                                       "controller_options": dataclasses.asdict(r.scenario.controller_options)})
    magnitudes = np.round(np.arange(0.0, gust_max_n + 1e-9, gust_step_n), 6)
    say(f"gust sweep: {len(names)} strategies x {len(magnitudes)} magnitudes (0 to {gust_max_n:g} N)...")
    sweep = gust_sweep(scenario, names, magnitudes)
    largest = largest_gust(scenario, names, sweep)
    for n in names:
        rows = [r for r in sweep if r["strategy"] == n and not r.get("refined")]
        arrived = [r["gust_n"] for r in sweep if r["strategy"] == n and r["reached"]]
        table["strategies"][n]["largest_gust_survived_n"] = largest[n]
        table["strategies"][n]["largest_gust_arrived_n"] = max(arrived) if arrived else None
        table["strategies"][n]["gust_arrival_fraction"] = sum(r["reached"] for r in rows) / len(rows)
    (out / "compare.json").write_text(json.dumps(table, indent=2) + "\n")
    (out / "gust_sweep.json").write_text(json.dumps(sweep, indent=2) + "\n")
    (out / "compare.md").write_text(format_comparison(table) + "\n")
    plot_strategy_trajectories(results, out / "trajectories.png", f"Strategies on {scenario.name}")
    plot_gust_sweep(sweep, names, out / "gust_sweep.png")
    plot_largest_gust(largest, out / "largest_gust.png",
                      f"Largest gust survived (swept 0-{gust_max_n:g} N, bisection to 0.02 N)")
    return table


def format_comparison(table: dict) -> str:
    """The comparison as a Markdown table."""

    def number(value, digits=3):
        return "-" if value is None else f"{value:.{digits}f}"

    lines = [
        f"# Strategies on {table['scenario']}",
        "",
        "Largest gust survived: the largest magnitude up to which every gust of the sweep arrived "
        "(refined by bisection to 0.02 N); largest gust arrived: the largest magnitude flown that arrived; "
        "gusts arrived: the fraction of the swept grid that arrived.",
        "",
        "| strategy | ended | path (m) | time to destination (s) | max tilt (deg) | time saturated (s) "
        "| min clearance (m) | largest gust survived (N) | largest gust arrived (N) | gusts arrived |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in table["strategies"].items():
        lines.append(
            f"| {name} | {row['termination']} | {number(row['path_length_m'])} | {number(row['time_to_destination_s'], 2)} "
            f"| {number(row['max_tilt_deg'], 1)} | {number(row['time_saturated_s'], 2)} | {number(row['min_clearance_m'])} "
            f"| {number(row.get('largest_gust_survived_n'), 2)} | {number(row.get('largest_gust_arrived_n'), 2)} "
            f"| {number(row.get('gust_arrival_fraction'), 2)} |"
        )
    return "\n".join(lines)


def format_layout_gusts(tables: dict[str, dict]) -> str:
    """The largest gust survived by every entry on every layout, as Markdown (layouts as columns)."""
    layouts = list(tables)
    names = list(dict.fromkeys(n for t in tables.values() for n in t["strategies"]))
    lines = ["| strategy | " + " | ".join(layouts) + " |", "|---|" + "---|" * len(layouts)]
    for n in names:
        cells = []
        for layout in layouts:
            value = tables[layout]["strategies"].get(n, {}).get("largest_gust_survived_n")
            cells.append("-" if value is None else f"{value:.2f}")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
