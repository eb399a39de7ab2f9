"""The entry points: :func:`simulate` for one flight, :func:`simulate_batch` for many.

Both pack their scenarios into stacked arrays (ragged data — sensor rays, obstacles, wind
models, time series — concatenated with offsets) and fly them with
:func:`run_batch_kernel`, a ``numba.prange`` loop over :func:`quadawc.simulator.run_kernel`.
A single flight is a batch of one: one compiled code path, so that a batched run equals
the loop of single runs bit for bit, and a flight that diverges or collides ends alone.
"""

from __future__ import annotations

import math
import os
from typing import Callable, Sequence

import numba
import numpy as np

from ._jit import parallel_jit
from .control import ControlParams
from .guidance import GuidanceParams
from .scenario import Scenario
from .simulator import (
    M_ROWS,
    N_COLUMNS,
    N_METRICS,
    Result,
    SimulationParams,
    _log_rows,
    _resolve_log,
    pack,
    run_kernel,
)
from .vehicle import vehicle_from_row

__all__ = ["simulate", "simulate_batch", "run_batch_kernel", "pack_batch"]


def _offsets(lengths) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)


def pack_batch(scenarios: Sequence[Scenario], log) -> dict:
    """Stacked kernel inputs for ``scenarios`` with the ``log`` choice of :func:`simulate_batch`."""
    packed = []
    log_rows = []
    for scenario in scenarios:
        log_every, logging = _resolve_log(scenario, log)
        args = pack(scenario, log_every)
        packed.append(args)
        log_rows.append(_log_rows(args[-1], logging))
    initial, destination, vehicle, gains, guidance, directions, world, wind, wind_series, settings = zip(*packed)
    return {
        "initial": np.stack(initial),
        "destination": np.stack(destination),
        "vehicle": np.array([tuple(v) for v in vehicle], dtype=float),
        "k_omega": np.stack([g.k_omega for g in gains]),
        "k_a": np.stack([g.k_a for g in gains]),
        "gain_scalars": np.array([[g.k_w, g.k_aw_thrust, g.k_u, g.k_v, g.differentiator_gain] for g in gains]),
        "dynamic_rates": np.stack([g.dynamic_rates for g in gains]),
        "k_gamma": np.stack([g.k_gamma for g in gains]),
        "guidance_scalars": np.array([tuple(g)[:9] for g in guidance], dtype=float),
        "filter_transition": np.stack([g.filter_transition for g in guidance]),
        "filter_input": np.stack([g.filter_input for g in guidance]),
        "directions": np.ascontiguousarray(np.concatenate(directions)),
        "direction_offsets": _offsets([len(d) for d in directions]),
        "world": np.concatenate(world).reshape(-1, 8),
        "world_offsets": _offsets([len(w) for w in world]),
        "wind": np.concatenate(wind).reshape(-1, 8),
        "wind_offsets": _offsets([len(w) for w in wind]),
        "wind_series": np.ascontiguousarray(np.concatenate(wind_series).reshape(-1, 3)),
        "wind_series_offsets": _offsets([len(w) for w in wind_series]),
        "settings": np.array([tuple(float(v) for v in s) for s in settings]),
        "log_offsets": _offsets(log_rows),
    }


