"""Flying a campaign: batches on this machine or on a Dask cluster, progress, and Ctrl-C between batches.

:func:`run_sweep` expands the spec (every scenario is built and checked before anything
is written), takes the results folder's lock, skips the runs already there, and flies
the others in batches with the compiled batch kernel: on this machine
(:func:`quadawc.simulate_batch` on all cores) or as one task per batch on a Dask cluster
(:mod:`quadawc.campaign.cluster`). Each finished batch becomes one Parquet part.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from quadawc.sim.layout import METRICS
from quadawc.campaign.cluster import close_dask, open_dask
from quadawc.campaign.expand import expand
from quadawc.campaign.parse import load_spec
from quadawc.campaign.rows import PartWriter, reached_count
from quadawc.campaign.spec import RunSpec, SweepError, SweepSpec
from quadawc.campaign.store import check_out, fingerprint, lock_results, resume
from quadawc.validate import LIMITS, choice, integer, number, shown, within

__all__ = ["DEFAULT_BATCH_SIZE", "SweepSummary", "SweepInterrupted", "run_sweep"]

#: Runs per batch, task and Parquet part, unless ``batch_size`` says otherwise.
DEFAULT_BATCH_SIZE = 512


@dataclass(frozen=True)
class SweepSummary:
    """What a call of :func:`run_sweep` did.

    Attributes
    ----------
    out : Path
    total_runs : int
        Runs in the campaign.
    skipped_runs : int
        Runs already on disk when the call began.
    simulated_runs : int
        Runs flown and written by this call.
    interrupted : bool
    wall_s : float
    executor : str
    parts_written : int
    """

    out: Path
    total_runs: int
    skipped_runs: int
    simulated_runs: int
    interrupted: bool
    wall_s: float
    executor: str
    parts_written: int

    @property
    def kept_runs(self) -> int:
        """Runs on disk after the call."""
        return self.skipped_runs + self.simulated_runs

    @property
    def complete(self) -> bool:
        """Whether every run of the campaign is on disk."""
        return self.kept_runs == self.total_runs

    def message(self) -> str:
        """One line for the user: what was flown where and how fast, or how to resume."""
        if self.interrupted:
            return (f"interrupted: {self.kept_runs} of {self.total_runs} runs are kept in {self.out / 'runs'}; "
                    "run the same command again to resume")
        rate = self.simulated_runs / self.wall_s if self.wall_s > 0 else float("nan")
        return (f"{self.total_runs} runs in {self.out / 'runs'} ({self.simulated_runs} flown now in "
                f"{self.wall_s:.1f} s, {rate:.0f} runs/s, on {self.executor}; {self.skipped_runs} already done)")


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep between batches; ``summary`` says how many runs are kept."""

    def __init__(self, summary: SweepSummary):
        super().__init__(summary.message())
        self.summary = summary


def simulate_items(scenarios: list, log_every: list, workers: int | None) -> tuple[np.ndarray, dict]:
    """Fly one batch: summary metrics (n, len(METRICS)), and time series for the runs with ``log_every``.

    This is the task a Dask worker runs, so it takes and returns plain data only.
    """
    from quadawc.sim.runner import simulate_batch

    metrics = np.empty((len(scenarios), len(METRICS)))
    series: dict[int, np.ndarray] = {}
    summary = [i for i, k in enumerate(log_every) if k is None]
    logged: dict[int, list[int]] = {}
    for i, k in enumerate(log_every):
        if k is not None:
            logged.setdefault(k, []).append(i)
    groups = [("summary", summary)] + list(logged.items())
    for log, indices in groups:
        if not indices:
            continue
        results = simulate_batch([scenarios[i] for i in indices], log=log, workers=workers,
                                 chunk_size=max(len(indices), 1))
        for i, result in zip(indices, results):
            metrics[i] = [result.metrics[name] for name in METRICS]
            if log != "summary":
                series[i] = result.data
    return metrics, series


def batch_items(batch: Sequence[RunSpec], spec: SweepSpec) -> tuple[list, list]:
    """The arguments of :func:`simulate_items` for ``batch``: its scenarios and each run's ``log_every``."""
    log = spec.timeseries.log_every if spec.timeseries is not None else None
    return [r.scenario for r in batch], [log if r.timeseries else None for r in batch]


