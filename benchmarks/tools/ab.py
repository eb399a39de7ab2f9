"""A/B timing of the working tree against a git revision, in one process, runs interleaved.

Run: ``python benchmarks/tools/ab.py REV [--repeats N]`` from the repository root.

Timings on a shared machine drift by tens of percent within minutes, so comparing two
separate runs says little. This script extracts ``quadawc/`` at REV into a temporary
folder as the package ``quadawc_base`` (imports rewritten), imports both, compiles both
(each has its own compile cache), then flies the same scenarios with each in turn and
prints the best and median ns per control step and their ratio. Paths are printed too: a
change meant to be exact must leave them unchanged.

Caution: in one process, the package imported and loaded first flies faster, by 5 to 30 %
on this machine (measured with REV = HEAD, i.e. identical code; the cause is not known).
So the script runs twice, in two processes, each package first once, and reports both
ratios and their geometric mean, which cancels that bias.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def extract(rev: str, folder: Path) -> None:
    archive = subprocess.run(["git", "archive", rev, "quadawc"], cwd=ROOT, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    (folder / "quadawc").rename(folder / "quadawc_base")
    for path in (folder / "quadawc_base").rglob("*.py"):
        text = path.read_text()
        path.write_text(re.sub(r"\b(from|import) quadawc([._ ])", r"\1 quadawc_base\2", text))


def scenarios(package) -> dict:
    paper = package.scenarios.paper  # the public name, a module or an alias of one
    case2 = paper(2, duration_s=15.0)
    case3 = paper(3)
    flights = {"case 2": case2, "case 3": case3, "case 1": paper(1),
               "no obstacles": dataclasses.replace(case2, obstacles=())}
    # The propeller reading of the AWC's deadzone, in code that has the choice: the flight
    # that code without it flies, so that both versions fly the same Case 3; and the box.
    if any(f.name == "awc_deadzone" for f in dataclasses.fields(case3)):
        flights["case 3"] = dataclasses.replace(case3, awc_deadzone="propeller")
        flights["case 3 box"] = case3
    return flights


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="git revision to compare against (e.g. HEAD)")
    parser.add_argument("--repeats", type=int, default=11)
    parser.add_argument("--base-first", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if not args.child:
        ratios = {}
        for flag in ([], ["--base-first"]):
            out = subprocess.run([sys.executable, __file__, args.rev, "--repeats", str(args.repeats), "--child", *flag],
                                 check=True, capture_output=True, text=True).stdout
            print(("base package loaded first" if flag else "new package loaded first") + ":\n" + out)
            for line in out.splitlines():
                cells = [c.strip() for c in line.strip("|").split("|")]
                if len(cells) == 5 and cells[3].replace(".", "").isdigit():
                    ratios.setdefault(cells[0], []).append(float(cells[3]))
        print("| flight | new/base, geometric mean of both load orders |\n|---|---|")
        for key, (a, b) in ratios.items():
            print(f"| {key} | {(a * b) ** 0.5:.3f} |")
        return
    with tempfile.TemporaryDirectory(prefix="quadawc-ab-") as tmp:
        extract(args.rev, Path(tmp))
        sys.path.insert(0, tmp)
        if args.base_first:  # the package imported and loaded first runs faster here (see the module docstring)
            import quadawc_base
            import quadawc
        else:
            import quadawc
            import quadawc_base
        packages = {"new": quadawc, "base": quadawc_base}
        if args.base_first:
            packages = {"base": quadawc_base, "new": quadawc}
        flights = {name: scenarios(package) for name, package in packages.items()}
        for name, package in packages.items():
            start = time.perf_counter()
            package.simulate(flights[name]["case 2"], log="summary")
            print(f"{name}: compile or load {time.perf_counter() - start:.1f} s")
        times = {key: {name: [] for name in packages} for key in flights["new"]}
        steps, paths = {}, {}
        for repeat in range(args.repeats):
            for key in times:
                order = list(packages.items())
                for name, package in (order if repeat % 2 == 0 else order[::-1]):  # who goes first alternates
                    start = time.perf_counter()
                    result = package.simulate(flights[name][key], log="summary")
                    times[key][name].append(time.perf_counter() - start)
                    steps[key, name] = round(result.duration_s / result.scenario.simulation.control_step_s) + 1
                    paths[key, name] = result.path_length_m
        print("\n| flight | new ns/step (median) | base ns/step (median) | new/base (best) | paths new, base (m) |")
        print("|---|---|---|---|---|")
        for key, runs in times.items():
            best = {n: min(v) / steps[key, n] * 1e9 for n, v in runs.items()}
            median = {n: statistics.median(v) / steps[key, n] * 1e9 for n, v in runs.items()}
            print(f"| {key} | {best['new']:.0f} ({median['new']:.0f}) | {best['base']:.0f} ({median['base']:.0f}) | "
                  f"{best['new'] / best['base']:.3f} | {paths[key, 'new']:.6f}, {paths[key, 'base']:.6f} |")


if __name__ == "__main__":
    main()
