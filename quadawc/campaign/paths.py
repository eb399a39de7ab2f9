"""Field paths: names such as ``vehicle.mass_kg`` or ``wind[0].magnitude_n`` for any field of a Scenario.

A path is names joined by dots, each optionally followed by ``[index]`` es into a tuple
(``obstacles[2].radius_m``). :func:`parse_path` turns it into segments, :func:`get_field`
reads the value a path names, and :func:`replace_fields` returns a scenario with many
paths set at once, rebuilding each dataclass once, so that the dataclass checks the
combination (a start moved with its obstacles). A value for ``obstacles`` or ``wind``
(or one of their items) may be a table as in a scenario file, ``{type = "sphere", ...}``.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any, Sequence

import numpy as np

from quadawc.scenario.config import OBSTACLE_KINDS, WIND_KINDS, ConfigError, build_list
from quadawc.validate import shown

__all__ = ["FieldError", "parse_path", "format_path", "flatten_table", "kind_of", "get_field", "plain",
           "replace_fields", "relative_value", "check_value"]

_PATH = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")
_SEGMENT = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")
_MODEL_KINDS = {"obstacles": OBSTACLE_KINDS, "wind": WIND_KINDS}


class FieldError(ValueError):
    """A value that a field refuses; ``path`` is the field's path ("" for the scenario itself).

    The message starts with the path, unless ``named`` says that ``message`` names it already.
    """

    def __init__(self, path: str, message: str, *, named: bool = False):
        super().__init__(message if named or not path else f"{path}: {message}")
        self.path = path


def parse_path(path: str) -> tuple:
    """``"wind[0].magnitude_n"`` -> ``("wind", 0, "magnitude_n")``; raises ValueError if malformed."""
    if not isinstance(path, str) or not _PATH.fullmatch(path):
        raise ValueError(f"malformed field path {path!r}; expected names and [index]es such as "
                         "'vehicle.mass_kg' or 'wind[0].magnitude_n'")
    return tuple(int(index) if index else name for name, index in _SEGMENT.findall(path))


def format_path(segments: Sequence) -> str:
    """``("wind", 0, "magnitude_n")`` -> ``"wind[0].magnitude_n"``; the inverse of :func:`parse_path`."""
    text = ""
    for s in segments:
        text += f"[{s}]" if isinstance(s, int) else (f".{s}" if text else s)
    return text


def flatten_table(table: dict, prefix: str = "") -> dict:
    """``{"simulation": {"duration_s": 3}}`` (TOML dotted keys) -> ``{"simulation.duration_s": 3}``."""
    flat = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix and not key.startswith("[") else f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten_table(value, path))
        else:
            flat[path] = value
    return flat


def kind_of(value: Any) -> str:
    """What ``value`` is, for messages: a dataclass's name, or "a number", "a tuple", ..."""
    if dataclasses.is_dataclass(value):
        return type(value).__name__
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", tuple: "a tuple"}.get(
        type(value), type(value).__name__)


def get_field(obj: Any, segments: Sequence, full: str) -> Any:
    """The value at ``segments`` of ``obj``; ValueError naming the path ``full`` if there is none."""
    for depth, s in enumerate(segments):
        where = format_path(segments[:depth]) or "the scenario"
        if isinstance(s, int):
            if not isinstance(obj, tuple):
                raise ValueError(f"unknown field {full!r}: {where} is {kind_of(obj)}, not a sequence")
            if s >= len(obj):
                raise ValueError(f"unknown field {full!r}: {where} has {len(obj)} item(s) in the base scenario")
            obj = obj[s]
        else:
            if not dataclasses.is_dataclass(obj):
                raise ValueError(f"unknown field {full!r}: {where} is {kind_of(obj)}, which has no fields")
            names = [f.name for f in dataclasses.fields(obj)]
            if s not in names:
                raise ValueError(f"unknown field {full!r}: {type(obj).__name__} has no field {s!r}; "
                                 f"expected one of {', '.join(names)}")
            obj = getattr(obj, s)
    return obj


