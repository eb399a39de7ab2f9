"""Tests of quadawc.design: LMIs (20) and (36), their certificates, the gain family,
the well-posedness of the AWC algebraic loop and the ``quadawc design`` entry point.

Reference answers do not come from quadawc: a Lyapunov equation solved by hand, the
closed-form multipliers of docs/design.md written out here, LMI matrices rebuilt here
from the formulas of the paper, eigenvalues recomputed with NumPy, and a brute-force
enumeration of the 81 linear regions of the algebraic loop.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc.design import (
    AttitudeDesign,
    DesignError,
    InfeasibleDesignError,
    SolverFailedError,
    SolverUnavailableError,
    attitude_lmi,
    attitude_multipliers,
    certify,
    design,
    design_attitude,
    design_to_json_dict,
    design_velocity,
    format_design,
    loop_well_posed,
    main_design,
    sdp_solvers,
    solve_lmi,
    velocity_lmi,
    velocity_multipliers,
)
from quadawc.model.vehicle import Vehicle

SOLVERS = [name for name in ("CLARABEL", "SCS") if name in sdp_solvers()]
TWO_SOLVERS = pytest.mark.skipif(len(SOLVERS) < 2, reason="needs both Clarabel and SCS")

M = 1.01  # kg, the paper's mass
K_OMEGA = 0.8915  # the paper's gains, Section 4
K_A_ATT = 7.0
K_W = 0.9019
K_A_VEL = 1.0


# ----------------------------------------------------------- references built here
def lmi20(k: np.ndarray, y: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(20) written out from (32): [[-(K+K')/2, -(Y+V+K')/2], [*, -(Y+V)]]."""
    s = np.diag(np.asarray(y) + np.asarray(v))
    return np.block([[-(k + k.T) / 2, -(s + k.T) / 2], [-(s + k) / 2, -s]])


def lmi36(kw: float, y: float, v: float, m: float) -> np.ndarray:
    """(36) written out from (47): [[-K_W, ((Y+V)/m + m K_W)/2], [*, -(Y+V)]]."""
    off = ((y + v) / m + m * kw) / 2
    return np.array([[-kw, off], [off, -(y + v)]])


def loop_solutions(g: np.ndarray, r: np.ndarray, w2: float) -> list[np.ndarray] | float:
    """All q with q + G (q - clip(q, 0, w2)) = r, by enumerating the 3^4 linear regions.

    Returns math.inf when a singular region holds a solution (a continuum).
    """
    tol = 1e-9 * w2
    found: list[np.ndarray] = []
    for cell in itertools.product((-1, 0, 1), repeat=4):
        delta = np.diag([float(c != 0) for c in cell])
        corner = np.array([w2 if c == 1 else 0.0 for c in cell])
        a = np.eye(4) + g @ delta
        b = r + g @ delta @ corner
        singular = abs(np.linalg.det(a)) < 1e-12
        q = np.linalg.lstsq(a, b, rcond=None)[0] if singular else np.linalg.solve(a, b)
        if singular and np.linalg.norm(a @ q - b) > tol:
            continue
        inside = all(
            (c == -1 and qi <= tol) or (c == 0 and -tol <= qi <= w2 + tol) or (c == 1 and qi >= w2 - tol)
            for c, qi in zip(cell, q)
        )
        if not inside:
            continue
        if singular:
            return math.inf
        if not any(np.linalg.norm(q - p) <= 1e-7 * w2 for p in found):
            found.append(q)
    for q in found:
        assert np.allclose(q + g @ (q - np.clip(q, 0.0, w2)), r, atol=1e-6 * w2)
    return found


def loop_matrix_here(vehicle: Vehicle, k_A: float, k_a: np.ndarray) -> np.ndarray:
    gains = np.zeros((4, 4))
    gains[0, 0] = k_A
    gains[1:, 1:] = k_a
    return np.linalg.inv(vehicle.mixer) @ gains @ vehicle.mixer


