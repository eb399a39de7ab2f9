"""The row of a run: its identity, parameters and outcome, and the Parquet part of a batch of rows.

A row holds ``run_id``, ``run_key``, ``replicate``, ``strategy``, ``saturation`` and
``gust_magnitude_n``, then one column per swept quantity (vectors flattened, see
:class:`~quadawc.campaign.spec.RunSpec`), then :data:`RESULT_COLUMNS`. Every part of a
campaign has the same schema, so that ``pandas.read_parquet(OUT / "runs")`` reads them as one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from quadawc.sim.layout import COLUMNS, METRICS, Termination
from quadawc.campaign.spec import RunSpec, SweepSpec
from quadawc.campaign.store import FINGERPRINT_KEY, atomic_write_table, part_path, timeseries_path
from quadawc.scenario.scenario import Scenario
from quadawc.validate import is_number

__all__ = ["RESULT_COLUMNS", "PartWriter", "reached_count"]

#: Outcome columns of every row, after the run's identity and parameters (SI units).
RESULT_COLUMNS = (
    "termination",  # "reached", "collided", "tipped_over", "diverged", "timed_out"
    "reached",
    "duration_s",  # simulated time at the end of the run
    "time_to_destination_s",  # duration_s if reached, else NaN
    "path_length_m",
    "final_distance_m",
    "max_commanded_propeller_speed_rad_s",
    "max_delivered_propeller_speed_rad_s",
    "max_awc_residual",
    "min_clearance_m",
    "time_saturated_s",
    "max_tilt_rad",
    "timeseries",  # whether OUT/timeseries/run-<run_id>.parquet holds this run's time series
)
_METRIC_INDEX = {name: i for i, name in enumerate(METRICS)}
_FLOAT_RESULTS = tuple(c for c in RESULT_COLUMNS if c not in ("termination", "reached", "timeseries"))
_IDENTITY = ("run_id", "run_key", "replicate", "strategy", "saturation", "gust_magnitude_n")


def reached_count(metrics: np.ndarray) -> int:
    """How many rows of a batch's ``metrics`` (n, len(METRICS)) reached the destination."""
    return int(np.sum(metrics[:, _METRIC_INDEX["termination"]] == int(Termination.REACHED)))


def _gust_magnitude(scenario: Scenario) -> float:
    """The largest ``magnitude_n`` of the scenario's wind models (N), 0 if none has one."""
    magnitudes = [float(m.magnitude_n) for m in scenario.wind if hasattr(m, "magnitude_n")]
    return max(magnitudes) if magnitudes else 0.0


