import itertools

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from quadawc import Vehicle
from quadawc.control.awc import solve_static_awc
from quadawc.model.saturation import saturate_wrench


def brute_force_solutions(vehicle, nominal, gains):
    """Every solution of u_A = -K Dz(u_nom + u_A), by enumerating the 81 regions with NumPy."""
    m, m_inv = vehicle.mixer, vehicle.inverse_mixer
    k = np.diag(gains)
    upper = vehicle.max_propeller_speed_rad_s**2
    q_nom = m_inv @ nominal
    g = m_inv @ k @ m
    solutions = []
    for status in itertools.product((-1, 0, 1), repeat=4):
        d = np.diag([1.0 if s else 0.0 for s in status])
        r = np.array([upper if s == 1 else 0.0 for s in status])
        q = np.linalg.solve(np.eye(4) + g @ d, q_nom + g @ r)
        ok = all((s == -1 and qi <= 1e-6) or (s == 1 and qi >= upper - 1e-6) or (s == 0 and -1e-6 <= qi <= upper + 1e-6)
                 for s, qi in zip(status, q))
        if ok:
            solutions.append(m @ q - nominal)
    return solutions


def residual(vehicle, nominal, gains, awc):
    total = nominal + awc
    delivered = np.empty(4)
    saturate_wrench(total, vehicle.params(), np.empty(4), delivered)
    return np.abs(awc + np.asarray(gains) * (total - delivered)).max()


nominal_values = st.tuples(st.floats(0, 25), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-0.1, 0.1))


def accepted_residual(vehicle, gains):
    """The largest residual (N, N m) that the solver's region tolerance admits.

    The solver accepts a region where every squared speed agrees with it to 1e-9 w_max^2
    (its docstring): a speed within that of a bound may be taken as clipped or not, which
    leaves at most K M times that tolerance in each channel, plus rounding.
    """
    tolerance = 1e-9 * vehicle.max_propeller_speed_rad_s**2
    return 1.01 * max(gains) * np.abs(vehicle.mixer).sum(axis=1).max() * tolerance + 1e-12


@given(nominal_values, st.sampled_from([(1.0, 7.0, 7.0, 7.0), (7.0, 1.0, 1.0, 1.0), (2.0, 2.0, 2.0, 2.0),
                                        (0.5, 3.0, 1.0, 10.0)]))
@example((0.0, 1e-09, 1e-09, 0.0), (1.0, 7.0, 7.0, 7.0))  # every speed within the tolerance of 0: 2.4e-9 N left
@settings(max_examples=150, deadline=None)
def test_loop_solution_matches_brute_force(values, gains):
    vehicle = Vehicle()
    nominal = np.array(values)
    awc = np.empty(4)
    reported = solve_static_awc(nominal, np.array(gains), vehicle.params(), awc)
    bound = accepted_residual(vehicle, gains)
    assert reported < bound
    assert residual(vehicle, nominal, gains, awc) < bound
    solutions = brute_force_solutions(vehicle, nominal, gains)
    # Positive gains: exactly one solution (distinct regions can share boundary points).
    assert solutions
    for s in solutions:
        np.testing.assert_allclose(s, awc, atol=1e-7)


def test_no_saturation_means_no_awc(vehicle):
    nominal = np.array([vehicle.hover_thrust_n, 0.01, -0.01, 0.001])
    awc = np.empty(4)
    solve_static_awc(nominal, np.array([1.0, 7.0, 7.0, 7.0]), vehicle.params(), awc)
    np.testing.assert_array_equal(awc, np.zeros(4))


def test_equal_gains_reduce_to_per_propeller_clip(vehicle):
    # With K = kappa I, G = I kappa and each propeller's loop is scalar: q + kappa dz(q) = q_nom,
    # so the delivered wrench equals plain clipping of the nominal command.
    nominal = np.array([13.0, 0.3, -0.2, 0.02])
    awc = np.empty(4)
    solve_static_awc(nominal, np.full(4, 3.0), vehicle.params(), awc)
    with_awc, plain = np.empty(4), np.empty(4)
    saturate_wrench(nominal + awc, vehicle.params(), np.empty(4), with_awc)
    saturate_wrench(nominal, vehicle.params(), np.empty(4), plain)
    np.testing.assert_allclose(with_awc, plain, atol=1e-12)
    # Scalar solution by hand for propeller speeds above the limit: q = (q_nom + kappa w_max^2) / (1 + kappa).
    q_nom = vehicle.inverse_mixer @ nominal
    q = vehicle.inverse_mixer @ (nominal + awc)
    upper = 630.0**2
    for qn, qi in zip(q_nom, q):
        if qn > upper:
            assert qi == pytest.approx((qn + 3.0 * upper) / 4.0)


