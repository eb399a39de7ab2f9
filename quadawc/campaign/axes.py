"""One ``[[axis]]`` table of a sweep spec made into an :class:`~quadawc.campaign.spec.Axis`.

An axis names its field (``field``, or ``fields`` varied together) and either grid values
(``values``, or ``start``/``stop`` with ``num`` or ``step``) or a ``distribution`` with its
parameters (drawn per run, or ``samples`` draws used as a grid). Each field must exist in
the base scenario, or be a parameter of the ``[world]`` generator. The field ``vehicle`` takes
the names of vehicle presets (:data:`quadawc.model.presets.PRESETS`) as grid values, each
made into its :class:`~quadawc.model.vehicle.Vehicle`, and recorded in ``vehicle:name``.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from quadawc.campaign.distributions import DISTRIBUTIONS, check_distribution, draw, stream
from quadawc.campaign.paths import check_value, get_field, kind_of, parse_path, plain, relative_value
from quadawc.campaign.spec import Axis, SweepError, WorldSpec, world_keywords
from quadawc.model.presets import preset
from quadawc.scenario.scenario import Scenario
from quadawc.validate import LIMITS, boolean, integer, is_number, number, shown, string

__all__ = ["AXIS_KEYS", "parse_axis"]

_DISTRIBUTION_KEYS = tuple(dict.fromkeys(itertools.chain.from_iterable(DISTRIBUTIONS.values())))
#: The keys an ``[[axis]]`` table may hold.
AXIS_KEYS = {"field", "fields", "label", "names", "values", "start", "stop", "num", "step", "distribution", "samples",
             "relative", *_DISTRIBUTION_KEYS}


def _span(start: Any, stop: Any, name: str) -> float:
    """``stop - start`` as a float, refused unless finite (``start = -1e308``, ``stop = 1e308`` overflow)."""
    span = float(stop) - float(start)  # Python floats: an overflow is inf, without a warning
    if not math.isfinite(span):
        raise SweepError(f"{name}: stop - start must be a finite number, got start={start!r}, stop={stop!r}")
    return span


def _linspace(start: Any, stop: Any, num: int, name: str) -> tuple:
    """``num`` values from ``start`` to ``stop``: integers where they fall on integers."""
    if num > LIMITS.campaign_runs:
        raise SweepError(f"{name}: {num} values, more than the {LIMITS.campaign_runs} runs a campaign may have")
    _span(start, stop, name.removesuffix(".num") + ".stop")
    if num == 1:
        return (start,)
    if all(isinstance(v, int) for v in (start, stop)) and (stop - start) % (num - 1) == 0:
        return tuple(start + k * (stop - start) // (num - 1) for k in range(num))
    return tuple(float(v) for v in np.linspace(float(start), float(stop), num))


def _arange(start: Any, stop: Any, step: Any, name: str) -> tuple:
    """The values from ``start`` to ``stop`` (included, to rounding) by ``step``."""
    number(name, step, error=SweepError)
    span = _span(start, stop, name.removesuffix(".step") + ".stop")
    if step == 0 or span * step < 0:
        raise SweepError(f"{name}: expected a finite non-zero number towards stop, got {step!r}")
    ratio = span / float(step)
    count = math.floor(ratio + 1e-9) + 1 if math.isfinite(ratio) else math.inf
    if count > LIMITS.campaign_runs:
        raise SweepError(f"{name}: gives {count:.3g} values, more than the {LIMITS.campaign_runs} runs a campaign may "
                         "have")
    count = int(count)
    if all(isinstance(v, int) for v in (start, stop, step)):
        return tuple(start + k * step for k in range(count))
    return tuple(round(start + k * step, 12) for k in range(count))


def _grid_values(table: dict, where: str, source: str) -> tuple:
    """A grid axis's values: ``values``, or ``start``/``stop`` with ``num`` or ``step``."""
    if "values" in table:
        for key in ("start", "stop", "num", "step"):
            if key in table:
                raise SweepError.at(source, where, f"give values or start/stop/num (or step), not both ({key!r})")
        values = table["values"]
        if not isinstance(values, list) or not values:
            raise SweepError.at(source, f"{where}.values", f"expected a non-empty array, got {values!r}")
        return tuple(plain(v) for v in values)
    for key in ("start", "stop"):
        if key not in table:
            raise SweepError.at(source, where, "needs values = [...], start/stop with num or step, or a distribution")
        number(f"{source}: {where}.{key}", table[key], error=SweepError)
    if ("num" in table) == ("step" in table):
        raise SweepError.at(source, where, "a grid needs exactly one of num and step")
    if "num" in table:
        name = f"{source}: {where}.num"
        return _linspace(table["start"], table["stop"], integer(name, table["num"], minimum=1, error=SweepError), name)
    return _arange(table["start"], table["stop"], table["step"], f"{source}: {where}.step")


