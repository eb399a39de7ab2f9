"""What a campaign is: its axes, random world and time series, the spec that holds them, and one run.

:func:`quadawc.campaign.parse.load_spec` makes a :class:`SweepSpec` from a sweep TOML
file (``docs/sweep.md``); :func:`quadawc.campaign.expand.expand` makes its
:class:`RunSpec` runs. Every error a spec can hold is a :class:`SweepError`.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

from quadawc.scenario.scenario import Scenario
from quadawc.scenario.random_worlds import GENERATORS, check_size

__all__ = ["SweepError", "Axis", "WorldSpec", "TimeSeriesSpec", "SweepSpec", "RunSpec", "campaign_size",
           "world_keywords", "check_world_size"]


class SweepError(ValueError):
    """A sweep that cannot run: the message names the spec file, the axis or field, and the run."""

    @classmethod
    def at(cls, source: str, where: str, message: str) -> "SweepError":
        """The error "SOURCE: WHERE: MESSAGE" of the key, axis or field ``where`` of the spec file ``source``."""
        return cls(f"{source}: {where}: {message}")


@dataclass(frozen=True)
class Axis:
    """One axis of a campaign.

    Attributes
    ----------
    index : int
        Position in the spec's ``[[axis]]`` list.
    fields : tuple of str
        Field paths (one, or several varied together).
    label : str
        Name for tables and figures.
    kind : {"grid", "random"}
        A grid axis is a dimension of the cartesian product; a random axis draws per run.
    values : tuple
        The grid's values (for several fields, one tuple per point).
    distribution : str or None
        For a random axis: a name of :data:`quadawc.campaign.distributions.DISTRIBUTIONS`.
    parameters : dict
        The distribution's parameters.
    relative : bool
        Values are factors on the base scenario's value of the field.
    names : tuple of str
        Optional names of a grid's values, recorded in the column ``<first field>:name``.
    """

    index: int
    fields: tuple[str, ...]
    label: str
    kind: str
    values: tuple = ()
    distribution: str | None = None
    parameters: dict = field(default_factory=dict, compare=False)
    relative: bool = False
    names: tuple[str, ...] = ()

    @property
    def where(self) -> str:
        """The axis in error messages: ``axis[0] (wind[0].magnitude_n)``."""
        return f"axis[{self.index}] ({', '.join(self.fields)})"


@dataclass(frozen=True)
class WorldSpec:
    """A random world per run: ``generator`` ("forest" or "rooms"), its ``parameters``, and
    ``mode`` "replace" (the base's obstacles are dropped) or "add"."""

    generator: str
    parameters: dict = field(default_factory=dict, compare=False)
    mode: str = "replace"


def world_keywords(generator: str) -> set[str]:
    """The parameters a ``[world]`` table (or a ``world.<name>`` axis) may give the world ``generator``."""
    signature = inspect.signature(GENERATORS[generator])
    return {name for name, p in signature.parameters.items() if p.kind is inspect.Parameter.KEYWORD_ONLY} - {
        "vehicle_radius_m"}


def check_world_size(parameters: dict, where: str) -> None:
    """Refuse world parameters that would generate more obstacles, or try more draws, than quadawc allows
    (:data:`quadawc.validate.LIMITS`).

    Checked before a generator runs (it builds every obstacle in memory); parameters that are
    not numbers are left to the generator, which names what it expects.
    """
    check_size(parameters, where, SweepError)


@dataclass(frozen=True)
class TimeSeriesSpec:
    """Which runs keep a decimated time series: ``runs`` (run ids) and every ``every``-th run,
    logged every ``log_every`` control steps, with ``columns`` (all of :data:`quadawc.COLUMNS` if empty)."""

    runs: tuple[int, ...] = ()
    every: int | None = None
    log_every: int = 10
    columns: tuple[str, ...] = ()

    def wants(self, run_id: int) -> bool:
        """Whether run ``run_id`` keeps its time series."""
        return run_id in self.runs or (self.every is not None and run_id % self.every == 0)


def campaign_size(axes: tuple[Axis, ...], repeats: int) -> int:
    """Number of runs of a campaign: the product of its grid axes' lengths times ``repeats``."""
    return math.prod(len(a.values) for a in axes if a.kind == "grid") * repeats


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A parsed sweep specification (see :func:`quadawc.campaign.parse.load_spec` and ``docs/sweep.md``).

    ``data`` is the parsed TOML and ``text`` the file's text (None for a spec given as a
    dict): a results folder keeps a copy of the spec made from them.
    """

    source: str
    name: str
    base: Scenario
    axes: tuple[Axis, ...] = ()
    seed: int = 0
    repeats: int = 1
    random_per: str = "replicate"
    world: WorldSpec | None = None
    timeseries: TimeSeriesSpec | None = None
    description: str = ""
    data: dict = field(default_factory=dict, repr=False)
    text: str | None = field(default=None, repr=False)

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        """The axes of the cartesian product, in spec order."""
        return tuple(a for a in self.axes if a.kind == "grid")

    @property
    def random_axes(self) -> tuple[Axis, ...]:
        """The axes drawn per run (or per replicate), in spec order."""
        return tuple(a for a in self.axes if a.kind == "random")

    @property
    def size(self) -> int:
        """Number of runs: the product of the grid axes' lengths times ``repeats``."""
        return campaign_size(self.axes, self.repeats)


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run of an expanded campaign.

    Attributes
    ----------
    run_id : int
        Index in the expanded campaign (stable for a given spec).
    key : str
        Hash of the run's whole scenario: a resumed sweep checks it against what is on disk.
    replicate : int
        Which of the spec's ``repeats`` this run is.
    parameters : dict
        Column name -> value for every swept quantity (vectors flattened).
    scenario : Scenario
    timeseries : bool
        Whether this run's time series is kept.
    """

    run_id: int
    key: str
    replicate: int
    parameters: dict
    scenario: Scenario
    timeseries: bool = False
