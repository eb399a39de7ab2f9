"""Betaflight's mixer (mix normalisation and airmode), on quadawc's quadrotor.

A port of the multirotor path of ``mixTable`` in betaflight/betaflight,
``src/main/flight/mixer.c``, with the functions it calls for the legacy mixer type
(``mixer_type = LEGACY``, the default): ``applyMixerAdjustment`` (mix normalisation and
the airmode throttle shift) and ``applyMixToMotors`` (throttle added, outputs
constrained), and ``scaleRangef`` (``src/main/common/maths.c``).

Per motor i, the roll/pitch/yaw mix is ``mix_i = roll r_i + pitch p_i + yaw y_i`` with
the motor's mixer coefficients (Betaflight's ``motorMixer_t``: throttle, roll, pitch,
yaw; +-1 for a quad X) and the PID sums limited to ``pidsum_limit``. The mix range is
``max(mix, 0) - min(mix, 0)``. Then, in ``applyMixerAdjustment``:

* with airmode off and throttle below 0.5, the mix is scaled by ``0.5 + throttle``
  (half authority at zero throttle, full from half throttle up);
* if the range exceeds 1 the mix is scaled by ``1 / range`` as well, so the attitude
  axes keep their proportions;
* the throttle is constrained to ``[-min mix, 1 - max mix]`` so that no motor clips,
  moving it down at high throttle and up at low throttle (with airmode off too: only the
  low-throttle authority scaling differs).

Motors are normalised to [0, 1] (Betaflight's motor output range between
``motorOutputLow`` and ``motorOutputHigh``). :func:`betaflight_allocate` is the
quadawc-facing wrapper; see ``docs/flight_stacks.md``.
"""

from __future__ import annotations

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.model.saturation import saturate, squared_speeds_from_wrench
from quadawc.strategies._allocation import UNCHANGED_TOLERANCE, UNSATURATED_MARGIN, finish_allocation, well_inside

__all__ = [
    "MIXER_THROTTLE",
    "MIXER_ROLL",
    "MIXER_PITCH",
    "MIXER_YAW",
    "PIDSUM_LIMIT",
    "PIDSUM_LIMIT_YAW",
    "BETAFLIGHT_WORK_SIZE",
    "BETAFLIGHT_UNALLOCATED_OFFSET",
    "UNCHANGED_TOLERANCE",
    "UNSATURATED_MARGIN",
    "nothing_to_normalise",
    "scale_range",
    "apply_mixer_adjustment",
    "apply_mix_to_motors",
    "mix_table",
    "betaflight_allocate",
    "betaflight_work",
]

# Columns of a mixer row, Betaflight's motorMixer_t field order.
MIXER_THROTTLE = 0
MIXER_ROLL = 1
MIXER_PITCH = 2
MIXER_YAW = 3

# Default PID sum limits, pidsum_limit 500 and pidsum_limit_yaw 400 (PIDSUM_LIMIT,
# PIDSUM_LIMIT_YAW in flight/pid.h), divided by PID_MIXER_SCALING = 1000 as mixTable does.
PIDSUM_LIMIT = 0.5
PIDSUM_LIMIT_YAW = 0.4

# Work array of betaflight_allocate: float64, flat, BETAFLIGHT_WORK_SIZE = 8 x 4 entries,
# used as 8 rows of 4:
#   0-3  mixer, one row per motor: [throttle, roll, pitch, yaw] coefficients
#   4    motor mix (roll/pitch/yaw part of each motor), scratch
#   5    unit wrench, scratch
#   6    unallocated wrench [T, tau1, tau2, tau3] (N, N m) after the call
#   7    M^-1 wrench, eq. (63)
_WORK_ROWS = 8
BETAFLIGHT_WORK_SIZE = _WORK_ROWS * 4
BETAFLIGHT_UNALLOCATED_OFFSET = 6 * 4
_MIXER_ROWS = 4
_MOTOR_MIX_ROW = 4
_UNIT_ROW = 5
_UNALLOCATED_ROW = 6
_PLAIN_ROW = 7


def betaflight_work() -> np.ndarray:
    """A zeroed work array for :func:`betaflight_allocate`, shape (:data:`BETAFLIGHT_WORK_SIZE`,)."""
    return np.zeros(BETAFLIGHT_WORK_SIZE)


@jit
def scale_range(x, source_from, source_to, destination_from, destination_to):
    """Linear map of ``x`` from [source_from, source_to] onto [destination_from, destination_to].

    Port of ``scaleRangef`` (``src/main/common/maths.c``); not clipped.
    """
    a = (destination_to - destination_from) * (x - source_from)
    b = source_to - source_from
    return a / b + destination_from


