"""Scenario files: TOML in, frozen :class:`~quadawc.scenario.scenario.Scenario` out, with exact errors.

A scenario file has top-level keys ``name``, ``case`` (1, 2 or 3: a shortcut for
``saturation`` and ``strategy``), ``saturation``, ``strategy``, ``awc_deadzone``
(``"box"`` or ``"propeller"``), ``awc_loop`` (``"exact"``, ``"delayed"`` or ``"open"``),
``awc_box_limits`` (4 numbers), ``controller`` (``"paper"`` or ``"px4"``), ``start_m``,
``destination_m``, ``ground_z_m`` (the ground plane's z in m, k down; no ground when absent), ``vehicle`` (a preset's
name, ``vehicle = "crazyflie-2"``: :data:`quadawc.model.presets.PRESETS`, ``docs/vehicles.md``), and the tables
``[vehicle]`` (its fields; with ``preset = "..."`` the fields given change that preset's), ``[gains]``, ``[guidance]``,
``[sensor]``, ``[simulation]``, ``[controller_options]``, ``[[motor_failures]]`` (``rotor``, ``time_s``,
``speed_fraction``: :class:`~quadawc.scenario.scenario.MotorFailure`) (PX4's anti-windup switches,
:class:`~quadawc.scenario.scenario.ControllerOptions`) (``gains = "design"`` instead of a ``[gains]`` table asks for
AWC gains designed for the coupled saturation and the scenario's ``awc_deadzone``, certified
by the LMIs: :func:`quadawc.design.gains.saturation_designed_gains`), ``[[obstacles]]`` (each with
``type = "sphere" | "box" | "cylinder"``) and ``[[wind]]`` (``type = "rectangular_gust" | "constant" | "one_minus_cosine" | "dryden"``). Each table's
keys are the fields of the matching dataclass; ``examples/paper.toml`` shows them all.

Every problem — a missing file, invalid TOML, an unknown key, a wrong type, a value out
of range, a start inside an obstacle — raises :class:`ConfigError` whose message names
the file and the field.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import typing
from pathlib import Path
from typing import Any, Callable

from quadawc.scenario.scenario import (AWC_DEADZONES, ControllerOptions, Gains, Guidance, MotorFailure, Scenario,
                                       Simulation, paper_case)
from quadawc.validate import annotated, choice, integer, kind, shown
from quadawc.model.sensor import Sensor
from quadawc.model.vehicle import Vehicle
from quadawc.model.presets import PRESETS, preset
from quadawc.model.rotors import ROTOR_LAYOUTS, RotorLayout
from quadawc.model.wind import ConstantWind, DrydenTurbulence, OneMinusCosineGust, RectangularGust
from quadawc.model.world import Box, Cylinder, Sphere

__all__ = ["ConfigError", "load_scenario", "load_vehicle", "build_vehicle", "build_rotor_layout", "scenario_from_dict", "read_toml",
           "read_text", "build_list", "OBSTACLE_KINDS", "WIND_KINDS"]


#: The largest scenario or sweep file read (bytes).
MAX_FILE_BYTES = 16 * 1024**2


class ConfigError(ValueError):
    """A scenario file that cannot be used; the message names the file and the field."""


_TABLES = {"vehicle": Vehicle, "gains": Gains, "guidance": Guidance, "sensor": Sensor, "simulation": Simulation,
           "controller_options": ControllerOptions}
#: The obstacle models of ``[[obstacles]]``, by their ``type``.
OBSTACLE_KINDS = {"sphere": Sphere, "box": Box, "cylinder": Cylinder}
#: The wind models of ``[[wind]]``, by their ``type``.
WIND_KINDS = {"rectangular_gust": RectangularGust, "constant": ConstantWind, "one_minus_cosine": OneMinusCosineGust,
              "dryden": DrydenTurbulence}
_TOP_LEVEL = {"name", "case", "saturation", "strategy", "awc_deadzone", "awc_loop", "awc_box_limits", "start_m",
              "destination_m", "ground_z_m", "controller", "obstacles", "wind", "motor_failures", *_TABLES}


def _build(cls: type, table: Any, where: str, skip: tuple[str, ...] = (), base: Any = None) -> Any:
    """Construct dataclass ``cls`` from a TOML table, naming ``where`` in every error.

    With ``base`` (an instance of ``cls``), the table's keys change that instance's fields.
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table, got {kind(table)} {shown(table)}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for key, value in table.items():
        if key in skip:
            continue
        if key not in names:
            raise ConfigError(f"{where}: unknown key {key!r}; expected one of {', '.join(names)}")
        kwargs[key] = annotated(f"{where}.{key}", value, hints[key], error=ConfigError)
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in kwargs and f.name not in skip
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing and base is None:
        raise ConfigError(f"{where}: missing key {missing[0]!r} (a {cls.__name__} needs {', '.join(missing)})")
    try:
        return cls(**kwargs) if base is None else dataclasses.replace(base, **kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as error:
        raise ConfigError(f"{where}.{error}" if str(error).split(":")[0] in names else f"{where}: {error}") from None


def build_list(items: Any, kinds: dict[str, type], where: str,
               extra: Callable[[str, dict, str], dict] | None = None) -> tuple:
    """Models built from an array of TOML tables, each naming its model with ``type``.

    Parameters
    ----------
    items : list of dict
        The tables, as in ``[[obstacles]]`` or ``[[wind]]``.
    kinds : dict
        ``type`` -> model dataclass (:data:`OBSTACLE_KINDS`, :data:`WIND_KINDS`).
    where : str
        The array's name in error messages (``"wind"``: the items are ``wind[0]``, ...).
    extra : callable, optional
        ``extra(type, table, where_item) -> table``, applied to a copy of each table before it
        is built (the wind's gusts given in propeller thrusts).

    Returns
    -------
    tuple
        One model per table.

    Raises
    ------
    ConfigError
        Naming the item and field at fault.
    """
    if not isinstance(items, list):
        raise ConfigError(f"{where}: expected an array of tables ([[{where.split(': ')[-1]}]]), got {kind(items)}")
    built = []
    for i, item in enumerate(items):
        here = f"{where}[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{here}: expected a table, got {kind(item)} {shown(item)}")
        model = item.get("type")
        if not isinstance(model, str) or model not in kinds:
            raise ConfigError(f"{here}.type: expected one of {', '.join(map(repr, kinds))}, got {shown(model)}")
        table = dict(item)
        if extra is not None:
            table = extra(model, table, here)
        built.append(_build(kinds[model], table, here, skip=("type",)))
    return tuple(built)


