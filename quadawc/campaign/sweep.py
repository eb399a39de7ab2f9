"""Monte Carlo campaigns: ``quadawc sweep`` over any scenario field, resumable, results in Parquet.

A sweep specification (TOML, see ``docs/sweep.md``) is a base scenario, fixed changes to
it (``[set]``), axes (``[[axis]]``: lists, grids and seeded random distributions over any
field of the :class:`~quadawc.scenario.scenario.Scenario`), a number of ``repeats`` and optionally a
random world generator (``[world]``, :mod:`quadawc.scenario.worlds`). :func:`expand` turns it into
one :class:`RunSpec` per flight, building every Scenario, so that an invalid spec fails
before any run starts, with a :class:`SweepError` that names the file, the axis, the
field and the run. :func:`run_sweep` flies the runs in batches with the compiled batch
kernel, on this machine (:func:`quadawc.simulate_batch` on all cores) or on a Dask
cluster, and writes each finished batch as one Parquet part, atomically; running it
again skips the runs already done. :func:`read_results` gives the dataset, one row per
run, sorted by ``run_id``.

Determinism: grid axes form a cartesian product (first axis slowest) times the
repeats; a random axis draws from ``numpy.random.default_rng([seed, 1, stream, i])``,
where ``stream`` is a hash of the field path and ``i`` the replicate index (or the run
index, with ``random_per = "run"``). Nothing depends on the executor, the batch size or
the order in which batches finish.
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import inspect
import itertools
import json
import math
import os
import re
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from quadawc import __version__
from quadawc.scenario.config import ConfigError, load_scenario, read_toml, scenario_from_dict
from quadawc.scenario.scenario import Scenario, paper_case
from quadawc.sim.kernel import COLUMNS, METRICS, Termination
from quadawc.validate import LIMITS, integer, number
from quadawc.scenario.worlds import GENERATORS, WorldError

__all__ = [
    "SweepError",
    "SweepInterrupted",
    "Axis",
    "WorldSpec",
    "TimeSeriesSpec",
    "SweepSpec",
    "RunSpec",
    "SweepSummary",
    "load_spec",
    "spec_from_dict",
    "expand",
    "run_sweep",
    "read_results",
    "read_campaign",
    "arrival_table",
    "DISTRIBUTIONS",
    "RESULT_COLUMNS",
]

DEFAULT_BATCH_SIZE = 512

#: Random distributions an axis may draw from, with their parameters.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "randint": ("low", "high"),
    "direction_xy": ("azimuth_deg",),
    "direction_3d": (),
}
_REQUIRED = {"uniform": ("low", "high"), "normal": ("mean", "std"), "choice": ("values",),
             "randint": ("low", "high"), "direction_xy": (), "direction_3d": ()}

#: Outcome columns of every row, after the run's identity and parameters (SI units).
RESULT_COLUMNS = (
    "termination",  # "reached", "collided", "tipped_over", "diverged", "timed_out"
    "reached",
    "duration_s",  # simulated time at the end of the run
    "time_to_destination_s",  # duration_s if reached, else NaN
    "path_length_m",
    "final_distance_m",
    "max_propeller_speed_rad_s",
    "max_delivered_propeller_speed_rad_s",
    "max_awc_residual",
    "min_clearance_m",
    "time_saturated_s",
    "max_tilt_rad",
    "timeseries",  # whether OUT/timeseries/run-<run_id>.parquet holds this run's time series
)
_METRIC_INDEX = {name: i for i, name in enumerate(METRICS)}
_FLOAT_RESULTS = tuple(c for c in RESULT_COLUMNS if c not in ("termination", "reached", "timeseries"))
_TOP_LEVEL = {"name", "description", "base", "case", "layout", "seed", "repeats", "random_per", "set", "axis",
              "world", "timeseries"}
_AXIS_KEYS = {"field", "fields", "label", "names", "values", "start", "stop", "num", "step", "distribution", "samples",
              "relative", *itertools.chain.from_iterable(DISTRIBUTIONS.values())}


class SweepError(ValueError):
    """A sweep that cannot run: the message names the spec file, the axis or field, and the run."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep between batches; ``summary`` says how many runs are kept."""

    def __init__(self, summary: "SweepSummary"):
        super().__init__(summary.message())
        self.summary = summary


# ----------------------------------------------------------------------------- field paths

_PATH = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")
_SEGMENT = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")


def _parse_path(path: str) -> tuple:
    """``"wind[0].magnitude_n"`` -> ``("wind", 0, "magnitude_n")``; raises ValueError if malformed."""
    if not isinstance(path, str) or not _PATH.fullmatch(path):
        raise ValueError(f"malformed field path {path!r}; expected names and [index]es such as "
                         "'vehicle.mass_kg' or 'wind[0].magnitude_n'")
    return tuple(int(index) if index else name for name, index in _SEGMENT.findall(path))


def _format_path(segments: Sequence) -> str:
    text = ""
    for s in segments:
        text += f"[{s}]" if isinstance(s, int) else (f".{s}" if text else s)
    return text


def _kind(value: Any) -> str:
    if dataclasses.is_dataclass(value):
        return type(value).__name__
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", tuple: "a tuple"}.get(
        type(value), type(value).__name__)


def _get(obj: Any, segments: Sequence, full: str) -> Any:
    """The value at ``segments`` of ``obj``; ValueError naming ``full`` if there is none."""
    for depth, s in enumerate(segments):
        where = _format_path(segments[:depth]) or "the scenario"
        if isinstance(s, int):
            if not isinstance(obj, tuple):
                raise ValueError(f"unknown field {full!r}: {where} is {_kind(obj)}, not a sequence")
            if s >= len(obj):
                raise ValueError(f"unknown field {full!r}: {where} has {len(obj)} item(s) in the base scenario")
            obj = obj[s]
        else:
            if not dataclasses.is_dataclass(obj):
                raise ValueError(f"unknown field {full!r}: {where} is {_kind(obj)}, which has no fields")
            names = [f.name for f in dataclasses.fields(obj)]
            if s not in names:
                raise ValueError(f"unknown field {full!r}: {type(obj).__name__} has no field {s!r}; "
                                 f"expected one of {', '.join(names)}")
            obj = getattr(obj, s)
    return obj


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays, and lists, as Python floats, ints and tuples."""
    if isinstance(value, np.ndarray):
        return tuple(_plain(v) for v in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(_plain(v) for v in value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _coerce(value: Any, current: Any) -> Any:
    """``value`` shaped like the field's ``current`` value: ints to floats, lists to tuples."""
    value = _plain(value)
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, tuple):
        if isinstance(current, tuple) and len(current) == len(value):
            return tuple(_coerce(v, c) for v, c in zip(value, current))
        return tuple(float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value)
    return value


class _FieldError(ValueError):
    def __init__(self, path: str, message: str, *, named: bool = False):
        super().__init__(message if named or not path else f"{path}: {message}")
        self.path = path


