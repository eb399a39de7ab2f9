import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Box, Cylinder, Sensor, Sphere
from quadawc.dynamics import rotation_matrix
from quadawc.sensor import SCAN_WORK_ROWS, ray_directions, scan
from quadawc.world import encode_world, ray_distance, signed_distance, world_clearance


def cast(obstacle, origin, direction):
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    return ray_distance(*map(float, origin), *d, encode_world([obstacle]))


def test_ray_casts_by_hand():
    assert cast(Sphere((5, 0, 0), 1.0), (0, 0, 0), (1, 0, 0)) == pytest.approx(4.0)
    assert cast(Sphere((5, 0, 0), 1.0), (0, 0, 0), (-1, 0, 0)) == math.inf
    assert cast(Sphere((5, 0.5, 0), 1.0), (0, 0, 0), (1, 0, 0)) == pytest.approx(5 - math.sqrt(0.75))
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (1, 0, 0)) == pytest.approx(2.0)
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (1, 0.25, 0)) == pytest.approx(2 * math.sqrt(1 + 1 / 16))
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (0, 1, 0)) == math.inf
    cylinder = Cylinder((3, 0), 0.5, (-1.0, 1.0))
    assert cast(cylinder, (0, 0, 0), (1, 0, 0)) == pytest.approx(2.5)
    assert cast(cylinder, (0, 0, -1.0001), (1, 0, 0)) == math.inf  # passes above it
    assert cast(cylinder, (3, 0, -4), (0, 0, 1)) == pytest.approx(3.0)  # hits the top cap from above
    assert cast(cylinder, (3.3, 0, 5), (0, 0, -1)) == pytest.approx(4.0)  # the bottom cap


def test_signed_distances_by_hand():
    sphere = encode_world([Sphere((3, 4, 0), 1.0)])
    assert signed_distance(0.0, 0, 0, sphere, 0) == pytest.approx(4.0)
    assert signed_distance(3.0, 4, 0, sphere, 0) == pytest.approx(-1.0)
    box = encode_world([Box((0, 0, 0), (2, 4, 6))])
    assert signed_distance(3.0, 0, 0, box, 0) == pytest.approx(2.0)
    assert signed_distance(2.0, 3.0, 0, box, 0) == pytest.approx(math.sqrt(2))
    assert signed_distance(0.0, 0, 0, box, 0) == pytest.approx(-1.0)
    cylinder = encode_world([Cylinder((0, 0), 1.0, (0.0, 2.0))])
    assert signed_distance(3.0, 0, 1, cylinder, 0) == pytest.approx(2.0)
    assert signed_distance(0.0, 0, -0.5, cylinder, 0) == pytest.approx(0.5)
    assert signed_distance(0.5, 0, 1.0, cylinder, 0) == pytest.approx(-0.5)
    assert world_clearance(0.0, 0.0, 0.0, encode_world([])) == math.inf


def test_obstacle_validation_names_the_field():
    with pytest.raises(ValueError, match="radius_m"):
        Sphere((0, 0, 0), -1.0)
    with pytest.raises(ValueError, match="size_m"):
        Box((0, 0, 0), (1, 0, 1))
    with pytest.raises(ValueError, match="z_range_m"):
        Cylinder((0, 0), 1.0, (2.0, 1.0))


def test_scan_returns_points_in_body_frame():
    sensor = Sensor(range_m=5.0, azimuth_fov_deg=360, azimuth_resolution_deg=90, elevation_fov_deg=0)
    directions = ray_directions(sensor)
    np.testing.assert_allclose(directions, [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], atol=1e-15)
    world = encode_world([Box((3, 0, 0), (2, 10, 10))])  # a wall at x = 2
    out = np.empty((4, 3))
    rng = np.array([1], dtype=np.int64)
    # Yawed +90 deg: the wall, along +i in I, lies along -b2 in B.
    psi = math.pi / 2
    rotation = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    n = scan(np.zeros(3), rotation, np.ascontiguousarray(directions.T), 1, 5.0, 0.0, world, rng,
             np.empty((SCAN_WORK_ROWS, 4)), out)
    assert n == 1
    np.testing.assert_allclose(out[0], [0.0, -2.0, 0.0], atol=1e-12)
    # Out of range: nothing.
    assert scan(np.array([-4.0, 0, 0]), np.eye(3), np.ascontiguousarray(directions.T), 1, 5.0, 0.0, world, rng,
                np.empty((SCAN_WORK_ROWS, 4)), out) == 0


