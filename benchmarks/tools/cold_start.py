"""Cold and warm starts of two or more source trees, runs alternated: the kernel's compile and ``quadawc paper``.

Run: ``python benchmarks/tools/cold_start.py TREE [TREE ...] [--repeats N] [--what kernel,paper,phases]``
from the repository root. A TREE is a folder that holds the package ``quadawc/`` or a git
revision (extracted with ``git archive`` into a temporary folder). Each tree is copied
first, so that edits made meanwhile to the working tree (which change quadawc's cache key,
a hash of its source) do not turn a warm run cold.

For each repeat, each tree in turn (the order alternates from one repeat to the next):

* ``kernel``: a fresh process with an empty compile cache imports quadawc and flies
  ``paper(3, duration_s=0.01)``: the seconds of the imports, of that first flight (the
  cold-start helper included), and Numba's pass timings of the kernel's overloads,
  summed over the passes named in :data:`PASSES` (``pipeline_times``);
* ``critical``: the same, after the helper's functions (``python -m quadawc.sim.warmup
  leaves``) and the family's (``... paper``) are in the cache and the marker is there: the
  kernel's own compile, the part on the critical path while the helper keeps up;
* ``paper``: the whole ``python -m quadawc.cli paper --out X`` (process wall time),
  cold (empty cache) then warm (the same cache);
* ``phases``: ``quadawc paper`` in one process with each phase timed (imports, each
  flight, the figures and files with the view page, which a forked process draws
  meanwhile), cold then warm.

Prints Markdown tables of medians and ranges.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PASSES = ("nopython_type_inference", "inline_inlinables", "inline_overloads", "native_lowering",
          "nopython_rewrites", "dead_branch_prune")

KERNEL = r"""
import json, time
t0 = time.perf_counter()
import quadawc
paper = quadawc.scenarios.paper  # the public name, a module or an alias of one
t1, c1 = time.perf_counter(), time.process_time()
quadawc.simulate(paper(3, duration_s=0.01))
t2, c2 = time.perf_counter(), time.process_time()
try:
    from quadawc.sim.kernel import run_kernel
except ImportError:  # the monolithic kernel, before the stages
    from quadawc.simulator import run_kernel
if not hasattr(run_kernel, "overloads"):  # run_kernel in Python: the loop is compiled as fly_steps
    from quadawc.sim.kernel import fly_steps as run_kernel
passes = {}
for cres in run_kernel.overloads.values():
    for pipeline in cres.metadata["pipeline_times"].values():
        for name, timing in pipeline.items():
            key = name.split("_", 1)[1]
            passes[key] = passes.get(key, 0.0) + timing.run
print(json.dumps({"import": t1 - t0, "first flight": t2 - t1, "first flight, CPU": c2 - c1,
                  "overloads": len(run_kernel.overloads), "passes": passes}))
"""

PHASES = r"""
import json, sys, time
t0 = time.perf_counter()
import quadawc.cli as cli
import quadawc.analysis.reproduce as reproduce
timings = {"import": time.perf_counter() - t0}

def timed(module, name, label):
    function = getattr(module, name)
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            key = label if label not in timings else label + " " + str(sum(k.startswith(label) for k in timings) + 1)
            timings[key] = time.perf_counter() - start
    setattr(module, name, wrapper)

