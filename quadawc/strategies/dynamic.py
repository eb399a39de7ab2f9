"""``dynamic``: model-recovery anti-windup (MRAW; Zaccarian and Teel), derived for this model.

MRAW runs a copy of the plant driven by what saturation took away. For the channels the
AWC acts on, the plant is, from wrench to rates (eq. (5) third row and eq. (6), with the
nominal controller cancelling the rest),

    W' = -(c_phi c_theta / m) T + ...,    omega' = J^-1 tau + ...,

i.e. x' = B u with A = 0 and B = diag(-c_phi c_theta / m, 1/J1, 1/J2, 1/J3), for
x = (W, omega1, omega2, omega3). The AW state x_aw (the actual minus the unconstrained
response) obeys

    x_aw' = A x_aw + B (sat(u_c + v) - u_c),    v = K x_aw,

the plant receives u_c + v, and the nominal controller sees y - x_aw: it keeps computing
the command it would give without saturation. With K = -B^-1 Lambda (Lambda > 0
diagonal, the rates at which the AW state is recovered), x_aw' = -Lambda x_aw - B Dz(u),
discretised exactly over the control step h with Dz held:

    x_aw <- exp(-Lambda h) x_aw - (1 - exp(-Lambda h)) Lambda^-1 B Dz.

The design LMI of MRAW (quadawc.design.lmis.design_dynamic_awc) is, for A = 0, only
non-strictly feasible, like the paper's (20) and (36): see docs/dynamic_awc.md.
"""

from __future__ import annotations

import math

from quadawc._jit import by_vehicle, inline_jit, jit
from quadawc.control.awc import box_deadzone
from quadawc.model.rotors import MAX_ROTORS
from quadawc.model.saturation import inverse_mixer, mixer

__all__ = ["allocate", "update", "input_gains", "lost_wrench"]


@inline_jit
def input_gains(vehicle, tilt):
    """Diagonal of B: (-c_phi c_theta / m, 1/J1, 1/J2, 1/J3), from wrench to (W', omega')."""
    return -tilt / vehicle.mass, 1.0 / vehicle.inertia_x, 1.0 / vehicle.inertia_y, 1.0 / vehicle.inertia_z


@inline_jit
def allocate(nominal, x_aw, rates, vehicle, tilt):
    """Command u_c + v with v = K x_aw = -B^-1 Lambda x_aw; returns v and the squared propeller speeds (4-tuples)."""
    b0, b1, b2, b3 = input_gains(vehicle, tilt)
    v = (-rates[0] * x_aw[0] / b0, -rates[1] * x_aw[1] / b1, -rates[2] * x_aw[2] / b2,
         -rates[3] * x_aw[3] / b3)
    return v, inverse_mixer(nominal[0] + v[0], nominal[1] + v[1], nominal[2] + v[2], nominal[3] + v[3], vehicle)


@inline_jit
def update(x_aw, deadzone, rates, vehicle, tilt, step):
    """x_aw advanced over one control step, the deadzone Dz = commanded - delivered wrench held (4-tuples).

    The caller computes Dz with :func:`lost_wrench`, which is exactly zero when nothing
    saturates.
    """
    b0, b1, b2, b3 = input_gains(vehicle, tilt)
    d0, d1, d2, d3 = math.exp(-rates[0] * step), math.exp(-rates[1] * step), math.exp(-rates[2] * step), \
        math.exp(-rates[3] * step)
    return (d0 * x_aw[0] - (1.0 - d0) / rates[0] * b0 * deadzone[0],
            d1 * x_aw[1] - (1.0 - d1) / rates[1] * b1 * deadzone[1],
            d2 * x_aw[2] - (1.0 - d2) / rates[2] * b2 * deadzone[2],
            d3 * x_aw[3] - (1.0 - d3) / rates[3] * b3 * deadzone[3])


@jit
def _lost_wrench_quad(squared_cmd, squared, commanded, vehicle, box_lower, box_upper, box):
    """The deadzone Dz that drives x_aw (N, N m, a 4-tuple); the squared speeds in are per-rotor tuples, the wrench a 4-tuple.

    Compiled on its own (the kernel reaches it for the dynamic AWC only).

    ``box`` False (the propeller deadzone): what the propellers took, M (q_cmd - q),
    exactly zero when nothing saturates. ``box`` True: Dz_box of the command on the fixed
    channel limits ``box_lower``, ``box_upper`` (4-tuples), the compensator's own model.
    """
    if box:
        return box_deadzone((commanded[0], commanded[1], commanded[2], commanded[3]), box_lower, box_upper)
    return mixer(squared_cmd[0] - squared[0], squared_cmd[1] - squared[1], squared_cmd[2] - squared[2],
                 squared_cmd[3] - squared[3], vehicle)


@jit
def _lost_wrench_rotors(squared_cmd, squared, commanded, vehicle, box_lower, box_upper, box):
    if box:
        return box_deadzone((commanded[0], commanded[1], commanded[2], commanded[3]), box_lower, box_upper)
    b = vehicle.effectiveness
    t, r, p, y = 0.0, 0.0, 0.0, 0.0
    for i in range(MAX_ROTORS):
        e = squared_cmd[i] - squared[i]
        t += b[i] * e
        r += b[MAX_ROTORS + i] * e
        p += b[2 * MAX_ROTORS + i] * e
        y += b[3 * MAX_ROTORS + i] * e
    return t, r, p, y


lost_wrench = by_vehicle(_lost_wrench_quad, _lost_wrench_rotors)
