"""PX4's sequential desaturation (multicopter control allocation), on quadawc's quadrotor.

A port of ``ControlAllocationSequentialDesaturation`` from PX4/PX4-Autopilot,
``src/modules/control_allocator/ControlAllocation/ControlAllocationSequentialDesaturation.cpp``
(functions ``allocate``, ``desaturateActuators``, ``computeDesaturationGain``,
``mixAirmodeDisabled``, ``mixAirmodeRP``, ``mixAirmodeRPY``, ``mixYaw``), with the mix
normalisation of ``ControlAllocation::updateControlAllocationScaleFromMix``
(``ControlAllocation.cpp``) and ``ControlAllocationPseudoInverse::normalizeControlAllocationMatrix``
(``ControlAllocationPseudoInverse.cpp``), and the output clip of
``ControlAllocation::clipActuatorSetpoint``. The function names follow PX4's earlier
``MultirotorMixer`` (``src/lib/mixer/MultirotorMixer/MultirotorMixer.cpp``), which ran the
same algorithm before the control allocator replaced it.

Conventions are PX4's: the control vector has the six axes ``[ROLL, PITCH, YAW, THRUST_X,
THRUST_Y, THRUST_Z]`` (body frame, z down, so upward thrust is a negative ``THRUST_Z``);
the mix matrix ``mix`` (the normalised pseudo-inverse of the effectiveness matrix) has
shape (number of actuators, 6) and maps controls to actuator setpoints,
``u = mix @ control``; actuators are bounded by ``actuator_min <= u <= actuator_max``
(PX4's defaults, 0 and 1). Actuator and control trims are zero, as they are for
multicopter motors (PX4's ``_actuator_trim`` and ``_control_trim`` matter only for servos
and tilt rotors).

The functions take any number of actuators n (PX4's unit test uses its 16), write into
the arrays they are given and return nothing (the gain excepted); they allocate nothing,
so that the compiled closed loop can call them every step.

:func:`px4_allocate` is the quadawc-facing wrapper: a wrench [T, tau1, tau2, tau3] in,
squared propeller speeds out. See ``docs/flight_stacks.md``.
"""

from __future__ import annotations

import numpy as np

from quadawc._jit import by_vehicle, inline_jit, jit
from quadawc.model.rotors import MAX_ROTORS
from quadawc.model.saturation import rotor_limit, rotor_slots, squared_speeds_from_wrench
from quadawc.strategies._allocation import UNCHANGED_TOLERANCE, UNSATURATED_MARGIN, finish_allocation, well_inside

__all__ = [
    "ROLL",
    "PITCH",
    "YAW",
    "THRUST_X",
    "THRUST_Y",
    "THRUST_Z",
    "NUM_AXES",
    "AIRMODE_DISABLED",
    "AIRMODE_ROLL_PITCH",
    "AIRMODE_ROLL_PITCH_YAW",
    "YAW_MARGIN",
    "PX4_WORK_SIZE",
    "PX4_UNALLOCATED_OFFSET",
    "UNCHANGED_TOLERANCE",
    "UNSATURATED_MARGIN",
    "nothing_to_desaturate",
    "compute_desaturation_gain",
    "minimize_saturation",
    "mix_airmode_disabled",
    "mix_airmode_rp",
    "mix_airmode_rpy",
    "mix_yaw",
    "sequential_desaturation",
    "clip_actuator_setpoint",
    "control_allocation_scale",
    "normalize_control_allocation_matrix",
    "px4_allocate",
    "px4_work",
]

# ControlAllocation::ControlAxis.
ROLL = 0
PITCH = 1
YAW = 2
THRUST_X = 3
THRUST_Y = 4
THRUST_Z = 5
NUM_AXES = 6

# MC_AIRMODE values; any other value falls back to "disabled", as PX4's switch does.
AIRMODE_DISABLED = 0
AIRMODE_ROLL_PITCH = 1
AIRMODE_ROLL_PITCH_YAW = 2

