"""The range sensor (quadawc.model.sensor): ray grid, scans against casting each ray alone, noise."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Box, Cylinder, Sensor, Sphere
from quadawc.model.dynamics import rotation_matrix
from quadawc.model.sensor import SCAN_WORK_ROWS, normal_sample, ray_directions, rays_per_azimuth, scan
from quadawc.model.world import encode_world, ray_distance


def test_the_default_grid_by_hand():
    # 360 deg in 4 deg steps: 90 azimuths from 0 (no ray twice at +-180); +-45 deg in 7.5 deg steps: 13 elevations.
    d = ray_directions(Sensor())
    assert d.shape == (90 * 13, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-15)
    elevations = np.degrees(np.arcsin(-d[:13, 2]))
    np.testing.assert_allclose(elevations, np.arange(-45.0, 45.1, 7.5), atol=1e-12)
    azimuths = np.degrees(np.arctan2(d[::13, 1], d[::13, 0])) % 360
    np.testing.assert_allclose(azimuths, np.arange(0.0, 360.0, 4.0), atol=1e-12)
    assert not d.flags.writeable and ray_directions(Sensor()) is d  # shared between equal sensors


@pytest.mark.parametrize("field, value, message", [
    ("range_m", 0.0, "range_m: must be a positive number"),
    ("azimuth_resolution_deg", True, "azimuth_resolution_deg: must be a positive number"),
    ("elevation_fov_deg", 200.0, "elevation_fov_deg: must lie in \\[0, 180\\]"),
    ("azimuth_fov_deg", 400.0, "azimuth_fov_deg: must be at most 360"),
    ("range_noise_std_m", -0.1, "range_noise_std_m: must be a number >= 0"),
    ("range_noise_std_m", float("inf"), "range_noise_std_m: must be a number >= 0"),
    ("range_m", float("inf"), "range_m: must be a positive number"),
    ("seed", -1, "seed: must be an integer >= 0"),
    ("seed", 1.0, "seed: expected an integer"),
])
def test_a_bad_sensor_names_its_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        Sensor(**{field: value})


def test_normal_samples_have_the_moments_of_a_standard_normal():
    rng = np.ones(1, dtype=np.int64)
    x = np.array([normal_sample(rng) for _ in range(40_000)])
    assert abs(x.mean()) < 0.02 and abs(x.std() - 1.0) < 0.02
    # The fraction beyond 1.96 sigma, 5 % for a normal law (binomial sd 0.11 %).
    assert abs(np.mean(np.abs(x) > 1.96) - 0.05) < 0.004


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
    from quadawc.model.sensor import rays_per_azimuth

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
    from quadawc.model.sensor import rays_per_azimuth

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
    # Against quadawc.model.world.ray_distance, which casts one ray at all obstacles in turn (the
    # other loop order, with no column culling), on poses along the Case 2 flight and a
    # world of all three kinds. Equal to rounding: the compiled loops fuse multiply-adds
    # differently.
    from quadawc.scenario.paper import paper
    from quadawc.model.sensor import rays_per_azimuth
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