def build_vehicle(value: Any, where: str = "vehicle") -> Vehicle:
    """The :class:`Vehicle` that a scenario file's ``vehicle`` gives.

    ``vehicle = "crazyflie-2"`` is a preset of :data:`quadawc.model.presets.PRESETS`; a
    ``[vehicle]`` table gives :class:`Vehicle` fields, over the paper's vehicle, or over the
    preset that its key ``preset`` names.

    Raises
    ------
    ConfigError
        Naming ``where`` and the key at fault; an unknown preset's message lists the known ones.
    """
    if isinstance(value, str):
        try:
            return preset(value, where)
        except ValueError as error:
            raise ConfigError(str(error)) from None
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: expected a table of Vehicle fields or a preset's name "
                          f"({', '.join(map(repr, PRESETS))}), got {kind(value)} {shown(value)}")
    names = ["preset", *(f.name for f in dataclasses.fields(Vehicle))]
    for key in value:
        if key not in names:
            raise ConfigError(f"{where}: unknown key {key!r}; expected one of {', '.join(names)}")
    base = None
    if "preset" in value:
        try:
            base = preset(value["preset"], f"{where}.preset")
        except ValueError as error:
            raise ConfigError(str(error)) from None
    vehicle = _build(Vehicle, value, where, skip=("preset", "rotor_layout"), base=base)
    if "rotor_layout" in value:
        layout = build_rotor_layout(value["rotor_layout"], f"{where}.rotor_layout")
        try:
            vehicle = dataclasses.replace(vehicle, rotor_layout=layout)
        except ValueError as error:
            raise ConfigError(f"{where}.{error}") from None
    return vehicle