# computeDesaturationGain: actuators whose entry in the desaturation direction is below
# this are not used to desaturate ("weak effectiveness", avoids large gains).
MIN_DESATURATION_EFFECTIVENESS = 0.2
# mixYaw: the actuator maximum is lifted by 15 % of the range while yaw is desaturated,
# so that some yaw remains at full thrust (thrust is then reduced to make room).
YAW_MARGIN = 0.15
# normalizeControlAllocationMatrix: smaller mix entries are set to zero.
SMALL_MIX_ENTRY = 1e-3
# normalizeRPY threshold for counting a non-zero roll/pitch entry.
NONZERO_TORQUE_ENTRY = 1e-3
# FLT_EPSILON of C's float, as PX4 uses it.
FLT_EPSILON = 1.1920928955078125e-07

# Work array of px4_allocate: float64, flat, PX4_WORK_SIZE entries, for n <= MAX_ROTORS
# actuators (the vehicle's rotor_slots: 4 for the quad-X):
#   0-47     mix matrix (n motors x 6 axes, row by row), normalised
#   48-53    control setpoint (6 axes), normalised
#   54-59    control allocation scale (6 axes)
#   60-67    actuator setpoint u (n)
#   68-75    actuator minimum (n)
#   76-83    actuator maximum (n)
#   84-91    desaturation direction (n), scratch
#   92-99    lifted actuator maximum of mixYaw (n), scratch
#   100-103  unallocated wrench [T, tau1, tau2, tau3] (N, N m) after the call
#   104-111  M^-1 wrench, eq. (63) (n)
_CONTROL = MAX_ROTORS * NUM_AXES
_SCALE = _CONTROL + NUM_AXES
_ACTUATOR = _SCALE + NUM_AXES
_MIN = _ACTUATOR + MAX_ROTORS
_MAX = _MIN + MAX_ROTORS
_DIRECTION = _MAX + MAX_ROTORS
_LIFTED_MAX = _DIRECTION + MAX_ROTORS
PX4_UNALLOCATED_OFFSET = _LIFTED_MAX + MAX_ROTORS
_PLAIN = PX4_UNALLOCATED_OFFSET + 4
PX4_WORK_SIZE = _PLAIN + MAX_ROTORS


def px4_work() -> np.ndarray:
    """A zeroed work array for :func:`px4_allocate`, shape (:data:`PX4_WORK_SIZE`,)."""
    return np.zeros(PX4_WORK_SIZE)


# --------------------------------------------------------------------------- core
# The two leaves (gain, column copy) are inlined into their callers; the rest are calls,
# which the compiled allocator runs faster than a fully inlined body (benchmarks/README.md).
@inline_jit
def compute_desaturation_gain(desaturation_vector, actuator_sp, actuator_min, actuator_max):
    """Gain k that, added as ``k * desaturation_vector``, removes the largest saturation.

    Port of ``ControlAllocationSequentialDesaturation::computeDesaturationGain``. For each
    actuator with ``|d_i| >= 0.2`` below its minimum or above its maximum,
    ``k_i = (limit_i - u_i) / d_i``; the gain is (most negative k, or 0) + (most positive
    k, or 0). When saturations lie on both sides this splits the difference.

    Parameters
    ----------
    desaturation_vector, actuator_sp, actuator_min, actuator_max : ndarray, shape (n,)
        Direction d (a column of the mix matrix), setpoint u and bounds.

    Returns
    -------
    gain : float
        Zero when no usable actuator is saturated.
    """
    k_min = 0.0
    k_max = 0.0
    for i in range(actuator_sp.shape[0]):
        d = desaturation_vector[i]
        # Do not use an actuator with weak effectiveness (large desaturation gains).
        if abs(d) < MIN_DESATURATION_EFFECTIVENESS:
            continue
        if actuator_sp[i] < actuator_min[i]:
            k = (actuator_min[i] - actuator_sp[i]) / d
            if k < k_min:
                k_min = k
            if k > k_max:
                k_max = k
        if actuator_sp[i] > actuator_max[i]:
            k = (actuator_max[i] - actuator_sp[i]) / d
            if k < k_min:
                k_min = k
            if k > k_max:
                k_max = k
    # Reduce the saturation as much as possible.
    return k_min + k_max


