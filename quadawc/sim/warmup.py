"""Cold starts on two cores: a helper process compiles part of the kernel's callees.

Numba compiles on one core (under one lock per process). The closed loop
(:func:`quadawc.sim.kernel.run_kernel`) compiles its callees as it types them. The first
time a family's kernel is needed and it is not in the cache yet, :func:`before_first_run`
splits that work between two processes:

* a helper (``python -m quadawc.sim.warmup leaves``) compiles, into the cache, the callees
  every family shares (the compiled stages of :mod:`quadawc.sim.stages`, the static AWC's
  readings, the wind tabulation), with the kernel's argument types
  (:func:`leaf_calls`);
* meanwhile this process compiles the family's largest function, which the kernel
  reaches late (:data:`FAMILIES`: the static AWC's loop solver, or the PX4 and
  Betaflight allocators), then the kernel itself, which loads the helper's functions
  from the cache instead of compiling them.

If the helper is late, or its types do not match, the kernel compiles the function
itself: the answer is the same either way, only the time differs. A helper that imported
another source than the process that started it (the package was edited in between, so
the cache key changed) compiles nothing: no one would read what it compiled. A marker
file in the cache folder records that a family's kernel has been compiled, so that warm
starts spawn nothing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from quadawc._jit import CACHE_DIR, SOURCE_DIGEST
from quadawc.control.awc import solve_static_awc_loop
from quadawc.strategies.dispatch import WORK_SIZE, FlightStackFamily, PaperFamily, allocate_flight_stack
from quadawc.model.vehicle import Vehicle

__all__ = ["before_first_run", "after_first_run", "allocate_arguments", "leaf_calls", "helper_command",
           "helper_environment", "FAMILIES", "PARENT_SOURCE"]

#: The families by name, with the largest compiled function their kernel calls (not inlined):
#: the static AWC's loop solver, and the flight-stack allocators.
FAMILIES = {"paper": (PaperFamily, solve_static_awc_loop), "flight-stack": (FlightStackFamily, allocate_flight_stack)}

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
    four = (0.0, 0.0, 0.0, 0.0)  # the kernel passes vectors as tuples
    if name == "flight-stack":
        # allocate_flight_stack(code, variant, nominal, vehicle, work)
        return (0, 0, four, vehicle, np.zeros(WORK_SIZE))
    # solve_static_awc_loop(nominal, gains, loop matrix, vehicle, lower, upper, guess)
    guess = tuple(np.zeros(4, dtype=np.int64))
    return (four, four, (four, four, four, four), vehicle, four, four, guess)


def helper_command() -> list[str]:
    """The helper's command line: ``python -P -m quadawc.sim.warmup leaves``.

    ``-P``: not the current folder first on the path, where ``-m`` would put it. A checkout
    of quadawc in the current folder would otherwise be what the helper imports, and
    Numba keys its cache by the source file's path: the helper would compile into
    another folder of the cache than the one the kernel reads.
    """
    return [sys.executable, "-P", "-m", "quadawc.sim.warmup", "leaves"]


#: The environment variable that carries the hash of this process's source to its helper.
PARENT_SOURCE = "QUADAWC_PARENT_SOURCE"


def helper_environment() -> dict:
    """This environment, with the folder this process imported quadawc from first on ``PYTHONPATH``.

    :data:`PARENT_SOURCE` holds the hash of the source this process imported (its cache key).
    """
    root = str(Path(__file__).parents[2])  # the folder that holds the package quadawc
    path = os.environ.get("PYTHONPATH")
    return dict(os.environ, PYTHONPATH=root if not path else root + os.pathsep + path,
                **{PARENT_SOURCE: SOURCE_DIGEST})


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
            _helpers.append(subprocess.Popen(helper_command(), env=helper_environment(),
                                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        except OSError:  # no process to spare: this process compiles everything itself
            pass
        # Meanwhile this process compiles the family's largest function, which the kernel
        # reaches late; then the kernel, which finds the helper's callees in the cache.
        FAMILIES[name][1](*allocate_arguments(name))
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


def leaf_calls() -> list:
    """(function, arguments) for the kernel's compiled callees that every family shares, with the kernel's types.

    The compiled (not inlined) stages of :mod:`quadawc.sim.stages`, the workspace, the static
    AWC's readings and the wind tabulation, called on the arrays of a real
    :class:`~quadawc.sim.kernel.Workspace` (their values do not matter).
    The kernel reaches these as it compiles; the helper compiles them meanwhile.
    """
    from quadawc.control.awc import static_awc
    from quadawc.control.guidance import repulsive_velocity
    from quadawc.model.sensor import scan
    from quadawc.model.wind import tabulate_wind
    from quadawc.scenario.paper import paper
    from quadawc.sim import stages
    from quadawc.model.actuators import reachable_squared_speeds
    from quadawc.sim.kernel import WIND_BLOCK, finish_metrics, start_metrics, new_workspace
    from quadawc.sim.layout import N_COLUMNS, N_METRICS
    from quadawc.strategies.dynamic import lost_wrench
    from quadawc.sim.pack import pack

    (initial, destination, vehicle, gains, guidance, directions, world, wind_table, wind_series, settings,
     _) = pack(paper(3, duration_s=0.01), 1)
    workspace_args = (initial, directions.shape[1], settings.substeps, settings.seed, vehicle)
    w = new_workspace(*workspace_args)
    h, zero, four = settings.control_step, np.int64(0), (0.0, 0.0, 0.0, 0.0)
    repulsive, attractive, commanded_velocity = w.velocities
    return [  # in the order the kernel reaches them
        (new_workspace, workspace_args),
        (scan, (w.position, w.rotation, directions, settings.rays_per_azimuth, settings.sensor_range,
                settings.noise_std, world, w.rng, w.scan_work, w.scan_body)),
        (stages.sense, (zero, w.scan_body, w.position, w.rotation, w.points)),
        (repulsive_velocity, (w.points, zero, w.position, w.rotation, guidance, repulsive)),
        (stages.guide, (repulsive, w.position, destination, guidance, attractive, commanded_velocity)),
        # The static AWC's other readings (box, delayed, open loops).
        (static_awc, (four, four, (four, four, four, four), vehicle, four, four, four, four, True, zero, zero, four,
                      (zero,) * 4)),
        (tabulate_wind, (zero, h, settings.substeps, wind_table, wind_series, w.wind_block)),
        (lost_wrench.quad, (four, four, four, vehicle, four, four, True)),  # the quad-X's bodies (by_vehicle)
        (reachable_squared_speeds.quad, (four, vehicle, h)),
        (start_metrics, (np.zeros(N_METRICS),)),
        (finish_metrics, (np.zeros(N_METRICS), zero, 0.0, 0.0, 0.0, zero, h)),
        (stages.log_row, (np.zeros((1, N_COLUMNS)), zero, 0.0, w.state, w.wrenches, w.parts, 0.0, w.squared,
                          w.filter_state, w.desired, w.velocities, zero, zero, w.wind, 0.0, 0.0)),
    ]


def main(argv: list[str] | None = None) -> int:
    """``leaves``: compile the kernel's shared callees; a family name: compile its function in :data:`FAMILIES`."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0] not in (*FAMILIES, "leaves"):
        print(f"usage: python -m quadawc.sim.warmup {{{','.join((*FAMILIES, 'leaves'))}}}", file=sys.stderr)
        return 2
    if os.environ.get(PARENT_SOURCE, SOURCE_DIGEST) != SOURCE_DIGEST:
        return 0  # another source than the parent's: what it compiled would be read by no one
    if argv[0] == "leaves":
        for function, args in leaf_calls():
            function(*args)
    else:
        FAMILIES[argv[0]][1](*allocate_arguments(argv[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
