"""Random worlds for Monte Carlo campaigns: forests of pillars and rooms of boxes.

Each generator draws its obstacles from a :class:`numpy.random.Generator` (or a seed) and
guarantees that the start and the destination are free: every obstacle it returns is at
least ``vehicle radius + margin_m`` from both points (signed distance, as
:func:`quadawc.model.world.signed_distance` measures it). It does so by rejecting an obstacle
that comes too close and drawing it again, so that the same seed gives the same world.

Coordinates are in the inertial frame I (m), k pointing down, like every obstacle of
:mod:`quadawc.model.world`. ``area_m`` is ``((x_min, x_max), (y_min, y_max))``; by default it is
the bounding box of the start and the destination in the horizontal plane, widened by
``padding_m`` on every side. ``z_range_m`` is the vertical extent of the solids; by
default it spans the two points' heights with 2 m to spare either side.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from quadawc.validate import LIMITS, integer, is_number, non_negative, shown, within
from quadawc.model.world import Box, Cylinder, encode_world, world_clearance

__all__ = ["WorldError", "forest", "rooms", "GENERATORS", "clearance", "check_size"]


class WorldError(ValueError):
    """A world that cannot be generated (bad parameter, or no free placement found)."""


def check_size(parameters: dict, where: str, error: type[Exception] = WorldError) -> None:
    """Refuse a world of more obstacles, or more draws per obstacle, than :data:`~quadawc.validate.LIMITS` allows.

    ``parameters`` are a generator's keyword arguments; those that are not numbers are left
    to the generator, which names what it expects. A generator builds its whole world in
    memory, so this is checked before the first draw.
    """
    for key, limit, what in (("count", LIMITS.world_obstacles, "pillars"),
                             ("clutter", LIMITS.world_obstacles, "clutter boxes"),
                             ("max_tries", LIMITS.world_tries, "draws per obstacle")):
        value = parameters.get(key)
        if is_number(value):
            within(f"{where}.{key}", value, limit, what, "a smaller world", error=error)
    rooms = parameters.get("rooms")
    if isinstance(rooms, (list, tuple)) and len(rooms) == 2 and all(is_number(n) for n in rooms):
        within(f"{where}.rooms", float(rooms[0]) * float(rooms[1]), LIMITS.world_obstacles, "rooms",
               "fewer rooms", error=error)


def _rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError):
        raise WorldError(f"seed: expected an integer >= 0, a sequence of them or a numpy Generator, "
                         f"got {shown(seed)}") from None


def _point(value, name: str) -> tuple[float, float, float]:
    values = tuple(float(v) for v in value)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise WorldError(f"{name}: expected 3 finite numbers, got {list(value)!r}")
    return values  # type: ignore[return-value]


def _range(value, name: str, *, positive: bool = False) -> tuple[float, float]:
    try:
        low, high = value
    except (TypeError, ValueError):
        raise WorldError(f"{name}: expected [low, high], got {shown(value)}") from None
    if not (is_number(low) and is_number(high)):
        raise WorldError(f"{name}: expected [low, high] numbers, got {shown(value)}")
    low, high = float(low), float(high)
    if not (math.isfinite(low) and math.isfinite(high)) or low > high:
        raise WorldError(f"{name}: expected finite low <= high, got {[low, high]}")
    if not math.isfinite(high - low):
        raise WorldError(f"{name}: spans more than a float holds ({low:g} to {high:g})")
    if positive and low <= 0:
        raise WorldError(f"{name}: must be positive, got {[low, high]}")
    return low, high


def _default_area(start, destination, area_m, padding_m):
    if area_m is not None:
        try:
            x_range, y_range = area_m
        except (TypeError, ValueError):
            raise WorldError(f"area_m: expected [[x_min, x_max], [y_min, y_max]], got {area_m!r}") from None
        return _range(x_range, "area_m[0]"), _range(y_range, "area_m[1]")
    padding = non_negative("padding_m", padding_m, error=WorldError)
    xs, ys = (start[0], destination[0]), (start[1], destination[1])
    area = (min(xs) - padding, max(xs) + padding), (min(ys) - padding, max(ys) + padding)
    for (low, high), axis in zip(area, "xy"):
        if not math.isfinite(high - low):
            raise WorldError(f"padding_m: the area spans more than a float holds along {axis} "
                             f"({low:g} to {high:g} m); a smaller padding_m or closer start_m and destination_m")
    return area


def _default_z(start, destination, z_range_m):
    if z_range_m is not None:
        return _range(z_range_m, "z_range_m")
    return min(start[2], destination[2]) - 2.0, max(start[2], destination[2]) + 2.0


def clearance(obstacle, point) -> float:
    """Signed distance (m) from ``point`` (I) to the surface of one obstacle; negative inside."""
    return float(world_clearance(float(point[0]), float(point[1]), float(point[2]), encode_world([obstacle])))


def _free(obstacle, points, required: float) -> bool:
    world = encode_world([obstacle])
    return all(world_clearance(float(p[0]), float(p[1]), float(p[2]), world) >= required for p in points)


def forest(
    start_m: Sequence[float],
    destination_m: Sequence[float],
    seed=0,
    *,
    count: int = 10,
    radius_m: Sequence[float] = (0.15, 0.4),
    area_m=None,
    padding_m: float = 1.0,
    z_range_m=None,
    vehicle_radius_m: float = 0.2,
    margin_m: float = 0.3,
    min_gap_m: float = 0.0,
    max_tries: int = 1000,
) -> tuple[Cylinder, ...]:
    """A forest of ``count`` vertical cylinders (pillars), placed at random with a free start and destination.

    Parameters
    ----------
    start_m, destination_m : 3 floats
        The mission's two points in I (m); no pillar comes within
        ``vehicle_radius_m + margin_m`` of either.
    seed : int, sequence of int or numpy.random.Generator
        The randomness: the same seed gives the same forest.
    count : int
        Number of pillars.
    radius_m : (low, high)
        Radii are uniform in this range (m).
    area_m : ((x_min, x_max), (y_min, y_max)), optional
        Where pillar axes are drawn (uniform, m); default: the points' bounding box
        widened by ``padding_m``.
    z_range_m : (z_min, z_max), optional
        Vertical extent of every pillar (m, k down).
    vehicle_radius_m, margin_m : float
        Required clearance of the start and the destination is their sum (m).
    min_gap_m : float
        Smallest gap between two pillars' surfaces (m); 0 lets them touch or overlap.
    max_tries : int
        Draws allowed per pillar before :class:`WorldError` is raised.

    Returns
    -------
    tuple of Cylinder
    """
    check_size({"count": count, "max_tries": max_tries}, "forest")
    start, destination = _point(start_m, "start_m"), _point(destination_m, "destination_m")
    count = integer("count", count, minimum=0, error=WorldError)
    radii = _range(radius_m, "radius_m", positive=True)
    (x0, x1), (y0, y1) = _default_area(start, destination, area_m, padding_m)
    z_range = _default_z(start, destination, z_range_m)
    required = (non_negative("vehicle_radius_m", vehicle_radius_m, error=WorldError)
                + non_negative("margin_m", margin_m, error=WorldError))
    gap = non_negative("min_gap_m", min_gap_m, error=WorldError)
    tries = integer("max_tries", max_tries, minimum=1, error=WorldError)
    rng = _rng(seed)
    pillars: list[Cylinder] = []
    for index in range(count):
        for _ in range(tries):
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            radius = rng.uniform(*radii)
            pillar = Cylinder(center_m=(float(x), float(y)), radius_m=float(radius), z_range_m=z_range)
            if not _free(pillar, (start, destination), required):
                continue
            if gap > 0 and any(math.hypot(x - p.center_m[0], y - p.center_m[1]) < radius + p.radius_m + gap
                               for p in pillars):
                continue
            pillars.append(pillar)
            break
        else:
            raise WorldError(
                f"count: could not place pillar {index} of {count} in {max_tries} tries with the start and the "
                f"destination free by {required:g} m (and min_gap_m {gap:g}); use fewer or thinner pillars or a "
                "larger area_m"
            )
    return tuple(pillars)


def _wall_boxes(axis: int, position: float, span: tuple[float, float], door_from: float, door_width: float,
                thickness: float, z_range: tuple[float, float]) -> list[Box]:
    """The (up to two) boxes of a wall at ``position`` along ``axis`` over ``span``, with a door."""
    z_center, z_size = 0.5 * (z_range[0] + z_range[1]), z_range[1] - z_range[0]
    boxes = []
    for low, high in ((span[0], door_from), (door_from + door_width, span[1])):
        length = high - low
        if length <= 1e-9:
            continue
        middle = 0.5 * (low + high)
        if axis == 0:  # a wall at x = position, running along y
            boxes.append(Box(center_m=(position, middle, z_center), size_m=(thickness, length, z_size)))
        else:  # a wall at y = position, running along x
            boxes.append(Box(center_m=(middle, position, z_center), size_m=(length, thickness, z_size)))
    return boxes


def rooms(
    start_m: Sequence[float],
    destination_m: Sequence[float],
    seed=0,
    *,
    rooms: Sequence[int] = (2, 2),
    area_m=None,
    padding_m: float = 1.0,
    z_range_m=None,
    wall_thickness_m: float = 0.1,
    door_width_m: float = 1.0,
    outer_walls: bool = False,
    clutter: int = 0,
    clutter_size_m: Sequence[float] = (0.2, 0.6),
    vehicle_radius_m: float = 0.2,
    margin_m: float = 0.3,
    max_tries: int = 1000,
) -> tuple[Box, ...]:
    """Rooms of boxes: a grid of ``rooms[0] x rooms[1]`` rooms whose walls each have one door, plus clutter.

    Every wall between two neighbouring rooms (and, with ``outer_walls``, every outer
    wall) is a thin box split by a door of ``door_width_m`` at a random place along it, so
    that every room can be reached from every other. ``clutter`` full-height boxes with horizontal
    edges uniform in ``clutter_size_m`` stand at random inside the area. A wall segment that would come
    within ``vehicle_radius_m + margin_m`` of the start or the destination gets its door
    drawn again, up to ``max_tries`` times, and is left out if no door position frees
    both points; a clutter box is drawn again until it is clear.

    Parameters
    ----------
    start_m, destination_m : 3 floats
        The mission's two points in I (m).
    seed : int, sequence of int or numpy.random.Generator
    rooms : (n_x, n_y)
        Number of rooms along i and j.
    area_m, padding_m, z_range_m :
        As for :func:`forest`; the walls and the clutter span ``z_range_m``.
    wall_thickness_m, door_width_m : float
        Thickness of the walls and width of each door (m).
    outer_walls : bool
        Whether to close the area with outer walls (each with a door).
    clutter : int
        Number of random boxes.
    clutter_size_m : (low, high)
        Range of each clutter box's horizontal edge lengths (m).
    vehicle_radius_m, margin_m, max_tries :
        As for :func:`forest`.

    Returns
    -------
    tuple of Box
    """
    check_size({"rooms": rooms, "clutter": clutter, "max_tries": max_tries}, "rooms")
    start, destination = _point(start_m, "start_m"), _point(destination_m, "destination_m")
    try:
        n_x, n_y = rooms
    except (TypeError, ValueError):
        raise WorldError(f"rooms: expected [n_x, n_y], got {rooms!r}") from None
    n_x, n_y = integer("rooms[0]", n_x, minimum=1, error=WorldError), integer("rooms[1]", n_y, minimum=1, error=WorldError)
    (x0, x1), (y0, y1) = _default_area(start, destination, area_m, padding_m)
    if not (x1 > x0 and y1 > y0):
        raise WorldError(f"area_m: must have positive extent, got {[[x0, x1], [y0, y1]]}")
    z_range = _default_z(start, destination, z_range_m)
    thickness = non_negative("wall_thickness_m", wall_thickness_m, error=WorldError)
    if thickness <= 0:
        raise WorldError(f"wall_thickness_m: must be positive, got {wall_thickness_m!r}")
    door = non_negative("door_width_m", door_width_m, error=WorldError)
    clutter = integer("clutter", clutter, minimum=0, error=WorldError)
    sizes = _range(clutter_size_m, "clutter_size_m", positive=True)
    required = (non_negative("vehicle_radius_m", vehicle_radius_m, error=WorldError)
                + non_negative("margin_m", margin_m, error=WorldError))
    tries = integer("max_tries", max_tries, minimum=1, error=WorldError)
    if not isinstance(outer_walls, bool):
        raise WorldError(f"outer_walls: expected true or false, got {outer_walls!r}")
    rng = _rng(seed)
    points = (start, destination)

    xs = np.linspace(x0, x1, n_x + 1)
    ys = np.linspace(y0, y1, n_y + 1)
    # Walls at x = xs[k] (running along y over each row of rooms), then at y = ys[k].
    walls = []
    x_walls = range(0, n_x + 1) if outer_walls else range(1, n_x)
    y_walls = range(0, n_y + 1) if outer_walls else range(1, n_y)
    for k in x_walls:
        for j in range(n_y):
            walls.append((0, float(xs[k]), (float(ys[j]), float(ys[j + 1]))))
    for k in y_walls:
        for i in range(n_x):
            walls.append((1, float(ys[k]), (float(xs[i]), float(xs[i + 1]))))

    longest = max((span[1] - span[0] for _, _, span in walls), default=0.0)
    if walls and door >= longest:  # each wall all door: a world of rooms without a wall
        raise WorldError(f"door_width_m: doors of {door:g} m are as wide as the longest wall ({longest:g} m): no "
                         "wall would be left; a smaller door_width_m, fewer rooms or a larger area_m")
    boxes: list[Box] = []
    for axis, position, span in walls:
        free_length = max(span[1] - span[0] - door, 0.0)
        door_width = min(door, span[1] - span[0])
        chosen = None
        for _ in range(tries):
            door_from = span[0] + rng.uniform(0.0, free_length) if free_length > 0 else span[0]
            segment = _wall_boxes(axis, position, span, door_from, door_width, thickness, z_range)
            if all(_free(box, points, required) for box in segment):
                chosen = segment
                break
        if chosen is None:  # no door frees both points: keep only the segments that are clear
            chosen = [box for box in segment if _free(box, points, required)]
        boxes.extend(chosen)

    for index in range(clutter):
        for _ in range(tries):
            size_x, size_y = (float(s) for s in rng.uniform(*sizes, size=2))
            x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            box = Box(center_m=(x, y, 0.5 * (z_range[0] + z_range[1])),
                      size_m=(size_x, size_y, z_range[1] - z_range[0]))
            if _free(box, points, required):
                boxes.append(box)
                break
        else:
            raise WorldError(
                f"clutter: could not place box {index} of {clutter} in {max_tries} tries with the start and the "
                f"destination free by {required:g} m"
            )
    return tuple(boxes)


#: World generators by name, as a sweep's ``[world] generator`` names them.
GENERATORS = {"forest": forest, "rooms": rooms}
