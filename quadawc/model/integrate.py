"""Fixed-step explicit Runge-Kutta integration of the rigid-body dynamics.

A method is its Butcher tableau, held as constants (as in ``scipy.integrate``). The
classical fourth-order method is the default; the wrench and the external force are
held constant over one step (zero-order hold from the controller and the wind model).
"""

from __future__ import annotations

import math

import numpy as np

from quadawc._jit import by_lanes, inline_jit
from quadawc._lanes import WIDTH, all_lanes, lane, where, with_lane
from quadawc.model.dynamics import STATE_SIZE, state_derivative
from quadawc.model.trig import sin_cos

__all__ = ["RK4_A", "RK4_B", "RK4_C", "RK4_ORDER", "rk4_step", "rk4_tuple", "rk4_tuple_trig", "shifted_sin_cos"]

#: Butcher tableau of the classical fourth-order Runge-Kutta method.
RK4_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
RK4_B = np.array([1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0])
RK4_C = np.array([0.0, 0.5, 0.5, 1.0])
RK4_ORDER = 4


@inline_jit
def _shifted_sin_cos(sin_a, cos_a, d):
    """(sin(a + d), cos(a + d)) from sin a, cos a and an increment d (rad).

    An integrator stage moves an Euler angle by a small d (h/2 times a rate: 5e-4 rad per
    rad/s at 1 kHz), so its sine and cosine follow from the angle-addition formulas with
    sin d and cos d from their Taylor series: to d^5 and d^6 for |d| < 2^-8 (rates below
    ~8 rad/s at 1 kHz), to d^9 and d^10 for |d| < 1/16. In both the omitted terms are
    below 1e-18 (relative), far under the rounding of a double. Larger increments take
    ``math.sin`` and ``math.cos``.
    """
    if abs(d) < 0.00390625:  # |d| < 2^-8 (rates below ~8 rad/s at 1 kHz): first omitted terms below 1e-18
        d2 = d * d
        sin_d = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0)))
        cos_d = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0)))
    elif abs(d) < 0.0625:
        d2 = d * d
        sin_d = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362880.0)))))
        cos_d = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (
            1.0 / 40320.0 + d2 * (-1.0 / 3628800.0)))))
    else:
        sin_d, cos_d = math.sin(d), math.cos(d)
    return sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d


@inline_jit
def _shifted_sin_cos_lanes(sin_a, cos_a, d):
    """:func:`shifted_sin_cos` of lanes (:mod:`quadawc._lanes`): each lane as the scalar function computes it.

    Both series are evaluated in every lane and the one the scalar function would take is
    selected; a lane with |d| >= 1/16 (or NaN) takes ``math.sin`` and ``math.cos`` on its own.
    """
    d2 = d * d
    sin_short = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0)))
    cos_short = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0)))
    sin_long = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362880.0)))))
    cos_long = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (
        1.0 / 40320.0 + d2 * (-1.0 / 3628800.0)))))
    small = abs(d) < 0.00390625
    sin_d = where(small, sin_short, sin_long)
    cos_d = where(small, cos_short, cos_long)
    series = abs(d) < 0.0625
    if not all_lanes(series):
        for i in range(WIDTH):
            if not lane(series, i):
                sin_d = with_lane(sin_d, i, math.sin(lane(d, i)))
                cos_d = with_lane(cos_d, i, math.cos(lane(d, i)))
    return sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d


shifted_sin_cos = by_lanes(_shifted_sin_cos, _shifted_sin_cos_lanes)


@inline_jit
def rk4_tuple(state, wrench, force, vehicle, step):
    """One step of the classical fourth-order Runge-Kutta method (RK4_A, RK4_B) for eq. (5)-(10).

    Parameters
    ----------
    state : ndarray, shape (12,)
        State at the start of the step.
    wrench, force : ndarray, shapes (4,) and (3,)
        Delivered [T, tau] (N, N m) and external force in I (N), held over the step.
    vehicle : VehicleParams
    step : float
        Step size h (s).

    Returns
    -------
    tuple of 12 floats
        The state at the end of the step.

    Notes
    -----
    The stages are tuples of scalars (:func:`quadawc.model.dynamics.state_derivative`), which
    the compiler keeps in registers. The attitude's sines and cosines are taken once, at
    the start of the step; each stage's follow from them by :func:`shifted_sin_cos` (24
    calls of ``sin``/``cos`` become 6). No loop: the compiler prunes the reference counting of
    its array arguments, which a loop would keep at every step.
    """
    sf, cf = sin_cos(state[6])
    st, ct = sin_cos(state[7])
    sp, cp = sin_cos(state[8])
    return rk4_tuple_trig(state, sf, cf, st, ct, sp, cp, wrench, force, vehicle, step)


