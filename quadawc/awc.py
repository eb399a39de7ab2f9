"""Static anti-windup compensator (AWC) of eqs. (11)-(12) with Remark 4.1's algebraic loop.

The AWC terms are u_A = (T_A, tau_A) = -K Dz(u_nom + u_A), with K = diag(K_A, K_a) and
Dz the deadzone of the coupled propeller saturation (Remark 4.2, eqs. (63)-(64)). Since
u_A appears on both sides, this is an algebraic loop, solved exactly at each step.

Solution method. In squared-propeller-speed space q = M^-1 (u_nom + u_A) the loop reads

    q + G (q - clip(q)) = q_nom,    G = M^-1 K M,    q_nom = M^-1 u_nom,

a continuous piecewise-linear equation. In a region where each q_i is below 0, inside
[0, w_max^2] or above w_max^2 it is linear, (I + G D) q = q_nom + G r, with D the 0/1
diagonal of saturated propellers and r their limits. quadawc guesses the region from
q_nom, solves, re-classifies and repeats (an active-set iteration); if that does not
settle within a few iterations it examines all 3^4 = 81 regions. The residual
|u_A + K Dz(u_nom + u_A)| is returned so that the simulator can log it.
With M = diag(k, kl, kl, b) H (H the 4x4 sign matrix, H H' = 4 I), G = H' K H / 4 does
not depend on the vehicle; for positive gains it is symmetric positive definite.
"""

from __future__ import annotations

import numpy as np

from ._jit import inline_jit, jit
from .saturation import inverse_mixer, mixer, saturate

__all__ = ["loop_matrix", "solve_static_awc", "solve_static_awc_into", "awc_residual", "WORK_SIZE"]

# Sign matrix H of the mixer, M = diag(k, kl, kl, b) H, eq. (64).
_SIGNS = np.array(
    [
        [1.0, 1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0, 1.0],
        [1.0, 1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0, -1.0],
    ]
)


@jit
def loop_matrix(gains, out):
    """G = M^-1 diag(gains) M = H' diag(gains) H / 4, shape (4, 4); ``gains`` = (K_A, K_a1..3)."""
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for l in range(4):
                acc += _SIGNS[l, i] * gains[l] * _SIGNS[l, j]
            out[i, j] = 0.25 * acc
    return out


# Offsets into the float workspace of solve_static_awc_into: indices, not views, because a
# view of an array, like an array passed to a compiled function with loops, costs atomic
# reference counting at every call (most of a saturated control step's time, before).
_Q_NOM = 0  # q_nom (4)
_Q = 4  # q, the solution in a region (4)
_RHS = 8  # right-hand side of the region's system (4)
_SYSTEM = 12  # the region's 4x4 matrix, row by row (16)

#: Size of the float workspace :func:`solve_static_awc_into` needs.
WORK_SIZE = 28


@inline_jit
def _region_of(q, lower, upper):
    """Region of a squared speed: -1 below ``lower``, 0 inside, +1 above ``upper``."""
    if q < lower:
        return -1
    if q > upper:
        return 1
    return 0


@inline_jit
def _agrees(q, region, lower, upper, tolerance):
    """Whether ``q`` lies in ``region`` (within ``tolerance``)."""
    if region == -1:
        return not q > lower + tolerance
    if region == 1:
        return not q < upper - tolerance
    return not (q < lower - tolerance or q > upper + tolerance)


@jit
def _solve_region(status, offset, g, lower, upper, work):
    """Solve (I + G D) q = q_nom + G r for the region ``status[offset:offset + 4]``, into work[_Q:_Q + 4].

    Gaussian elimination with partial pivoting, in ``work``. Returns False if the
    system is singular.
    """
    for i in range(4):
        acc = work[_Q_NOM + i]
        for j in range(4):
            region = status[offset + j]
            d = 1.0 if region != 0 else 0.0
            work[_SYSTEM + 4 * i + j] = (1.0 if i == j else 0.0) + g[i, j] * d
            if region == 1:
                acc += g[i, j] * upper[j]
            elif region == -1:
                acc += g[i, j] * lower[j]
        work[_RHS + i] = acc
    a, b = _SYSTEM, _RHS
    for col in range(4):
        pivot = col
        for row in range(col + 1, 4):
            if abs(work[a + 4 * row + col]) > abs(work[a + 4 * pivot + col]):
                pivot = row
        if work[a + 4 * pivot + col] == 0.0:
            return False
        if pivot != col:
            for j in range(4):
                work[a + 4 * col + j], work[a + 4 * pivot + j] = work[a + 4 * pivot + j], work[a + 4 * col + j]
            work[b + col], work[b + pivot] = work[b + pivot], work[b + col]
        for row in range(col + 1, 4):
            factor = work[a + 4 * row + col] / work[a + 4 * col + col]
            for j in range(col, 4):
                work[a + 4 * row + j] -= factor * work[a + 4 * col + j]
            work[b + row] -= factor * work[b + col]
    for row in range(3, -1, -1):
        acc = work[b + row]
        for j in range(row + 1, 4):
            acc -= work[a + 4 * row + j] * work[_Q + j]
        work[_Q + row] = acc / work[a + 4 * row + row]
    return True