def plain(value: Any) -> Any:
    """NumPy scalars and arrays, and lists, as Python floats, ints and tuples."""
    if isinstance(value, np.ndarray):
        return tuple(plain(v) for v in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(plain(v) for v in value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _coerce(value: Any, current: Any) -> Any:
    """``value`` shaped like the field's ``current`` value: ints to floats, lists to tuples."""
    value = plain(value)
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, tuple):
        if isinstance(current, tuple) and len(current) == len(value):
            return tuple(_coerce(v, c) for v, c in zip(value, current))
        return tuple(float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value)
    return value


def _built_obstacles_and_winds(prefix: tuple, value: Any) -> Any:
    """Obstacle and wind tables (as in a scenario file) for ``obstacles``/``wind`` or one of their items, built."""
    kinds = _MODEL_KINDS.get(prefix[0] if prefix else None)
    if kinds is None or len(prefix) > 2:
        return value
    items = [value] if len(prefix) == 2 else value
    if not isinstance(items, (list, tuple)) or not items or not all(isinstance(v, dict) for v in items):
        return value
    try:
        built = build_list(list(items), kinds, prefix[0])
    except ConfigError as error:
        message = str(error).replace(f"{prefix[0]}[0]", format_path(prefix), 1) if len(prefix) == 2 else str(error)
        raise FieldError(format_path(prefix), message, named=True) from None
    return built[0] if len(prefix) == 2 else built


def replace_fields(obj: Any, changes: list[tuple[tuple, Any]], prefix: tuple = ()) -> Any:
    """``obj`` with every ``(segments, value)`` of ``changes`` applied, each level rebuilt once.

    Raises
    ------
    FieldError
        Naming the path of the field that refused its value.
    """
    for segments, value in changes:
        if not segments:
            try:
                new = _coerce(_built_obstacles_and_winds(prefix, plain(value)), obj)
            except OverflowError:  # TOML integers have no bound; float() of 10**400 overflows
                raise FieldError(format_path(prefix), f"expected a number, got {shown(value)} (too large for a "
                                                      "float)") from None
            if dataclasses.is_dataclass(obj) and not dataclasses.is_dataclass(new):  # a model may replace a model
                raise FieldError(format_path(prefix), f"is a table of {type(obj).__name__} fields; set its fields "
                                                      f"(e.g. '{format_path(prefix)}.<field>'), got {value!r}")
            return new
    groups: dict = {}
    for segments, value in changes:
        groups.setdefault(segments[0], []).append((segments[1:], value))
    if isinstance(obj, tuple):
        items = list(obj)
        for index, sub in groups.items():
            items[index] = replace_fields(items[index], sub, prefix + (index,))
        return tuple(items)
    kwargs = {name: replace_fields(getattr(obj, name), sub, prefix + (name,)) for name, sub in groups.items()}
    try:
        return dataclasses.replace(obj, **kwargs)
    except (ValueError, TypeError) as error:
        message = str(error)
        # The dataclass names its own field first ("mass_kg: ...", "wind[0]: ..."): prefix it with where it lives.
        head = message.split(":", 1)[0]
        names = {f.name for f in dataclasses.fields(obj)}
        if _PATH.fullmatch(head) and parse_path(head)[0] in names:
            raise FieldError(format_path(prefix + parse_path(head)), message.split(":", 1)[1].strip()) from None
        raise FieldError(format_path(prefix), message) from None


def relative_value(factor: Any, base_value: Any, where: str) -> Any:
    """``factor * base_value`` (a scalar factor scales every component of a vector)."""
    try:
        scale = np.asarray(factor, dtype=float)
        base = np.asarray(base_value, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is inf, which the field refuses
            return plain(scale * base) if base.ndim else float(scale * base)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: relative = true needs numbers, got {factor!r} for base {base_value!r}") from None


def check_value(scenario: Any, segments: tuple, value: Any) -> None:
    """Refuse a ``value`` that the field at ``segments`` of ``scenario`` cannot hold, whatever the other fields hold.

    The dataclass that holds the field checks it (an obstacle or wind table is built into its
    model); the scenario's checks that relate fields to each other (a start clear of the
    obstacles, a sampled wind's length against the duration) are left to each run, where
    those fields have their values.

    Raises
    ------
    FieldError
        Naming the field's path.
    """
    holder, depth, node = scenario, 0, scenario
    for i, step in enumerate(segments[:-1]):
        node = node[step] if isinstance(step, int) else getattr(node, step)
        if dataclasses.is_dataclass(node):
            holder, depth = node, i + 1
    if holder is scenario:
        given = plain(value)
        if segments[0] in _MODEL_KINDS and len(segments) <= 2 and \
                _built_obstacles_and_winds(tuple(segments), given) is not given:  # tables, built into models
            return
        holder = dataclasses.replace(scenario, obstacles=scenario.obstacles if segments[0] == "obstacles" else (),
                                     wind=scenario.wind if segments[0] == "wind" else ())
    replace_fields(holder, [(tuple(segments[depth:]), value)], tuple(segments[:depth]))
