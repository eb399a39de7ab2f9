"""PX4's quaternion attitude control (quadawc.control.px4.attitude).

Reference values: PX4's own unit test, PX4/PX4-Autopilot
``src/modules/mc_att_control/AttitudeControl/AttitudeControlTest.cpp`` (commit
0971c7e4829a06724fb5ab568c9258445836578c): ``AllZeroCase``, ``AttitudeControlConvergence``
(its eight attitudes, every pair, with the antipodal flip of the state at each step) and
``YawWeightScaling``. That revision's ``AttitudeControlFeedforwardTest`` cases exercise the
reference model, which is not ported (see the module docstring).
"""

import math

import numpy as np
import pytest

from quadawc.control.px4.attitude import attitude_control_params, attitude_control_update
from quadawc.control.px4.matrix import (
    quaternion_canonical,
    quaternion_from_axis_angle,
    quaternion_from_euler,
    quaternion_normalized,
    quaternion_product,
)

IDENTITY = (1.0, 0.0, 0.0, 0.0)
QUATERNIONS = [
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.0),
    (0.0, 0.0, 0.0, 1.0),
    (0.698, 0.024, -0.681, -0.220),
    (-0.820, -0.313, 0.225, -0.423),
    (0.599, -0.172, 0.755, -0.204),
    (0.216, -0.662, 0.290, -0.656),
]


def test_all_zero_case():
    # A default AttitudeControl: zero gains, zero weight, zero rate limit.
    params = attitude_control_params((0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0))
    assert attitude_control_update(IDENTITY, IDENTITY, 0.0, params) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("state_index", range(len(QUATERNIONS)))
def test_attitude_control_convergence(state_index):
    params = attitude_control_params((0.5, 0.6, 0.3), 0.4, (100.0, 100.0, 100.0))
    for goal_index in range(len(QUATERNIONS)):
        state = quaternion_normalized(QUATERNIONS[state_index])
        goal = quaternion_normalized(QUATERNIONS[goal_index])
        rate_setpoint = (1000.0, 1000.0, 1000.0)
        steps_left = 100
        while steps_left > 0:
            # run attitude control to get rate setpoints
            new = attitude_control_update(state, goal, 0.0, params)
            # rotate the simulated state quaternion according to the rate setpoint
            state = quaternion_product(state, quaternion_from_axis_angle(new))
            state = tuple(-v for v in state)  # intermittent antipodal states: no unwinding
            # expect the error and hence also the output to get smaller with each iteration
            if np.linalg.norm(new) >= np.linalg.norm(rate_setpoint):
                break
            rate_setpoint = new
            steps_left -= 1
        # PX4's EXPECT_EQ on quaternions compares to 1e-4
        np.testing.assert_allclose(quaternion_canonical(state), quaternion_canonical(goal), atol=1e-4)
        # it shouldn't have taken longer than an iteration timeout to converge
        assert steps_left > 0, (state_index, goal_index)


def test_yaw_weight_scaling():
    # GIVEN: default tuning and pure yaw turn command
    yaw_gain, yaw_sp = 2.8, 0.1
    pure_yaw_attitude = (math.cos(yaw_sp / 2.0), 0.0, 0.0, math.sin(yaw_sp / 2.0))
    params = attitude_control_params((6.5, 6.5, yaw_gain), 0.4, (1000.0, 1000.0, 1000.0))
    # WHEN: we run one iteration of the controller
    rate_setpoint = attitude_control_update(IDENTITY, pure_yaw_attitude, 0.0, params)
    # THEN: no actuation in roll, pitch; actuation error * gain in yaw
    assert rate_setpoint[:2] == (0.0, 0.0)
    assert rate_setpoint[2] == pytest.approx(yaw_sp * yaw_gain, abs=1e-4)
    # GIVEN: additional corner case of zero yaw weight THEN: no actuation (also no NAN)
    params = attitude_control_params((6.5, 6.5, yaw_gain), 0.0, (1000.0, 1000.0, 1000.0))
    assert attitude_control_update(IDENTITY, pure_yaw_attitude, 0.0, params) == (0.0, 0.0, 0.0)


# ==================================================================== by hand
def test_small_tilt_error_gives_gain_times_angle():
    params = attitude_control_params((6.5, 6.0, 2.8), 0.4, (10.0, 10.0, 10.0))
    rate = attitude_control_update(IDENTITY, quaternion_from_euler(0.01, 0.0, 0.0), 0.0, params)
    assert rate[0] == pytest.approx(6.5 * 0.01, rel=1e-4) and abs(rate[1]) < 1e-12 and abs(rate[2]) < 1e-12
    rate = attitude_control_update(IDENTITY, quaternion_from_euler(0.0, -0.01, 0.0), 0.0, params)
    assert rate[1] == pytest.approx(-6.0 * 0.01, rel=1e-4)


def test_yaw_feed_forward_is_the_world_z_rate_in_body_axes():
    params = attitude_control_params((6.5, 6.5, 2.8), 0.4, (10.0, 10.0, 10.0))
    q = quaternion_from_euler(0.0, 0.5, 0.0)
    rate = attitude_control_update(q, q, 0.3, params)
    assert rate == pytest.approx((-math.sin(0.5) * 0.3, 0.0, math.cos(0.5) * 0.3), abs=1e-12)


def test_rate_limit():
    params = attitude_control_params((6.5, 6.5, 2.8), 0.4, (1.0, 2.0, 0.5))
    rate = attitude_control_update(IDENTITY, quaternion_from_euler(1.0, -1.0, 2.0), 0.0, params)
    assert abs(rate[0]) == 1.0 and abs(rate[1]) == 2.0 and abs(rate[2]) == 0.5


def test_yaw_gain_is_divided_by_the_weight():
    assert attitude_control_params((1.0, 2.0, 2.8), 0.4, (1.0,) * 3).proportional_gain == pytest.approx((1, 2, 7))
    assert attitude_control_params((1.0, 2.0, 2.8), 2.0, (1.0,) * 3).yaw_weight == 1.0
