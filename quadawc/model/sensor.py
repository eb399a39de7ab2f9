"""A LiDAR-like range sensor carried by the vehicle.

The sensor casts rays in fixed directions of the body frame B, on a grid of azimuth
(about b3, from b1 towards b2) and elevation (from the b1-b2 plane, positive towards
-b3, i.e. up), and returns the points its rays hit within range, relative to the vehicle
and resolved in B (m). Range noise, if any, is Gaussian, drawn from a seeded generator
that belongs to the run, so that a run is reproducible bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.validate import LIMITS, integer, non_negative, number, positive, within
from quadawc.model.world import cast_rays, columns_may_meet, signed_distance

__all__ = ["Sensor", "ray_directions", "scan", "normal_sample", "SCAN_WORK_ROWS"]

#: Rows of the scratch array :func:`scan` takes (shape (SCAN_WORK_ROWS, n_rays)): the rays
#: in I (4), their distances (1), the columns' ends (4) and two rows of column flags.
SCAN_WORK_ROWS = 11


@dataclass(frozen=True)
class Sensor:
    """Range sensor parameters.

    Parameters
    ----------
    range_m : float
        Maximum range (m).
    azimuth_fov_deg, elevation_fov_deg : float
        Fields of view (deg): azimuth centred on b1 (360 for all round), elevation
        centred on the b1-b2 plane.
    azimuth_resolution_deg, elevation_resolution_deg : float
        Angular spacing of the rays (deg).
    rate_hz : float
        Scans per second.
    range_noise_std_m : float
        Standard deviation of the Gaussian range noise (m); 0 for none.
    seed : int
        Seed of the noise generator.
    """

    range_m: float = 5.0
    azimuth_fov_deg: float = 360.0
    elevation_fov_deg: float = 90.0
    azimuth_resolution_deg: float = 4.0
    elevation_resolution_deg: float = 7.5
    rate_hz: float = 20.0
    range_noise_std_m: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("range_m", "azimuth_fov_deg", "azimuth_resolution_deg", "elevation_resolution_deg", "rate_hz"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        elevation = number("elevation_fov_deg", self.elevation_fov_deg)
        if not 0 <= elevation <= 180:
            raise ValueError(f"elevation_fov_deg: must lie in [0, 180], got {self.elevation_fov_deg!r}")
        object.__setattr__(self, "elevation_fov_deg", elevation)
        if self.azimuth_fov_deg > 360:
            raise ValueError(f"azimuth_fov_deg: must be at most 360, got {self.azimuth_fov_deg!r}")
        object.__setattr__(self, "range_noise_std_m", non_negative("range_noise_std_m", self.range_noise_std_m))
        object.__setattr__(self, "seed", integer("seed", self.seed, minimum=0))
        rays = (_grid_count(self.azimuth_fov_deg, self.azimuth_resolution_deg, self.azimuth_fov_deg >= 360)
                * _grid_count(self.elevation_fov_deg, self.elevation_resolution_deg, False))
        within("azimuth_resolution_deg, elevation_resolution_deg", rays, LIMITS.rays, "rays",
               "coarsen the resolutions or narrow the fields of view")

    def directions(self) -> np.ndarray:
        """Unit ray directions in B, shape (n_rays, 3)."""
        return ray_directions(self)


def _grid_count(fov: float, resolution: float, wraps: bool) -> float:
    """Rays of one angle's grid (a float: a hostile resolution may ask for more than an int64 holds,
    or more than a float: inf, for a subnormal resolution)."""
    ratio = fov / resolution
    if not math.isfinite(ratio):
        return math.inf
    if wraps:  # all round: no ray twice at +-180 deg
        return max(1.0, float(round(ratio)))
    return math.floor(ratio + 1e-9) + 1.0


def _grid(fov: float, resolution: float, wraps: bool) -> np.ndarray:
    count = int(_grid_count(fov, resolution, wraps))
    if wraps:
        return resolution * np.arange(count)
    return -0.5 * (count - 1) * resolution + resolution * np.arange(count)


def ray_directions(sensor: Sensor) -> np.ndarray:
    """Unit vectors in B of the sensor's rays, shape (n_rays, 3); read-only, shared between equal sensors."""
    return _ray_directions(sensor.azimuth_fov_deg, sensor.azimuth_resolution_deg, sensor.elevation_fov_deg,
                           sensor.elevation_resolution_deg)


