"""PX4's position and velocity control and its anti-windup (quadawc.control.px4.position).

Reference values: PX4's own unit test, PX4/PX4-Autopilot
``src/modules/mc_pos_control/PositionControl/PositionControlTest.cpp`` (commit
0204327bf8f7d79c29d778755b8e4001893b1c5c), with its fixture (``PositionControlBasicTest``:
gains 1 and 20, limits 1 m/s, thrust in [0.1, 0.9], margin 0.3, tilt 1 rad, hover 0.5,
dt 0.1 s), inputs and expectations. :class:`Px4PositionControl` below plays PX4's object:
it keeps the integrator between calls, as the C++ instance does.

Then the anti-windup by hand: the vertical freeze at the thrust limits and the horizontal
tracking anti-windup, against the same controller with ``anti_windup=False``.
"""

import math

import numpy as np
import pytest

from quadawc.control.px4.control_math import thrust_to_attitude
from quadawc.control.px4.matrix import euler_from_quaternion, quaternion_dcm_z
from quadawc.control.px4.position import (
    CONSTANTS_ONE_G,
    position_control_params,
    position_control_update,
    update_hover_thrust,
)

NAN = math.nan
MAXIMUM_THRUST = 0.9
HORIZONTAL_THRUST_MARGIN = 0.3


def float_eq(expected):
    """EXPECT_FLOAT_EQ, for a float64 port of float code."""
    return pytest.approx(expected, rel=1e-6, abs=1e-9)