@jit
def minimize_saturation(desaturation_vector, actuator_sp, actuator_min, actuator_max, increase_only):
    """Desaturate ``actuator_sp`` in place along one direction: u += k d, then u += 0.5 k' d.

    Port of ``ControlAllocationSequentialDesaturation::desaturateActuators`` (PX4's older
    ``MultirotorMixer::minimize_saturation``). The second, halved step balances the
    saturations when ``max(u) - min(u)`` exceeds the actuator range.

    Parameters
    ----------
    desaturation_vector, actuator_sp, actuator_min, actuator_max : ndarray, shape (n,)
        As in :func:`compute_desaturation_gain`; ``actuator_sp`` is overwritten.
    increase_only : bool
        Return unchanged when the first gain is negative. Along PX4's ``THRUST_Z`` column,
        whose entries are negative (z down), a positive gain lowers the thrust: this is
        "reduce thrust only" (``reduce_only`` of the older mixer, which had thrust up).
    """
    gain = compute_desaturation_gain(desaturation_vector, actuator_sp, actuator_min, actuator_max)
    if increase_only and gain < 0.0:
        return
    for i in range(actuator_sp.shape[0]):
        actuator_sp[i] += gain * desaturation_vector[i]
    gain = 0.5 * compute_desaturation_gain(desaturation_vector, actuator_sp, actuator_min, actuator_max)
    for i in range(actuator_sp.shape[0]):
        actuator_sp[i] += gain * desaturation_vector[i]


@inline_jit
def _column(mix, axis, out):
    """Copy column ``axis`` of ``mix`` into ``out`` (PX4 builds these as ActuatorVectors)."""
    for i in range(out.shape[0]):
        out[i] = mix[i, axis]


@jit
def _mix_controls(mix, control_sp, include_yaw, actuator_sp):
    """u = mix @ control_sp, summed axis by axis in PX4's order; yaw left out unless asked."""
    for i in range(actuator_sp.shape[0]):
        value = 0.0
        for axis in range(NUM_AXES):
            if axis == YAW and not include_yaw:
                continue
            value += mix[i, axis] * control_sp[axis]
        actuator_sp[i] = value


@jit
def mix_yaw(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max):
    """Add yaw to ``actuator_sp`` and give yaw up first; thrust may be reduced, never raised.

    Port of ``ControlAllocationSequentialDesaturation::mixYaw``: add the yaw column times
    the yaw setpoint; desaturate along yaw with the actuator maximum lifted by 15 % of the
    range (``YAW_MARGIN``: some yaw stays available at full thrust); then, with the
    maximum restored, desaturate along thrust, reducing it only. Roll and pitch are not
    touched.

    Parameters
    ----------
    mix : ndarray, shape (n, 6)
    control_sp : ndarray, shape (6,)
    actuator_min, actuator_max : ndarray, shape (n,)
    actuator_sp : ndarray, shape (n,)
        The roll/pitch/thrust mix on entry; overwritten.
    direction, lifted_max : ndarray, shape (n,)
        Scratch.
    """
    n = actuator_sp.shape[0]
    for i in range(n):
        actuator_sp[i] += mix[i, YAW] * control_sp[YAW]
    # Change yaw acceleration to unsaturate the outputs if needed (do not change
    # roll/pitch), and allow some yaw response at maximum thrust. PX4 lifts _actuator_max
    # in place and restores it; a separate vector does the same without the round trip.
    for i in range(n):
        lifted_max[i] = actuator_max[i] + (actuator_max[i] - actuator_min[i]) * YAW_MARGIN
    _column(mix, YAW, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, lifted_max, False)
    # Reduce thrust only.
    _column(mix, THRUST_Z, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, True)


