"""quadawc against RotorPy 3.0.0, side by side in the same process.

Run: ``pip install ".[bench]"`` then ``python benchmarks/bench_rotorpy.py`` (about five minutes).

* One vehicle: RotorPy's ``Environment`` with its SE3 controller flying a 10 s circle at its
  default 100 Hz, against quadawc's paper scenario (Case 2, which flies 11 s before it
  arrives) at 1 kHz control with sensing and guidance. Reported in wall seconds per
  simulated second, and their ratio.
* Batches: RotorPy's batched multirotor (torch, rk4, CPU) against ``quadawc.simulate_batch``,
  in vehicle-steps per second, each the best of three runs. quadawc is run both on the
  paper scenario (range sensor, guidance, gust) and obstacle-free (the same closed loop;
  the sensor sees nothing), the closest match to RotorPy's batch, which has no sensor or
  guidance. RotorPy's batch flies its circle for 10 s, as its single vehicle does (and
  quadawc's flights last up to 15 s), and for 1 s, the length this benchmark flew
  before; the ratio is given against both. (In four runs the two lengths gave rates
  within 7 % of each other; one separate run gave 6.0e4 vehicle-steps/s at 1 s and
  4.7e4 at 10 s, N = 1000.)
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import table  # noqa: E402
from rotorpy_peer import rotorpy_version, time_rotorpy_batch, time_rotorpy_single  # noqa: E402

import numpy as np  # noqa: E402

import quadawc  # noqa: E402
from quadawc.scenario.paper import paper  # noqa: E402


BATCH_SIZES = (1, 100, 1000)
ROTORPY_BATCH_SECONDS = (10.0, 1.0)


def quadawc_single(repeats: int = 5) -> dict:
    scenario = paper(2, duration_s=15.0)
    quadawc.simulate(scenario)  # compile or load from the cache
    best = min(_timed(lambda: quadawc.simulate(scenario)) for _ in range(repeats))
    result = quadawc.simulate(scenario)
    return {"wall_s": best, "sim_s": result.duration_s, "wall_per_sim_s": best / result.duration_s}


def _timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def batch_scenarios(n: int, obstacles: bool, mix=("clip", "paper-static")) -> list:
    rng = np.random.default_rng(0)
    base = paper(2, duration_s=15.0)
    if not obstacles:
        base = dataclasses.replace(base, obstacles=())
    out = []
    for i in range(n):
        angle = rng.uniform(0, 2 * np.pi)
        gust = quadawc.RectangularGust(float(rng.uniform(0, 3.0)), (float(np.cos(angle)), float(np.sin(angle)), 0.0))
        out.append(dataclasses.replace(base, wind=(gust,), strategy=mix[i % len(mix)]))
    return out


def quadawc_batch(n: int, obstacles: bool, mix=("clip", "paper-static"), repeats: int = 3) -> dict:
    """Best of ``repeats`` runs, as for RotorPy's batch."""
    scenarios = batch_scenarios(n, obstacles, mix)
    quadawc.simulate_batch(scenarios[:2])
    wall = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        results = quadawc.simulate_batch(scenarios, log="summary", chunk_size=4096)
        wall = min(wall, time.perf_counter() - start)
    steps = sum(round(r.duration_s / r.scenario.simulation.control_step_s) + 1 for r in results)
    return {"wall_s": wall, "vehicle_steps": steps, "vehicle_steps_per_s": steps / wall}


def _with_ratios(rate: float, peers: list) -> str:
    return f"{rate:.3g} (" + " / ".join(f"{rate / peer:.0f}x" for peer in peers) + ")"


def main() -> None:
    print(f"RotorPy {rotorpy_version()}, quadawc {quadawc.__version__}\n")
    rotor = time_rotorpy_single(10.0, repeats=3)
    ours = quadawc_single()
    print("## One vehicle\n")
    print(table(["simulator", "rate", "simulated (s)", "wall (s)", "wall s per simulated s"], [
        ["RotorPy Environment + SE3, circle", "100 Hz", f"{rotor['sim_s']:.1f}", f"{rotor['wall_s']:.3f}",
         f"{rotor['wall_per_sim_s']:.4f}"],
        ["quadawc paper scenario (Case 2), sensing + guidance", "1 kHz", f"{ours['sim_s']:.2f}",
         f"{ours['wall_s']:.4f}", f"{ours['wall_per_sim_s']:.6f}"],
    ]))
    print(f"\nquadawc is {rotor['wall_per_sim_s'] / ours['wall_per_sim_s']:.0f}x faster per simulated second "
          "while running 10x more control steps.\n")
    print("## Batches (vehicle-steps per second)\n")
    print("RotorPy's batch, best of 3:\n")
    rotor_rows, rotor_rate = [], {}
    for n in BATCH_SIZES:
        for seconds in ROTORPY_BATCH_SECONDS:
            r = time_rotorpy_batch(n, seconds, repeats=3)
            rotor_rate[n, seconds] = r["vehicle_steps_per_s"]
            rotor_rows.append([n, f"{seconds:g} s circle", r["vehicle_steps"], f"{r['wall_s']:.3f}",
                               f"{r['vehicle_steps_per_s']:.3g}"])
    print(table(["N", "flight", "vehicle-steps", "wall (s)", "vehicle-steps/s"], rotor_rows))
    print("\nquadawc, best of 3, and in parentheses its ratio to RotorPy's batch of the same N "
          "flying 10 s / 1 s:\n")
    rows = []
    for n in BATCH_SIZES:
        runs = [quadawc_batch(n, obstacles=True), quadawc_batch(n, obstacles=True, mix=("clip",)),
                quadawc_batch(n, obstacles=False)]
        rows.append([n] + [_with_ratios(q["vehicle_steps_per_s"], [rotor_rate[n, s] for s in ROTORPY_BATCH_SECONDS])
                           for q in runs])
    print(table(["N", "paper scenario, Cases 2/3 alternating", "paper scenario, Case 2 only",
                 "obstacle-free, Cases 2/3"], rows))

if __name__ == "__main__":
    main()
