"""The one validation layer: every dataclass, file reader and spec parser checks its input here.

Each function takes the field's ``name`` and the ``value`` given, returns the value in its
canonical type, and otherwise raises ``error`` (ValueError by default; readers pass their
own subclass) with a message that names the field and says what was wrong and what was
given: ``"mass_kg: must be a positive number, got -1.0"``. Booleans are never numbers
(``True`` is not 1 here), and numbers must be finite unless a function says otherwise.
"""

from __future__ import annotations

import datetime
import math
import types
import typing
from typing import Any, Iterable

import numpy as np

__all__ = ["is_number", "number", "numbers", "positive", "non_negative", "integer", "boolean", "string", "vector",
           "choice", "path", "annotated", "kind", "shown", "INT64_MAX", "LIMITS", "Limits", "within", "matrix3"]

_NUMBER_TYPES = (int, float, np.integer, np.floating)
#: The largest integer a file may give: TOML's, and the compiled kernel's (64-bit signed).
INT64_MAX = 2**63 - 1


class Limits:
    """The sizes derived from input that quadawc refuses to exceed, checked before any work.

    Each bounds an allocation or a run time that the input sets: a flight's integration
    steps (at ~250 ns each, 1e8 steps is about half a minute of CPU), RK4 substeps per
    control step (the wind table holds 256 control steps of them), the sensor's rays (the
    scan's scratch holds 11 rows of them), a sampled wind model's samples, the bytes of
    the time series a flight or a batch keeps, the gust magnitudes of a compare sweep, the runs
    of a campaign and the values of one of its grid axes, the obstacles a random world builds
    and the draws it may make for one, how long a sweep waits for a Dask scheduler, and
    the AWC's gains (the exact loop's rounding grows with them: its residual on the paper's
    mission is 8e-10 N at K_a = 100, 1e-7 N at 1000, 3e-5 N at 1e4 and 0.5 N at 1e6).
    """

    integration_steps = 10**8
    substeps = 1000
    rays = 100_000
    wind_samples = 2 * 10**6
    log_bytes_per_flight = 2 * 1024**3
    log_bytes_per_batch = 4 * 1024**3
    gust_points = 10_000
    # A sweep's runs: each expanded run holds its scenario and parameters in memory before the
    # first flight, about 1.5 KB and 0.3 ms of CPU for the paper's scenario (250,000 runs: ~375 MB, ~80 s).
    campaign_runs = 250_000
    world_obstacles = 100_000  # a generated world's pillars, clutter boxes or rooms (1e5 pillars: ~2 s to place)
    world_tries = 100_000  # draws a generator may make to place one obstacle
    dask_timeout_s = 3600.0  # the longest a sweep waits for a Dask scheduler to answer (s)
    awc_gain = 1000.0  # K_A, K_a above it: the exact loop's rounding residual exceeds 1e-7 N (paper's mission)
    awc_residual_n = 1e-6  # the exact loop's residual (N, N m) above which a flight warns that it was not solved
    video_frames = 18_000  # a replay's frames, ~30 ms each to draw and encode: 10 min of 30 fps video, ~9 min of CPU


LIMITS = Limits()


def within(name: str, size: float, limit: float, what: str, fix: str, *, error: type[Exception] = ValueError) -> None:
    """Refuse a derived ``size`` above ``limit``: "NAME: SIZE WHAT, more than the LIMIT allowed; FIX"."""
    if not size <= limit:
        raise error(f"{name}: {size:.3g} {what}, more than the {limit:.3g} allowed; {fix}")


_KINDS = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
          dict: "a table", tuple: "a tuple", datetime.datetime: "a date-time", datetime.date: "a date",
          datetime.time: "a time"}


def kind(value: Any) -> str:
    """What ``value`` is, in the words of a TOML file: "a number", "a string", "an array", "a table"..."""
    return _KINDS.get(type(value), type(value).__name__)


