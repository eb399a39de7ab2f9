"""PX4's quaternion attitude control with reduced (tilt) and full attitude and the yaw weight.

Port of ``AttitudeControl::update`` and ``AttitudeControl::setProportionalGain`` of
PX4/PX4-Autopilot ``src/modules/mc_att_control/AttitudeControl/AttitudeControl.cpp``
(the nonlinear quadrocopter attitude control of Brescianini, Hehn and D'Andrea, ETH Zurich
2013). The law is the one of PX4's releases with a plain attitude setpoint: the stored
revision 014866564299bf6818138f8591403a208571f100 computes it on the output of a
second-order reference model (``MC_REF_W_N``, ``MC_REF_FF``), which is not ported; with the
reference model settled on the setpoint (its first call snaps to it) the two agree, and the
yaw-rate feed-forward ``q^-1 dcm_z * yawspeed`` is the same in both (see
``docs/px4_cascade.md``).

With q the attitude and q_d the setpoint (both body FRD to world NED):

1. reduced attitude: the shortest rotation taking the current body z axis to the desired
   one, ``q_red = Quat(dcm_z(q), dcm_z(q_d)) * q`` (tilt only, no yaw);
2. mixed attitude: ``q_mix = q_red^-1 q_d`` is a pure yaw rotation; its angle is scaled by
   the yaw weight ``MC_YAW_WEIGHT``: ``q_d' = q_red * (cos(w acos(q_mix.w)), 0, 0, sin(w asin(q_mix.z)))``;
3. error ``q_e = q^-1 q_d'``, ``e = 2 imag(canonical(q_e))`` and rate setpoint
   ``omega_sp = K e + q^-1 dcm_z * yawspeed_sp``, each axis limited to ``MC_*RATE_MAX``.
   ``setProportionalGain`` divides the yaw gain by the yaw weight, so that the yaw
   response keeps ``MC_YAW_P``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from quadawc._jit import jit
from quadawc.control.px4.matrix import (
    px4_constrain,
    quaternion_between,
    quaternion_canonical,
    quaternion_dcm_z,
    quaternion_inverse,
    quaternion_normalized,
    quaternion_product,
)

__all__ = ["AttitudeControlParams", "attitude_control_params", "attitude_control_update"]


class AttitudeControlParams(NamedTuple):
    """Gains and limits of :func:`attitude_control_update`, as ``setProportionalGain`` leaves them."""

    proportional_gain: tuple  # 3 floats, 1/s: (MC_ROLL_P, MC_PITCH_P, MC_YAW_P / MC_YAW_WEIGHT)
    yaw_weight: float  # MC_YAW_WEIGHT, in [0, 1]
    rate_limit: tuple  # 3 floats, rad/s: MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX


def attitude_control_params(proportional_gain, yaw_weight, rate_limit) -> AttitudeControlParams:
    """Pack :class:`AttitudeControlParams` as ``setProportionalGain`` and ``setRateLimit`` do.

    The yaw weight is clamped to [0, 1] and, above 1e-4, divides the yaw gain ("compensate
    for the effect of the yaw weight rescaling the output").
    """
    weight = min(max(float(yaw_weight), 0.0), 1.0)
    gain = [float(v) for v in proportional_gain]
    if weight > 1e-4:
        gain[2] /= weight
    return AttitudeControlParams(tuple(gain), weight, tuple(float(v) for v in rate_limit))


@jit
def attitude_control_update(q, q_setpoint, yawspeed_setpoint, params):
    """Body rate setpoint (rad/s, FRD) that turns attitude ``q`` towards ``q_setpoint``.

    Parameters
    ----------
    q, q_setpoint : 4 floats
        Current and desired attitude quaternions (w, x, y, z); ``q_setpoint`` is normalised
        here (``setAttitudeSetpoint``).
    yawspeed_setpoint : float
        Feed-forward rotation rate about the world z axis (rad/s); NaN for none.
    params : AttitudeControlParams

    Returns
    -------
    rate_setpoint : 3 floats
    """
    qd = quaternion_normalized(q_setpoint)
    # calculate reduced desired attitude neglecting vehicle's yaw to prioritize roll and pitch
    e_z = quaternion_dcm_z(q)
    e_z_d = quaternion_dcm_z(qd)
    qd_red = quaternion_between(e_z, e_z_d)
    if abs(qd_red[1]) > (1.0 - 1e-5) or abs(qd_red[2]) > (1.0 - 1e-5):
        # In the infinitesimal corner case where the vehicle and thrust have the completely opposite direction,
        # full attitude control anyways generates no yaw input and directly takes the combination of
        # roll and pitch leading to the correct desired yaw. Ignoring this case would still be totally safe and stable.
        qd_red = qd
    else:
        # transform rotation from current to desired thrust vector into a world frame reduced desired attitude
        qd_red = quaternion_product(qd_red, q)
    # mix full and reduced desired attitude
    q_mix = quaternion_canonical(quaternion_product(quaternion_inverse(qd_red), qd))
    # catch numerical problems with the domain of acosf and asinf
    mix_w = px4_constrain(q_mix[0], -1.0, 1.0)
    mix_z = px4_constrain(q_mix[3], -1.0, 1.0)
    w = params.yaw_weight
    qd = quaternion_product(qd_red, (math.cos(w * math.acos(mix_w)), 0.0, 0.0, math.sin(w * math.asin(mix_z))))
    # quaternion attitude control law, qe is rotation from q to qd
    qe = quaternion_canonical(quaternion_product(quaternion_inverse(q), qd))
    # using sin(alpha/2) scaled rotation axis as attitude error (see quaternion definition by axis angle)
    # also taking care of the antipodal unit quaternion ambiguity
    k = params.proportional_gain
    rate = (2.0 * qe[1] * k[0], 2.0 * qe[2] * k[1], 2.0 * qe[3] * k[2])
    # Feed forward the yaw setpoint rate: the world z axis in body axes (last column of
    # R^T, i.e. dcm_z of q^-1) times the yaw rate.
    if math.isfinite(yawspeed_setpoint):
        world_z = quaternion_dcm_z(quaternion_inverse(q))
        rate = (rate[0] + world_z[0] * yawspeed_setpoint, rate[1] + world_z[1] * yawspeed_setpoint,
                rate[2] + world_z[2] * yawspeed_setpoint)
    # limit rates
    lim = params.rate_limit
    return (px4_constrain(rate[0], -lim[0], lim[0]), px4_constrain(rate[1], -lim[1], lim[1]),
            px4_constrain(rate[2], -lim[2], lim[2]))