@jit
def apply_mixer_adjustment(motor_mix, motor_mix_min, motor_mix_max, motor_mix_range, throttle, airmode):
    """Normalise the motor mix in place and return the throttle that keeps it unclipped.

    Port of ``applyMixerAdjustment`` (``mixer.c``, legacy mixer; without the optional
    ``USE_AIRMODE_LPF`` throttle offset). With airmode off and ``throttle < 0.5`` the mix
    is scaled by ``scaleRangef(throttle, 0, 0.5, 0.5, 1) = 0.5 + throttle``; a range above
    1 divides it by the range as well. The throttle is constrained to
    ``[-min mix, 1 - max mix]`` of the normalised mix.

    Parameters
    ----------
    motor_mix : ndarray, shape (n,)
        Roll/pitch/yaw part of each motor; scaled in place.
    motor_mix_min, motor_mix_max, motor_mix_range : float
        min(mix, 0), max(mix, 0) and their difference, before scaling.
    throttle : float
        Throttle in [0, 1].
    airmode : bool or int
        Airmode on (non-zero) or off.

    Returns
    -------
    throttle : float
        The adjusted throttle.
    """
    airmode_transition_percent = 1.0
    if not airmode and throttle < 0.5:
        # Mix authority 0.5 at zero throttle and 1.0 from half throttle, "as airmode off
        # intended for things to work".
        airmode_transition_percent = scale_range(throttle, 0.0, 0.5, 0.5, 1.0)
    if motor_mix_range > 1.0:
        normalization_factor = airmode_transition_percent / motor_mix_range
    else:
        normalization_factor = airmode_transition_percent
    for i in range(motor_mix.shape[0]):
        motor_mix[i] *= normalization_factor
    normalized_min = motor_mix_min * normalization_factor
    normalized_max = motor_mix_max * normalization_factor
    return saturate(throttle, -normalized_min, 1.0 - normalized_max)


@jit
def apply_mix_to_motors(motor_mix, mixer, throttle, motor_out):
    """Motor outputs ``mix_i + throttle * t_i``, constrained to [0, 1], written into ``motor_out``.

    Port of ``applyMixToMotors`` (``mixer.c``) for normal, armed flight with the motor
    output range normalised to [0, 1] (no 3D mode, thrust linearisation, tricopter
    correction or failsafe handling).
    """
    for i in range(motor_out.shape[0]):
        motor_output = motor_mix[i] + throttle * mixer[i, MIXER_THROTTLE]
        motor_out[i] = saturate(motor_output, 0.0, 1.0)
    return motor_out


@jit
def mix_table(mixer, roll, pitch, yaw, throttle, airmode, pid_sum_limit, pid_sum_limit_yaw, motor_mix, motor_out):
    """Betaflight's mixer: motor outputs in [0, 1] for roll, pitch, yaw and throttle commands.

    Port of ``mixTable`` (``mixer.c``): throttle constrained to [0, 1] (as
    ``calculateThrottleAndCurrentMotorEndpoints`` leaves it); PID sums constrained to
    their limits; per-motor mix and its range; :func:`apply_mixer_adjustment`;
    :func:`apply_mix_to_motors`. Betaflight negates the yaw PID sum unless
    ``yaw_motors_reversed``, to match the yaw signs of its mixer tables; here the yaw
    column of ``mixer`` is taken as already carrying the sign of the yaw torque.

    Parameters
    ----------
    mixer : ndarray, shape (n, 4)
        Per-motor coefficients [throttle, roll, pitch, yaw].
    roll, pitch, yaw : float
        PID sums divided by PID_MIXER_SCALING (1000).
    throttle : float
        Throttle; constrained to [0, 1].
    airmode : bool or int
    pid_sum_limit, pid_sum_limit_yaw : float
        Limits of the roll/pitch and yaw commands (Betaflight: :data:`PIDSUM_LIMIT`,
        :data:`PIDSUM_LIMIT_YAW`).
    motor_mix : ndarray, shape (n,)
        Scratch; receives the normalised roll/pitch/yaw mix.
    motor_out : ndarray, shape (n,)
        Receives the motor outputs in [0, 1].

    Returns
    -------
    throttle : float
        The throttle after the airmode adjustment.
    """
    throttle = saturate(throttle, 0.0, 1.0)
    roll = saturate(roll, -pid_sum_limit, pid_sum_limit)
    pitch = saturate(pitch, -pid_sum_limit, pid_sum_limit)
    yaw = saturate(yaw, -pid_sum_limit_yaw, pid_sum_limit_yaw)
    motor_mix_max = 0.0
    motor_mix_min = 0.0
    for i in range(motor_mix.shape[0]):
        mix = roll * mixer[i, MIXER_ROLL] + pitch * mixer[i, MIXER_PITCH] + yaw * mixer[i, MIXER_YAW]
        if mix > motor_mix_max:
            motor_mix_max = mix
        elif mix < motor_mix_min:
            motor_mix_min = mix
        motor_mix[i] = mix
    motor_mix_range = motor_mix_max - motor_mix_min
    throttle = apply_mixer_adjustment(motor_mix, motor_mix_min, motor_mix_max, motor_mix_range, throttle, airmode)
    apply_mix_to_motors(motor_mix, mixer, throttle, motor_out)
    return throttle


