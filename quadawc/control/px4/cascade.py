"""One control step of PX4's multicopter cascade: position -> attitude -> rate -> wrench in N and N m.

:func:`px4_cascade_step` is the entry a kernel calls once per control step. It chains
:func:`.position.position_control_update` (with ``getAttitudeSetpoint``),
:func:`.attitude.attitude_control_update` and :func:`.rate.rate_control_update` as
``mc_pos_control``, ``mc_att_control`` and ``mc_rate_control`` chain them over uORB, at one
rate, and converts PX4's normalised thrust and torque to quadawc's wrench with the
vehicle's :class:`.params.Px4Normalisation`.

Contract
--------
``px4_cascade_step(state, acceleration, angular_acceleration, setpoint, integrators,
params, saturation_positive, saturation_negative, dt) -> (thrust_n, torque_nm, integrators, log)``

* ``state``: quadawc's 12 state components (tuple or array; :mod:`quadawc.model.dynamics`):
  position and velocity in the inertial frame (= PX4's NED), Z-Y-X Euler angles (= PX4's
  ``Eulerf``) and body rates (= PX4's FRD rates). The controller knows the state exactly.
* ``acceleration``: 3 floats, the velocity derivative in the inertial frame (m/s^2), PX4's
  ``vel_dot`` for the velocity D term (MPC_*_VEL_D_ACC). ``angular_acceleration``: 3 floats
  (rad/s^2), for the rate D term (MC_*RATE_D). The kernel chooses how it estimates them
  (PX4 low-passes both, MPC_VELD_LP = 5 Hz, IMU_DGYRO_CUTOFF).
* ``setpoint``: :class:`Px4Setpoint`; NaN components are not controlled, as in PX4.
* ``integrators``: :class:`Px4Integrators`, the only state the cascade keeps; the kernel
  stores the returned one and passes it back next step (:func:`initial_integrators`).
* ``params``: :class:`.params.Px4CascadeParams` (:meth:`.params.Px4Parameters.for_vehicle`).
* ``saturation_positive``, ``saturation_negative``: 3 bools each, the allocator's flags of
  the previous step (PX4's rate controller reads the allocator status of the last cycle);
  :func:`saturation_flags_from_unallocated` makes them from any allocator's unallocated
  wrench. Ignored when ``params.saturation_freeze`` is False.
* ``dt``: the control step (s).

Returns ``thrust_n`` (float, N, along -b3, >= 0), ``torque_nm`` (3 floats, N m about b1, b2,
b3) -- the desired wrench [T, tau1, tau2, tau3] any quadawc allocation strategy takes --,
the new :class:`Px4Integrators` and a :class:`Px4CascadeLog`. The function is pure: the same
arguments give the same result, and nothing is kept between calls.
"""

from __future__ import annotations

from typing import NamedTuple

from quadawc._jit import jit
from quadawc.control.px4.attitude import attitude_control_update
from quadawc.control.px4.control_math import thrust_to_attitude
from quadawc.control.px4.matrix import quaternion_from_euler
from quadawc.control.px4.position import position_control_update
from quadawc.control.px4.rate import rate_control_update, saturation_flags

__all__ = [
    "Px4Setpoint",
    "Px4Integrators",
    "Px4CascadeLog",
    "initial_integrators",
    "px4_cascade_step",
    "saturation_flags_from_unallocated",
]

_NO_SATURATION = (False, False, False)


class Px4Setpoint(NamedTuple):
    """PX4's ``trajectory_setpoint`` (``vehicle_local_position_setpoint``), NED, SI units; NaN: not controlled."""

    position: tuple  # 3 floats, m
    velocity: tuple  # 3 floats, m/s, feed-forward (added to the position loop's output)
    acceleration: tuple  # 3 floats, m/s^2, feed-forward
    yaw: float  # rad; NaN holds the current heading
    yawspeed: float  # rad/s, feed-forward; NaN for none


class Px4Integrators(NamedTuple):
    """The cascade's state: PX4's ``_vel_int`` and ``_rate_int``."""

    velocity: tuple  # 3 floats, m/s^2 (the velocity controller's integral, NED)
    rate: tuple  # 3 floats, normalised torque (the rate controller's integral, FRD)


