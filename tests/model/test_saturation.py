import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Vehicle
from quadawc.model.saturation import deadzone, saturate, saturate_wrench

finite = st.floats(-1e3, 1e3)


@given(finite, st.floats(-100, 0), st.floats(0, 100), st.floats(0.01, 10))
@settings(max_examples=300, deadline=None)
def test_lemma_2_1_sector_condition(value, lower, upper, weight):
    # Lemma 2.1: with v_l - v_d <= 0 <= v_u - v_d the shifted saturation and deadzone
    # satisfy sat(v)' W Dz(v) >= 0 for a positive diagonal W.
    assert saturate(value, lower, upper) * weight * deadzone(value, lower, upper) >= 0.0


@given(finite, st.floats(-100, 0), st.floats(0, 100))
@settings(max_examples=300, deadline=None)
def test_saturation_bounds_and_deadzone_identity(value, lower, upper):
    s = saturate(value, lower, upper)
    assert lower <= s <= upper
    assert s + deadzone(value, lower, upper) == value or abs(s + deadzone(value, lower, upper) - value) < 1e-12
    if lower <= value <= upper:
        assert deadzone(value, lower, upper) == 0.0


wrench_values = st.tuples(st.floats(-5, 30), st.floats(-2, 2), st.floats(-2, 2), st.floats(-0.2, 0.2))


@given(wrench_values)
@settings(max_examples=300, deadline=None)
def test_propeller_saturation_bounds(values):
    vehicle = Vehicle()
    params = vehicle.params()
    wrench = np.array(values)
    squared, delivered = np.empty(4), np.empty(4)
    saturate_wrench(wrench, params, squared, delivered)
    # Each squared speed in [0, w_max^2] (Remark 4.2), and the delivered wrench is what they make (64).
    assert np.all(squared >= 0.0) and np.all(squared <= 630.0**2)
    np.testing.assert_allclose(delivered, vehicle.mixer @ squared, rtol=1e-12, atol=1e-12)
    # Saturating again changes nothing.
    again = np.empty(4)
    saturate_wrench(delivered, params, np.empty(4), again)
    np.testing.assert_allclose(again, delivered, rtol=1e-9, atol=1e-12)
    # A feasible command goes through untouched.
    feasible = vehicle.inverse_mixer @ wrench
    if np.all(feasible >= 0) and np.all(feasible <= 630.0**2):
        np.testing.assert_allclose(delivered, wrench, rtol=1e-12, atol=1e-12)


def test_clip_of_one_propeller_by_hand(vehicle):
    # All four at 700 rad/s: the delivered thrust is 4 k 630^2 and no torque.
    wrench = vehicle.mixer @ np.full(4, 700.0**2)
    squared, delivered = np.empty(4), np.empty(4)
    saturate_wrench(wrench, vehicle.params(), squared, delivered)
    np.testing.assert_allclose(delivered, [4 * 7.5e-6 * 630**2, 0, 0, 0], atol=1e-12)
