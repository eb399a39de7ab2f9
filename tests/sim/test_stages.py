"""The closed loop's stages one by one (quadawc.sim.stages), against hand calculations."""

import math

import numpy as np
import pytest

from quadawc import Vehicle
from quadawc.sim import layout, stages
from quadawc.sim.layout import M_CLEARANCE, M_MAX_CMD, M_MAX_SPEED, M_RESIDUAL, M_SATURATED, M_TILT, N_METRICS


def _state(**values):
    names = ("x", "y", "z", "U", "V", "W", "phi", "theta", "psi", "omega1", "omega2", "omega3")
    state = np.zeros(12)
    for name, value in values.items():
        state[names.index(name)] = value
    return state


@pytest.mark.parametrize("state, distance, clearance, step, expected", [
    (_state(), 1.0, 1.0, 10, layout.RUNNING),
    (_state(x=math.nan), 1.0, 1.0, 10, layout.DIVERGED),
    (_state(), math.inf, 1.0, 10, layout.DIVERGED),  # a distance too large for a float
    (_state(), 1.0, math.nan, 10, layout.DIVERGED),
    (_state(phi=math.pi / 2), 1.0, 1.0, 10, layout.TIPPED_OVER),
    (_state(theta=-math.pi / 2), 1.0, 1.0, 10, layout.TIPPED_OVER),
    (_state(theta=math.pi / 2 - 1e-9), 1.0, 1.0, 10, layout.RUNNING),
    (_state(), 1.0, 0.0, 10, layout.COLLIDED),
    (_state(), 0.05, 1.0, 10, layout.REACHED),  # goal tolerance 0.05 m, inclusive
    (_state(), 1.0, 1.0, 100, layout.TIMED_OUT),
    # When several hold, the order is diverged, tipped over, collided, reached, timed out.
    (_state(phi=2.0), 0.0, -1.0, 100, layout.TIPPED_OVER),
    (_state(), 0.0, -1.0, 100, layout.COLLIDED),
    (_state(), 0.0, 1.0, 100, layout.REACHED),
])
def test_terminate_names_the_first_reason_in_order(state, distance, clearance, step, expected):
    assert stages.terminate(state, distance, clearance, np.int64(step), 100, 0.05) == expected


def test_the_termination_codes_are_the_enums():
    assert [layout.REACHED, layout.COLLIDED, layout.TIPPED_OVER, layout.DIVERGED, layout.TIMED_OUT] == [0, 1, 2, 3, 4]
    assert layout.Termination(layout.TIPPED_OVER).label == "tipped_over"
    assert layout.RUNNING not in {int(t) for t in layout.Termination}


def test_pose_gives_the_rotation_of_eq_3_and_its_trig():
    phi, theta, psi = 0.3, -0.2, 1.1
    rotation, q_matrix = np.empty((3, 3)), np.empty((3, 3))
    trig = stages.pose(_state(phi=phi, theta=theta, psi=psi), rotation, q_matrix)
    assert trig == pytest.approx((math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi),
                                  math.cos(psi)), abs=1e-15)
    # O = R_x(phi) R_y(theta) R_z(psi) maps I to B (Z-Y-X Euler angles), built here by hand.
    cx, sx, cy, sy, cz, sz = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    r_x = np.array([[1, 0, 0], [0, cx, sx], [0, -sx, cx]])
    r_y = np.array([[cy, 0, -sy], [0, 1, 0], [sy, 0, cy]])
    r_z = np.array([[cz, sz, 0], [-sz, cz, 0], [0, 0, 1]])
    np.testing.assert_allclose(rotation, r_x @ r_y @ r_z, atol=1e-15)
    assert rotation[2, 2] == pytest.approx(cx * cy, abs=1e-15)  # cos of the tilt, which measure() folds in


def test_actuate_clips_each_propeller_of_the_strategys_command():
    params = Vehicle().params()
    top = params.max_squared_speed
    nominal = np.array([12.0, 0.1, -0.2, 0.01])
    change, wanted = (-1.0, 0.0, 0.05, 0.0), (1.5 * top, -100.0, 0.5 * top, top)
    awc, squared_cmd, commanded, squared = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    stages.actuate(True, nominal, change, wanted, params, awc, squared_cmd, commanded, squared)
    np.testing.assert_array_equal(awc, change)
    np.testing.assert_array_equal(squared_cmd, wanted)
    np.testing.assert_array_equal(commanded, nominal + np.array(change))
    np.testing.assert_array_equal(squared, [top, 0.0, 0.5 * top, top])