def _preset_vehicles(fields: list[str], values: tuple, where: str, source: str) -> tuple[tuple, tuple[str, ...]]:
    """The grid ``values`` with each preset name of the field ``vehicle`` made into its Vehicle, and those names."""
    if "vehicle" not in fields:
        return values, ()
    position = fields.index("vehicle")
    built, names = [], []
    for k, value in enumerate(values):
        items = list(value) if len(fields) > 1 else [value]
        try:
            items[position] = preset(items[position], f"{where}.values[{k}]")
        except ValueError as error:
            raise SweepError(f"{source}: {error}") from None
        names.append(value[position] if len(fields) > 1 else value)
        built.append(tuple(items) if len(fields) > 1 else items[0])
    return tuple(built), tuple(names)


def _check_field(name: str, source: str, where: str, base: Scenario, world: WorldSpec | None,
                 relative: bool) -> None:
    """Refuse a field path that the base scenario (or the ``[world]`` generator) does not have."""
    try:
        segments = parse_path(name)
    except ValueError as error:
        raise SweepError.at(source, where, str(error)) from None
    if segments[0] == "world":
        if world is None:
            raise SweepError.at(source, where, f"field {name!r} needs a [world] table")
        keywords = world_keywords(world.generator)
        if len(segments) != 2 or segments[1] not in keywords:
            raise SweepError.at(source, where, f"unknown field {name!r}; [world] generator {world.generator!r} takes "
                                               f"{', '.join(sorted(keywords))}")
        if relative:
            raise SweepError.at(source, f"{where}.relative", "not for world parameters")
        return
    try:
        current = get_field(base, segments, name)
    except ValueError as error:
        raise SweepError.at(source, where, str(error)) from None
    if relative and not (is_number(current) or (isinstance(current, tuple) and all(is_number(v) for v in current))):
        raise SweepError.at(source, f"{where}.relative", f"needs a numeric field; {name} is {kind_of(current)}")


def _grid_axis(index: int, fields: list[str], label: str, table: dict, where: str, source: str,
               relative: bool, params: dict) -> Axis:
    """An axis without a distribution: the grid of its values."""
    for key in ("samples", *params):
        if key != "values" and key in table:
            raise SweepError.at(source, f"{where}.{key}", "only with a distribution")
    values = _grid_values(table, where, source)
    names = table.get("names", [])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or (
            names and len(names) != len(values)):
        raise SweepError.at(source, f"{where}.names", f"expected {len(values)} strings, one per value, got {names!r}")
    if len(fields) > 1:
        for v in values:
            if not isinstance(v, tuple) or len(v) != len(fields):
                raise SweepError.at(source, f"{where}.values", f"each value must list {len(fields)} values, got {v!r}")
    values, presets = _preset_vehicles(fields, values, where, source)
    if presets and not names and fields[0] == "vehicle":
        names = presets  # recorded in the column vehicle:name
    return Axis(index, tuple(fields), label, "grid", values, relative=relative, names=tuple(names))


def _check_choices(fields: list[str], values: list, where: str, source: str, base: Scenario, relative: bool) -> None:
    """Every value of a ``choice`` axis, checked now as its field takes it (not only the values drawn).

    A value of several fields lists one per field. World parameters are checked when a world
    is generated, which every run does before any flies.
    """
    for k, value in enumerate(values):
        if len(fields) > 1 and (not isinstance(value, list) or len(value) != len(fields)):
            raise SweepError.at(source, f"{where}.values[{k}]",
                                f"expected {len(fields)} values, one per field, got {shown(value)}")
        for name, v in zip(fields, value if len(fields) > 1 else [value]):
            segments = parse_path(name)
            if segments[0] == "world":
                continue
            try:
                if relative:
                    v = relative_value(v, get_field(base, segments, name), f"{where}.values[{k}]")
                check_value(base, segments, v)
            except ValueError as error:
                raise SweepError.at(source, f"{where}.values[{k}]", str(error).removeprefix(f"{where}.values[{k}]: "))\
                    from None


