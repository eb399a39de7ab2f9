"""Vehicle presets: each hovers at its hover speed, and each matches its source's raw numbers computed by hand."""

import dataclasses
import math

import numpy as np
import pytest

from quadawc import Gains, Scenario, Simulation, Vehicle, simulate
from quadawc.model.presets import (PRESETS, format_presets, inertia_scaled_k_omega, preset, preset_names, speed_margin,
                                   thrust_margin, thrust_to_weight)

G = 9.81  # quadawc's gravity, which every preset keeps


def test_the_paper_preset_is_the_default_vehicle_bit_for_bit():
    assert preset("paper") == Vehicle()
    assert repr(preset("paper")) == repr(Vehicle())


def test_crazyflie_hover_speed_and_thrust_to_weight_by_hand_from_rotorpy():
    # spencerfolk/rotorpy rotorpy/vehicles/crazyflie_params.py @ fd0c039:
    # 'mass': 0.03, 'k_eta': 2.3e-08 (N/(rad/s)^2), 'rotor_speed_max': 2500 (rad/s).
    mass, k_eta, rotor_speed_max = 0.03, 2.3e-08, 2500.0
    hover = math.sqrt(mass * G / (4 * k_eta))  # sqrt(0.2943 / 9.2e-8) = 1788.55 rad/s
    thrust_to_weight_by_hand = 4 * k_eta * rotor_speed_max**2 / (mass * G)  # 0.575 N / 0.2943 N = 1.954
    assert hover == pytest.approx(1788.55, abs=0.01)
    assert thrust_to_weight_by_hand == pytest.approx(1.9538, abs=1e-4)
    vehicle = preset("crazyflie-2")
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(hover, rel=1e-12)
    assert thrust_to_weight(vehicle) == pytest.approx(thrust_to_weight_by_hand, rel=1e-12)
    # The source's note: "k_thrust is inferred from 14.5 g thrust at 2500 rad/s" (one rotor).
    assert vehicle.max_propeller_thrust_n / G * 1000 == pytest.approx(14.5, rel=0.02)


def test_crazyflie_arm_and_torques_from_rotorpys_rotor_positions():
    # RotorPy puts rotor i at d * (+-0.70710678118, +-0.70710678118, 0) with d = 0.043 m: the roll
    # torque of two rotors on one side at w_max, the others stopped, is sum(y_i * k w_max^2).
    d, k_eta, k_m, w_max = 0.043, 2.3e-08, 7.8e-10, 2500.0
    roll_by_hand = 2 * (d * 0.70710678118) * k_eta * w_max**2
    vehicle = preset("crazyflie-2")
    squared = np.array([1.0, 0.0, 0.0, 1.0]) * w_max**2  # quadawc's rotors 1 and 4 raise tau_1
    wrench = vehicle.mixer @ squared
    assert wrench[1] == pytest.approx(roll_by_hand, rel=1e-12)
    assert (vehicle.mixer @ (np.array([1.0, 0.0, 1.0, 0.0]) * w_max**2))[3] == pytest.approx(2 * k_m * w_max**2)
    assert vehicle.motor_time_constant_s == 0.072 and math.isinf(vehicle.max_propeller_acceleration_rad_s2)


def test_hummingbird_by_hand_from_rotorpy():
    # rotorpy/vehicles/hummingbird_params.py @ 7e74ea7: 'mass': 0.500, 'k_eta': 5.57e-06,
    # 'rotor_speed_max': 1500, d = 0.17, 'tau_m': 0.005.
    vehicle = preset("hummingbird")
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(math.sqrt(0.5 * G / (4 * 5.57e-06)))  # 469.2
    assert thrust_to_weight(vehicle) == pytest.approx(4 * 5.57e-06 * 1500**2 / (0.5 * G))  # 10.22
    assert vehicle.arm_length_m == pytest.approx(0.17 / math.sqrt(2), rel=1e-10)
    assert vehicle.motor_time_constant_s == 0.005


