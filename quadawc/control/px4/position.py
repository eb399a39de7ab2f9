"""PX4's multicopter position and velocity control, with its integrator anti-windup.

Port of PX4/PX4-Autopilot ``src/modules/mc_pos_control/PositionControl/PositionControl.cpp``
at commit fa3a14d9bb33853e3fe2b6e1d2294dcf6f9965dd: ``update``, ``_positionControl``,
``_velocityControl``, ``_accelerationControl``, ``_updateSuccessful``,
``updateHoverThrust``, ``getAttitudeSetpoint``, and the setters' clamps
(``setThrustLimits``). The ControlMath helpers are in :mod:`.control_math`.

The law, in PX4's NED world frame and normalised thrust (1 = the vehicle's maximum
collective thrust, :mod:`.params`):

* position: ``v_sp += K_p (p_sp - p)``; the horizontal velocity is limited to
  ``MPC_XY_VEL_MAX`` with the position term having priority over the feed-forward
  (``constrainXY``), the vertical one to ``[-MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN]``;
* velocity PID: ``a_sp += K_vp e_v + i_v - K_vd a`` (``a`` the acceleration estimate);
* acceleration to thrust: body z along ``(-a_x, -a_y, g)`` tilted at most
  ``MPC_TILTMAX_AIR``, collective ``(a_z T_h / g - T_h) / cos(tilt)`` with T_h the hover
  thrust, at most ``-MPC_THR_MIN`` (z up is negative);
* thrust limits: vertical first, keeping a horizontal margin ``MPC_THR_XY_MARG``
  (``|T_z| <= sqrt(T_max^2 - min(|T_xy|, margin)^2)``), then the horizontal thrust gets what
  is left of ``T_max`` (``|T_xy| <= sqrt(T_max^2 - T_z^2)``);
* **anti-windup**, vertical: the z error is not integrated while the thrust sits at its
  lower limit and the error asks for less thrust (``e_z >= 0``: down), or at its upper limit
  and it asks for more (``e_z <= 0``); horizontal: *tracking* anti-windup (Rundqwist 1990),
  the integrated error is ``e_xy - (2 / K_vp,x) (a_sp,xy - a_xy,limited)`` with
  ``a_xy,limited = T_xy g / T_h``, so that the integrator unwinds what the thrust limit cut;
* the vertical integral is limited to ``|i_z| <= g``.

NaN setpoint components mean "not controlled", as in PX4 (the tests exercise it);
quadawc's kernel passes finite setpoints. PX4 computes in float, this port in float64;
``g`` is PX4's ``CONSTANTS_ONE_G`` = 9.80665 m/s^2 whatever the vehicle's gravity (it only
scales acceleration to normalised thrust, with the hover thrust).

Later upstream revisions (not ported here) gate the whole update on the input's validity,
limit the horizontal ARW to the case where the thrust limit actually reduced the
acceleration, and can include the vertical acceleration in the tilt
(``MPC_ACC_DECOUPLE = 0``); see ``docs/px4_cascade.md``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from quadawc._jit import jit
from quadawc.control.px4.control_math import (
    add_if_not_nan_vector3,
    constrain_xy,
    limit_tilt,
    set_zero_if_nan_vector3,
    thrust_to_attitude,
)
from quadawc.control.px4.matrix import normalized3, px4_constrain, px4_max, px4_min, px4_sign

__all__ = [
    "CONSTANTS_ONE_G",
    "PositionControlParams",
    "PositionControlResult",
    "position_control_params",
    "position_control_update",
    "update_hover_thrust",
    "attitude_setpoint",
]

#: PX4's standard gravity, ``CONSTANTS_ONE_G`` (m/s^2).
CONSTANTS_ONE_G = 9.80665


class PositionControlParams(NamedTuple):
    """Gains and limits of :func:`position_control_update`, as PX4's setters leave them (see :mod:`.params`)."""

    position_gain: tuple  # 3 floats, 1/s: (MPC_XY_P, MPC_XY_P, MPC_Z_P)
    velocity_gain_p: tuple  # 3 floats, 1/s: (MPC_XY_VEL_P_ACC, .., MPC_Z_VEL_P_ACC)
    velocity_gain_i: tuple  # 3 floats, 1/s^2: (MPC_XY_VEL_I_ACC, .., MPC_Z_VEL_I_ACC)
    velocity_gain_d: tuple  # 3 floats, dimensionless: (MPC_XY_VEL_D_ACC, .., MPC_Z_VEL_D_ACC)
    velocity_limit_horizontal: float  # m/s, MPC_XY_VEL_MAX
    velocity_limit_up: float  # m/s, MPC_Z_VEL_MAX_UP
    velocity_limit_down: float  # m/s, MPC_Z_VEL_MAX_DN
    thrust_min: float  # normalised, max(MPC_THR_MIN, 10e-4) (setThrustLimits)
    thrust_max: float  # normalised, MPC_THR_MAX
    horizontal_thrust_margin: float  # normalised, MPC_THR_XY_MARG
    tilt_limit: float  # rad, MPC_TILTMAX_AIR
    hover_thrust: float  # normalised, MPC_THR_HOVER (or the hover thrust estimate)
    anti_windup: bool  # PX4: True. False integrates the raw velocity error (for comparison)