# --------------------------------------------------------------------- certify
def test_certify_strict_and_nonstrict_by_eigenvalues():
    f = np.diag([-1.0, -2.0])
    assert certify(f, strict=True, tol=0.5).holds
    assert not certify(f, strict=True, tol=1.5).holds
    semi = np.array([[-1.0, 1.0], [1.0, -1.0]])  # eigenvalues -2 and 0
    assert not certify(semi, strict=True, tol=1e-9).holds
    assert certify(semi, strict=False, tol=1e-12).holds
    assert not certify(np.array([[0.0, 1.0], [1.0, 0.0]]), strict=False, tol=1e-9).holds
    cert = certify(semi, strict=False, tol=0.0)
    np.testing.assert_allclose(cert.eigenvalues, [-2.0, 0.0], atol=1e-15)
    assert cert.max_eigenvalue == pytest.approx(0.0, abs=1e-15)


def test_certify_rejects_a_non_symmetric_matrix():
    with pytest.raises(ValueError):
        certify(np.array([[0.0, 1.0], [0.0, 0.0]]), strict=False, tol=0.0)


# ------------------------------------------------------- textbook Lyapunov LMIs
@pytest.mark.parametrize("solver", SOLVERS)
def test_lyapunov_lmi_gives_the_analytic_solution(solver):
    # A' P + P A = -I for A = [[0, 1], [-2, -3]] (eigenvalues -1, -2), solved by hand:
    # p12 = 1/4, p22 = 1/4, p11 = 5/4. For Hurwitz A every P with A'P + PA <= -I
    # satisfies P >= P_lyap, so min trace P over that LMI is P_lyap.
    a = np.array([[0.0, 1.0], [-2.0, -3.0]])
    p_lyap = np.array([[1.25, 0.25], [0.25, 0.25]])
    np.testing.assert_allclose(a.T @ p_lyap + p_lyap @ a, -np.eye(2), atol=1e-15)
    p = cp.Variable((2, 2), symmetric=True, name="P")
    result = solve_lmi(
        a.T @ p + p @ a + np.eye(2),
        positive=[p],
        strict=False,
        objective=cp.Minimize(cp.trace(p)),
        solver=solver,
    )
    assert result.status == "optimal" and result.certified
    p_found = result.values["P"]
    np.testing.assert_allclose(p_found, p_lyap, atol=1e-6)
    # eigenvalues recomputed here, from the returned P
    eigenvalues = np.linalg.eigvalsh(a.T @ p_found + p_found @ a + np.eye(2))
    np.testing.assert_allclose(result.certificate.eigenvalues, eigenvalues, atol=1e-9)
    assert eigenvalues.max() <= result.certificate.tol <= 1e-6


@pytest.mark.parametrize("solver", SOLVERS)
def test_lyapunov_strict_against_nonstrict(solver):
    p = cp.Variable((2, 2), symmetric=True, name="P")
    hurwitz = np.array([[0.0, 1.0], [-2.0, -3.0]])
    lyapunov = hurwitz.T @ p + p @ hurwitz
    strict = solve_lmi(lyapunov, positive=[p], bounded=[p], strict=True, solver=solver)
    assert strict.certified and strict.achieved_margin > 0.1
    pv = strict.values["P"]
    assert np.linalg.eigvalsh(hurwitz.T @ pv + pv @ hurwitz).max() <= -1e-6
    assert np.linalg.eigvalsh(pv).min() >= 1e-6

    # Rotation: A'P + PA = [[-2b, a-c], [a-c, 2b]] has trace 0, so <= 0 forces P = p I and
    # the form is then identically zero: only non-strictly feasible.
    rotation = np.array([[0.0, 1.0], [-1.0, 0.0]])
    q = cp.Variable((2, 2), symmetric=True, name="P")
    lyapunov = rotation.T @ q + q @ rotation
    strict = solve_lmi(lyapunov, positive=[q], bounded=[q], strict=True, solver=solver)
    assert not strict.certified
    assert strict.achieved_margin < 1e-6
    nonstrict = solve_lmi(lyapunov, positive=[q], bounded=[q], strict=False, solver=solver)
    assert nonstrict.certified
    qv = nonstrict.values["P"]
    assert abs(qv[0, 1]) < 1e-6 and abs(qv[0, 0] - qv[1, 1]) < 1e-6 and qv[0, 0] > 0


@pytest.mark.parametrize("solver", SOLVERS)
def test_lyapunov_lmi_known_infeasible(solver):
    # A has the eigenvalue +1: no P >= 0 with A'P + PA <= -I (the (1,1) entry is 2 p11 <= -1).
    a = np.diag([1.0, -1.0])
    p = cp.Variable((2, 2), symmetric=True, name="P")
    result = solve_lmi(a.T @ p + p @ a + np.eye(2), positive=[p], strict=False, solver=solver)
    assert result.status == "infeasible"
    assert not result.certified
    assert result.infeasibility is not None and result.infeasibility.verified
    assert result.infeasibility.radius > 1e6