@functools.lru_cache(maxsize=256)
def _ray_directions(azimuth_fov: float, azimuth_resolution: float, elevation_fov: float,
                    elevation_resolution: float) -> np.ndarray:
    azimuth = np.radians(_grid(azimuth_fov, azimuth_resolution, azimuth_fov >= 360))
    elevation = np.radians(_grid(elevation_fov, elevation_resolution, False))
    az, el = np.meshgrid(azimuth, elevation, indexing="ij")
    # b3 points down, so "up" (positive elevation) is -b3.
    directions = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)], axis=-1)
    directions = np.ascontiguousarray(directions.reshape(-1, 3))
    directions.flags.writeable = False
    return directions


def rays_per_azimuth(sensor: Sensor) -> int:
    """Rays of one azimuth in :func:`ray_directions`: consecutive, elevations ascending."""
    return len(_grid(sensor.elevation_fov_deg, sensor.elevation_resolution_deg, False))


_MODULUS = 2147483647  # 2^31 - 1, Park-Miller "minimal standard" generator
_MULTIPLIER = 48271


@jit
def _uniform(rng):
    """Next uniform in (0, 1) from the Park-Miller generator whose state is ``rng[0]``."""
    rng[0] = (rng[0] * _MULTIPLIER) % _MODULUS
    return rng[0] / _MODULUS


@jit
def normal_sample(rng):
    """Standard normal sample (Box-Muller) from the run's generator state ``rng`` (int64 (1,))."""
    u1 = _uniform(rng)
    u2 = _uniform(rng)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@inline_jit
def _rays_in_inertial_frame(rotation, directions, start, stop, e, best):
    """Rays ``start <= ray < stop`` in I (O' d_B) into rows 0-2 of ``e``, 1 / (e0^2 + e1^2) into row 3.

    And their ``best`` (distances) set to inf.
    """
    r00, r01, r02 = rotation[0, 0], rotation[0, 1], rotation[0, 2]
    r10, r11, r12 = rotation[1, 0], rotation[1, 1], rotation[1, 2]
    r20, r21, r22 = rotation[2, 0], rotation[2, 1], rotation[2, 2]
    # Unsigned indices: Numba then wraps no negative index, and the loop stays SIMD.
    for ray in range(np.uint64(start), np.uint64(stop)):
        d0, d1, d2 = directions[0, ray], directions[1, ray], directions[2, ray]
        e0 = r00 * d0 + r10 * d1 + r20 * d2
        e1 = r01 * d0 + r11 * d1 + r21 * d2
        e[0, ray] = e0
        e[1, ray] = e1
        e[2, ray] = r02 * d0 + r12 * d1 + r22 * d2
        e[3, ray] = 1.0 / (e0 * e0 + e1 * e1)  # shared by all cylinders (see quadawc.model.world.cast_rays)
        best[ray] = math.inf


@inline_jit
def _column_ends(rotation, directions, span, n_columns, ends):
    """Horizontal directions in I of each column's first and last rays, into ``ends``.

    The layout of :func:`quadawc.model.world.columns_may_meet`.
    """
    r00, r01 = rotation[0, 0], rotation[0, 1]
    r10, r11 = rotation[1, 0], rotation[1, 1]
    r20, r21 = rotation[2, 0], rotation[2, 1]
    for j in range(n_columns):
        first, last = j * span, j * span + span - 1
        d0, d1, d2 = directions[0, first], directions[1, first], directions[2, first]
        ends[0, j] = r00 * d0 + r10 * d1 + r20 * d2
        ends[1, j] = r01 * d0 + r11 * d1 + r21 * d2
        d0, d1, d2 = directions[0, last], directions[1, last], directions[2, last]
        ends[2, j] = r00 * d0 + r10 * d1 + r20 * d2
        ends[3, j] = r01 * d0 + r11 * d1 + r21 * d2


