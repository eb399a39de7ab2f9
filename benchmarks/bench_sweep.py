"""Throughput of ``quadawc sweep``: a 10,000-run campaign locally and on a Dask LocalCluster.

Run: ``python benchmarks/bench_sweep.py [--runs 10000] [--batch-size 512]`` (about two
minutes on 2 cores). The campaign is the paper's scenario (15 s flights) with its gust
swept over 10 magnitudes (0 to 4.5 N) x 5 strategies (clip, paper-static, px4, betaflight,
dynamic) x repeats, each with a random horizontal gust direction; 10,000 runs by default.

Each executor runs in a fresh process, with a warm compile cache (a first child compiles
if needed, and is not timed), and the wall time covers everything a user waits for:
Python's start and imports, expanding and checking the campaign, the flights, and
writing the Parquet parts; for Dask also starting the LocalCluster (2 single-threaded
worker processes on 127.0.0.1) and its workers loading the compiled kernel. The target
(issue 6): under 2 minutes locally, and the Dask path less than 20 % slower. The local
executor flies once more with every flight alone (``simulate_batch(lanes=False)``), to
measure what the SIMD lanes (:mod:`quadawc.sim.lanes`) buy.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from _common import run_child, table  # noqa: E402

SPEC = """
name = "bench-sweep"
base = "paper"
seed = 1
repeats = {repeats}

[[axis]]
field = "wind[0].magnitude_n"
start = 0.0
stop = 4.5
num = 10

[[axis]]
field = "strategy"
values = ["clip", "paper-static", "px4", "betaflight", "dynamic"]

[[axis]]
field = "wind[0].direction"
distribution = "direction_xy"
"""

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
if __name__ == "__main__":
    from quadawc.campaign import read_results, run_sweep
    spec, out, executor, batch = ARGUMENTS
    if executor == "local-alone":  # every flight alone: simulate_batch(lanes=False), the same executor
        import quadawc.sim.runner
        quadawc.sim.runner.simulate_batch.__kwdefaults__["lanes"] = False
        executor = "local"
    summary = run_sweep(spec, out, executor=executor, dask_address="local" if executor == "dask" else None,
                        batch_size=batch, progress=False)
    wall = time.perf_counter() - t0
    frame = read_results(out)
    print(json.dumps({"wall_s": wall, "sweep_s": summary.wall_s, "runs": len(frame),
                      "simulated_s": float(frame["duration_s"].sum()),
                      "arrival": frame.groupby("strategy")["reached"].mean().round(3).to_dict()}))
"""


def child(spec: str, out: str, executor: str, batch: int) -> dict:
    return run_child(CHILD.replace("ARGUMENTS", repr((spec, out, executor, batch))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000, help="campaign size, a multiple of 50 (default 10000)")
    parser.add_argument("--batch-size", type=int, default=512)
    args = parser.parse_args()
    folder = tempfile.mkdtemp(prefix="quadawc-bench-sweep-")
    try:
        spec = os.path.join(folder, "bench.toml")
        with open(spec, "w") as handle:
            handle.write(SPEC.format(repeats=max(args.runs // 50, 1)))
        warm = os.path.join(folder, "warm.toml")
        with open(warm, "w") as handle:
            handle.write(SPEC.format(repeats=1))
        child(warm, os.path.join(folder, "warm"), "local", 64)  # compiles if the cache is cold; not timed
        local = child(spec, os.path.join(folder, "local"), "local", args.batch_size)
        dask = child(spec, os.path.join(folder, "dask"), "dask", args.batch_size)
        alone = child(spec, os.path.join(folder, "alone"), "local-alone", args.batch_size)
        assert local["runs"] == dask["runs"] == alone["runs"] and local["arrival"] == dask["arrival"] == alone["arrival"]
        rows = []
        for name, result in (("local (simulate_batch, all cores)", local), ("Dask LocalCluster (2 workers)", dask),
                             ("local, every flight alone (lanes=False)", alone)):
            rows.append([name, result["runs"], f"{result['wall_s']:.1f}", f"{result['sweep_s']:.1f}",
                         f"{result['runs'] / result['wall_s']:.0f}",
                         f"{result['simulated_s'] / result['runs']:.2f}"])
        print(f"Campaign: {local['runs']} runs of the paper scenario (15 s), batch size {args.batch_size}, "
              f"{os.cpu_count()} cores\n")
        print(table(["executor", "runs", "wall (s)", "run_sweep (s)", "runs/s", "mean simulated s/run"], rows))
        print(f"\nDask overhead: {dask['wall_s'] / local['wall_s'] - 1:+.1%} "
              f"(wall {dask['wall_s']:.1f} s vs {local['wall_s']:.1f} s)")
        print(f"SIMD lanes: {alone['wall_s'] / local['wall_s']:.2f}x the local executor with every flight alone")
        print("arrival rate by strategy:", local["arrival"])
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
