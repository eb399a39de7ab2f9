"""PX4's default multicopter controller parameters, and how they are scaled to a quadawc vehicle.

Defaults, each with PX4's name, from PX4/PX4-Autopilot's parameter definitions:

* ``src/modules/mc_pos_control/multicopter_position_control_gain_params.yaml``
  (commit 2c9fc038b7807f31228df2b2b8235a9a3397dd54): MPC_XY_P, MPC_Z_P, MPC_XY_VEL_P_ACC,
  MPC_Z_VEL_P_ACC, MPC_XY_VEL_I_ACC, MPC_Z_VEL_I_ACC, MPC_XY_VEL_D_ACC, MPC_Z_VEL_D_ACC;
* ``src/modules/mc_pos_control/multicopter_position_control_limits_params.yaml``
  (commit 0d67d76adabb747ccb15470e64f10e72e35726fc): MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP,
  MPC_Z_VEL_MAX_DN, MPC_TILTMAX_AIR, MPC_THR_MIN, MPC_THR_MAX;
* ``src/modules/mc_pos_control/multicopter_position_control_params.yaml``
  (commit 3f37953fe9dec3723a320d1ab69fe3582eecd44d): MPC_THR_HOVER, MPC_THR_XY_MARG;
* ``src/modules/mc_att_control/mc_att_control_params.c`` (commit
  03e7435fbe97a4ddc34c716e00ebad225b9ade44): MC_ROLL_P, MC_PITCH_P, MC_YAW_P,
  MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX; MC_YAW_WEIGHT from
  ``mc_att_control_params.yaml`` (commit 29b5fbefb1a9dab517de351b79fb4deb91cf2c0a; that
  revision lowers MC_ROLL_P and MC_PITCH_P to 4.0 together with its reference model, which
  is not ported, so the plain controller's 6.5 is kept);
* ``src/modules/mc_rate_control/mc_rate_control_params.yaml`` (commit
  0227117ffe33d49285a9374ad09678727020bc33): MC_ROLLRATE_P/I/D/FF/K, MC_PITCHRATE_P/I/D/FF/K,
  MC_YAWRATE_P/I/D/FF/K, MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM.

Scaling to a vehicle
--------------------
PX4's position and velocity gains are physical (1/s, 1/s^2) and apply to any vehicle as
they are. Its thrust and torques are **normalised**, and so are MPC_THR_*, the hover
thrust, the rate gains and the rate integrator limits; PX4 uses the same defaults on every
airframe and the control allocator gives the normalised units their physical size. quadawc
does the same, with the units PX4's allocator would give the vehicle
(:func:`px4_normalisation`, the normalisation of :func:`quadawc.strategies.px4.px4_allocate`):

* thrust: 1 = ``thrust_unit_n`` = the mean, over the rotors, of ``1 / (M^-1)_{i,T}`` times
  ``w_max^2`` -- for N equal rotors the maximum collective thrust N k w_max^2 (N);
  quadawc's thrust T (N, along -b3) is ``|thrust_body| * thrust_unit_n``;
* roll and pitch torque: 1 = ``1 / s_rp`` N m with ``s_rp`` PX4's ``normalize_rpy`` scale
  ``max over roll, pitch of sqrt(sum_i (M^-1)_{i,axis}^2 / (n_axis / 2)) / w_max^2``; for
  quadawc's quad-X mixer (all entries +-1/(4 k l)) this is ``2 sqrt(2) k l w_max^2``,
  sqrt(2) times the largest roll torque 2 k l w_max^2;
* yaw torque: 1 = ``1 / max_i (M^-1)_{i,yaw} w_max^2`` N m, ``4 b w_max^2`` for the quad,
  twice the largest yaw torque 2 b w_max^2.

Torques are about the body axes b1, b2, b3 (FRD), positive by the right-hand rule, as
quadawc's tau1, tau2, tau3; PX4's world frame is NED and quadawc's inertial frame (k down)
is the same, so positions, velocities and the Z-Y-X Euler angles carry over unchanged
(:mod:`.matrix`). With this normalisation, the cascade's normalised torque goes through
``px4_allocate`` unchanged, and the allocator's unallocated torque converts back to PX4's
saturation flags (:func:`quadawc.control.px4.cascade.saturation_flags_from_unallocated`).

The hover thrust: PX4 starts its hover-thrust estimator at MPC_THR_HOVER (0.5) and flies on
the estimate; the estimator is not ported, and :meth:`Px4Parameters.cascade_params` uses the
value it converges to, ``m g / thrust_unit_n``, unless told otherwise. The rate-loop
bandwidth on a vehicle then follows from its inertia and torque authority, as it does on a
PX4 airframe flown on default gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from quadawc.control.px4.attitude import AttitudeControlParams, attitude_control_params
from quadawc.control.px4.position import PositionControlParams, position_control_params
from quadawc.control.px4.rate import RateControlParams, rate_control_params

__all__ = ["Px4Parameters", "Px4Normalisation", "Px4CascadeParams", "px4_normalisation",
           "px4_normalisation_from_vehicle"]

# ControlAllocation::updateControlAllocationScaleFromMix thresholds.
_NONZERO_TORQUE_ENTRY = 1e-3
_FLT_EPSILON = 1.1920928955078125e-07


class Px4Normalisation(NamedTuple):
    """Physical size of PX4's normalised thrust and torques on one vehicle."""

    thrust_unit_n: float  # N per normalised thrust
    torque_unit_nm: tuple  # 3 floats, N m per normalised roll, pitch, yaw torque