def test_range_noise_is_seeded_and_has_the_requested_spread():
    sensor = Sensor(elevation_fov_deg=0, azimuth_resolution_deg=1)
    directions = ray_directions(sensor)
    world = encode_world([Sphere((0, 0, 0), 3.0)])  # all round at 3 m from the centre
    # Inside the sphere every ray hits its inner surface at 3 m.

    def noisy(seed):
        out = np.empty((len(directions), 3))
        rng = np.array([seed], dtype=np.int64)
        n = scan(np.zeros(3), np.eye(3), np.ascontiguousarray(directions.T), 1, 5.0, 0.05, world, rng,
                 np.empty((SCAN_WORK_ROWS, len(directions))), out)
        return np.linalg.norm(out[:n], axis=1)

    a, b, c = noisy(7), noisy(7), noisy(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.mean() == pytest.approx(3.0, abs=3 * 0.05 / math.sqrt(len(a)) + 1e-3)
    assert a.std() == pytest.approx(0.05, rel=0.2)


def test_rays_per_azimuth_counts_the_consecutive_rays_of_one_azimuth():
    from quadawc.sensor import rays_per_azimuth

    for sensor in (Sensor(), Sensor(elevation_fov_deg=0), Sensor(elevation_fov_deg=30, elevation_resolution_deg=10)):
        column = rays_per_azimuth(sensor)
        d = ray_directions(sensor).reshape(-1, column, 3)  # (azimuths, elevations, 3)
        azimuth = np.arctan2(d[..., 1], d[..., 0])
        np.testing.assert_allclose(azimuth, azimuth[:, :1].repeat(column, axis=1), atol=1e-12)
        assert np.all(np.diff(-d[..., 2], axis=1) > 0)  # elevation (up = -b3) ascending
    assert rays_per_azimuth(Sensor()) == 13


@st.composite
def poses(draw):
    """A position near, beside or above the pillars, and any attitude up to steep tilts."""
    x = draw(st.floats(-1.0, 5.0))
    y = draw(st.floats(-1.0, 4.0))
    z = draw(st.floats(-2.0, 7.0))
    phi, theta = draw(st.floats(-1.3, 1.3)), draw(st.floats(-1.3, 1.3))
    psi = draw(st.floats(-math.pi, math.pi))
    return np.array([x, y, z]), rotation_matrix(phi, theta, psi, np.empty((3, 3)))


SENSORS = (Sensor(), Sensor(elevation_fov_deg=0), Sensor(elevation_fov_deg=180, elevation_resolution_deg=15),
           Sensor(azimuth_fov_deg=90, azimuth_resolution_deg=2, elevation_fov_deg=20, elevation_resolution_deg=5))


def _scan(position, rotation, directions, column, world):
    n = directions.shape[1]
    out = np.empty((n, 3))
    k = scan(position, rotation, directions, column, 5.0, 0.0, world, np.ones(1, dtype=np.int64),
             np.empty((SCAN_WORK_ROWS, n)), out)
    return out[:k]


@given(poses(), st.sampled_from([0.3, 0.05, 1.0]), st.sampled_from(SENSORS), st.booleans())
@settings(max_examples=300, deadline=None)
def test_skipping_columns_that_miss_a_cylinder_changes_no_point(pose, radius, sensor, mixed):
    # The scan skips the columns of rays that cannot meet a cylinder: bit for bit the
    # points of the scan that tests every ray, for sensors with one elevation, with
    # vertical rays, and with a narrow field of view; in a world of cylinders only, and
    # with a sphere and a box among them (which every column may meet).
    from quadawc.sensor import rays_per_azimuth

    position, rotation = pose
    directions = np.ascontiguousarray(ray_directions(sensor).T)
    obstacles = [Cylinder((1.48, 1.2), radius, (0.0, 5.0)), Cylinder((2.32, 0.8), 0.3, (0.0, 5.0)),
                 Cylinder((position[0] + 0.31, position[1]), 0.3, (0.0, 5.0))]  # one just beside
    if mixed:
        obstacles[1:1] = [Sphere((0.5, 3.0, 2.0), 0.6), Box((3.5, 2.5, 1.0), (0.4, 1.0, 2.0))]
    world = encode_world(obstacles)
    culled = _scan(position, rotation, directions, rays_per_azimuth(sensor), world)
    np.testing.assert_array_equal(culled, _scan(position, rotation, directions, 0, world))


def test_scan_finds_the_points_of_casting_each_ray_alone():
    # Against quadawc.world.ray_distance, which casts one ray at all obstacles in turn (the
    # other loop order, with no column culling), on poses along the Case 2 flight and a
    # world of all three kinds. Equal to rounding: the compiled loops fuse multiply-adds
    # differently.
    from quadawc.scenarios import paper
    from quadawc.sensor import rays_per_azimuth
    from quadawc import simulate

    scenario = paper(2, duration_s=12.0)
    flight = simulate(scenario, log=100)
    world = encode_world([*scenario.obstacles, Sphere((1.5, 2.2, 1.5), 0.4), Box((3.0, 1.6, 2.0), (0.3, 0.3, 1.0))])
    directions_b = ray_directions(scenario.sensor)
    directions = np.ascontiguousarray(directions_b.T)
    checked = 0
    poses = flight.to_dataframe()[["x", "y", "z", "phi", "theta", "psi"]].to_numpy()
    for x, y, z, phi, theta, psi in poses:
        position = np.array([x, y, z])
        rotation = rotation_matrix(phi, theta, psi, np.empty((3, 3)))
        directions_i = directions_b @ rotation  # O' d_B, one row per ray
        distance = np.array([ray_distance(*position, *d, world) for d in directions_i])
        hit = distance <= 5.0
        expected = distance[hit, None] * directions_b[hit]
        np.testing.assert_allclose(_scan(position, rotation, directions, rays_per_azimuth(scenario.sensor), world),
                                   expected, rtol=0, atol=1e-9)
        checked += int(hit.sum())
    assert checked > 1000  # the flight sees the obstacles