def _models(prefix: tuple, value: Any) -> Any:
    """Obstacle and wind tables (as in a scenario file) for ``obstacles``/``wind`` or one of their items."""
    from quadawc.scenario import config

    kinds = {"obstacles": config._OBSTACLES, "wind": config._WINDS}.get(prefix[0] if prefix else None)
    if kinds is None or len(prefix) > 2:
        return value
    items = [value] if len(prefix) == 2 else value
    if not isinstance(items, (list, tuple)) or not items or not all(isinstance(v, dict) for v in items):
        return value
    try:
        built = config._build_list(list(items), kinds, prefix[0])
    except ConfigError as error:
        message = str(error).replace(f"{prefix[0]}[0]", _format_path(prefix), 1) if len(prefix) == 2 else str(error)
        raise _FieldError(_format_path(prefix), message, named=True) from None
    return built[0] if len(prefix) == 2 else built


def _rebuild(obj: Any, changes: list[tuple[tuple, Any]], prefix: tuple = ()) -> Any:
    """``obj`` with every ``(segments, value)`` of ``changes`` applied, each level rebuilt once."""
    for segments, value in changes:
        if not segments:
            new = _coerce(_models(prefix, _plain(value)), obj)
            if dataclasses.is_dataclass(obj) and not dataclasses.is_dataclass(new):  # a model may replace a model
                raise _FieldError(_format_path(prefix), f"is a table of {type(obj).__name__} fields; set its fields "
                                                        f"(e.g. '{_format_path(prefix)}.<field>'), got {value!r}")
            return new
    groups: dict = {}
    for segments, value in changes:
        groups.setdefault(segments[0], []).append((segments[1:], value))
    if isinstance(obj, tuple):
        items = list(obj)
        for index, sub in groups.items():
            items[index] = _rebuild(items[index], sub, prefix + (index,))
        return tuple(items)
    kwargs = {name: _rebuild(getattr(obj, name), sub, prefix + (name,)) for name, sub in groups.items()}
    try:
        return dataclasses.replace(obj, **kwargs)
    except (ValueError, TypeError) as error:
        message = str(error)
        # The dataclass names its own field first ("mass_kg: ..."): prefix it with where it lives.
        head = message.split(":", 1)[0]
        names = {f.name for f in dataclasses.fields(obj)}
        if head in names:
            raise _FieldError(_format_path(prefix + (head,)), message.split(":", 1)[1].strip()) from None
        raise _FieldError(_format_path(prefix), message) from None


def _flatten(column: str, value: Any) -> list[tuple[str, Any]]:
    """Scalar columns for one parameter: a vector ``v`` of field ``f`` gives ``f[0]``, ``f[1]``, ...

    Obstacles and wind models (or tuples of them) give one column holding their repr.
    """
    if dataclasses.is_dataclass(value) or (isinstance(value, tuple) and any(
            dataclasses.is_dataclass(v) or isinstance(v, dict) for v in value)) or isinstance(value, dict) \
            or value == ():
        return [(column, repr(value))]
    if isinstance(value, tuple):
        out = []
        for i, item in enumerate(value):
            out.extend(_flatten(f"{column}[{i}]", item))
        return out
    return [(column, value)]


def _stream(name: str) -> int:
    return int.from_bytes(hashlib.blake2b(name.encode(), digest_size=4).digest(), "little")


# ----------------------------------------------------------------------------- the spec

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
        For a random axis: a name of :data:`DISTRIBUTIONS`.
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
        return f"axis[{self.index}] ({', '.join(self.fields)})"


@dataclass(frozen=True)
class WorldSpec:
    """A random world per run: ``generator`` ("forest" or "rooms"), its ``parameters``, and
    ``mode`` "replace" (the base's obstacles are dropped) or "add"."""

    generator: str
    parameters: dict = field(default_factory=dict, compare=False)
    mode: str = "replace"


@dataclass(frozen=True)
class TimeSeriesSpec:
    """Which runs keep a decimated time series: ``runs`` (run ids) and every ``every``-th run,
    logged every ``log_every`` control steps, with ``columns`` (all of :data:`quadawc.COLUMNS` if empty)."""

    runs: tuple[int, ...] = ()
    every: int | None = None
    log_every: int = 10
    columns: tuple[str, ...] = ()

    def wants(self, run_id: int) -> bool:
        return run_id in self.runs or (self.every is not None and run_id % self.every == 0)


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A parsed sweep specification (see :func:`load_spec` and ``docs/sweep.md``)."""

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
        return tuple(a for a in self.axes if a.kind == "grid")

    @property
    def random_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.kind == "random")

    @property
    def size(self) -> int:
        """Number of runs: the product of the grid axes' lengths times ``repeats``."""
        return math.prod(len(a.values) for a in self.grid_axes) * self.repeats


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


def _fail(source: str, where: str, message: str) -> SweepError:
    return SweepError(f"{source}: {where}: {message}")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _flatten_table(table: dict, prefix: str = "") -> dict:
    """``{"simulation": {"duration_s": 3}}`` (TOML dotted keys) -> ``{"simulation.duration_s": 3}``."""
    flat = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix and not key.startswith("[") else f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten_table(value, path))
        else:
            flat[path] = value
    return flat


def _base_scenario(data: dict, source: str, base_dir: Path) -> Scenario:
    base = data.get("base")
    if base is None:
        raise _fail(source, "base", 'required: "paper", a scenario file, or a [base] table')
    if base != "paper":
        for key in ("case", "layout"):
            if key in data:
                raise _fail(source, key, 'only with base = "paper"')
    try:
        if base == "paper":
            from quadawc.scenario.paper import paper

            case = data.get("case", 3)
            layout = data.get("layout", "default")
            try:
                paper_case(case)
            except ValueError as error:
                raise _fail(source, "case", str(error).removeprefix("case: ")) from None
            if not isinstance(layout, str):
                raise _fail(source, "layout", f"expected a string, got {layout!r}")
            try:
                return paper(case, layout=layout)
            except ValueError as error:
                raise _fail(source, "layout" if str(error).startswith("layout") else "base", str(error)) from None
        if isinstance(base, str):
            path = Path(base)
            if not path.is_absolute():
                path = base_dir / path
            return load_scenario(path)
        if isinstance(base, dict):
            return scenario_from_dict(base, f"{source} [base]")
    except ConfigError as error:
        raise SweepError(f"{source}: base: {error}") from None
    raise _fail(source, "base", f'expected "paper", a file name or a table, got {base!r}')