@TWO_SOLVERS
def test_two_solvers_agree_on_textbook_instances():
    instances = {
        "hurwitz": np.array([[0.0, 1.0], [-2.0, -3.0]]),
        "rotation": np.array([[0.0, 1.0], [-1.0, 0.0]]),
        "unstable": np.diag([1.0, 2.0]),
    }
    answers = {}
    for solver in SOLVERS:
        for name, a in instances.items():
            p = cp.Variable((2, 2), symmetric=True, name="P")
            strict = solve_lmi(a.T @ p + p @ a, positive=[p], bounded=[p], strict=True, solver=solver)
            # P >= 1e-3 I within |P_ij| <= 1: an infeasible instance is so by a clear margin
            nonstrict = solve_lmi(
                a.T @ p + p @ a, positive=[p], bounded=[p], strict=False, margin=1e-3, solver=solver
            )
            answers[solver, name] = (strict.certified, nonstrict.certified)
            if name == "unstable":
                assert nonstrict.status == "infeasible" and nonstrict.infeasibility.verified
    for name in instances:
        assert len({answers[s, name] for s in SOLVERS}) == 1, answers
    assert answers[SOLVERS[0], "hurwitz"] == (True, True)
    assert answers[SOLVERS[0], "rotation"] == (False, True)
    assert answers[SOLVERS[0], "unstable"] == (False, False)


# ------------------------------------------- the LMIs' structure, without solvers
@settings(max_examples=60, deadline=None)
@given(
    k=st.lists(st.floats(-5, 5), min_size=9, max_size=9),
    y=st.lists(st.floats(1e-3, 5), min_size=3, max_size=3),
    v=st.lists(st.floats(1e-3, 5), min_size=3, max_size=3),
    x=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
)
def test_lmi20_vanishes_along_x_minus_x_for_any_gains(k, y, v, x):
    k, y, v, x = np.reshape(k, (3, 3)), np.array(y), np.array(v), np.array(x)
    f = lmi20(k, y, v)
    np.testing.assert_allclose(attitude_lmi(k, y, v), f, atol=0)
    xi = np.concatenate([x, -x])
    assert abs(xi @ f @ xi) <= 1e-12 * (1 + np.abs(f).max())
    # hence F < 0 is impossible, for general (non-diagonal) K_omega too
    assert np.linalg.eigvalsh(f).max() >= -1e-12 * (1 + np.abs(f).max())


@settings(max_examples=60, deadline=None)
@given(
    s=st.lists(st.floats(0.05, 5), min_size=3, max_size=3),
    frac=st.lists(st.floats(0.05, 0.95), min_size=3, max_size=3),
    perturbation=st.lists(st.floats(-1, 1), min_size=9, max_size=9),
    size=st.floats(1e-3, 1),
)
def test_lmi20_nonstrict_iff_k_omega_equals_y_plus_v(s, frac, perturbation, size):
    s, frac = np.array(s), np.array(frac)
    y, v = frac * s, (1 - frac) * s
    f = lmi20(np.diag(s), y, v)
    eig = np.linalg.eigvalsh(f)
    assert eig.max() <= 1e-12  # K_omega = Y + V: non-strict holds, three zero eigenvalues
    assert np.sum(np.abs(eig) <= 1e-12) == 3
    e = np.reshape(perturbation, (3, 3))
    if np.abs(e).max() < 1e-3:
        return
    k = np.diag(s) + size * e / np.abs(e).max()
    assert np.linalg.eigvalsh(lmi20(k, y, v)).max() > 0.0  # any other K_omega violates it


def test_lmi20_diagonal_2x2_determinant_of_the_hint():
    kappa = K_OMEGA
    for s in (0.1, kappa, 2.0):
        block = np.array([[-kappa, -(s + kappa) / 2], [-(s + kappa) / 2, -s]])
        assert np.linalg.det(block) == pytest.approx(-((s - kappa) ** 2) / 4, abs=1e-14)


