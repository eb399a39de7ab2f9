"""The AWC's readings: box or propeller deadzone, exact, delayed or open loop (quadawc.control.awc.static_awc)."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Vehicle, simulate
from quadawc.control.awc import (BOX_DEADZONE, DELAYED_LOOP, EXACT_LOOP, OPEN_LOOP, PROPELLER_DEADZONE, box_limits,
                         loop_matrix, static_awc)
from quadawc.scenario.config import ConfigError, scenario_from_dict
from quadawc.scenario.paper import paper

# The paper's vehicle, by hand: k = 7.5e-6 N/(rad/s)^2, l = 0.1185 m, b = 1.4e-7 N m/(rad/s)^2, w_max = 630 rad/s.
W2 = 630.0**2
T_MAX = 4 * 7.5e-6 * W2  # 11.907 N
TAU12_MAX = 2 * 7.5e-6 * 0.1185 * W2  # 0.70549 N m
TAU3_MAX = 2 * 1.4e-7 * W2  # 0.111132 N m
BOX_LOWER = (0.0, -TAU12_MAX, -TAU12_MAX, -TAU3_MAX)
BOX_UPPER = (T_MAX, TAU12_MAX, TAU12_MAX, TAU3_MAX)
FOUR = (0.0, 0.0, 0.0, 0.0)
NO_GUESS = (0, 0, 0, 0)


def awc_of(nominal, gains, deadzone, loop, previous=FOUR, box=(BOX_LOWER, BOX_UPPER)):
    vehicle = Vehicle().params()
    g = loop_matrix(np.array(gains, dtype=float), np.empty((4, 4)))
    residual, awc, _ = static_awc(tuple(map(float, nominal)), tuple(map(float, gains)), tuple(map(tuple, g)),
                                  vehicle, FOUR, (W2,) * 4, box[0], box[1], False, deadzone, loop,
                                  tuple(map(float, previous)), NO_GUESS)
    return residual, np.array(awc)


def paper_mixer():
    k, kl, b = 7.5e-6, 7.5e-6 * 0.1185, 1.4e-7
    signs = np.array([[1, 1, 1, 1], [1, -1, -1, 1], [1, 1, -1, -1], [1, -1, 1, -1]], dtype=float)
    return np.diag([k, kl, kl, b]) @ signs


def propeller_deadzone_by_hand(v):
    m = paper_mixer()
    q = np.linalg.solve(m, v)
    return v - m @ np.clip(q, 0.0, W2)


def test_the_box_is_the_channel_limits_of_the_paper():
    lower, upper = box_limits(FOUR, (W2,) * 4, Vehicle().params())
    np.testing.assert_allclose(lower, BOX_LOWER, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(upper, BOX_UPPER, rtol=1e-14)
    np.testing.assert_allclose(upper, (11.907, 0.70549, 0.70549, 0.111132), rtol=1e-6)
    # What a scenario uses, derived from the vehicle, or given.
    lower, upper = paper(3).awc_box()
    assert lower + upper == pytest.approx(BOX_LOWER + BOX_UPPER, rel=1e-14)
    given_box = dataclasses.replace(paper(3), awc_box_limits=(10.0, 0.5, 0.4, 0.1))
    assert given_box.awc_box() == ((0.0, -0.5, -0.4, -0.1), (10.0, 0.5, 0.4, 0.1))


def test_a_narrower_squared_speed_box_narrows_each_channel_to_its_extremes():
    lower, upper = (1e5, 2e5, 0.0, 3e5), (3e5, W2, 1e5, W2)
    box_lower, box_upper = box_limits(lower, upper, Vehicle().params())
    # Brute force over the 16 corners of the squared speeds' box (the mixer is linear).
    corners = np.array([[(upper if (c >> i) & 1 else lower)[i] for i in range(4)] for c in range(16)])
    wrenches = corners @ paper_mixer().T
    np.testing.assert_allclose(box_lower, wrenches.min(axis=0), rtol=1e-12)
    np.testing.assert_allclose(box_upper, wrenches.max(axis=0), rtol=1e-12)


@given(st.tuples(st.floats(-5, 30), st.floats(-2, 2), st.floats(-2, 2), st.floats(-0.4, 0.4)),
       st.tuples(st.floats(0, 50), st.floats(0, 50), st.floats(0, 50), st.floats(0, 50)))
@settings(max_examples=200, deadline=None)
def test_the_exact_box_loop_is_its_closed_form_and_solves_the_loop(nominal, gains):
    residual, awc = awc_of(nominal, gains, BOX_DEADZONE, EXACT_LOOP)
    u, k = np.array(nominal), np.array(gains)
    deadzone = u - np.clip(u, BOX_LOWER, BOX_UPPER)
    np.testing.assert_allclose(awc, -k / (1 + k) * deadzone, rtol=1e-12, atol=1e-12)
    # u_A = -K Dz_box(u_nom + u_A), checked with NumPy's clip.
    total = u + awc
    np.testing.assert_allclose(awc, -k * (total - np.clip(total, BOX_LOWER, BOX_UPPER)), atol=1e-9)
    assert residual < 1e-9


def test_each_loop_treatment_by_hand_on_the_box():
    nominal, gains = (14.0, 0.9, -0.1, 0.05), (1.0, 7.0, 7.0, 7.0)
    excess = np.array([14.0 - T_MAX, 0.9 - TAU12_MAX, 0.0, 0.0])  # Dz_box(u_nom)
    _, exact = awc_of(nominal, gains, BOX_DEADZONE, EXACT_LOOP)
    np.testing.assert_allclose(exact, [-excess[0] / 2, -7 / 8 * excess[1], 0.0, 0.0], atol=1e-12)
    residual, opened = awc_of(nominal, gains, BOX_DEADZONE, OPEN_LOOP)
    np.testing.assert_allclose(opened, [-excess[0], -7 * excess[1], 0.0, 0.0], atol=1e-12)
    # Its residual |u_A + K Dz(u_nom + u_A)|: u_nom + u_A is inside the box in thrust (11.907 - 0 = T_max - 2.093 + ...)
    total = np.array(nominal) + opened
    by_hand = np.abs(opened + np.array(gains) * (total - np.clip(total, BOX_LOWER, BOX_UPPER))).max()
    assert residual == pytest.approx(by_hand, rel=1e-12)
    assert residual > 0.1
    previous = (-1.0, 0.3, 0.0, 0.0)
    _, delayed = awc_of(nominal, gains, BOX_DEADZONE, DELAYED_LOOP, previous)
    # Dz_box(u_nom + u_A(k-1)) = (13 - T_max, 1.2 - tau_max, 0, 0)
    np.testing.assert_allclose(delayed, [-(13.0 - T_MAX), -7 * (1.2 - TAU12_MAX), 0.0, 0.0], atol=1e-12)


def test_each_loop_treatment_by_hand_on_the_propellers():
    nominal, gains = np.array([14.0, 0.3, -0.2, 0.02]), np.array([1.0, 7.0, 7.0, 7.0])
    _, opened = awc_of(nominal, gains, PROPELLER_DEADZONE, OPEN_LOOP)
    np.testing.assert_allclose(opened, -gains * propeller_deadzone_by_hand(nominal), atol=1e-12)
    previous = np.array([-0.5, -0.1, 0.05, 0.0])
    _, delayed = awc_of(nominal, gains, PROPELLER_DEADZONE, DELAYED_LOOP, previous)
    np.testing.assert_allclose(delayed, -gains * propeller_deadzone_by_hand(nominal + previous), atol=1e-12)
    residual, exact = awc_of(nominal, gains, PROPELLER_DEADZONE, EXACT_LOOP)
    np.testing.assert_allclose(exact, -gains * propeller_deadzone_by_hand(nominal + exact), atol=1e-9)
    assert residual < 1e-9
    # All four propellers saturate here: the exact loop leaves no torque (the mechanism of the propeller reading).
    delivered = paper_mixer() @ np.clip(np.linalg.solve(paper_mixer(), nominal + exact), 0, W2)
    np.testing.assert_allclose(delivered, [T_MAX, 0.0, 0.0, 0.0], atol=1e-9)


def column(result, name):
    return result.column(name)


@pytest.mark.parametrize("deadzone", ["box", "propeller"])
@pytest.mark.parametrize("loop", ["exact", "delayed", "open"])
def test_the_flights_logged_awc_term_follows_its_reading(deadzone, loop):
    scenario = dataclasses.replace(paper(3, duration_s=0.6), awc_deadzone=deadzone, awc_loop=loop)
    result = simulate(scenario, log="full")
    nominal = result.columns_of("T_beta", "T_c", "tau_beta1", "tau_beta2", "tau_beta3")
    u = np.column_stack([nominal[:, 0] + nominal[:, 1], nominal[:, 2:] + result.columns_of("tau_c1", "tau_c2",
                                                                                         "tau_c3")])
    awc = result.columns_of("T_A", "tau_A1", "tau_A2", "tau_A3")
    k = np.array([1.0, 7.0, 7.0, 7.0])
    saturated = 0
    for i in range(len(u)):
        previous = awc[i - 1] if i > 0 else np.zeros(4)
        v = {"exact": u[i] + awc[i], "delayed": u[i] + previous, "open": u[i]}[loop]
        if not np.all(np.abs(v) < 1e200):  # the delayed propeller loop diverges (a termination of its own)
            assert (deadzone, loop) == ("propeller", "delayed") and result.termination.label == "diverged"
            break
        if deadzone == "box":
            dz = v - np.clip(v, BOX_LOWER, BOX_UPPER)
        else:
            dz = propeller_deadzone_by_hand(v)
        # Rounding relative to the step's largest term (the delayed propeller loop diverges to 1e11 N m).
        scale = 1.0 + max(np.abs(v).max(), np.abs(awc[i]).max())
        np.testing.assert_allclose(awc[i], -k * dz, rtol=0, atol=1e-9 * scale)
        saturated += bool(np.any(dz != 0))
    assert saturated > 10  # the climb saturates the thrust from the first steps
    if loop == "exact":
        assert result.column("awc_residual").max() < 1e-9


def test_the_readings_are_checked_in_scenarios_and_files():
    with pytest.raises(ValueError, match="awc_deadzone: expected one of box, propeller, got 'boxy'"):
        dataclasses.replace(paper(3), awc_deadzone="boxy")
    with pytest.raises(ValueError, match="awc_loop: expected one of exact, delayed, open"):
        dataclasses.replace(paper(3), awc_loop="late")
    with pytest.raises(ValueError, match="awc_box_limits: must all be positive"):
        dataclasses.replace(paper(3), awc_box_limits=(10.0, -1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="awc_deadzone: expected a string, got an integer 3"):
        scenario_from_dict({"awc_deadzone": 3})
    with pytest.raises(ConfigError, match="awc_box_limits: expected 4 numbers, got 3"):
        scenario_from_dict({"awc_box_limits": [1.0, 2.0, 3.0]})
    s = scenario_from_dict({"case": 3, "awc_deadzone": "propeller", "awc_loop": "open",
                            "awc_box_limits": [10, 0.5, 0.5, 0.1]})
    assert (s.awc_deadzone, s.awc_loop, s.awc_box_limits) == ("propeller", "open", (10.0, 0.5, 0.5, 0.1))


def test_the_rate_aware_box_narrows_to_the_reachable_speeds_and_a_given_box_is_fixed():
    vehicle = dataclasses.replace(paper(3).vehicle, motor_time_constant_s=0.02, max_propeller_acceleration_rad_s2=2e4)
    base = dataclasses.replace(paper(3, duration_s=3.0), vehicle=vehicle)
    fly = {(s, fixed): simulate(dataclasses.replace(base, strategy=s, awc_box_limits=base.awc_box()[1] if fixed
                                                    else None), log="summary")
           for s in ("paper-static", "paper-static-rate") for fixed in (False, True)}
    # A box given in the scenario is used as it is: the rate-aware AWC then flies the plain one, bit for bit.
    assert fly[("paper-static-rate", True)].path_length_m == fly[("paper-static", True)].path_length_m
    assert fly[("paper-static", True)].path_length_m == fly[("paper-static", False)].path_length_m
    # Derived from the reachable speeds, it is narrower, and the flight differs.
    assert fly[("paper-static-rate", False)].path_length_m != fly[("paper-static", False)].path_length_m


def test_the_dynamic_awc_is_driven_by_the_deadzone_of_its_reading(params):
    from quadawc.strategies.dynamic import lost_wrench

    squared_cmd, squared = np.array([5e5, 3e5, 2e5, 4.5e5]), np.array([W2, 3e5, 2e5, W2])
    commanded = np.array([14.0, 0.9, -0.1, 0.05])
    box = lost_wrench(squared_cmd, squared, commanded, params, BOX_LOWER, BOX_UPPER, True)
    np.testing.assert_allclose(box, [14.0 - T_MAX, 0.9 - TAU12_MAX, 0.0, 0.0], atol=1e-12)
    propeller = lost_wrench(squared_cmd, squared, commanded, params, BOX_LOWER, BOX_UPPER, False)
    np.testing.assert_allclose(propeller, paper_mixer() @ (squared_cmd - squared), rtol=1e-12)
