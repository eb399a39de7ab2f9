"""quadawc against crazyflow, PyFlyt and RotorPy, interleaved in one process.

Run: ``pip install ".[peers]"`` (and, for the newest PyFlyt, ``pip install --no-deps
PyFlyt==0.29.0``), then ``python benchmarks/bench_peers.py`` (about five minutes on
2 cores). Prints Markdown tables; ``--json FILE`` also writes every measurement.

quadawc's side is ``quadawc.simulate_batch`` on the paper scenario, Case 2 (``paper(2)``,
strategy ``clip``, each flight with a random 0-3 N gust, as ``bench_rotorpy.py`` and
``bench_kernel.py`` fly it), summary logging, after the compiled kernel is loaded;
vehicle-steps are 1 kHz control steps actually flown (flights end on arrival, at about 11 s).
Its step: RK4 of the 12-state rigid-body model (float64) with the control law, mixer and
propeller clip, the guidance filter, wind, terminations and metrics, and the 1170-ray
range scan at 20 Hz.

For every batch size N, quadawc flies before and after the peers measured at that N (its
rate is the better of the two), so each ratio compares runs a few seconds apart. What each
peer's step computes is in ``crazyflow_peer.py``, ``pyflyt_peer.py`` and
``rotorpy_peer.py``; ``benchmarks/README.md`` has one line each.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

# crazyflow needs SciPy's array-API mode, which SciPy reads once, at its import (quadawc imports
# SciPy): set it before anything imports SciPy, as crazyflow's own __init__ would.
os.environ.setdefault("SCIPY_ARRAY_API", "1")
sys.path.insert(0, os.path.dirname(__file__))
from _common import table  # noqa: E402
from bench_rotorpy import quadawc_batch  # noqa: E402

import quadawc  # noqa: E402
from quadawc.scenario.paper import paper  # noqa: E402

QUADAWC_RATE_HZ = 1000
ROTORPY_RATE_HZ = 100

CRAZYFLOW_SIZES = (1, 1000, 10000)
PYFLYT_SIZES = (1, 100)  # 1000 drones take ~40 s to spawn in PyBullet and step at the same per-drone rate
ROTORPY_SIZES = (1, 1000)


def quadawc_single(repeats: int = 5) -> dict:
    scenario = paper(2, duration_s=15.0)
    quadawc.simulate(scenario, log="summary")
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = quadawc.simulate(scenario, log="summary")
        best = min(best, time.perf_counter() - t0)
    steps = round(result.duration_s / result.scenario.simulation.control_step_s) + 1
    return {"wall_s": best, "sim_s": result.duration_s, "vehicle_steps": steps,
            "vehicle_steps_per_s": steps / best, "ns_per_step": best / steps * 1e9}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--peers", default="crazyflow,pyflyt,rotorpy", help="comma-separated peers to run")
    parser.add_argument("--json", default=None, help="also write all measurements to this file")
    parser.add_argument("--sizes", default=None, help="only these batch sizes, e.g. 1 (a quick check)")
    args = parser.parse_args()
    peers = {p.strip() for p in args.peers.split(",") if p.strip()}

    versions = {"quadawc": quadawc.__version__, "python": platform.python_version(), "cpus": os.cpu_count()}
    if "crazyflow" in peers:
        from crazyflow_peer import DESCRIPTION as CF_DESCRIPTION, MODES as CF_MODES, crazyflow_version, time_crazyflow
        versions["crazyflow"] = crazyflow_version()
    if "pyflyt" in peers:
        from pyflyt_peer import DESCRIPTION as PF_DESCRIPTION, PHYSICS_HZ as PF_HZ, pyflyt_version, time_pyflyt
        versions["pyflyt"] = pyflyt_version()
    if "rotorpy" in peers:
        from rotorpy_peer import rotorpy_version, time_rotorpy_batch, time_rotorpy_single
        versions["rotorpy"] = f"RotorPy {rotorpy_version()}"
    print(", ".join(f"{v}" if k in ("crazyflow", "pyflyt", "rotorpy") else f"{k} {v}" for k, v in versions.items()))
    print()

    out = {"versions": versions, "quadawc": {}, "crazyflow": {}, "pyflyt": {}, "rotorpy": {}}
    single = quadawc_single()
    out["quadawc"]["single"] = single
    if "rotorpy" in peers:
        out["rotorpy"]["single"] = time_rotorpy_single(10.0, repeats=3)

    sizes = sorted(set(CRAZYFLOW_SIZES if "crazyflow" in peers else ()) | set(PYFLYT_SIZES if "pyflyt" in peers else ())
                   | set(ROTORPY_SIZES if "rotorpy" in peers else ()))
    if args.sizes:
        sizes = [n for n in sizes if n in {int(v) for v in args.sizes.split(",")}]
    for n in sizes:
        repeats = 3 if n <= 1000 else 1
        runs = [quadawc_batch(n, obstacles=True, mix=("clip",), repeats=repeats)]
        print(f"N={n}: quadawc {runs[0]['vehicle_steps_per_s']:.3g}", end="", flush=True)
        if "crazyflow" in peers and n in CRAZYFLOW_SIZES:
            for mode in CF_MODES:
                r = time_crazyflow(n, mode, repeats=2 if n <= 1000 else 1)
                out["crazyflow"][f"{mode}|{n}"] = r
                print(f", crazyflow {mode} {r['vehicle_steps_per_s']:.3g}", end="", flush=True)
        if "pyflyt" in peers and n in PYFLYT_SIZES:
            r = time_pyflyt(n, sim_seconds=0.5, repeats=2)
            out["pyflyt"][str(n)] = r
            print(f", PyFlyt {r['vehicle_steps_per_s']:.3g}", end="", flush=True)
        if "rotorpy" in peers and n in ROTORPY_SIZES:
            r = time_rotorpy_batch(n, 1.0, repeats=3)
            out["rotorpy"][str(n)] = r
            print(f", RotorPy {r['vehicle_steps_per_s']:.3g}", end="", flush=True)
        runs.append(quadawc_batch(n, obstacles=True, mix=("clip",), repeats=repeats))
        print(f", quadawc {runs[1]['vehicle_steps_per_s']:.3g}", flush=True)
        out["quadawc"][str(n)] = {"runs": runs, "vehicle_steps_per_s": max(r["vehicle_steps_per_s"] for r in runs)}

    print("\n## Batches: vehicle-steps/s (quadawc: the better of its runs before and after the peers)\n")
    rows = []
    for n in sizes:
        q = out["quadawc"][str(n)]["vehicle_steps_per_s"]
        rows.append(["quadawc, paper Case 2 (summary)", n, f"{QUADAWC_RATE_HZ} Hz", f"{q:.3g}",
                     f"{q / QUADAWC_RATE_HZ:.3g}", "1", "1"])

        def peer_row(name, r, rate):
            v = r["vehicle_steps_per_s"]
            rows.append([name, n, f"{rate} Hz", f"{v:.3g}", f"{v / rate:.3g}", f"{q / v:.2f}",
                         f"{(q / QUADAWC_RATE_HZ) / (v / rate):.2f}"])

        if "crazyflow" in peers and n in CRAZYFLOW_SIZES:
            for mode in CF_MODES:
                peer_row(f"crazyflow {mode}", out["crazyflow"][f"{mode}|{n}"], 500)
        if "pyflyt" in peers and n in PYFLYT_SIZES:
            peer_row("PyFlyt QuadX, mode 7", out["pyflyt"][str(n)], PF_HZ)
        if "rotorpy" in peers and n in ROTORPY_SIZES:
            peer_row("RotorPy batched, rk4 (1 s circle)", out["rotorpy"][str(n)], ROTORPY_RATE_HZ)
    print(table(["simulator", "N", "step rate", "vehicle-steps/s", "vehicle-sim-s per wall-s",
                 "ratio per step (quadawc / peer)", "ratio per simulated s"], rows))

    print("\n## One vehicle, in-process\n")
    rows = [["quadawc `simulate`, paper Case 2", f"{single['ns_per_step']:.0f} ns a step",
             f"{single['vehicle_steps_per_s']:.3g}", f"{single['wall_s'] / single['sim_s']:.2e}"]]
    if "rotorpy" in peers:
        r = out["rotorpy"]["single"]
        rows.append(["RotorPy `Environment` + SE3, 100 Hz", f"{r['wall_s'] / r['steps'] * 1e6:.0f} us a step",
                     f"{r['steps'] / r['wall_s']:.3g}", f"{r['wall_per_sim_s']:.2e}"])
    print(table(["simulator", "per step", "steps/s", "wall s per simulated s"], rows))

    print("\n## What a step computes\n")
    lines = [("quadawc", "RK4 of the 12-state model (float64), control law, mixer and clip, guidance filter, "
                         "wind, metrics, 1170-ray lidar scan at 20 Hz; 1 kHz")]
    if "crazyflow" in peers:
        lines += [(f"crazyflow {m}", CF_DESCRIPTION[m]) for m in CF_MODES]
    if "pyflyt" in peers:
        lines.append(("PyFlyt", PF_DESCRIPTION))
    if "rotorpy" in peers:
        lines.append(("RotorPy batched", "torch float64 rk4 of its multirotor (rotor speeds, aero drag) with "
                                         "batched SE3 control, IMU, 100 Hz"))
    print(table(["simulator", "step"], [[a, b] for a, b in lines]))

    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=str)


if __name__ == "__main__":
    main()