def shown(value: Any, limit: int = 100) -> str:
    """``repr(value)``, cut to ``limit`` characters: a message stays one short line whatever it quotes."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def annotated(name: str, value: Any, annotation: Any, *, error: type[Exception] = ValueError) -> Any:
    """``value`` checked against a dataclass field's type ``annotation``, arrays (lists) made tuples.

    ``float``: a number, not a bool (finite or not: the dataclass says which values it takes,
    and why); ``int``, ``bool``, ``str``; ``X | None``: as ``X`` (a file has no null);
    ``tuple[float, ...]`` of n items: an array of n; ``tuple``: a 3x3 gain, as a number, 3
    numbers or 3 arrays of numbers. The message names the field, the type expected, and what
    was given: "vehicle.mass_kg: expected a number, got a string 'heavy'".
    """
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(inner) == 1:
            return annotated(name, value, inner[0], error=error)
    expected = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(annotation)
    if expected is not None:
        valid = {float: is_number(value), int: isinstance(value, int) and not isinstance(value, bool),
                 bool: isinstance(value, bool), str: isinstance(value, str)}[annotation]
        if not valid:
            raise error(f"{name}: expected {expected}, got {kind(value)} {shown(value)}{_beyond(value)}")
        return float(value) if annotation is float else value
    if origin is tuple:
        items = typing.get_args(annotation)
        if not isinstance(value, (list, tuple)):
            raise error(f"{name}: expected an array of {len(items)} numbers, got {kind(value)} {shown(value)}")
        if len(value) != len(items):
            raise error(f"{name}: expected {len(items)} numbers, got {len(value)}")
        return tuple(annotated(f"{name}[{i}]", v, t, error=error) for i, (v, t) in enumerate(zip(value, items)))
    if annotation is tuple:  # a 3x3 gain
        if is_number(value):
            return float(value)
        if isinstance(value, (list, tuple)) and all(is_number(v) for v in value):
            return tuple(float(v) for v in value)
        if isinstance(value, (list, tuple)) and all(
                isinstance(r, (list, tuple)) and all(is_number(v) for v in r) for r in value):
            return tuple(tuple(float(v) for v in r) for r in value)
        raise error(f"{name}: expected a number, 3 numbers or a 3x3 array of numbers, got {shown(value)}")
    raise error(f"{name}: unsupported field type {annotation!r}")  # pragma: no cover


def is_number(value) -> bool:
    """Whether ``value`` is a number: a Python or NumPy int or float, not a bool (finite or not).

    An integer beyond a float's range (|n| >= 2**1024, which TOML allows) is not: no float holds it.
    """
    if _beyond(value):
        return False
    return isinstance(value, _NUMBER_TYPES) and not isinstance(value, (bool, np.bool_))


#: The first integer no float holds.
_FLOAT_LIMIT = 2**1024


def _beyond(value) -> str:
    """" (too large for a float)" for an integer no float holds, else ""."""
    huge = isinstance(value, int) and not isinstance(value, bool) and abs(value) >= _FLOAT_LIMIT
    return " (too large for a float)" if huge else ""


def number(name: str, value, *, minimum: float | None = None, strict: bool = False, finite: bool = True,
           error: type[Exception] = ValueError) -> float:
    """``value`` as a float: a number (not a bool), finite unless ``finite`` is False, and at least
    ``minimum`` (greater than it with ``strict``)."""
    if not is_number(value):
        raise error(f"{name}: expected a number, got {shown(value)}{_beyond(value)}")
    value = float(value)
    if math.isnan(value):
        raise error(f"{name}: expected a number, got nan")
    if finite and math.isinf(value):
        raise error(f"{name}: must be finite, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise error(f"{name}: must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return value


def numbers(name: str, value, *, error: type[Exception] = ValueError) -> np.ndarray:
    """A finite number or a non-empty (nested) array of them, as a float array of the same shape."""
    try:
        array = np.asarray(value, dtype=object)
    except ValueError:  # ragged
        raise error(f"{name}: expected a number or an array of numbers, got {shown(value)}") from None
    flat = array.ravel().tolist() if array.ndim else [value]
    if not flat or not all(is_number(v) and math.isfinite(v) for v in flat):
        raise error(f"{name}: expected a number or an array of numbers, got {shown(value)}")
    return np.asarray(value, dtype=float)


def positive(name: str, value, *, error: type[Exception] = ValueError) -> float:
    """A finite number > 0, as a float."""
    if not is_number(value) or not math.isfinite(value) or not value > 0:
        raise error(f"{name}: must be a positive number, got {shown(value)}{_beyond(value)}")
    return float(value)


def non_negative(name: str, value, *, error: type[Exception] = ValueError) -> float:
    """A finite number >= 0, as a float."""
    if not is_number(value) or not math.isfinite(value) or not value >= 0:
        raise error(f"{name}: must be a number >= 0, got {shown(value)}{_beyond(value)}")
    return float(value)


def integer(name: str, value, *, minimum: int | None = None, maximum: int = INT64_MAX,
            error: type[Exception] = ValueError) -> int:
    """An integer (not a bool, not a float), at least ``minimum`` and at most ``maximum`` (64 bits by default)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise error(f"{name}: expected an integer, got {shown(value)}")
    if minimum is not None and value < minimum:
        raise error(f"{name}: must be an integer >= {minimum}, got {shown(value)}")
    if value > maximum:
        raise error(f"{name}: must be an integer <= {maximum}, got {shown(value)}")
    return int(value)


