"""AWC gains designed from the coupled saturation (quadawc.design.awc_gains), against independent computations."""

import numpy as np
import pytest

from quadawc import Vehicle
from quadawc.control.awc import solve_static_awc
from quadawc.design.awc_gains import (GRID, box_loop_exact, command_set, delivered_wrench, design_awc_gains,
                                propeller_loop_exact, survival)


def test_the_81_region_enumeration_agrees_with_the_compiled_active_set_solver(vehicle):
    commands = command_set(vehicle)[::23]
    for k_A, k_a in ((1.0, 7.0), (3.98, 1.58), (0.1, 100.0)):
        q = propeller_loop_exact(vehicle, commands, k_A, k_a)
        assert not np.isnan(q).any()
        for command, qi in zip(commands, q):
            awc = np.empty(4)
            solve_static_awc(command, np.array([k_A, k_a, k_a, k_a]), vehicle.params(), awc)
            np.testing.assert_allclose(vehicle.mixer @ qi, command + awc, rtol=1e-9, atol=1e-9)


def test_the_box_loop_with_a_huge_thrust_gain_delivers_half_a_pure_roll_torque(vehicle):
    # By hand: T_cmd -> T_max, so every squared speed is w^2 +- d (d = tau1 / 4 k l); the two
    # above are clipped to w^2, the two below keep w^2 - d: tau1_del = 2 k l d = tau1 / 2.
    t_max = 4 * vehicle.thrust_coefficient * vehicle.max_propeller_speed_rad_s**2
    command = np.array([[1.5 * t_max, 0.2, 0.0, 0.0]])
    delivered = delivered_wrench(vehicle, command, 1e9, 7.0, "box")
    assert delivered[0, 1] == pytest.approx(0.1, rel=1e-6)
    assert delivered[0, 0] == pytest.approx(t_max - 2 * vehicle.thrust_coefficient * 0.2
                                            / (4 * vehicle.thrust_coefficient * vehicle.arm_length_m), rel=1e-6)
    s, _ = survival(vehicle, command, delivered)
    assert s[0] == pytest.approx(0.5, rel=1e-6)


def test_equal_gains_on_the_propellers_are_plain_clipping(vehicle):
    # With K = kappa I the loop is per propeller: q_i + kappa (q_i - clip(q_i)) = q_nom,i has clip(q) = clip(q_nom).
    commands = command_set(vehicle)
    clipped = np.clip(commands @ vehicle.inverse_mixer.T, 0, vehicle.max_propeller_speed_rad_s**2) @ vehicle.mixer.T
    np.testing.assert_allclose(delivered_wrench(vehicle, commands, 5.0, 5.0, "propeller"), clipped, atol=1e-9)
    _, given_away = survival(vehicle, commands, clipped)
    assert np.abs(given_away).max() < 1e-12


def test_the_box_loop_is_unaffected_by_torque_gains_when_no_torque_leaves_the_box(vehicle):
    commands = command_set(vehicle)  # torques at most the box's
    np.testing.assert_allclose(box_loop_exact(vehicle, commands, 2.0, 0.1), box_loop_exact(vehicle, commands, 2.0, 50))


def test_the_design_keeps_its_thrust_bound_and_beats_the_paper_gains_and_clipping():
    for deadzone in ("box", "propeller"):
        d = design_awc_gains(deadzone=deadzone)
        assert d.k_A in GRID and d.k_a in GRID
        assert d.worst_thrust_given_away <= d.thrust_margin
        assert d.thrust_margin == pytest.approx((4 * 7.5e-6 * 630**2 - 1.01 * 9.81) / (1.01 * 9.81))
        assert d.torque_survival > max(d.paper_torque_survival, d.clip_torque_survival)
        # The grid's best feasible survival, recomputed from its table.
        allowed = d.grid[:, :, 1] <= d.thrust_margin + 1e-12
        assert d.torque_survival >= d.grid[:, :, 0][allowed].max() * (1 - 0.005)
    # The propeller reading favours thrust giving way to torque: K_A > K_a.
    propeller = design_awc_gains(deadzone="propeller")
    assert propeller.k_A > propeller.k_a


def test_a_bad_design_request_says_what_is_wrong():
    with pytest.raises(ValueError, match="deadzone: expected 'box' or 'propeller'"):
        design_awc_gains(deadzone="coupled")
    with pytest.raises(ValueError, match="thrust_margin: must be a positive number"):
        design_awc_gains(thrust_margin=-1.0)
    with pytest.raises(ValueError, match="thrust_margin: must be a positive number"):
        design_awc_gains(Vehicle(mass_kg=1.3))  # 12.75 N to hover, 11.9 N at w_max: no margin