def test_x500_by_hand_from_the_gazebo_model():
    # PX4/PX4-gazebo-models models/x500_base/model.sdf and models/x500/model.sdf @ 4551be4:
    # base_link 2.0 kg + 4 rotors of 0.016076923076923075 kg; motorConstant 8.54858e-06,
    # momentConstant 0.016, maxRotVelocity 1000, rotors at (+-0.174, +-0.174), timeConstantUp 0.0125.
    mass = 2.0 + 4 * 0.016076923076923075
    vehicle = preset("x500")
    assert vehicle.mass_kg == pytest.approx(mass, rel=1e-12)
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(math.sqrt(mass * G / (4 * 8.54858e-06)))  # 769.6
    assert thrust_to_weight(vehicle) == pytest.approx(4 * 8.54858e-06 * 1000**2 / (mass * G))  # 1.689
    assert vehicle.drag_coefficient == pytest.approx(0.016 * 8.54858e-06)
    assert vehicle.arm_length_m == 0.174 and vehicle.motor_time_constant_s == 0.0125
    # z about b3: base_link's 0.04 plus each rotor's own 2.65e-5 and m r^2 with r^2 = 2 * 0.174^2.
    assert vehicle.inertia_kg_m2[2] == pytest.approx(0.04 + 4 * (2.649858234714004e-05
                                                                 + 0.016076923076923075 * 2 * 0.174**2))
    assert 0.0217 < vehicle.inertia_kg_m2[0] < 0.025  # base_link's 0.02167 plus the rotors' 10 %


def test_px4_sih_by_hand_from_its_parameters():
    # PX4/PX4-Autopilot sih_params.yaml @ 676c4b0: SIH_MASS 1.0, SIH_T_MAX 5.0 N, SIH_Q_MAX 0.1 N m,
    # SIH_L_ROLL 0.2 m, SIH_T_TAU 0.05 s; thrust T_MAX u per rotor, u = (w / w_max)^2 with w_max = 1000.
    vehicle = preset("px4-sih-quadx")
    assert thrust_to_weight(vehicle) == pytest.approx(4 * 5.0 / (1.0 * G))  # 2.04, whatever w_max
    assert vehicle.max_propeller_thrust_n == pytest.approx(5.0)
    assert (vehicle.mixer @ np.full(4, 1000.0**2))[0] == pytest.approx(20.0)
    assert vehicle.drag_coefficient * 1000.0**2 == pytest.approx(0.1)
    assert vehicle.arm_length_m == 0.2 and vehicle.motor_time_constant_s == 0.05


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_hovers_at_its_hover_speed(name):
    """A flight to 1 mm below the start, no wind: the propellers stay at sqrt(m g / (4 k)), and it never tilts."""
    vehicle = preset(name)
    hover = math.sqrt(vehicle.mass_kg * vehicle.gravity_m_s2 / (4 * vehicle.thrust_coefficient))
    s = Scenario(vehicle=vehicle, start_m=(0, 0, -2), destination_m=(0, 0, -1.999), strategy="clip",
                 simulation=Simulation(duration_s=5.0, goal_tolerance_m=1e-4))
    r = simulate(s)
    speeds = r.columns_of("w1", "w2", "w3", "w4")
    assert r.reached and r.metrics["max_tilt_rad"] == 0.0
    assert len(speeds) > 100  # it flies, not ends at step 0
    np.testing.assert_allclose(speeds, hover, rtol=5e-4)
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(hover, rel=1e-12)
    assert speeds.max() < vehicle.max_propeller_speed_rad_s


def test_margins_and_the_table():
    paper = preset("paper")
    assert thrust_margin(paper) == pytest.approx(11.907 / (1.01 * G) - 1)  # the paper's 20 %
    assert speed_margin(paper) == pytest.approx(630 / 574.6912 - 1, rel=1e-5)
    table = format_presets()
    for name in PRESETS:
        assert name in table
    assert "fd0c03966a00be2c938b95ca1b61ccddf575973b" in table  # the commit read is cited


def test_an_unknown_preset_is_one_line_naming_the_field_and_the_known_names():
    with pytest.raises(ValueError) as error:
        preset("crazyflie", "vehicle")
    message = str(error.value)
    assert message.startswith("vehicle: unknown vehicle preset 'crazyflie'; expected one of paper, crazyflie-2")
    assert "\n" not in message and all(name in message for name in PRESETS)
    with pytest.raises(ValueError, match="unknown vehicle preset 'xx"):
        preset("x" * 10_000)  # a long name is cut in the message


def test_inertia_scaled_k_omega_keeps_the_rate_loop():
    paper_rates = np.linalg.solve(np.diag(Vehicle().inertia_kg_m2), np.array(Gains().k_omega))
    for name, item in PRESETS.items():
        k_omega = np.array(inertia_scaled_k_omega(Gains().k_omega, item.vehicle))
        np.testing.assert_allclose(np.linalg.solve(np.diag(item.vehicle.inertia_kg_m2), k_omega), paper_rates,
                                   rtol=1e-12)
        dataclasses.replace(Gains(), k_omega=inertia_scaled_k_omega(Gains().k_omega, item.vehicle))  # a valid Gains
