"""Obstacle-avoiding guidance (Kirven and Hoagg 2021), eqs. (52)-(58).

The guidance sees only obstacle points measured by the range sensor. A point's position
relative to the vehicle, resolved in B, is p_j. Two ellipsoids centred at the vehicle,
with semi-axes along b1, b2, b3, eq. (53), define the potential field (54); the
repulsive velocity (55) averages it over the points inside the outer ellipsoid, the
attractive velocity (56) points at the destination, and their sum (52) is the velocity
command X_c in I. Each axis of X_c passes through the fourth-order low-pass filter
(57)-(58), which gives the desired velocity X_d and its derivatives.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from quadawc._jit import inline_jit, jit

__all__ = [
    "GuidanceParams",
    "ellipsoid_radius",
    "potential",
    "repulsive_velocity",
    "attractive_velocity",
    "filter_system",
    "filter_discretisation",
    "filter_step",
]


class GuidanceParams(NamedTuple):
    """Guidance as the compiled kernel takes it (SI units)."""

    inner_a: float  # m, semi-axis of E_i along b1
    inner_b: float  # m, along b2
    inner_c: float  # m, along b3
    outer_a: float  # m, semi-axes of E_o
    outer_b: float
    outer_c: float
    desired_speed: float  # m/s, s_d
    stopping_distance: float  # m, d_s
    max_potential: float  # m/s, U_max
    filter_transition: np.ndarray  # (4, 4), exact discretisation of (58) over one control step
    filter_input: np.ndarray  # (4,)


@inline_jit
def ellipsoid_radius(p1, p2, p3, a, b, c):
    """Radius of the ellipsoid with semi-axes (a, b, c) in the direction of p, as in eq. (54).

    The paper writes r(p) with the ellipsoid's parametric angles alpha and beta; the
    point of the ellipsoid in the direction of p is p / lambda with
    lambda = sqrt(p1^2/a^2 + p2^2/b^2 + p3^2/c^2), so r(p) = |p| / lambda (m).
    """
    norm = math.sqrt(p1 * p1 + p2 * p2 + p3 * p3)
    scale = math.sqrt((p1 / a) ** 2 + (p2 / b) ** 2 + (p3 / c) ** 2)
    return norm / scale


@inline_jit
def potential(p1, p2, p3, guidance):
    """Potential U(p) of an obstacle point p (m, in B), eq. (54), in m/s.

    0 outside the outer ellipsoid E_o, U_max inside the inner one E_i, and in between
    falling linearly with |p| from U_max at r_i(p) to 0 at r_o(p).
    """
    outer = (p1 / guidance.outer_a) ** 2 + (p2 / guidance.outer_b) ** 2 + (p3 / guidance.outer_c) ** 2
    inner = (p1 / guidance.inner_a) ** 2 + (p2 / guidance.inner_b) ** 2 + (p3 / guidance.inner_c) ** 2
    return _potential(outer, inner, guidance.max_potential)


@inline_jit
def _potential(outer, inner, max_potential):
    """Eq. (54) from the squared ellipsoid scales lambda^2 = p1^2/a^2 + p2^2/b^2 + p3^2/c^2.

    p lies inside an ellipsoid iff lambda <= 1, and r(p) = |p| / lambda, so that
    (r_o - |p|) / (r_o - r_i) = (1/lambda_o - 1) / (1/lambda_o - 1/lambda_i): no |p| needed.
    """
    if outer >= 1.0:
        return 0.0
    if inner <= 1.0:
        return max_potential
    inv_o = 1.0 / math.sqrt(outer)
    inv_i = 1.0 / math.sqrt(inner)
    return max_potential * (inv_o - 1.0) / (inv_o - inv_i)


@jit
def repulsive_velocity(points, n_points, position, rotation, guidance, out):
    """Repulsive velocity command in I (m/s), eq. (55).

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Sensed obstacle points in I (m); the first ``n_points`` rows are used.
    n_points : int
    position : ndarray, shape (3,)
        Vehicle position q in I (m).
    rotation : ndarray, shape (3, 3)
        O, from I to B (eq. (3)).
    guidance : GuidanceParams
    out : ndarray, shape (3,)
        Receives -(1/n_p) sum_j U(p_j) O' p_j / |p_j| over the n_p points inside E_o.

    Returns
    -------
    n_inside : int
        n_p, the number of points inside the outer ellipsoid.
    """
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    n_inside = 0
    inv_ao, inv_bo, inv_co = 1.0 / guidance.outer_a, 1.0 / guidance.outer_b, 1.0 / guidance.outer_c
    inv_ai, inv_bi, inv_ci = 1.0 / guidance.inner_a, 1.0 / guidance.inner_b, 1.0 / guidance.inner_c
    r00, r01, r02 = rotation[0, 0], rotation[0, 1], rotation[0, 2]
    r10, r11, r12 = rotation[1, 0], rotation[1, 1], rotation[1, 2]
    r20, r21, r22 = rotation[2, 0], rotation[2, 1], rotation[2, 2]
    q0, q1, q2 = position[0], position[1], position[2]
    # First pass, over all points (a SIMD loop): lambda_o^2, which says whether p_j is inside E_o.
    outer_scale = np.empty(n_points)
    for j in range(n_points):
        d0, d1, d2 = points[j, 0] - q0, points[j, 1] - q1, points[j, 2] - q2
        # Relative position in I, then resolved in B: p_j = O (P_j - q).
        p1 = r00 * d0 + r01 * d1 + r02 * d2
        p2 = r10 * d0 + r11 * d1 + r12 * d2
        p3 = r20 * d0 + r21 * d1 + r22 * d2
        outer_scale[j] = (p1 * inv_ao) ** 2 + (p2 * inv_bo) ** 2 + (p3 * inv_co) ** 2
    # Second pass, over the points inside E_o only, in order.
    for j in range(n_points):
        outer = outer_scale[j]
        if outer >= 1.0 or outer == 0.0:  # outside E_o (or the vehicle's own centre)
            continue
        n_inside += 1
        d0, d1, d2 = points[j, 0] - q0, points[j, 1] - q1, points[j, 2] - q2
        p1 = r00 * d0 + r01 * d1 + r02 * d2
        p2 = r10 * d0 + r11 * d1 + r12 * d2
        p3 = r20 * d0 + r21 * d1 + r22 * d2
        inner = (p1 * inv_ai) ** 2 + (p2 * inv_bi) ** 2 + (p3 * inv_ci) ** 2
        u = _potential(outer, inner, guidance.max_potential)
        norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        # O' p_j = P_j - q: the unit vector towards the point, in I.
        out[0] -= u * d0 / norm
        out[1] -= u * d1 / norm
        out[2] -= u * d2 / norm
    if n_inside > 0:
        out[0] /= n_inside
        out[1] /= n_inside
        out[2] /= n_inside
    return n_inside


@inline_jit
def attractive_velocity(position, destination, guidance, out):
    """Attractive velocity command in I (m/s), eq. (56).

    s_d p_g / |p_g| when |p_g| >= d_s, else s_d p_g / d_s, with p_g the destination
    relative to the vehicle, in I.
    """
    g0 = destination[0] - position[0]
    g1 = destination[1] - position[1]
    g2 = destination[2] - position[2]
    distance = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    scale = guidance.desired_speed / max(distance, guidance.stopping_distance)
    out[0] = scale * g0
    out[1] = scale * g1
    out[2] = scale * g2
    return distance


def filter_system(poles: tuple[float, ...] = (-10.0, -10.0, -10.0, -10.0)) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time filter (57)-(58) in companion form, unity DC gain.

    Returns ``(A, B)`` for the state ``[X_d''', X_d'', X_d', X_d]`` driven by X_c:
    the transfer function alpha_0 / (s^4 + alpha_3 s^3 + alpha_2 s^2 + alpha_1 s + alpha_0).
    """
    poles_arr = np.asarray(poles, dtype=complex)
    if poles_arr.shape != (4,) or np.any(poles_arr.real >= 0):
        raise ValueError(f"filter poles: expected 4 poles with negative real part, got {poles}")
    coefficients = np.real(np.poly(poles_arr))  # [1, alpha_3, alpha_2, alpha_1, alpha_0]
    alpha3, alpha2, alpha1, alpha0 = coefficients[1:]
    a = np.array(
        [
            [-alpha3, -alpha2, -alpha1, -alpha0],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    b = np.array([alpha0, 0.0, 0.0, 0.0])
    return a, b


@functools.lru_cache(maxsize=256)
def filter_discretisation(poles: tuple[float, ...], step: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of (58) over ``step`` seconds.

    Returns ``(transition, input_gain)`` with x_{k+1} = transition x_k + input_gain u_k,
    from the matrix exponential of [[A, B], [0, 0]] h. Cached (batches share it); the
    arrays are read-only.
    """
    a, b = filter_system(tuple(poles))
    block = np.zeros((5, 5))
    block[:4, :4] = a
    block[:4, 4] = b
    exp = scipy.linalg.expm(block * step)
    transition, input_gain = exp[:4, :4].copy(), exp[:4, 4].copy()
    transition.flags.writeable = False
    input_gain.flags.writeable = False
    return transition, input_gain


@inline_jit
def filter_step(filter_state, command, guidance, scratch):
    """Advance the three axes' filters (58) by one control step, in place.

    ``filter_state`` has shape (3, 4): per axis [X_d''', X_d'', X_d', X_d]; ``command``
    is X_c (3,), held over the step.
    """
    transition = guidance.filter_transition
    input_gain = guidance.filter_input
    for axis in range(3):
        for i in range(4):
            acc = input_gain[i] * command[axis]
            for j in range(4):
                acc += transition[i, j] * filter_state[axis, j]
            scratch[i] = acc
        for i in range(4):
            filter_state[axis, i] = scratch[i]
    return filter_state
