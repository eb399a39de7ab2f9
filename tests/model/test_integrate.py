import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from quadawc.model.dynamics import derivative
from quadawc.model.integrate import RK4_A, RK4_B, RK4_C, RK4_ORDER, rk4_step, shifted_sin_cos


def test_tableau_is_consistent():
    np.testing.assert_allclose(RK4_A.sum(axis=1), RK4_C)
    assert abs(RK4_B.sum() - 1.0) < 1e-15


def test_measured_order_is_four(vehicle):
    # A tumbling, thrusting vehicle: no closed form, so the reference is DOP853 at tight tolerance.
    params = vehicle.params()
    speeds = np.array([600.0, 560.0, 590.0, 570.0])
    wrench = vehicle.mixer @ speeds**2
    force = np.array([0.3, -0.2, 0.1])
    y0 = np.zeros(12)
    y0[3:6] = [1.0, 0.5, -0.2]
    y0[6:9] = [0.2, -0.1, 0.3]
    y0[9:12] = [3.0, -2.0, 4.0]
    t_end = 0.5
    ref = solve_ivp(lambda t, y: derivative(y, speeds, vehicle, force), (0, t_end), y0, method="DOP853",
                    rtol=1e-13, atol=1e-13).y[:, -1]
    errors = []
    for n in (25, 50, 100):
        y = y0.copy()
        out = np.empty(12)
        for _ in range(n):
            rk4_step(y, wrench, force, params, t_end / n, out)
            y = out.copy()
        errors.append(np.abs(y - ref).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - RK4_ORDER) < 0.3), orders


@given(st.floats(-3.2, 3.2), st.floats(-0.2, 0.2))
@settings(max_examples=300, deadline=None)
def test_shifted_sines_and_cosines_are_those_of_the_sum(a, d):
    # Both Taylor branches (|d| < 2^-8, < 1/16) and the fallback, against libm on a + d.
    s, c = shifted_sin_cos(math.sin(a), math.cos(a), d)
    assert abs(s - math.sin(a + d)) <= 4e-16
    assert abs(c - math.cos(a + d)) <= 4e-16


def test_shifted_sin_cos_near_the_branch_limits():
    for d in (2.0**-8 * (1 - 1e-12), 2.0**-8, 0.0625 * (1 - 1e-12), 0.0625, 1e-300, 0.0, -2.0**-8):
        s, c = shifted_sin_cos(math.sin(0.7), math.cos(0.7), d)
        assert abs(s - math.sin(0.7 + d)) <= 4e-16 and abs(c - math.cos(0.7 + d)) <= 4e-16
