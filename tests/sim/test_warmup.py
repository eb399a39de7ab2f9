"""The cold-start helper: it compiles exactly what the kernel later loads from the cache."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numba

from quadawc.sim import warmup
from quadawc.control.awc import solve_static_awc_loop
from quadawc.strategies.dispatch import FlightStackFamily, PaperFamily, allocate_flight_stack

CHILD = r"""
import json
from quadawc import simulate
from quadawc.sim import warmup
from quadawc.scenario.paper import paper
simulate(paper(3, duration_s=0.01))  # compiles the kernel: it must find the helper's functions in the cache
print(json.dumps({f.__name__: [sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]
                  for f, _ in warmup.leaf_calls()}))
"""


def test_the_kernel_loads_the_helpers_functions_from_the_cache(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    helper = subprocess.run([sys.executable, "-m", "quadawc.sim.warmup", "leaves"], env=env, capture_output=True,
                            text=True, timeout=600)
    assert helper.returncode == 0, helper.stderr[-3000:]
    # No marker yet: the child starts a helper of its own too (in the background; it finds
    # everything cached), and compiles the family's solver and the kernel.
    proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    # Every function the helper compiled was loaded (one hit), none compiled anew (a miss,
    # which argument types other than the kernel's would have caused).
    assert counts == {name: [1, 0] for name in counts}, counts
    assert set(counts) >= {"new_workspace", "scan", "sense", "repulsive_velocity", "guide", "log_row", "tabulate_wind", "static_awc"}


def test_argument_types_cover_both_families():
    for name, function in (("paper", solve_static_awc_loop), ("flight-stack", allocate_flight_stack)):
        args = warmup.allocate_arguments(name)
        assert len(args) == function.py_func.__code__.co_argcount
        assert all(numba.typeof(a) is not None for a in args)
    assert warmup.main(["nonsense"]) == 2
    assert all(len(args) == function.py_func.__code__.co_argcount for function, args in warmup.leaf_calls())


def test_the_helper_starts_once_per_family_and_process(monkeypatch, tmp_path):
    monkeypatch.setattr(warmup, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(warmup, "_seen", set())
    started, compiled = [], []
    monkeypatch.setattr(warmup.subprocess, "Popen", lambda args, **kw: started.append(args[-1]) or _Done())
    monkeypatch.setattr(warmup, "FAMILIES", {name: (cls, lambda *a, name=name: compiled.append(name))
                                             for name, (cls, _) in warmup.FAMILIES.items()})
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    assert warmup.before_first_run(PaperFamily(1, 0)) is False
    warmup.after_first_run(PaperFamily(1, 0))
    assert (tmp_path / "kernel-paper.compiled").exists()
    assert warmup.before_first_run(FlightStackFamily(2, 0)) is True
    assert started == ["leaves", "leaves"] and compiled == ["paper", "flight-stack"]
    # A family already compiled (its marker is there) starts no helper in a new process.
    monkeypatch.setattr(warmup, "_seen", set())
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    assert started == ["leaves", "leaves"] and compiled == ["paper", "flight-stack"]


class _Done:
    def poll(self):
        return 0


LEAF_HITS = r"""
import json
from quadawc.sim import warmup
for function, args in warmup.leaf_calls():
    function(*args)
print(json.dumps({f.__name__: [sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]
                  for f, _ in warmup.leaf_calls()}))
"""


def test_the_helper_compiles_for_this_process_even_beside_another_checkout(monkeypatch, tmp_path):
    # `quadawc paper` run from a source checkout of an installed quadawc: the helper must
    # import the package this process imported (Numba keys its cache by source path), not
    # the checkout in the current folder.
    import shutil

    import quadawc

    decoy = tmp_path / "checkout"
    shutil.copytree(Path(quadawc.__file__).parent, decoy / "quadawc", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    monkeypatch.setattr(warmup, "CACHE_DIR", tmp_path / "markers")
    monkeypatch.setattr(warmup, "_seen", set())
    monkeypatch.setattr(warmup, "FAMILIES", {name: (cls, lambda *a: None) for name, (cls, _) in warmup.FAMILIES.items()})
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    started, popen = [], subprocess.Popen
    monkeypatch.setattr(warmup.subprocess, "Popen", lambda args, **kw: started.append((args, kw)) or _Done())
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    monkeypatch.setattr(warmup.subprocess, "Popen", popen)  # subprocess.run below needs the real one
    (args, kw), = started
    helper = subprocess.run(args, env=kw["env"], cwd=decoy, capture_output=True, text=True, timeout=600)
    assert helper.returncode == 0, helper.stderr[-3000:]
    # A process that imported the same quadawc as this one loads everything the helper compiled.
    child = subprocess.run([sys.executable, "-P", "-c", LEAF_HITS], env=kw["env"], cwd=decoy, capture_output=True,
                           text=True, timeout=600)
    assert child.returncode == 0, child.stderr[-3000:]
    counts = json.loads(child.stdout.strip().splitlines()[-1])
    assert counts == {name: [1, 0] for name in counts}, counts
