"""Fixed-step explicit Runge-Kutta integration of the rigid-body dynamics.

A method is its Butcher tableau, held as constants (as in ``scipy.integrate``). The
classical fourth-order method is the default; the wrench and the external force are
held constant over one step (zero-order hold from the controller and the wind model).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_jit
from .dynamics import STATE_SIZE, wrench_derivative_trig

__all__ = ["RK4_A", "RK4_B", "RK4_C", "RK4_ORDER", "rk4_step", "shifted_sin_cos"]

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
def shifted_sin_cos(sin_a, cos_a, d):
    """(sin(a + d), cos(a + d)) from sin a, cos a and an increment d (rad).

    An integrator stage moves an Euler angle by a small d (h/2 times a rate: 5e-4 rad per
    rad/s at 1 kHz), so its sine and cosine follow from the angle-addition formulas with
    sin d and cos d from their Taylor series; for |d| < 1/16 the first omitted term is
    below 1e-20 (relative), far under the rounding of a double. Larger increments take
    ``math.sin`` and ``math.cos``.
    """
    if abs(d) < 0.0625:
        d2 = d * d
        sin_d = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362880.0)))))
        cos_d = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (
            1.0 / 40320.0 + d2 * (-1.0 / 3628800.0)))))
    else:
        sin_d, cos_d = math.sin(d), math.cos(d)
    return sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d


@inline_jit
def rk4_step(state, wrench, force, vehicle, step, stages, stage_state, stage_derivative, out):
    """One step of the explicit Runge-Kutta method (RK4_A, RK4_B) for eq. (5)-(10).

    Parameters
    ----------
    state : ndarray, shape (12,)
        State at the start of the step.
    wrench, force : ndarray, shapes (4,) and (3,)
        Delivered [T, tau] (N, N m) and external force in I (N), held over the step.
    vehicle : VehicleParams
    step : float
        Step size h (s).
    stages : ndarray, shape (4, 12)
        Scratch space for the stage derivatives.
    stage_state, stage_derivative : ndarray, shape (12,)
        Scratch space for a stage's state and derivative.
    out : ndarray, shape (12,)
        Receives the state at the end of the step (may not alias ``state``).

    Notes
    -----
    The attitude's sines and cosines are taken once, at the start of the step; each
    stage's follow from them by :func:`shifted_sin_cos` (24 calls of ``sin``/``cos``
    become 6, a third of a control step's time before).
    """
    sf0, cf0 = math.sin(state[6]), math.cos(state[6])
    st0, ct0 = math.sin(state[7]), math.cos(state[7])
    sp0, cp0 = math.sin(state[8]), math.cos(state[8])
    n_stages = RK4_B.shape[0]
    for s in range(n_stages):
        for i in range(STATE_SIZE):
            increment = 0.0
            for j in range(s):
                increment += step * RK4_A[s, j] * stages[j, i]
            stage_state[i] = state[i] + increment
        if s == 0:
            sf, cf, st, ct, sp, cp = sf0, cf0, st0, ct0, sp0, cp0
        else:
            sf, cf = shifted_sin_cos(sf0, cf0, _stage_increment(stages, s, 6, step))
            st, ct = shifted_sin_cos(st0, ct0, _stage_increment(stages, s, 7, step))
            sp, cp = shifted_sin_cos(sp0, cp0, _stage_increment(stages, s, 8, step))
        wrench_derivative_trig(stage_state, sf, cf, st, ct, sp, cp, wrench, force, vehicle, stage_derivative)
        for i in range(STATE_SIZE):  # no array views in this hot loop: they cost reference counting
            stages[s, i] = stage_derivative[i]
    for i in range(STATE_SIZE):
        acc = state[i]
        for s in range(n_stages):
            acc += step * RK4_B[s] * stages[s, i]
        out[i] = acc
    return out


@inline_jit
def _stage_increment(stages, s, i, step):
    """Stage ``s``'s increment of state component ``i``: h sum_j a_sj k_j[i]."""
    increment = 0.0
    for j in range(s):
        increment += step * RK4_A[s, j] * stages[j, i]
    return increment