def build_rotor_layout(value: Any, where: str = "vehicle.rotor_layout") -> str | RotorLayout:
    """A vehicle's ``rotor_layout``: a name of :data:`quadawc.model.rotors.ROTOR_LAYOUTS`, or a table
    ``{positions = [[x, y], ...], spins = [1, -1, ...], name = "..."}`` (positions in arm lengths)."""
    if isinstance(value, str):
        if value not in ROTOR_LAYOUTS:
            raise ConfigError(f"{where}: expected one of {', '.join(map(repr, ROTOR_LAYOUTS))} or a table of "
                              f"positions and spins, got {shown(value)}")
        return value
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: expected a layout's name or a table of positions and spins, got {kind(value)} "
                          f"{shown(value)}")
    for key in value:
        if key not in ("name", "positions", "spins"):
            raise ConfigError(f"{where}: unknown key {key!r}; expected one of name, positions, spins")
    for key in ("positions", "spins"):
        if key not in value:
            raise ConfigError(f"{where}: missing key {key!r} (a rotor layout needs positions and spins)")
    try:
        return RotorLayout(value.get("name", "custom"), value["positions"], value["spins"])
    except ValueError as error:
        message = str(error)
        raise ConfigError(f"{where}{message.removeprefix('rotor_layout')}" if message.startswith("rotor_layout")
                          else f"{where}: {message}") from None