@given(nominal_values, st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
       st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
@settings(max_examples=80, deadline=None)
def test_loop_with_per_propeller_bounds_matches_brute_force(values, a, b):
    # The rate-aware AWC clips to what each propeller reaches within a step: [lower_i, upper_i].
    from quadawc.control.awc import loop_matrix, solve_static_awc_into

    vehicle = Vehicle()
    w2 = 630.0**2
    lower = np.minimum(a, b) * w2
    upper = np.maximum(a, b) * w2 + 100.0
    gains = np.array([1.0, 7.0, 7.0, 7.0])
    g = np.empty((4, 4))
    loop_matrix(gains, g)
    nominal = np.array(values)
    awc = np.empty(4)
    residual = solve_static_awc_into(nominal, gains, g, vehicle.params(), lower, upper, np.zeros(4, dtype=np.int64),
                                     awc)
    assert residual < 1e-9
    # Brute force over the 81 regions with these bounds.
    m, m_inv = vehicle.mixer, vehicle.inverse_mixer
    q_nom = m_inv @ nominal
    big_g = m_inv @ np.diag(gains) @ m
    found = []
    for status in itertools.product((-1, 0, 1), repeat=4):
        d = np.diag([1.0 if s else 0.0 for s in status])
        r = np.array([upper[i] if s == 1 else lower[i] if s == -1 else 0.0 for i, s in enumerate(status)])
        q = np.linalg.solve(np.eye(4) + big_g @ d, q_nom + big_g @ r)
        tol = 1e-3  # (rad/s)^2, well below the narrowest box (100)
        if all((s == -1 and qi <= lower[i] + tol) or (s == 1 and qi >= upper[i] - tol)
               or (s == 0 and lower[i] - tol <= qi <= upper[i] + tol) for i, (s, qi) in enumerate(zip(status, q))):
            found.append(m @ q - nominal)
    assert found
    for f in found:
        np.testing.assert_allclose(f, awc, atol=1e-6)


@given(nominal_values, st.tuples(*[st.sampled_from((-1, 0, 1))] * 4))
@settings(max_examples=150, deadline=None)
def test_the_first_guess_moves_the_answer_only_within_the_solver_tolerance(values, guess):
    # The closed loop passes the last step's region as the guess: any guess, right or
    # wrong, must give the unique solution (the active set, or else all 81 regions), to the
    # tolerance with which the solver accepts a region.
    from quadawc.control.awc import loop_matrix, solve_static_awc_into

    vehicle = Vehicle()
    gains = np.array([1.0, 7.0, 7.0, 7.0])
    g = loop_matrix(gains, np.empty((4, 4)))
    lower, upper = np.zeros(4), np.full(4, vehicle.max_propeller_speed_rad_s**2)
    nominal = np.array(values)
    unguessed, guessed = np.empty(4), np.empty(4)
    status = np.zeros(4, dtype=np.int64)
    solve_static_awc_into(nominal, gains, g, vehicle.params(), lower, upper, status, unguessed)
    region = status.copy()
    status = np.array(guess, dtype=np.int64)
    # The solver accepts a region within 1e-9 w_max^2 of the squared speeds; in a wrench that
    # is at most max(K) * 4 max(k, k l, b) * 1e-9 w_max^2 (8e-8 here). A command at a region's
    # boundary (found by hypothesis: zero thrust, 1.8e-10 N m of yaw) meets the solution
    # from either side of it, within that bound.
    p = vehicle.params()
    bound = gains.max() * 4 * max(p.thrust_coefficient, p.thrust_coefficient * p.arm_length,
                                  p.drag_coefficient) * 1e-9 * p.max_squared_speed
    assert solve_static_awc_into(nominal, gains, g, p, lower, upper, status, guessed) < bound
    np.testing.assert_allclose(guessed, unguessed, atol=bound)
    if np.any(unguessed != 0.0):  # saturated: both calls end in a region that holds the same solution
        assert residual(vehicle, nominal, gains, guessed) < bound
    else:  # feasible: no AWC, and the region is reset to "no guess"
        assert not np.any(status) and not np.any(region)


def test_a_loop_without_solution_tries_every_region_and_reports_its_residual(vehicle):
    # K = -I (not a valid design: gains must be >= 0) makes I + G D singular in every region
    # where a propeller saturates, and the unsaturated region cannot hold a saturating
    # command: no solution. The solver must end (all 81 regions tried) and say so.
    from quadawc.control.awc import loop_matrix, solve_static_awc_into

    gains = np.full(4, -1.0)
    g = loop_matrix(gains, np.empty((4, 4)))
    np.testing.assert_allclose(g, -np.eye(4), atol=1e-15)
    lower, upper = np.zeros(4), np.full(4, vehicle.max_propeller_speed_rad_s**2)
    nominal = np.array([20.0, 0.5, 0.0, 0.0])  # 20 N: more than the 11.9 N the propellers give
    out = np.empty(4)
    reported = solve_static_awc_into(nominal, gains, g, vehicle.params(), lower, upper, np.zeros(4, dtype=np.int64),
                                     out)
    assert np.isfinite(reported) and reported > 1.0
    assert reported == pytest.approx(residual(vehicle, nominal, gains, out))
