"""The entry points: :func:`simulate` for one flight, :func:`simulate_batch` for many.

Both pack each scenario into the compiled kernel's arguments
(:func:`quadawc.sim.pack.pack`) and fly it with :func:`quadawc.sim.kernel.run_schedule`,
which releases the GIL: a batch runs its flights on a pool of Python threads, one per
core, which take the next flight as they free up (flights end at different times). A
single flight and a batched one go through the same compiled function, so a batched run
equals the loop of single runs bit for bit, and a flight that diverges or collides ends
alone. Each flight's arrays are its own, so no reference count is shared between threads.

Flights of a batch that can share SIMD lanes (:func:`quadawc.sim.lanes.lane_key`) fly
four at a time in one thread (:func:`quadawc.sim.lanes.fly_lanes`), through the same
stage functions compiled for lanes, and equal their flights alone bit for bit too.
"""

from __future__ import annotations

import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np

from quadawc.scenario.scenario import Scenario
from quadawc.validate import LIMITS, integer, within
from quadawc.sim.kernel import run_schedule
from quadawc.sim.lanes import WIDTH, fly_group, lane_key
from quadawc.sim.layout import M_RESIDUAL, M_ROWS, N_METRICS
from quadawc.sim.pack import (check_log_budget, flies_quad_x, log_bytes, log_rows, log_width, pack, resolve_log,
                              vehicle_schedule)
from quadawc.sim.result import Result

__all__ = ["simulate", "simulate_batch", "AwcResidualWarning"]


class AwcResidualWarning(RuntimeWarning):
    """A flight whose exact AWC loop was not solved to :attr:`quadawc.validate.Limits.awc_residual_n`."""


def warn_unsolved_loop(scenario: Scenario, residual: float, stacklevel: int = 2) -> None:
    """Warn (:class:`AwcResidualWarning`) if ``scenario``'s exact AWC loop was solved only to ``residual`` (N, N m),
    more than :attr:`quadawc.validate.Limits.awc_residual_n`."""
    if (scenario.saturation and scenario.awc_loop == "exact" and scenario.strategy.startswith("paper-static")
            and not residual <= LIMITS.awc_residual_n):
        warnings.warn(f"{scenario.name}: the AWC's algebraic loop was solved to {residual:.3g} N only "
                      f"(more than {LIMITS.awc_residual_n:g} N): the run's AWC terms are not the loop's solution",
                      AwcResidualWarning, stacklevel=stacklevel)


def _fly(scenario: Scenario, log, packed=None) -> Result:
    """Pack (unless ``packed`` holds :func:`~quadawc.sim.pack.pack`'s), fly and wrap up one scenario.

    ``log`` as in :func:`simulate_batch`.
    """
    log_every, logging = resolve_log(scenario, log)
    check_log_budget(scenario, log)
    args = packed or pack(scenario, log_every)  # ..., settings, strategy family
    settings = args[-2]
    data = np.full((log_rows(settings, logging), log_width(scenario)), np.nan)
    metrics = np.empty(N_METRICS)
    from quadawc.sim import warmup  # here, not at the top: python -m quadawc.sim.warmup then runs it fresh as __main__

    # The warm-up helper compiles the quad-X's kernel; another layout, or a motor failure, compiles its own here.
    first = flies_quad_x(scenario) and warmup.before_first_run(args[-1])
    run_schedule(args[0], args[1], vehicle_schedule(scenario), *args[3:], data, metrics)
    if first:
        warmup.after_first_run(args[-1])
    warn_unsolved_loop(scenario, metrics[M_RESIDUAL], stacklevel=4)
    rows = int(metrics[M_ROWS])
    # A flight that ended early keeps only the rows it wrote, not the room for its duration.
    data = data[:rows].copy() if rows < data.shape[0] else data
    return Result.from_kernel(scenario, metrics, data)


def _fly_lanes(scenarios: list[Scenario], packed: list) -> list[Result]:
    """Fly scenarios of one lane key together in SIMD lanes (:mod:`quadawc.sim.lanes`)."""
    metrics = fly_group(packed)
    results = []
    for scenario, row in zip(scenarios, metrics):
        warn_unsolved_loop(scenario, row[M_RESIDUAL], stacklevel=4)
        results.append(Result.from_kernel(scenario, row.copy(), np.empty((0, log_width(scenario)))))
    return results