def test_without_saturation_the_command_acts_as_it_is():
    params = Vehicle().params()
    nominal, wanted = np.array([30.0, 2.0, -2.0, 0.5]), (1e7, -1e6, 3.0, 4.0)
    awc, squared_cmd, commanded, squared = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    stages.actuate(False, nominal, (0.0,) * 4, wanted, params, awc, squared_cmd, commanded, squared)
    np.testing.assert_array_equal(commanded, nominal)
    np.testing.assert_array_equal(squared, wanted)  # not clipped


def test_a_lagging_motor_moves_by_the_exact_first_order_step():
    params = Vehicle(motor_time_constant_s=0.05).params()
    speeds, target, squared = np.full(4, 500.0), np.empty(4), np.full(4, 600.0**2)
    stages.lag(speeds, target, squared, params, 1e-3)
    expected = 500.0 + 100.0 * (1.0 - math.exp(-1e-3 / 0.05))
    np.testing.assert_allclose(speeds, expected, rtol=1e-14)
    np.testing.assert_allclose(squared, expected**2, rtol=1e-14)
    np.testing.assert_array_equal(target, 600.0)


def test_measure_folds_extremes_and_counts_saturated_steps():
    metrics = np.zeros(N_METRICS)
    metrics[M_CLEARANCE], metrics[M_TILT] = math.inf, 1.0
    top = Vehicle(max_propeller_speed_rad_s=10.0).params()  # w_max^2 = 100
    inside, outside = np.full(4, 50.0), np.array([10.0, 20.0, 120.0, 30.0])
    stages.measure(metrics, True, inside, inside, inside, top, 0.0, 2.0, 0.9)
    assert metrics[M_SATURATED] == 0.0
    stages.measure(metrics, True, outside, inside, inside, top, 1e-9, 1.5, 0.95)  # the nominal wrench out of reach
    stages.measure(metrics, True, inside, np.array([-1.0, 0, 0, 0]), inside, top, 0.0, 3.0, 0.99)  # the command
    stages.measure(metrics, False, outside, outside, outside, top, 0.0, 3.0, 0.99)  # Case 1: never saturated
    assert metrics[M_SATURATED] == 2.0
    assert metrics[M_MAX_CMD] == 120.0 and metrics[M_MAX_SPEED] == 120.0
    assert metrics[M_RESIDUAL] == 1e-9 and metrics[M_CLEARANCE] == 1.5 and metrics[M_TILT] == 0.9


def test_guide_adds_the_attractive_velocity_at_the_desired_speed_to_the_repulsive():
    from quadawc.sim.pack import pack
    from quadawc.scenario.paper import paper

    scenario = paper(2)
    guidance = pack(scenario)[4]
    position, destination = np.array([0.0, 0.0, -2.0]), np.array([40.0, 30.0, -2.0])  # 50 m away
    repulsive, attractive, commanded = np.array([0.1, -0.2, 0.3]), np.empty(3), np.empty(3)
    stages.guide(repulsive, position, destination, guidance, attractive, commanded)
    speed = scenario.guidance.desired_speed_m_s
    np.testing.assert_allclose(attractive, [0.8 * speed, 0.6 * speed, 0.0], rtol=1e-12)
    np.testing.assert_allclose(commanded, attractive + repulsive, rtol=1e-15)


def test_advance_integrates_free_fall_exactly():
    # No thrust, no wind: RK4 is exact for the quadratic z(t) = z0 + W0 t + g t^2 / 2 (z down).
    params = Vehicle().params()
    state = _state(z=-10.0, W=1.0)
    wind_block = np.zeros((4, 3))
    length = stages.advance(state, (0.0, 1.0, 0.0, 1.0, 0.0, 1.0), False, np.zeros(4), np.zeros(4), np.zeros(4),
                            np.zeros(4), wind_block, np.int64(0), params, 4, 0.025)
    t = 0.1
    assert state[2] == pytest.approx(-10.0 + t + 0.5 * params.gravity * t * t, abs=1e-13)
    assert state[5] == pytest.approx(1.0 + params.gravity * t, abs=1e-13)
    assert length == pytest.approx(t + 0.5 * params.gravity * t * t, abs=1e-13)