@inline_jit
def nothing_to_normalise(vehicle, airmode, plain):
    """Whether :func:`mix_table` with airmode would change no motor, so that :func:`betaflight_allocate` returns ``plain``.

    ``plain`` holds eq. (63)'s squared speeds of the wrench. Betaflight's motor outputs
    are the same M^-1 wrench through its mixer, scaled to coefficients of +-1: equal to
    ``plain / w_max^2`` up to rounding, far below UNCHANGED_TOLERANCE. Where every
    ``plain[i]`` lies :data:`UNSATURATED_MARGIN` of w_max^2 inside [0, w_max^2], the
    throttle lies inside [0, 1], roll, pitch and yaw inside their limit 0.5 (one motor
    pair at full, the other off), the mix's range below 1, and with airmode neither the
    mix's normalisation (a factor of exactly 1) nor the throttle's constraint nor the
    motors' clip changes anything. Without airmode, a throttle below 0.5 scales the mix:
    False then.
    """
    return bool(airmode) and well_inside(plain, vehicle)


@jit
def betaflight_allocate(wrench, vehicle, airmode, work, out_squared):
    """Squared propeller speeds for a wrench, by Betaflight's mixer.

    Each column of M^-1 / w_max^2 (the map from a wrench component to the normalised
    motor thrusts ``u_i = q_i / w_max^2``) is scaled to a largest entry of 1, which gives
    Betaflight's quad-X coefficients (+-1), and the wrench component times that scale is
    the command: ``throttle = T / (4 k w_max^2)``, ``roll = tau1 / (4 k l w_max^2)``,
    ``pitch = tau2 / (4 k l w_max^2)``, ``yaw = tau3 / (4 b w_max^2)``. :func:`mix_table`
    runs with the PID sum limit 0.5 on all three axes (one motor pair at full, the other
    off: the largest torque the propellers can give), and ``q = u w_max^2``. Where that
    agrees with M^-1 wrench, eq. (63), to :data:`UNCHANGED_TOLERANCE` of ``w_max^2``,
    eq. (63)'s value is returned exactly; where :func:`nothing_to_normalise` shows that it
    would, without building the mixer (the same result, at a fraction of the cost).

    Parameters
    ----------
    wrench : ndarray, shape (4,)
        Desired [T, tau1, tau2, tau3] (N, N m, N m, N m).
    vehicle : VehicleParams
    airmode : bool or int
        Airmode on (non-zero) or off.
    work : ndarray, shape (n,), n >= BETAFLIGHT_WORK_SIZE
        Float64 scratch, 1-D and contiguous (see :func:`betaflight_work`).
    out_squared : ndarray, shape (4,)
        Receives the squared propeller speeds ((rad/s)^2), each in [0, w_max^2].

    Returns
    -------
    unallocated : ndarray, shape (4,)
        Desired minus achieved wrench (N, N m); a view of
        ``work[BETAFLIGHT_UNALLOCATED_OFFSET:BETAFLIGHT_UNALLOCATED_OFFSET + 4]``,
        overwritten by the next call. Betaflight itself feeds no such signal back.
    """
    w2 = vehicle.max_squared_speed
    rows = work[0:BETAFLIGHT_WORK_SIZE].reshape((_WORK_ROWS, 4))
    mixer = rows[0:_MIXER_ROWS]
    motor_mix = rows[_MOTOR_MIX_ROW]
    unit = rows[_UNIT_ROW]
    unallocated = rows[_UNALLOCATED_ROW]
    plain = rows[_PLAIN_ROW]
    squared_speeds_from_wrench(wrench, vehicle, plain)
    if nothing_to_normalise(vehicle, airmode, plain):  # the result, without the mixer
        for i in range(4):
            out_squared[i] = plain[i]
        return finish_allocation(out_squared, plain, w2, wrench, vehicle, unallocated)

    # Wrench [T, tau1, tau2, tau3] and motorMixer_t [throttle, roll, pitch, yaw] share
    # their order; the commands wait in the unallocated row until the mix is built.
    for component in range(4):
        for c in range(4):
            unit[c] = 0.0
        unit[component] = 1.0
        squared_speeds_from_wrench(unit, vehicle, motor_mix)
        peak = 0.0
        for i in range(4):
            if abs(motor_mix[i]) > peak:
                peak = abs(motor_mix[i])
        for i in range(_MIXER_ROWS):
            mixer[i, component] = motor_mix[i] / peak
        unallocated[component] = wrench[component] * (peak / w2)
    throttle = unallocated[MIXER_THROTTLE]
    roll = unallocated[MIXER_ROLL]
    pitch = unallocated[MIXER_PITCH]
    yaw = unallocated[MIXER_YAW]

    # PIDSUM_LIMIT on yaw too (Betaflight's default yaw limit is 0.4): the full yaw torque
    # of the propellers stays available, so a feasible wrench passes unchanged.
    mix_table(mixer, roll, pitch, yaw, throttle, airmode, PIDSUM_LIMIT, PIDSUM_LIMIT, motor_mix, out_squared)
    for i in range(4):
        out_squared[i] *= w2
    return finish_allocation(out_squared, plain, w2, wrench, vehicle, unallocated)
