import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from quadawc import Vehicle
from quadawc.model.dynamics import derivative, euler_rate_matrix, euler_rates, rotation_matrix
from quadawc.model.integrate import rk4_step


def test_hover_is_an_equilibrium(vehicle):
    speeds = np.full(4, vehicle.hover_propeller_speed_rad_s)
    np.testing.assert_allclose(derivative(np.zeros(12), speeds, vehicle), np.zeros(12), atol=1e-12)


def test_rotation_matrix_matches_scipy_zyx():
    for phi, theta, psi in [(0.1, -0.2, 0.3), (-1.0, 0.5, 2.0), (0.0, 0.0, -3.0)]:
        o = rotation_matrix(phi, theta, psi, np.empty((3, 3)))
        # scipy: intrinsic Z-Y-X rotation maps body vectors to the inertial frame, i.e. O'.
        body_to_inertial = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
        np.testing.assert_allclose(o, body_to_inertial.T, atol=1e-14)


def test_euler_rates_invert_q():
    q = euler_rate_matrix(0.3, -0.4, np.empty((3, 3)))
    omega = np.array([0.5, -1.0, 2.0])
    gamma_dot = euler_rates(0.3, -0.4, *omega, np.empty(3))
    np.testing.assert_allclose(q @ gamma_dot, omega, atol=1e-14)


def test_tilted_hover_thrust_accelerates_as_eq_5_by_hand(vehicle):
    # Roll phi at hover thrust: y'' = T sin(phi) / m, z'' = g - T cos(phi) / m.
    phi = 0.2
    state = np.zeros(12)
    state[6] = phi
    speeds = np.full(4, vehicle.hover_propeller_speed_rad_s)
    d = derivative(state, speeds, vehicle)
    g = 9.81
    assert d[3] == pytest.approx(0.0, abs=1e-12)
    assert d[4] == pytest.approx(g * math.sin(phi))
    assert d[5] == pytest.approx(g - g * math.cos(phi))


def test_wind_force_enters_eq_5(vehicle):
    speeds = np.full(4, vehicle.hover_propeller_speed_rad_s)
    d = derivative(np.zeros(12), speeds, vehicle, external_force=[0.0, 2.02, 0.0])
    assert d[4] == pytest.approx(2.0)


def _integrate(state, wrench, force, vehicle, step, n):
    params = vehicle.params()
    out = np.empty(12)
    for _ in range(n):
        rk4_step(state, np.asarray(wrench, float), np.asarray(force, float), params, step, out)
        state = out.copy()
    return state


def test_free_fall_is_exact(vehicle):
    state = np.zeros(12)
    state[3:6] = [1.0, -2.0, 0.5]
    t = 1.3
    final = _integrate(state, [0, 0, 0, 0], [0, 0, 0], vehicle, t / 130, 130)
    expected_position = [1.0 * t, -2.0 * t, 0.5 * t + 0.5 * 9.81 * t * t]
    np.testing.assert_allclose(final[0:3], expected_position, rtol=1e-12)
    np.testing.assert_allclose(final[3:6], [1.0, -2.0, 0.5 + 9.81 * t], rtol=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_pure_torque_about_one_axis_is_exact(vehicle, axis):
    # Constant torque tau about one body axis from rest, weightless (thrust balances nothing:
    # gravity only moves the centre of mass): omega = tau t / J, angle = tau t^2 / (2 J).
    tau, t = 0.01, 0.5
    wrench = [0.0, 0.0, 0.0, 0.0]
    wrench[1 + axis] = tau
    final = _integrate(np.zeros(12), wrench, [0, 0, 0], vehicle, t / 100, 100)
    inertia = vehicle.inertia_kg_m2[axis]
    assert final[9 + axis] == pytest.approx(tau * t / inertia, rel=1e-12)
    assert final[6 + axis] == pytest.approx(tau * t * t / (2 * inertia), rel=1e-10)
    others = [i for i in range(3) if i != axis]
    np.testing.assert_allclose(final[[9 + i for i in others]], 0.0, atol=1e-14)


@given(
    st.lists(st.floats(-3, 3), min_size=12, max_size=12),
    st.lists(st.floats(0, 700), min_size=4, max_size=4),
)
@settings(max_examples=25, deadline=None)
def test_batch_contract(state_values, speed_values):
    vehicle = Vehicle()
    rng = np.random.default_rng(abs(hash(tuple(state_values))) % 2**32)
    states = np.array(state_values) + rng.normal(size=(5, 12))
    states[:, 7] = np.clip(states[:, 7], -1.4, 1.4)
    speeds = np.array(speed_values) + rng.uniform(0, 50, size=(5, 4))
    forces = rng.normal(size=(5, 3))
    batch = derivative(states, speeds, vehicle, forces)
    assert batch.shape == (5, 12)
    for i in range(5):
        np.testing.assert_array_equal(batch[i], derivative(states[i], speeds[i], vehicle, forces[i]))


def test_bad_shapes_are_clear_errors(vehicle):
    with pytest.raises(ValueError, match="state"):
        derivative(np.zeros(11), np.zeros(4), vehicle)
    with pytest.raises(ValueError, match="propeller_speeds"):
        derivative(np.zeros(12), np.zeros(3), vehicle)
    with pytest.raises(ValueError, match="external_force"):
        derivative(np.zeros((2, 12)), np.zeros(4), vehicle, np.zeros((3, 3)))