#: The most flights one task flies in lanes: enough that a lane rarely idles while the
#: task's other flights fly, few enough that the tasks of a chunk keep every thread busy.
LANE_TASK = 8 * WIDTH


def _tasks(chunk: list[Scenario], log, lanes: bool, workers: int) -> list[tuple[list[int], list, bool]]:
    """The chunk's flights as tasks: (indices, packed, True) of flights flown in lanes, or ([i], [packed], False)
    of a flight alone (packed already, or [] where lanes are off).

    The flights of one :func:`quadawc.sim.lanes.lane_key` are split, in their order, into
    tasks of at most :data:`LANE_TASK` flights, at least one per worker when there are
    flights for it (WIDTH at least in each).
    """
    groups: dict = {}
    tasks: list[tuple[list[int], list, bool]] = []
    for i, scenario in enumerate(chunk):
        if not lanes:
            tasks.append(([i], [], False))
            continue
        log_every, logging = resolve_log(scenario, log)
        packed = pack(scenario, log_every)
        key = lane_key(scenario, packed, logging)
        if key is None:
            tasks.append(([i], [packed], False))  # flown alone, packed once
            continue
        group = groups.setdefault(key, ([], []))
        group[0].append(i)
        group[1].append(packed)
    for indices, packed in groups.values():
        share = -(-len(indices) // workers)  # the flights per worker, rounded up to whole lanes
        size = min(LANE_TASK, max(WIDTH, -(-share // WIDTH) * WIDTH))
        for start in range(0, len(indices), size):
            tasks.append((indices[start:start + size], packed[start:start + size], True))
    return tasks


def simulate_batch(
    scenarios: Sequence[Scenario],
    *,
    log="summary",
    workers: int | None = None,
    chunk_size: int = 512,
    progress: Callable[[int, int], None] | None = None,
    lanes: bool = True,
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
        Threads to use (default: one per core).
    chunk_size : int
        Scenarios between two calls of ``progress(done, total)``.
    lanes : bool
        Fly flights that can share SIMD lanes (:mod:`quadawc.sim.lanes`: the same vehicle,
        gains, guidance, sensor, settings and strategy; the paper's controller on a quad-X
        without motor dynamics; summary logging) four at a time in one thread, each lane
        equal bit for bit to the flight alone. False flies every flight alone.

    Returns
    -------
    list of Result
        ``simulate_batch(s)[i]`` equals ``simulate(s[i], log=...)``.
    """
    scenarios = list(scenarios)
    for i, scenario in enumerate(scenarios):
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenarios[{i}]: expected a Scenario, got {type(scenario).__name__}")
    integer("chunk_size", chunk_size, minimum=1)
    workers = (os.cpu_count() or 1) if workers is None else integer("workers", workers, minimum=1)
    if not scenarios:
        return []
    resolve_log(scenarios[0], log)  # a bad ``log`` fails before any flight
    within("log", sum(log_bytes(s, log) for s in scenarios), LIMITS.log_bytes_per_batch,
           f"bytes of time series for {len(scenarios)} flights", "log every k-th step or log='summary'")
    results: list[Result] = []
    threads = min(workers, len(scenarios))
    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="quadawc") if threads > 1 else None

    def run(task: tuple[list[int], list, bool]) -> list[Result]:
        indices, packed, in_lanes = task
        if in_lanes:
            return _fly_lanes([chunk[i] for i in indices], packed)
        return [_fly(chunk[indices[0]], log, packed[0] if packed else None)]

    try:
        for start in range(0, len(scenarios), chunk_size):
            chunk = scenarios[start:start + chunk_size]
            tasks = _tasks(chunk, log, lanes, threads)
            done: list[Result | None] = [None] * len(chunk)
            for (indices, _, _), flown in zip(tasks, map(run, tasks) if pool is None else pool.map(run, tasks)):
                for i, result in zip(indices, flown):
                    done[i] = result
            results.extend(done)
            if progress is not None:
                progress(len(results), len(scenarios))
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return results


def simulate(scenario: Scenario, *, log=None) -> Result:
    """Fly ``scenario`` and return its :class:`~quadawc.sim.result.Result`.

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
    return _fly(scenario, log)
