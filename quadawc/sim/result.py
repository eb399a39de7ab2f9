"""The outcome of one flight: why it ended, its summary metrics and its time series."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadawc.scenario.scenario import Scenario
from quadawc.sim.layout import COLUMNS, LOG_COLUMNS, M_TERMINATION, METRICS, N_LOG_COLUMNS, Termination, kept_columns

__all__ = ["Result"]


@dataclass(frozen=True, eq=False)
class Result:
    """The outcome of one flight.

    Attributes
    ----------
    scenario : Scenario
    termination : Termination
    duration_s : float
        Simulated time until the run ended (s).
    path_length_m : float
        Length of the path flown until the run ended (m).
    data : ndarray, shape (n_samples, len(columns))
        Logged time series, SI units (see :data:`COLUMNS`); no rows when the run was
        made with ``log="summary"``.
    metrics : dict
        The kernel's summary metrics (:data:`METRICS`), computed at every control step
        whatever was logged.
    columns : tuple of str
    """

    scenario: Scenario
    termination: Termination
    duration_s: float
    path_length_m: float
    data: np.ndarray = field(repr=False)
    metrics: dict = field(repr=False, default_factory=dict)
    columns: tuple[str, ...] = COLUMNS

    @classmethod
    def from_kernel(cls, scenario: Scenario, metrics: np.ndarray, data: np.ndarray, running: bool = False) -> "Result":
        """The result of the kernel's ``metrics`` and time series ``data`` (:data:`COLUMNS`, or :data:`LOG_COLUMNS`).

        Of :data:`LOG_COLUMNS` (a vehicle of another rotor layout) the columns of rotors it
        does not have are left out; ``running``: a flight not yet ended, whose
        ``termination`` is None.
        """
        values = {name: float(metrics[i]) for i, name in enumerate(METRICS)}
        keep = kept_columns(scenario.vehicle.rotors) if data.shape[1] == N_LOG_COLUMNS else list(range(len(COLUMNS)))
        names = LOG_COLUMNS if data.shape[1] == N_LOG_COLUMNS else COLUMNS
        return cls(
            scenario=scenario,
            termination=None if running else Termination(int(metrics[M_TERMINATION])),
            duration_s=values["duration_s"],
            path_length_m=values["path_length_m"],
            data=data[:, keep] if len(keep) < data.shape[1] else data,
            metrics=values,
            columns=tuple(names[i] for i in keep),
        )

    def column(self, name: str) -> np.ndarray:
        """One logged series by name (see :data:`COLUMNS`)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {', '.join(self.columns)}") from None

    def columns_of(self, *names: str) -> np.ndarray:
        """Several series, shape (n_samples, len(names))."""
        return np.stack([self.column(n) for n in names], axis=1)

    @property
    def time(self) -> np.ndarray:
        return self.column("time")

    @property
    def positions(self) -> np.ndarray:
        """Positions in I (m), shape (n_samples, 3)."""
        return self.columns_of("x", "y", "z")

    @property
    def reached(self) -> bool:
        return self.termination is Termination.REACHED

    @property
    def final_distance_m(self) -> float:
        """Distance to the destination at the end of the run (m)."""
        return self.metrics["final_distance_m"]

    @property
    def max_commanded_propeller_speed_rad_s(self) -> float:
        """Largest commanded propeller speed, before saturation (rad/s)."""
        return self.metrics["max_commanded_propeller_speed_rad_s"]

    @property
    def max_delivered_propeller_speed_rad_s(self) -> float:
        """Largest propeller speed the vehicle received (rad/s)."""
        return self.metrics["max_delivered_propeller_speed_rad_s"]

    @property
    def max_awc_residual(self) -> float:
        """Largest residual of the AWC algebraic loop over the run (N, N m)."""
        return self.metrics["max_awc_residual"]

    def summary(self) -> dict:
        """Headline numbers as a JSON-ready dict (non-finite numbers become None)."""
        values = {"termination": self.termination.label}
        for name in METRICS:
            if name not in ("termination", "rows"):
                value = self.metrics[name]
                values[name] = value if math.isfinite(value) else None
        return values

    def to_dataframe(self):
        """The time series as a :class:`pandas.DataFrame`, one column per logged signal."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=list(self.columns))

    def save(self, path: str | Path) -> Path:
        """Write the time series as CSV (``.csv``) or Parquet (``.parquet``)."""
        path = Path(path)
        frame = self.to_dataframe()
        if path.suffix == ".csv":
            frame.to_csv(path, index=False)
        elif path.suffix == ".parquet":
            frame.to_parquet(path, index=False)
        else:
            raise ValueError(f"{path}: expected a .csv or .parquet file name")
        return path