@settings(max_examples=60, deadline=None)
@given(kw=st.floats(1e-3, 10), y=st.floats(1e-3, 10), v=st.floats(1e-3, 10), m=st.floats(0.1, 10))
def test_lmi36_vanishes_along_m_1_and_am_gm(kw, y, v, m):
    f = lmi36(kw, y, v, m)
    np.testing.assert_allclose(velocity_lmi(kw, y, v, m), f, atol=0)
    xi = np.array([m, 1.0])
    assert abs(xi @ f @ xi) <= 1e-12 * (1 + np.abs(f).max() * (1 + m * m))
    assert np.linalg.det(f) <= 1e-12 * (1 + np.abs(f).max() ** 2)  # AM-GM
    tight = lmi36(kw, m * m * kw / 2, m * m * kw / 2, m)
    assert np.linalg.eigvalsh(tight).max() <= 1e-12 * (1 + np.abs(tight).max())


# ------------------------------------------------ the paper's gains in the family
@pytest.mark.parametrize("solver", SOLVERS)
def test_paper_attitude_gains_lie_in_the_family(solver):
    d = design_attitude(solver=solver)
    assert isinstance(d, AttitudeDesign)
    np.testing.assert_array_equal(d.k_omega, K_OMEGA * np.eye(3))
    np.testing.assert_allclose(d.k_a, K_A_ATT, rtol=1e-12)
    # the multipliers written out by hand: V = K_omega / (1 + K_a), Y = K_a V
    np.testing.assert_allclose(d.v, K_OMEGA / 8, rtol=1e-9)
    np.testing.assert_allclose(d.y, 7 * K_OMEGA / 8, rtol=1e-9)
    assert not d.strict_feasible and d.nonstrict_feasible
    assert d.strict_obstruction <= 1e-14
    # eigenvalues recomputed here from the returned gains and multipliers
    eig = np.linalg.eigvalsh(lmi20(d.k_omega, d.y, d.v))
    np.testing.assert_allclose(d.eigenvalues, eig, atol=1e-14)
    np.testing.assert_allclose(eig[:3], -2 * K_OMEGA, rtol=1e-12)
    assert np.abs(eig[3:]).max() <= 1e-13 and d.max_eigenvalue <= 1e-13
    # the solver's own point is near the same multipliers and passes the tolerance check
    raw = d.nonstrict_solution
    assert raw.status == "optimal"
    np.testing.assert_allclose(raw.values["v"], K_OMEGA / 8, rtol=1e-4)
    raw_eig = np.linalg.eigvalsh(lmi20(K_OMEGA * np.eye(3), K_A_ATT * raw.values["v"], raw.values["v"]))
    assert raw_eig.max() <= 1e-8 * 2 * K_OMEGA
    assert d.strict_solution.achieved_margin < d.margin


@pytest.mark.parametrize("solver", SOLVERS)
def test_paper_velocity_gains_lie_in_the_family(solver):
    d = design_velocity(Vehicle(), solver=solver)
    assert d.k_w == K_W and d.k_A == pytest.approx(K_A_VEL, rel=1e-12)
    assert d.y == pytest.approx(M * M * K_W / 2, rel=1e-9)
    assert d.v == pytest.approx(M * M * K_W / 2, rel=1e-9)
    assert not d.strict_feasible and d.nonstrict_feasible
    eig = np.linalg.eigvalsh(lmi36(d.k_w, d.y, d.v, M))
    np.testing.assert_allclose(d.eigenvalues, eig, atol=1e-14)
    assert eig[0] == pytest.approx(-K_W * (1 + M * M), rel=1e-12)
    assert abs(eig[1]) <= 1e-13


@TWO_SOLVERS
def test_two_solvers_agree_on_the_paper_design():
    results = [design(solver=s) for s in SOLVERS]
    flags = {
        (
            r.attitude.strict_feasible,
            r.attitude.nonstrict_feasible,
            r.velocity.strict_feasible,
            r.velocity.nonstrict_feasible,
        )
        for r in results
    }
    assert flags == {(False, True, False, True)}
    np.testing.assert_allclose(results[0].attitude.v, results[1].attitude.v, rtol=1e-9)
    assert results[0].velocity.v == pytest.approx(results[1].velocity.v, rel=1e-9)