@jit
def mix_airmode_disabled(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max):
    """Airmode disabled (MC_AIRMODE 0): thrust is never raised to desaturate.

    Port of ``ControlAllocationSequentialDesaturation::mixAirmodeDisabled``: mix roll,
    pitch and thrust; desaturate along thrust reducing it only; then along roll, then
    along pitch (their demand is cut); then :func:`mix_yaw`.

    Parameters
    ----------
    mix : ndarray, shape (n, 6)
    control_sp : ndarray, shape (6,)
    actuator_min, actuator_max : ndarray, shape (n,)
    actuator_sp : ndarray, shape (n,)
        Receives the actuator setpoint (not clipped; see :func:`clip_actuator_setpoint`).
    direction, lifted_max : ndarray, shape (n,)
        Scratch.
    """
    _mix_controls(mix, control_sp, False, actuator_sp)
    # Only reduce thrust.
    _column(mix, THRUST_Z, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, True)
    # Reduce roll/pitch acceleration if needed to unsaturate.
    _column(mix, ROLL, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, False)
    _column(mix, PITCH, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, False)
    # Mix yaw independently.
    mix_yaw(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max)


@jit
def mix_airmode_rp(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max):
    """Airmode for roll and pitch (MC_AIRMODE 1): thrust moves both ways for roll/pitch, not for yaw.

    Port of ``ControlAllocationSequentialDesaturation::mixAirmodeRP``: mix roll, pitch and
    thrust; desaturate along thrust in both directions; then :func:`mix_yaw`. Arguments as
    in :func:`mix_airmode_disabled`.
    """
    _mix_controls(mix, control_sp, False, actuator_sp)
    _column(mix, THRUST_Z, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, False)
    # Mix yaw independently.
    mix_yaw(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max)


@jit
def mix_airmode_rpy(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction):
    """Airmode for roll, pitch and yaw (MC_AIRMODE 2): thrust moves both ways for all axes.

    Port of ``ControlAllocationSequentialDesaturation::mixAirmodeRPY``: mix all axes;
    desaturate along thrust (both directions); then along yaw, so that roll and pitch keep
    priority over yaw when both bounds are exceeded. Arguments as in
    :func:`mix_airmode_disabled` (no lifted maximum is needed).
    """
    _mix_controls(mix, control_sp, True, actuator_sp)
    _column(mix, THRUST_Z, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, False)
    # Unsaturate yaw (in case upper and lower bounds are exceeded).
    _column(mix, YAW, direction)
    minimize_saturation(direction, actuator_sp, actuator_min, actuator_max, False)


@jit
def sequential_desaturation(mix, control_sp, actuator_min, actuator_max, airmode, actuator_sp, direction, lifted_max):
    """Actuator setpoint for ``control_sp`` with the airmode's desaturation (not clipped).

    Port of ``ControlAllocationSequentialDesaturation::allocate``: ``airmode`` 1 and 2 pick
    :func:`mix_airmode_rp` and :func:`mix_airmode_rpy`; any other value
    :func:`mix_airmode_disabled` (PX4's ``default:`` branch). Arguments as in
    :func:`mix_airmode_disabled`.
    """
    if airmode == AIRMODE_ROLL_PITCH:
        mix_airmode_rp(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max)
    elif airmode == AIRMODE_ROLL_PITCH_YAW:
        mix_airmode_rpy(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction)
    else:
        mix_airmode_disabled(mix, control_sp, actuator_min, actuator_max, actuator_sp, direction, lifted_max)


@jit
def clip_actuator_setpoint(actuator_sp, actuator_min, actuator_max):
    """Clip ``actuator_sp`` in place to its bounds, port of ``ControlAllocation::clipActuatorSetpoint``.

    An actuator whose maximum lies below its minimum goes to its trim, zero here.
    """
    for i in range(actuator_sp.shape[0]):
        if actuator_max[i] < actuator_min[i]:
            actuator_sp[i] = 0.0
        elif actuator_sp[i] < actuator_min[i]:
            actuator_sp[i] = actuator_min[i]
        elif actuator_sp[i] > actuator_max[i]:
            actuator_sp[i] = actuator_max[i]


