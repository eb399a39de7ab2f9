"""Rotor layouts: the effectiveness matrix, hover, the N-rotor AWC loop and motor failures.

Expected values come from hand calculations (rotor geometry, m g / (N k)), from an
independent solver (SciPy's root finder for the AWC's algebraic loop, SciPy's linear
program for what a failed hexacopter can hold), and from the quad-X kernel, whose
equations are written out: the N-rotor code flying the quad-X must agree with it.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import linprog, root

import quadawc
from quadawc.control.awc import solve_static_awc_loop
from quadawc.model.rotors import MAX_ROTORS, QUAD_X, ROTOR_LAYOUTS, RotorLayout
from quadawc.model.saturation import MIXER_SIGNS, saturate_wrench
from quadawc.model.vehicle import RotorParams, Vehicle, VehicleParams
from quadawc.scenario.config import ConfigError, scenario_from_dict
from quadawc.scenario.paper import paper
from quadawc.scenario.scenario import MotorFailure
from quadawc.sim.pack import vehicle_schedule
from quadawc.sim.stepper import Flight


def test_the_quad_x_layout_is_the_papers_mixer_entry_for_entry():
    vehicle = Vehicle()
    k, l, b = vehicle.thrust_coefficient, vehicle.arm_length_m, vehicle.drag_coefficient
    np.testing.assert_array_equal(QUAD_X.effectiveness(k, l, b), np.diag([k, k * l, k * l, b]) @ MIXER_SIGNS)
    assert vehicle.is_quad_x and isinstance(vehicle.params(), VehicleParams)
    assert isinstance(Vehicle(rotor_layout="hexa-x").params(), RotorParams)


def test_hexa_x_effectiveness_from_the_rotor_geometry_by_hand():
    vehicle = Vehicle(rotor_layout="hexa-x")
    k, l, b = vehicle.thrust_coefficient, vehicle.arm_length_m, vehicle.drag_coefficient
    m = vehicle.mixer
    assert m.shape == (4, 6)
    for i in range(6):
        angle = math.radians(-30.0 + 60.0 * i)
        x, y = math.sqrt(2.0) * l * math.cos(angle), math.sqrt(2.0) * l * math.sin(angle)
        # Thrust -k q b3 at (x, y, 0): torque r x F = (-y k q, x k q, 0); drag torque +-b q about b3.
        np.testing.assert_allclose(m[:, i], [k, -y * k, x * k, b * (1 if i % 2 == 0 else -1)], rtol=1e-12, atol=1e-18)
    # The allocation is a right inverse of the effectiveness.
    np.testing.assert_allclose(m @ vehicle.inverse_mixer, np.eye(4), atol=1e-9)


@pytest.mark.parametrize("layout, rotors", [("quad-x", 4), ("quad-plus", 4), ("hexa-x", 6), ("octo-x", 8)])
def test_every_layout_hovers_at_its_hover_speed(layout, rotors):
    vehicle = Vehicle(rotor_layout=layout)
    hand = math.sqrt(vehicle.mass_kg * vehicle.gravity_m_s2 / (rotors * vehicle.thrust_coefficient))
    assert vehicle.rotors == rotors
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(hand, rel=1e-12)
    assert vehicle.max_thrust_n == pytest.approx(rotors * vehicle.thrust_coefficient * 630.0**2)
    # A flight to 1 mm below the start, no wind: the propellers stay at the hover speed.
    scenario = quadawc.Scenario(vehicle=vehicle, start_m=(0, 0, -2), destination_m=(0, 0, -1.999), strategy="clip",
                                simulation=quadawc.Simulation(duration_s=5.0, goal_tolerance_m=1e-4))
    result = quadawc.simulate(scenario)
    speeds = result.columns_of(*(f"w{i + 1}" for i in range(rotors)))
    assert result.reached and result.metrics["max_tilt_rad"] == 0.0 and len(speeds) > 100
    np.testing.assert_allclose(speeds, hand, rtol=5e-4)
    assert [c for c in result.columns if c[0] == "w" and c[1:].isdigit()] == [f"w{i + 1}" for i in range(rotors)]


def test_saturation_of_a_layout_clips_each_rotor():
    vehicle = Vehicle(rotor_layout="octo-x")
    params = vehicle.params()
    wrench = np.array([30.0, 0.4, -0.2, 0.05])  # more thrust than the octocopter has
    squared, delivered = np.empty(MAX_ROTORS), np.empty(4)
    saturate_wrench(wrench, params, squared, delivered)
    q = vehicle.inverse_mixer @ wrench
    np.testing.assert_allclose(squared[:8], np.clip(q, 0.0, 630.0**2), rtol=1e-12)
    np.testing.assert_allclose(delivered, vehicle.mixer @ np.clip(q, 0.0, 630.0**2), rtol=1e-12)


@pytest.mark.parametrize("layout", ["hexa-x", "octo-x", "quad-plus"])
def test_the_n_rotor_awc_loop_solves_what_an_independent_root_finder_solves(layout):
    vehicle = Vehicle(rotor_layout=layout)
    params = vehicle.params()
    gains = (0.8, 1.5, 1.5, 0.6)
    upper = params.limits
    lower = (0.0,) * MAX_ROTORS
    b, a = vehicle.mixer, vehicle.inverse_mixer
    top = np.array(upper[:vehicle.rotors])
    rng = np.random.default_rng(3)
    saturated = 0
    for _ in range(25):
        nominal = (rng.uniform(0.5, 1.6) * vehicle.max_thrust_n, *rng.normal(0.0, 0.25, 2), rng.normal(0.0, 0.05))
        residual, awc, _ = solve_static_awc_loop(nominal, gains, ((0.0,) * 4,) * 4, params, lower, upper, (0, 0, 0, 0))

        def loop(u_a):  # u_A + K Dz(u_nom + u_A), Dz(v) = v - B clip(A v)
            v = np.asarray(nominal) + u_a
            return u_a + np.asarray(gains) * (v - b @ np.clip(a @ v, 0.0, top))

        # The loop evaluated in NumPy at the compiled solution, and solved again by Levenberg-Marquardt.
        assert residual < 1e-9 and np.max(np.abs(loop(np.asarray(awc)))) < 1e-9
        independent = root(loop, np.zeros(4), method="lm", options={"xtol": 1e-15, "ftol": 1e-15})
        assert np.max(np.abs(loop(independent.x))) < 1e-9
        np.testing.assert_allclose(awc, independent.x, atol=1e-7 * vehicle.max_thrust_n)
        saturated += any(abs(v) > 1e-6 for v in awc)
    assert saturated >= 15  # most of the draws are beyond the rotors' reach: the loop has work to do


@pytest.mark.parametrize("strategy", ["clip", "paper-static", "dynamic", "px4", "px4-airmode2", "paper-static-rate"])
def test_the_n_rotor_kernel_flies_the_quad_x_as_the_quad_x_kernel_does(strategy):
    # A motor failure after the flight's end sends the quad-X through the N-rotor code (pinv
    # allocation, the loop solved in wrench coordinates): the same flight, to rounding.
    base = dataclasses.replace(paper(3, duration_s=12.0), strategy=strategy, awc_deadzone="propeller")
    lagging = dataclasses.replace(base.vehicle, motor_time_constant_s=0.02, max_propeller_acceleration_rad_s2=3e4)
    for scenario in (base, dataclasses.replace(base, vehicle=lagging, awc_deadzone="box")):
        quad = quadawc.simulate(scenario, log="full")
        generic_scenario = dataclasses.replace(scenario, motor_failures=(MotorFailure(1, 1000.0),))
        assert isinstance(vehicle_schedule(generic_scenario)[0][1], RotorParams)
        generic = quadawc.simulate(generic_scenario, log="full")
        assert generic.termination is quad.termination
        assert generic.columns == quad.columns and generic.data.shape == quad.data.shape
        np.testing.assert_allclose(generic.positions, quad.positions, atol=1e-9)
        np.testing.assert_allclose(generic.column("w1"), quad.column("w1"), atol=1e-6)


def test_px4_cascade_on_the_n_rotor_kernel_flies_the_quad_x_as_the_quad_x_kernel_does():
    scenario = dataclasses.replace(paper(3, duration_s=5.0), strategy="px4", controller="px4")
    quad = quadawc.simulate(scenario, log="full")
    generic = quadawc.simulate(dataclasses.replace(scenario, motor_failures=(MotorFailure(2, 99.0),)), log="full")
    np.testing.assert_allclose(generic.positions, quad.positions, atol=1e-9)
    np.testing.assert_allclose(generic.column("px4_rate_integral_x"), quad.column("px4_rate_integral_x"), atol=1e-9)


def test_a_failed_rotor_stops_from_its_step_and_the_others_hold_the_hexacopter():
    # A failed hexacopter rotor: hover is still possible (an independent linear program finds
    # squared speeds in [0, w_max^2] for the five others), and PX4's allocator, which drops the
    # rotor from its effectiveness as PX4 does on a motor failure, keeps flying.
    vehicle = Vehicle(rotor_layout="hexa-x")
    keep = [i for i in range(6) if i != 3]
    program = linprog(np.zeros(5), A_eq=vehicle.mixer[:, keep], b_eq=[vehicle.hover_thrust_n, 0, 0, 0],
                      bounds=[(0, 630.0**2)] * 5)
    assert program.status == 0
    base = dataclasses.replace(paper(3, duration_s=30.0), vehicle=vehicle)
    failure = (MotorFailure(4, 5.0),)
    px4 = quadawc.simulate(dataclasses.replace(base, strategy="px4", motor_failures=failure), log="full")
    clip = quadawc.simulate(dataclasses.replace(base, strategy="clip", motor_failures=failure), log="full")
    healthy = quadawc.simulate(dataclasses.replace(base, strategy="px4"), log="summary")
    step = int(round(5.0 * base.simulation.control_rate_hz))
    w4 = px4.column("w4")
    assert np.all(w4[step:] == 0.0) and np.all(w4[:step] > 0.0)
    assert px4.reached and healthy.reached
    assert not clip.reached and clip.termination in (quadawc.Termination.TIPPED_OVER, quadawc.Termination.COLLIDED)


def test_a_limited_rotor_is_clipped_to_its_fraction_of_w_max():
    scenario = dataclasses.replace(paper(2, duration_s=3.0), vehicle=Vehicle(rotor_layout="octo-x"), strategy="px4",
                                   motor_failures=(MotorFailure(3, 0.5, speed_fraction=0.5),))
    result = quadawc.simulate(scenario, log="full")
    t = result.time
    assert np.max(result.column("w3")[t >= 0.5]) <= 0.5 * 630.0 + 1e-9
    assert np.max(result.column("w3")[t < 0.5]) > 0.5 * 630.0


def test_a_flight_with_a_failure_in_pieces_equals_it_at_once():
    scenario = dataclasses.replace(paper(3, duration_s=4.0), vehicle=Vehicle(rotor_layout="hexa-x"), strategy="px4",
                                   motor_failures=(MotorFailure(2, 1.5), MotorFailure(5, 2.0, 0.8)))
    whole = quadawc.simulate(scenario, log="full")
    flight = Flight(scenario, log="full")
    pieces, index = [1, 13, 300], 0
    while not flight.advance(pieces[index % 3]):
        index += 1
    pieced = flight.result()
    np.testing.assert_array_equal(pieced.data, whole.data)
    assert pieced.metrics == whole.metrics and pieced.columns == whole.columns


def test_layouts_and_failures_from_a_scenario_file_and_their_errors():
    scenario = scenario_from_dict({"vehicle": {"rotor_layout": "hexa-x"}, "strategy": "px4",
                                   "motor_failures": [{"rotor": 6, "time_s": 2.0, "speed_fraction": 0.25}]})
    assert scenario.vehicle.rotors == 6 and scenario.motor_failures == (MotorFailure(6, 2.0, 0.25),)
    custom = scenario_from_dict({"vehicle": {"rotor_layout": {"name": "wide-x", "positions": [[1, -2], [1, 2], [-1, 2],
                                                                                             [-1, -2]],
                                                              "spins": [1, -1, 1, -1]}}})
    assert custom.vehicle.layout == RotorLayout("wide-x", ((1, -2), (1, 2), (-1, 2), (-1, -2)), (1, -1, 1, -1))
    cases = [
        ({"vehicle": {"rotor_layout": "tri"}}, "vehicle.rotor_layout: expected one of 'quad-x'"),
        ({"vehicle": {"rotor_layout": {"positions": [[1, 0]] * 4, "spins": [1, -1, 1, -1]}}}, "rank below 4"),
        ({"vehicle": {"rotor_layout": {"positions": [[1, 0], [0, 1], [-1, 0]], "spins": [1, -1, 1]}}},
         "vehicle.rotor_layout.positions: expected 4 to 8"),
        ({"vehicle": {"rotor_layout": {"positions": [[1, 0], [0, 1], [-1, 0], [0, -1]], "spins": [1, 1, 2, -1]}}},
         "vehicle.rotor_layout.spins[2]: expected +1 or -1"),
        ({"vehicle": {"rotor_layout": {"positions": [[1, 0], [0, 1], [-1, 0], [0, -1]]}}}, "missing key 'spins'"),
        ({"motor_failures": [{"rotor": 5, "time_s": 1.0}]}, "motor_failures[0].rotor: 5 is not a rotor"),
        ({"motor_failures": [{"rotor": 1, "time_s": 1.0, "speed_fraction": 1.5}]}, "speed_fraction"),
        ({"motor_failures": [{"rotor": 1}]}, "missing key 'time_s'"),
        ({"motor_failures": {"rotor": 1}}, "expected an array of tables"),
        ({"vehicle": {"rotor_layout": "hexa-x"}, "strategy": "betaflight"}, "quad-X"),
    ]
    for data, message in cases:
        with pytest.raises(ConfigError) as error:
            scenario_from_dict(data, "s.toml")
        assert message in str(error.value), (data, str(error.value))


def test_layouts_that_ship():
    assert set(ROTOR_LAYOUTS) == {"quad-x", "quad-plus", "hexa-x", "octo-x"}
    for name, layout in ROTOR_LAYOUTS.items():
        assert layout.name == name and sum(layout.spins) == 0
        radius = np.hypot(*np.array(layout.positions).T)
        np.testing.assert_allclose(radius, math.sqrt(2.0), rtol=1e-12)  # the quad-X's rotor circle