timed(reproduce, "simulate", "flight")
timed(reproduce, "write_paper_outputs", "figures, files and view page")  # the page in a forked process:
# what is sent there is pickled, so it cannot be wrapped here
start = time.perf_counter()
sys.stdout = open("/dev/null", "w")
cli.main(["paper", "--out", sys.argv[1]])
sys.stdout = sys.__stdout__
timings["command"] = time.perf_counter() - start
print(json.dumps(timings))
"""


def prepare(tree: str, folder: Path) -> Path:
    """A private copy of ``tree`` (a folder holding quadawc/, or a git revision) under ``folder``."""
    target = folder / f"tree{len(list(folder.iterdir()))}"
    target.mkdir()
    if (Path(tree) / "quadawc").is_dir():
        shutil.copytree(Path(tree) / "quadawc", target / "quadawc", ignore=shutil.ignore_patterns("__pycache__"))
    else:
        archive = subprocess.run(["git", "archive", tree, "quadawc"], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(target)], input=archive, check=True)
    return target


def child(tree: Path, cache: str, args: list[str], timeout: float = 900) -> tuple[float, str]:
    """Run ``python -P ARGS`` on ``tree`` with the compile cache ``cache``: (wall seconds, standard output)."""
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=cache, MPLBACKEND="Agg")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-P", *args], env=env, capture_output=True, text=True, timeout=timeout,
                          cwd=tempfile.gettempdir())
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{tree}: {args[:2]} failed:\n{proc.stderr[-3000:]}")
    return wall, proc.stdout


def summary(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} ({min(values):.2f}-{max(values):.2f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="+")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--what", default="kernel,paper")
    args = parser.parse_args()
    what = args.what.split(",")
    with tempfile.TemporaryDirectory(prefix="quadawc-cold-") as tmp:
        folder = Path(tmp)
        (folder / "trees").mkdir()
        trees = {name: prepare(name, folder / "trees") for name in args.trees}
        results: dict = {name: {} for name in trees}
        for repeat in range(args.repeats):
            order = list(trees.items())
            for name, tree in (order if repeat % 2 == 0 else order[::-1]):
                row = results[name]
                if "kernel" in what:
                    cache = tempfile.mkdtemp(dir=folder)
                    wall, out = child(tree, cache, ["-c", KERNEL])
                    data = json.loads(out.strip().splitlines()[-1])
                    row.setdefault("kernel process", []).append(wall)
                    row.setdefault("import", []).append(data["import"])
                    row.setdefault("first flight (compile)", []).append(data["first flight"])
                    row.setdefault("first flight, CPU of this process", []).append(data["first flight, CPU"])
                    for key in PASSES:
                        row.setdefault(f"pass {key}", []).append(data["passes"].get(key, 0.0))
                    row.setdefault("passes, all", []).append(sum(data["passes"].values()))
                if "critical" in what:
                    cache = tempfile.mkdtemp(dir=folder)
                    # The helper's module (quadawc.warmup before the packages of adf3935).
                    sim = (tree / "quadawc" / "sim" / "warmup.py").exists()
                    module = "quadawc.sim.warmup" if sim else "quadawc.warmup"
                    for part in ("leaves", "paper"):
                        child(tree, cache, ["-m", module, part])
                    for marker_folder in Path(cache).iterdir():
                        (marker_folder / "kernel-paper.compiled").touch()
                    wall, out = child(tree, cache, ["-c", KERNEL])
                    data = json.loads(out.strip().splitlines()[-1])
                    row.setdefault("critical: kernel alone", []).append(data["first flight"])
                    row.setdefault("critical: kernel alone, CPU", []).append(data["first flight, CPU"])
                    for key in PASSES:
                        row.setdefault(f"critical: pass {key}", []).append(data["passes"].get(key, 0.0))
                if "paper" in what:
                    cache = tempfile.mkdtemp(dir=folder)
                    for kind in ("cold", "warm"):
                        out = tempfile.mkdtemp(dir=folder)
                        wall, _ = child(tree, cache, ["-m", "quadawc.cli", "paper", "--out", out])
                        row.setdefault(f"paper {kind}", []).append(wall)
                if "phases" in what:
                    cache = tempfile.mkdtemp(dir=folder)
                    for kind in ("cold", "warm"):
                        out = tempfile.mkdtemp(dir=folder)
                        wall, text = child(tree, cache, ["-c", PHASES, out])
                        data = json.loads(text.strip().splitlines()[-1])
                        row.setdefault(f"{kind}: process", []).append(wall)
                        for key, value in data.items():
                            row.setdefault(f"{kind}: {key}", []).append(value)
                print(f"repeat {repeat + 1}/{args.repeats}: {name} done", file=sys.stderr, flush=True)
        keys = list(dict.fromkeys(k for row in results.values() for k in row))
        names = list(trees)
        print("| s, median (range) | " + " | ".join(names) + " |")
        print("|---|" + "---|" * len(names))
        for key in keys:
            cells = [summary(results[n][key]) if key in results[n] else "-" for n in names]
            print(f"| {key} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