class PositionControlResult(NamedTuple):
    """What :func:`position_control_update` returns (PX4's ``getLocalPositionSetpoint`` and state)."""

    velocity_setpoint: tuple  # 3 floats, m/s, NED, after position control and limits
    acceleration_setpoint: tuple  # 3 floats, m/s^2, NED
    thrust_setpoint: tuple  # 3 floats, normalised, NED (up is negative z)
    yaw_setpoint: float  # rad
    yawspeed_setpoint: float  # rad/s
    velocity_integral: tuple  # 3 floats, m/s^2: the new integrator state
    valid: bool  # PX4's return value of update()
    vertical_integrator_frozen: bool  # the vertical anti-windup zeroed the z error this step
    horizontal_thrust_limited: bool  # the horizontal thrust was cut (tracking anti-windup active)


def position_control_params(position_gain, velocity_gain_p, velocity_gain_i, velocity_gain_d,
                            velocity_limit_horizontal, velocity_limit_up, velocity_limit_down, thrust_min,
                            thrust_max, horizontal_thrust_margin, tilt_limit, hover_thrust,
                            anti_windup=True) -> PositionControlParams:
    """Pack :class:`PositionControlParams` as PX4's setters do (``setThrustLimits``: min at least 10e-4)."""
    return PositionControlParams(
        tuple(float(v) for v in position_gain), tuple(float(v) for v in velocity_gain_p),
        tuple(float(v) for v in velocity_gain_i), tuple(float(v) for v in velocity_gain_d),
        float(velocity_limit_horizontal), float(velocity_limit_up), float(velocity_limit_down),
        max(float(thrust_min), 10e-4), float(thrust_max), float(horizontal_thrust_margin), float(tilt_limit),
        float(hover_thrust), bool(anti_windup))