def _random_axis(index: int, fields: list[str], label: str, table: dict, where: str, source: str,
                 relative: bool, params: dict, seed: int, base: Scenario, room: int) -> Axis:
    """An axis with a distribution: drawn per run, or its ``samples`` draws used as a grid."""
    for key in ("start", "stop", "num", "step", "names"):
        if key in table:
            raise SweepError.at(source, f"{where}.{key}", "not with a distribution")
    if "vehicle" in fields:
        raise SweepError.at(source, f"{where}.distribution", "the field vehicle takes values = [...] of preset names "
                                                             "(a grid; repeats replicate it), not a distribution")
    distribution = table["distribution"]
    check_distribution(distribution, params, where, source, len(fields))
    for key in params:
        if key not in DISTRIBUTIONS[distribution]:
            raise SweepError.at(source, f"{where}.{key}", f"not a parameter of distribution {distribution!r} (which "
                                                          f"takes {', '.join(DISTRIBUTIONS[distribution]) or 'none'})")
    if distribution == "choice":
        _check_choices(fields, params["values"], where, source, base, relative)
    axis = Axis(index, tuple(fields), label, "random", distribution=distribution, parameters=params,
                relative=relative)
    if "samples" not in table:
        return axis
    samples = integer(f"{source}: {where}.samples", table["samples"], minimum=1, error=SweepError)
    if samples > room:  # checked before any value is drawn
        raise SweepError.at(source, f"{where}.samples", f"{samples} draws give more than the {LIMITS.campaign_runs} "
                                                         "runs a campaign may have (with the repeats and the grid "
                                                         "axes before it)")
    # A fixed set of draws, used as a grid: seeded by the spec's seed and the field.
    rng = np.random.default_rng([seed, 2, stream(fields)])
    values = tuple(draw(axis, rng)[0] for _ in range(samples))
    return Axis(index, tuple(fields), label, "grid", values, distribution=distribution, parameters=params,
                relative=relative)


def parse_axis(index: int, table: Any, source: str, base: Scenario, world: WorldSpec | None, seed: int,
               room: int = LIMITS.campaign_runs) -> Axis:
    """The ``index``-th ``[[axis]]`` table of the spec file ``source``, checked against ``base`` and ``world``.

    ``room`` is the most values the axis may have (the runs left to the campaign by the
    repeats and the axes before it): ``samples`` beyond it are refused before any is drawn.

    Raises
    ------
    SweepError
        Naming the spec file, the axis with its fields, and the key at fault.
    """
    where = f"axis[{index}]"
    if not isinstance(table, dict):
        raise SweepError.at(source, where, f"expected a table ([[axis]]), got {table!r}")
    for key in table:
        if key not in AXIS_KEYS:
            raise SweepError.at(source, f"{where}.{key}",
                                f"unknown key; expected one of {', '.join(sorted(AXIS_KEYS))}")
    if ("field" in table) == ("fields" in table):
        raise SweepError.at(source, where, "needs field = \"...\" (or fields = [...] varied together)")
    fields = [table["field"]] if "field" in table else table["fields"]
    if not isinstance(fields, list) or not fields or not all(isinstance(f, str) for f in fields):
        raise SweepError.at(source, f"{where}.fields", f"expected an array of field paths, got {fields!r}")
    where = f"axis[{index}] ({', '.join(fields)})"
    relative = boolean(f"{source}: {where}.relative", table.get("relative", False), error=SweepError)
    for name in fields:
        _check_field(name, source, where, base, world, relative)
    label = string(f"{source}: {where}.label", table.get("label", ", ".join(fields)), error=SweepError)
    params = {k: table[k] for k in _DISTRIBUTION_KEYS if k in table}
    if table.get("distribution") is None:
        return _grid_axis(index, fields, label, table, where, source, relative, params)
    return _random_axis(index, fields, label, table, where, source, relative, params, seed, base, room)
