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

Readings of the AWC (a scenario's ``awc_deadzone`` and ``awc_loop``; :func:`static_awc`)
--------------------------------------------------------------------------------------
The plant is always the per-propeller saturation of Remark 4.2. What the *compensator*
takes as the saturation, and how it treats its own loop, are choices the paper leaves open:

* deadzone model. ``"propeller"``: Dz(v) = v - M clip(M^-1 v), the coupled deadzone of
  (63)-(64) (Remark 4.2). ``"box"``: Dz_box(v) = v - sat_box(v), each channel clipped to
  fixed limits, as eqs. (1)-(2), (59)-(62) and Figures 3-4 draw them. The box is each
  channel's range over the propellers' box of squared speeds ([0, w_max^2]: T in
  [0, 4 k w_max^2], |tau_1|, |tau_2| <= 2 k l w_max^2, |tau_3| <= 2 b w_max^2;
  :func:`box_limits`), or limits a scenario gives.
* loop. ``"exact"``: u_A = -K Dz(u_nom + u_A) solved exactly (Remark 4.1); on the box
  it is per channel and has the closed form u_A = -K (I + K)^-1 Dz_box(u_nom).
  ``"delayed"``: u_A(k) = -K Dz(u_nom(k) + u_A(k-1)), a one-step memory breaking the loop
  as a discrete implementation does. ``"open"``: u_A = -K Dz(u_nom), no loop.

Whatever the reading, :func:`static_awc` returns the residual |u_A + K Dz(u_nom + u_A)|
of the compensator's own deadzone: zero (to rounding) for ``"exact"``, and how far from
the loop's solution the other treatments are.
"""

from __future__ import annotations

import math

import numpy as np

from quadawc._jit import by_vehicle, inline_jit, jit
from quadawc.model.rotors import MAX_ROTORS
from quadawc.model.saturation import MIXER_SIGNS, inverse_mixer, mixer, saturate, speed_range

__all__ = ["loop_matrix", "solve_static_awc", "solve_static_awc_into", "solve_static_awc_loop", "awc_residual", "as_tuple4",
           "rows_as_tuples", "box_limits", "vehicle_box", "box_deadzone", "propeller_deadzone", "static_awc", "DEADZONES",
           "LOOPS", "PROPELLER_DEADZONE", "BOX_DEADZONE", "EXACT_LOOP", "DELAYED_LOOP", "OPEN_LOOP", "general_loop_matrix"]

#: The AWC's deadzone models (a scenario's ``awc_deadzone``), as the kernel's codes.
PROPELLER_DEADZONE, BOX_DEADZONE = 0, 1
DEADZONES = {"box": BOX_DEADZONE, "propeller": PROPELLER_DEADZONE}
#: The treatments of the AWC's algebraic loop (a scenario's ``awc_loop``), as the kernel's codes.
EXACT_LOOP, DELAYED_LOOP, OPEN_LOOP = 0, 1, 2
LOOPS = {"exact": EXACT_LOOP, "delayed": DELAYED_LOOP, "open": OPEN_LOOP}

@jit
def loop_matrix(gains, out):
    """G = M^-1 diag(gains) M = H' diag(gains) H / 4, shape (4, 4); ``gains`` = (K_A, K_a1..3)."""
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for l in range(4):
                acc += MIXER_SIGNS[l, i] * gains[l] * MIXER_SIGNS[l, j]
            out[i, j] = 0.25 * acc
    return out


# The solver's helpers are compiled functions of their own, not inlined at Numba's level:
# they take no arrays, so LLVM can inline them, and a cold start compiles each once rather
# than at each call site (benchmarks/README.md has the compile times).


@jit
def _region_of(q, lower, upper):
    """Region of a squared speed: -1 below ``lower``, 0 inside, +1 above ``upper``."""
    if q < lower:
        return -1
    if q > upper:
        return 1
    return 0


@jit
def _agrees(q, region, lower, upper, tolerance):
    """Whether ``q`` lies in ``region`` (within ``tolerance``)."""
    if region == -1:
        return not q > lower + tolerance
    if region == 1:
        return not q < upper - tolerance
    return not (q < lower - tolerance or q > upper + tolerance)


@jit
def _regions_of(q, lower, upper):
    """:func:`_region_of` of each of the four squared speeds ``q``, a 4-tuple."""
    return (_region_of(q[0], lower[0], upper[0]), _region_of(q[1], lower[1], upper[1]),
            _region_of(q[2], lower[2], upper[2]), _region_of(q[3], lower[3], upper[3]))


@jit
def _solve_region(region, g, q_nom, lower, upper):
    """Solve (I + G D) q = q_nom + G r in ``region`` (a 4-tuple of -1, 0, +1); returns (solved, q).

    With S the saturated propellers (D_jj = 1) and F the others, the rows of S read
    (I + G_SS) q_S = rhs_S, and those of F give q_F = rhs_F - G_FS q_S. quadawc solves
    the first as the 4x4 system (I + D G D) y = D rhs, whose rows of F are y_i = 0: for
    positive gains G is symmetric positive semi-definite, so I + D G D is symmetric
    positive definite and Gaussian elimination needs no pivoting. Straight-line code on
    floats (no arrays: no reference counting). ``solved`` is False for a zero pivot.
    """
    d0, d1, d2, d3 = (1.0 if region[0] != 0 else 0.0, 1.0 if region[1] != 0 else 0.0,
                      1.0 if region[2] != 0 else 0.0, 1.0 if region[3] != 0 else 0.0)
    r0 = upper[0] if region[0] == 1 else (lower[0] if region[0] == -1 else 0.0)
    r1 = upper[1] if region[1] == 1 else (lower[1] if region[1] == -1 else 0.0)
    r2 = upper[2] if region[2] == 1 else (lower[2] if region[2] == -1 else 0.0)
    r3 = upper[3] if region[3] == 1 else (lower[3] if region[3] == -1 else 0.0)
    (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23), (g30, g31, g32, g33) = g
    c0 = q_nom[0] + g00 * r0 + g01 * r1 + g02 * r2 + g03 * r3  # rhs = q_nom + G r
    c1 = q_nom[1] + g10 * r0 + g11 * r1 + g12 * r2 + g13 * r3
    c2 = q_nom[2] + g20 * r0 + g21 * r1 + g22 * r2 + g23 * r3
    c3 = q_nom[3] + g30 * r0 + g31 * r1 + g32 * r2 + g33 * r3
    # A = I + D G D, b = D rhs.
    a00, a01, a02, a03 = 1.0 + d0 * g00 * d0, d0 * g01 * d1, d0 * g02 * d2, d0 * g03 * d3
    a10, a11, a12, a13 = d1 * g10 * d0, 1.0 + d1 * g11 * d1, d1 * g12 * d2, d1 * g13 * d3
    a20, a21, a22, a23 = d2 * g20 * d0, d2 * g21 * d1, 1.0 + d2 * g22 * d2, d2 * g23 * d3
    a30, a31, a32, a33 = d3 * g30 * d0, d3 * g31 * d1, d3 * g32 * d2, 1.0 + d3 * g33 * d3
    b0, b1, b2, b3 = d0 * c0, d1 * c1, d2 * c2, d3 * c3
    if a00 == 0.0:
        return False, (0.0, 0.0, 0.0, 0.0)
    l1, l2, l3 = a10 / a00, a20 / a00, a30 / a00
    a11, a12, a13, b1 = a11 - l1 * a01, a12 - l1 * a02, a13 - l1 * a03, b1 - l1 * b0
    a21, a22, a23, b2 = a21 - l2 * a01, a22 - l2 * a02, a23 - l2 * a03, b2 - l2 * b0
    a31, a32, a33, b3 = a31 - l3 * a01, a32 - l3 * a02, a33 - l3 * a03, b3 - l3 * b0
    if a11 == 0.0:
        return False, (0.0, 0.0, 0.0, 0.0)
    l2, l3 = a21 / a11, a31 / a11
    a22, a23, b2 = a22 - l2 * a12, a23 - l2 * a13, b2 - l2 * b1
    a32, a33, b3 = a32 - l3 * a12, a33 - l3 * a13, b3 - l3 * b1
    if a22 == 0.0:
        return False, (0.0, 0.0, 0.0, 0.0)
    l3 = a32 / a22
    a33, b3 = a33 - l3 * a23, b3 - l3 * b2
    if a33 == 0.0:
        return False, (0.0, 0.0, 0.0, 0.0)
    y3 = b3 / a33
    y2 = (b2 - a23 * y3) / a22
    y1 = (b1 - a12 * y2 - a13 * y3) / a11
    y0 = (b0 - a01 * y1 - a02 * y2 - a03 * y3) / a00
    # q_S = y_S; q_F = rhs_F - G_FS y_S (y is zero on F).
    q0 = y0 if d0 != 0.0 else c0 - (g01 * y1 + g02 * y2 + g03 * y3)
    q1 = y1 if d1 != 0.0 else c1 - (g10 * y0 + g12 * y2 + g13 * y3)
    q2 = y2 if d2 != 0.0 else c2 - (g20 * y0 + g21 * y1 + g23 * y3)
    q3 = y3 if d3 != 0.0 else c3 - (g30 * y0 + g31 * y1 + g32 * y2)
    return True, (q0, q1, q2, q3)


@jit
def _awc_residual_quad(nominal, awc, gains, vehicle, lower, upper):
    """max_i |u_A + K Dz(u_nom + u_A)|_i, the algebraic loop's residual (N, N m).

    Takes arrays or 4-tuples.
    """
    t0, t1, t2, t3 = nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3]
    q0, q1, q2, q3 = inverse_mixer(t0, t1, t2, t3, vehicle)
    d0, d1, d2, d3 = mixer(saturate(q0, lower[0], upper[0]), saturate(q1, lower[1], upper[1]),
                           saturate(q2, lower[2], upper[2]), saturate(q3, lower[3], upper[3]), vehicle)
    return max(abs(awc[0] + gains[0] * (t0 - d0)), abs(awc[1] + gains[1] * (t1 - d1)),
               abs(awc[2] + gains[2] * (t2 - d2)), abs(awc[3] + gains[3] * (t3 - d3)), 0.0)


