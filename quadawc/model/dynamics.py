"""Rigid-body dynamics of the quadrotor, eqs. (3)-(10), with an external (wind) force.

State vector (shape (12,)), SI units:

=====  ==========================================================  ======
index  quantity                                                    unit
=====  ==========================================================  ======
0-2    position q = [x, y, z] of the centre of mass in I            m
3-5    velocity [U, V, W] = q' in I                                 m/s
6-8    Euler angles Gamma = [phi, theta, psi] (Z-Y-X: roll, pitch, yaw)  rad
9-11   body rates omega = [omega1, omega2, omega3] in B             rad/s
=====  ==========================================================  ======

Frames: the inertial frame I has unit vectors i, j, k with **k pointing down**; gravity
acts along +k. The body frame B is attached at the centre of mass; thrust acts along -b3.
O(phi, theta, psi) of eq. (3) rotates vectors from I to B; its transpose maps B to I.
"""

from __future__ import annotations

import math

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.model.saturation import wrench_from_squared_speeds
from quadawc.model.vehicle import Vehicle

__all__ = [
    "STATE_SIZE",
    "rotation_matrix",
    "rotation_matrix_trig",
    "euler_rate_matrix",
    "euler_rate_matrix_trig",
    "euler_rates",
    "wrench_derivative",
    "state_derivative",
    "derivative",
]

STATE_SIZE = 12


@jit
def rotation_matrix(phi, theta, psi, out):
    """Rotation O from I to B, eq. (3), Z-Y-X Euler angles (rad). Writes ``out`` (3, 3)."""
    return rotation_matrix_trig(math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi),
                                math.cos(psi), out)


@inline_jit
def rotation_matrix_trig(sf, cf, st, ct, sp, cp, out):
    """Eq. (3) from the sines and cosines of phi, theta, psi. Writes ``out`` (3, 3)."""
    out[0, 0] = ct * cp
    out[0, 1] = ct * sp
    out[0, 2] = -st
    out[1, 0] = sf * st * cp - cf * sp
    out[1, 1] = sf * st * sp + cf * cp
    out[1, 2] = sf * ct
    out[2, 0] = cf * st * cp + sf * sp
    out[2, 1] = cf * st * sp - sf * cp
    out[2, 2] = cf * ct
    return out


@jit
def euler_rate_matrix(phi, theta, out):
    """Q of eqs. (8)-(9): omega = Q Gamma'. Writes ``out`` (3, 3)."""
    return euler_rate_matrix_trig(math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), out)


@inline_jit
def euler_rate_matrix_trig(sf, cf, st, ct, out):
    """Q of eq. (9) from the sines and cosines of phi and theta. Writes ``out`` (3, 3)."""
    out[0, 0] = 1.0
    out[0, 1] = 0.0
    out[0, 2] = -st
    out[1, 0] = 0.0
    out[1, 1] = cf
    out[1, 2] = sf * ct
    out[2, 0] = 0.0
    out[2, 1] = -sf
    out[2, 2] = cf * ct
    return out


@inline_jit
def _euler_rates_trig(sf, cf, st, ct, omega1, omega2, omega3):
    """Eq. (10) from the sines and cosines of phi and theta: (phi', theta', psi')."""
    lateral = (omega2 * sf + omega3 * cf) / ct
    return omega1 + lateral * st, omega2 * cf - omega3 * sf, lateral


@jit
def euler_rates(phi, theta, omega1, omega2, omega3, out):
    """Gamma' = Q^-1 omega, eq. (10), valid for theta != +-pi/2. Writes ``out`` (3,)."""
    out[0], out[1], out[2] = _euler_rates_trig(math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta),
                                               omega1, omega2, omega3)
    return out


@inline_jit
def wrench_derivative(state, wrench, force, vehicle, out):
    """Time derivative of the state under a wrench acting on the body, eqs. (5), (6), (10).

    Parameters
    ----------
    state : ndarray, shape (12,)
        See the module docstring.
    wrench : ndarray, shape (4,)
        Thrust T (N, along -b3) and body torques [tau1, tau2, tau3] (N m, in B) that act,
        i.e. after saturation.
    force : ndarray, shape (3,)
        External force in I (N), e.g. wind; added to the translational dynamics (5).
    vehicle : VehicleParams
    out : ndarray, shape (12,)
        Receives d(state)/dt.

    Returns
    -------
    out : ndarray
    """
    phi, theta, psi = state[6], state[7], state[8]
    d = state_derivative(
        (state[0], state[1], state[2], state[3], state[4], state[5], phi, theta, psi, state[9], state[10],
         state[11]), math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi),
        wrench[0], wrench[1], wrench[2], wrench[3], force[0], force[1], force[2], vehicle)
    for i in range(STATE_SIZE):
        out[i] = d[i]
    return out


