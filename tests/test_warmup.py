"""The cold-start helper: it compiles exactly what the kernel later loads from the cache."""

import json
import os
import subprocess
import sys

import numba

from quadawc import warmup
from quadawc.awc import solve_static_awc_into
from quadawc.strategies.dispatch import FlightStackFamily, PaperFamily, allocate_flight_stack

CHILD = r"""
import json
from quadawc import simulate
from quadawc.scenarios import paper
from quadawc.awc import solve_static_awc_into as helper_compiled
simulate(paper(3, duration_s=0.01))  # compiles the kernel: it must find the solver in the cache
print(json.dumps({"hits": sum(helper_compiled.stats.cache_hits.values()),
                  "misses": sum(helper_compiled.stats.cache_misses.values())}))
"""


def test_the_kernel_loads_the_helpers_allocation_function_from_the_cache(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    helper = subprocess.run([sys.executable, "-m", "quadawc.warmup", "paper"], env=env, capture_output=True, text=True,
                            timeout=600)
    assert helper.returncode == 0, helper.stderr[-3000:]
    # The helper left the kernel's marker alone: a process that finds no marker starts a helper
    # of its own (in the background; it compiles the same function, which this test then loads).
    proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    # The kernel loaded the helper's compiled code; with other argument types it would have
    # compiled a signature of its own (a miss).
    assert counts == {"hits": 1, "misses": 0}


def test_argument_types_cover_both_families():
    for name, function in (("paper", solve_static_awc_into), ("flight-stack", allocate_flight_stack)):
        args = warmup.allocate_arguments(name)
        assert len(args) == function.py_func.__code__.co_argcount
        assert all(numba.typeof(a) is not None for a in args)
    assert warmup.main(["nonsense"]) == 2


def test_the_helper_starts_once_per_family_and_process(monkeypatch, tmp_path):
    monkeypatch.setattr(warmup, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(warmup, "_seen", set())
    started = []
    monkeypatch.setattr(warmup.subprocess, "Popen", lambda args, **kw: started.append(args[-1]) or _Done())
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    assert warmup.before_first_run(PaperFamily(1, 0)) is False
    warmup.after_first_run(PaperFamily(1, 0))
    assert (tmp_path / "kernel-paper.compiled").exists()
    assert warmup.before_first_run(FlightStackFamily(2, 0)) is True
    assert started == ["paper", "flight-stack"]
    # A family already compiled (its marker is there) starts no helper in a new process.
    monkeypatch.setattr(warmup, "_seen", set())
    assert warmup.before_first_run(PaperFamily(0, 0)) is True
    assert started == ["paper", "flight-stack"]


class _Done:
    def poll(self):
        return 0