@inline_jit
def awc_residual(nominal, awc, gains, vehicle, lower, upper):
    """max_i |u_A + K Dz(u_nom + u_A)|_i, the algebraic loop's residual (N, N m)."""
    t0, t1, t2, t3 = nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3]
    q0, q1, q2, q3 = inverse_mixer(t0, t1, t2, t3, vehicle)
    d0, d1, d2, d3 = mixer(saturate(q0, lower[0], upper[0]), saturate(q1, lower[1], upper[1]),
                           saturate(q2, lower[2], upper[2]), saturate(q3, lower[3], upper[3]), vehicle)
    return max(abs(awc[0] + gains[0] * (t0 - d0)), abs(awc[1] + gains[1] * (t1 - d1)),
               abs(awc[2] + gains[2] * (t2 - d2)), abs(awc[3] + gains[3] * (t3 - d3)), 0.0)


@jit
def solve_static_awc_into(nominal, gains, g, vehicle, lower, upper, work, status, out):
    """Solve u_A = -K Dz(u_nom + u_A) exactly (Remark 4.1), without allocating.

    The deadzone is that of the squared propeller speeds clipped to ``[lower, upper]``
    (``[0, w_max^2]`` for the paper; narrower when a rate limit restricts what the
    propellers reach within the step).

    Parameters
    ----------
    nominal : ndarray, shape (4,)
        u_nom = [T_beta + T_c, tau_beta + tau_c] (N, N m).
    gains : ndarray, shape (4,)
        [K_A, K_a1, K_a2, K_a3].
    g : ndarray, shape (4, 4)
        :func:`loop_matrix` of ``gains``.
    vehicle : VehicleParams
    lower, upper : ndarray, shape (4,)
        Bounds of the squared propeller speeds ((rad/s)^2).
    work : ndarray, shape (WORK_SIZE,) or longer
        Float scratch space.
    status : ndarray of int64, shape (8,)
        Integer scratch space; its first four entries carry the solution's region to the
        next call as a first guess (zeros: no guess).
    out : ndarray, shape (4,)
        Receives u_A = [T_A, tau_A].

    Returns
    -------
    residual : float
        max |u_A + K Dz(u_nom + u_A)| of the solution (N, N m); not small only if the
        loop has no solution (it always has one for positive gains, see
        :func:`quadawc.design.loop_well_posed`).
    """
    work[_Q_NOM], work[_Q_NOM + 1], work[_Q_NOM + 2], work[_Q_NOM + 3] = inverse_mixer(
        nominal[0], nominal[1], nominal[2], nominal[3], vehicle)
    # A feasible nominal command needs no AWC: u_A = 0 solves the loop, and the solution is unique.
    feasible = True
    for i in range(4):
        if work[_Q_NOM + i] < lower[i] or work[_Q_NOM + i] > upper[i]:
            feasible = False
    if feasible:
        for i in range(4):
            out[i] = 0.0
            status[i] = 0
        return 0.0
    # First guess: the region of the last call if it was a saturated one (the caller keeps
    # ``status`` between control steps), else that of the nominal command. The guess only
    # changes how fast the iteration ends, not its answer.
    warm = False
    for i in range(4):
        if status[i] != 0:
            warm = True
    if not warm:
        for i in range(4):
            status[i] = _region_of(work[_Q_NOM + i], lower[i], upper[i])
    tolerance = 1e-9 * vehicle.max_squared_speed
    # Attempts 0-7: the active-set iteration from the guess; then, if it did not settle or
    # met a singular system, attempts 8-88: each of the 81 regions in turn.
    attempt = 0
    while attempt < 8 + 81:
        if attempt >= 8:
            c = attempt - 8
            for i in range(4):
                status[i] = c % 3 - 1
                c //= 3
        solved = _solve_region(status, 0, g, lower, upper, work)
        if solved:
            consistent = True
            for i in range(4):
                if not _agrees(work[_Q + i], status[i], lower[i], upper[i], tolerance):
                    consistent = False
            if consistent:
                break
        if attempt < 8:
            if not solved:
                attempt = 8
                continue
            for i in range(4):  # the regions the solution fell in, as the next guess
                status[4 + i] = _region_of(work[_Q + i], lower[i], upper[i])
            for i in range(4):
                status[i] = status[4 + i]
        attempt += 1
    # u_A = -K Dz(u_nom + u_A) = -K M (q - clip(q)): exactly zero where nothing saturates.
    e = (work[_Q] - min(max(work[_Q], lower[0]), upper[0]), work[_Q + 1] - min(max(work[_Q + 1], lower[1]), upper[1]),
         work[_Q + 2] - min(max(work[_Q + 2], lower[2]), upper[2]),
         work[_Q + 3] - min(max(work[_Q + 3], lower[3]), upper[3]))
    d0, d1, d2, d3 = mixer(e[0], e[1], e[2], e[3], vehicle)
    out[0], out[1], out[2], out[3] = -gains[0] * d0, -gains[1] * d1, -gains[2] * d2, -gains[3] * d3
    return awc_residual(nominal, out, gains, vehicle, lower, upper)


@jit
def solve_static_awc(nominal, gains, vehicle, out):
    """:func:`solve_static_awc_into` with its own scratch space; returns the residual."""
    g = np.empty((4, 4))
    loop_matrix(gains, g)
    lower = np.zeros(4)
    upper = np.full(4, vehicle.max_squared_speed)
    return solve_static_awc_into(nominal, gains, g, vehicle, lower, upper, np.empty(WORK_SIZE),
                                 np.zeros(8, dtype=np.int64), out)