def _grid_values(table: dict, where: str, source: str) -> tuple:
    if "values" in table:
        for key in ("start", "stop", "num", "step"):
            if key in table:
                raise _fail(source, where, f"give values or start/stop/num (or step), not both ({key!r})")
        values = table["values"]
        if not isinstance(values, list) or not values:
            raise _fail(source, f"{where}.values", f"expected a non-empty array, got {values!r}")
        return tuple(_plain(v) for v in values)
    for key in ("start", "stop"):
        if key not in table:
            raise _fail(source, where, "needs values = [...], start/stop with num or step, or a distribution")
        if not _is_number(table[key]) or not math.isfinite(table[key]):
            raise _fail(source, f"{where}.{key}", f"expected a finite number, got {table[key]!r}")
    start, stop = table["start"], table["stop"]
    if ("num" in table) == ("step" in table):
        raise _fail(source, where, "a grid needs exactly one of num and step")
    if "num" in table:
        num = table["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise _fail(source, f"{where}.num", f"expected an integer >= 1, got {num!r}")
        if num > LIMITS.campaign_runs:
            raise _fail(source, f"{where}.num", f"{num} values, more than the {LIMITS.campaign_runs} runs a campaign "
                                                "may have")
        if num == 1:
            return (start,)
        if all(isinstance(v, int) for v in (start, stop)) and (stop - start) % (num - 1) == 0:
            return tuple(start + k * (stop - start) // (num - 1) for k in range(num))
        return tuple(float(v) for v in np.linspace(float(start), float(stop), num))
    step = table["step"]
    if not _is_number(step) or not math.isfinite(step) or step == 0 or (stop - start) * step < 0:
        raise _fail(source, f"{where}.step", f"expected a finite non-zero number towards stop, got {step!r}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > LIMITS.campaign_runs:
        raise _fail(source, f"{where}.step", f"gives {count:.3g} values, more than the {LIMITS.campaign_runs} runs a "
                                             "campaign may have")
    count = int(count)
    if all(isinstance(v, int) for v in (start, stop, step)):
        return tuple(start + k * step for k in range(count))
    return tuple(round(start + k * step, 12) for k in range(count))


def _check_distribution(name: str, params: dict, where: str, source: str, n_fields: int) -> None:
    if name not in DISTRIBUTIONS:
        raise _fail(source, f"{where}.distribution", f"expected one of {', '.join(DISTRIBUTIONS)}, got {name!r}")
    for key in _REQUIRED[name]:
        if key not in params:
            raise _fail(source, where, f"distribution {name!r} needs {key!r}")
    if n_fields > 1 and name != "choice":
        raise _fail(source, where, "several fields vary together only with values = [...] or distribution 'choice'")

    def numbers(key):
        value = params[key]
        array = np.asarray(value, dtype=object)
        flat = array.ravel().tolist() if array.ndim else [value]
        if not flat or not all(_is_number(v) and math.isfinite(v) for v in flat):
            raise _fail(source, f"{where}.{key}", f"expected a number or an array of numbers, got {value!r}")
        return np.asarray(value, dtype=float)

    if name == "uniform":
        low, high = numbers("low"), numbers("high")
        if np.any(low > high):
            raise _fail(source, f"{where}.high", f"must be >= low, got low={params['low']!r}, high={params['high']!r}")
        with np.errstate(over="ignore"):
            if not np.all(np.isfinite(high - low)):
                raise _fail(source, f"{where}.high", f"high - low must be a finite number, got low={params['low']!r}, "
                                                     f"high={params['high']!r}")
    elif name == "normal":
        numbers("mean")
        if np.any(numbers("std") < 0):
            raise _fail(source, f"{where}.std", f"must be >= 0, got {params['std']!r}")
        if "low" in params and "high" in params and np.any(numbers("low") > numbers("high")):
            raise _fail(source, f"{where}.high", "must be >= low")
        for key in ("low", "high"):
            if key in params:
                numbers(key)
    elif name == "randint":
        for key in ("low", "high"):
            if isinstance(params[key], bool) or not isinstance(params[key], int):
                raise _fail(source, f"{where}.{key}", f"expected an integer, got {params[key]!r}")
        if params["low"] > params["high"]:
            raise _fail(source, f"{where}.high", "must be >= low")
    elif name == "choice":
        values = params["values"]
        if not isinstance(values, list) or not values:
            raise _fail(source, f"{where}.values", f"expected a non-empty array, got {values!r}")
        if "weights" in params:
            weights = params["weights"]
            if (not isinstance(weights, list) or len(weights) != len(values)
                    or not all(_is_number(w) and w >= 0 for w in weights) or sum(weights) <= 0):
                raise _fail(source, f"{where}.weights", f"expected {len(values)} numbers >= 0 with a positive sum")
    elif name == "direction_xy" and "azimuth_deg" in params:
        value = params["azimuth_deg"]
        if (not isinstance(value, list) or len(value) != 2 or not all(_is_number(v) for v in value)
                or value[0] > value[1]):
            raise _fail(source, f"{where}.azimuth_deg", f"expected [low, high] in degrees, got {value!r}")


def _draw(axis: Axis, rng: np.random.Generator) -> tuple[Any, dict]:
    """One value of a random axis, and extra columns (the azimuth of a direction)."""
    p = axis.parameters
    name = axis.distribution
    if name == "uniform":
        return _plain(rng.uniform(np.asarray(p["low"], float), np.asarray(p["high"], float))), {}
    if name == "normal":
        mean, std = np.asarray(p["mean"], float), np.asarray(p["std"], float)
        low = np.asarray(p.get("low", -np.inf), float)
        high = np.asarray(p.get("high", np.inf), float)
        for _ in range(10_000):  # truncated normal by rejection
            value = rng.normal(mean, std)
            if np.all(value >= low) and np.all(value <= high):
                return _plain(value), {}
        raise ValueError(f"{axis.where}: the normal distribution almost never falls within [low, high]")
    if name == "randint":
        return int(rng.integers(p["low"], p["high"], endpoint=True)), {}
    if name == "choice":
        weights = p.get("weights")
        probabilities = None if weights is None else np.asarray(weights, float) / float(sum(weights))
        return _plain(p["values"][int(rng.choice(len(p["values"]), p=probabilities))]), {}
    if name == "direction_xy":
        low, high = p.get("azimuth_deg", (0.0, 360.0))
        azimuth = float(rng.uniform(low, high))
        angle = math.radians(azimuth)
        return (math.cos(angle), math.sin(angle), 0.0), {f"{axis.fields[0]}:azimuth_deg": azimuth}
    if name == "direction_3d":
        while True:
            v = rng.normal(size=3)
            norm = float(np.linalg.norm(v))
            if norm > 1e-12:
                return tuple(float(x) / norm for x in v), {}
    raise AssertionError(name)  # pragma: no cover


def _relative(value: Any, base_value: Any, where: str) -> Any:
    """``factor * base_value`` (a scalar factor scales every component of a vector)."""
    factor = np.asarray(value, dtype=float)
    base = np.asarray(base_value, dtype=float)
    try:
        return _plain(factor * base) if base.ndim else float(factor * base)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: relative = true needs numbers, got {value!r} for base {base_value!r}") from None


def _parse_axis(index: int, table: Any, source: str, base: Scenario, world: WorldSpec | None, seed: int) -> Axis:
    where = f"axis[{index}]"
    if not isinstance(table, dict):
        raise _fail(source, where, f"expected a table ([[axis]]), got {table!r}")
    for key in table:
        if key not in _AXIS_KEYS:
            raise _fail(source, f"{where}.{key}", f"unknown key; expected one of {', '.join(sorted(_AXIS_KEYS))}")
    if ("field" in table) == ("fields" in table):
        raise _fail(source, where, "needs field = \"...\" (or fields = [...] varied together)")
    fields = [table["field"]] if "field" in table else table["fields"]
    if not isinstance(fields, list) or not fields or not all(isinstance(f, str) for f in fields):
        raise _fail(source, f"{where}.fields", f"expected an array of field paths, got {fields!r}")
    where = f"axis[{index}] ({', '.join(fields)})"
    relative = table.get("relative", False)
    if not isinstance(relative, bool):
        raise _fail(source, f"{where}.relative", f"expected true or false, got {relative!r}")
    for name in fields:
        try:
            segments = _parse_path(name)
        except ValueError as error:
            raise _fail(source, where, str(error)) from None
        if segments[0] == "world":
            if world is None:
                raise _fail(source, where, f"field {name!r} needs a [world] table")
            if len(segments) != 2 or segments[1] not in _world_keywords(world.generator):
                raise _fail(source, where, f"unknown field {name!r}; [world] generator {world.generator!r} takes "
                                           f"{', '.join(sorted(_world_keywords(world.generator)))}")
            if relative:
                raise _fail(source, f"{where}.relative", "not for world parameters")
        else:
            try:
                current = _get(base, segments, name)
            except ValueError as error:
                raise _fail(source, where, str(error)) from None
            if relative and not (_is_number(current) or (isinstance(current, tuple)
                                                          and all(_is_number(v) for v in current))):
                raise _fail(source, f"{where}.relative", f"needs a numeric field; {name} is {_kind(current)}")
    label = table.get("label", ", ".join(fields))
    if not isinstance(label, str):
        raise _fail(source, f"{where}.label", f"expected a string, got {label!r}")
    distribution = table.get("distribution")
    params = {k: table[k] for k in itertools.chain.from_iterable(DISTRIBUTIONS.values()) if k in table}
    if distribution is None:
        for key in ("samples", *params):
            if key != "values" and key in table:
                raise _fail(source, f"{where}.{key}", "only with a distribution")
        values = _grid_values(table, where, source)
        names = table.get("names", [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or (
                names and len(names) != len(values)):
            raise _fail(source, f"{where}.names", f"expected {len(values)} strings, one per value, got {names!r}")
        if len(fields) > 1:
            for v in values:
                if not isinstance(v, tuple) or len(v) != len(fields):
                    raise _fail(source, f"{where}.values", f"each value must list {len(fields)} values, got {v!r}")
        return Axis(index, tuple(fields), label, "grid", values, relative=relative, names=tuple(names))
    for key in ("start", "stop", "num", "step", "names"):
        if key in table:
            raise _fail(source, f"{where}.{key}", "not with a distribution")
    if not isinstance(distribution, str):
        raise _fail(source, f"{where}.distribution", f"expected a string, got {distribution!r}")
    _check_distribution(distribution, params, where, source, len(fields))
    for key in params:
        if key not in DISTRIBUTIONS[distribution]:
            raise _fail(source, f"{where}.{key}", f"not a parameter of distribution {distribution!r} "
                                                  f"(which takes {', '.join(DISTRIBUTIONS[distribution]) or 'none'})")
    axis = Axis(index, tuple(fields), label, "random", distribution=distribution, parameters=params,
                relative=relative)
    if "samples" in table:
        samples = table["samples"]
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise _fail(source, f"{where}.samples", f"expected an integer >= 1, got {samples!r}")
        # A fixed set of draws, used as a grid: seeded by the spec's seed and the field.
        rng = np.random.default_rng([seed, 2, _stream("|".join(fields))])
        values = tuple(_draw(axis, rng)[0] for _ in range(samples))
        return Axis(index, tuple(fields), label, "grid", values, distribution=distribution, parameters=params,
                    relative=relative)
    return axis


def _world_keywords(generator: str) -> set[str]:
    signature = inspect.signature(GENERATORS[generator])
    return {name for name, p in signature.parameters.items() if p.kind is inspect.Parameter.KEYWORD_ONLY} - {
        "vehicle_radius_m"}


def _parse_world(table: Any, source: str) -> WorldSpec:
    if not isinstance(table, dict):
        raise _fail(source, "world", f"expected a table, got {table!r}")
    generator = table.get("generator")
    if generator not in GENERATORS:
        raise _fail(source, "world.generator", f"expected one of {', '.join(map(repr, GENERATORS))}, got {generator!r}")
    mode = table.get("mode", "replace")
    if mode not in ("replace", "add"):
        raise _fail(source, "world.mode", f"expected 'replace' or 'add', got {mode!r}")
    allowed = _world_keywords(generator)
    params = {}
    for key, value in table.items():
        if key in ("generator", "mode"):
            continue
        if key not in allowed:
            raise _fail(source, f"world.{key}", f"unknown key; generator {generator!r} takes generator, mode, "
                                                f"{', '.join(sorted(allowed))}")
        params[key] = value
    return WorldSpec(generator, params, mode)


def _parse_timeseries(table: Any, source: str) -> TimeSeriesSpec:
    if not isinstance(table, dict):
        raise _fail(source, "timeseries", f"expected a table, got {table!r}")
    for key in table:
        if key not in ("runs", "every", "log_every", "columns"):
            raise _fail(source, f"timeseries.{key}", "unknown key; expected runs, every, log_every, columns")
    runs = table.get("runs", [])
    if not isinstance(runs, list) or not all(isinstance(r, int) and not isinstance(r, bool) and r >= 0 for r in runs):
        raise _fail(source, "timeseries.runs", f"expected an array of run ids (integers >= 0), got {runs!r}")
    every = table.get("every")
    if every is not None and (isinstance(every, bool) or not isinstance(every, int) or every < 1):
        raise _fail(source, "timeseries.every", f"expected an integer >= 1, got {every!r}")
    log_every = table.get("log_every", 10)
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        raise _fail(source, "timeseries.log_every", f"expected an integer >= 1, got {log_every!r}")
    columns = table.get("columns", [])
    if not isinstance(columns, list) or any(c not in COLUMNS for c in columns):
        bad = [c for c in columns if c not in COLUMNS] if isinstance(columns, list) else columns
        raise _fail(source, "timeseries.columns", f"unknown column(s) {bad!r}; see quadawc.COLUMNS")
    return TimeSeriesSpec(tuple(runs), every, log_every, tuple(columns))


def spec_from_dict(data: dict, source: str = "<sweep>", base_dir: str | Path = ".", text: str | None = None
                   ) -> SweepSpec:
    """Parse a sweep specification from TOML ``data`` (paths relative to ``base_dir``).

    Raises
    ------
    SweepError
        Naming ``source`` and the key, axis or field at fault.
    """
    if not isinstance(data, dict):
        raise SweepError(f"{source}: expected a table of keys, got {data!r}")
    for key in data:
        if key not in _TOP_LEVEL:
            raise _fail(source, key, f"unknown key; expected one of {', '.join(sorted(_TOP_LEVEL))}")
    base = _base_scenario(data, source, Path(base_dir))
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(source, "seed", f"expected an integer >= 0, got {seed!r}")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise _fail(source, "repeats", f"expected an integer >= 1, got {repeats!r}")
    if repeats > LIMITS.campaign_runs:
        raise _fail(source, "repeats", f"{repeats} replicates, more than the {LIMITS.campaign_runs} runs a campaign may "
                                       "have")
    random_per = data.get("random_per", "replicate")
    if random_per not in ("replicate", "run"):
        raise _fail(source, "random_per", f"expected 'replicate' or 'run', got {random_per!r}")
    name = data.get("name", Path(source).stem if source != "<sweep>" else "sweep")
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise _fail(source, key, f"expected a string, got {value!r}")

    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise _fail(source, "set", f"expected a table of field = value, got {fixed!r}")
    changes = []
    for path, value in _flatten_table(fixed).items():
        try:
            segments = _parse_path(path)
            _get(base, segments, path)
        except ValueError as error:
            raise _fail(source, f"set.{path}", str(error)) from None
        changes.append((segments, value))
    _check_overlaps([(p, f"set.{_format_path(p)}") for p, _ in changes], source)
    if changes:
        try:
            base = _rebuild(base, changes)
        except _FieldError as error:
            raise _fail(source, f"set.{error.path}" if error.path else "set", str(error).split(": ", 1)[-1]) from None

    world = _parse_world(data["world"], source) if "world" in data else None
    axes_data = data.get("axis", [])
    if not isinstance(axes_data, list):
        raise _fail(source, "axis", "expected an array of tables ([[axis]])")
    axes = tuple(_parse_axis(i, table, source, base, world, seed) for i, table in enumerate(axes_data))
    runs = math.prod(len(a.values) for a in axes if a.kind == "grid") * repeats
    if runs > LIMITS.campaign_runs:
        raise _fail(source, "axis", f"{runs:.3g} runs (the grid axes' lengths x repeats), more than the "
                                    f"{LIMITS.campaign_runs} a campaign may have; split it into several campaigns")
    _check_overlaps([(_parse_path(f), a.where) for a in axes for f in a.fields], source)
    timeseries = _parse_timeseries(data["timeseries"], source) if "timeseries" in data else None
    spec = SweepSpec(source=source, name=name, base=base, axes=axes, seed=seed, repeats=repeats,
                     random_per=random_per, world=world, timeseries=timeseries, description=description,
                     data=data, text=text)
    if timeseries is not None:
        for run in timeseries.runs:
            if run >= spec.size:
                raise _fail(source, "timeseries.runs", f"run {run} does not exist; the campaign has {spec.size} runs")
    return spec


def _check_overlaps(paths: list[tuple[tuple, str]], source: str) -> None:
    for (a, where_a), (b, where_b) in itertools.combinations(paths, 2):
        shorter = min(len(a), len(b))
        if a[:shorter] == b[:shorter]:
            raise _fail(source, where_b, f"field {_format_path(b)} is also set by {where_a}")


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep specification TOML file (see ``docs/sweep.md``).

    Raises
    ------
    SweepError
        If the file is missing or invalid, or any key, axis or field is wrong; the message
        names the file and the field.
    """
    path = Path(path)
    data, text = read_toml(path, SweepError)
    return spec_from_dict(data, str(path), path.parent, text=text)


# ----------------------------------------------------------------------------- expansion

def _gust_magnitude(scenario: Scenario) -> float:
    magnitudes = [float(m.magnitude_n) for m in scenario.wind if hasattr(m, "magnitude_n")]
    return max(magnitudes) if magnitudes else 0.0


def _run_key(scenario: Scenario) -> str:
    return hashlib.blake2b(repr(scenario).encode(), digest_size=8).hexdigest()


def expand(spec: SweepSpec | str | Path) -> list[RunSpec]:
    """Every run of the campaign, in ``run_id`` order, each with its Scenario built and checked.

    Raises
    ------
    SweepError
        For the first run whose scenario cannot be built, naming the spec file, the axis
        and field, and the run with its parameters.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    base = spec.base
    if spec.world is not None and spec.world.mode == "replace":
        base = dataclasses.replace(base, obstacles=())  # before any start or destination is moved
    grid, random = spec.grid_axes, spec.random_axes
    paths = {f: _parse_path(f) for a in spec.axes for f in a.fields}
    base_values = {f: _get(spec.base, p, f) for f, p in paths.items() if p[0] != "world"}
    streams = {a.index: _stream("|".join(a.fields)) for a in random}
    runs: list[RunSpec] = []
    worlds: dict = {}  # the same draw for the same inputs: generated once
    run_id = 0
    for combo in itertools.product(*(range(len(a.values)) for a in grid)):
        for replicate in range(spec.repeats):
            draw_index = replicate if spec.random_per == "replicate" else run_id
            assigned: list[tuple[Axis, Any, dict]] = [
                (a, a.values[k], {f"{a.fields[0]}:name": a.names[k]} if a.names else {}) for a, k in zip(grid, combo)]
            for axis in random:
                rng = np.random.default_rng([spec.seed, 1, streams[axis.index], draw_index])
                try:
                    value, extra = _draw(axis, rng)
                except ValueError as error:
                    raise SweepError(f"{spec.source}: {error} (run {run_id})") from None
                assigned.append((axis, value, extra))
            runs.append(_build_run(spec, base, run_id, replicate, draw_index, assigned, paths, base_values, worlds))
            run_id += 1
    return runs


def _build_run(spec, base, run_id, replicate, draw_index, assigned, paths, base_values, worlds) -> RunSpec:
    parameters: dict = {}
    changes: list = []
    world_params: dict = {}
    owner: dict = {}
    recorded: list = []  # (column prefix, field path or None, value given)
    for axis, value, extra in sorted(assigned, key=lambda item: item[0].index):
        values = value if len(axis.fields) > 1 else (value,)
        for name, v in zip(axis.fields, values):
            if axis.relative:
                recorded.append((f"{name}:factor", None, v))
                try:
                    v = _relative(v, base_values[name], axis.where)
                except ValueError as error:
                    raise SweepError(f"{spec.source}: {error} (run {run_id})") from None
            segments = paths[name]
            owner[name] = axis
            if segments[0] == "world":
                world_params[segments[1]] = v
                recorded.append((name, None, v))
            else:
                changes.append((segments, v))
                recorded.append((name, segments, v))
        recorded.extend((column, None, v) for column, v in extra.items())
    for column, _, v in recorded:  # what was asked, until the scenario is built (for error messages)
        parameters.update(_flatten(column, _plain(v)))

    def describe() -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in parameters.items())
        return f"run {run_id}" + (f" ({shown})" if shown else "")

    try:
        scenario = _rebuild(base, changes) if changes else base
    except _FieldError as error:
        axis = next((owner[name] for name in owner
                     if error.path and (error.path == name or error.path.startswith(name + ".")
                                        or error.path.startswith(name + "[") or name.startswith(error.path + ".")
                                        or name.startswith(error.path + "["))), None)
        where = axis.where if axis is not None else "base"
        raise SweepError(f"{spec.source}: {where}: {describe()}: {error}") from None
    # Each field as the scenario holds it (normalised directions, 3-vectors for scalar gains...).
    parameters = {}
    for column, segments, v in recorded:
        parameters.update(_flatten(column, _plain(v) if segments is None else _get(scenario, segments, column)))
    if spec.world is not None:
        params = {**spec.world.parameters, **world_params}
        memo = (draw_index, scenario.start_m, scenario.destination_m, scenario.vehicle.radius_m,
                repr(sorted(params.items())))
        obstacles = worlds.get(memo)
        if obstacles is None:
            rng = np.random.default_rng([spec.seed, 3, draw_index])
            try:
                obstacles = GENERATORS[spec.world.generator](
                    scenario.start_m, scenario.destination_m, rng, vehicle_radius_m=scenario.vehicle.radius_m,
                    **params)
            except (WorldError, ValueError, TypeError) as error:
                raise SweepError(f"{spec.source}: world ({spec.world.generator}): {describe()}: {error}") from None
            worlds[memo] = obstacles
        keep = scenario.obstacles if spec.world.mode == "add" else ()
        try:
            scenario = dataclasses.replace(scenario, obstacles=keep + obstacles)
        except ValueError as error:
            raise SweepError(f"{spec.source}: world ({spec.world.generator}): {describe()}: {error}") from None
        parameters["world_obstacles"] = len(obstacles)
    timeseries = spec.timeseries is not None and spec.timeseries.wants(run_id)
    return RunSpec(run_id, _run_key(scenario), replicate, parameters, scenario, timeseries)


def _fingerprint(runs: Sequence[RunSpec], spec: SweepSpec) -> str:
    """A hash of everything that shapes a row or a file: each run's scenario, parameters (names,
    model axes, columns) and time-series choice, the axes' labels and names, the time-series
    settings. A resumed sweep must match it (the campaign's name may change: it is the
    spec file's name unless the spec gives one)."""
    digest = hashlib.blake2b(digest_size=16)
    digest.update(f"campaign 2;{spec.timeseries!r};".encode())
    for axis in spec.axes:
        digest.update(f"{axis.fields!r}:{axis.label!r}:{axis.kind}:{axis.names!r}:{axis.relative};".encode())
    for run in runs:
        parameters = sorted((name, repr(value)) for name, value in run.parameters.items())
        digest.update(f"{run.run_id}:{run.key}:{int(run.timeseries)}:{parameters!r};".encode())
    return digest.hexdigest()


def _unify(values: list) -> tuple[str, list]:
    """An Arrow type name for one column's values, and the values converted to it."""
    if all(isinstance(v, bool) for v in values):
        return "bool", values
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int64", values
    if all(_is_number(v) for v in values):
        return "float64", [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return "string", values
    return "string", [v if isinstance(v, str) else repr(v) for v in values]


def _columns(runs: Sequence[RunSpec]) -> tuple[list[str], dict[str, str]]:
    """Parameter column names in first-seen order and their Arrow types."""
    names: dict[str, None] = {}
    for run in runs:
        for name in run.parameters:
            names.setdefault(name, None)
    types = {}
    for name in names:
        types[name] = _unify([run.parameters.get(name) for run in runs if name in run.parameters])[0]
    return list(names), types


# ----------------------------------------------------------------------------- storage

def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _atomic_write_table(path: Path, table) -> None:
    import pyarrow.parquet as pq

    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as handle:
        pq.write_table(table, handle)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} as TOML")


def _to_toml(data: dict, prefix: str = "") -> str:
    """A TOML text for parsed TOML ``data`` (used to record specs given as dicts)."""
    lines, tables, arrays = [], [], []
    for key, value in data.items():
        name = json.dumps(key) if not re.fullmatch(r"[A-Za-z0-9_-]+", key) else key
        if isinstance(value, dict):
            tables.append((name, value))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            arrays.append((name, value))
        else:
            lines.append(f"{name} = {_toml_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for name, value in tables:
        full = f"{prefix}{name}"
        text += f"\n[{full}]\n" + _to_toml(value, full + ".")
    for name, items in arrays:
        full = f"{prefix}{name}"
        for item in items:
            text += f"\n[[{full}]]\n" + _to_toml(item, full + ".")
    return text


def _part_name(first_run_id: int) -> str:
    return f"part-{first_run_id:08d}.parquet"


def _runs_dir(out: Path) -> Path:
    return out / "runs"


def read_campaign(out: str | Path) -> dict:
    """The ``campaign.json`` of a results folder: spec, axes, size, fingerprint."""
    path = Path(out) / "campaign.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise SweepError(f"{out}: not a sweep results folder (no campaign.json)") from None
    except (OSError, json.JSONDecodeError) as error:
        raise SweepError(f"{path}: cannot read: {error}") from None


def _part_files(out: Path) -> list[Path]:
    runs = _runs_dir(out)
    return sorted(runs.glob("part-*.parquet")) if runs.is_dir() else []


def read_results(out: str | Path):
    """All finished runs of a sweep as one :class:`pandas.DataFrame`, sorted by ``run_id``.

    ``pandas.read_parquet(OUT / "runs")`` reads the same rows (in part order).

    Raises
    ------
    SweepError
        If ``out`` holds no sweep results, or a run appears twice.
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    if out.name == "runs" and not (out / "runs").is_dir():
        out = out.parent
    if not out.is_dir():
        raise SweepError(f"{out}: no such results folder")
    files = _part_files(out)
    if not files:
        if not (out / "campaign.json").exists():
            raise SweepError(f"{out}: not a sweep results folder (no campaign.json, no runs/part-*.parquet)")
        return pd.DataFrame(columns=["run_id"])
    tables = []
    for path in files:
        try:
            tables.append(pq.read_table(path))
        except (OSError, pa.ArrowInvalid) as error:
            raise SweepError(f"{path}: cannot read: {error}") from None
    frame = pa.concat_tables(tables, promote_options="default").to_pandas()
    frame = frame.sort_values("run_id", kind="stable").reset_index(drop=True)
    duplicated = frame["run_id"].duplicated()
    if duplicated.any():
        raise SweepError(f"{out}: run(s) {frame['run_id'][duplicated].tolist()[:10]} appear more than once")
    return frame


def _done_runs(out: Path) -> dict[int, str]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    done: dict[int, str] = {}
    for path in _part_files(out):
        try:
            table = pq.read_table(path, columns=["run_id", "run_key"])
        except (OSError, pa.ArrowInvalid) as error:
            raise SweepError(f"{path}: cannot read: {error}") from None
        for run_id, key in zip(table.column("run_id").to_pylist(), table.column("run_key").to_pylist()):
            if run_id in done:
                raise SweepError(f"{out}: run {run_id} appears in two parts")
            done[run_id] = key
    return done


def _clean_tmp(folder: Path) -> None:
    if folder.is_dir():
        for path in folder.glob(".*.tmp-*"):
            try:
                path.unlink()
            except OSError:  # pragma: no cover
                pass


# ----------------------------------------------------------------------------- execution

def _simulate_items(scenarios: list, log_every: list, workers: int | None) -> tuple[np.ndarray, dict]:
    """Fly one batch: summary metrics (n, len(METRICS)), and time series for the runs with ``log_every``."""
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
        return self.skipped_runs + self.simulated_runs

    @property
    def complete(self) -> bool:
        return self.kept_runs == self.total_runs

    def message(self) -> str:
        if self.interrupted:
            return (f"interrupted: {self.kept_runs} of {self.total_runs} runs are kept in {self.out / 'runs'}; "
                    "run the same command again to resume")
        rate = self.simulated_runs / self.wall_s if self.wall_s > 0 else float("nan")
        return (f"{self.total_runs} runs in {self.out / 'runs'} ({self.simulated_runs} flown now in "
                f"{self.wall_s:.1f} s, {rate:.0f} runs/s, on {self.executor}; {self.skipped_runs} already done)")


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


class _Writer:
    """Turns a batch's metrics into rows and writes them as one Parquet part (and its time series)."""

    def __init__(self, spec: SweepSpec, runs: Sequence[RunSpec], out: Path):
        import pyarrow as pa

        self.spec = spec
        self.out = out
        self.names, types = _columns(runs)
        arrow = {"bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(), "string": pa.string()}
        fields = [pa.field("run_id", pa.int64()), pa.field("run_key", pa.string()),
                  pa.field("replicate", pa.int64()), pa.field("strategy", pa.string()),
                  pa.field("saturation", pa.bool_()), pa.field("gust_magnitude_n", pa.float64())]
        fixed = {f.name for f in fields}
        self.names = [n for n in self.names if n not in fixed]
        fields += [pa.field(n, arrow[types[n]]) for n in self.names]
        fields += [pa.field("termination", pa.string()), pa.field("reached", pa.bool_())]
        fields += [pa.field(n, pa.float64()) for n in _FLOAT_RESULTS]
        fields += [pa.field("timeseries", pa.bool_())]
        self.schema = pa.schema(fields)
        self.types = types

    def write(self, batch: Sequence[RunSpec], metrics: np.ndarray, series: dict) -> None:
        import pandas as pd
        import pyarrow as pa

        if self.spec.timeseries is not None and series:
            folder = self.out / "timeseries"
            folder.mkdir(exist_ok=True)
            wanted = list(self.spec.timeseries.columns) or list(COLUMNS)
            for i, data in series.items():
                frame = pd.DataFrame(data, columns=list(COLUMNS))[wanted]
                frame.insert(0, "run_id", batch[i].run_id)
                _atomic_write_table(folder / f"run-{batch[i].run_id:08d}.parquet",
                                    pa.Table.from_pandas(frame, preserve_index=False))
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
        table = pa.Table.from_pydict(columns, schema=self.schema)
        _atomic_write_table(_runs_dir(self.out) / _part_name(batch[0].run_id), table)


def _batches(runs: Sequence[RunSpec], size: int) -> list[list[RunSpec]]:
    return [list(runs[i:i + size]) for i in range(0, len(runs), size)]


def _items(batch: Sequence[RunSpec], spec: SweepSpec) -> tuple[list, list]:
    log = spec.timeseries.log_every if spec.timeseries is not None else None
    return [r.scenario for r in batch], [log if r.timeseries else None for r in batch]


def _probe_scheduler(address: str, timeout_s: float) -> None:
    """Check that a ``tcp://`` address answers as a Dask scheduler within ``timeout_s``, before Dask connects.

    A Dask listener writes its handshake as soon as a connection is accepted, a frame led by
    its length as 8 little-endian bytes. A peer that accepts and stays silent would make
    Dask wait for good, and one that speaks another protocol first (an SSH banner, an HTTP
    reply) would be read as a length of exabytes: both are refused here, in one line.
    """
    import socket
    import struct
    from urllib.parse import urlsplit

    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return  # TLS and other transports do not speak first: left to Dask's own timeout
    parts = urlsplit("//" + rest)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if not host or port is None:
        raise SweepError(f"--dask {address}: expected HOST:PORT, tcp://HOST:PORT or 'local'")
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as connection:
            connection.settimeout(timeout_s)
            header = b""
            while len(header) < 8:
                chunk = connection.recv(8 - len(header))
                if not chunk:
                    raise SweepError(f"--dask {address}: the peer closed the connection without a Dask handshake")
                header += chunk
    except socket.timeout:
        raise SweepError(f"--dask {address}: no Dask scheduler answered within {timeout_s:g} s") from None
    except OSError as error:
        raise SweepError(f"--dask {address}: cannot connect: {error.strerror or error}") from None
    (length,) = struct.unpack("<Q", header)
    if not 0 < length <= 2**20:
        raise SweepError(f"--dask {address}: not a Dask scheduler (it sent {header!r})")


def _open_dask(address: str | None, workers: int | None, timeout_s: float = 5.0):
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise SweepError("--dask needs the distributed package: pip install 'quadawc[dask]'") from None
    import logging

    if address in (None, "local"):
        # Worker processes start with SIGINT ignored (and keep it so): a Ctrl-C in the terminal
        # reaches the whole process group, and only this process should decide what it means.
        try:
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the main thread
            previous = None
        try:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        return Client(cluster), cluster
    _probe_scheduler(address, timeout_s)
    try:
        return Client(address, timeout=timeout_s), None
    except Exception as error:  # noqa: BLE001 -- whatever the client raises becomes one line
        raise SweepError(f"--dask {address}: cannot connect to the scheduler: {type(error).__name__}: {error}") from None


def _prepare_out(out: Path, spec: SweepSpec, runs: Sequence[RunSpec], fingerprint: str) -> None:
    campaign = {
        "name": spec.name,
        "description": spec.description,
        "spec": str(Path(spec.source).resolve()) if spec.source != "<sweep>" else spec.source,
        "fingerprint": fingerprint,
        "total_runs": len(runs),
        "seed": spec.seed,
        "repeats": spec.repeats,
        "random_per": spec.random_per,
        "axes": [
            {"index": a.index, "fields": list(a.fields), "label": a.label, "kind": a.kind,
             "distribution": a.distribution, "relative": a.relative,
             "size": len(a.values) if a.kind == "grid" else None}
            for a in spec.axes
        ],
        "world": None if spec.world is None else {"generator": spec.world.generator, "mode": spec.world.mode},
        "quadawc_version": __version__,
    }
    path = out / "campaign.json"
    if path.exists():
        existing = read_campaign(out)
        if existing.get("fingerprint") != fingerprint:
            raise SweepError(
                f"{out}: holds the results of a different campaign ({existing.get('name')!r}, "
                f"{existing.get('total_runs')} runs); the spec or its base changed since; use another --out")
    else:
        _atomic_write_bytes(path, (json.dumps(campaign, indent=2) + "\n").encode())
    if (out / "spec.toml").exists():
        return
    text = spec.text if spec.text is not None else _to_toml(spec.data)
    header = f"# Copy of {campaign['spec']} as it was when this sweep began (quadawc {__version__}).\n"
    _atomic_write_bytes(out / "spec.toml", (header + text).encode())


def _lock(out: Path):
    handle = open(out / ".lock", "w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise SweepError(f"{out}: another sweep is writing into this folder") from None
    return handle


def _check_out(out: Path) -> None:
    """A folder that already exists must be empty or a sweep's own folder."""
    if out.exists() and not out.is_dir():
        raise SweepError(f"{out}: exists and is not a folder")
    if out.is_dir() and not (out / "campaign.json").exists():
        stray = [p.name for p in out.iterdir() if p.name != ".lock" and not p.name.startswith(".campaign.json.tmp")]
        if stray:
            raise SweepError(f"{out}: exists and is not a sweep results folder (it holds {', '.join(stray[:5])}); "
                             "use an empty or new folder")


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
    if executor not in ("local", "dask"):
        raise SweepError(f"executor: expected 'local' or 'dask', got {executor!r}")
    if workers is not None:
        integer("workers", workers, minimum=1, error=SweepError)
    number("dask_timeout_s", dask_timeout_s, minimum=0.0, strict=True, error=SweepError)
    if executor == "dask" and dask_address is not None and not str(dask_address).strip():
        raise SweepError("--dask: expected a scheduler address or 'local', got an empty string")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise SweepError(f"batch_size: expected an integer >= 1, got {batch_size!r}")
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    out = Path(out)
    runs = expand(spec)  # every scenario is built and checked before anything is written
    fingerprint = _fingerprint(runs, spec)
    _check_out(out)
    if (out / "campaign.json").exists() and read_campaign(out).get("fingerprint") != fingerprint:
        _prepare_out(out, spec, runs, fingerprint)  # raises, naming the campaign found

    client = cluster = None
    if executor == "dask":
        client, cluster = _open_dask(dask_address, workers, dask_timeout_s)
    label = "this machine" if executor == "local" else (
        f"a Dask LocalCluster ({len(client.scheduler_info()['workers'])} workers)" if cluster is not None
        else f"Dask at {dask_address}")
    bar = None
    lock = None
    simulated = parts = 0
    skipped = 0
    interrupted = False
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = _lock(out)
        _prepare_out(out, spec, runs, fingerprint)
        _runs_dir(out).mkdir(exist_ok=True)
        for folder in (out, _runs_dir(out), out / "timeseries"):
            _clean_tmp(folder)
        done = _done_runs(out)
        by_id = {r.run_id: r for r in runs}
        for run_id, key in done.items():
            if run_id not in by_id or by_id[run_id].key != key:
                raise SweepError(f"{out}: run {run_id} on disk differs from the campaign's; use another --out")
        skipped = len(done)
        pending = [r for r in runs if r.run_id not in done]
        writer = _Writer(spec, runs, out)
        batches = _batches(pending, batch_size)

        if progress is True:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=skipped, unit="run", desc=f"sweep {spec.name}", file=sys.stderr,
                       dynamic_ncols=True, mininterval=0.5, smoothing=0.1)
        reached = 0
        finished = 0

        def advance(batch, metrics):
            nonlocal simulated, parts, reached, finished
            simulated += len(batch)
            parts += 1
            finished += len(batch)
            reached += int(np.sum(metrics[:, _METRIC_INDEX["termination"]] == int(Termination.REACHED)))
            if bar is not None:
                bar.update(len(batch))
                bar.set_postfix_str(f"reached {100.0 * reached / max(finished, 1):.0f}%", refresh=False)
            elif callable(progress):
                progress(skipped + simulated, len(runs))

        with _Stop() as stop:
            try:
                if executor == "local":
                    for batch in batches:
                        if stop.requested:
                            break
                        metrics, series = _simulate_items(*_items(batch, spec), workers)
                        writer.write(batch, metrics, series)
                        advance(batch, metrics)
                else:
                    from distributed import as_completed

                    futures = {}
                    for batch in batches:
                        future = client.submit(_simulate_items, *_items(batch, spec), 1, pure=False,
                                               key=f"quadawc-sweep-{fingerprint[:12]}-{batch[0].run_id}")
                        futures[future.key] = (future, batch)
                    completed = as_completed([f for f, _ in futures.values()])
                    for future in completed:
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
                        advance(batch, metrics)
                    for future, _ in futures.values():
                        future.cancel()
                interrupted = stop.requested
            except KeyboardInterrupt:
                interrupted = True
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            try:
                client.close()
                if cluster is not None:
                    cluster.close()
            except Exception:  # pragma: no cover - shutting down after an interrupt
                pass
        if lock is not None:
            lock.close()
    summary = SweepSummary(out, len(runs), skipped, simulated, interrupted, time.perf_counter() - start_time,
                           label, parts)
    if interrupted:
        raise SweepInterrupted(summary)
    return summary


# ----------------------------------------------------------------------------- command line

def arrival_table(out: Path) -> str:
    """Runs and arrival rate per strategy of the results in ``out``, as plain text (what ``quadawc sweep`` prints)."""
    frame = read_results(out)
    if frame.empty:
        return ""
    table = frame.groupby("strategy")["reached"].agg(["size", "mean"])
    lines = ["strategy               runs  arrival rate"]
    for strategy, row in table.iterrows():
        lines.append(f"{strategy:<22} {int(row['size']):>5}  {100.0 * row['mean']:5.1f} %")
    return "\n".join(lines)
