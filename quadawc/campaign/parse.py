"""Sweep specification files (TOML, ``docs/sweep.md``) read into a :class:`~quadawc.campaign.spec.SweepSpec`.

A spec is a base scenario (``base = "paper"`` with ``case`` and ``layout``, a scenario
file, or a ``[base]`` table), fixed changes to it (``[set]``; ``vehicle = "x500"`` sets a
preset), axes (``[[axis]]``, :mod:`quadawc.campaign.axes`), a ``seed``, a number of
``repeats``, whether random axes draw per replicate or per run (``random_per``), an
optional random world (``[world]``, :mod:`quadawc.scenario.random_worlds`) and the runs
that keep a time series (``[timeseries]``).
Every check happens here, before any run is built; each error names the file and the key.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from quadawc.sim.layout import COLUMNS
from quadawc.campaign.axes import parse_axis
from quadawc.campaign.paths import FieldError, flatten_table, format_path, get_field, parse_path, replace_fields
from quadawc.campaign.spec import (SweepError, SweepSpec, TimeSeriesSpec, WorldSpec, campaign_size,
                                   check_world_size, world_keywords)
from quadawc.scenario.config import ConfigError, load_scenario, read_toml, scenario_from_dict
from quadawc.model.presets import preset
from quadawc.scenario.paper import paper
from quadawc.scenario.scenario import Scenario, paper_case
from quadawc.scenario.random_worlds import GENERATORS
from quadawc.validate import LIMITS, choice, integer, shown, string

__all__ = ["load_spec", "spec_from_dict"]

_TOP_LEVEL = {"name", "description", "base", "case", "layout", "seed", "repeats", "random_per", "set", "axis",
              "world", "timeseries"}


def _paper_base(data: dict, source: str) -> Scenario:
    """The paper's scenario of ``case`` (default 3) on ``layout`` (default "default")."""
    case = integer(f"{source}: case", data.get("case", 3), error=SweepError)
    layout = data.get("layout", "default")
    try:
        paper_case(case)
    except ValueError as error:
        raise SweepError.at(source, "case", str(error).removeprefix("case: ")) from None
    string(f"{source}: layout", layout, error=SweepError)
    try:
        return paper(case, layout=layout)
    except ValueError as error:
        raise SweepError.at(source, "layout" if str(error).startswith("layout") else "base", str(error)) from None


def _base_scenario(data: dict, source: str, base_dir: Path) -> Scenario:
    """The scenario that ``base`` names: the paper's, a scenario file (relative to ``base_dir``) or a table."""
    base = data.get("base")
    if base is None:
        raise SweepError.at(source, "base", 'required: "paper", a scenario file, or a [base] table')
    if base != "paper":
        for key in ("case", "layout"):
            if key in data:
                raise SweepError.at(source, key, 'only with base = "paper"')
    try:
        if base == "paper":
            return _paper_base(data, source)
        if isinstance(base, str):
            path = Path(base)
            return load_scenario(path if path.is_absolute() else base_dir / path)
        if isinstance(base, dict):
            return scenario_from_dict(base, f"{source} [base]")
    except ConfigError as error:
        raise SweepError(f"{source}: base: {error}") from None
    raise SweepError.at(source, "base", f'expected "paper", a file name or a table, got {base!r}')


def _check_overlaps(paths: list[tuple[tuple, str]], source: str) -> None:
    """Refuse a field set twice, or a field and a part of it (``gains`` and ``gains.k_A``)."""
    for (a, where_a), (b, where_b) in itertools.combinations(paths, 2):
        shorter = min(len(a), len(b))
        if a[:shorter] == b[:shorter]:
            raise SweepError.at(source, where_b, f"field {format_path(b)} is also set by {where_a}")


def _apply_set(fixed: Any, base: Scenario, source: str) -> Scenario:
    """``base`` with the fixed changes of the ``[set]`` table."""
    if not isinstance(fixed, dict):
        raise SweepError.at(source, "set", f"expected a table of field = value, got {fixed!r}")
    changes = []
    for path, value in flatten_table(fixed).items():
        try:
            segments = parse_path(path)
            get_field(base, segments, path)
        except ValueError as error:
            raise SweepError.at(source, f"set.{path}", str(error)) from None
        if segments == ("vehicle",):  # a preset's name
            try:
                value = preset(value, "")
            except ValueError as error:
                raise SweepError.at(source, f"set.{path}", f"is a table of Vehicle fields or a preset's name: "
                                                           f"{error}") from None
        changes.append((segments, value))
    _check_overlaps([(p, f"set.{format_path(p)}") for p, _ in changes], source)
    if not changes:
        return base
    try:
        return replace_fields(base, changes)
    except FieldError as error:
        where = f"set.{error.path}" if error.path else "set"
        raise SweepError.at(source, where, str(error).split(": ", 1)[-1]) from None


def _parse_world(table: Any, source: str) -> WorldSpec:
    """The ``[world]`` table: a generator of :data:`quadawc.scenario.random_worlds.GENERATORS`, its mode and parameters."""
    if not isinstance(table, dict):
        raise SweepError.at(source, "world", f"expected a table, got {table!r}")
    generator = choice(f"{source}: world.generator", table.get("generator"), GENERATORS, error=SweepError)
    mode = choice(f"{source}: world.mode", table.get("mode", "replace"), ("replace", "add"), error=SweepError)
    allowed = world_keywords(generator)
    params = {}
    for key, value in table.items():
        if key in ("generator", "mode"):
            continue
        if key not in allowed:
            raise SweepError.at(source, f"world.{key}", f"unknown key; generator {generator!r} takes generator, mode, "
                                                        f"{', '.join(sorted(allowed))}")
        params[key] = value
    check_world_size(params, f"{source}: world")
    return WorldSpec(generator, params, mode)


