import math

import numpy as np
import pytest

from quadawc.control.laws import (
    attitude_control,
    desired_attitude,
    desired_body_rate,
    differentiator_gain,
    filtered_derivative,
    thrust_control,
)
from quadawc.model.dynamics import derivative, euler_rate_matrix


def test_desired_attitude_by_hand():
    out = np.empty(3)
    desired_attitude(0.0, 0.0, -9.81, 0.0, out)
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])
    desired_attitude(1.0, 0.0, -9.81, 0.0, out)  # accelerate along +i: pitch nose down
    assert out[1] == pytest.approx(math.atan(1.0 / -9.81))
    assert out[0] == 0.0
    desired_attitude(0.0, 1.0, -9.81, 0.0, out)  # accelerate along +j: roll right
    assert out[0] == pytest.approx(math.atan(1.0 / 9.81))


@pytest.mark.parametrize("accel", [(1.0, 0.5, -1.0), (-2.0, 3.0, 0.5), (0.3, -0.2, 0.0)])
@pytest.mark.parametrize("psi", [0.0, 0.4])
def test_desired_attitude_realises_the_desired_acceleration(vehicle, accel, psi):
    # Eq. (49) inverts eq. (5): at Gamma_d with thrust m |a - g k| the dynamics give accel.
    ax, ay, az = accel
    out = np.empty(3)
    desired_attitude(ax, ay, az - 9.81, psi, out)
    state = np.zeros(12)
    state[6:9] = [out[0], out[1], psi]
    thrust = vehicle.mass_kg * (9.81 - az) / (math.cos(out[0]) * math.cos(out[1]))
    speeds = np.sqrt(vehicle.inverse_mixer @ [thrust, 0, 0, 0])
    np.testing.assert_allclose(derivative(state, speeds, vehicle)[3:6], accel, atol=1e-12)


def test_filtered_derivative_follows_a_ramp_exactly():
    step, tau = 1e-3, 5e-3
    gain = differentiator_gain(tau, step)
    memory = np.array([0.0])
    out = np.empty(1)
    for k in range(200):
        filtered_derivative(np.array([2.5 * k * step]), memory, gain, step, out)
    assert out[0] == pytest.approx(2.5, rel=1e-9)


def test_filtered_derivative_of_a_sine_is_s_over_tau_s_plus_1():
    step, tau, w = 1e-4, 5e-3, 20.0
    gain = differentiator_gain(tau, step)
    memory = np.array([0.0])
    out = np.empty(1)
    values = []
    times = np.arange(0, 2.0, step)
    for t in times:
        filtered_derivative(np.array([math.sin(w * t)]), memory, gain, step, out)
        values.append(out[0])
    tail = times > 1.0
    # Steady state of s/(tau s + 1) for sin(w t): amplitude w / sqrt(1 + (w tau)^2), phase +90 - atan(w tau).
    amplitude = w / math.sqrt(1 + (w * tau) ** 2)
    phase = math.pi / 2 - math.atan(w * tau)
    expected = amplitude * np.sin(w * times[tail] + phase)
    np.testing.assert_allclose(np.array(values)[tail], expected, atol=0.01 * amplitude)


def test_thrust_control_by_hand(vehicle):
    p = vehicle.params()
    t_beta, t_c = thrust_control(1.0, 0.0, 0.0, 0.0, p, 0.9019)
    assert t_beta == pytest.approx(1.01 * 9.81) and t_c == 0.0
    # Sinking faster than desired (W > W_d, k down) asks for more thrust; tilt divides by c_phi c_theta.
    tilt = math.cos(0.3) * math.cos(0.2)
    t_beta, t_c = thrust_control(tilt, 1.0, 0.5, 0.0, p, 0.9019)
    assert t_c == pytest.approx(1.01 * 0.9019 * 0.5 / tilt)
    assert t_beta == pytest.approx(1.01 * 9.81 / tilt)


def test_attitude_control_by_hand(vehicle):
    p = vehicle.params()
    j = np.diag(vehicle.inertia_kg_m2)
    omega = np.array([0.1, -0.2, 0.3])
    omega_d = np.array([0.5, 0.4, -0.1])
    omega_d_dot = np.array([1.0, 2.0, 3.0])
    k = 0.8915 * np.eye(3)
    tau_beta, tau_c = np.empty(3), np.empty(3)
    attitude_control(omega, omega_d, omega_d_dot, p, k, tau_beta, tau_c)
    np.testing.assert_allclose(tau_beta, j @ omega_d_dot + np.cross(omega_d, j @ omega), rtol=1e-14)
    np.testing.assert_allclose(tau_c, -k @ (omega - omega_d), rtol=1e-14)


def test_desired_body_rate_eq_33():
    gamma = np.array([0.1, -0.2, 0.05])
    gamma_d = np.array([0.0, 0.1, 0.0])
    gamma_d_dot = np.array([0.3, -0.1, 0.0])
    k = 4.0 * np.eye(3)
    out = np.empty(3)
    phi, theta = gamma[0], gamma[1]
    desired_body_rate(euler_rate_matrix(phi, theta, np.empty((3, 3))), gamma, gamma_d, gamma_d_dot, k, out)
    q = np.array([[1, 0, -math.sin(theta)], [0, math.cos(phi), math.sin(phi) * math.cos(theta)],
                  [0, -math.sin(phi), math.cos(phi) * math.cos(theta)]])
    np.testing.assert_allclose(out, q @ (gamma_d_dot - k @ (gamma - gamma_d)), rtol=1e-14)