@pytest.mark.parametrize("k_a", [0.01, 1.0, 7.0, 100.0])
def test_every_positive_awc_gain_is_admitted(k_a):
    d = design_attitude(k_omega=K_OMEGA, k_a=k_a)
    assert d.nonstrict_feasible and not d.strict_feasible
    np.testing.assert_allclose(d.v, K_OMEGA / (1 + k_a), rtol=1e-9)
    np.testing.assert_allclose(attitude_multipliers(K_OMEGA, k_a), (d.y, d.v), rtol=1e-9)
    vel = design_velocity(Vehicle(), k_w=K_W, k_A=k_a)
    assert vel.v == pytest.approx(M * M * K_W / (1 + k_a), rel=1e-9)
    assert velocity_multipliers(Vehicle(), K_W, k_a) == pytest.approx((vel.y, vel.v), rel=1e-9)


def test_the_mass_enters_lmi36():
    heavy = dataclasses.replace(Vehicle(), mass_kg=2.0)
    d = design_velocity(heavy)
    assert d.y + d.v == pytest.approx(4.0 * K_W, rel=1e-9)
    assert np.linalg.eigvalsh(lmi36(d.k_w, d.y, d.v, 2.0)).max() <= 1e-13


def test_max_margin_objective_finds_no_strict_margin():
    att = design_attitude(objective="max_margin")
    assert not att.strict_feasible and att.strict_solution.achieved_margin < att.margin
    k = att.k_omega
    np.testing.assert_array_equal(k, np.diag(np.diag(k)))
    np.testing.assert_allclose(np.diag(k), att.y + att.v, rtol=1e-12)
    np.testing.assert_allclose(np.diag(k), 1.0, atol=1e-6)  # largest floor within the box
    np.testing.assert_allclose(att.k_a, 1.0, atol=1e-6)
    vel = design_velocity(objective="max_margin")
    assert not vel.strict_feasible
    assert vel.y + vel.v == pytest.approx(M * M * vel.k_w, rel=1e-12)


def test_closed_form_multipliers_reject_outside_the_family():
    y, v = attitude_multipliers(K_OMEGA, K_A_ATT)
    np.testing.assert_allclose(v, 0.1114375, rtol=1e-12)
    np.testing.assert_allclose(y, 0.7800625, rtol=1e-12)
    with pytest.raises(InfeasibleDesignError):
        attitude_multipliers([[1.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 1.0]], 1.0)
    with pytest.raises(InfeasibleDesignError):
        velocity_multipliers(Vehicle(), K_W, -0.5)


# ----------------------------------------------------------- bad input, errors
@pytest.mark.parametrize("solver", SOLVERS)
def test_non_diagonal_k_omega_is_infeasible(solver):
    k = np.array([[1.0, 0.2, 0.0], [0.2, 1.0, 0.0], [0.0, 0.0, 1.0]])  # symmetric positive definite
    with pytest.raises(InfeasibleDesignError, match="infeasible"):
        design_attitude(k_omega=k, solver=solver)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    "call",
    [
        lambda s: design_attitude(k_a=-0.5, solver=s),
        lambda s: design_velocity(k_A=-0.5, solver=s),
        lambda s: design_velocity(k_w=-1.0, solver=s),
    ],
    ids=["k_a<0", "k_A<0", "k_w<0"],
)
def test_infeasible_fixed_gains_raise_typed_errors(solver, call):
    with pytest.raises(InfeasibleDesignError) as info:
        call(solver)
    assert isinstance(info.value, DesignError) and isinstance(info.value, ValueError)


def test_solver_not_installed():
    with pytest.raises(SolverUnavailableError, match="not installed"):
        design_attitude(solver="NOT_A_SOLVER")
    with pytest.raises(SolverUnavailableError):
        main_design(None, "NOT_A_SOLVER", True)


def test_solver_without_semidefinite_cones():
    lp_only = [s for s in ("HIGHS", "SCIPY", "GLPK", "OSQP") if s in cp.installed_solvers()]
    if not lp_only:
        pytest.skip("no installed solver without semidefinite cones")
    with pytest.raises(SolverUnavailableError, match="semidefinite"):
        design_velocity(solver=lp_only[0])


def test_solver_stopped_early_is_a_failure():
    with pytest.raises(SolverFailedError):
        design_attitude(solver="CLARABEL", solver_options={"max_iter": 1})


