import dataclasses
import math

import numpy as np
import pytest

from quadawc import Vehicle, simulate
from quadawc.model.actuators import motor_step, reachable_squared_speeds
from quadawc.scenario.paper import paper


def test_first_order_lag_is_exact(vehicle):
    v = dataclasses.replace(vehicle, motor_time_constant_s=0.05).params()
    speeds = np.full(4, 500.0)
    target = np.array([600.0, 400.0, 500.0, 630.0])
    h = 1e-3
    for _ in range(100):
        motor_step(speeds, target, v, h)
    expected = target + (500.0 - target) * math.exp(-0.1 / 0.05)
    np.testing.assert_allclose(speeds, expected, rtol=1e-12)


def test_rate_limit_and_bounds(vehicle):
    v = dataclasses.replace(vehicle, max_propeller_acceleration_rad_s2=2000.0).params()
    speeds = np.array([500.0, 500.0, 10.0, 625.0])
    target = np.array([630.0, 0.0, 0.0, 1000.0])
    motor_step(speeds, target, v, 1e-3)
    np.testing.assert_allclose(speeds, [502.0, 498.0, 8.0, 627.0])
    lower, upper = reachable_squared_speeds(np.array([500.0, 1.0, 629.0, 300.0]), v, 1e-3)
    np.testing.assert_allclose(lower, [498.0**2, 0.0, 627.0**2, 298.0**2])
    np.testing.assert_allclose(upper, [502.0**2, 3.0**2, 630.0**2, 302.0**2])


def test_bad_motor_parameters_name_the_field():
    with pytest.raises(ValueError, match="motor_time_constant_s"):
        Vehicle(motor_time_constant_s=-0.1)
    with pytest.raises(ValueError, match="max_propeller_acceleration_rad_s2"):
        Vehicle(max_propeller_acceleration_rad_s2=0.0)


@pytest.fixture(scope="module")
def slow_motor_flight():
    base = paper(2, duration_s=4.0)
    vehicle = dataclasses.replace(base.vehicle, motor_time_constant_s=0.03, max_propeller_acceleration_rad_s2=3000.0)
    return simulate(dataclasses.replace(base, vehicle=vehicle), log="full")


def test_delivered_speeds_respect_the_rate_limit_in_flight(slow_motor_flight):
    r = slow_motor_flight
    speeds = r.columns_of("w1", "w2", "w3", "w4")
    h = r.scenario.simulation.control_step_s
    assert np.abs(np.diff(speeds, axis=0)).max() <= 3000.0 * h * (1 + 1e-9)
    assert speeds.max() <= 630.0 + 1e-9 and speeds.min() >= 0.0
    # The lag: delivered speeds move towards the clipped command, never past it.
    commanded = np.clip(r.columns_of("w1_cmd", "w2_cmd", "w3_cmd", "w4_cmd"), 0, 630)
    before = speeds[:-1]
    after = speeds[1:]
    target = commanded[1:]
    assert np.all((after - before) * (target - before) >= -1e-9)


def test_instant_motors_are_the_paper_model():
    base = paper(2, duration_s=3.0)
    instant = dataclasses.replace(base.vehicle, motor_time_constant_s=0.0, max_propeller_acceleration_rad_s2=math.inf)
    a = simulate(base, log="full")
    b = simulate(dataclasses.replace(base, vehicle=instant), log="full")
    np.testing.assert_array_equal(a.data, b.data)