class _Stop:
    """Ctrl-C as a request to stop between batches; a second Ctrl-C stops at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous = None
        self._installed = False

    def __enter__(self) -> "_Stop":
        try:
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._installed = True
        except ValueError:  # not the main thread: KeyboardInterrupt is caught instead
            pass
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print("\nquadawc sweep: stopping after the batches in flight (Ctrl-C again to stop now)",
              file=sys.stderr, flush=True)

    def __exit__(self, *exc) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)


class _Progress:
    """Counts the batches written, and shows them: a tqdm bar with the arrival rate, or ``report(done, total)``."""

    def __init__(self, progress: bool | Callable[[int, int], None], name: str, total: int, skipped: int):
        self.total = total
        self.skipped = skipped
        self.simulated = self.parts = self.reached = 0
        self.report = progress if callable(progress) else None
        self.bar = None
        if progress is True:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=skipped, unit="run", desc=f"sweep {name}", file=sys.stderr,
                            dynamic_ncols=True, mininterval=0.5, smoothing=0.1)

    def advance(self, batch: Sequence[RunSpec], metrics: np.ndarray) -> None:
        """Count one batch written, with its metrics."""
        self.simulated += len(batch)
        self.parts += 1
        self.reached += reached_count(metrics)
        if self.bar is not None:
            self.bar.update(len(batch))
            self.bar.set_postfix_str(f"reached {100.0 * self.reached / max(self.simulated, 1):.0f}%", refresh=False)
        elif self.report is not None:
            self.report(self.skipped + self.simulated, self.total)

    def close(self) -> None:
        """Close the bar, if one is shown."""
        if self.bar is not None:
            self.bar.close()


def _check_options(executor, dask_address, batch_size, workers, dask_timeout_s) -> None:
    """Refuse an option of :func:`run_sweep` out of its range, before the spec is read."""
    choice("executor", executor, ("local", "dask"), error=SweepError)
    if workers is not None:
        integer("workers", workers, minimum=1, error=SweepError)
    number("dask_timeout_s", dask_timeout_s, minimum=0.0, strict=True, error=SweepError)
    within("dask_timeout_s", dask_timeout_s, LIMITS.dask_timeout_s, "s", "give a few seconds", error=SweepError)
    if executor == "dask" and dask_address is not None and not str(dask_address).strip():
        raise SweepError("--dask: expected a scheduler address or 'local', got an empty string")
    integer("batch_size", batch_size, minimum=1, error=SweepError)


def _fly_local(batches: list, spec: SweepSpec, writer: PartWriter, progress: _Progress, stop: _Stop,
               workers: int | None) -> None:
    """The batches one after the other, each on all ``workers`` threads of this machine."""
    for batch in batches:
        if stop.requested:
            break
        metrics, series = simulate_items(*batch_items(batch, spec), workers)
        writer.write(batch, metrics, series)
        progress.advance(batch, metrics)


def _fly_dask(client, batches: list, spec: SweepSpec, writer: PartWriter, progress: _Progress, stop: _Stop,
              digest: str, where: str) -> None:
    """One task per batch (its key names the campaign's fingerprint); parts are written here, as tasks finish.

    A scheduler that goes away midway (killed, its machine lost) ends the flight with one
    :class:`SweepError` that says how many runs are kept (:func:`run_sweep` keeps Dask's
    own logging of the lost connection off the terminal).
    """
    from distributed import as_completed

    futures = {}
    try:
        for batch in batches:
            future = client.submit(simulate_items, *batch_items(batch, spec), 1, pure=False,
                                   key=f"quadawc-sweep-{digest[:12]}-{batch[0].run_id}")
            futures[future.key] = (future, batch)
        for future in as_completed([f for f, _ in futures.values()]):
            if stop.requested:
                break
            try:
                metrics, series = future.result()
            except Exception:
                if stop.requested:  # Ctrl-C in a terminal reaches the workers too
                    break
                raise
            batch = futures.pop(future.key)[1]
            writer.write(batch, metrics, series)
            progress.advance(batch, metrics)
    except (OSError, TimeoutError, concurrent.futures.CancelledError, asyncio.CancelledError) as error:
        if stop.requested:
            return
        kept = progress.skipped + progress.simulated
        raise SweepError(f"{where}: lost the scheduler midway ({type(error).__name__}: {shown(str(error), 120)}); "
                         f"{kept} of {progress.total} runs are kept: run the same command again to resume") from None
    for future, _ in futures.values():
        future.cancel()


def _batches(runs: Sequence[RunSpec], size: int) -> list[list[RunSpec]]:
    """``runs`` cut into batches of ``size`` (the last one shorter)."""
    return [list(runs[i:i + size]) for i in range(0, len(runs), size)]


def run_sweep(
    spec: SweepSpec | str | Path,
    out: str | Path,
    *,
    executor: str = "local",
    dask_address: str | None = None,
    batch_size: int = DEFAULT_BATCH_SIZE,
    workers: int | None = None,
    progress: bool | Callable[[int, int], None] = True,
    dask_timeout_s: float = 5.0,
) -> SweepSummary:
    """Fly a campaign into the results folder ``out``, skipping the runs already there.

    Parameters
    ----------
    spec : SweepSpec or path of a sweep TOML file
    out : path
        Results folder: ``campaign.json``, ``spec.toml`` (a copy), ``runs/part-*.parquet``
        (one per batch, each written atomically) and ``timeseries/run-*.parquet``.
    executor : {"local", "dask"}
        "local": :func:`quadawc.simulate_batch` on all cores of this machine; "dask": one
        task per batch on a Dask distributed cluster.
    dask_address : str, optional
        Scheduler address for "dask" (``tcp://host:8786``); None or "local" starts a
        ``LocalCluster`` on 127.0.0.1 with one single-threaded worker process per core.
    dask_timeout_s : float
        How long a scheduler at ``dask_address`` has to answer (s): a peer that is silent,
        speaks another protocol or refuses is reported in one line within it.
    batch_size : int
        Runs per batch (one kernel call, one task, one Parquet part).
    workers : int, optional
        Threads of the local executor, or worker processes of a LocalCluster.
    progress : bool or callable
        A progress bar on standard error (rate and ETA), or ``progress(done, total)``.

    Returns
    -------
    SweepSummary

    Raises
    ------
    SweepError
        For an invalid spec (nothing is written), an ``out`` that holds another campaign,
        or a Dask scheduler that cannot be reached.
    SweepInterrupted
        On Ctrl-C, after the batches in flight are written (or dropped); its ``summary``
        says how many runs are kept. Running the same call again resumes.
    """
    start_time = time.perf_counter()
    _check_options(executor, dask_address, batch_size, workers, dask_timeout_s)
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    out = Path(out)
    runs = expand(spec)  # every scenario is built and checked before anything is written
    digest = fingerprint(runs, spec)
    check_out(out, digest)

    client = cluster = None
    if executor == "dask":
        client, cluster = open_dask(dask_address, workers, dask_timeout_s)
    label = "this machine" if executor == "local" else (
        f"a Dask LocalCluster ({len(client.scheduler_info()['workers'])} workers)" if cluster is not None
        else f"Dask at {dask_address}")
    lock = counter = None
    interrupted = False
    # A scheduler lost midway is said in one line (SweepError): the client's own logging of its
    # reconnection attempts, which goes on until the client is closed, is kept off the terminal.
    client_log = logging.getLogger("distributed.client")
    client_level = client_log.level
    if executor == "dask":
        client_log.setLevel(logging.CRITICAL)
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = lock_results(out)
        pending = resume(out, spec, runs, digest)
        skipped = len(runs) - len(pending)
        writer = PartWriter(spec, runs, out, digest)
        batches = _batches(pending, batch_size)
        counter = _Progress(progress, spec.name, len(runs), skipped)
        with _Stop() as stop:
            try:
                if executor == "local":
                    _fly_local(batches, spec, writer, counter, stop, workers)
                else:
                    _fly_dask(client, batches, spec, writer, counter, stop, digest, f"--dask {dask_address or 'local'}")
                interrupted = stop.requested
            except KeyboardInterrupt:
                interrupted = True
    finally:
        if counter is not None:
            counter.close()
        close_dask(client, cluster)
        client_log.setLevel(client_level)
        if lock is not None:
            lock.close()
    summary = SweepSummary(out, len(runs), skipped, counter.simulated, interrupted, time.perf_counter() - start_time,
                           label, counter.parts)
    if interrupted:
        raise SweepInterrupted(summary)
    return summary