@pytest.mark.skipif("SCS" not in SOLVERS, reason="needs SCS")
def test_inaccurate_or_violating_answers_are_not_certified():
    v = cp.Variable(3, name="v")
    y = cp.multiply(np.full(3, K_A_ATT), v)
    lmi = attitude_lmi(cp.Constant(K_OMEGA * np.eye(3)), y, v)
    early = solve_lmi(lmi, positive=[y, v], strict=False, solver="SCS", solver_options={"max_iters": 5})
    assert early.status != "optimal" and not early.certified
    for solver in SOLVERS:
        exact = solve_lmi(lmi, positive=[y, v], strict=False, tol=0.0, solver=solver)
        if exact.status != "optimal" or exact.certificate.max_eigenvalue <= 0.0:
            continue
        # 'optimal', but the largest eigenvalue is > 0: with no tolerance, not certified
        assert not exact.certificate.holds and not exact.certified
        return
    pytest.skip("no solver returned an 'optimal' point with a positive eigenvalue")


# --------------------------------------------------- well-posedness of the loop
def test_designed_gains_make_the_loop_well_posed():
    vehicle = Vehicle()
    w2 = vehicle.max_propeller_speed_rad_s**2
    ok, details = loop_well_posed(vehicle, K_A_VEL, K_A_ATT)
    assert ok and details.p_matrix and details.symmetric_part_psd
    g = loop_matrix_here(vehicle, K_A_VEL, K_A_ATT * np.eye(3))
    np.testing.assert_allclose(details.gain_matrix, g, atol=1e-9)
    rng = np.random.default_rng(3)
    for r in rng.uniform(-1.5 * w2, 2.5 * w2, size=(150, 4)):
        assert len(loop_solutions(g, r, w2)) == 1


def test_the_loop_gain_is_the_kernels_for_diagonal_gains():
    # The well-posedness test takes G for any K; for a diagonal K it is the G the simulation's AWC solves with.
    from quadawc.control.awc import loop_matrix

    gains = np.array([1.0, 7.0, 3.0, 0.5])
    _, details = loop_well_posed(Vehicle(), gains[0], gains[1:])
    np.testing.assert_allclose(details.gain_matrix, loop_matrix(gains, np.empty((4, 4))), rtol=1e-12, atol=1e-12)


