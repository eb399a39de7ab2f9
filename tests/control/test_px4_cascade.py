"""PX4's controller cascade as one step for the kernel, and its normalisation (quadawc.control.px4).

References that do not come from the cascade: PX4's allocator normalisation as
:func:`quadawc.strategies.px4.control_allocation_scale` computes it (itself checked against
PX4's allocator unit test); the hover equilibrium m g by hand; the vehicle's own dynamics
(:mod:`quadawc.model`) for a closed-loop flight on PX4's default gains.
"""

import math

import numpy as np
import pytest

from quadawc.control.px4 import (
    Px4Parameters,
    Px4Setpoint,
    initial_integrators,
    px4_cascade_step,
    px4_normalisation,
    px4_normalisation_from_vehicle,
    saturation_flags_from_unallocated,
)
from quadawc.control.px4.matrix import quaternion_from_euler
from quadawc.model.integrate import rk4_step
from quadawc.model.saturation import saturate_wrench
from quadawc.model.vehicle import Vehicle
from quadawc.strategies.px4 import control_allocation_scale, px4_allocate, px4_work

NONE = (False, False, False)
ZERO = (0.0, 0.0, 0.0)
NAN3 = (math.nan,) * 3


def hold(position, yaw=0.0):
    return Px4Setpoint(tuple(position), ZERO, NAN3, yaw, math.nan)


def px4_scale(vehicle):
    """PX4's allocator scale of the vehicle, through quadawc's port of the allocator."""
    mix = np.zeros((4, 6))
    inverse = vehicle.inverse_mixer / vehicle.max_propeller_speed_rad_s**2
    mix[:, 0:3] = inverse[:, 1:4]
    mix[:, 5] = -inverse[:, 0]
    scale = np.zeros(6)
    control_allocation_scale(mix, True, scale)
    return scale


@pytest.mark.parametrize("vehicle", [Vehicle(), Vehicle(mass_kg=0.5, arm_length_m=0.2, max_propeller_speed_rad_s=900.0)],
                         ids=["paper", "other"])
def test_normalisation_is_px4s_allocator_scale(vehicle):
    scale = px4_scale(vehicle)
    units = px4_normalisation_from_vehicle(vehicle)
    assert units.thrust_unit_n == pytest.approx(1.0 / scale[5], rel=1e-12)
    assert units.torque_unit_nm == pytest.approx(tuple(1.0 / scale[0:3]), rel=1e-12)
    # for the quad: the maximum thrust, sqrt(2) times the largest roll torque, twice the largest yaw torque
    k, l, b, w2 = (vehicle.thrust_coefficient, vehicle.arm_length_m, vehicle.drag_coefficient,
                   vehicle.max_propeller_speed_rad_s**2)
    assert units.thrust_unit_n == pytest.approx(vehicle.max_thrust_n, rel=1e-12)
    assert units.torque_unit_nm == pytest.approx((2 * math.sqrt(2) * k * l * w2,) * 2 + (4 * b * w2,), rel=1e-12)


def test_normalisation_takes_any_rotor_count():
    # six rotors at 60 degrees, alternating spin: the pseudo-inverse of the effectiveness
    angles = np.radians(np.arange(6) * 60.0 + 30.0)
    effectiveness = np.array([np.ones(6), -np.sin(angles), np.cos(angles), np.tile([1.0, -1.0], 3) * 0.05])
    units = px4_normalisation(np.linalg.pinv(effectiveness), 1.0)
    assert units.thrust_unit_n == pytest.approx(6.0)


def test_hover_is_m_g_with_no_torque():
    vehicle = Vehicle()
    params = Px4Parameters().for_vehicle(vehicle)
    state = np.zeros(12)
    state[2] = -1.0
    thrust, torque, integrators, log = px4_cascade_step(state, ZERO, ZERO, hold((0.0, 0.0, -1.0)),
                                                        initial_integrators(), params, NONE, NONE, 0.004)
    assert thrust == pytest.approx(vehicle.mass_kg * vehicle.gravity_m_s2, rel=1e-12)
    assert torque == (0.0, 0.0, 0.0)
    assert integrators == initial_integrators()
    assert log.valid and log.attitude_setpoint == (1.0, 0.0, 0.0, 0.0)


def test_normalised_torque_passes_px4s_allocator_unchanged():
    vehicle = Vehicle()
    params = Px4Parameters().for_vehicle(vehicle)
    state = np.zeros(12)
    state[6:9] = (0.02, -0.01, 0.05)  # a small attitude error: a small torque
    thrust, torque, _, log = px4_cascade_step(state, ZERO, ZERO, hold(ZERO), initial_integrators(), params, NONE,
                                              NONE, 0.004)
    squared = np.zeros(4)
    unallocated = px4_allocate(np.array([thrust, *torque]), vehicle.params(), 0, px4_work(), squared)
    assert np.abs(unallocated).max() < 1e-9
    assert saturation_flags_from_unallocated(tuple(unallocated), params) == (NONE, NONE)
    # the allocator's normalised controls are the cascade's (control = wrench * scale)
    scale = px4_scale(vehicle)
    assert np.array(torque) * scale[0:3] == pytest.approx(log.torque_normalised, rel=1e-12)
    assert thrust * scale[5] == pytest.approx(log.thrust_normalised, rel=1e-12)