@inline_jit
def state_derivative(state, sf, cf, st, ct, sp, cp, thrust, tau1, tau2, tau3, f0, f1, f2, vehicle):
    """Eqs. (5), (6), (10) on scalars: the one copy of the equations of motion.

    Parameters
    ----------
    state : tuple of 12 floats
        See the module docstring.
    sf, cf, st, ct, sp, cp : float
        Sines and cosines of the state's phi, theta, psi: the integrator knows them
        without calling ``sin`` and ``cos`` at every stage (:func:`quadawc.model.integrate.rk4_step`).
    thrust, tau1, tau2, tau3 : float
        Delivered thrust (N, along -b3) and body torques (N m, in B).
    f0, f1, f2 : float
        External force in I (N).
    vehicle : VehicleParams

    Returns
    -------
    tuple of 12 floats
        d(state)/dt. Scalars in and out, so that the compiled integrator keeps its stages
        in registers.
    """
    w1, w2, w3 = state[9], state[10], state[11]
    # Reciprocals, which the compiler takes out of the integration loop: divisions are slow.
    inv_m = 1.0 / vehicle.mass
    jx, jy, jz = vehicle.inertia_x, vehicle.inertia_y, vehicle.inertia_z
    inv_jx, inv_jy, inv_jz = 1.0 / jx, 1.0 / jy, 1.0 / jz
    # Attitude kinematics, eq. (10).
    phi_dot, theta_dot, psi_dot = _euler_rates_trig(sf, cf, st, ct, w1, w2, w3)
    return (
        state[3],
        state[4],
        state[5],
        # Translational dynamics, eq. (5), plus the external force.
        (-thrust * (cf * st * cp + sf * sp) + f0) * inv_m,
        (-thrust * (cf * st * sp - sf * cp) + f1) * inv_m,
        vehicle.gravity + (-thrust * cf * ct + f2) * inv_m,
        phi_dot,
        theta_dot,
        psi_dot,
        # Rotational dynamics, eq. (6): J omega' = tau - omega x J omega, J diagonal.
        (tau1 - (w2 * jz * w3 - w3 * jy * w2)) * inv_jx,
        (tau2 - (w3 * jx * w1 - w1 * jz * w3)) * inv_jy,
        (tau3 - (w1 * jy * w2 - w2 * jx * w1)) * inv_jz,
    )


@jit
def _derivative_rows(states, speeds, forces, vehicle, out):
    wrench = np.empty(4)
    squared = np.empty(4)
    for row in range(states.shape[0]):
        for i in range(4):
            squared[i] = speeds[row, i] * speeds[row, i]
        wrench_from_squared_speeds(squared, vehicle, wrench)
        wrench_derivative(states[row], wrench, forces[row], vehicle, out[row])
    return out


def derivative(
    state: np.ndarray,
    propeller_speeds: np.ndarray,
    vehicle: Vehicle | None = None,
    external_force: np.ndarray | None = None,
) -> np.ndarray:
    """Time derivative of the quadrotor state, eqs. (3)-(10).

    Parameters
    ----------
    state : array_like, shape (12,) or (N, 12)
        [x, y, z, U, V, W, phi, theta, psi, omega1, omega2, omega3] (m, m/s, rad, rad/s);
        inertial position and velocity in I (k down), Z-Y-X Euler angles, body rates in B.
    propeller_speeds : array_like, shape (4,) or (N, 4)
        Speeds the propellers actually deliver (rad/s). Not clipped here: saturation is
        applied before, by the controller's actuator model.
    vehicle : Vehicle, optional
        Defaults to the paper's vehicle.
    external_force : array_like, shape (3,) or (N, 3), optional
        External force in I (N), e.g. wind. Defaults to zero.

    Returns
    -------
    ndarray, shape like ``state``
        d(state)/dt. For a batch, row i equals ``derivative(state[i], propeller_speeds[i], ...)``.
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    states = np.asarray(state, dtype=float)
    single = states.ndim == 1
    states2 = np.atleast_2d(states)
    if states2.ndim != 2 or states2.shape[1] != STATE_SIZE:
        raise ValueError(f"state: expected shape (12,) or (N, 12), got {states.shape}")
    n = states2.shape[0]
    speeds = np.asarray(propeller_speeds, dtype=float)
    speeds2 = np.broadcast_to(np.atleast_2d(speeds), (n, 4)) if speeds.shape[-1:] == (4,) else None
    if speeds2 is None or speeds.ndim > 2 or (speeds.ndim == 2 and speeds.shape[0] not in (1, n)):
        raise ValueError(f"propeller_speeds: expected shape (4,) or ({n}, 4), got {speeds.shape}")
    if external_force is None:
        forces2 = np.zeros((n, 3))
    else:
        forces = np.asarray(external_force, dtype=float)
        if forces.shape[-1:] != (3,) or forces.ndim > 2 or (forces.ndim == 2 and forces.shape[0] not in (1, n)):
            raise ValueError(f"external_force: expected shape (3,) or ({n}, 3), got {forces.shape}")
        forces2 = np.broadcast_to(np.atleast_2d(forces), (n, 3))
    out = np.empty((n, STATE_SIZE))
    _derivative_rows(
        np.ascontiguousarray(states2), np.ascontiguousarray(speeds2), np.ascontiguousarray(forces2),
        vehicle.params(), out,
    )
    return out[0] if single else out