def test_minors_are_the_principal_minors_of_i_plus_g():
    vehicle = Vehicle()
    k_a = np.array([[1.0, 2.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    _, details = loop_well_posed(vehicle, 0.5, k_a)
    a = np.eye(4) + loop_matrix_here(vehicle, 0.5, k_a)
    for mask in range(16):
        index = [i for i in range(4) if (mask >> i) & 1]
        minor = np.linalg.det(a[np.ix_(index, index)]) if index else 1.0
        assert details.minors[mask] == pytest.approx(minor, rel=1e-9, abs=1e-12)


def test_negative_thrust_gain_breaks_uniqueness():
    vehicle = Vehicle()
    w2 = vehicle.max_propeller_speed_rad_s**2
    ok, details = loop_well_posed(vehicle, -2.0, 0.0)
    assert not ok and details.min_minor < 0
    g = loop_matrix_here(vehicle, -2.0, np.zeros((3, 3)))  # = -J/2, J the ones matrix
    # equal commands rho: q = rho, q = 2 w2 - rho (all above) and q = -rho (all below)
    solutions = loop_solutions(g, np.full(4, 0.5 * w2), w2)
    assert len(solutions) == 3
    first = sorted(s[0] for s in solutions)
    np.testing.assert_allclose(first, [-0.5 * w2, 0.5 * w2, 1.5 * w2], rtol=1e-9)


def test_strongly_coupled_torque_gain_breaks_uniqueness():
    vehicle = Vehicle()
    w2 = vehicle.max_propeller_speed_rad_s**2
    k_a = np.array([[1.0, 5.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    ok, details = loop_well_posed(vehicle, 1.0, k_a)
    assert not ok
    bad = int(np.argmin(details.minors))
    g = loop_matrix_here(vehicle, 1.0, k_a)
    # a point inside the region whose Jacobian I + G Delta has a negative determinant
    q = np.array([1.5 * w2 if (bad >> i) & 1 else 0.5 * w2 for i in range(4)])
    r = q + g @ (q - np.clip(q, 0.0, w2))
    solutions = loop_solutions(g, r, w2)
    # the reversed region adds two solutions (degree 1 = 2 - 1): three in all
    assert solutions != math.inf and len(solutions) == 3


def test_sufficient_condition_is_not_necessary():
    vehicle = Vehicle()
    w2 = vehicle.max_propeller_speed_rad_s**2
    k_a = np.array([[1.0, 2.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    ok, details = loop_well_posed(vehicle, 1.0, k_a)
    assert ok and not details.symmetric_part_psd
    g = loop_matrix_here(vehicle, 1.0, k_a)
    rng = np.random.default_rng(7)
    for r in rng.uniform(-1.5 * w2, 2.5 * w2, size=(150, 4)):
        assert len(loop_solutions(g, r, w2)) == 1


@settings(max_examples=40, deadline=None)
@given(gains=st.lists(st.floats(-3, 50), min_size=4, max_size=4))
def test_diagonal_gains_well_posed_iff_all_above_minus_one(gains):
    # G = H' D H / 4 is symmetric with eigenvalues D: I + G is a P-matrix iff I + D > 0.
    # Away from the boundary (|1 + gain| >= 1e-2) every minor of a positive definite
    # I + G is >= 1e-8 by interlacing, far above the 1e-12 threshold.
    if min(abs(gain + 1.0) for gain in gains) < 1e-2:
        return
    ok, _ = loop_well_posed(Vehicle(), gains[0], gains[1:])
    assert ok == all(gain > -1.0 for gain in gains)


# ---------------------------------------------------------------- JSON and CLI
def test_json_has_exactly_the_specified_shape():
    out = design_to_json_dict(design())
    assert set(out) == {"attitude", "velocity"}
    common = {"y", "v", "strict_feasible", "nonstrict_feasible", "max_eigenvalue", "solver", "status"}
    assert set(out["attitude"]) == common | {"k_omega", "k_a"}
    assert set(out["velocity"]) == common | {"k_w", "k_A"}
    att, vel = out["attitude"], out["velocity"]
    assert np.shape(att["k_omega"]) == (3, 3) and len(att["k_a"]) == len(att["y"]) == len(att["v"]) == 3
    assert att["strict_feasible"] is False and att["nonstrict_feasible"] is True
    assert vel["strict_feasible"] is False and vel["nonstrict_feasible"] is True
    assert isinstance(vel["k_w"], float) and isinstance(vel["max_eigenvalue"], float)
    assert att["solver"] == "CLARABEL" and att["status"] == "optimal"
    assert json.loads(json.dumps(out)) == out


def test_main_design_prints_json_and_text(capsys):
    assert main_design(None, None, True) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["velocity"]["k_A"] == pytest.approx(1.0)
    assert main_design(Vehicle(), "CLARABEL", False) == 0
    text = capsys.readouterr().out
    assert "NOT FEASIBLE" in text and "non-strict (20) <= 0: FEASIBLE" in text
    assert "non-strict (36) <= 0: FEASIBLE" in text and "well-posed" in text


def test_results_are_immutable():
    d = design()
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.attitude.k_a = np.zeros(3)  # type: ignore[misc]
    with pytest.raises(ValueError):
        d.attitude.k_omega[0, 0] = 1.0
    assert "Theorem 3.1" in format_design(d)


def test_dynamic_awc_lmi_is_only_non_strictly_feasible():
    from quadawc.design import design_dynamic_awc

    result = design_dynamic_awc(Vehicle(), (5.0, 25.0, 25.0, 25.0))
    # Eigenvalues recomputed here: each channel's block [[2bx, x-bu],[*, -2u]] is singular.
    eig = np.linalg.eigvalsh(result.matrix)
    assert eig.max() <= 1e-9 * np.abs(result.matrix).max()
    assert abs(eig.max()) <= 1e-9 * np.abs(result.matrix).max()  # a zero eigenvalue: not strict
    assert result.nonstrict_feasible
    assert result.strict_margin <= 1e-7
    # K = -B^-1 Lambda by hand: thrust channel b = -1/m.
    assert result.k[0] == pytest.approx(5.0 * 1.01)
    assert result.k[1] == pytest.approx(-25.0 * 0.00585)
    with pytest.raises(DesignError, match="rates"):
        design_dynamic_awc(Vehicle(), (1.0, -1.0, 1.0, 1.0))