class Px4CascadeParams(NamedTuple):
    """Everything :func:`quadawc.control.px4.cascade.px4_cascade_step` takes, packed for the kernel."""

    position: PositionControlParams
    attitude: AttitudeControlParams
    rate: RateControlParams
    thrust_unit_n: float  # N per normalised thrust
    torque_unit_nm: tuple  # 3 floats, N m per normalised torque
    saturation_freeze: bool  # PX4: True. False ignores the allocator's saturation flags (for comparison)


def px4_normalisation(inverse_mixer, max_squared_speed: float) -> Px4Normalisation:
    """The normalisation PX4's allocator gives a vehicle with this mixer.

    Parameters
    ----------
    inverse_mixer : array, shape (n, 4)
        Squared propeller speeds ((rad/s)^2) per unit of [T, tau1, tau2, tau3] (N, N m):
        eq. (63)'s M^-1, or the pseudo-inverse of an n-rotor effectiveness matrix.
    max_squared_speed : float
        w_max^2 ((rad/s)^2); PX4's actuators are u_i = w_i^2 / w_max^2 in [0, 1].

    Returns
    -------
    Px4Normalisation
        The inverse of ``ControlAllocation::updateControlAllocationScaleFromMix`` with
        ``normalize_rpy`` (PX4's multicopter setting) for roll, pitch, yaw and THRUST_Z.
    """
    mix = np.asarray(inverse_mixer, dtype=float) / float(max_squared_speed)
    roll, pitch, yaw, thrust = mix[:, 1], mix[:, 2], mix[:, 3], -mix[:, 0]

    def norm_scale(column):
        nonzero = int(np.sum(np.abs(column) > _NONZERO_TORQUE_ENTRY))
        return math.sqrt(float(np.sum(column * column)) / (nonzero / 2.0)) if nonzero > 0 else 1.0

    roll_pitch = max(norm_scale(roll), norm_scale(pitch))
    yaw_scale = float(np.max(yaw))
    magnitudes = np.abs(thrust)
    thrust_scale = float(np.mean(magnitudes[magnitudes > _FLT_EPSILON])) if np.any(magnitudes > _FLT_EPSILON) else 1.0
    return Px4Normalisation(1.0 / thrust_scale, (1.0 / roll_pitch, 1.0 / roll_pitch, 1.0 / yaw_scale))


def px4_normalisation_from_vehicle(vehicle) -> Px4Normalisation:
    """:func:`px4_normalisation` of a :class:`quadawc.model.vehicle.Vehicle` (its ``inverse_mixer`` and w_max)."""
    return px4_normalisation(vehicle.inverse_mixer, float(vehicle.max_propeller_speed_rad_s) ** 2)


