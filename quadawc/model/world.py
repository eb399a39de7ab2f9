"""Obstacles as solids the vehicle does not know: geometry, ray casts and clearances.

Coordinates are in the inertial frame I (m), k pointing down: a vertical cylinder spans
``z_min <= z <= z_max``, and smaller z is higher up. The compiled kernel sees the world
as an array of shape (n, 8), one row per obstacle: ``[kind, c0, c1, c2, s0, s1, s2, 0]``
(see :data:`SPHERE`, :data:`BOX`, :data:`CYLINDER`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.validate import positive, vector

__all__ = [
    "SPHERE",
    "BOX",
    "CYLINDER",
    "Sphere",
    "Box",
    "Cylinder",
    "Obstacle",
    "encode_world",
    "ray_distance",
    "cast_rays",
    "columns_may_meet",
    "signed_distance",
    "world_clearance",
]

SPHERE = 0  #: row [0, cx, cy, cz, radius, 0, 0, 0]
BOX = 1  #: row [1, cx, cy, cz, half_x, half_y, half_z, 0], axis-aligned
CYLINDER = 2  #: row [2, cx, cy, 0, radius, z_min, z_max, 0], axis along k

_NO_HIT = math.inf


@dataclass(frozen=True)
class Sphere:
    """A solid sphere: centre in I (m) and radius (m)."""

    center_m: tuple[float, float, float]
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", vector("center_m", self.center_m, 3))
        object.__setattr__(self, "radius_m", positive("radius_m", self.radius_m))

    def encode(self) -> np.ndarray:
        return np.array([SPHERE, *self.center_m, self.radius_m, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Box:
    """A solid axis-aligned box: centre in I (m) and full edge lengths along i, j, k (m)."""

    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", vector("center_m", self.center_m, 3))
        size = vector("size_m", self.size_m, 3)
        for s in size:
            positive("size_m", s)
        object.__setattr__(self, "size_m", size)

    def encode(self) -> np.ndarray:
        half = [0.5 * s for s in self.size_m]
        return np.array([BOX, *self.center_m, *half, 0.0])


@dataclass(frozen=True)
class Cylinder:
    """A solid vertical cylinder: axis through (x, y) in I (m), radius (m), z range (m, k down)."""

    center_m: tuple[float, float]
    radius_m: float
    z_range_m: tuple[float, float] = (-10.0, 10.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", vector("center_m", self.center_m, 2))
        object.__setattr__(self, "radius_m", positive("radius_m", self.radius_m))
        z = vector("z_range_m", self.z_range_m, 2)
        if not z[0] < z[1]:
            raise ValueError(f"z_range_m: expected [z_min, z_max] with z_min < z_max, got {list(z)}")
        object.__setattr__(self, "z_range_m", z)

    def encode(self) -> np.ndarray:
        return np.array([CYLINDER, *self.center_m, 0.0, self.radius_m, *self.z_range_m, 0.0])


Obstacle = Union[Sphere, Box, Cylinder]


def encode_world(obstacles) -> np.ndarray:
    """The kernel's (n, 8) array for a sequence of obstacles (shape (0, 8) if none)."""
    rows = [obstacle.encode() for obstacle in obstacles]
    return np.array(rows, dtype=float).reshape(len(rows), 8)


@inline_jit
def _ray_sphere(o0, o1, o2, d0, d1, d2, c0, c1, c2, radius):
    m0, m1, m2 = o0 - c0, o1 - c1, o2 - c2
    b = m0 * d0 + m1 * d1 + m2 * d2
    c = m0 * m0 + m1 * m1 + m2 * m2 - radius * radius
    disc = b * b - c
    if disc < 0.0:
        return _NO_HIT
    root = math.sqrt(disc)
    t = -b - root
    if t < 0.0:
        t = -b + root
    return t if t >= 0.0 else _NO_HIT