# ------------------------------------------------------------------ normalisation
@jit
def control_allocation_scale(mix, normalize_rpy, scale):
    """Per-axis scale of the (not yet normalised) mix matrix, written into ``scale`` (6,).

    Port of ``ControlAllocation::updateControlAllocationScaleFromMix``. With
    ``normalize_rpy`` (what PX4's rotor effectiveness asks for), roll and pitch share the
    scale ``max(sqrt(|col|^2 / (nonzero / 2)))`` and yaw is scaled by its column's maximum;
    each thrust axis is scaled by the mean absolute non-zero entry of its column (x and y
    fall back to z's scale when empty). The normalised control is ``control * scale``.
    """
    n = mix.shape[0]
    if normalize_rpy:
        nonzero_roll = 0
        nonzero_pitch = 0
        roll_norm_squared = 0.0
        pitch_norm_squared = 0.0
        for i in range(n):
            if abs(mix[i, ROLL]) > NONZERO_TORQUE_ENTRY:
                nonzero_roll += 1
            if abs(mix[i, PITCH]) > NONZERO_TORQUE_ENTRY:
                nonzero_pitch += 1
            roll_norm_squared += mix[i, ROLL] * mix[i, ROLL]
            pitch_norm_squared += mix[i, PITCH] * mix[i, PITCH]
        roll_norm_scale = 1.0
        if nonzero_roll > 0:
            roll_norm_scale = np.sqrt(roll_norm_squared / (nonzero_roll / 2.0))
        pitch_norm_scale = 1.0
        if nonzero_pitch > 0:
            pitch_norm_scale = np.sqrt(pitch_norm_squared / (nonzero_pitch / 2.0))
        scale[ROLL] = max(roll_norm_scale, pitch_norm_scale)
        scale[PITCH] = scale[ROLL]
        yaw_max = mix[0, YAW]
        for i in range(1, n):
            if mix[i, YAW] > yaw_max:
                yaw_max = mix[i, YAW]
        scale[YAW] = yaw_max
    else:
        scale[ROLL] = 1.0
        scale[PITCH] = 1.0
        scale[YAW] = 1.0
    scale[THRUST_Z] = 1.0
    for axis_index in range(2, -1, -1):
        nonzero_thrust = 0
        norm_sum = 0.0
        for i in range(n):
            norm = abs(mix[i, THRUST_X + axis_index])
            norm_sum += norm
            if norm > FLT_EPSILON:
                nonzero_thrust += 1
        if nonzero_thrust > 0:
            scale[THRUST_X + axis_index] = norm_sum / nonzero_thrust
        else:
            scale[THRUST_X + axis_index] = scale[THRUST_Z]


@jit
def normalize_control_allocation_matrix(mix, scale):
    """Divide the mix columns by ``scale`` and zero entries below 1e-3, in place.

    Port of ``ControlAllocationPseudoInverse::normalizeControlAllocationMatrix``.
    """
    n = mix.shape[0]
    if scale[ROLL] > FLT_EPSILON:
        for i in range(n):
            mix[i, ROLL] /= scale[ROLL]
            mix[i, PITCH] /= scale[PITCH]
    if scale[YAW] > FLT_EPSILON:
        for i in range(n):
            mix[i, YAW] /= scale[YAW]
    if scale[THRUST_X] > FLT_EPSILON:
        for i in range(n):
            mix[i, THRUST_X] /= scale[THRUST_X]
            mix[i, THRUST_Y] /= scale[THRUST_Y]
            mix[i, THRUST_Z] /= scale[THRUST_Z]
    # Set all the small elements to 0 to avoid issues in the allocation algorithms.
    for i in range(n):
        for j in range(NUM_AXES):
            if abs(mix[i, j]) < SMALL_MIX_ENTRY:
                mix[i, j] = 0.0


# ------------------------------------------------------------------------ wrapper
@inline_jit
def _allocator_inverse_quad(wrench, vehicle, out):
    """The inverse of the effectiveness PX4's allocator mixes with, of ``wrench``, into ``out``: eq. (63);
    for a layout, without its failed rotors (``aware_allocation``)."""
    return squared_speeds_from_wrench(wrench, vehicle, out)