@jit
def position_control_update(position, velocity, acceleration, yaw, position_sp, velocity_sp, acceleration_sp,
                            yaw_sp, yawspeed_sp, velocity_integral, params, dt):
    """One step of PX4's position and velocity controller (``PositionControl::update``).

    Parameters
    ----------
    position, velocity, acceleration : 3 floats
        Estimated position (m), velocity (m/s) and acceleration (m/s^2, PX4's ``vel_dot``,
        used by the D term) in the NED world frame.
    yaw : float
        Estimated heading (rad).
    position_sp, velocity_sp, acceleration_sp : 3 floats
        Setpoints and feed-forwards (m, m/s, m/s^2, NED); NaN components are not controlled.
    yaw_sp, yawspeed_sp : float
        Heading (rad) and heading rate (rad/s) setpoints; NaN holds the heading / gives 0.
    velocity_integral : 3 floats
        The integrator state (m/s^2) from the previous step (zeros at the start).
    params : PositionControlParams
    dt : float
        Step (s).

    Returns
    -------
    PositionControlResult
    """
    # ------------------------------------------------------------------ update
    valid = ((math.isfinite(position_sp[0]) == math.isfinite(position_sp[1]))
             and (math.isfinite(velocity_sp[0]) == math.isfinite(velocity_sp[1]))
             and (math.isfinite(acceleration_sp[0]) == math.isfinite(acceleration_sp[1])))

    # --------------------------------------------------------- _positionControl
    kp = params.position_gain
    vel_sp_position = ((position_sp[0] - position[0]) * kp[0], (position_sp[1] - position[1]) * kp[1],
                       (position_sp[2] - position[2]) * kp[2])
    # Position and feed-forward velocity setpoints or position states being NAN results in them not having an influence
    vel_sp = add_if_not_nan_vector3(velocity_sp, vel_sp_position)
    # make sure there are no NAN elements for further reference while constraining
    vel_sp_position = set_zero_if_nan_vector3(vel_sp_position)
    # Constrain horizontal velocity by prioritizing the velocity component along the
    # the desired position setpoint over the feed-forward term.
    vel_xy = constrain_xy((vel_sp_position[0], vel_sp_position[1]),
                          (vel_sp[0] - vel_sp_position[0], vel_sp[1] - vel_sp_position[1]),
                          params.velocity_limit_horizontal)
    # Constrain velocity in z-direction.
    vel_sp = (vel_xy[0], vel_xy[1], px4_constrain(vel_sp[2], -params.velocity_limit_up, params.velocity_limit_down))

    # --------------------------------------------------------- _velocityControl
    hover = params.hover_thrust
    kvp = params.velocity_gain_p
    kvi = params.velocity_gain_i
    kvd = params.velocity_gain_d
    # PID velocity control
    vel_error = (vel_sp[0] - velocity[0], vel_sp[1] - velocity[1], vel_sp[2] - velocity[2])
    acc_sp_velocity = (vel_error[0] * kvp[0] + velocity_integral[0] - acceleration[0] * kvd[0],
                       vel_error[1] * kvp[1] + velocity_integral[1] - acceleration[1] * kvd[1],
                       vel_error[2] * kvp[2] + velocity_integral[2] - acceleration[2] * kvd[2])
    # No control input from setpoints or corresponding states which are NAN
    acc_sp = add_if_not_nan_vector3(acceleration_sp, acc_sp_velocity)

    # ----------------------------------------------------- _accelerationControl
    # Assume standard acceleration due to gravity in vertical direction for attitude generation
    body_z = limit_tilt(normalized3((-acc_sp[0], -acc_sp[1], CONSTANTS_ONE_G)), (0.0, 0.0, 1.0), params.tilt_limit)
    # Scale thrust assuming hover thrust produces standard gravity
    collective_thrust = acc_sp[2] * (hover / CONSTANTS_ONE_G) - hover
    # Project thrust to planned body attitude
    collective_thrust /= body_z[2]
    collective_thrust = px4_min(collective_thrust, -params.thrust_min)
    thr_sp = (body_z[0] * collective_thrust, body_z[1] * collective_thrust, body_z[2] * collective_thrust)

    # Integrator anti-windup in vertical direction
    vertical_frozen = False
    if params.anti_windup and ((thr_sp[2] >= -params.thrust_min and vel_error[2] >= 0.0)
                               or (thr_sp[2] <= -params.thrust_max and vel_error[2] <= 0.0)):
        vel_error = (vel_error[0], vel_error[1], 0.0)
        vertical_frozen = True

    # Prioritize vertical control while keeping a horizontal margin
    thrust_sp_xy_norm = math.sqrt(thr_sp[0] * thr_sp[0] + thr_sp[1] * thr_sp[1])
    thrust_max_squared = params.thrust_max * params.thrust_max
    # Determine how much vertical thrust is left keeping horizontal margin
    allocated_horizontal_thrust = px4_min(thrust_sp_xy_norm, params.horizontal_thrust_margin)
    thrust_z_max_squared = thrust_max_squared - allocated_horizontal_thrust * allocated_horizontal_thrust
    # Saturate maximal vertical thrust
    thr_z = px4_max(thr_sp[2], -math.sqrt(thrust_z_max_squared))
    # Determine how much horizontal thrust is left after prioritizing vertical control
    thrust_max_xy_squared = thrust_max_squared - thr_z * thr_z
    thrust_max_xy = 0.0
    if thrust_max_xy_squared > 0.0:
        thrust_max_xy = math.sqrt(thrust_max_xy_squared)
    # Saturate thrust in horizontal direction
    horizontal_limited = thrust_sp_xy_norm > thrust_max_xy
    if horizontal_limited:
        thr_sp = (thr_sp[0] / thrust_sp_xy_norm * thrust_max_xy, thr_sp[1] / thrust_sp_xy_norm * thrust_max_xy, thr_z)
    else:
        thr_sp = (thr_sp[0], thr_sp[1], thr_z)

    # Use tracking Anti-Windup for horizontal direction: during saturation, the integrator is used to unsaturate the output
    # see Anti-Reset Windup for PID controllers, L.Rundqwist, 1990
    if params.anti_windup:
        acc_limited_x = thr_sp[0] * (CONSTANTS_ONE_G / hover)
        acc_limited_y = thr_sp[1] * (CONSTANTS_ONE_G / hover)
        arw_gain = 2.0 / kvp[0]
        vel_error = (vel_error[0] - arw_gain * (acc_sp[0] - acc_limited_x),
                     vel_error[1] - arw_gain * (acc_sp[1] - acc_limited_y), vel_error[2])

    # Make sure integral doesn't get NAN
    vel_error = set_zero_if_nan_vector3(vel_error)
    # Update integral part of velocity control
    integral_z = velocity_integral[2] + vel_error[2] * kvi[2] * dt
    # limit thrust integral
    integral_z = px4_min(abs(integral_z), CONSTANTS_ONE_G) * px4_sign(integral_z)
    new_integral = (velocity_integral[0] + vel_error[0] * kvi[0] * dt,
                    velocity_integral[1] + vel_error[1] * kvi[1] * dt, integral_z)

    # ------------------------------------------------------------------ update
    out_yawspeed_sp = yawspeed_sp if math.isfinite(yawspeed_sp) else 0.0
    out_yaw_sp = yaw_sp if math.isfinite(yaw_sp) else yaw

    # ------------------------------------------------------- _updateSuccessful
    successful = True
    for i in range(3):
        if math.isfinite(position_sp[i]):
            successful = successful and math.isfinite(position[i])
        if math.isfinite(vel_sp[i]):
            successful = successful and math.isfinite(velocity[i]) and math.isfinite(acceleration[i])
    successful = (successful and math.isfinite(acc_sp[0]) and math.isfinite(acc_sp[1]) and math.isfinite(acc_sp[2])
                  and math.isfinite(thr_sp[0]) and math.isfinite(thr_sp[1]) and math.isfinite(thr_sp[2]))

    return PositionControlResult(vel_sp, acc_sp, thr_sp, out_yaw_sp, out_yawspeed_sp, new_integral,
                                 valid and successful, vertical_frozen, horizontal_limited)


@jit
def update_hover_thrust(velocity_integral, hover_thrust, hover_thrust_new):
    """``updateHoverThrust``: the integral that keeps the thrust unchanged when the hover thrust changes.

    Returns the new velocity integral (3 floats); fly on with ``hover_thrust_new`` in the params.
    """
    return (velocity_integral[0], velocity_integral[1],
            velocity_integral[2] + (hover_thrust_new - hover_thrust) * (CONSTANTS_ONE_G / hover_thrust_new))


@jit
def attitude_setpoint(thrust_setpoint, yaw_setpoint):
    """``getAttitudeSetpoint``: (q_d, thrust_body_z) of :func:`.control_math.thrust_to_attitude`."""
    return thrust_to_attitude(thrust_setpoint, yaw_setpoint)