@inline_jit
def _slab(o, d, h, t_near, t_far):
    """Clip the ray's interval [t_near, t_far] to one slab -h <= o + t d <= h (box axis).

    Written with selects, not branches, so that a loop over rays compiles to SIMD code.
    """
    inverse = 1.0 / d  # one division instead of two: divisions bound the SIMD loop
    t1 = (-h - o) * inverse
    t2 = (h - o) * inverse
    inside = -h <= o <= h
    lower = min(t1, t2) if d != 0.0 else (-math.inf if inside else math.inf)
    upper = max(t1, t2) if d != 0.0 else (math.inf if inside else -math.inf)
    return max(t_near, lower), min(t_far, upper)


@inline_jit
def _ray_box(o0, o1, o2, d0, d1, d2, c0, c1, c2, h0, h1, h2):
    t_near, t_far = _slab(o0 - c0, d0, h0, 0.0, math.inf)
    t_near, t_far = _slab(o1 - c1, d1, h1, t_near, t_far)
    t_near, t_far = _slab(o2 - c2, d2, h2, t_near, t_far)
    return t_near if t_near <= t_far else _NO_HIT


@inline_jit
def _cap(o0, o1, o2, d0, d1, inverse_d2, radius, plane):
    """Distance along the ray to the disc of ``radius`` at z = ``plane`` (origin relative to the axis)."""
    t = (plane - o2) * inverse_d2
    x, y = o0 + t * d0, o1 + t * d1
    return t if t >= 0.0 and x * x + y * y <= radius * radius else _NO_HIT


@inline_jit
def _ray_cylinder_side(o0, o1, o2, d0, d1, d2, inverse_a, c0, c1, radius, z_min, z_max):
    """Distance along the ray to the side of the vertical cylinder (between its caps).

    ``inverse_a`` is 1 / (d0^2 + d1^2), a property of the ray alone: a scan computes it
    once per ray for all its cylinders (divisions bound the SIMD loop).
    """
    m0, m1 = o0 - c0, o1 - c1
    a = d0 * d0 + d1 * d1
    b = m0 * d0 + m1 * d1
    c = m0 * m0 + m1 * m1 - radius * radius
    disc = b * b - a * c
    root = math.sqrt(max(disc, 0.0))
    t = (-b - root) * inverse_a
    t = t if t >= 0.0 else (-b + root) * inverse_a
    z = o2 + t * d2
    return t if a > 0.0 and disc >= 0.0 and t >= 0.0 and z_min <= z <= z_max else _NO_HIT


@inline_jit
def _ray_cylinder_caps(o0, o1, o2, d0, d1, d2, c0, c1, radius, z_min, z_max):
    """Distance along the ray to the nearer cap of the vertical cylinder (``inf`` if neither is hit)."""
    inverse_d2 = 1.0 / d2
    m0, m1 = o0 - c0, o1 - c1
    t = min(_cap(m0, m1, o2, d0, d1, inverse_d2, radius, z_min), _cap(m0, m1, o2, d0, d1, inverse_d2, radius, z_max))
    return t if d2 != 0.0 else _NO_HIT


@inline_jit
def _ray_cylinder(o0, o1, o2, d0, d1, d2, inverse_a, c0, c1, radius, z_min, z_max):
    best = _ray_cylinder_side(o0, o1, o2, d0, d1, d2, inverse_a, c0, c1, radius, z_min, z_max)
    # A ray that starts within the slab z_min <= z <= z_max and outside the cylinder meets
    # the side before it could meet a cap from inside: the caps matter only from outside the slab.
    if o2 < z_min or o2 > z_max:
        best = min(best, _ray_cylinder_caps(o0, o1, o2, d0, d1, d2, c0, c1, radius, z_min, z_max))
    return best