@jit
def _solve_static_awc_loop_quad(nominal, gains, g, vehicle, lower, upper, guess):
    """Solve u_A = -K Dz(u_nom + u_A) exactly (Remark 4.1), on tuples.

    The deadzone is that of the squared propeller speeds clipped to ``[lower, upper]``
    (``[0, w_max^2]`` for the paper; narrower when a rate limit restricts what the
    propellers reach within the step). Every argument is a float, a tuple or the vehicle's
    named tuple: the compiled closed loop calls this at each saturated step without the
    atomic reference counting that array arguments cost.

    Parameters
    ----------
    nominal : 4-tuple of float
        u_nom = [T_beta + T_c, tau_beta + tau_c] (N, N m).
    gains : 4-tuple of float
        [K_A, K_a1, K_a2, K_a3].
    g : 4-tuple of 4-tuples of float
        :func:`loop_matrix` of ``gains``, row by row.
    vehicle : VehicleParams
    lower, upper : 4-tuples of float
        Bounds of the squared propeller speeds ((rad/s)^2).
    guess : 4-tuple of int
        The region (-1, 0, +1 per propeller) to try first, e.g. the last step's; all zeros:
        no guess. It changes how fast the iteration ends, and the answer only within the
        tolerance with which a region is accepted (1e-9 w_max^2 in the squared speeds).

    Returns
    -------
    residual : float
        max |u_A + K Dz(u_nom + u_A)| of the solution (N, N m); not small only if the
        loop has no solution (it always has one for positive gains, see
        :func:`quadawc.design.lmis.loop_well_posed`).
    awc : 4-tuple of float
        u_A = [T_A, tau_A].
    region : 4-tuple of int
        The solution's region (all zeros when nothing saturates): the next step's guess.
    """
    q_nom = inverse_mixer(nominal[0], nominal[1], nominal[2], nominal[3], vehicle)
    # A feasible nominal command needs no AWC: u_A = 0 solves the loop, and the solution is unique.
    feasible = True
    for i in range(4):
        if q_nom[i] < lower[i] or q_nom[i] > upper[i]:
            feasible = False
    if feasible:
        return 0.0, (0.0, 0.0, 0.0, 0.0), (0, 0, 0, 0)
    region = guess
    if guess[0] == 0 and guess[1] == 0 and guess[2] == 0 and guess[3] == 0:
        region = _regions_of(q_nom, lower, upper)
    tolerance = 1e-9 * vehicle.max_squared_speed
    # Attempts 0-7: the active-set iteration from the guess; then, if it did not settle or
    # met a singular system, attempts 8-88: each of the 81 regions in turn.
    q = q_nom
    attempt = 0
    while attempt < 8 + 81:
        if attempt >= 8:
            c = attempt - 8
            region = (c % 3 - 1, c // 3 % 3 - 1, c // 9 % 3 - 1, c // 27 % 3 - 1)
        solved, q = _solve_region(region, g, q_nom, lower, upper)
        if solved and (_agrees(q[0], region[0], lower[0], upper[0], tolerance)
                       and _agrees(q[1], region[1], lower[1], upper[1], tolerance)
                       and _agrees(q[2], region[2], lower[2], upper[2], tolerance)
                       and _agrees(q[3], region[3], lower[3], upper[3], tolerance)):
            break
        if attempt < 8:
            if not solved:
                attempt = 8
                continue
            region = _regions_of(q, lower, upper)  # the regions the solution fell in, as the next guess
        attempt += 1
    # u_A = -K Dz(u_nom + u_A) = -K M (q - clip(q)): exactly zero where nothing saturates.
    d0, d1, d2, d3 = mixer(q[0] - saturate(q[0], lower[0], upper[0]), q[1] - saturate(q[1], lower[1], upper[1]),
                           q[2] - saturate(q[2], lower[2], upper[2]), q[3] - saturate(q[3], lower[3], upper[3]),
                           vehicle)
    awc = (-gains[0] * d0, -gains[1] * d1, -gains[2] * d2, -gains[3] * d3)
    return awc_residual(nominal, awc, gains, vehicle, lower, upper), awc, region


@inline_jit
def as_tuple4(a):
    """The first four entries of ``a`` (an array), as the tuple the solver takes."""
    return a[0], a[1], a[2], a[3]


@inline_jit
def rows_as_tuples(m):
    """A (4, 4) array as a tuple of its rows, each a 4-tuple."""
    return as_tuple4(m[0]), as_tuple4(m[1]), as_tuple4(m[2]), as_tuple4(m[3])


@jit
def solve_static_awc_into(nominal, gains, g, vehicle, lower, upper, status, out):
    """:func:`solve_static_awc_loop` on arrays; returns the residual.

    ``nominal``, ``gains``, ``lower``, ``upper`` and ``out`` (receives u_A) have shape (4,),
    ``g`` shape (4, 4); ``status`` (int64, shape (4,) or longer) carries the region to the
    next call as its guess (zeros: no guess).
    """
    residual, awc, region = solve_static_awc_loop(
        as_tuple4(nominal), as_tuple4(gains), rows_as_tuples(g), vehicle, as_tuple4(lower), as_tuple4(upper), as_tuple4(status))
    for i in range(4):
        out[i] = awc[i]
        status[i] = region[i]
    return residual


@jit
def solve_static_awc(nominal, gains, vehicle, out):
    """:func:`solve_static_awc_into` with the paper's bounds [0, w_max^2]; returns the residual."""
    g = np.empty((4, 4))
    loop_matrix(gains, g)
    lower = np.zeros(4)
    upper = np.full(4, vehicle.max_squared_speed)
    return solve_static_awc_into(nominal, gains, g, vehicle, lower, upper, np.zeros(4, dtype=np.int64), out)


@jit
def _box_limits_quad(lower, upper, vehicle):
    """The box of the channel limits: each channel's range over the squared speeds' box.

    With q_i in [lower_i, upper_i] ((rad/s)^2) and the mixer (64), T = k sum q_i,
    tau_1 = k l (q_1 - q_2 - q_3 + q_4), tau_2 = k l (q_1 + q_2 - q_3 - q_4),
    tau_3 = b (q_1 - q_2 + q_3 - q_4) range independently over
    ``(box_lower, box_upper)``, two 4-tuples (N, N m). For [0, w_max^2] this is
    T in [0, 4 k w_max^2], |tau_1|, |tau_2| <= 2 k l w_max^2, |tau_3| <= 2 b w_max^2, the
    fixed limits of eqs. (1)-(2) and (59)-(62). Takes arrays or 4-tuples.
    """
    k = vehicle.thrust_coefficient
    kl = k * vehicle.arm_length
    b = vehicle.drag_coefficient
    l0, l1, l2, l3 = lower[0], lower[1], lower[2], lower[3]
    u0, u1, u2, u3 = upper[0], upper[1], upper[2], upper[3]
    box_lower = (k * (l0 + l1 + l2 + l3), kl * (l0 - u1 - u2 + l3), kl * (l0 + l1 - u2 - u3), b * (l0 - u1 + l2 - u3))
    box_upper = (k * (u0 + u1 + u2 + u3), kl * (u0 - l1 - l2 + u3), kl * (u0 + u1 - l2 - l3), b * (u0 - l1 + u2 - l3))
    return box_lower, box_upper


def vehicle_box(vehicle) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`box_limits` of the propellers' whole range [0, w_max^2] for a :class:`quadawc.Vehicle` (N, N m).

    Runs the compiled function's plain-Python body: one formula, nothing to compile.
    """
    params = vehicle.params()
    lower, upper = getattr(box_limits, "py_func", box_limits)(*getattr(speed_range, "py_func", speed_range)(params), params)
    return tuple(float(v) for v in lower), tuple(float(v) for v in upper)


@jit
def box_deadzone(v, box_lower, box_upper):
    """Dz_box(v) = v - sat_box(v), eq. (2) per channel on the box limits; 4-tuples (N, N m)."""
    return (v[0] - saturate(v[0], box_lower[0], box_upper[0]), v[1] - saturate(v[1], box_lower[1], box_upper[1]),
            v[2] - saturate(v[2], box_lower[2], box_upper[2]), v[3] - saturate(v[3], box_lower[3], box_upper[3]))


@jit
def _propeller_deadzone_quad(v, vehicle, lower, upper):
    """Dz(v) = v - M clip(M^-1 v), the coupled deadzone of Remark 4.2 (4-tuples; N, N m).

    Computed as M (q - clip(q)), exactly zero where no squared speed is clipped.
    """
    q0, q1, q2, q3 = inverse_mixer(v[0], v[1], v[2], v[3], vehicle)
    return mixer(q0 - saturate(q0, lower[0], upper[0]), q1 - saturate(q1, lower[1], upper[1]),
                 q2 - saturate(q2, lower[2], upper[2]), q3 - saturate(q3, lower[3], upper[3]), vehicle)


@jit
def static_awc(nominal, gains, g, vehicle, lower, upper, box_lower, box_upper, derive_box, deadzone_model, loop,
               previous, guess):
    """The static AWC term u_A under a reading: deadzone model and loop treatment (see the module).

    Parameters
    ----------
    nominal : 4-tuple of float
        u_nom (N, N m).
    gains : 4-tuple of float
        [K_A, K_a1, K_a2, K_a3].
    g : 4-tuple of 4-tuples of float
        :func:`loop_matrix` of ``gains`` (used by the exact propeller loop).
    vehicle : VehicleParams
    lower, upper : 4-tuples of float
        Bounds of the squared propeller speeds of the propeller deadzone ((rad/s)^2).
    box_lower, box_upper : 4-tuples of float
        Channel limits of the box deadzone (N, N m), e.g. :func:`box_limits`.
    derive_box : bool
        Use the box of ``[lower, upper]`` (:func:`box_limits`) instead of ``box_lower``,
        ``box_upper``: the rate-aware AWC's box, narrowed to what the step can reach.
    deadzone_model : int
        :data:`PROPELLER_DEADZONE` or :data:`BOX_DEADZONE`.
    loop : int
        :data:`EXACT_LOOP`, :data:`DELAYED_LOOP` or :data:`OPEN_LOOP`.
    previous : 4-tuple of float
        u_A of the previous control step (the delayed loop's memory; zeros at the start).
    guess : 4-tuple of int
        The exact propeller loop's region of the previous step (:func:`solve_static_awc_loop`).

    Returns
    -------
    residual : float
        max |u_A + K Dz(u_nom + u_A)| with the model's Dz (N, N m).
    awc : 4-tuple of float
        u_A = [T_A, tau_A].
    region : 4-tuple of int
        The exact propeller loop's region (``guess`` otherwise), the next step's guess.
    """
    if deadzone_model == PROPELLER_DEADZONE and loop == EXACT_LOOP:
        return solve_static_awc_loop(nominal, gains, g, vehicle, lower, upper, guess)
    v = nominal  # what the deadzone sees: u_nom (open loop), or u_nom + u_A of the last step (delayed)
    if loop == DELAYED_LOOP:
        v = (nominal[0] + previous[0], nominal[1] + previous[1], nominal[2] + previous[2], nominal[3] + previous[3])
    if deadzone_model == PROPELLER_DEADZONE:
        d = propeller_deadzone(v, vehicle, lower, upper)
        awc = (-gains[0] * d[0], -gains[1] * d[1], -gains[2] * d[2], -gains[3] * d[3])
        return awc_residual(nominal, awc, gains, vehicle, lower, upper), awc, guess
    if derive_box:
        box_lower, box_upper = box_limits(lower, upper, vehicle)
    # The box: each channel alone. Exact: v + K_i dz_i(v) = u_nom,i has the unique solution
    # with dz_i(v) = dz_i(u_nom,i) / (1 + K_i), so u_A = -K (I + K)^-1 Dz_box(u_nom).
    k = gains
    if loop == EXACT_LOOP:
        k = (gains[0] / (1.0 + gains[0]), gains[1] / (1.0 + gains[1]), gains[2] / (1.0 + gains[2]),
             gains[3] / (1.0 + gains[3]))
    d = box_deadzone(v, box_lower, box_upper)
    awc = (-k[0] * d[0], -k[1] * d[1], -k[2] * d[2], -k[3] * d[3])
    r = box_deadzone((nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3]),
                     box_lower, box_upper)
    residual = max(abs(awc[0] + gains[0] * r[0]), abs(awc[1] + gains[1] * r[1]), abs(awc[2] + gains[2] * r[2]),
                   abs(awc[3] + gains[3] * r[3]), 0.0)
    return residual, awc, guess


# ------------------------------------------------------------------ any rotor layout
# The same functions for a vehicle of any rotor layout (RotorParams: N rotors in
# MAX_ROTORS slots, u = B q, q = A u with A = pinv(B)). The loop is solved in the wrench's
# four coordinates: in a region with the saturated rotors' 0/1 diagonal D and their limits
# r, clip(A v) = (I - D) A v + D r, and since B A = I, Dz(v) = v - B clip(A v) = B D (A v - r);
# the loop v + K Dz(v) = u_nom, v = u_nom + u_A, is then (I + K B D A) v = u_nom + K B D r,
# a 4 x 4 system whatever N. For the quad-X this is the loop above, in other coordinates.


@inline_jit
def _excess(q, lower, upper, i):
    """q_i - clip(q_i): what rotor ``i``'s squared speed asks beyond its bounds."""
    return q[i] - saturate(q[i], lower[i], upper[i])


@jit
def _excess_wrench(q, lower, upper, vehicle):
    """B (q - clip(q)), the wrench the rotors cannot deliver of the squared speeds ``q`` (MAX_ROTORS slots)."""
    b = vehicle.effectiveness
    t, r, p, y = 0.0, 0.0, 0.0, 0.0
    for i in range(MAX_ROTORS):
        e = _excess(q, lower, upper, i)
        t += b[i] * e
        r += b[MAX_ROTORS + i] * e
        p += b[2 * MAX_ROTORS + i] * e
        y += b[3 * MAX_ROTORS + i] * e
    return t, r, p, y


@jit
def _awc_residual_rotors(nominal, awc, gains, vehicle, lower, upper):
    t0, t1, t2, t3 = nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3]
    d0, d1, d2, d3 = _excess_wrench(inverse_mixer(t0, t1, t2, t3, vehicle), lower, upper, vehicle)
    return max(abs(awc[0] + gains[0] * d0), abs(awc[1] + gains[1] * d1), abs(awc[2] + gains[2] * d2),
               abs(awc[3] + gains[3] * d3), 0.0)


@jit
def _propeller_deadzone_rotors(v, vehicle, lower, upper):
    return _excess_wrench(inverse_mixer(v[0], v[1], v[2], v[3], vehicle), lower, upper, vehicle)


@jit
def _box_limits_rotors(lower, upper, vehicle):
    b = vehicle.effectiveness
    lo = [0.0, 0.0, 0.0, 0.0]
    hi = [0.0, 0.0, 0.0, 0.0]
    for c in range(4):
        for i in range(MAX_ROTORS):
            e = b[c * MAX_ROTORS + i]
            lo[c] += min(e * lower[i], e * upper[i])
            hi[c] += max(e * lower[i], e * upper[i])
    return (lo[0], lo[1], lo[2], lo[3]), (hi[0], hi[1], hi[2], hi[3])


@jit
def _region_masks(q, lower, upper):
    """The rotors below their lower and above their upper bound, as two bit masks (bit i: rotor i)."""
    below, above = 0, 0
    for i in range(MAX_ROTORS):
        region = _region_of(q[i], lower[i], upper[i])
        if region == -1:
            below |= 1 << i
        elif region == 1:
            above |= 1 << i
    return below, above


@jit
def _solve_masks(below, above, nominal, gains, vehicle, lower, upper, system):
    """Solve (I + K B D A) v = u_nom + K B D r in the region of the masks; returns (solved, v).

    Gaussian elimination with partial pivoting on ``system`` (4 x 5 scratch); ``solved`` is
    False for a singular system.
    """
    a, b = vehicle.allocation, vehicle.effectiveness
    for c in range(4):
        for j in range(4):
            system[c, j] = 1.0 if c == j else 0.0
        system[c, 4] = nominal[c]
    for i in range(MAX_ROTORS):
        bit = 1 << i
        if not (below & bit or above & bit):
            continue
        r = lower[i] if below & bit else upper[i]
        for c in range(4):
            kb = gains[c] * b[c * MAX_ROTORS + i]  # (K B D)_ci
            for j in range(4):
                system[c, j] += kb * a[4 * i + j]
            system[c, 4] += kb * r
    for col in range(4):
        pivot = col
        for row in range(col + 1, 4):
            if abs(system[row, col]) > abs(system[pivot, col]):
                pivot = row
        if system[pivot, col] == 0.0 or not abs(system[pivot, col]) < math.inf:
            return False, (0.0, 0.0, 0.0, 0.0)
        if pivot != col:
            for j in range(5):
                system[col, j], system[pivot, j] = system[pivot, j], system[col, j]
        for row in range(col + 1, 4):
            factor = system[row, col] / system[col, col]
            for j in range(col, 5):
                system[row, j] -= factor * system[col, j]
    v = [0.0, 0.0, 0.0, 0.0]
    for row in range(3, -1, -1):
        acc = system[row, 4]
        for j in range(row + 1, 4):
            acc -= system[row, j] * v[j]
        v[row] = acc / system[row, row]
    return True, (v[0], v[1], v[2], v[3])


@jit
def _masks_agree(q, below, above, lower, upper, tolerance):
    """Whether every rotor's ``q`` lies in the region the masks give it (within ``tolerance``)."""
    for i in range(MAX_ROTORS):
        bit = 1 << i
        region = -1 if below & bit else (1 if above & bit else 0)
        if not _agrees(q[i], region, lower[i], upper[i], tolerance):
            return False
    return True


@jit
def _solve_static_awc_loop_rotors(nominal, gains, g, vehicle, lower, upper, guess):
    """:func:`solve_static_awc_loop` for any rotor layout; ``g`` is not used, the region is two bit masks.

    ``guess`` and the region returned are (rotors below their bounds, rotors above, 0, 0),
    bit i for rotor i. The active-set iteration runs as for the quad-X; if it does not
    settle, every one of the 3^N regions is tried in turn.
    """
    q_nom = inverse_mixer(nominal[0], nominal[1], nominal[2], nominal[3], vehicle)
    feasible = True
    for i in range(MAX_ROTORS):
        if q_nom[i] < lower[i] or q_nom[i] > upper[i]:
            feasible = False
    if feasible:
        return 0.0, (0.0, 0.0, 0.0, 0.0), (0, 0, 0, 0)
    below, above = guess[0], guess[1]
    if below == 0 and above == 0:
        below, above = _region_masks(q_nom, lower, upper)
    tolerance = 1e-9 * vehicle.max_squared_speed
    system = np.empty((4, 5))
    regions = 3 ** vehicle.rotors
    v = nominal
    q = q_nom
    attempt = 0
    while attempt < 8 + regions:
        if attempt >= 8:
            c = attempt - 8
            below, above = 0, 0
            for i in range(vehicle.rotors):
                digit = c % 3
                c //= 3
                if digit == 0:
                    below |= 1 << i
                elif digit == 2:
                    above |= 1 << i
        solved, v = _solve_masks(below, above, nominal, gains, vehicle, lower, upper, system)
        if solved:
            q = inverse_mixer(v[0], v[1], v[2], v[3], vehicle)
            if _masks_agree(q, below, above, lower, upper, tolerance):
                break
        if attempt < 8:
            if not solved:
                attempt = 8
                continue
            below, above = _region_masks(q, lower, upper)
        attempt += 1
    # u_A = -K Dz(u_nom + u_A) = -K B (q - clip(q)): exactly zero where nothing saturates.
    d0, d1, d2, d3 = _excess_wrench(q, lower, upper, vehicle)
    awc = (-gains[0] * d0, -gains[1] * d1, -gains[2] * d2, -gains[3] * d3)
    return awc_residual(nominal, awc, gains, vehicle, lower, upper), awc, (below, above, 0, 0)


awc_residual = by_vehicle(_awc_residual_quad, _awc_residual_rotors)
solve_static_awc_loop = by_vehicle(_solve_static_awc_loop_quad, _solve_static_awc_loop_rotors)
box_limits = by_vehicle(_box_limits_quad, _box_limits_rotors)
propeller_deadzone = by_vehicle(_propeller_deadzone_quad, _propeller_deadzone_rotors)


def general_loop_matrix(mixer: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """G = M^-1 K M in NumPy, for a (4, 4) wrench gain K that may couple the channels.

    For a diagonal K = diag(K_A, K_a) this is :func:`loop_matrix`, where G = H' K H / 4 does
    not depend on the vehicle; a coupled K (a non-diagonal K_a) needs the vehicle's mixer
    M, eq. (64). The gain design's well-posedness test takes this form.
    """
    return np.linalg.solve(mixer, gain @ mixer)