@inline_jit
def _allocator_inverse_rotors(wrench, vehicle, out):
    a = vehicle.aware_allocation
    for i in range(out.shape[0]):
        out[i] = a[4 * i] * wrench[0] + a[4 * i + 1] * wrench[1] + a[4 * i + 2] * wrench[2] + a[4 * i + 3] * wrench[3]
    return out


allocator_inverse = by_vehicle(_allocator_inverse_quad, _allocator_inverse_rotors)


@inline_jit
def _nothing_to_desaturate_quad(wrench, vehicle, airmode, plain, no_yaw_wrench, no_yaw):
    """Whether the sequential desaturation would change no actuator, so that :func:`px4_allocate` returns ``plain``.

    ``plain`` holds eq. (63)'s squared speeds of ``wrench``. PX4's actuator setpoint is
    the same M^-1 wrench through the normalised mix, which for the quad-X has no entry
    that the normalisation zeroes (roll and pitch +-sqrt(2)/2, yaw +-1, thrust -1): it
    equals ``plain / w_max^2`` up to rounding, far below UNCHANGED_TOLERANCE. If every
    ``plain[i]`` lies :data:`UNSATURATED_MARGIN` of w_max^2 inside [0, w_max^2], no actuator
    is saturated, every desaturation gain is zero and the clip changes nothing. Airmodes 0
    and 1 desaturate roll, pitch and thrust before yaw is mixed in, so their yaw-free
    speeds (into ``no_yaw``; ``no_yaw_wrench`` a scratch of 4) must lie inside too.
    """
    if not well_inside(plain, vehicle):
        return False
    if airmode == AIRMODE_ROLL_PITCH_YAW:
        return True
    no_yaw_wrench[0] = wrench[0]
    no_yaw_wrench[1] = wrench[1]
    no_yaw_wrench[2] = wrench[2]
    no_yaw_wrench[3] = 0.0
    squared_speeds_from_wrench(no_yaw_wrench, vehicle, no_yaw)
    return well_inside(no_yaw, vehicle)


@inline_jit
def _nothing_to_desaturate_rotors(wrench, vehicle, airmode, plain, no_yaw_wrench, no_yaw):
    """False: a layout's normalised mix may have entries that the normalisation zeroes
    (below 1e-3), and a failed rotor is left out of it, so its allocator always runs."""
    return False


nothing_to_desaturate = by_vehicle(_nothing_to_desaturate_quad, _nothing_to_desaturate_rotors)


