import math

import numpy as np
import pytest
from scipy.signal import StateSpace, lsim, step

from quadawc.control.guidance import (
    GuidanceParams,
    attractive_velocity,
    ellipsoid_radius,
    filter_discretisation,
    filter_step,
    filter_system,
    potential,
    repulsive_velocity,
)

INNER = (0.85, 0.7, 0.35)
OUTER = (1.65, 1.15, 0.85)


def params():
    phi, gamma = filter_discretisation((-10.0,) * 4, 1e-3)
    return GuidanceParams(*INNER, *OUTER, 2.9, 2.9, 5.8, phi, gamma)


def paper_radius(p, a, b, c):
    """r(p) exactly as the paper writes it, eq. (54), with the angles alpha and beta."""
    p1, p2, p3 = p
    alpha = math.atan((p3 / c) / math.sqrt(p1**2 / a**2 + p2**2 / b**2))
    beta = math.atan2(p2 / b, p1 / a)
    return math.sqrt((a**2 * math.cos(beta) ** 2 + b**2 * math.sin(beta) ** 2) * math.cos(alpha) ** 2
                     + c**2 * math.sin(alpha) ** 2)


@pytest.mark.parametrize("p", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.3, -0.4, 0.2), (-1.0, 2.0, -0.5), (0.1, 0.1, -3)])
@pytest.mark.parametrize("axes", [INNER, OUTER])
def test_radius_matches_the_papers_angle_formula(p, axes):
    assert ellipsoid_radius(*p, *axes) == pytest.approx(paper_radius(p, *axes), rel=1e-12)


def test_radius_along_the_axes_is_the_semi_axis():
    assert ellipsoid_radius(2.0, 0, 0, *INNER) == pytest.approx(0.85)
    assert ellipsoid_radius(0, -3.0, 0, *INNER) == pytest.approx(0.7)
    assert ellipsoid_radius(0, 0, 0.1, *OUTER) == pytest.approx(0.85)


def test_potential_at_both_ellipsoids_and_between():
    g = params()
    # Along b1: r_i = 0.85, r_o = 1.65.
    assert potential(0.5, 0, 0, g) == 5.8
    assert potential(0.85, 0, 0, g) == pytest.approx(5.8)
    assert potential(1.25, 0, 0, g) == pytest.approx(5.8 * (1.65 - 1.25) / 0.8)
    assert potential(1.65, 0, 0, g) == pytest.approx(0.0, abs=1e-12)
    assert potential(2.0, 0, 0, g) == 0.0
    # Along b3 the ellipsoids are flat: r_i = 0.35, r_o = 0.85.
    assert potential(0, 0, 0.6, g) == pytest.approx(5.8 * (0.85 - 0.6) / 0.5)
    assert potential(0, 0, 0.9, g) == 0.0


def test_attractive_term_on_both_sides_of_the_stopping_distance():
    g = params()
    out = np.empty(3)
    attractive_velocity(np.zeros(3), np.array([6.0, 8.0, 0.0]), g, out)  # 10 m away: speed s_d
    np.testing.assert_allclose(out, [2.9 * 0.6, 2.9 * 0.8, 0.0])
    attractive_velocity(np.zeros(3), np.array([0.0, 0.0, 1.45]), g, out)  # d_s / 2: s_d p_g / d_s
    np.testing.assert_allclose(out, [0.0, 0.0, 1.45])
    attractive_velocity(np.zeros(3), np.array([0.0, 2.9, 0.0]), g, out)  # at d_s both agree
    np.testing.assert_allclose(out, [0.0, 2.9, 0.0])


def test_repulsive_term_by_hand():
    g = params()
    rotation = np.eye(3)
    out = np.empty(3)
    # One point 1.25 m ahead (b1) and one far away: n_p = 1.
    points = np.array([[1.25, 0.0, 0.0], [10.0, 0.0, 0.0]])
    n = repulsive_velocity(points, 2, np.zeros(3), rotation, g, out)
    assert n == 1
    np.testing.assert_allclose(out, [-5.8 * 0.4 / 0.8, 0.0, 0.0])
    # Two points inside E_i either side along b2: they cancel; n_p = 2.
    points = np.array([[0.0, 0.5, 0.0], [0.0, -0.5, 0.0]])
    assert repulsive_velocity(points, 2, np.zeros(3), rotation, g, out) == 2
    np.testing.assert_allclose(out, 0.0, atol=1e-15)
    # Yawed 90 deg: a point 1.25 m along +j in I lies along b1, so E_o's long axis applies.
    rotation = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    points = np.array([[0.0, 1.25, 0.0]])
    repulsive_velocity(points, 1, np.zeros(3), rotation, g, out)
    np.testing.assert_allclose(out, [0.0, -2.9, 0.0], atol=1e-12)


def test_filter_has_unity_dc_gain_and_poles_at_minus_10():
    a, b = filter_system((-10.0,) * 4)
    np.testing.assert_allclose(np.linalg.eigvals(a), -10.0, atol=1e-2)
    c = np.array([0.0, 0.0, 0.0, 1.0])
    assert -c @ np.linalg.solve(a, b) == pytest.approx(1.0)


def test_filter_step_response_is_the_analytic_one():
    # Four poles at -a: y(t) = 1 - exp(-a t) sum_{k<4} (a t)^k / k!.
    g = params()
    state = np.zeros((3, 4))
    scratch = np.empty(4)
    times, outputs, rates = [], [], []
    for k in range(1500):
        times.append(k * 1e-3)
        outputs.append(state[0, 3])
        rates.append(state[0, 2])
        filter_step(state, np.array([1.0, 0.0, 0.0]), g, scratch)
    t = np.array(times)
    at = 10.0 * t
    analytic = 1.0 - np.exp(-at) * (1 + at + at**2 / 2 + at**3 / 6)
    np.testing.assert_allclose(outputs, analytic, atol=1e-12)
    # The derivative state is the derivative of the output: 10^4 t^3 e^(-10 t) / 6.
    np.testing.assert_allclose(rates, 1e4 * t**3 * np.exp(-at) / 6, atol=1e-10)
    assert np.all(state[1:] == 0.0)


def test_filter_matches_scipy_lsim_for_a_varying_command():
    g = params()
    a, b = filter_system((-10.0,) * 4)
    t = np.arange(0, 2.0, 1e-3)
    u = np.sin(3 * t) + (t > 0.5)
    _, y, _ = lsim(StateSpace(a, b[:, None], np.eye(4), np.zeros((4, 1))), u, t, interp=False)
    state = np.zeros((3, 4))
    ours = []
    for k in range(len(t)):
        ours.append(state[0].copy())
        filter_step(state, np.array([u[k], 0.0, 0.0]), g, np.empty(4))
    np.testing.assert_allclose(np.array(ours), y, atol=1e-9)