def _parse_timeseries(table: Any, source: str) -> TimeSeriesSpec:
    """The ``[timeseries]`` table: which runs keep a time series, how often logged, which columns."""
    if not isinstance(table, dict):
        raise SweepError.at(source, "timeseries", f"expected a table, got {table!r}")
    for key in table:
        if key not in ("runs", "every", "log_every", "columns"):
            raise SweepError.at(source, f"timeseries.{key}", "unknown key; expected runs, every, log_every, columns")
    runs = table.get("runs", [])
    if not isinstance(runs, list):
        raise SweepError.at(source, "timeseries.runs", f"expected an array of run ids (integers >= 0), got {runs!r}")
    for i, run in enumerate(runs):
        integer(f"{source}: timeseries.runs[{i}]", run, minimum=0, error=SweepError)
    every = table.get("every")
    if every is not None:
        integer(f"{source}: timeseries.every", every, minimum=1, error=SweepError)
    log_every = integer(f"{source}: timeseries.log_every", table.get("log_every", 10), minimum=1, error=SweepError)
    columns = table.get("columns", [])
    if not isinstance(columns, list) or any(c not in COLUMNS for c in columns):
        bad = [c for c in columns if c not in COLUMNS] if isinstance(columns, list) else columns
        raise SweepError.at(source, "timeseries.columns", f"unknown column(s) {shown(bad)}; see quadawc.COLUMNS")
    repeated = sorted({c for c in columns if columns.count(c) > 1})
    if repeated:  # a Parquet file holds each column once
        raise SweepError.at(source, "timeseries.columns", f"column(s) {repeated!r} given more than once")
    return TimeSeriesSpec(tuple(runs), every, log_every, tuple(columns))


def _parse_counts(data: dict, source: str) -> tuple[int, int, str]:
    """``seed``, ``repeats`` and ``random_per``."""
    seed = integer(f"{source}: seed", data.get("seed", 0), minimum=0, error=SweepError)
    repeats = integer(f"{source}: repeats", data.get("repeats", 1), minimum=1, error=SweepError)
    if repeats > LIMITS.campaign_runs:
        raise SweepError.at(source, "repeats", f"{repeats} replicates, more than the {LIMITS.campaign_runs} runs a "
                                               "campaign may have")
    random_per = choice(f"{source}: random_per", data.get("random_per", "replicate"), ("replicate", "run"),
                        error=SweepError)
    return seed, repeats, random_per


def spec_from_dict(data: dict, source: str = "<sweep>", base_dir: str | Path = ".", text: str | None = None
                   ) -> SweepSpec:
    """Parse a sweep specification from TOML ``data`` (paths relative to ``base_dir``).

    Parameters
    ----------
    data : dict
        The parsed TOML.
    source : str
        The spec's file name, in messages; it also names the campaign unless ``name`` does.
    base_dir : path
        The folder that a scenario file named by ``base`` is relative to.
    text : str, optional
        The file's text, copied into the results folder (otherwise a TOML text of ``data``).

    Returns
    -------
    SweepSpec

    Raises
    ------
    SweepError
        Naming ``source`` and the key, axis or field at fault.
    """
    if not isinstance(data, dict):
        raise SweepError(f"{source}: expected a table of keys, got {data!r}")
    for key in data:
        if key not in _TOP_LEVEL:
            raise SweepError.at(source, key, f"unknown key; expected one of {', '.join(sorted(_TOP_LEVEL))}")
    base = _base_scenario(data, source, Path(base_dir))
    seed, repeats, random_per = _parse_counts(data, source)
    name = string(f"{source}: name", data.get("name", Path(source).stem if source != "<sweep>" else "sweep"),
                  error=SweepError)
    description = string(f"{source}: description", data.get("description", ""), error=SweepError)
    base = _apply_set(data.get("set", {}), base, source)
    world = _parse_world(data["world"], source) if "world" in data else None
    axes_data = data.get("axis", [])
    if not isinstance(axes_data, list):
        raise SweepError.at(source, "axis", "expected an array of tables ([[axis]])")
    axes = []
    for i, table in enumerate(axes_data):
        room = max(LIMITS.campaign_runs // campaign_size(tuple(axes), repeats), 1)
        axes.append(parse_axis(i, table, source, base, world, seed, room))
    axes = tuple(axes)
    runs = campaign_size(axes, repeats)
    if runs > LIMITS.campaign_runs:
        raise SweepError.at(source, "axis", f"{runs:.3g} runs (the grid axes' lengths x repeats), more than the "
                                            f"{LIMITS.campaign_runs} a campaign may have; split it into several "
                                            "campaigns")
    _check_overlaps([(parse_path(f), a.where) for a in axes for f in a.fields], source)
    timeseries = _parse_timeseries(data["timeseries"], source) if "timeseries" in data else None
    spec = SweepSpec(source=source, name=name, base=base, axes=axes, seed=seed, repeats=repeats,
                     random_per=random_per, world=world, timeseries=timeseries, description=description,
                     data=data, text=text)
    for run in timeseries.runs if timeseries is not None else ():
        if run >= spec.size:
            raise SweepError.at(source, "timeseries.runs", f"run {run} does not exist; the campaign has {spec.size} "
                                                           "runs")
    return spec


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
