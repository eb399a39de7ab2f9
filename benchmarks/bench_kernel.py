"""Kernel speed: one vehicle's real-time factor, compile times, and batch throughput.

Batches are flown twice in the same process, in turn: with flights in SIMD lanes (the
default, :mod:`quadawc.sim.lanes`) and with every flight alone (``lanes=False``).

Run: ``python benchmarks/bench_kernel.py`` (about two minutes on 2 cores). Prints Markdown
tables. Each measurement that involves compilation or memory runs in a fresh process.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
from _common import fresh_cache_dir, run_child, table  # noqa: E402

SINGLE = r"""
import json, time
t0 = time.perf_counter()
import quadawc
from quadawc.scenario.paper import paper
t_import = time.perf_counter() - t0
t0 = time.perf_counter()
quadawc.simulate(paper(1, duration_s=0.01))
first_call = time.perf_counter() - t0
out = {"import_s": t_import, "first_call_s": first_call, "cases": {}}
for case in (1, 2, 3):
    s = paper(case, duration_s=15.0)
    for log in ("full", "summary"):
        best = 1e9
        for _ in range(5):
            t = time.perf_counter(); r = quadawc.simulate(s, log=log); best = min(best, time.perf_counter() - t)
        out["cases"][f"{case}-{log}"] = {"sim_s": r.duration_s, "wall_s": best, "termination": r.termination.label}
print(json.dumps(out))
"""

BATCH = r"""
import json, math, resource, sys, time, dataclasses
import numpy as np
import quadawc
from quadawc.scenario.paper import paper
n = int(sys.argv[1]) if len(sys.argv) > 1 else %d
mix = ("clip", "paper-static") if "%s" == "alternating" else ("clip",)
rng = np.random.default_rng(0)
base = paper(2, duration_s=15.0)
scenarios = []
for i in range(n):
    angle = rng.uniform(0, 2 * np.pi)
    gust = quadawc.RectangularGust(float(rng.uniform(0, 3.0)), (float(np.cos(angle)), float(np.sin(angle)), 0.0),
                                   1.0, 3.0)
    scenarios.append(dataclasses.replace(base, wind=(gust,), strategy=mix[i %% len(mix)]))
quadawc.simulate_batch(scenarios[:8])  # load the compiled kernels, in lanes and alone
quadawc.simulate_batch(scenarios[:8], lanes=False)
rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
wall = {True: math.inf, False: math.inf}
for _ in range(3 if n <= 1000 else 1):  # best of three (one run for N = 10000), in lanes and alone in turn
    for lanes in (True, False):
        t = time.perf_counter()
        results = quadawc.simulate_batch(scenarios, log="summary", chunk_size=2048, lanes=lanes)
        wall[lanes] = min(wall[lanes], time.perf_counter() - t)
steps = sum(round(r.duration_s * 1000) + 1 for r in results)
print(json.dumps({"n": n, "wall_s": wall[True], "alone_wall_s": wall[False], "vehicle_steps": steps,
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "rss_before_mb": rss_before / 1024,
    "reached": sum(r.reached for r in results)}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", default="1,100,1000,10000", help="batch sizes")
    args = parser.parse_args()

    cache = fresh_cache_dir()
    cold = run_child(SINGLE, {"NUMBA_CACHE_DIR": cache})
    warm = run_child(SINGLE, {"NUMBA_CACHE_DIR": cache})
    print("## One vehicle, paper scenario, 1 kHz control with guidance and sensing\n")
    print(table(["", "cold cache", "warm cache"], [
        ["import quadawc (s)", f"{cold['import_s']:.2f}", f"{warm['import_s']:.2f}"],
        ["first simulate() call: compile or load (s)", f"{cold['first_call_s']:.2f}", f"{warm['first_call_s']:.2f}"],
    ]))
    print()
    rows = []
    for key, c in warm["cases"].items():
        case, log = key.split("-")
        rows.append([case, log, c["termination"], f"{c['sim_s']:.2f}", f"{c['wall_s'] * 1e3:.2f}",
                     f"{c['sim_s'] / c['wall_s']:.0f}x", f"{c['wall_s'] / (c['sim_s'] * 1000) * 1e9:.0f}"])
    print(table(["case", "log", "ended", "simulated (s)", "wall (ms)", "real-time factor", "ns per control step"],
                rows))
    for mix, title in (("alternating", "Case 2 (clip) and Case 3 (paper-static) alternating"),
                       ("clip", "Case 2 (clip) only")):
        print(f"\n## Batch throughput: paper scenario, {title}, random 0-3 N gusts, summary logging\n")
        rows = []
        for n in [int(v) for v in args.sizes.split(",")]:
            r = run_child(BATCH % (n, mix), {"NUMBA_CACHE_DIR": cache})
            rows.append([n, f"{r['wall_s']:.3f}", r["vehicle_steps"], f"{r['vehicle_steps'] / r['wall_s']:.3e}",
                         f"{r['vehicle_steps'] / r['alone_wall_s']:.3e}", f"{r['alone_wall_s'] / r['wall_s']:.2f}",
                         f"{r['rss_before_mb']:.0f}", f"{r['peak_rss_mb']:.0f}"])
        print(table(["N", "wall (s)", "vehicle-steps", "vehicle-steps/s", "each flight alone (vehicle-steps/s)",
                     "lanes / alone", "RSS before (MB)", "peak RSS (MB)"], rows))


if __name__ == "__main__":
    main()