@jit
def ray_distance(o0, o1, o2, d0, d1, d2, world):
    """Distance (m) along the unit direction (d0, d1, d2) from (o0, o1, o2), both in I, to the nearest solid.

    Returns ``inf`` if the ray hits nothing. (Scalars rather than arrays: this runs for
    every ray of every scan, and array views cost reference counting.)
    """
    best = _NO_HIT
    for row in range(world.shape[0]):
        kind = int(world[row, 0])
        if kind == SPHERE:
            t = _ray_sphere(o0, o1, o2, d0, d1, d2, world[row, 1], world[row, 2], world[row, 3], world[row, 4])
        elif kind == BOX:
            t = _ray_box(o0, o1, o2, d0, d1, d2, world[row, 1], world[row, 2], world[row, 3], world[row, 4],
                         world[row, 5], world[row, 6])
        else:
            t = _ray_cylinder(o0, o1, o2, d0, d1, d2, 1.0 / (d0 * d0 + d1 * d1), world[row, 1], world[row, 2], world[row, 4], world[row, 5],
                              world[row, 6])
        if t < best:
            best = t
    return best


@inline_jit
def _column_may_meet_cylinder(p0, p1, q0, q1, m0, m1, c):
    """Whether a column of rays can meet a vertical cylinder (side or cap), from the horizontal directions.

    The rays of one azimuth, at elevations el in [el_first, el_last] (|el| < 90 deg), have
    directions in I proportional to A + tan(el) K (A: the azimuth's level direction, K: the
    body's up axis, both in I): their horizontal parts (p and q for the first and last
    ray) bound a sector of directions. A ray from outside the cylinder's circle
    (c = |m|^2 - r^2 > 0, m the origin relative to the axis) meets the cylinder only if its
    horizontal direction w lies in the cone m.w <= 0, (m.w)^2 >= |w|^2 c. The sector and
    the cone meet iff an end of the sector lies in the cone or the cone's axis -m in the
    sector. Tolerances of 1e-9 make the test say True for a column within rounding of
    the cone. True, also, where the geometry is not that: a wide or near-vertical column,
    or an origin near or inside the circle.

    Written without branches (``&``, ``|``), so that a loop over columns compiles to SIMD code.
    """
    pp, qq, pq = p0 * p0 + p1 * p1, q0 * q0 + q1 * q1, p0 * q0 + p1 * q1
    mm = m0 * m0 + m1 * m1
    regular = (pq > 0.0) & (pp > 0.0) & (qq > 0.0) & (c > 1e-6 * mm)
    bp, bq = m0 * p0 + m1 * p1, m0 * q0 + m1 * q1
    shrink = 1.0 - 1e-9
    p_in_cone = (bp <= 0.0) & (bp * bp >= pp * c * shrink)
    q_in_cone = (bq <= 0.0) & (bq * bq >= qq * c * shrink)
    # -m within the sector from p to q (less than 90 deg wide).
    cross_pq = p0 * q1 - p1 * q0
    slack = 1e-9 * math.sqrt(pp * qq * mm) * math.sqrt(pp + qq) * abs(cross_pq)
    axis_in_sector = (((m0 * p1 - m1 * p0) * cross_pq >= -slack) & ((m1 * q0 - m0 * q1) * cross_pq >= -slack)
                      & (m0 * (p0 + q0) + m1 * (p1 + q1) < 0.0))
    return (not regular) | p_in_cone | q_in_cone | axis_in_sector


@jit
def columns_may_meet(ends, n_columns, o0, o1, world, row, meets):
    """Set ``meets[j]`` to 1.0 where obstacle ``row`` may meet column j of the rays from (o0, o1, .) in I, else 0.0.

    ``ends`` has shape (4, >= n_columns): the horizontal directions in I of each column's
    first ray (rows 0, 1) and last ray (rows 2, 3). Only cylinders are culled
    (:func:`_column_may_meet_cylinder`); spheres and boxes may meet every column.
    """
    if int(world[row, 0]) != CYLINDER:
        for j in range(n_columns):
            meets[j] = 1.0
        return meets
    m0, m1 = o0 - world[row, 1], o1 - world[row, 2]
    radius = world[row, 4]
    c = m0 * m0 + m1 * m1 - radius * radius
    for j in range(np.uint64(0), np.uint64(n_columns)):
        meets[j] = 1.0 if _column_may_meet_cylinder(ends[0, j], ends[1, j], ends[2, j], ends[3, j], m0, m1, c) else 0.0
    return meets