class Px4PositionControl:
    """PX4's PositionControl object around the pure function, with PositionControlBasicTest's setup."""

    def __init__(self):
        self.tilt = 1.0
        self.hover = 0.5
        self.anti_windup = True
        self.integral = (0.0, 0.0, 0.0)
        self.state = ((0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0)  # position, velocity, acceleration, yaw
        self.reset_input_setpoint()

    def params(self):
        return position_control_params((1.0,) * 3, (20.0,) * 3, (20.0,) * 3, (20.0,) * 3, 1.0, 1.0, 1.0, 0.1,
                                       MAXIMUM_THRUST, HORIZONTAL_THRUST_MARGIN, self.tilt, self.hover,
                                       self.anti_windup)

    def reset_input_setpoint(self):
        self.position_sp = [NAN] * 3
        self.velocity_sp = [NAN] * 3
        self.acceleration_sp = [NAN] * 3
        self.yaw_sp = NAN
        self.yawspeed_sp = NAN

    def run(self, dt=0.1):
        position, velocity, acceleration, yaw = self.state
        self.out = position_control_update(position, velocity, acceleration, yaw, tuple(self.position_sp),
                                           tuple(self.velocity_sp), tuple(self.acceleration_sp), self.yaw_sp,
                                           self.yawspeed_sp, self.integral, self.params(), dt)
        self.integral = self.out.velocity_integral
        self.q_d, self.thrust_body_z = thrust_to_attitude(self.out.thrust_setpoint, self.out.yaw_setpoint)
        self.roll_body, self.pitch_body, self.yaw_body = euler_from_quaternion(self.q_d)
        return self.out.valid


@pytest.fixture
def pc():
    return Px4PositionControl()


# ======================================================== PositionControlTest.cpp
def test_empty_setpoint():
    # A fresh controller's attitude setpoint: zero thrust gives the level attitude.
    q, thrust_z = thrust_to_attitude((0.0, 0.0, 0.0), 0.0)
    assert q == (1.0, 0.0, 0.0, 0.0)
    assert thrust_z == 0.0
    assert euler_from_quaternion(q) == (0.0, 0.0, 0.0)


def check_direction(pc):
    thrust = pc.out.thrust_setpoint
    assert thrust[0] > 0.0 and thrust[1] > 0.0 and thrust[2] < 0.0
    body_z = quaternion_dcm_z(pc.q_d)
    assert body_z[0] < 0.0 and body_z[1] < 0.0 and body_z[2] > 0.0


def test_position_direction(pc):
    pc.position_sp = [0.1, 0.1, -0.1]
    assert pc.run()
    check_direction(pc)


def test_velocity_direction(pc):
    pc.velocity_sp = [0.1, 0.1, -0.1]
    assert pc.run()
    check_direction(pc)


def test_tilt_limit(pc):
    pc.position_sp = [10.0, 10.0, -0.0]
    assert pc.run()
    angle = math.acos(quaternion_dcm_z(pc.q_d)[2])
    assert 0.0 < angle <= 1.0
    pc.tilt = 0.5
    assert pc.run()
    angle = math.acos(quaternion_dcm_z(pc.q_d)[2])
    assert 0.0 < angle <= 0.50001


def test_velocity_limit(pc):
    pc.position_sp = [10.0, 10.0, -10.0]
    assert pc.run()
    v = pc.out.velocity_setpoint
    assert math.hypot(v[0], v[1]) <= 1.0 + 1e-12
    assert abs(v[2]) <= 1.0


def test_position_control_max_thrust_limit(pc):
    # Given a setpoint that drives the controller into vertical and horizontal saturation
    pc.position_sp = [10.0, 10.0, -10.0]
    pc.run()
    thrust = pc.out.thrust_setpoint
    # Then the thrust vector length is limited by the maximum
    assert np.linalg.norm(thrust) == float_eq(MAXIMUM_THRUST)
    # Then the horizontal thrust is limited by its margin
    assert thrust[0] == float_eq(HORIZONTAL_THRUST_MARGIN / math.sqrt(2.0))
    assert thrust[1] == float_eq(HORIZONTAL_THRUST_MARGIN / math.sqrt(2.0))
    assert thrust[2] == float_eq(-math.sqrt(MAXIMUM_THRUST**2 - HORIZONTAL_THRUST_MARGIN**2))
    # Then the collective thrust is limited by the maximum
    assert pc.thrust_body_z == float_eq(-MAXIMUM_THRUST)
    # Then the horizontal margin results in a tilt with the ratio of: horizontal margin / maximum thrust
    assert pc.roll_body == float_eq(math.asin((HORIZONTAL_THRUST_MARGIN / math.sqrt(2.0)) / MAXIMUM_THRUST))


def test_position_control_min_thrust_limit(pc):
    pc.position_sp = [10.0, 0.0, 10.0]
    pc.run()
    assert np.linalg.norm(pc.out.thrust_setpoint) == float_eq(0.1)
    assert pc.thrust_body_z == float_eq(-0.1)
    assert pc.roll_body == float_eq(0.0)
    assert pc.pitch_body == float_eq(-1.0)


def test_failsafe_input(pc):
    # (PX4's test also sets a thrust setpoint of 0 in x and y, which this revision ignores.)
    pc.velocity_sp[2] = 0.1
    pc.acceleration_sp[0] = pc.acceleration_sp[1] = 0.0
    assert pc.run()
    thrust = pc.out.thrust_setpoint
    assert -0.5 < thrust[2] < -0.1
    assert -0.5 < pc.thrust_body_z <= -0.1
    assert thrust[0] == 0.0 and thrust[1] == 0.0  # thrust_body[0], [1] are 0 by construction


def test_idle_thrust_input(pc):
    # High downwards acceleration to make sure there's no thrust
    pc.acceleration_sp = [0.0, 0.0, 100.0]
    assert pc.run()
    assert pc.out.thrust_setpoint == pytest.approx((0.0, 0.0, -0.1), abs=1e-12)


def test_input_combinations_position(pc):
    pc.position_sp = [0.1, 0.2, 0.3]
    assert pc.run()
    assert all(math.isfinite(v) for v in pc.out.velocity_setpoint + pc.out.thrust_setpoint)


def test_input_combinations_position_velocity(pc):
    pc.velocity_sp[0], pc.velocity_sp[1] = 0.1, 0.2
    pc.position_sp[2] = 0.3  # altitude
    assert pc.run()
    assert pc.out.velocity_setpoint[0] == float_eq(0.1)
    assert pc.out.velocity_setpoint[1] == float_eq(0.2)
    assert all(math.isfinite(v) for v in pc.out.velocity_setpoint + pc.out.thrust_setpoint)


def test_setpoint_validity_simple(pc):
    assert not pc.run()
    pc.position_sp[0] = 0.1
    assert not pc.run()
    pc.position_sp[1] = 0.2
    assert not pc.run()
    pc.acceleration_sp[2] = 0.3
    assert pc.run()


def test_setpoint_validity_all_combinations(pc):
    # Any combination of set and unset (NAN) setpoints is accepted or rejected correctly.
    slots = [("position_sp", 0), ("velocity_sp", 0), ("acceleration_sp", 0),
             ("position_sp", 1), ("velocity_sp", 1), ("acceleration_sp", 1),
             ("position_sp", 2), ("velocity_sp", 2), ("acceleration_sp", 2)]
    wrong = []
    for combination in range(512):
        pc.reset_input_setpoint()
        for j, (name, axis) in enumerate(slots):
            if combination & (1 << j):
                # arbitrary finite value (float32 as in PX4); some clearly hit the limits
                getattr(pc, name)[axis] = float(np.float32(combination) / np.float32(j + 1))
        has_x = (combination & 7) != 0
        has_y = ((combination >> 3) & 7) != 0
        has_z = ((combination >> 6) & 7) != 0
        has_xy_pairs = (combination & 7) == ((combination >> 3) & 7)
        if pc.run() != (has_x and has_y and has_z and has_xy_pairs):
            wrong.append(combination)
    assert wrong == []


def test_invalid_state(pc):
    pc.position_sp = [0.1, 0.2, 0.3]
    zeros = (0.0, 0.0, 0.0)
    pc.state = ((NAN, 0.0, 0.0), zeros, zeros, 0.0)
    assert not pc.run()
    pc.state = ((NAN, 0.0, 0.0), (NAN, 0.0, 0.0), zeros, 0.0)
    assert not pc.run()
    pc.state = (zeros, (NAN, 0.0, 0.0), zeros, 0.0)
    assert not pc.run()
    pc.state = (zeros, zeros, (0.0, NAN, 0.0), 0.0)
    assert not pc.run()


def test_update_hover_thrust(pc):
    # GIVEN: some hover thrust and 0 velocity change
    pc.hover = 0.6
    pc.velocity_sp = [0.0, 0.0, -0.0]
    # WHEN: we run the controller THEN: the output thrust equals the hover thrust
    assert pc.run()
    assert pc.out.thrust_setpoint[2] == float_eq(-0.6)
    # HOWEVER WHEN: we set a new hover thrust through the update function
    pc.integral = update_hover_thrust(pc.integral, pc.hover, 0.7)
    pc.hover = 0.7
    assert pc.run()
    # THEN: the integral is updated to avoid discontinuities and the output is still the same
    assert pc.out.thrust_setpoint[2] == float_eq(-0.6)


@pytest.mark.xfail(strict=True, reason="added upstream with the input-validity gate of update() (_inputValid), "
                                       "which the ported PositionControl.cpp (fa3a14d9) does not have yet: "
                                       "it integrates x and y while z is invalid")
def test_integrator_windup_with_invalid_setpoint(pc):
    # GIVEN: the controller was ran with an invalid setpoint containing some valid values
    pc.position_sp[0], pc.position_sp[1] = 0.1, 0.2
    assert not pc.run()
    # WHEN: we run the controller with a valid setpoint
    pc.reset_input_setpoint()
    pc.velocity_sp = [0.0, 0.0, 0.0]
    assert pc.run()
    # THEN: the integral did not wind up and produce unexpected deviation
    assert pc.roll_body == float_eq(0.0)
    assert pc.pitch_body == float_eq(0.0)


# ==================================================================== anti-windup
def test_vertical_integrator_frozen_at_maximum_thrust_while_the_error_asks_for_more(pc):
    # Climb far beyond what 0.9 of thrust can do: the z error (negative: up) is not integrated.
    pc.velocity_sp = [0.0, 0.0, -1.0]
    pc.state = ((0.0,) * 3, (0.0, 0.0, 5.0), (0.0,) * 3, 0.0)  # falling at 5 m/s
    for _ in range(5):
        pc.run()
        assert pc.out.thrust_setpoint[2] == float_eq(-MAXIMUM_THRUST)
        assert pc.out.vertical_integrator_frozen
    assert pc.integral[2] == 0.0
    # the same without anti-windup winds up by e_z I dt = -12 m/s^2, clipped to the 1 g limit, in one step
    pc.integral, pc.anti_windup = (0.0, 0.0, 0.0), False
    pc.run()
    assert pc.integral[2] == -CONSTANTS_ONE_G
    assert not pc.out.vertical_integrator_frozen


def test_vertical_integrator_runs_at_maximum_thrust_when_the_error_asks_for_less(pc):
    # At the limit because of the integral, but the error asks to descend: it is integrated.
    pc.integral = (0.0, 0.0, -CONSTANTS_ONE_G)
    pc.velocity_sp = [0.0, 0.0, 0.0]
    pc.state = ((0.0,) * 3, (0.0, 0.0, -0.05), (0.0,) * 3, 0.0)  # climbing at 0.05 m/s
    pc.run()
    assert pc.out.thrust_setpoint[2] == float_eq(-MAXIMUM_THRUST)
    assert not pc.out.vertical_integrator_frozen
    assert pc.integral[2] == float_eq(-CONSTANTS_ONE_G + 0.05 * 20.0 * 0.1)


def test_vertical_integrator_frozen_at_minimum_thrust_while_the_error_asks_for_less(pc):
    pc.velocity_sp = [0.0, 0.0, 1.0]  # descend at 1 m/s from a climb of 3 m/s
    pc.state = ((0.0,) * 3, (0.0, 0.0, -3.0), (0.0,) * 3, 0.0)
    pc.run()
    assert pc.out.thrust_setpoint[2] == float_eq(-0.1)
    assert pc.out.vertical_integrator_frozen and pc.integral[2] == 0.0


def test_vertical_integral_is_limited_to_one_g(pc):
    pc.anti_windup = False
    pc.velocity_sp = [0.0, 0.0, -1.0]
    pc.state = ((0.0,) * 3, (0.0, 0.0, 5.0), (0.0,) * 3, 0.0)
    for _ in range(10):
        pc.run()
    assert pc.integral[2] == -CONSTANTS_ONE_G


def test_horizontal_tracking_anti_windup_by_hand(pc):
    # Horizontal thrust limited: the integrated error is e - (2 / K_p) (a_sp - a_limited).
    pc.velocity_sp = [1.0, 0.0, 0.0]
    pc.run()
    out = pc.out
    assert out.horizontal_thrust_limited or np.linalg.norm(out.thrust_setpoint[:2]) < 1e-12
    a_sp = out.acceleration_setpoint
    a_limited = np.array(out.thrust_setpoint[:2]) * CONSTANTS_ONE_G / 0.5
    expected = (1.0 - 2.0 / 20.0 * (a_sp[0] - a_limited[0])) * 20.0 * 0.1
    assert pc.integral[0] == float_eq(expected)
    assert pc.integral[1] == 0.0
    # a_sp = 20 m/s^2 asks for more than the horizontal thrust left gives: the ARW term cuts the increment
    assert a_sp[0] == float_eq(20.0) and pc.integral[0] < 0.5 * (1.0 * 20.0 * 0.1)
    # without anti-windup the raw error is integrated
    pc.integral, pc.anti_windup = (0.0, 0.0, 0.0), False
    pc.run()
    assert pc.integral[0] == float_eq(1.0 * 20.0 * 0.1)


def test_horizontal_anti_windup_changes_nothing_inside_the_limits(pc):
    pc.velocity_sp = [0.01, 0.0, 0.0]
    pc.run()
    with_arw = pc.integral
    assert not pc.out.horizontal_thrust_limited
    pc.integral, pc.anti_windup = (0.0, 0.0, 0.0), False
    pc.run()
    # a_sp and the thrust-produced acceleration agree inside the limits: the ARW term is rounding only
    assert with_arw == pytest.approx(pc.integral, rel=1e-9, abs=1e-15)


def test_compiled_equals_pure_python(pc):
    pc.position_sp = [3.0, -2.0, -1.0]
    pc.velocity_sp = [0.5, 0.1, NAN]
    args = ((0.1, 0.2, -0.3), (0.4, -0.1, 0.2), (0.5, 0.0, -0.1), 0.3, tuple(pc.position_sp), tuple(pc.velocity_sp),
            (NAN,) * 3, 0.2, NAN, (0.1, -0.2, 0.3), pc.params(), 0.01)
    compiled = position_control_update(*args)
    python = getattr(position_control_update, "py_func", position_control_update)(*args)
    for a, b in zip(compiled, python):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-15)