@jit
def scan(position, rotation, directions, column, max_range, noise_std, world, rng, work, out):
    """One scan: the points hit by the rays, relative to the vehicle and resolved in B (m).

    Parameters
    ----------
    position : ndarray, shape (3,)
        Sensor (vehicle) position in I (m).
    rotation : ndarray, shape (3, 3)
        O, from I to B.
    directions : ndarray, shape (3, n_rays)
        Ray directions in B, one row per component (``Sensor.directions().T``, contiguous).
    column : int
        Rays per azimuth (:func:`rays_per_azimuth`): the rays come in columns of one
        azimuth, elevations ascending, which lets cylinders skip whole columns; 0 if the
        directions have no such structure.
    max_range, noise_std : float
        Range and range-noise standard deviation (m).
    world : ndarray, shape (n_obstacles, 8)
    rng : ndarray of int64, shape (1,)
        Noise generator state, advanced in place.
    work : ndarray, shape (SCAN_WORK_ROWS, n_rays)
        Scratch: the rays in I, the distances along them, the columns' ends and flags.
    out : ndarray, shape (n_rays, 3)
        Receives the points in B in its first rows, in the order of the rays.

    Returns
    -------
    n_points : int

    Notes
    -----
    The same ray tests as :func:`quadawc.model.world.ray_distance`, in the other loop order:
    for each obstacle in range (one whose nearest point is out of range is skipped, since
    no ray could hit it within range), one loop over each run of consecutive columns of
    rays that it may meet (:func:`quadawc.model.world.columns_may_meet`: a cylinder skips the
    columns that cannot meet it), with a single kind of test, which the compiler turns
    into SIMD code. A column is turned into I when a first obstacle may meet it, and a
    column that none may meet is neither turned nor cast. Without columns (``column``
    0), all the rays are one column.
    """
    n_rays = directions.shape[1]
    if n_rays == 0:
        return 0
    o0, o1, o2 = position[0], position[1], position[2]
    cull = column > 0 and n_rays % column == 0
    span = column if cull else n_rays
    n_columns = n_rays // span
    e = work[0:4]
    best = work[4]
    ends = work[5:9]
    meets = work[9]  # 1.0 where the obstacle may meet column j
    turned = work[10]  # 1.0 where column j's rays are in e, and their best set
    prepared = False  # at the first obstacle in range
    for row in range(world.shape[0]):
        if signed_distance(o0, o1, o2, world, row) > max_range:
            continue
        if not prepared:
            if cull:
                _column_ends(rotation, directions, span, n_columns, ends)
            for j in range(n_columns):
                meets[j] = 1.0
                turned[j] = 0.0
            prepared = True
        if cull:
            columns_may_meet(ends, n_columns, o0, o1, world, row, meets)
        j = 0
        while j < n_columns:
            if meets[j] == 0.0:
                j += 1
                continue
            k = j  # the run of columns j..k-1 that the obstacle may meet
            while k < n_columns and meets[k] != 0.0:
                if turned[k] == 0.0:
                    _rays_in_inertial_frame(rotation, directions, k * span, k * span + span, e, best)
                    turned[k] = 1.0
                k += 1
            cast_rays(o0, o1, o2, e, j * span, k * span, world, row, best)
            j = k
    if not prepared:  # no obstacle in range: no ray cast
        return 0
    n_points = 0
    for j in range(n_columns):
        if turned[j] == 0.0:
            continue
        for ray in range(j * span, j * span + span):
            distance = best[ray]
            if distance <= max_range:
                if noise_std > 0.0:
                    distance = max(0.0, distance + noise_std * normal_sample(rng))
                out[n_points, 0] = distance * directions[0, ray]
                out[n_points, 1] = distance * directions[1, ray]
                out[n_points, 2] = distance * directions[2, ray]
                n_points += 1
    return n_points