@jit
def cast_rays(o0, o1, o2, directions, start, stop, world, row, best):
    """Lower ``best[ray]``, ``start <= ray < stop``, to the distance along the ray to obstacle ``row`` where nearer.

    ``directions`` has shape (4, n_rays): unit directions in I, one row per component, and
    in the fourth row 1 / (d0^2 + d1^2) (for the cylinders' quadratic);
    the rays start at (o0, o1, o2) in I. One loop per kind of obstacle, with no call in
    it, so that it compiles to SIMD code; the tests are those of :func:`ray_distance`.
    """
    kind = int(world[row, 0])
    c0, c1, c2 = world[row, 1], world[row, 2], world[row, 3]
    s0, s1, s2 = world[row, 4], world[row, 5], world[row, 6]
    # Unsigned indices: Numba then wraps no negative index, and the loops stay SIMD.
    first, end = np.uint64(start), np.uint64(stop)
    if kind == SPHERE:
        for ray in range(first, end):
            t = _ray_sphere(o0, o1, o2, directions[0, ray], directions[1, ray], directions[2, ray], c0, c1, c2, s0)
            best[ray] = min(best[ray], t)
    elif kind == BOX:
        for ray in range(first, end):
            t = _ray_box(o0, o1, o2, directions[0, ray], directions[1, ray], directions[2, ray], c0, c1, c2, s0, s1,
                         s2)
            best[ray] = min(best[ray], t)
    elif o2 < s1 or o2 > s2:  # seen from above or below: side and caps; else the side only (see _ray_cylinder)
        for ray in range(first, end):
            t = _ray_cylinder(o0, o1, o2, directions[0, ray], directions[1, ray], directions[2, ray],
                              directions[3, ray], c0, c1, s0, s1, s2)
            best[ray] = min(best[ray], t)
    else:
        for ray in range(first, end):
            t = _ray_cylinder_side(o0, o1, o2, directions[0, ray], directions[1, ray], directions[2, ray],
                                   directions[3, ray], c0, c1, s0, s1, s2)
            best[ray] = min(best[ray], t)
    return best


@inline_jit
def signed_distance(x, y, z, world, row):
    """Signed distance (m) from the point (x, y, z) in I to the surface of obstacle ``row``; negative inside."""
    kind = int(world[row, 0])
    p0, p1, p2 = x - world[row, 1], y - world[row, 2], z - world[row, 3]
    s0, s1, s2 = world[row, 4], world[row, 5], world[row, 6]
    if kind == SPHERE:
        return math.sqrt(p0 * p0 + p1 * p1 + p2 * p2) - s0
    if kind == BOX:
        q0, q1, q2 = abs(p0) - s0, abs(p1) - s1, abs(p2) - s2
        outside = math.sqrt(max(q0, 0.0) ** 2 + max(q1, 0.0) ** 2 + max(q2, 0.0) ** 2)
        return outside + min(max(q0, max(q1, q2)), 0.0)
    # Vertical cylinder: radial and axial distances.
    radial = math.sqrt(p0 * p0 + p1 * p1) - s0
    axial = abs(z - 0.5 * (s1 + s2)) - 0.5 * (s2 - s1)
    outside = math.sqrt(max(radial, 0.0) ** 2 + max(axial, 0.0) ** 2)
    return outside + min(max(radial, axial), 0.0)


@inline_jit
def world_clearance(x, y, z, world):
    """Smallest signed distance (m) from (x, y, z) in I to any obstacle; ``inf`` for an empty world."""
    best = math.inf
    for row in range(world.shape[0]):
        best = min(best, signed_distance(x, y, z, world, row))  # a select: the same for lanes of points
    return best
