"""A sweep spec expanded into its runs, one :class:`~quadawc.campaign.spec.RunSpec` per flight.

Every run's Scenario is built here, so that an invalid spec fails before any run starts,
naming the file, the axis, the field and the run.

Determinism: grid axes form a cartesian product (first axis slowest) times the
repeats; a random axis draws from ``numpy.random.default_rng([seed, 1, stream, i])``,
where ``stream`` is a hash of the field path (:func:`quadawc.campaign.distributions.stream`)
and ``i`` the replicate index (or the run index, with ``random_per = "run"``); a random
world from ``numpy.random.default_rng([seed, 3, i])``. Nothing depends on the executor,
the batch size or the order in which batches finish.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
from pathlib import Path
from typing import Any, Callable

import numpy as np

from quadawc.campaign.distributions import draw, stream
from quadawc.campaign.parse import load_spec
from quadawc.campaign.paths import FieldError, get_field, parse_path, plain, relative_value, replace_fields
from quadawc.campaign.spec import Axis, RunSpec, SweepError, SweepSpec, check_world_size
from quadawc.scenario.scenario import Scenario
from quadawc.scenario.random_worlds import GENERATORS, WorldError
from quadawc.validate import shown as short

__all__ = ["expand"]


def _columns_of(column: str, value: Any) -> list[tuple[str, Any]]:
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
            out.extend(_columns_of(f"{column}[{i}]", item))
        return out
    return [(column, value)]


def _run_key(scenario: Scenario) -> str:
    """A hash of the whole scenario: a resumed sweep finds the same key on disk, or refuses."""
    return hashlib.blake2b(repr(scenario).encode(), digest_size=8).hexdigest()


@dataclasses.dataclass
class _Context:
    """What every run of one expansion shares."""

    spec: SweepSpec
    base: Scenario  # the spec's base, without its obstacles where a world replaces them
    paths: dict  # field path -> segments
    base_values: dict  # field path -> the spec's base value (for relative axes)
    streams: dict  # random axis index -> its stream
    worlds: dict = dataclasses.field(default_factory=dict)  # the same draw for the same inputs: generated once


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
    paths = {f: parse_path(f) for a in spec.axes for f in a.fields}
    context = _Context(spec, base, paths, {f: get_field(spec.base, p, f) for f, p in paths.items() if p[0] != "world"},
                       {a.index: stream(a.fields) for a in random})
    runs: list[RunSpec] = []
    run_id = 0
    for combo in itertools.product(*(range(len(a.values)) for a in grid)):
        for replicate in range(spec.repeats):
            draw_index = replicate if spec.random_per == "replicate" else run_id
            assigned: list[tuple[Axis, Any, dict]] = [
                (a, a.values[k], {f"{a.fields[0]}:name": a.names[k]} if a.names else {}) for a, k in zip(grid, combo)]
            for axis in random:
                rng = np.random.default_rng([spec.seed, 1, context.streams[axis.index], draw_index])
                try:
                    value, extra = draw(axis, rng)
                except ValueError as error:
                    raise SweepError(f"{spec.source}: {error} (run {run_id})") from None
                assigned.append((axis, value, extra))
            runs.append(_build_run(context, run_id, replicate, draw_index, assigned))
            run_id += 1
    return runs


def _record(context: _Context, run_id: int, assigned: list) -> tuple[list, dict, dict, list]:
    """The scenario changes, world parameters, owning axis per field, and recorded columns of one run."""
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
                    v = relative_value(v, context.base_values[name], axis.where)
                except ValueError as error:
                    raise SweepError(f"{context.spec.source}: {error} (run {run_id})") from None
            segments = context.paths[name]
            owner[name] = axis
            if segments[0] == "world":
                world_params[segments[1]] = v
                recorded.append((name, None, v))
            else:
                changes.append((segments, v))
                recorded.append((name, segments, v))
        recorded.extend((column, None, v) for column, v in extra.items())
    return changes, world_params, owner, recorded


def _owning_axis(owner: dict, path: str) -> Axis | None:
    """The axis that set the field ``path``, a field inside it, or a field that holds it."""
    return next((owner[name] for name in owner
                 if path and (path == name or path.startswith(name + ".") or path.startswith(name + "[")
                              or name.startswith(path + ".") or name.startswith(path + "["))), None)


def _with_world(context: _Context, scenario: Scenario, draw_index: int, world_params: dict,
                describe: Callable[[], str]) -> tuple[Scenario, int]:
    """``scenario`` in its random world, and the world's number of obstacles."""
    world = context.spec.world
    params = {**world.parameters, **world_params}
    memo = (draw_index, scenario.start_m, scenario.destination_m, scenario.vehicle.radius_m,
            repr(sorted(params.items())))
    obstacles = context.worlds.get(memo)
    where = f"{context.spec.source}: world ({world.generator})"
    if obstacles is None:
        check_world_size(params, f"{where}: {describe()}: world")
        rng = np.random.default_rng([context.spec.seed, 3, draw_index])
        try:
            obstacles = GENERATORS[world.generator](
                scenario.start_m, scenario.destination_m, rng, vehicle_radius_m=scenario.vehicle.radius_m, **params)
        except (WorldError, ValueError, TypeError) as error:
            raise SweepError(f"{where}: {describe()}: {error}") from None
        context.worlds[memo] = obstacles
    keep = scenario.obstacles if world.mode == "add" else ()
    try:
        return dataclasses.replace(scenario, obstacles=keep + obstacles), len(obstacles)
    except ValueError as error:
        raise SweepError(f"{where}: {describe()}: {error}") from None


def _build_run(context: _Context, run_id: int, replicate: int, draw_index: int, assigned: list) -> RunSpec:
    """Run ``run_id``: the base with the ``(axis, value, extra columns)`` of ``assigned``, in its world."""
    spec = context.spec
    changes, world_params, owner, recorded = _record(context, run_id, assigned)
    parameters: dict = {}
    for column, _, v in recorded:  # what was asked, until the scenario is built (for error messages)
        parameters.update(_columns_of(column, plain(v)))

    def describe() -> str:
        shown = ", ".join(f"{k}={short(v, 60)}" for k, v in parameters.items())  # a 400-digit value, cut
        return f"run {run_id}" + (f" ({shown})" if shown else "")

    try:
        scenario = replace_fields(context.base, changes) if changes else context.base
    except FieldError as error:
        axis = _owning_axis(owner, error.path)
        where = axis.where if axis is not None else "base"
        raise SweepError(f"{spec.source}: {where}: {describe()}: {error}") from None
    # Each field as the scenario holds it (normalised directions, 3-vectors for scalar gains...).
    parameters = {}
    for column, segments, v in recorded:
        parameters.update(_columns_of(column, plain(v) if segments is None else get_field(scenario, segments, column)))
    if spec.world is not None:
        scenario, parameters["world_obstacles"] = _with_world(context, scenario, draw_index, world_params, describe)
    timeseries = spec.timeseries is not None and spec.timeseries.wants(run_id)
    return RunSpec(run_id, _run_key(scenario), replicate, parameters, scenario, timeseries)
