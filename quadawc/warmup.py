"""Cold starts on two cores: a second process compiles the largest function of a family's kernel.

Numba compiles on one core (under one lock per process). The closed loop
(:func:`quadawc.simulator.run_kernel`) compiles its callees as it types them; the largest
of them for a strategy family (:mod:`quadawc.strategies.dispatch`: the static AWC's exact
loop solver :func:`quadawc.awc.solve_static_awc_into`, or the PX4 and Betaflight allocators), depends on
nothing the kernel compiles before it. So the first time a family's kernel is needed and
its compiled code is not in the cache yet, :func:`before_first_run` starts a helper
process (``python -m quadawc.warmup FAMILY``) that compiles that function into the cache
with the kernel's argument types, while this process compiles the rest of the kernel;
when this process gets to the call, it loads the function from the cache instead of
compiling it (or compiles it itself, if the helper is not done: the answer is the same
either way, only the time differs).

A marker file in the cache folder records that a family's kernel has been compiled, so
that warm starts spawn nothing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np

from ._jit import CACHE_DIR
from .awc import solve_static_awc_into
from .strategies.dispatch import WORK_SIZE, FlightStackFamily, PaperFamily, allocate_flight_stack
from .vehicle import Vehicle

__all__ = ["before_first_run", "after_first_run", "allocate_arguments", "FAMILIES"]

#: The families by name, with the largest compiled function their kernel calls (not inlined):
#: the static AWC's loop solver, and the flight-stack allocators.
FAMILIES = {"paper": (PaperFamily, solve_static_awc_into), "flight-stack": (FlightStackFamily, allocate_flight_stack)}

_lock = threading.Lock()
_seen: set[str] = set()
_helpers: list[subprocess.Popen] = []


def _name(strategy) -> str:
    return "flight-stack" if isinstance(strategy, FlightStackFamily) else "paper"


def _marker(name: str):
    return CACHE_DIR / f"kernel-{name}.compiled"


def allocate_arguments(name: str) -> tuple:
    """Arguments with the types the kernel passes to family ``name``'s function in :data:`FAMILIES`."""
    vehicle = Vehicle().params()
    nominal, change, squared = np.zeros(4), np.zeros(4), np.zeros(4)
    work = np.zeros(WORK_SIZE)
    if name == "flight-stack":
        return (0, 0, nominal, vehicle, work, change, squared)
    # solve_static_awc_into(nominal, gains, loop matrix, vehicle, lower, upper, work, status, out)
    return (nominal, np.ones(4), np.zeros((4, 4)), vehicle, np.zeros(4), np.ones(4), work,
            np.zeros(8, dtype=np.int64), change)


def before_first_run(strategy) -> bool:
    """Start the helper for ``strategy``'s family if its kernel is not compiled yet.

    Returns True the first time it is called for the family in this process (the caller
    then calls :func:`after_first_run` once the kernel has run), False after that.
    """
    name = _name(strategy)
    with _lock:
        if name in _seen:
            return False
        _seen.add(name)
        if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0") or _marker(name).exists():
            return True
        try:
            _helpers.append(subprocess.Popen([sys.executable, "-m", "quadawc.warmup", name],
                                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        except OSError:  # no process to spare: this process compiles everything itself
            pass
    return True


def after_first_run(strategy) -> None:
    """Record that ``strategy``'s family kernel is compiled (in the cache from now on)."""
    marker = _marker(_name(strategy))
    if not marker.exists():
        try:
            CACHE_DIR.mkdir(parents=True, exist_ok=True)
            marker.touch()
        except OSError:
            pass
    for helper in list(_helpers):
        if helper.poll() is not None:
            _helpers.remove(helper)


def main(argv: list[str] | None = None) -> int:
    """Compile family ``argv[0]``'s allocation function into the cache."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0] not in FAMILIES:
        print(f"usage: python -m quadawc.warmup {{{','.join(FAMILIES)}}}", file=sys.stderr)
        return 2
    FAMILIES[argv[0]][1](*allocate_arguments(argv[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