@inline_jit
def rk4_tuple_trig(state, sf0, cf0, st0, ct0, sp0, cp0, wrench, force, vehicle, step):
    """:func:`rk4_tuple` given the sines and cosines of the state's phi, theta, psi (the closed loop has them)."""
    x = (state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7], state[8], state[9],
         state[10], state[11])
    t0, t1, t2, t3 = wrench[0], wrench[1], wrench[2], wrench[3]
    f0, f1, f2 = force[0], force[1], force[2]
    k1 = state_derivative(x, sf0, cf0, st0, ct0, sp0, cp0, t0, t1, t2, t3, f0, f1, f2, vehicle)
    c = step * RK4_A[1, 0]
    sf, cf = shifted_sin_cos(sf0, cf0, c * k1[6])
    st, ct = shifted_sin_cos(st0, ct0, c * k1[7])
    sp, cp = shifted_sin_cos(sp0, cp0, c * k1[8])
    k2 = state_derivative(_shift(x, c, k1), sf, cf, st, ct, sp, cp, t0, t1, t2, t3, f0, f1, f2, vehicle)
    c = step * RK4_A[2, 1]
    sf, cf = shifted_sin_cos(sf0, cf0, c * k2[6])
    st, ct = shifted_sin_cos(st0, ct0, c * k2[7])
    sp, cp = shifted_sin_cos(sp0, cp0, c * k2[8])
    k3 = state_derivative(_shift(x, c, k2), sf, cf, st, ct, sp, cp, t0, t1, t2, t3, f0, f1, f2, vehicle)
    c = step * RK4_A[3, 2]
    sf, cf = shifted_sin_cos(sf0, cf0, c * k3[6])
    st, ct = shifted_sin_cos(st0, ct0, c * k3[7])
    sp, cp = shifted_sin_cos(sp0, cp0, c * k3[8])
    k4 = state_derivative(_shift(x, c, k3), sf, cf, st, ct, sp, cp, t0, t1, t2, t3, f0, f1, f2, vehicle)
    b0, b1, b2, b3 = step * RK4_B[0], step * RK4_B[1], step * RK4_B[2], step * RK4_B[3]
    return (x[0] + b0 * k1[0] + b1 * k2[0] + b2 * k3[0] + b3 * k4[0],
            x[1] + b0 * k1[1] + b1 * k2[1] + b2 * k3[1] + b3 * k4[1],
            x[2] + b0 * k1[2] + b1 * k2[2] + b2 * k3[2] + b3 * k4[2],
            x[3] + b0 * k1[3] + b1 * k2[3] + b2 * k3[3] + b3 * k4[3],
            x[4] + b0 * k1[4] + b1 * k2[4] + b2 * k3[4] + b3 * k4[4],
            x[5] + b0 * k1[5] + b1 * k2[5] + b2 * k3[5] + b3 * k4[5],
            x[6] + b0 * k1[6] + b1 * k2[6] + b2 * k3[6] + b3 * k4[6],
            x[7] + b0 * k1[7] + b1 * k2[7] + b2 * k3[7] + b3 * k4[7],
            x[8] + b0 * k1[8] + b1 * k2[8] + b2 * k3[8] + b3 * k4[8],
            x[9] + b0 * k1[9] + b1 * k2[9] + b2 * k3[9] + b3 * k4[9],
            x[10] + b0 * k1[10] + b1 * k2[10] + b2 * k3[10] + b3 * k4[10],
            x[11] + b0 * k1[11] + b1 * k2[11] + b2 * k3[11] + b3 * k4[11])


@inline_jit
def rk4_step(state, wrench, force, vehicle, step, out):
    """:func:`rk4_tuple` written into ``out`` (shape (12,), may alias ``state``)."""
    x = rk4_tuple(state, wrench, force, vehicle, step)
    for i in range(STATE_SIZE):
        out[i] = x[i]
    return out


@inline_jit
def _shift(x, c, k):
    """The stage state x + c k of two 12-tuples (RK4's tableau has one non-zero entry per row)."""
    return (x[0] + c * k[0], x[1] + c * k[1], x[2] + c * k[2], x[3] + c * k[3], x[4] + c * k[4], x[5] + c * k[5],
            x[6] + c * k[6], x[7] + c * k[7], x[8] + c * k[8], x[9] + c * k[9], x[10] + c * k[10],
            x[11] + c * k[11])
