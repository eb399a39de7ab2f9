"""PX4 sequential desaturation and Betaflight mixer baselines (quadawc.strategies).

Reference values: PX4's own unit test (ControlAllocationSequentialDesaturationTest.cpp)
with its effectiveness matrix, inputs and expectations; PX4's normalised quad-X matrix
from its mixer prototype (mixer_multirotor.py); hand-worked desaturation steps; and
Betaflight's quad-X mixer table (mixer_init.c) with hand-worked mixTable cases.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Vehicle
from quadawc.model.saturation import squared_speeds_from_wrench
from quadawc.strategies.betaflight import (
    BETAFLIGHT_UNALLOCATED_OFFSET,
    BETAFLIGHT_WORK_SIZE,
    PIDSUM_LIMIT,
    PIDSUM_LIMIT_YAW,
    betaflight_allocate,
    betaflight_work,
    mix_table,
    scale_range,
)
from quadawc.strategies.px4 import (
    PITCH,
    PX4_UNALLOCATED_OFFSET,
    PX4_WORK_SIZE,
    ROLL,
    THRUST_Z,
    YAW,
    compute_desaturation_gain,
    control_allocation_scale,
    minimize_saturation,
    normalize_control_allocation_matrix,
    px4_allocate,
    px4_work,
    sequential_desaturation,
)

VEHICLE = Vehicle()
PARAMS = VEHICLE.params()
W2 = PARAMS.max_squared_speed
K = VEHICLE.thrust_coefficient
KL = K * VEHICLE.arm_length_m
B = VEHICLE.drag_coefficient
# Sign patterns of the quadawc mixer rows (eq. (64)): motor i's share of roll, pitch, yaw.
ROLL_SIGNS = np.array([1.0, -1.0, -1.0, 1.0])
PITCH_SIGNS = np.array([1.0, 1.0, -1.0, -1.0])
YAW_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])


def wrench_of(fractions):
    """Wrench [T, tau1, tau2, tau3] of the normalised motor thrusts u = q / w_max^2."""
    return VEHICLE.mixer @ (np.asarray(fractions, dtype=float) * W2)


def px4(wrench, airmode):
    squared = np.zeros(4)
    unallocated = px4_allocate(np.asarray(wrench, dtype=float), PARAMS, airmode, px4_work(), squared)
    return squared, np.array(unallocated)


def betaflight(wrench, airmode):
    squared = np.zeros(4)
    unallocated = betaflight_allocate(np.asarray(wrench, dtype=float), PARAMS, airmode, betaflight_work(), squared)
    return squared, np.array(unallocated)


# ============================================================ PX4's own unit test
# ControlAllocationSequentialDesaturationTest.cpp: make_quad_x_geometry (rotors at
# (+-1, +-1, 0), axis (0, 0, -1), thrust_coef 1, moment_ratio +-0.05), effectiveness by
# ActuatorEffectivenessRotors::computeEffectivenessMatrix, 16 actuators, pseudo-inverse
# mix without updating the normalisation scale, actuators in [0, 1], MC_AIRMODE unset (0).
NUM_ACTUATORS = 16
MOTOR_COUNT = 4


def px4_test_effectiveness():
    positions = [(1.0, 1.0, 0.0), (-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (-1.0, 1.0, 0.0)]
    moment_ratios = [0.05, 0.05, -0.05, -0.05]
    axis = np.array([0.0, 0.0, -1.0])
    thrust_coef = 1.0
    effectiveness = np.zeros((6, NUM_ACTUATORS))
    for i, (position, moment_ratio) in enumerate(zip(positions, moment_ratios)):
        thrust = thrust_coef * axis
        moment = thrust_coef * np.cross(position, axis) - thrust_coef * moment_ratio * axis
        effectiveness[0:3, i] = moment
        effectiveness[3:6, i] = thrust
    return effectiveness


def px4_test_mix():
    mix = np.ascontiguousarray(np.linalg.pinv(px4_test_effectiveness()))
    # UPDATE_NORMALIZATION_SCALE false: the scale stays at its initial 1.
    normalize_control_allocation_matrix(mix, np.ones(6))
    return mix


def px4_test_allocate(control, airmode=0):
    actuator_sp = np.zeros(NUM_ACTUATORS)
    sequential_desaturation(
        px4_test_mix(),
        np.asarray(control, dtype=float),
        np.zeros(NUM_ACTUATORS),
        np.ones(NUM_ACTUATORS),
        airmode,
        actuator_sp,
        np.zeros(NUM_ACTUATORS),
        np.zeros(NUM_ACTUATORS),
    )
    return actuator_sp


def control(roll=0.0, pitch=0.0, yaw=0.0, thrust_z=0.0):
    return [roll, pitch, yaw, 0.0, 0.0, thrust_z]


def _px4_cases():
    cases = []
    # AirmodeDisabledOnlyYaw: yaw alone at zero thrust allocates nothing (EXPECT_EQ).
    cases.append(("AirmodeDisabledOnlyYaw", control(yaw=1.0), [0.0, 0.0, 0.0, 0.0]))
    # AirmodeDisabledThrustZ.
    thrust_z_total = -0.75
    per_motor = -thrust_z_total / MOTOR_COUNT
    cases.append(("AirmodeDisabledThrustZ", control(thrust_z=thrust_z_total), [per_motor] * 4))
    # AirmodeDisabledThrustAndYaw: yaw 0.02, yaw effectiveness factor 5, not saturated.
    yaw_diff = 0.02 * 5.0
    cases.append(
        (
            "AirmodeDisabledThrustAndYaw",
            control(yaw=0.02, thrust_z=thrust_z_total),
            [per_motor + yaw_diff] * 2 + [per_motor - yaw_diff] * 2,
        )
    )
    # AirmodeDisabledThrustAndSaturatedYaw: two motors carry all of the thrust.
    cases.append(
        (
            "AirmodeDisabledThrustAndSaturatedYaw",
            control(yaw=0.25, thrust_z=thrust_z_total),
            [-thrust_z_total / 2] * 2 + [0.0] * 2,
        )
    )
    # AirmodeDisabledThrustAndPitch: pitch 0.1, not saturated.
    pitch_diff = 0.1 / MOTOR_COUNT
    high, low = per_motor + pitch_diff, per_motor - pitch_diff
    cases.append(("AirmodeDisabledThrustAndPitch", control(pitch=0.1, thrust_z=thrust_z_total), [high, low, high, low]))
    # AirmodeDisabledReducedThrustAndYaw: thrust reduced by the hard-coded 0.15 yaw margin.
    desired_per_motor, yaw_margin = 0.8, 0.15
    yaw_diff = 1.0 + yaw_margin - desired_per_motor
    high = desired_per_motor + yaw_diff - yaw_margin
    low = desired_per_motor - yaw_diff - yaw_margin
    cases.append(
        (
            "AirmodeDisabledReducedThrustAndYaw",
            control(yaw=1.0, thrust_z=-desired_per_motor * MOTOR_COUNT),
            [high, high, low, low],
        )
    )
    # AirmodeDisabledReducedThrustAndPitch: pitch 2 saturates, thrust is reduced.
    thrust_z_total = -0.75 * 4.0
    overage = -thrust_z_total / MOTOR_COUNT + 2.0 / MOTOR_COUNT - 1.0
    assert overage > 0.0
    high = -thrust_z_total / MOTOR_COUNT + 2.0 / MOTOR_COUNT - overage
    low = -thrust_z_total / MOTOR_COUNT - 2.0 / MOTOR_COUNT - overage
    cases.append(
        (
            "AirmodeDisabledReducedThrustAndPitch",
            control(pitch=2.0, thrust_z=thrust_z_total),
            [high, low, high, low],
        )
    )
    return cases


PX4_CASES = _px4_cases()


@pytest.mark.parametrize("name, control_sp, expected", PX4_CASES, ids=[case[0] for case in PX4_CASES])
def test_px4_unit_test_cases(name, control_sp, expected):
    actuator_sp = px4_test_allocate(control_sp)
    # PX4's EXPECT_NEAR_TOL is 1e-4 (float); the float64 port matches far more closely.
    np.testing.assert_allclose(actuator_sp[:MOTOR_COUNT], expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(actuator_sp[MOTOR_COUNT:], 0.0)
    if name == "AirmodeDisabledOnlyYaw":
        np.testing.assert_array_equal(actuator_sp, 0.0)


def test_px4_normalised_quad_x_matches_px4_mixer_prototype():
    # normalize_rpy scaling of the test geometry gives PX4's normalised quad_x matrix P1
    # of mixer_multirotor.py (roll, pitch, yaw, thrust; printed to two decimals, thrust up).
    mix = np.ascontiguousarray(np.linalg.pinv(px4_test_effectiveness()))
    scale = np.zeros(6)
    control_allocation_scale(mix, True, scale)
    np.testing.assert_allclose(scale[[ROLL, PITCH, YAW, THRUST_Z]], [np.sqrt(0.25 / 2), np.sqrt(0.25 / 2), 5.0, 0.25])
    normalize_control_allocation_matrix(mix, scale)
    p1 = np.array(
        [[-0.71, 0.71, 1.0, 1.0], [0.71, -0.71, 1.0, 1.0], [0.71, 0.71, -1.0, 1.0], [-0.71, -0.71, -1.0, 1.0]]
    )
    ours = np.column_stack([mix[:4, ROLL], mix[:4, PITCH], mix[:4, YAW], -mix[:4, THRUST_Z]])
    np.testing.assert_allclose(ours, p1, atol=0.005)


# ================================================================ PX4 core by hand
def test_desaturation_gain_by_hand():
    lower, upper = np.zeros(3), np.ones(3)
    # One actuator over the top: k = (1 - 1.3) / 1.
    assert compute_desaturation_gain(np.ones(3), np.array([1.3, 0.5, 0.5]), lower, upper) == pytest.approx(-0.3)
    # Saturation on both sides: (most negative k) + (most positive k) = -0.6 + 0.2.
    gain = compute_desaturation_gain(np.ones(3), np.array([1.6, -0.2, 0.5]), lower, upper)
    assert gain == pytest.approx(-0.4)
    # An actuator with |d| < 0.2 is not used to desaturate.
    assert compute_desaturation_gain(np.array([0.19, 1.0, 1.0]), np.array([1.6, 0.5, 0.5]), lower, upper) == 0.0


def test_minimize_saturation_second_half_step_balances():
    lower, upper = np.zeros(2), np.ones(2)
    # u = [1.6, -0.2] along d = [1, 1]: k = -0.4 gives [1.2, -0.6]; then 0.5 k' = 0.2
    # leaves both actuators 0.4 outside their bounds.
    u = np.array([1.6, -0.2])
    minimize_saturation(np.ones(2), u, lower, upper, False)
    np.testing.assert_allclose(u, [1.4, -0.4], atol=1e-15)
    # increase_only refuses the negative gain.
    u = np.array([1.6, -0.2])
    minimize_saturation(np.ones(2), u, lower, upper, True)
    np.testing.assert_array_equal(u, [1.6, -0.2])


def test_px4_airmode_at_zero_thrust_with_roll():
    # Normalised thrusts +-0.4 for roll at zero collective thrust.
    wrench = wrench_of(0.4 * ROLL_SIGNS)
    # Airmode 0 may not raise thrust: roll is cut to nothing.
    squared, unallocated = px4(wrench, 0)
    np.testing.assert_allclose(squared, 0.0, atol=1e-9 * W2)
    np.testing.assert_allclose(unallocated, wrench, atol=1e-12)
    # Airmodes 1 and 2 raise thrust and keep the whole roll torque: u = [0.8, 0, 0, 0.8].
    for airmode in (1, 2):
        squared, unallocated = px4(wrench, airmode)
        np.testing.assert_allclose(squared / W2, [0.8, 0.0, 0.0, 0.8], atol=1e-12)
        np.testing.assert_allclose(unallocated[1:], 0.0, atol=1e-12)
        assert unallocated[0] == pytest.approx(-4 * 0.4 * K * W2)


def test_px4_low_thrust_roll_airmode_0_cuts_roll_airmode_1_raises_thrust():
    wrench = wrench_of(0.1 + 0.3 * ROLL_SIGNS)  # u = [0.4, -0.2, -0.2, 0.4]
    # Airmode 0: thrust kept, roll desaturated to u = [0.2, 0, 0, 0.2].
    squared, _ = px4(wrench, 0)
    np.testing.assert_allclose(squared / W2, [0.2, 0.0, 0.0, 0.2], atol=1e-12)
    # Airmode 1: roll kept, thrust raised to u = [0.6, 0, 0, 0.6].
    squared, _ = px4(wrench, 1)
    np.testing.assert_allclose(squared / W2, [0.6, 0.0, 0.0, 0.6], atol=1e-12)


@pytest.mark.parametrize("airmode", [0, 1])
def test_px4_yaw_gives_way_first(airmode):
    # Half thrust, roll +-0.4 (feasible) and yaw +-0.5: u = [1.4, -0.4, 0.6, 0.4] in all.
    wrench = wrench_of(0.5 + 0.4 * ROLL_SIGNS + 0.5 * YAW_SIGNS)
    squared, unallocated = px4(wrench, airmode)
    # mixYaw: lifted maximum 1.15; the motor at -0.4 sets k = -0.4 along yaw.
    np.testing.assert_allclose(squared / W2, [1.0, 0.0, 0.2, 0.8], atol=1e-12)
    achieved = VEHICLE.mixer @ squared
    np.testing.assert_allclose(achieved[:3], wrench[:3], rtol=1e-12, atol=1e-15)  # thrust, roll, pitch kept
    assert achieved[3] == pytest.approx(0.2 * wrench[3])  # yaw cut to a fifth
    np.testing.assert_allclose(unallocated, wrench - achieved, atol=1e-15)


def test_px4_airmode_0_yaw_alone_at_zero_thrust():
    # As PX4's AirmodeDisabledOnlyYaw, through the quadawc wrapper; airmode 1 too.
    wrench = wrench_of(0.3 * YAW_SIGNS)
    for airmode in (0, 1):
        squared, _ = px4(wrench, airmode)
        np.testing.assert_allclose(squared, 0.0, atol=1e-9 * W2)
    # Airmode 2 raises thrust for yaw: u = [0.6, 0, 0.6, 0].
    squared, _ = px4(wrench, 2)
    np.testing.assert_allclose(squared / W2, [0.6, 0.0, 0.6, 0.0], atol=1e-12)


def test_px4_modes_0_1_mix_yaw_after_thrust_even_inside_the_limits():
    # u = [0.99, 0.99, 0.5, 0.99] is feasible, but without its yaw part (-0.1225) motor 1
    # would be at 1.1125: modes 0 and 1 lower the thrust by 0.1125 per motor before yaw
    # is added back, as PX4 does; mode 2 mixes all axes at once and passes it unchanged.
    fractions = np.array([0.99, 0.99, 0.5, 0.99])
    wrench = wrench_of(fractions)
    for airmode in (0, 1):
        squared, _ = px4(wrench, airmode)
        np.testing.assert_allclose(squared / W2, fractions - 0.1125, atol=1e-12)
    squared, _ = px4(wrench, 2)
    np.testing.assert_allclose(squared / W2, fractions, rtol=1e-12)


# ======================================================= Betaflight by hand
# Betaflight's mixerQuadX (mixer_init.c): throttle, roll, pitch, yaw per motor.
BETAFLIGHT_QUAD_X = np.array(
    [
        [1.0, -1.0, 1.0, -1.0],  # REAR_R
        [1.0, -1.0, -1.0, 1.0],  # FRONT_R
        [1.0, 1.0, 1.0, 1.0],  # REAR_L
        [1.0, 1.0, -1.0, -1.0],  # FRONT_L
    ]
)


def betaflight_mix(roll, pitch, yaw, throttle, airmode, limit=PIDSUM_LIMIT, limit_yaw=PIDSUM_LIMIT_YAW):
    motors = np.zeros(4)
    used_throttle = mix_table(
        BETAFLIGHT_QUAD_X, roll, pitch, yaw, throttle, airmode, limit, limit_yaw, np.zeros(4), motors
    )
    return motors, used_throttle


def test_betaflight_scale_range():
    assert scale_range(0.0, 0.0, 0.5, 0.5, 1.0) == 0.5
    assert scale_range(0.25, 0.0, 0.5, 0.5, 1.0) == 0.75


def test_betaflight_range_above_one_scales_attitude_in_proportion():
    # Roll 0.5 and yaw 0.5: mix [-1, 0, 1, 0], range 2, scaled by 1/2; throttle 0.5 fits.
    motors, throttle = betaflight_mix(0.5, 0.0, 0.5, 0.5, True, limit_yaw=0.5)
    assert throttle == 0.5
    np.testing.assert_allclose(motors, [0.0, 0.5, 1.0, 0.5])
    # Roll 0.5 and yaw 0.4: mix [-0.9, -0.1, 0.9, 0.1], range 1.8, scaled by 1/1.8.
    motors, _ = betaflight_mix(0.5, 0.0, 0.4, 0.5, True)
    np.testing.assert_allclose(motors, [0.0, 0.5 - 0.1 / 1.8, 1.0, 0.5 + 0.1 / 1.8], atol=1e-15)
    # A range below 1 is left as it is: roll 0.2 over throttle 0.5.
    motors, _ = betaflight_mix(0.2, 0.0, 0.0, 0.5, True)
    np.testing.assert_allclose(motors, [0.3, 0.3, 0.7, 0.7])


def test_betaflight_airmode_at_zero_throttle():
    # Airmode: throttle lifted to -min mix = 0.3, full roll.
    motors, throttle = betaflight_mix(0.3, 0.0, 0.0, 0.0, True)
    assert throttle == pytest.approx(0.3)
    np.testing.assert_allclose(motors, [0.0, 0.0, 0.6, 0.6])
    # Airmode off: authority scaled by 0.5 + throttle = 0.5, then the same shift.
    motors, throttle = betaflight_mix(0.3, 0.0, 0.0, 0.0, False)
    assert throttle == pytest.approx(0.15)
    np.testing.assert_allclose(motors, [0.0, 0.0, 0.3, 0.3])
    # Airmode off at a quarter throttle: scale 0.75, throttle already fits.
    motors, throttle = betaflight_mix(0.2, 0.0, 0.0, 0.25, False)
    assert throttle == 0.25
    np.testing.assert_allclose(motors, [0.1, 0.1, 0.4, 0.4])


@pytest.mark.parametrize("airmode", [True, False])
def test_betaflight_high_throttle_is_lowered_to_fit(airmode):
    motors, throttle = betaflight_mix(0.3, 0.0, 0.0, 0.9, airmode)
    assert throttle == pytest.approx(0.7)
    np.testing.assert_allclose(motors, [0.4, 0.4, 1.0, 1.0])


def test_betaflight_pid_sum_limits():
    # Roll 0.8 is limited to 0.5, yaw 0.8 to 0.4 (pidsum_limit 500, pidsum_limit_yaw 400).
    motors, _ = betaflight_mix(0.8, 0.0, 0.0, 0.5, True)
    np.testing.assert_allclose(motors, [0.0, 0.0, 1.0, 1.0])
    motors, _ = betaflight_mix(0.0, 0.0, 0.8, 0.5, True)
    np.testing.assert_allclose(motors, [0.1, 0.9, 0.9, 0.1])


def test_betaflight_wrapper_builds_the_quad_x_mixer():
    work = betaflight_work()
    # A saturating wrench: where nothing saturates the wrapper returns eq. (63) without the mixer.
    betaflight_allocate(wrench_of([1.2, 0.5, 0.5, 0.5]), PARAMS, True, work, np.zeros(4))
    mixer = work[0:16].reshape(4, 4)  # rows 0-3 of the work array: one row per motor
    np.testing.assert_array_equal(mixer, np.column_stack([np.ones(4), ROLL_SIGNS, PITCH_SIGNS, YAW_SIGNS]))


def test_betaflight_wrapper_zero_thrust_roll():
    wrench = wrench_of(0.4 * ROLL_SIGNS)
    squared, unallocated = betaflight(wrench, True)
    np.testing.assert_allclose(squared / W2, [0.8, 0.0, 0.0, 0.8], atol=1e-12)
    np.testing.assert_allclose(unallocated[1:], 0.0, atol=1e-12)
    squared, _ = betaflight(wrench, False)  # half the authority
    np.testing.assert_allclose(squared / W2, [0.4, 0.0, 0.0, 0.4], atol=1e-12)


# ============================================================ both, by property
interior = st.floats(1e-6, 1.0 - 1e-6)
fractions_inside = st.tuples(interior, interior, interior, interior)


def assert_exact(squared, fractions, wrench):
    # M^-1 wrench, eq. (63): the very bits of quadawc's inverse mixer, and the fractions
    # it came from to 1e-12, relative to each value and to the range w_max^2.
    np.testing.assert_array_equal(squared, squared_speeds_from_wrench(wrench, PARAMS, np.zeros(4)))
    np.testing.assert_allclose(squared, np.asarray(fractions) * W2, rtol=1e-12, atol=1e-12 * W2)


@given(fractions_inside)
@settings(max_examples=200, deadline=None)
def test_feasible_wrench_passes_unchanged(fractions):
    fractions = np.array(fractions)
    wrench = wrench_of(fractions)
    # PX4 with full airmode and Betaflight with airmode: every feasible wrench.
    for squared, unallocated in (px4(wrench, 2), betaflight(wrench, True)):
        assert_exact(squared, fractions, wrench)
        np.testing.assert_allclose(unallocated, 0.0, atol=1e-12 * np.abs(wrench).max())
    # PX4 modes 0 and 1 mix yaw after roll/pitch/thrust: exact when that part fits too.
    without_yaw = fractions - YAW_SIGNS * (YAW_SIGNS @ fractions) / 4
    if np.all((without_yaw >= 0.0) & (without_yaw <= 1.0)):
        for airmode in (0, 1):
            assert_exact(px4(wrench, airmode)[0], fractions, wrench)
    # Betaflight without airmode scales authority below half throttle.
    if fractions.mean() >= 0.5:
        assert_exact(betaflight(wrench, False)[0], fractions, wrench)


wrench_values = st.tuples(st.floats(-20.0, 60.0), st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(-1.0, 1.0))


@given(wrench_values)
@settings(max_examples=200, deadline=None)
def test_outputs_within_limits(values):
    wrench = np.array(values)
    for airmode in (0, 1, 2, 7):  # 7: any other value falls back to "disabled"
        squared, unallocated = px4(wrench, airmode)
        assert np.all(squared >= 0.0) and np.all(squared <= W2)
        np.testing.assert_allclose(unallocated, wrench - VEHICLE.mixer @ squared, atol=1e-12)
    np.testing.assert_array_equal(px4(wrench, 7)[0], px4(wrench, 0)[0])
    for airmode in (True, False):
        squared, unallocated = betaflight(wrench, airmode)
        assert np.all(squared >= 0.0) and np.all(squared <= W2)
        np.testing.assert_allclose(unallocated, wrench - VEHICLE.mixer @ squared, atol=1e-12)


def test_work_sizes_and_no_state_between_calls():
    assert px4_work().shape == (PX4_WORK_SIZE,) == (112,)  # 8 rotors x 6 axes of mix, 2 x 6 controls, 8 x 8 + 4
    assert betaflight_work().shape == (BETAFLIGHT_WORK_SIZE,) == (32,)
    wrench = np.array([12.0, 0.9, -0.4, 0.08])
    for allocate, size, offset, airmodes in (
        (px4_allocate, PX4_WORK_SIZE, PX4_UNALLOCATED_OFFSET, (0, 1, 2)),
        (betaflight_allocate, BETAFLIGHT_WORK_SIZE, BETAFLIGHT_UNALLOCATED_OFFSET, (True, False)),
    ):
        for airmode in airmodes:
            clean, dirty = np.zeros(4), np.zeros(4)
            expected = np.array(allocate(wrench, PARAMS, airmode, np.zeros(size), clean))
            # A longer work array full of NaN, the allocator's part starting at entry 8.
            work = np.full(size + 20, np.nan)
            returned = allocate(wrench, PARAMS, airmode, work[8:], dirty)
            np.testing.assert_array_equal(dirty, clean)
            np.testing.assert_array_equal(returned, expected)
            np.testing.assert_array_equal(work[8 + offset:8 + offset + 4], expected)
            assert np.isnan(work[8 + size:]).all()  # nothing written past the allocator's part


def test_compiled_equals_python():
    # The compiled wrappers against their own Python source (same code, NUMBA_DISABLE_JIT's path).
    rng = np.random.default_rng(3)
    for allocate, make_work, airmodes in (
        (px4_allocate, px4_work, (0, 1, 2)),
        (betaflight_allocate, betaflight_work, (True, False)),
    ):
        python = getattr(allocate, "py_func", allocate)
        for _ in range(20):
            wrench = rng.uniform([-5.0, -3.0, -3.0, -0.5], [50.0, 3.0, 3.0, 0.5])
            for airmode in airmodes:
                compiled_out, python_out = np.zeros(4), np.zeros(4)
                allocate(wrench, PARAMS, airmode, make_work(), compiled_out)
                python(wrench, PARAMS, airmode, make_work(), python_out)
                np.testing.assert_allclose(compiled_out, python_out, rtol=1e-13, atol=1e-13 * W2)


def assert_shortcut_is_the_full_path(allocate, shortcut, make_work, fractions, airmode):
    """``allocate`` (compiled, its shortcut on) against its own code with the shortcut, the module's
    function ``shortcut``, off (its Python, calling the compiled parts: the mix built, the
    desaturation or normalisation run, the setpoint clipped): the same bits, squared speeds
    and unallocated wrench."""
    import sys

    wrench = wrench_of(fractions)
    fast_squared = np.zeros(4)
    fast_unallocated = np.array(allocate(wrench, PARAMS, airmode, make_work(), fast_squared))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sys.modules[allocate.__module__], shortcut, lambda *args: False)
        full_squared = np.zeros(4)
        full_unallocated = np.array(getattr(allocate, "py_func", allocate)(wrench, PARAMS, airmode, make_work(),
                                                                           full_squared))
    np.testing.assert_array_equal(fast_squared, full_squared)
    np.testing.assert_array_equal(fast_unallocated, full_unallocated)


# Wrenches of motor thrusts inside, at and past the limits (and their yaw-free parts).
fractions_around = st.lists(st.floats(-0.3, 1.3), min_size=4, max_size=4)


@given(fractions_around, st.sampled_from([0, 1, 2]))
@settings(max_examples=300, deadline=None)
def test_px4_skips_the_mix_only_where_it_would_change_nothing(fractions, airmode):
    # The quad-X's shortcut (eq. (63)'s speeds where nothing saturates) against the whole allocator.
    assert_shortcut_is_the_full_path(px4_allocate, "nothing_to_desaturate", px4_work, fractions, airmode)


def test_px4_shortcut_is_taken_inside_and_not_past_the_limits():
    from quadawc.strategies.px4 import nothing_to_desaturate

    inside = wrench_of([0.4, 0.5, 0.45, 0.55])
    plain = squared_speeds_from_wrench(inside, PARAMS, np.zeros(4))
    assert all(nothing_to_desaturate(inside, PARAMS, mode, plain, np.zeros(4), np.zeros(4)) for mode in (0, 1, 2))
    # A rotor at w_max^2 exactly, and one whose yaw-free speed is past it (modes 0 and 1 only).
    at_limit = wrench_of([1.0, 0.5, 0.5, 0.5])
    plain = squared_speeds_from_wrench(at_limit, PARAMS, np.zeros(4))
    assert not any(nothing_to_desaturate(at_limit, PARAMS, mode, plain, np.zeros(4), np.zeros(4)) for mode in (0, 1, 2))
    yaw_heavy = wrench_of([0.99, 0.99, 0.5, 0.99])
    plain = squared_speeds_from_wrench(yaw_heavy, PARAMS, np.zeros(4))
    assert [nothing_to_desaturate(yaw_heavy, PARAMS, mode, plain, np.zeros(4), np.zeros(4)) for mode in (0, 1, 2)] == [
        False, False, True]


@given(fractions_around, st.sampled_from([True, False]))
@settings(max_examples=300, deadline=None)
def test_betaflight_skips_the_mixer_only_where_it_would_change_nothing(fractions, airmode):
    assert_shortcut_is_the_full_path(betaflight_allocate, "nothing_to_normalise", betaflight_work, fractions, airmode)


def test_betaflight_shortcut_needs_airmode_and_room():
    from quadawc.strategies.betaflight import nothing_to_normalise

    plain = squared_speeds_from_wrench(wrench_of([0.1, 0.2, 0.15, 0.1]), PARAMS, np.zeros(4))
    assert nothing_to_normalise(PARAMS, True, plain)
    assert not nothing_to_normalise(PARAMS, False, plain)  # low throttle without airmode: the mix is scaled
    assert not nothing_to_normalise(PARAMS, True, squared_speeds_from_wrench(wrench_of([0.0, 0.2, 0.2, 0.2]),
                                                                             PARAMS, np.zeros(4)))