def _unify(values: list) -> tuple[str, list]:
    """An Arrow type name for one column's values, and the values converted to it."""
    if all(isinstance(v, bool) for v in values):
        return "bool", values
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int64", values
    if all(is_number(v) for v in values):
        return "float64", [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return "string", values
    return "string", [v if isinstance(v, str) else repr(v) for v in values]


def _parameter_columns(runs: Sequence[RunSpec]) -> tuple[list[str], dict[str, str]]:
    """Parameter column names in first-seen order and their Arrow types."""
    names: dict[str, None] = {}
    for run in runs:
        for name in run.parameters:
            names.setdefault(name, None)
    types = {}
    for name in names:
        types[name] = _unify([run.parameters.get(name) for run in runs if name in run.parameters])[0]
    return list(names), types


class PartWriter:
    """Turns a batch's metrics into rows and writes them as one Parquet part (and its time series).

    Parameters
    ----------
    spec : SweepSpec
    runs : sequence of RunSpec
        Every run of the campaign: the schema holds a column for each of their parameters.
    out : Path
        The results folder.
    fingerprint : str, optional
        The campaign's fingerprint (:func:`quadawc.campaign.store.fingerprint`), written into
        the schema metadata of every file (key ``quadawc.fingerprint``), so that a part of
        another campaign is recognised when the rows are read.
    """

    def __init__(self, spec: SweepSpec, runs: Sequence[RunSpec], out: Path, fingerprint: str | None = None):
        import pyarrow as pa

        self.spec = spec
        self.out = out
        self.metadata = {} if fingerprint is None else {FINGERPRINT_KEY: fingerprint.encode()}
        names, self.types = _parameter_columns(runs)
        self.names = [n for n in names if n not in _IDENTITY]
        arrow = {"bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(), "string": pa.string()}
        fields = [pa.field("run_id", pa.int64()), pa.field("run_key", pa.string()),
                  pa.field("replicate", pa.int64()), pa.field("strategy", pa.string()),
                  pa.field("saturation", pa.bool_()), pa.field("gust_magnitude_n", pa.float64())]
        fields += [pa.field(n, arrow[self.types[n]]) for n in self.names]
        fields += [pa.field("termination", pa.string()), pa.field("reached", pa.bool_())]
        fields += [pa.field(n, pa.float64()) for n in _FLOAT_RESULTS]
        fields += [pa.field("timeseries", pa.bool_())]
        self.schema = pa.schema(fields, metadata=self.metadata or None)

    def write(self, batch: Sequence[RunSpec], metrics: np.ndarray, series: dict) -> None:
        """Write the part of ``batch`` (its first run names it) and the time series in ``series``.

        ``metrics`` has one row of :data:`quadawc.METRICS` per run; ``series`` maps an index
        of ``batch`` to that run's logged time series (rows of :data:`quadawc.COLUMNS`).
        """
        import pyarrow as pa

        if self.spec.timeseries is not None and series:
            self._write_series(batch, series)
        table = pa.Table.from_pydict(self._columns(batch, metrics), schema=self.schema)
        atomic_write_table(part_path(self.out, batch[0].run_id), table)

    def _write_series(self, batch: Sequence[RunSpec], series: dict) -> None:
        """One Parquet file per run of ``series``, with the spec's time-series columns."""
        import pandas as pd
        import pyarrow as pa

        wanted = list(self.spec.timeseries.columns) or list(COLUMNS)
        for i, data in series.items():
            path = timeseries_path(self.out, batch[i].run_id)
            path.parent.mkdir(exist_ok=True)
            frame = pd.DataFrame(data, columns=list(COLUMNS))[wanted]
            frame.insert(0, "run_id", batch[i].run_id)
            table = pa.Table.from_pandas(frame, preserve_index=False)
            atomic_write_table(path, table.replace_schema_metadata({**(table.schema.metadata or {}), **self.metadata}))

    def _columns(self, batch: Sequence[RunSpec], metrics: np.ndarray) -> dict[str, list]:
        """The batch's rows, column by column."""
        columns: dict[str, list] = {
            "run_id": [r.run_id for r in batch],
            "run_key": [r.key for r in batch],
            "replicate": [r.replicate for r in batch],
            "strategy": [r.scenario.strategy for r in batch],
            "saturation": [r.scenario.saturation for r in batch],
            "gust_magnitude_n": [_gust_magnitude(r.scenario) for r in batch],
        }
        for name in self.names:
            values = [r.parameters.get(name) for r in batch]
            kind = self.types[name]
            if kind == "float64":
                values = [None if v is None else float(v) for v in values]
            elif kind == "string":
                values = [v if v is None or isinstance(v, str) else repr(v) for v in values]
            columns[name] = values
        termination = metrics[:, _METRIC_INDEX["termination"]].astype(int)
        columns["termination"] = [Termination(int(t)).label for t in termination]
        reached = termination == int(Termination.REACHED)
        columns["reached"] = reached.tolist()
        for name in _FLOAT_RESULTS:
            if name == "time_to_destination_s":
                columns[name] = np.where(reached, metrics[:, _METRIC_INDEX["duration_s"]], np.nan)
            else:
                columns[name] = metrics[:, _METRIC_INDEX[name]]
        columns["timeseries"] = [r.timeseries for r in batch]
        return columns
