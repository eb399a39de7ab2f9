"""The cold-start helper: it compiles exactly what the kernel later loads from the cache."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import pytest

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


def _private_copy(tmp_path) -> dict:
    """An environment that imports a copy of the package: edits to the checkout meanwhile change no cache key.

    The helper and the child below are two processes; each keys its cache folder by the
    hash of the source it imports. Run on the checkout, an edit made between them (others
    work in it while the tests run) gives the child another, empty folder, whose own
    helper then races its kernel: the kernel compiles the functions it reaches first.
    """
    import shutil

    import quadawc

    source = tmp_path / "source"
    shutil.copytree(Path(quadawc.__file__).parent, source / "quadawc", ignore=shutil.ignore_patterns("__pycache__"))
    return dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(source))


def test_the_kernel_loads_the_helpers_functions_from_the_cache(tmp_path):
    env = _private_copy(tmp_path)
    helper = subprocess.run([sys.executable, "-P", "-m", "quadawc.sim.warmup", "leaves"], env=env,
                            capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert helper.returncode == 0, helper.stderr[-3000:]
    # No marker yet: the child starts a helper of its own too (in the background; it finds
    # everything cached, in the same folder), and compiles the family's solver and the kernel.
    proc = subprocess.run([sys.executable, "-P", "-c", CHILD], env=env, capture_output=True, text=True, timeout=600,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    # Every function the helper compiled was loaded (one hit), none compiled anew (a miss,
    # which argument types other than the kernel's would have caused).
    assert counts == {name: [1, 0] for name in counts}, counts
    assert set(counts) >= {"new_workspace", "scan", "sense", "repulsive_velocity", "guide", "log_row", "tabulate_wind", "static_awc"}


def test_a_helper_of_another_source_compiles_nothing(monkeypatch):
    # Started by a process whose source hashed otherwise (the package was edited in
    # between): its cache folder is one the parent never reads.
    monkeypatch.setattr(warmup, "leaf_calls", lambda: pytest.fail("compiled for no one"))
    monkeypatch.setenv(warmup.PARENT_SOURCE, "0" * 16)
    assert warmup.main(["leaves"]) == 0
    monkeypatch.setenv(warmup.PARENT_SOURCE, warmup.SOURCE_DIGEST)
    assert warmup.helper_environment()[warmup.PARENT_SOURCE] == warmup.SOURCE_DIGEST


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


PARENT = r"""
import json
from quadawc.sim import warmup
print(json.dumps({"args": warmup.helper_command(), "env": warmup.helper_environment()}))
"""


def test_the_helper_compiles_for_this_process_even_beside_another_checkout(monkeypatch, tmp_path):
    # `quadawc paper` run from a source checkout of an installed quadawc: the helper must
    # import the package this process imported (Numba keys its cache by source path), not
    # the checkout in the current folder.
    import shutil

    import quadawc

    monkeypatch.setattr(warmup, "CACHE_DIR", tmp_path / "markers")
    monkeypatch.setattr(warmup, "_seen", set())
    monkeypatch.setattr(warmup, "FAMILIES", {name: (cls, lambda *a: None) for name, (cls, _) in warmup.FAMILIES.items()})
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    started = []
    monkeypatch.setattr(warmup.subprocess, "Popen", lambda args, **kw: started.append((args, kw)) or _Done())
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    assert started == [(warmup.helper_command(), {"env": warmup.helper_environment(), "stdout": subprocess.DEVNULL,
                                                  "stderr": subprocess.DEVNULL})]
    monkeypatch.undo()
    # The same, on an "installed" copy of the package (a private one: edits to the checkout
    # meanwhile would change its cache key between the processes), from a decoy checkout.
    installed, decoy = tmp_path / "installed", tmp_path / "checkout"
    for folder in (installed, decoy):
        shutil.copytree(Path(quadawc.__file__).parent, folder / "quadawc", ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(installed), NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    parent = subprocess.run([sys.executable, "-P", "-c", PARENT], env=env, cwd=decoy, capture_output=True, text=True,
                            timeout=600)
    assert parent.returncode == 0, parent.stderr[-3000:]
    started = json.loads(parent.stdout.strip().splitlines()[-1])
    helper = subprocess.run(started["args"], env=started["env"], cwd=decoy, capture_output=True, text=True,
                            timeout=600)
    assert helper.returncode == 0, helper.stderr[-3000:]
    # A process that imported the same quadawc as the parent loads everything the helper compiled.
    child = subprocess.run([sys.executable, "-P", "-c", LEAF_HITS], env=started["env"], cwd=decoy,
                           capture_output=True, text=True, timeout=600)
    assert child.returncode == 0, child.stderr[-3000:]
    counts = json.loads(child.stdout.strip().splitlines()[-1])
    assert counts == {name: [1, 0] for name in counts}, counts
