"""PX4's angular rate PID, its integrator frozen per axis and direction by the allocator's saturation.

Port of ``RateControl::update``, ``RateControl::updateIntegral`` and
``RateControl::setSaturationStatus`` of PX4/PX4-Autopilot
``src/lib/rate_control/rate_control.cpp`` (commit 0155b3a86295e554b4099188bfcb45d0724cd04b),
with the gain scaling of ``MulticopterRateControl::parameters_updated`` and the saturation
flags of ``MulticopterRateControl::Run`` (``src/modules/mc_rate_control/MulticopterRateControl.cpp``,
commit 00d281a512d1d91250511f8ff810dbbda41fe216) and the ``torque_setpoint_achieved`` test
of ``ControlAllocator::publish_control_allocator_status``
(``src/modules/control_allocator/ControlAllocator.cpp``).

The law, per body axis i (FRD), in normalised torque (:mod:`.params`):

    torque_i = P_i e_i + I_i - D_i alpha_i + FF_i omega_sp,i,      e = omega_sp - omega,

with the integral of the *previous* step; then, unless landed, the integral is updated:

* **saturation freeze**: if the allocator reported axis i saturated in the positive
  direction, the error used is ``min(e_i, 0)`` (the integral may only decrease); if in the
  negative direction, ``max(e_i, 0)``;
* **I-gain reduction at large errors**: the increment is multiplied by
  ``max(0, 1 - (e_i / radians(400))^2)``;
* ``I_i += factor * I_gain,i * e_i * dt``, constrained to ``[-MC_*R_INT_LIM, MC_*R_INT_LIM]``;
  a non-finite result is not propagated.

The flags come from the allocator's unallocated torque (normalised): when its squared norm
is 1e-6 or more, axis i is saturated positive if its component exceeds FLT_EPSILON and
negative if it is below -FLT_EPSILON (:func:`saturation_flags`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from quadawc._jit import inline_jit, jit
from quadawc.control.px4.matrix import FLT_EPSILON, px4_constrain, px4_max, px4_min

__all__ = [
    "RATE_ERROR_I_REDUCTION",
    "RateControlParams",
    "rate_control_params",
    "rate_control_update",
    "saturation_flags",
]

#: updateIntegral: the rate error (rad/s) at which the integral gain drops to zero, math::radians(400).
RATE_ERROR_I_REDUCTION = math.radians(400.0)


class RateControlParams(NamedTuple):
    """Gains of :func:`rate_control_update`, as ``MulticopterRateControl::parameters_updated`` sets them."""

    gain_p: tuple  # 3 floats, normalised torque per rad/s: MC_*RATE_K * MC_*RATE_P
    gain_i: tuple  # 3 floats, normalised torque per rad: MC_*RATE_K * MC_*RATE_I
    gain_d: tuple  # 3 floats, normalised torque per rad/s^2: MC_*RATE_K * MC_*RATE_D
    gain_ff: tuple  # 3 floats, normalised torque per rad/s: MC_*RATE_FF (not scaled by K)
    integrator_limit: tuple  # 3 floats, normalised torque: MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM


def rate_control_params(gain_k, gain_p, gain_i, gain_d, gain_ff, integrator_limit) -> RateControlParams:
    """Pack :class:`RateControlParams`: P, I and D multiplied by K (ideal to parallel form), as PX4 does."""
    k = [float(v) for v in gain_k]
    return RateControlParams(
        tuple(k[i] * float(gain_p[i]) for i in range(3)), tuple(k[i] * float(gain_i[i]) for i in range(3)),
        tuple(k[i] * float(gain_d[i]) for i in range(3)), tuple(float(v) for v in gain_ff),
        tuple(float(v) for v in integrator_limit))


@inline_jit
def _integral_axis(integral, error, gain_i, limit, saturated_positive, saturated_negative, dt):
    """``updateIntegral`` for one axis: (new integral, whether the saturation clipped the error)."""
    clipped = error
    # prevent further positive control saturation
    if saturated_positive:
        clipped = px4_min(clipped, 0.0)
    # prevent further negative control saturation
    if saturated_negative:
        clipped = px4_max(clipped, 0.0)
    frozen = clipped != error
    # I term factor: reduce the I gain with increasing rate error.
    i_factor = clipped / RATE_ERROR_I_REDUCTION
    i_factor = px4_max(0.0, 1.0 - i_factor * i_factor)
    # Perform the integration using a first order method
    rate_i = integral + i_factor * gain_i * clipped * dt
    # do not propagate the result if out of range or invalid
    if math.isfinite(rate_i):
        return px4_constrain(rate_i, -limit, limit), frozen
    return integral, frozen


@jit
def rate_control_update(rate, rate_setpoint, angular_acceleration, integral, params, saturation_positive,
                        saturation_negative, dt, landed):
    """One step of PX4's rate controller (``RateControl::update``).

    Parameters
    ----------
    rate, rate_setpoint : 3 floats
        Body rates and their setpoint (rad/s, FRD).
    angular_acceleration : 3 floats
        Body angular acceleration estimate (rad/s^2), for the D term.
    integral : 3 floats
        Integrator state (normalised torque) from the previous step.
    params : RateControlParams
    saturation_positive, saturation_negative : 3 bools
        The allocator's saturation flags of the previous step (``setSaturationStatus``).
    dt : float
        Step (s).
    landed : bool
        No integration when landed (PX4: landed or maybe landed).

    Returns
    -------
    torque : 3 floats
        Normalised torque setpoint.
    integral : 3 floats
        The new integrator state.
    frozen : 3 bools
        Axes whose error the saturation flags clipped this step (logged).
    """
    p, i_gain, d, ff = params.gain_p, params.gain_i, params.gain_d, params.gain_ff
    e0 = rate_setpoint[0] - rate[0]
    e1 = rate_setpoint[1] - rate[1]
    e2 = rate_setpoint[2] - rate[2]
    # PID control with feed forward
    torque = (p[0] * e0 + integral[0] - d[0] * angular_acceleration[0] + ff[0] * rate_setpoint[0],
              p[1] * e1 + integral[1] - d[1] * angular_acceleration[1] + ff[1] * rate_setpoint[1],
              p[2] * e2 + integral[2] - d[2] * angular_acceleration[2] + ff[2] * rate_setpoint[2])
    if landed:
        return torque, integral, (False, False, False)
    lim = params.integrator_limit
    i0, f0 = _integral_axis(integral[0], e0, i_gain[0], lim[0], saturation_positive[0], saturation_negative[0], dt)
    i1, f1 = _integral_axis(integral[1], e1, i_gain[1], lim[1], saturation_positive[1], saturation_negative[1], dt)
    i2, f2 = _integral_axis(integral[2], e2, i_gain[2], lim[2], saturation_positive[2], saturation_negative[2], dt)
    return torque, (i0, i1, i2), (f0, f1, f2)


@jit
def saturation_flags(unallocated_torque):
    """PX4's saturation flags from the allocator's unallocated torque (normalised, 3 floats).

    Returns ``(saturation_positive, saturation_negative)``, two 3-tuples of bools, all
    False when the torque setpoint was achieved (squared norm below 1e-6).
    """
    u0, u1, u2 = unallocated_torque[0], unallocated_torque[1], unallocated_torque[2]
    if u0 * u0 + u1 * u1 + u2 * u2 < 1e-6:
        return (False, False, False), (False, False, False)
    return ((u0 > FLT_EPSILON, u1 > FLT_EPSILON, u2 > FLT_EPSILON),
            (u0 < -FLT_EPSILON, u1 < -FLT_EPSILON, u2 < -FLT_EPSILON))