@parallel_jit
def run_batch_kernel(initial, destination, vehicle, k_omega, k_a, gain_scalars, dynamic_rates, k_gamma,
                     guidance_scalars,
                     filter_transition, filter_input, directions, direction_offsets, world, world_offsets, wind,
                     wind_offsets, wind_series, wind_series_offsets, settings, log_offsets, logs, metrics):
    """Fly every row of the stacked inputs in parallel (see :func:`pack_batch`).

    Each flight gets private copies of its rows: a view shares its parent's reference
    count, and the kernel's calls would otherwise increment and decrement that one count
    from every thread at every step (a cache line bouncing between cores).
    """
    for i in numba.prange(initial.shape[0]):
        g = gain_scalars[i]
        gains = ControlParams(k_omega[i].copy(), k_a[i].copy(), g[0], g[1], k_gamma[i].copy(), g[2], g[3], g[4],
                              dynamic_rates[i].copy())
        q = guidance_scalars[i]
        guidance = GuidanceParams(q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], filter_transition[i].copy(),
                                  filter_input[i].copy())
        s = settings[i]
        run_settings = SimulationParams(s[0], int(s[1]), int(s[2]), int(s[3]), int(s[4]), s[5], int(s[6]),
                                        s[7] != 0.0, int(s[8]), int(s[9]), s[10], s[11], int(s[12]))
        run_kernel(
            initial[i], destination[i], vehicle_from_row(vehicle[i]), gains, guidance,
            directions[direction_offsets[i]:direction_offsets[i + 1]],
            world[world_offsets[i]:world_offsets[i + 1]], wind[wind_offsets[i]:wind_offsets[i + 1]],
            wind_series[wind_series_offsets[i]:wind_series_offsets[i + 1]], run_settings,
            logs[log_offsets[i]:log_offsets[i + 1]], metrics[i],
        )


def simulate_batch(
    scenarios: Sequence[Scenario],
    *,
    log="summary",
    workers: int | None = None,
    chunk_size: int = 512,
    progress: Callable[[int, int], None] | None = None,
) -> list[Result]:
    """Fly many independent scenarios at once, on all cores; results in the given order.

    Parameters
    ----------
    scenarios : sequence of Scenario
        They may differ in anything (vehicle, gains, wind, world, sensor, strategy, duration).
    log : {"summary", "full"} or int or None
        "summary" (default) keeps only each run's summary metrics, so that 10,000 flights
        fit in little memory; "full" every control step; an integer k every k-th step;
        None each scenario's own ``log_every``.
    workers : int, optional
        Threads to use (default: all cores).
    chunk_size : int
        Scenarios per kernel call; ``progress(done, total)`` is called after each.

    Returns
    -------
    list of Result
        ``simulate_batch(s)[i]`` equals ``simulate(s[i], log=...)``.
    """
    scenarios = list(scenarios)
    for i, scenario in enumerate(scenarios):
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenarios[{i}]: expected a Scenario, got {type(scenario).__name__}")
    if chunk_size < 1:
        raise ValueError(f"chunk_size: must be a positive integer, got {chunk_size!r}")
    threads_before = numba.get_num_threads()
    if workers is not None:
        if not 1 <= workers <= numba.config.NUMBA_NUM_THREADS:
            raise ValueError(f"workers: expected 1..{numba.config.NUMBA_NUM_THREADS}, got {workers!r}")
        numba.set_num_threads(workers)
    chunk_before = numba.get_parallel_chunksize()
    numba.set_parallel_chunksize(1)  # flights end at different times: hand them out one by one
    results: list[Result] = []
    try:
        for start in range(0, len(scenarios), chunk_size):
            chunk = scenarios[start:start + chunk_size]
            inputs = pack_batch(chunk, log)
            logs = np.full((int(inputs["log_offsets"][-1]), N_COLUMNS), np.nan)
            metrics = np.empty((len(chunk), N_METRICS))
            run_batch_kernel(*inputs.values(), logs, metrics)
            offsets = inputs["log_offsets"]
            for i, scenario in enumerate(chunk):
                rows = int(metrics[i, M_ROWS])
                data = logs[offsets[i]:offsets[i] + rows].copy()
                results.append(Result.from_kernel(scenario, metrics[i], data))
            if progress is not None:
                progress(len(results), len(scenarios))
    finally:
        numba.set_num_threads(threads_before)
        numba.set_parallel_chunksize(chunk_before)
    return results


def simulate(scenario: Scenario, *, log=None) -> Result:
    """Fly ``scenario`` and return its :class:`~quadawc.simulator.Result`.

    Parameters
    ----------
    scenario : Scenario
    log : {None, "full", "summary"} or int, optional
        What to keep of the time series: the scenario's ``log_every`` (None), every control
        step ("full"), every k-th step (an integer), or only the summary metrics ("summary").

    The run ends on arrival, collision, tip-over, divergence or at the scenario's duration;
    the result says which, and holds the time series up to that moment.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    return simulate_batch([scenario], log=log, workers=1)[0]