class Px4CascadeLog(NamedTuple):
    """What one step of the cascade logs (PX4's setpoint and status topics)."""

    velocity_setpoint: tuple  # 3 floats, m/s, NED, after the position loop and its limits
    acceleration_setpoint: tuple  # 3 floats, m/s^2, NED
    thrust_setpoint: tuple  # 3 floats, normalised, NED
    attitude_setpoint: tuple  # 4 floats, quaternion (w, x, y, z)
    rate_setpoint: tuple  # 3 floats, rad/s, FRD
    thrust_normalised: float  # collective thrust, normalised (>= 0)
    torque_normalised: tuple  # 3 floats, normalised torque setpoint
    valid: bool  # the position controller accepted the setpoint and state
    vertical_integrator_frozen: bool  # velocity z error not integrated (vertical anti-windup)
    horizontal_thrust_limited: bool  # horizontal thrust cut (tracking anti-windup acting)
    rate_integrator_frozen: tuple  # 3 bools: the saturation flags clipped that axis' rate error


def initial_integrators() -> Px4Integrators:
    """Zero integrators, as PX4 starts (and resets on disarm)."""
    return Px4Integrators((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@jit
def px4_cascade_step(state, acceleration, angular_acceleration, setpoint, integrators, params, saturation_positive,
                     saturation_negative, dt):
    """One step of PX4's position, attitude and rate control; see the module docstring for the contract.

    Returns
    -------
    thrust_n : float
        Collective thrust (N, along -b3).
    torque_nm : 3 floats
        Body torques (N m).
    integrators : Px4Integrators
    log : Px4CascadeLog
    """
    position = (state[0], state[1], state[2])
    velocity = (state[3], state[4], state[5])
    phi, theta, psi = state[6], state[7], state[8]
    rates = (state[9], state[10], state[11])

    # mc_pos_control
    pos = position_control_update(position, velocity, acceleration, psi, setpoint.position, setpoint.velocity,
                                  setpoint.acceleration, setpoint.yaw, setpoint.yawspeed, integrators.velocity,
                                  params.position, dt)
    q_d, thrust_body_z = thrust_to_attitude(pos.thrust_setpoint, pos.yaw_setpoint)

    # mc_att_control
    q = quaternion_from_euler(phi, theta, psi)
    rate_sp = attitude_control_update(q, q_d, pos.yawspeed_setpoint, params.attitude)

    # mc_rate_control
    if params.saturation_freeze:
        torque, rate_integral, frozen = rate_control_update(rates, rate_sp, angular_acceleration, integrators.rate,
                                                            params.rate, saturation_positive, saturation_negative, dt,
                                                            False)
    else:
        torque, rate_integral, frozen = rate_control_update(rates, rate_sp, angular_acceleration, integrators.rate,
                                                            params.rate, _NO_SATURATION, _NO_SATURATION, dt, False)

    thrust = -thrust_body_z
    unit = params.torque_unit_nm
    torque_nm = (torque[0] * unit[0], torque[1] * unit[1], torque[2] * unit[2])
    log = Px4CascadeLog(pos.velocity_setpoint, pos.acceleration_setpoint, pos.thrust_setpoint, q_d, rate_sp, thrust,
                        torque, pos.valid, pos.vertical_integrator_frozen, pos.horizontal_thrust_limited, frozen)
    return thrust * params.thrust_unit_n, torque_nm, Px4Integrators(pos.velocity_integral, rate_integral), log


@jit
def saturation_flags_from_unallocated(unallocated_wrench, params):
    """PX4's saturation flags from an allocator's unallocated wrench [T, tau1, tau2, tau3] (N, N m).

    The torques are normalised with ``params.torque_unit_nm`` and tested as PX4's rate
    controller tests ``control_allocator_status.unallocated_torque``
    (:func:`.rate.saturation_flags`). Works for any strategy: ``quadawc.strategies.px4.px4_allocate``
    returns the unallocated wrench; for others it is desired minus delivered.

    Returns ``(saturation_positive, saturation_negative)``, 3 bools each.
    """
    unit = params.torque_unit_nm
    return saturation_flags((unallocated_wrench[1] / unit[0], unallocated_wrench[2] / unit[1],
                             unallocated_wrench[3] / unit[2]))