@dataclass(frozen=True)
class Px4Parameters:
    """PX4's multicopter position, attitude and rate control parameters; defaults are PX4's.

    Field names are PX4's parameter names in lower case; units as PX4 gives them ("norm":
    normalised thrust or torque, see the module docstring).
    """

    # ---- position and velocity control (mc_pos_control)
    mpc_xy_p: float = 0.95  # MPC_XY_P, 1/s: corrective velocity per m of horizontal position error
    mpc_z_p: float = 1.0  # MPC_Z_P, 1/s
    mpc_xy_vel_p_acc: float = 1.8  # MPC_XY_VEL_P_ACC, 1/s: m/s^2 per m/s of velocity error
    mpc_z_vel_p_acc: float = 4.0  # MPC_Z_VEL_P_ACC, 1/s
    mpc_xy_vel_i_acc: float = 0.4  # MPC_XY_VEL_I_ACC, 1/s^2: m/s^2 per m of velocity integral
    mpc_z_vel_i_acc: float = 2.0  # MPC_Z_VEL_I_ACC, 1/s^2
    mpc_xy_vel_d_acc: float = 0.2  # MPC_XY_VEL_D_ACC, s^0: m/s^2 per m/s^2 of velocity derivative
    mpc_z_vel_d_acc: float = 0.0  # MPC_Z_VEL_D_ACC
    mpc_xy_vel_max: float = 12.0  # MPC_XY_VEL_MAX, m/s
    mpc_z_vel_max_up: float = 3.0  # MPC_Z_VEL_MAX_UP, m/s
    mpc_z_vel_max_dn: float = 1.5  # MPC_Z_VEL_MAX_DN, m/s
    mpc_tiltmax_air: float = 45.0  # MPC_TILTMAX_AIR, deg
    mpc_thr_min: float = 0.12  # MPC_THR_MIN, norm
    mpc_thr_max: float = 1.0  # MPC_THR_MAX, norm
    mpc_thr_hover: float = 0.5  # MPC_THR_HOVER, norm (initial hover-thrust estimate)
    mpc_thr_xy_marg: float = 0.3  # MPC_THR_XY_MARG, norm
    # ---- attitude control (mc_att_control)
    mc_roll_p: float = 6.5  # MC_ROLL_P, 1/s: rad/s per rad
    mc_pitch_p: float = 6.5  # MC_PITCH_P, 1/s
    mc_yaw_p: float = 2.8  # MC_YAW_P, 1/s
    mc_yaw_weight: float = 0.4  # MC_YAW_WEIGHT, in [0, 1]
    mc_rollrate_max: float = 220.0  # MC_ROLLRATE_MAX, deg/s
    mc_pitchrate_max: float = 220.0  # MC_PITCHRATE_MAX, deg/s
    mc_yawrate_max: float = 200.0  # MC_YAWRATE_MAX, deg/s
    # ---- rate control (mc_rate_control)
    mc_rollrate_p: float = 0.15  # MC_ROLLRATE_P, norm per rad/s
    mc_rollrate_i: float = 0.2  # MC_ROLLRATE_I, norm per rad
    mc_rollrate_d: float = 0.003  # MC_ROLLRATE_D, norm per rad/s^2
    mc_rollrate_ff: float = 0.0  # MC_ROLLRATE_FF, norm per rad/s
    mc_rollrate_k: float = 1.0  # MC_ROLLRATE_K: scales P, I and D
    mc_rr_int_lim: float = 0.3  # MC_RR_INT_LIM, norm
    mc_pitchrate_p: float = 0.15  # MC_PITCHRATE_P
    mc_pitchrate_i: float = 0.2  # MC_PITCHRATE_I
    mc_pitchrate_d: float = 0.003  # MC_PITCHRATE_D
    mc_pitchrate_ff: float = 0.0  # MC_PITCHRATE_FF
    mc_pitchrate_k: float = 1.0  # MC_PITCHRATE_K
    mc_pr_int_lim: float = 0.3  # MC_PR_INT_LIM
    mc_yawrate_p: float = 0.2  # MC_YAWRATE_P
    mc_yawrate_i: float = 0.1  # MC_YAWRATE_I
    mc_yawrate_d: float = 0.0  # MC_YAWRATE_D
    mc_yawrate_ff: float = 0.0  # MC_YAWRATE_FF
    mc_yawrate_k: float = 1.0  # MC_YAWRATE_K
    mc_yr_int_lim: float = 0.3  # MC_YR_INT_LIM

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name}: must be a finite number, got {value!r}")
            if value < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.0 < self.mpc_thr_hover < 1.0:
            raise ValueError(f"mpc_thr_hover: must lie in (0, 1), got {self.mpc_thr_hover!r}")
        if self.mpc_xy_vel_p_acc <= 0.0:
            raise ValueError("mpc_xy_vel_p_acc: must be positive (the horizontal anti-windup divides by it)")
        if self.mpc_thr_min > self.mpc_thr_max:
            raise ValueError(f"mpc_thr_min: {self.mpc_thr_min!r} exceeds mpc_thr_max {self.mpc_thr_max!r}")

    # ------------------------------------------------------------- packing
    def position_params(self, hover_thrust: float | None = None, anti_windup: bool = True) -> PositionControlParams:
        """The position controller's parameters as ``MulticopterPositionControl`` sets them.

        ``hover_thrust`` (normalised) replaces MPC_THR_HOVER, e.g. with the vehicle's own.
        """
        xy, z = self.mpc_xy_vel_p_acc, self.mpc_z_vel_p_acc
        return position_control_params(
            (self.mpc_xy_p, self.mpc_xy_p, self.mpc_z_p), (xy, xy, z),
            (self.mpc_xy_vel_i_acc, self.mpc_xy_vel_i_acc, self.mpc_z_vel_i_acc),
            (self.mpc_xy_vel_d_acc, self.mpc_xy_vel_d_acc, self.mpc_z_vel_d_acc), self.mpc_xy_vel_max,
            self.mpc_z_vel_max_up, self.mpc_z_vel_max_dn, self.mpc_thr_min, self.mpc_thr_max, self.mpc_thr_xy_marg,
            math.radians(self.mpc_tiltmax_air), self.mpc_thr_hover if hover_thrust is None else hover_thrust,
            anti_windup)

    def attitude_params(self) -> AttitudeControlParams:
        """The attitude controller's parameters (gains, yaw weight, rate limits in rad/s)."""
        return attitude_control_params(
            (self.mc_roll_p, self.mc_pitch_p, self.mc_yaw_p), self.mc_yaw_weight,
            (math.radians(self.mc_rollrate_max), math.radians(self.mc_pitchrate_max),
             math.radians(self.mc_yawrate_max)))

    def rate_params(self) -> RateControlParams:
        """The rate controller's parameters, P, I, D scaled by K."""
        return rate_control_params(
            (self.mc_rollrate_k, self.mc_pitchrate_k, self.mc_yawrate_k),
            (self.mc_rollrate_p, self.mc_pitchrate_p, self.mc_yawrate_p),
            (self.mc_rollrate_i, self.mc_pitchrate_i, self.mc_yawrate_i),
            (self.mc_rollrate_d, self.mc_pitchrate_d, self.mc_yawrate_d),
            (self.mc_rollrate_ff, self.mc_pitchrate_ff, self.mc_yawrate_ff),
            (self.mc_rr_int_lim, self.mc_pr_int_lim, self.mc_yr_int_lim))

    def cascade_params(self, normalisation: Px4Normalisation, hover_thrust: float | None = None, *,
                       saturation_freeze: bool = True, velocity_anti_windup: bool = True) -> Px4CascadeParams:
        """Pack everything for :func:`quadawc.control.px4.cascade.px4_cascade_step`.

        Parameters
        ----------
        normalisation : Px4Normalisation
            The vehicle's units (:func:`px4_normalisation_from_vehicle`).
        hover_thrust : float, optional
            Normalised hover thrust; default MPC_THR_HOVER. Pass ``m g / thrust_unit_n`` for
            what PX4's hover-thrust estimator converges to (:meth:`for_vehicle` does).
        saturation_freeze, velocity_anti_windup : bool
            PX4's anti-windup of the rate and of the velocity integrators; False turns it off
            (the integrators then wind up), for comparison.
        """
        return Px4CascadeParams(self.position_params(hover_thrust, velocity_anti_windup), self.attitude_params(),
                                self.rate_params(), float(normalisation.thrust_unit_n),
                                tuple(float(v) for v in normalisation.torque_unit_nm), bool(saturation_freeze))

    def for_vehicle(self, vehicle, *, saturation_freeze: bool = True,
                    velocity_anti_windup: bool = True) -> Px4CascadeParams:
        """:meth:`cascade_params` for a :class:`quadawc.model.vehicle.Vehicle`, hover thrust m g / thrust unit."""
        normalisation = px4_normalisation_from_vehicle(vehicle)
        hover = float(vehicle.mass_kg) * float(vehicle.gravity_m_s2) / normalisation.thrust_unit_n
        if not 0.0 < hover < 1.0:
            raise ValueError(f"vehicle: hover needs {hover:.3f} of the maximum thrust; it cannot fly")
        return self.cascade_params(normalisation, hover, saturation_freeze=saturation_freeze,
                                   velocity_anti_windup=velocity_anti_windup)