def test_saturation_flags_from_an_allocators_unallocated_wrench():
    params = Px4Parameters().for_vehicle(Vehicle())
    unit = params.torque_unit_nm
    flags = saturation_flags_from_unallocated((3.0, 0.1 * unit[0], 0.0, -0.1 * unit[2]), params)
    assert flags == ((True, False, False), (False, False, True))


def test_saturation_freeze_and_its_switch():
    vehicle = Vehicle()
    state = np.zeros(12)
    state[6] = -0.3  # rolled left: the rate loop asks for positive roll
    args = (ZERO, ZERO, hold(ZERO), initial_integrators())
    positive = (True, False, False)
    frozen = Px4Parameters().for_vehicle(vehicle)
    _, _, integrators, log = px4_cascade_step(state, *args, frozen, positive, NONE, 0.004)
    assert integrators.rate[0] == 0.0 and log.rate_integrator_frozen == positive
    free = Px4Parameters().for_vehicle(vehicle, saturation_freeze=False)
    _, _, integrators, log = px4_cascade_step(state, *args, free, positive, NONE, 0.004)
    assert integrators.rate[0] > 0.0 and log.rate_integrator_frozen == NONE


def test_compiled_equals_pure_python():
    params = Px4Parameters().for_vehicle(Vehicle())
    state = (0.3, -0.2, -0.8, 0.5, 0.1, -0.2, 0.05, -0.1, 0.4, 0.2, -0.3, 0.1)
    setpoint = Px4Setpoint((1.0, 2.0, -1.0), (0.1, 0.0, 0.0), NAN3, 0.3, 0.1)
    integrators = initial_integrators()._replace(rate=(0.01, -0.02, 0.0), velocity=(0.1, 0.0, -0.2))
    args = (state, (0.1, 0.2, 0.0), (0.5, -0.5, 0.1), setpoint, integrators, params, (False, True, False), NONE, 0.004)
    compiled = px4_cascade_step(*args)
    python = getattr(px4_cascade_step, "py_func", px4_cascade_step)(*args)
    np.testing.assert_allclose(compiled[0], python[0], rtol=1e-12)
    np.testing.assert_allclose(compiled[1], python[1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.concatenate(compiled[2]), np.concatenate(python[2]), rtol=1e-12, atol=1e-15)


def test_default_px4_gains_fly_the_paper_vehicle_to_a_setpoint():
    # Closed loop on the vehicle's dynamics (RK4) and per-propeller saturation, 250 Hz.
    vehicle = Vehicle()
    vehicle_params = vehicle.params()
    params = Px4Parameters().for_vehicle(vehicle)
    dt, goal = 0.004, (1.0, 0.0, -1.0)
    state = np.zeros(12)
    integrators, positive, negative = initial_integrators(), NONE, NONE
    previous = state.copy()
    squared, delivered, no_force = np.zeros(4), np.zeros(4), np.zeros(3)
    max_tilt = 0.0
    for _ in range(int(5.0 / dt)):
        acceleration = tuple((state[3:6] - previous[3:6]) / dt)
        angular_acceleration = tuple((state[9:12] - previous[9:12]) / dt)
        previous = state.copy()
        thrust, torque, integrators, _ = px4_cascade_step(state, acceleration, angular_acceleration, hold(goal),
                                                          integrators, params, positive, negative, dt)
        wrench = np.array([thrust, *torque])
        saturate_wrench(wrench, vehicle_params, squared, delivered)
        positive, negative = saturation_flags_from_unallocated(tuple(wrench - delivered), params)
        rk4_step(state, delivered.copy(), no_force, vehicle_params, dt, state)
        max_tilt = max(max_tilt, abs(state[6]), abs(state[7]))
    assert np.linalg.norm(state[0:3] - goal) < 0.05
    assert np.abs(state[3:6]).max() < 0.1
    assert max_tilt < math.radians(45.0)  # MPC_TILTMAX_AIR


def test_attitude_of_the_state_is_pxs_euler_quaternion():
    # The cascade reads the state's Euler angles as PX4's Eulerf: a yawed hover asks for no torque.
    params = Px4Parameters().for_vehicle(Vehicle())
    state = np.zeros(12)
    state[8] = 1.0
    _, torque, _, log = px4_cascade_step(state, ZERO, ZERO, hold(ZERO, yaw=1.0), initial_integrators(), params,
                                         NONE, NONE, 0.004)
    assert np.abs(torque).max() < 1e-12
    np.testing.assert_allclose(log.attitude_setpoint, quaternion_from_euler(0.0, 0.0, 1.0), atol=1e-12)