@jit
def px4_allocate(wrench, vehicle, airmode, work, out_squared):
    """Squared propeller speeds for a wrench, by PX4's sequential desaturation.

    The actuators are the normalised motor thrusts ``u_i = q_i / w_max^2`` in [0, 1]. The
    effectiveness of ``u`` is the mixer M times ``w_max^2``; its inverse, in PX4's axes
    (``THRUST_Z = -T``), is normalised as PX4 normalises a multicopter's
    (:func:`control_allocation_scale`, :func:`normalize_control_allocation_matrix`: roll
    and pitch entries +-sqrt(2)/2, yaw +-1, thrust -1), and the wrench is scaled to the
    matching normalised controls. :func:`sequential_desaturation` runs the airmode, the
    setpoint is clipped to [0, 1] (PX4's output stage) and ``q = u w_max^2``. Where that
    agrees with M^-1 wrench, eq. (63), to :data:`UNCHANGED_TOLERANCE` of ``w_max^2`` (the
    allocator changed nothing; the two differ only by rounding), eq. (63)'s value is
    returned exactly, so that an unsaturated flight is the same under every strategy.
    Where :func:`nothing_to_desaturate` shows that it would change nothing, eq. (63)'s value
    is returned without building the mix (the same result, at a fraction of the cost).

    Parameters
    ----------
    wrench : ndarray, shape (4,)
        Desired [T, tau1, tau2, tau3] (N, N m, N m, N m).
    vehicle : VehicleParams or RotorParams
        The quad-X, or any rotor layout (:func:`quadawc.model.saturation.rotor_slots` actuators;
        a failed rotor's effectiveness left out, a limited one bounded, as PX4 handles a motor failure).
    airmode : int
        MC_AIRMODE: 0 disabled, 1 roll/pitch, 2 roll/pitch/yaw (others: disabled).
    work : ndarray, shape (n,), n >= PX4_WORK_SIZE
        Float64 scratch, 1-D and contiguous (see :func:`px4_work`); no state is kept
        between calls.
    out_squared : ndarray, shape (rotor slots,)
        Receives the squared propeller speeds ((rad/s)^2), each in [0, its rotor's limit].

    Returns
    -------
    unallocated : ndarray, shape (4,)
        Desired minus achieved wrench, [T, tau1, tau2, tau3] (N, N m); a view of
        ``work[PX4_UNALLOCATED_OFFSET:PX4_UNALLOCATED_OFFSET + 4]``, overwritten by the
        next call. PX4 publishes the same difference (in normalised units, thrust along
        z) as ``control_allocator_status.unallocated_torque/thrust``; its rate controller
        stops integrating the rate error of axis i upwards while the unallocated torque
        of that axis is positive and downwards while it is negative.
    """
    w2 = vehicle.max_squared_speed
    n = rotor_slots(vehicle)
    mix = work[0:n * NUM_AXES].reshape((n, NUM_AXES))
    control_sp = work[_CONTROL:_CONTROL + NUM_AXES]
    scale = work[_SCALE:_SCALE + NUM_AXES]
    actuator_sp = work[_ACTUATOR:_ACTUATOR + n]
    actuator_min = work[_MIN:_MIN + n]
    actuator_max = work[_MAX:_MAX + n]
    direction = work[_DIRECTION:_DIRECTION + n]
    lifted_max = work[_LIFTED_MAX:_LIFTED_MAX + n]
    unallocated = work[PX4_UNALLOCATED_OFFSET:PX4_UNALLOCATED_OFFSET + 4]
    plain = work[_PLAIN:_PLAIN + n]
    squared_speeds_from_wrench(wrench, vehicle, plain)
    if nothing_to_desaturate(wrench, vehicle, airmode, plain, unallocated, direction):  # the result, without the mix
        for i in range(n):
            out_squared[i] = plain[i]
        return finish_allocation(out_squared, plain, w2, wrench, vehicle, unallocated)

    # Mix of the normalised actuators: the columns of M^-1 / w_max^2, in PX4's axes; without
    # the rotors that have failed (PX4's CA_FAILURE_MODE: the allocator drops a failed motor).
    for i in range(n):
        for j in range(NUM_AXES):
            mix[i, j] = 0.0
    for component in range(4):
        for c in range(4):
            unallocated[c] = 0.0
        unallocated[component] = 1.0
        allocator_inverse(unallocated, vehicle, direction)
        if component == 0:
            axis = THRUST_Z
            sign = -1.0  # T is up, THRUST_Z down
        else:
            axis = component - 1  # tau1, tau2, tau3 -> ROLL, PITCH, YAW
            sign = 1.0
        for i in range(n):
            mix[i, axis] = sign * direction[i] / w2
    control_allocation_scale(mix, True, scale)
    normalize_control_allocation_matrix(mix, scale)

    control_sp[ROLL] = wrench[1] * scale[ROLL]
    control_sp[PITCH] = wrench[2] * scale[PITCH]
    control_sp[YAW] = wrench[3] * scale[YAW]
    control_sp[THRUST_X] = 0.0
    control_sp[THRUST_Y] = 0.0
    control_sp[THRUST_Z] = -wrench[0] * scale[THRUST_Z]
    for i in range(n):
        actuator_min[i] = 0.0
        actuator_max[i] = rotor_limit(vehicle, i) / w2  # 1, less for a limited rotor

    sequential_desaturation(mix, control_sp, actuator_min, actuator_max, airmode, actuator_sp, direction, lifted_max)
    clip_actuator_setpoint(actuator_sp, actuator_min, actuator_max)
    for i in range(n):
        out_squared[i] = actuator_sp[i] * w2
    return finish_allocation(out_squared, plain, w2, wrench, vehicle, unallocated)