def boolean(name: str, value, *, error: type[Exception] = ValueError) -> bool:
    """True or False (not 0 or 1)."""
    if not isinstance(value, bool):
        raise error(f"{name}: expected true or false, got {shown(value)}")
    return value


def string(name: str, value, *, error: type[Exception] = ValueError) -> str:
    """A string."""
    if not isinstance(value, str):
        raise error(f"{name}: expected a string, got {shown(value)}")
    return value


def path(name: str, value, *, error: type[Exception] = ValueError) -> str:
    """A file or folder name: a non-empty string without NUL ("" would mean the current folder)."""
    if not isinstance(value, str) or not value.strip() or "\0" in value:
        raise error(f"{name}: expected a file or folder name, got {shown(value)}")
    return value


def vector(name: str, value, size: int, *, error: type[Exception] = ValueError) -> tuple[float, ...]:
    """``size`` finite numbers, as a tuple of floats."""
    if isinstance(value, (str, bytes, dict)):
        raise error(f"{name}: expected {size} numbers, got {shown(value)}")
    try:
        values = tuple(value)
    except TypeError:
        raise error(f"{name}: expected {size} numbers, got {shown(value)}") from None
    if len(values) != size:
        raise error(f"{name}: expected {size} numbers, got {len(values)}: {shown(list(values))}")
    if not all(is_number(v) and math.isfinite(v) for v in values):
        raise error(f"{name}: expected {size} finite numbers, got {shown(list(values))}")
    return tuple(float(v) for v in values)


def choice(name: str, value, options: Iterable[str], *, error: type[Exception] = ValueError) -> str:
    """One of ``options`` (strings)."""
    options = tuple(options)
    if not isinstance(value, str) or value not in options:
        raise error(f"{name}: expected one of {', '.join(options)}, got {shown(value)}")
    return value


def matrix3(name: str, value) -> tuple[tuple[float, float, float], ...]:
    """A 3x3 gain from a scalar (times I), 3 diagonal entries, or a 3x3 nested sequence."""
    try:  # numbers only: NumPy would read the string "1" as 1.0
        array = numbers(name, value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, 3 numbers or a 3x3 matrix, got {shown(value)}") from None
    if array.ndim == 0:
        array = float(array) * np.eye(3)
    elif array.shape == (3,):
        array = np.diag(array)
    if array.shape != (3, 3) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected a number, 3 numbers or a 3x3 matrix, got {shown(value)}")
    return tuple(tuple(float(v) for v in row) for row in array)
