"""Velocity and attitude control with static anti-windup, eqs. (11), (12), (33), (49).

Conventions as in :mod:`quadawc.model.dynamics` (k down, thrust along -b3, Z-Y-X Euler angles).
The controller knows the state exactly and nothing of the wind.

Derivatives of desired signals
------------------------------
tau_beta in (11) needs omega_d' and (33) needs Gamma_d'. The desired translational
velocities come with exact derivatives from the guidance filter (58), but Gamma_d (49)
also depends on the velocity errors, whose derivatives would need the (unknown, wind
affected) acceleration. quadawc therefore differentiates Gamma_d and omega_d with a
*filtered differentiator*: the first-order low-pass z' = (x - z) / tau_d, discretised
exactly over the control step h, whose output is the increment of z per unit time,

    d_k = (z_{k+1} - z_k) / h = (1 - exp(-h / tau_d)) / h * (x_k - z_k).

In continuous time this is s / (tau_d s + 1); in discrete time it follows a ramp with
its exact slope after the transient (no bias from the step), and it never divides a
raw one-step difference by h. Its time constant tau_d (default 5 ms) is far faster than
the attitude loop (K_Gamma = 4 /s) and the rate loop (K_omega / J ~ 150 /s).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.model.trig import arctan, sin_cos

__all__ = [
    "ControlParams",
    "desired_attitude",
    "desired_attitude_trig",
    "desired_body_rate",
    "attitude_control",
    "thrust_control",
    "filtered_derivative",
    "differentiator_gain",
]


class ControlParams(NamedTuple):
    """Gains as the compiled kernel takes them."""

    k_omega: np.ndarray  # (3, 3), N m s / rad, attitude-rate gain K_omega of (11)
    k_a: np.ndarray  # (3,), diagonal of the attitude AWC gain K_a of (11)
    k_w: float  # 1/s, vertical velocity gain K_W of (12)
    k_A: float  # thrust AWC gain K_A of (12) (k_a above is the attitude one, K_a)
    k_gamma: np.ndarray  # (3, 3), 1/s, attitude gain K_Gamma of (33)
    k_u: float  # 1/s, K_U of (49)
    k_v: float  # 1/s, K_V of (49)
    differentiator_gain: float  # (1 - exp(-h/tau_d)) / h, 1/s
    dynamic_rates: np.ndarray  # (4,), 1/s, Lambda of the dynamic AWC (quadawc.strategies.dynamic)
    awc_deadzone: int  # the AWC's deadzone model, quadawc.control.awc.PROPELLER_DEADZONE or BOX_DEADZONE
    awc_loop: int  # the AWC loop's treatment, quadawc.control.awc.EXACT_LOOP, DELAYED_LOOP or OPEN_LOOP
    awc_box_lower: tuple  # 4 floats, N and N m: the box deadzone's lower channel limits
    awc_box_upper: tuple  # 4 floats, N and N m: its upper channel limits
    awc_box_fixed: bool  # the scenario gave the box: a rate-aware AWC does not narrow it
    awc_gains: tuple  # 4 floats, (K_A, K_a1, K_a2, K_a3), as the strategies take them
    loop_gain: tuple  # 4 rows of 4 floats: G = M^-1 diag(awc_gains) M (quadawc.control.awc.loop_matrix)


def differentiator_gain(time_constant: float, step: float) -> float:
    """Gain (1 - exp(-h / tau_d)) / h of the filtered differentiator (1/s)."""
    return -math.expm1(-step / time_constant) / step


@inline_jit
def filtered_derivative(signal, memory, gain, step, out):
    """Filtered derivative of a vector signal, one control step (see the module docstring).

    ``memory`` holds the low-pass state z and is advanced in place; ``out`` receives
    d_k = gain (x_k - z_k).
    """
    for i in range(signal.shape[0]):
        out[i] = gain * (signal[i] - memory[i])
        memory[i] += step * out[i]
    return out


@jit
def desired_attitude(acceleration_x, acceleration_y, vertical_term, psi, out):
    """Desired roll and pitch, eq. (49), with psi_d = 0; see :func:`desired_attitude_trig`."""
    sp, cp = sin_cos(psi)
    return desired_attitude_trig(acceleration_x, acceleration_y, vertical_term, sp, cp, out)


@inline_jit
def desired_attitude_trig(acceleration_x, acceleration_y, vertical_term, sp, cp, out):
    """Desired roll and pitch, eq. (49), with psi_d = 0 (Remark 3.2).

    Parameters
    ----------
    acceleration_x, acceleration_y : float
        U_d' - K_U e_U and V_d' - K_V e_V (m/s^2).
    vertical_term : float
        W_d' - K_W e_W - g (m/s^2), the desired vertical specific force; negative while the
        vehicle is to be held up. A value above -1e-3 (asking to fall faster than g) is
        held at -1e-3 so that the angles stay defined.
    sp, cp : float
        Sine and cosine of the yaw angle psi.
    out : ndarray, shape (3,)
        Receives Gamma_d = [phi_d, theta_d, psi_d] (rad).

    Notes
    -----
    (49) inverts the translational dynamics (48); the c_theta in phi_d is taken at theta_d,
    so that the desired acceleration is produced exactly once the attitude tracks Gamma_d.
    """
    denominator = min(vertical_term, -1e-3)
    tan_theta_d = (acceleration_x * cp + acceleration_y * sp) / denominator
    theta_d = arctan(tan_theta_d)  # quadawc.model.trig: the same bits in SIMD lanes
    # cos(theta_d) = 1 / sqrt(1 + tan^2 theta_d), theta_d in (-pi/2, pi/2): no call of cos.
    phi_d = arctan((acceleration_x * sp - acceleration_y * cp) / math.sqrt(1.0 + tan_theta_d * tan_theta_d)
                   / denominator)
    out[0] = phi_d
    out[1] = theta_d
    out[2] = 0.0
    return out


@inline_jit
def desired_body_rate(q_matrix, gamma, gamma_d, gamma_d_dot, k_gamma, out):
    """Desired body rate omega_d = Q (Gamma_d' - K_Gamma e_Gamma), eq. (33), in rad/s.

    ``q_matrix`` is Q of eq. (9) at the actual attitude ``gamma``
    (:func:`quadawc.model.dynamics.euler_rate_matrix`), e_Gamma = Gamma - Gamma_d.
    """
    q_scratch = q_matrix
    for i in range(3):
        acc = 0.0
        for j in range(3):
            term = gamma_d_dot[j]
            for l in range(3):
                term -= k_gamma[j, l] * (gamma[l] - gamma_d[l])
            acc += q_scratch[i, j] * term
        out[i] = acc
    return out


@inline_jit
def attitude_control(omega, omega_d, omega_d_dot, vehicle, k_omega, tau_beta, tau_c):
    """Nominal attitude control torques of eq. (11), in N m.

    tau_beta = J omega_d' + omega_d x J omega and tau_c = -K_omega (omega - omega_d) are
    written into ``tau_beta`` and ``tau_c``. The AWC term tau_A is added by
    :mod:`quadawc.control.awc`.
    """
    jx, jy, jz = vehicle.inertia_x, vehicle.inertia_y, vehicle.inertia_z
    jw0, jw1, jw2 = jx * omega[0], jy * omega[1], jz * omega[2]
    tau_beta[0] = jx * omega_d_dot[0] + omega_d[1] * jw2 - omega_d[2] * jw1
    tau_beta[1] = jy * omega_d_dot[1] + omega_d[2] * jw0 - omega_d[0] * jw2
    tau_beta[2] = jz * omega_d_dot[2] + omega_d[0] * jw1 - omega_d[1] * jw0
    for i in range(3):
        acc = 0.0
        for j in range(3):
            acc -= k_omega[i, j] * (omega[j] - omega_d[j])
        tau_c[i] = acc
    return tau_c


@inline_jit
def thrust_control(tilt, w, w_d, w_d_dot, vehicle, k_w):
    """Nominal thrust of eq. (12), in N: returns (T_beta, T_c).

    T_beta = m (g - W_d') / (c_phi c_theta), T_c = m K_W e_W / (c_phi c_theta),
    e_W = W - W_d (W = z', positive down), with ``tilt`` = c_phi c_theta. The sign of T_c
    is reconstructed from (39): with T = T_beta + T_c the vertical error obeys e_W' = -K_W e_W.
    """
    t_beta = vehicle.mass * (vehicle.gravity - w_d_dot) / tilt
    t_c = vehicle.mass * k_w * (w - w_d) / tilt
    return t_beta, t_c