def scenario_from_dict(data: dict, source: str = "<scenario>") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML ``data``; errors name ``source`` and the field."""
    prefix = f"{source}: "
    try:
        return _scenario(data, prefix)
    except ConfigError as error:
        message = str(error)
        raise ConfigError(message if message.startswith(prefix) else prefix + message) from None


def _scenario(data: dict, prefix: str) -> Scenario:
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix}expected a table of scenario keys, got {kind(data)} {shown(data)}")
    for key in data:
        if key not in _TOP_LEVEL:
            raise ConfigError(f"{prefix}unknown key {key!r}; expected one of {', '.join(sorted(_TOP_LEVEL))}")
    parts: dict[str, Any] = {}
    for key, cls in _TABLES.items():
        if key == "vehicle" and key in data:
            parts[key] = build_vehicle(data[key])
        elif key in data and not (key == "gains" and data[key] == "design"):
            parts[key] = _build(cls, data[key], key)
    vehicle = parts.get("vehicle", Vehicle())
    if data.get("gains") == "design":
        # K_A, K_a chosen from the coupled saturation for this vehicle and the scenario's AWC
        # deadzone, certified by the LMIs of Theorems 3.1 and 3.2.
        from quadawc.design import DesignError, saturation_designed_gains

        deadzone = choice("awc_deadzone", data.get("awc_deadzone", "box"), AWC_DEADZONES, error=ConfigError)
        try:
            parts["gains"], _, _ = saturation_designed_gains(vehicle, deadzone)
        except (DesignError, ValueError) as error:
            raise ConfigError(f"gains = \"design\": {error}") from None

    def gust_magnitude(model: str, table: dict, here: str) -> dict:
        # A gust may be given as a multiple of one propeller's maximum thrust, as the paper does.
        if model in ("rectangular_gust", "one_minus_cosine") and "magnitude_propeller_thrusts" in table:
            if "magnitude_n" in table:
                raise ConfigError(f"{here}: give magnitude_n or magnitude_propeller_thrusts, not both")
            fraction = annotated(f"{here}.magnitude_propeller_thrusts", table.pop("magnitude_propeller_thrusts"), float,
                                 error=ConfigError)
            table["magnitude_n"] = fraction * vehicle.max_propeller_thrust_n
        return table

    if "obstacles" in data:
        parts["obstacles"] = build_list(data["obstacles"], OBSTACLE_KINDS, "obstacles")
    if "motor_failures" in data:
        failures = data["motor_failures"]
        if not isinstance(failures, list):
            raise ConfigError(f"motor_failures: expected an array of tables ([[motor_failures]]), got {kind(failures)}")
        parts["motor_failures"] = tuple(_build(MotorFailure, item, f"motor_failures[{i}]")
                                        for i, item in enumerate(failures))
    if "wind" in data:
        parts["wind"] = build_list(data["wind"], WIND_KINDS, "wind", gust_magnitude)
    for key, annotation in (("name", str), ("saturation", bool), ("strategy", str), ("awc_deadzone", str),
                            ("awc_loop", str), ("awc_box_limits", tuple[float, float, float, float]),
                            ("start_m", tuple[float, float, float]), ("destination_m", tuple[float, float, float]),
                            ("ground_z_m", float), ("controller", str)):
        if key in data:
            parts[key] = annotated(key, data[key], annotation, error=ConfigError)
    if "case" in data:
        case = integer("case", data["case"], error=ConfigError)
        try:
            chosen = paper_case(case)
        except ValueError as error:
            raise ConfigError(str(error)) from None
        implied = {"saturation": chosen.saturation, "strategy": chosen.strategy}
        for key, value in implied.items():
            if key in parts and parts[key] != value and not (key == "strategy" and case == 1):
                raise ConfigError(f"{key}: {parts[key]!r} contradicts case = {case}")
            parts.setdefault(key, value)
    try:
        return Scenario(**parts)
    except ValueError as error:
        raise ConfigError(str(error)) from None


def read_text(path: str | Path, error: type[ValueError] = ConfigError, what: str = "a TOML file",
              limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of the regular file ``path`` of at most ``limit`` bytes; otherwise ``error`` naming it.

    A device or a FIFO (``/dev/zero``) is refused before it is opened, a larger file after
    ``limit + 1`` bytes: neither is ever read whole.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip() or "\0" in str(path):
        raise error(f"expected the name of {what}, got {shown(path)}")
    path = Path(path)
    try:
        if path.exists() and not path.is_dir() and not path.is_file():
            raise error(f"{path}: not a regular file, expected {what}")
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
        if len(data) > limit:
            raise error(f"{path}: larger than {limit / 1024**2:g} MiB, too large for {what}")
        return data.decode("utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, expected {what}") from None
    except (OSError, UnicodeDecodeError) as problem:
        raise error(f"{path}: cannot read: {problem}") from None


def read_toml(path: str | Path, error: type[ValueError] = ConfigError) -> tuple[dict, str]:
    """Parsed TOML and its text; a missing, unreadable or invalid file raises ``error`` naming it."""
    text = read_text(path, error, "a TOML file")
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as problem:
        raise error(f"{path}: invalid TOML: {problem}") from None
    except RecursionError:
        raise error(f"{path}: invalid TOML: arrays or tables nested too deeply") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file.

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, or any field is unknown, of the wrong
        type or out of range; the message names the file and the field.
    """
    data, _ = read_toml(path)
    if not data:
        raise ConfigError(f"{path}: no keys: a scenario file says at least what it changes of the defaults "
                          "(examples/paper.toml shows every key)")
    return scenario_from_dict(data, str(path))


def load_vehicle(path: str | Path) -> Vehicle:
    """Read a :class:`Vehicle` from the ``[vehicle]`` table of a TOML file (other tables are ignored).

    Raises
    ------
    ConfigError
        As :func:`load_scenario`.
    """
    path = Path(path)
    data, _ = read_toml(path)
    if "vehicle" not in data:
        raise ConfigError(f"{path}: no [vehicle] table")
    try:
        return build_vehicle(data["vehicle"])
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from None
