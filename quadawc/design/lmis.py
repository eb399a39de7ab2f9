"""Gain design by the LMIs of Theorems 3.1 and 3.2, with independent certificates.

The controller and anti-windup (AWC) gains of eqs. (11)-(12) come from the LMIs (20)
(attitude: K_omega, K_a) and (36) (vertical velocity: K_W, K_A). They are posed in CVXPY
and solved with an open-source conic solver (Clarabel by default, SCS or any other
installed solver that takes semidefinite cones). A solver's status is never taken as
proof: every answer is re-checked with NumPy.

* Feasible: the LMI matrix is rebuilt from the solution with NumPy and its eigenvalues
  are computed with :func:`numpy.linalg.eigvalsh` (:func:`certify`).
* Infeasible: the solver's dual values, a Farkas certificate, are projected onto the
  dual cones and checked against the LMI's coefficient matrices.
* Strict against non-strict: CVXPY has no strict inequalities. The strict LMI F < 0 is
  decided with a margin on normalised variables (maximise t with F <= -t I), and the
  non-strict F <= 0 separately.

Neither (20) nor (36) is strictly feasible, for any gains and any vehicle: the quadratic
form vanishes along xi = (x, -x) for (20) and xi = (m, 1) for (36). Their non-strict forms
hold exactly when K_omega = Y + V (positive diagonal) and Y + V = m^2 K_W; every positive
AWC gain is admitted. The proofs, and what Theorems 3.1 and 3.2 still give, are in
``docs/design.md``.

The algebraic loop of Remark 4.1, (T_A, tau_A) = -diag(K_A, K_a) Dz(nominal + (T_A, tau_A))
with the coupled propeller saturation, has exactly one solution for every nominal command
if and only if det(I + G Delta) > 0 for the 16 diagonal Delta in {0, 1}^4, with
G = M^-1 diag(K_A, K_a) M (:func:`loop_well_posed`).
"""

from __future__ import annotations

import json
import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import cvxpy as cp
import numpy as np

from quadawc.model.vehicle import Vehicle

__all__ = [
    "PAPER_K_OMEGA",
    "PAPER_K_A_ATTITUDE",
    "PAPER_K_W",
    "PAPER_K_A_VELOCITY",
    "DEFAULT_SOLVER",
    "DEFAULT_MARGIN",
    "DEFAULT_TOL",
    "DesignError",
    "InfeasibleDesignError",
    "SolverUnavailableError",
    "SolverFailedError",
    "Objective",
    "Certificate",
    "FarkasCertificate",
    "LmiSolution",
    "AttitudeDesign",
    "VelocityDesign",
    "LoopWellPosedness",
    "Design",
    "certify",
    "sdp_solvers",
    "check_solver",
    "solve_lmi",
    "attitude_lmi",
    "velocity_lmi",
    "attitude_vanishing_directions",
    "velocity_vanishing_direction",
    "attitude_multipliers",
    "velocity_multipliers",
    "design_attitude",
    "design_velocity",
    "design",
    "loop_gain_matrix",
    "loop_well_posed",
    "design_to_json_dict",
    "format_design",
    "main_design",
    "saturation_designed_gains",
]

# Gains reported in Section 4 of the paper (solved there with YALMIP and MOSEK).
PAPER_K_OMEGA = 0.8915  # N m s / rad, K_omega = 0.8915 I
PAPER_K_A_ATTITUDE = 7.0  # dimensionless, K_a = 7 I
PAPER_K_W = 0.9019  # 1/s
PAPER_K_A_VELOCITY = 1.0  # dimensionless, K_A

DEFAULT_SOLVER = "CLARABEL"
DEFAULT_MARGIN = 1e-6  # margin of the strict test on normalised variables; floor of Y, V > 0
DEFAULT_TOL = 1e-7  # relative eigenvalue tolerance of a non-strict certificate (10x Clarabel's 1e-8)

_SOLVER_DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
    # SCS stops at 1e-4 by default, too coarse for an eigenvalue check; Clarabel's own
    # 1e-8 is kept (tighter makes it "inaccurate" on LMIs without an interior point).
    "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9},
}
#: Options of one more solve when the first ends "optimal_inaccurate" with the defaults: Clarabel
#: (0.11) stalls short of its 1e-8 gap on some faces of the non-strict LMIs and reaches 1e-7. The
#: answer is certified with NumPy like any other.
_SOLVER_RETRY_OPTIONS: dict[str, dict[str, Any]] = {
    "CLARABEL": {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
}
_FARKAS_RESIDUAL = 1e-6  # a Farkas certificate is accepted when ||residual||_1 <= this
_SYMMETRY_TOL = 1e-9


# ---------------------------------------------------------------------------- errors
class DesignError(ValueError):
    """A gain design could not be carried out or certified."""


class InfeasibleDesignError(DesignError):
    """The LMI (strict and non-strict) has no solution for the given data."""


class SolverUnavailableError(DesignError):
    """The requested solver is not installed or cannot solve semidefinite programs."""


class SolverFailedError(DesignError):
    """The solver crashed, stopped early, or returned an answer that is not certified."""


class Objective(str, Enum):
    """What picks one design from the family of gains that the LMI admits.

    ``PAPER``: gains that are not given are fixed at the paper's (K_omega = 0.8915 I,
    K_a = 7 I, K_W = 0.9019, K_A = 1); the LMI is solved for the multipliers Y, V.
    ``MAX_MARGIN``: gains that are not given are free (normalised to |entries| <= 1); the
    margin t of F <= -t I is maximised, and, as it is 0 for both LMIs, then the common
    floor of the gain and the multipliers under the non-strict LMI. A diagnostic more
    than a design: it gives K_omega = I, K_a = I and K_W = 1, K_A = 1.
    """

    PAPER = "paper"
    MAX_MARGIN = "max_margin"


# ---------------------------------------------------------------------- certificates
def _frozen(array: Any) -> np.ndarray:
    """A read-only float copy of ``array``."""
    out = np.array(array, dtype=float, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Certificate:
    """An eigenvalue check of a symmetric matrix inequality F < 0 or F <= 0.

    Attributes
    ----------
    eigenvalues : ndarray
        Eigenvalues of F, ascending, computed with :func:`numpy.linalg.eigvalsh`.
    max_eigenvalue : float
        Largest eigenvalue of F.
    strict : bool
        True for F < 0 (holds iff ``max_eigenvalue <= -tol``), False for F <= 0 (holds iff
        ``max_eigenvalue <= tol``).
    tol : float
        Margin (strict) or tolerance (non-strict), in the units of F.
    holds : bool
        Whether the inequality is certified.
    """

    eigenvalues: np.ndarray
    max_eigenvalue: float
    strict: bool
    tol: float
    holds: bool


def certify(matrix: Any, strict: bool = True, tol: float = 0.0) -> Certificate:
    """Check F < 0 (``strict``) or F <= 0 by the eigenvalues of the symmetric matrix F.

    Parameters
    ----------
    matrix : array_like, shape (n, n)
        The LMI matrix F, symmetric to within 1e-9 relative.
    strict : bool
        Strict F < 0: certified iff the largest eigenvalue is <= -tol (tol is a margin,
        so use tol > 0). Non-strict F <= 0: certified iff it is <= tol.
    tol : float
        Margin or tolerance, >= 0, in the units of F.

    Returns
    -------
    Certificate

    Raises
    ------
    ValueError
        If the matrix is not square, not finite or not symmetric.
    """
    f = np.asarray(matrix, dtype=float)
    if f.ndim != 2 or f.shape[0] != f.shape[1]:
        raise ValueError(f"certify: expected a square matrix, got shape {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError("certify: the matrix has non-finite entries")
    if not (tol >= 0.0 and math.isfinite(tol)):
        raise ValueError(f"certify: tol must be finite and >= 0, got {tol!r}")
    scale = max(1.0, float(np.max(np.abs(f)))) if f.size else 1.0
    if np.max(np.abs(f - f.T), initial=0.0) > _SYMMETRY_TOL * scale:
        raise ValueError("certify: the matrix is not symmetric")
    eigenvalues = np.linalg.eigvalsh(0.5 * (f + f.T))
    largest = float(eigenvalues[-1]) if eigenvalues.size else -math.inf
    holds = largest <= -tol if strict else largest <= tol
    return Certificate(_frozen(eigenvalues), largest, bool(strict), float(tol), bool(holds))


@dataclass(frozen=True, eq=False)
class FarkasCertificate:
    """A NumPy check of the solver's certificate that a non-strict LMI system is infeasible.

    For constraints G_j(x) = G_j0 + sum_i x_i G_ji in cones K_j, multipliers Z_j in the dual
    cones with sum_j <Z_j, G_j0> = -1 give, for every feasible x,
    0 <= sum_j <Z_j, G_j(x)> = -1 + r'x, so ||x||_inf >= 1 / ||r||_1.

    Attributes
    ----------
    residual : float
        ||r||_1, r_i = sum_j <Z_j, G_ji>, after projecting Z_j onto the dual cones.
    radius : float
        1 / residual: no solution x has ||x||_inf below it (in the variables' units).
    verified : bool
        Whether the certificate exists and residual <= 1e-6.
    """

    residual: float
    radius: float
    verified: bool


@dataclass(frozen=True, eq=False)
class LmiSolution:
    """One solve of an LMI problem and its independent check.

    Attributes
    ----------
    strict : bool
        Whether this was the strict test (maximise t, F <= -t I) or the non-strict one.
    status : str
        CVXPY's status string ("optimal", "optimal_inaccurate", "infeasible", ...).
    solver : str
        Solver name.
    solve_time_s : float
        Time the solver reports for itself (s); NaN if it reports none.
    wall_time_s : float
        Wall-clock time of the whole call including CVXPY's compilation (s).
    values : dict of str to ndarray, or None
        Variable values by CVXPY name, None without a solution.
    matrix : ndarray or None
        F at the solution, evaluated by CVXPY.
    certificate : Certificate or None
        Eigenvalue check of ``matrix`` (see :func:`certify`).
    positivity_min : float or None
        Smallest eigenvalue (entry) over the expressions required to be positive.
    achieved_margin : float or None
        The optimal t of the strict test, or the floor s of a ``maximise_floor`` solve;
        None otherwise.
    certified : bool
        status == "optimal", and the eigenvalue and positivity checks hold.
    infeasibility : FarkasCertificate or None
        Check of the solver's infeasibility certificate when it reports "infeasible".
    """

    strict: bool
    status: str
    solver: str
    solve_time_s: float
    wall_time_s: float
    values: dict[str, np.ndarray] | None
    matrix: np.ndarray | None
    certificate: Certificate | None
    positivity_min: float | None
    achieved_margin: float | None
    certified: bool
    infeasibility: FarkasCertificate | None = None


# ---------------------------------------------------------------------- generic layer
def sdp_solvers() -> list[str]:
    """Installed CVXPY solvers that accept semidefinite cones (e.g. ``["CLARABEL", "SCS"]``)."""
    from cvxpy.reductions.solvers.defines import SOLVER_MAP_CONIC

    names = []
    for name in cp.installed_solvers():
        solver = SOLVER_MAP_CONIC.get(name)
        constraints = getattr(solver, "SUPPORTED_CONSTRAINTS", ())
        if any(c.__name__ in ("PSD", "SvecPSD") for c in constraints):
            names.append(name)
    return names


def check_solver(solver: str) -> str:
    """``solver``'s CVXPY name if it is installed and takes semidefinite cones; else :class:`SolverUnavailableError`."""
    name = str(solver).upper()
    available = sdp_solvers()
    if name not in available:
        installed = name in cp.installed_solvers()
        reason = "cannot solve semidefinite programs" if installed else "is not installed"
        raise SolverUnavailableError(
            f"solver {name!r} {reason}; installed solvers with semidefinite cones: "
            f"{', '.join(available) or 'none'}"
        )
    return name


def _cone_constraint(expr: cp.Expression, kind: str) -> cp.Constraint:
    if kind == "psd":
        return expr >> 0
    return expr >= 0


def _affine_coefficients(
    exprs: Sequence[cp.Expression],
) -> tuple[list[np.ndarray], list[list[np.ndarray]]]:
    """Constant terms G_j0 and coefficients G_ji of affine expressions, by evaluation."""
    variables: list[cp.Variable] = []
    for expr in exprs:
        for var in expr.variables():
            if all(var.id != known.id for known in variables):
                variables.append(var)
    saved = [var.value for var in variables]

    def evaluate() -> list[np.ndarray]:
        return [np.array(expr.value, dtype=float, ndmin=1) for expr in exprs]

    try:
        for var in variables:
            var.value = np.zeros(var.shape)
        constant = evaluate()
        coefficients: list[list[np.ndarray]] = []
        for var in variables:
            if var.is_symmetric() and len(var.shape) == 2:
                n = var.shape[0]
                units = []
                for i in range(n):
                    for j in range(i, n):
                        unit = np.zeros(var.shape)
                        unit[i, j] = unit[j, i] = 1.0
                        units.append(unit)
            else:
                units = []
                for index in np.ndindex(*var.shape):
                    unit = np.zeros(var.shape)
                    unit[index] = 1.0
                    units.append(unit)
            for unit in units:
                var.value = unit
                coefficients.append([v - c for v, c in zip(evaluate(), constant)])
            var.value = np.zeros(var.shape)
    finally:
        for var, value in zip(variables, saved):
            var.value = value
    return constant, coefficients


def _project_dual(value: Any, kind: str) -> np.ndarray:
    z = np.array(value, dtype=float, ndmin=1)
    if kind == "psd":
        z = 0.5 * (z + z.T)
        w, q = np.linalg.eigh(z)
        return (q * np.clip(w, 0.0, None)) @ q.T
    return np.clip(z, 0.0, None)


def _farkas(
    cones: Sequence[tuple[cp.Expression, str]], constraints: Sequence[cp.Constraint]
) -> FarkasCertificate:
    """Verify the solver's dual values as a certificate that the cone system is empty."""
    duals = [c.dual_value for c in constraints]
    if any(d is None for d in duals):
        return FarkasCertificate(math.inf, 0.0, False)
    z = [_project_dual(d, kind) for d, (_, kind) in zip(duals, cones)]
    constant, coefficients = _affine_coefficients([expr for expr, _ in cones])
    gap = sum(float(np.sum(zj * gj.reshape(zj.shape))) for zj, gj in zip(z, constant))
    if not gap < 0.0:
        return FarkasCertificate(math.inf, 0.0, False)
    residual = 0.0
    for column in coefficients:
        residual += abs(sum(float(np.sum(zj * gj.reshape(zj.shape))) for zj, gj in zip(z, column)))
    residual /= -gap
    radius = math.inf if residual == 0.0 else 1.0 / residual
    return FarkasCertificate(residual, radius, residual <= _FARKAS_RESIDUAL)


def _min_positive(expr_values: Sequence[np.ndarray]) -> float | None:
    smallest = None
    for value in expr_values:
        value = np.atleast_1d(np.asarray(value, dtype=float))
        if value.ndim == 2 and value.shape[0] == value.shape[1] and value.shape[0] > 1:
            low = float(np.linalg.eigvalsh(0.5 * (value + value.T))[0])
        else:
            low = float(np.min(value))
        smallest = low if smallest is None else min(smallest, low)
    return smallest


def _is_matrix(expr: cp.Expression) -> bool:
    return len(expr.shape) == 2 and expr.shape[0] == expr.shape[1] and expr.shape[0] > 1


def solve_lmi(
    lmi: cp.Expression,
    *,
    positive: Sequence[cp.Expression] = (),
    bounded: Sequence[cp.Expression] = (),
    strict: bool = True,
    margin: float = DEFAULT_MARGIN,
    tol: float = DEFAULT_TOL,
    objective: cp.Minimize | cp.Maximize | None = None,
    maximise_floor: bool = False,
    solver: str = DEFAULT_SOLVER,
    solver_options: Mapping[str, Any] | None = None,
) -> LmiSolution:
    """Solve F(x) < 0 (``strict``) or F(x) <= 0 for an affine symmetric F, and certify it.

    Strict test: maximise t subject to F <= -t I, P_k >= t (each ``positive`` expression,
    as a matrix or entrywise), |b| <= 1 entrywise (each ``bounded`` expression, the
    normalisation that makes t meaningful for a homogeneous LMI) and t <= 1. Certified iff
    the status is "optimal", the largest eigenvalue of F is <= -margin and every P_k is
    >= margin (NumPy).

    Non-strict: F <= 0, P_k >= margin, |b| <= 1, with ``objective`` (default: none).
    Certified iff the status is "optimal", the largest eigenvalue of F is
    <= tol * max(1, ||F||_2) and every P_k > 0 (NumPy). A reported "infeasible" comes with a
    :class:`FarkasCertificate` checked with NumPy.

    Parameters
    ----------
    lmi : cvxpy.Expression, shape (n, n)
        F(x), affine in the CVXPY variables, symmetric (it is symmetrised).
    positive : sequence of cvxpy.Expression
        Expressions required to be positive (definite): square matrices in the PSD
        sense, others entrywise.
    bounded : sequence of cvxpy.Expression
        Expressions normalised to [-1, 1] entrywise.
    strict : bool
        Which test to run.
    margin : float
        Strict margin on normalised variables; floor of the positive expressions.
    tol : float
        Relative eigenvalue tolerance of the non-strict certificate.
    objective : cvxpy.Minimize or cvxpy.Maximize, optional
        Objective of the non-strict problem (ignored by the strict test).
    maximise_floor : bool
        Non-strict problem only, instead of ``objective``: maximise the common floor
        s <= 1 of the positive expressions (P_k >= s, s >= margin), the point of the
        non-strict feasible set farthest from the positivity boundary.
    solver : str
        CVXPY solver name, e.g. "CLARABEL" or "SCS".
    solver_options : mapping, optional
        Keyword arguments for the solver; they override the defaults (SCS:
        eps_abs = eps_rel = 1e-9; Clarabel: its own, and when they end "optimal_inaccurate",
        one more solve at 1e-7).

    Returns
    -------
    LmiSolution

    Raises
    ------
    SolverUnavailableError
        If the solver is not installed or takes no semidefinite cones.
    SolverFailedError
        If the solver raises an error.
    """
    name = check_solver(solver)
    if not (margin > 0.0 and math.isfinite(margin)):
        raise DesignError(f"margin must be positive and finite, got {margin!r}")
    if not (tol >= 0.0 and math.isfinite(tol)):
        raise DesignError(f"tol must be finite and >= 0, got {tol!r}")
    n = lmi.shape[0]
    f = 0.5 * (lmi + lmi.T)
    cones: list[tuple[cp.Expression, str]] = []
    t = cp.Variable(name="_margin") if (strict or maximise_floor) else None
    floor = t if t is not None else margin
    cones.append(((-f - t * np.eye(n)) if strict else -f, "psd"))
    for expr in positive:
        if _is_matrix(expr):
            sym = 0.5 * (expr + expr.T)
            cones.append((sym - floor * np.eye(expr.shape[0]), "psd"))
        else:
            cones.append((expr - floor, "nonneg"))
    for expr in bounded:
        cones.append((1 - expr, "nonneg"))
        cones.append((1 + expr, "nonneg"))
    if t is not None:
        cones.append((1 - t, "nonneg"))
        if not strict:
            cones.append((t - margin, "nonneg"))
    constraints = [_cone_constraint(expr, kind) for expr, kind in cones]
    if t is not None:
        problem = cp.Problem(cp.Maximize(t), constraints)
    else:
        problem = cp.Problem(objective if objective is not None else cp.Minimize(0), constraints)
    options = dict(_SOLVER_DEFAULT_OPTIONS.get(name, {}))
    options.update(solver_options or {})
    start = time.perf_counter()
    _solve(problem, name, options)
    if problem.status == cp.OPTIMAL_INACCURATE and not solver_options and name in _SOLVER_RETRY_OPTIONS:
        _solve(problem, name, {**options, **_SOLVER_RETRY_OPTIONS[name]})
    wall = time.perf_counter() - start
    status = str(problem.status)
    solve_time = problem.solver_stats.solve_time if problem.solver_stats else None
    solve_time = float(solve_time) if solve_time is not None else math.nan

    values = matrix = certificate = positivity = achieved = None
    infeasibility = None
    certified = False
    if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and f.value is not None:
        own = [var for var in problem.variables() if t is None or var.id != t.id]
        values = {var.name(): _frozen(var.value) for var in own}
        matrix = _frozen(f.value)
        positivity = _min_positive([expr.value for expr in positive]) if positive else None
        if t is not None:
            achieved = float(t.value)
        if strict:
            certificate = certify(matrix, strict=True, tol=margin)
            positive_ok = positivity is None or positivity >= margin
        else:
            scale = max(1.0, float(np.linalg.norm(matrix, 2)))
            certificate = certify(matrix, strict=False, tol=tol * scale)
            positive_ok = positivity is None or positivity > 0.0
        certified = status == cp.OPTIMAL and certificate.holds and positive_ok
    elif status == cp.INFEASIBLE and not strict:
        infeasibility = _farkas(cones, constraints)
    return LmiSolution(
        strict=bool(strict),
        status=status,
        solver=name,
        solve_time_s=solve_time,
        wall_time_s=wall,
        values=values,
        matrix=matrix,
        certificate=certificate,
        positivity_min=positivity,
        achieved_margin=achieved,
        certified=certified,
        infeasibility=infeasibility,
    )


# ------------------------------------------------------------------------- the LMIs
def attitude_lmi(k_omega: Any, y: Any, v: Any) -> Any:
    """LMI matrix of Theorem 3.1, eq. (20), as derived from (31)-(32).

    F = [[-(K_omega + K_omega')/2, -(Y + V + K_omega')/2], [*, -(Y + V)]], required < 0.

    Parameters
    ----------
    k_omega : array_like or cvxpy.Expression, shape (3, 3)
        Controller gain K_omega (N m s / rad).
    y, v : array_like or cvxpy.Expression, shape (3,)
        Diagonals of the multipliers Y = K_a V and V = W^-1 (N m s / rad).

    Returns
    -------
    ndarray or cvxpy.Expression, shape (6, 6)
        NumPy if all inputs are NumPy, CVXPY otherwise.
    """
    symbolic = any(isinstance(a, cp.Expression) for a in (k_omega, y, v))
    if symbolic:
        s = cp.diag(y + v)
        return cp.bmat([[-(k_omega + k_omega.T) / 2, -(s + k_omega.T) / 2], [-(s + k_omega) / 2, -s]])
    k = np.asarray(k_omega, dtype=float)
    s = np.diag(np.asarray(y, dtype=float) + np.asarray(v, dtype=float))
    return np.block([[-(k + k.T) / 2, -(s + k.T) / 2], [-(s + k) / 2, -s]])


def velocity_lmi(k_w: Any, y: Any, v: Any, mass_kg: float) -> Any:
    """LMI matrix of Theorem 3.2, eq. (36), as derived from (46)-(47).

    F = [[-K_W, ((Y + V)/m + m K_W)/2], [*, -(Y + V)]], required < 0.

    Parameters
    ----------
    k_w : float or cvxpy.Expression
        Velocity gain K_W (1/s).
    y, v : float or cvxpy.Expression
        Multipliers Y = K_A V and V = W^-1 (kg^2/s).
    mass_kg : float
        Vehicle mass m (kg).

    Returns
    -------
    ndarray or cvxpy.Expression, shape (2, 2)
    """
    m = float(mass_kg)
    symbolic = any(isinstance(a, cp.Expression) for a in (k_w, y, v))
    if symbolic:
        k_w, y, v = (
            cp.reshape(a if isinstance(a, cp.Expression) else cp.Constant(a), (1, 1), order="F")
            for a in (k_w, y, v)
        )
        s = y + v
        off = (s / m + m * k_w) / 2
        return cp.bmat([[-k_w, off], [off, -s]])
    s = float(y) + float(v)
    off = (s / m + m * float(k_w)) / 2
    return np.array([[-float(k_w), off], [off, -s]])


def attitude_vanishing_directions() -> np.ndarray:
    """Orthonormal basis N (6 x 3) of xi = (x, -x), on which the form of (20) vanishes.

    N' F N = 0 for every K_omega, Y, V, so F < 0 is impossible (docs/design.md).
    """
    eye = np.eye(3)
    return np.vstack([eye, -eye]) / math.sqrt(2.0)


def velocity_vanishing_direction(mass_kg: float) -> np.ndarray:
    """Unit vector xi = (m, 1)/sqrt(1 + m^2) (2 x 1) on which the form of (36) vanishes."""
    m = float(mass_kg)
    return (np.array([[m], [1.0]]) / math.hypot(m, 1.0))


def _vanishing_residual(build: Any, point: Sequence[np.ndarray], basis: np.ndarray) -> float:
    """max over the affine basis of ||N' F_i N||: zero proves N' F(x) N = 0 for all x."""
    base = [np.array(p, dtype=float) for p in point]
    worst = float(np.max(np.abs(basis.T @ build(*[np.zeros_like(p) for p in base]) @ basis)))
    for k, p in enumerate(base):
        for index in np.ndindex(*p.shape):
            args = [np.zeros_like(q) for q in base]
            args[k][index] = 1.0
            worst = max(worst, float(np.max(np.abs(basis.T @ build(*args) @ basis))))
    # and at the point itself (the fixed gains are part of F's constant term)
    worst = max(worst, float(np.max(np.abs(basis.T @ build(*base) @ basis))))
    return worst


def attitude_multipliers(k_omega: Any, k_a: Any) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form Y, V that make (20) hold non-strictly: V = K_omega (I + K_a)^-1, Y = K_a V.

    Parameters
    ----------
    k_omega : float or array_like
        K_omega (N m s / rad): scalar (times I), 3 diagonal entries, or a 3 x 3 matrix,
        which must be positive diagonal (the only K_omega that (20) admits).
    k_a : float or array_like
        K_a, scalar or 3 diagonal entries, positive.

    Returns
    -------
    y, v : ndarray, shape (3,)
        Diagonals of Y and V (N m s / rad).

    Raises
    ------
    InfeasibleDesignError
        If K_omega is not positive diagonal or K_a is not positive.
    """
    k = _gain_matrix(k_omega, "k_omega")
    if np.max(np.abs(k - np.diag(np.diag(k)))) > 0.0 or np.min(np.diag(k)) <= 0.0:
        raise InfeasibleDesignError(
            "LMI (20) admits only a positive diagonal K_omega (it forces K_omega = Y + V)"
        )
    a = _awc_diagonal(k_a, "k_a")
    if np.min(a) <= 0.0:
        raise InfeasibleDesignError("LMI (20) needs K_a = Y V^-1 with Y, V positive: K_a > 0")
    v = np.diag(k) / (1.0 + a)
    return a * v, v


def velocity_multipliers(vehicle: Vehicle, k_w: float, k_A: float) -> tuple[float, float]:
    """Closed-form Y, V that make (36) hold non-strictly: Y + V = m^2 K_W, Y = K_A V.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies the mass m (kg).
    k_w : float
        K_W (1/s), positive.
    k_A : float
        K_A, positive.

    Returns
    -------
    y, v : float
        The multipliers (kg^2/s).

    Raises
    ------
    InfeasibleDesignError
        If K_W or K_A is not positive.
    """
    if not (float(k_w) > 0.0 and float(k_A) > 0.0):
        raise InfeasibleDesignError("LMI (36) needs K_W > 0 and K_A = Y/V > 0")
    v = vehicle.mass_kg**2 * float(k_w) / (1.0 + float(k_A))
    return float(k_A) * v, v


# --------------------------------------------------------------------- input parsing
def _finite(array: np.ndarray, name: str) -> np.ndarray:
    if not np.all(np.isfinite(array)):
        raise DesignError(f"{name}: must be finite, got {array.tolist()!r}")
    return array


def _gain_matrix(value: Any, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = float(a) * np.eye(3)
    elif a.shape == (3,):
        a = np.diag(a)
    elif a.shape != (3, 3):
        raise DesignError(
            f"{name}: expected a scalar, 3 diagonal entries or a 3x3 matrix, got shape {a.shape}"
        )
    return _finite(a, name)


def _awc_diagonal(value: Any, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.shape == (3, 3):
        if np.max(np.abs(a - np.diag(np.diag(a)))) > 0.0:
            raise InfeasibleDesignError(
                f"{name}: the LMI gives K_a = Y V^-1 with Y, V diagonal; "
                "a non-diagonal K_a is outside its family"
            )
        a = np.diag(a)
    elif a.ndim == 0:
        a = np.full(3, float(a))
    elif a.shape != (3,):
        raise DesignError(
            f"{name}: expected a scalar, 3 diagonal entries or a diagonal 3x3 matrix, got shape {a.shape}"
        )
    return _finite(a.copy(), name)


def _scalar(value: Any, name: str) -> float:
    a = np.asarray(value, dtype=float)
    if a.size != 1:
        raise DesignError(f"{name}: expected a scalar, got shape {a.shape}")
    return float(_finite(a.reshape(()), name))


# -------------------------------------------------------------------------- designs
@dataclass(frozen=True, eq=False)
class AttitudeDesign:
    """Gains of the attitude controller (11) from LMI (20), Theorem 3.1, and their certificate.

    Attributes
    ----------
    k_omega : ndarray, shape (3, 3)
        Controller gain K_omega (N m s / rad).
    k_a : ndarray, shape (3,)
        Diagonal of the AWC gain K_a = Y V^-1.
    y, v : ndarray, shape (3,)
        Diagonals of the multipliers Y, V (N m s / rad).
    matrix : ndarray, shape (6, 6)
        LMI (20) rebuilt with NumPy at the certified solution.
    eigenvalues : ndarray, shape (6,)
        Its eigenvalues (NumPy, ascending).
    strict_feasible, nonstrict_feasible : bool
        Whether F < 0 (with ``margin``, normalised) and F <= 0 are certified.
    certification : str
        How: "strict" (F <= -margin I), "exact" (the solver's point rounded onto the face
        Y + V = K_omega, F <= 0 up to rounding, 100 n eps ||F||), or "tolerance" (the
        solver's point, largest eigenvalue <= tol ||F||).
    strict_obstruction : float
        max ||N' F_i N|| over F's affine basis, N = (I, -I)/sqrt(2): 0 proves F < 0
        infeasible for all variables.
    margin : float
        Strict margin on normalised variables; floor of Y, V in the non-strict solve.
    tol : float
        Absolute eigenvalue tolerance of the certificate that was used.
    objective : Objective
    solver, status : str
        Solver and the status of the solve that gave the certified solution.
    solve_time_s : float
        Solver time of all solves of this design (s).
    strict_solution, nonstrict_solution : LmiSolution, LmiSolution or None
        The two solves.
    """

    k_omega: np.ndarray
    k_a: np.ndarray
    y: np.ndarray
    v: np.ndarray
    matrix: np.ndarray
    eigenvalues: np.ndarray
    strict_feasible: bool
    nonstrict_feasible: bool
    certification: str
    strict_obstruction: float
    margin: float
    tol: float
    objective: Objective
    solver: str
    status: str
    solve_time_s: float
    strict_solution: LmiSolution = field(repr=False)
    nonstrict_solution: LmiSolution | None = field(repr=False)

    @property
    def max_eigenvalue(self) -> float:
        """Largest eigenvalue of (20) at the certified solution."""
        return float(self.eigenvalues[-1])


@dataclass(frozen=True, eq=False)
class VelocityDesign:
    """Gains of the velocity controller (12) from LMI (36), Theorem 3.2, and their certificate.

    Attributes
    ----------
    k_w : float
        Controller gain K_W (1/s).
    k_A : float
        AWC gain K_A = Y / V.
    y, v : float
        Multipliers (kg^2/s).
    mass_kg : float
        The vehicle mass that enters (36) (kg).
    matrix : ndarray, shape (2, 2)
        LMI (36) rebuilt with NumPy at the certified solution.
    eigenvalues : ndarray, shape (2,)
        Its eigenvalues (NumPy, ascending).
    strict_feasible, nonstrict_feasible : bool
        Whether F < 0 (with ``margin``, normalised) and F <= 0 are certified.
    certification : str
        "strict", "exact" (rounded onto Y + V = m^2 K_W) or "tolerance", as in
        :class:`AttitudeDesign`.
    strict_obstruction : float
        max |xi' F_i xi| over F's affine basis, xi = (m, 1)/sqrt(1 + m^2): 0 proves F < 0
        infeasible.
    margin, tol, objective, solver, status, solve_time_s, strict_solution, nonstrict_solution
        As in :class:`AttitudeDesign`.
    """

    k_w: float
    k_A: float
    y: float
    v: float
    mass_kg: float
    matrix: np.ndarray
    eigenvalues: np.ndarray
    strict_feasible: bool
    nonstrict_feasible: bool
    certification: str
    strict_obstruction: float
    margin: float
    tol: float
    objective: Objective
    solver: str
    status: str
    solve_time_s: float
    strict_solution: LmiSolution = field(repr=False)
    nonstrict_solution: LmiSolution | None = field(repr=False)

    @property
    def max_eigenvalue(self) -> float:
        """Largest eigenvalue of (36) at the certified solution."""
        return float(self.eigenvalues[-1])


def _raise_uncertified(lmi_name: str, solution: LmiSolution) -> None:
    """Turn a non-certified non-strict solve into the right typed exception."""
    where = f"LMI {lmi_name}, solver {solution.solver}"
    if solution.status == cp.INFEASIBLE:
        farkas = solution.infeasibility
        proof = (
            "; Farkas certificate checked with NumPy: no solution with variables below "
            f"{farkas.radius:.3g}"
            if farkas is not None and farkas.verified
            else "; the solver's infeasibility certificate did not pass the NumPy check"
        )
        raise InfeasibleDesignError(f"{where}: infeasible, strictly and non-strictly{proof}")
    if solution.status == cp.OPTIMAL and solution.certificate is not None:
        cert = solution.certificate
        raise SolverFailedError(
            f"{where}: status 'optimal' but not certified: largest eigenvalue {cert.max_eigenvalue:.3g} "
            f"> tolerance {cert.tol:.3g} or a multiplier is not positive (min {solution.positivity_min})"
        )
    raise SolverFailedError(f"{where}: status {solution.status!r}, not certified")


def _objective(objective: Objective | str) -> Objective:
    try:
        return Objective(objective)
    except ValueError:
        choices = ", ".join(o.value for o in Objective)
        raise DesignError(f"unknown objective {objective!r}; choose one of {choices}") from None


def _rounding_tol(matrix: np.ndarray) -> float:
    """Eigenvalue tolerance at floating-point rounding level for ``matrix``."""
    return 100.0 * matrix.shape[0] * np.finfo(float).eps * max(1.0, float(np.linalg.norm(matrix, 2)))


def _solve(problem: cp.Problem, name: str, options: Mapping[str, Any]) -> None:
    try:
        with warnings.catch_warnings():
            # CVXPY warns on inaccurate solutions; the status is reported and never certified
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=name, **options)
    except cp.error.SolverError as exc:
        raise SolverFailedError(f"solver {name} failed: {exc}".splitlines()[0]) from exc


def _solve_both(
    lmi_name: str,
    lmi: cp.Expression,
    positive: list[cp.Expression],
    bounded: list[cp.Expression],
    goal: Objective,
    common: Mapping[str, Any],
) -> tuple[LmiSolution, LmiSolution | None]:
    """The strict test, then (if it is not certified) the non-strict solve, status 'optimal'."""
    strict = solve_lmi(lmi, positive=positive, bounded=bounded, strict=True, **common)
    if strict.certified:
        return strict, None
    nonstrict = solve_lmi(
        lmi,
        positive=positive,
        bounded=bounded,
        strict=False,
        maximise_floor=goal is Objective.MAX_MARGIN,
        **common,
    )
    if nonstrict.status != cp.OPTIMAL or nonstrict.values is None:
        _raise_uncertified(lmi_name, nonstrict)
    return strict, nonstrict


def _check_point(
    lmi_name: str,
    matrix: np.ndarray,
    positives: Sequence[float],
    strict: LmiSolution,
    nonstrict: LmiSolution | None,
    exact: tuple[np.ndarray, Sequence[float]] | None,
    margin: float,
    tol: float,
) -> tuple[Certificate, str]:
    """Certify the design point with NumPy; return the certificate and how it was certified.

    ``exact`` is the solver's point rounded onto the face where the non-strict LMI is
    tight (docs/design.md); it is preferred when it passes at rounding level.
    """
    if nonstrict is None:
        cert = certify(matrix, strict=True, tol=margin)
        if cert.holds and min(positives) >= margin:
            return cert, "strict"
    else:
        if exact is not None:
            exact_matrix, exact_positives = exact
            cert = certify(exact_matrix, strict=False, tol=_rounding_tol(exact_matrix))
            if cert.holds and min(exact_positives) > 0.0:
                return cert, "exact"
        cert = certify(matrix, strict=False, tol=tol * max(1.0, float(np.linalg.norm(matrix, 2))))
        if cert.holds and min(positives) > 0.0:
            return cert, "tolerance"
        if not nonstrict.certified:
            _raise_uncertified(lmi_name, nonstrict)
    solver = (nonstrict or strict).solver
    raise SolverFailedError(
        f"LMI {lmi_name}, solver {solver}: the solution fails the NumPy check "
        f"(largest eigenvalue {cert.max_eigenvalue:.3g}, tolerance {cert.tol:.3g})"
    )


def design_attitude(
    vehicle: Vehicle | None = None,
    *,
    k_omega: Any = None,
    k_a: Any = None,
    objective: Objective | str = Objective.PAPER,
    solver: str = DEFAULT_SOLVER,
    margin: float = DEFAULT_MARGIN,
    tol: float = DEFAULT_TOL,
    solver_options: Mapping[str, Any] | None = None,
) -> AttitudeDesign:
    """Design K_omega and K_a by LMI (20) of Theorem 3.1 and certify the result.

    First the strict LMI is tested (maximise t: F <= -t I, K_omega, Y, V >= t I, with the
    free variables normalised to [-1, 1] when K_omega is free); if it is not certified
    with ``margin``, the non-strict LMI F <= 0 with Y, V >= margin is solved. Its point is
    certified with NumPy, preferably after rounding it onto the face Y + V = K_omega
    where (20) is tight ("exact": eigenvalues <= rounding level), else as the solver gave
    it ("tolerance": largest eigenvalue <= tol * ||F||).

    Parameters
    ----------
    vehicle : Vehicle, optional
        Not used by (20), which involves no vehicle parameter; accepted for symmetry.
    k_omega : float or array_like, optional
        Fixed K_omega (N m s / rad): scalar (times I), 3 diagonal entries or 3 x 3.
    k_a : float or array_like, optional
        Fixed K_a: scalar or 3 diagonal entries.
    objective : Objective or str
        "paper" (default): gains not given take the paper's values, K_omega = 0.8915 I,
        K_a = 7 I. "max_margin": gains not given are free; the strict margin is
        maximised, and, as it is 0, then the floor of K_omega, Y, V (normalised to <= 1).
    solver : str
        CVXPY solver ("CLARABEL", "SCS", ...).
    margin : float
        Strict margin on normalised variables, and floor of Y, V in the non-strict solve.
    tol : float
        Relative eigenvalue tolerance of a "tolerance" certificate.
    solver_options : mapping, optional
        Passed to the solver.

    Returns
    -------
    AttitudeDesign

    Raises
    ------
    InfeasibleDesignError
        If neither the strict nor the non-strict LMI has a solution (e.g. a non-diagonal
        K_omega, or K_a <= 0).
    SolverUnavailableError, SolverFailedError
        See :func:`solve_lmi`; also when the solver's answer fails the NumPy check.

    References
    ----------
    Theorem 3.1, eqs. (20) and (23)-(32).
    """
    del vehicle
    goal = _objective(objective)
    if goal is Objective.PAPER:
        k_omega = PAPER_K_OMEGA if k_omega is None else k_omega
        k_a = PAPER_K_A_ATTITUDE if k_a is None else k_a
    fixed_k = None if k_omega is None else _gain_matrix(k_omega, "k_omega")
    fixed_a = None if k_a is None else _awc_diagonal(k_a, "k_a")

    k_var = cp.Variable((3, 3), name="k_omega") if fixed_k is None else None
    v_var = cp.Variable(3, name="v")
    y_var = cp.Variable(3, name="y") if fixed_a is None else None
    k_expr = k_var if k_var is not None else cp.Constant(fixed_k)
    y_expr = y_var if y_var is not None else cp.multiply(fixed_a, v_var)
    lmi = attitude_lmi(k_expr, y_expr, v_var)
    positive = [y_expr, v_var]
    bounded: list[cp.Expression] = []
    if k_var is not None:  # homogeneous in (K_omega, Y, V): normalise
        positive.insert(0, k_var)
        bounded = [k_var, y_expr, v_var]
    common = dict(margin=margin, tol=tol, solver=solver, solver_options=solver_options)
    strict, nonstrict = _solve_both("(20)", lmi, positive, bounded, goal, common)
    values = (nonstrict or strict).values
    k = np.array(values["k_omega"]) if fixed_k is None else fixed_k
    v = np.array(values["v"])
    y = np.array(values["y"]) if fixed_a is None else fixed_a * v

    def positives(kk: np.ndarray, yy: np.ndarray, vv: np.ndarray) -> list[float]:
        return [float(np.min(yy)), float(np.min(vv)), float(np.linalg.eigvalsh((kk + kk.T) / 2)[0])]

    exact = None
    if nonstrict is not None:
        # Round onto the face where (20) is tight: K_omega diagonal, Y + V = K_omega.
        off = np.max(np.abs(k - np.diag(np.diag(k))))
        k_exact = np.diag(np.diag(k)) if off <= 1e-9 * max(1.0, float(np.abs(k).max())) else k
        ratio = y / v if fixed_a is None else fixed_a
        v_exact = np.diag(k_exact) / (1.0 + ratio)
        y_exact = ratio * v_exact
        exact_point = (k_exact, y_exact, v_exact)
        exact = (attitude_lmi(*exact_point), positives(*exact_point))
    matrix = attitude_lmi(k, y, v)
    cert, how = _check_point("(20)", matrix, positives(k, y, v), strict, nonstrict, exact, margin, tol)
    if how == "exact":
        k, y, v = exact_point
        matrix = exact[0]
    obstruction = _vanishing_residual(attitude_lmi, [k, y, v], attitude_vanishing_directions())
    times = [s.solve_time_s for s in (strict, nonstrict) if s is not None]
    chosen = nonstrict or strict
    return AttitudeDesign(
        k_omega=_frozen(k),
        k_a=_frozen(y / v if fixed_a is None else fixed_a),
        y=_frozen(y),
        v=_frozen(v),
        matrix=_frozen(matrix),
        eigenvalues=cert.eigenvalues,
        strict_feasible=how == "strict",
        nonstrict_feasible=True,
        certification=how,
        strict_obstruction=obstruction,
        margin=float(margin),
        tol=float(cert.tol),
        objective=goal,
        solver=chosen.solver,
        status=chosen.status,
        solve_time_s=float(np.nansum(times)),
        strict_solution=strict,
        nonstrict_solution=nonstrict,
    )


def design_velocity(
    vehicle: Vehicle | None = None,
    *,
    k_w: float | None = None,
    k_A: float | None = None,
    objective: Objective | str = Objective.PAPER,
    solver: str = DEFAULT_SOLVER,
    margin: float = DEFAULT_MARGIN,
    tol: float = DEFAULT_TOL,
    solver_options: Mapping[str, Any] | None = None,
) -> VelocityDesign:
    """Design K_W and K_A by LMI (36) of Theorem 3.2 and certify the result.

    As :func:`design_attitude`: strict test first, then the non-strict LMI, whose point is
    preferably rounded onto the face Y + V = m^2 K_W where (36) is tight.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Its mass m enters (36); default ``Vehicle()`` (m = 1.01 kg).
    k_w : float, optional
        Fixed K_W (1/s).
    k_A : float, optional
        Fixed K_A.
    objective : Objective or str
        "paper" (default): gains not given take the paper's values, K_W = 0.9019, K_A = 1.
        "max_margin": gains not given are free (see :func:`design_attitude`).
    solver, margin, tol, solver_options
        As in :func:`design_attitude`.

    Returns
    -------
    VelocityDesign

    Raises
    ------
    InfeasibleDesignError
        If neither the strict nor the non-strict LMI has a solution (K_W <= 0 or K_A <= 0).
    SolverUnavailableError, SolverFailedError
        See :func:`solve_lmi`.

    References
    ----------
    Theorem 3.2, eqs. (36) and (37)-(47).
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    mass = float(vehicle.mass_kg)
    goal = _objective(objective)
    if goal is Objective.PAPER:
        k_w = PAPER_K_W if k_w is None else k_w
        k_A = PAPER_K_A_VELOCITY if k_A is None else k_A
    fixed_w = None if k_w is None else _scalar(k_w, "k_w")
    fixed_a = None if k_A is None else _scalar(k_A, "k_A")

    w_var = cp.Variable(name="k_w") if fixed_w is None else None
    v_var = cp.Variable(name="v")
    y_var = cp.Variable(name="y") if fixed_a is None else None
    w_expr = w_var if w_var is not None else cp.Constant(fixed_w)
    y_expr = y_var if y_var is not None else fixed_a * v_var
    lmi = velocity_lmi(w_expr, y_expr, v_var, mass)
    positive = [y_expr, v_var]
    bounded: list[cp.Expression] = []
    if w_var is not None:  # homogeneous in (K_W, Y, V): normalise
        positive.insert(0, w_var)
        bounded = [w_var, y_expr, v_var]
    common = dict(margin=margin, tol=tol, solver=solver, solver_options=solver_options)
    strict, nonstrict = _solve_both("(36)", lmi, positive, bounded, goal, common)
    values = (nonstrict or strict).values
    kw = float(values["k_w"]) if fixed_w is None else fixed_w
    v = float(values["v"])
    y = float(values["y"]) if fixed_a is None else fixed_a * v
    exact = None
    if nonstrict is not None:
        # Round onto the face where (36) is tight: Y + V = m^2 K_W.
        ratio = y / v if fixed_a is None else fixed_a
        v_exact = mass**2 * kw / (1.0 + ratio)
        exact_point = (kw, ratio * v_exact, v_exact)
        exact = (velocity_lmi(*exact_point, mass), list(exact_point))
    matrix = velocity_lmi(kw, y, v, mass)
    cert, how = _check_point("(36)", matrix, [kw, y, v], strict, nonstrict, exact, margin, tol)
    if how == "exact":
        kw, y, v = exact_point
        matrix = exact[0]
    obstruction = _vanishing_residual(
        lambda a, b, c: velocity_lmi(float(a), float(b), float(c), mass),
        [np.array(kw), np.array(y), np.array(v)],
        velocity_vanishing_direction(mass),
    )
    times = [s.solve_time_s for s in (strict, nonstrict) if s is not None]
    chosen = nonstrict or strict
    return VelocityDesign(
        k_w=float(kw),
        k_A=float(y / v if fixed_a is None else fixed_a),
        y=float(y),
        v=float(v),
        mass_kg=mass,
        matrix=_frozen(matrix),
        eigenvalues=cert.eigenvalues,
        strict_feasible=how == "strict",
        nonstrict_feasible=True,
        certification=how,
        strict_obstruction=obstruction,
        margin=float(margin),
        tol=float(cert.tol),
        objective=goal,
        solver=chosen.solver,
        status=chosen.status,
        solve_time_s=float(np.nansum(times)),
        strict_solution=strict,
        nonstrict_solution=nonstrict,
    )


# --------------------------------------------------------------- well-posedness
@dataclass(frozen=True, eq=False)
class LoopWellPosedness:
    """Unique solvability of the AWC algebraic loop of Remark 4.1 with propeller saturation.

    In squared propeller speeds q the loop is q + G d(q) = q_nom, d the deadzone of the
    clip to [0, w_max^2], G = M^-1 diag(K_A, K_a) M (docs/design.md).

    Attributes
    ----------
    gain_matrix : ndarray, shape (4, 4)
        G.
    minors : ndarray, shape (16,)
        det(I + G Delta) for Delta = diag(bits of 0..15), bit i = propeller i+1 saturated;
        these are the principal minors of I + G.
    min_minor : float
        Smallest of them.
    p_matrix : bool
        All minors > 0 (I + G is a P-matrix): exactly one solution for every nominal
        command, and this is also necessary.
    symmetric_part_psd : bool
        G + G' >= 0: the simpler sufficient condition (monotonicity).
    well_posed : bool
        Equal to ``p_matrix``.
    """

    gain_matrix: np.ndarray
    minors: np.ndarray
    min_minor: float
    p_matrix: bool
    symmetric_part_psd: bool
    well_posed: bool


def loop_gain_matrix(vehicle: Vehicle, k_A: float, k_a: Any) -> np.ndarray:
    """G = M^-1 diag(K_A, K_a) M, the loop gain in squared-propeller-speed space.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies the mixer M, eq. (64).
    k_A : float
        Thrust AWC gain K_A.
    k_a : float or array_like
        Torque AWC gain K_a: scalar, 3 diagonal entries or a 3 x 3 matrix.

    Returns
    -------
    ndarray, shape (4, 4)
    """
    a = np.asarray(k_a, dtype=float)
    block = np.zeros((4, 4))
    block[0, 0] = _scalar(k_A, "k_A")
    if a.ndim == 0:
        block[1:, 1:] = float(a) * np.eye(3)
    elif a.shape == (3,):
        block[1:, 1:] = np.diag(a)
    elif a.shape == (3, 3):
        block[1:, 1:] = a
    else:
        raise DesignError(f"k_a: expected a scalar, 3 entries or a 3x3 matrix, got shape {a.shape}")
    _finite(block, "k_a")
    mixer = vehicle.mixer
    return np.linalg.solve(mixer, block @ mixer)


def loop_well_posed(
    vehicle: Vehicle, k_A: float, k_a: Any, *, tol: float = 1e-12
) -> tuple[bool, LoopWellPosedness]:
    """Whether (T_A, tau_A) = -diag(K_A, K_a) Dz(nominal + (T_A, tau_A)) has exactly one solution.

    The condition, necessary and sufficient for exactly one solution for every nominal
    command (and every w_max), is that all 16 principal minors det(I + G Delta) of I + G are
    positive; G + G' >= 0 is sufficient. Proofs in docs/design.md.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies the mixer M, eq. (64).
    k_A : float
        Thrust AWC gain K_A.
    k_a : float or array_like
        Torque AWC gain K_a: scalar, 3 diagonal entries or 3 x 3.
    tol : float
        A minor counts as positive when it exceeds ``tol``.

    Returns
    -------
    (bool, LoopWellPosedness)

    References
    ----------
    Remark 4.1 (algebraic loop), Remark 4.2 and eqs. (63)-(64) (propeller saturation).
    """
    g = loop_gain_matrix(vehicle, k_A, k_a)
    minors = np.empty(16)
    for mask in range(16):
        delta = np.diag([(mask >> i) & 1 for i in range(4)]).astype(float)
        minors[mask] = np.linalg.det(np.eye(4) + g @ delta)
    p_matrix = bool(np.all(minors > tol))
    sym_psd = bool(np.linalg.eigvalsh(g + g.T)[0] >= -tol * max(1.0, float(np.abs(g).max())))
    details = LoopWellPosedness(
        gain_matrix=_frozen(g),
        minors=_frozen(minors),
        min_minor=float(minors.min()),
        p_matrix=p_matrix,
        symmetric_part_psd=sym_psd,
        well_posed=p_matrix,
    )
    return p_matrix, details


# --------------------------------------------------------------------------- design
@dataclass(frozen=True, eq=False)
class Design:
    """Both designs and the well-posedness of the algebraic loop for their AWC gains.

    Attributes
    ----------
    attitude : AttitudeDesign
    velocity : VelocityDesign
    loop : LoopWellPosedness
        For (K_A, K_a) of the two designs.
    vehicle : Vehicle
    """

    attitude: AttitudeDesign
    velocity: VelocityDesign
    loop: LoopWellPosedness
    vehicle: Vehicle


def design(
    vehicle: Vehicle | None = None,
    *,
    solver: str = DEFAULT_SOLVER,
    objective: Objective | str = Objective.PAPER,
    margin: float = DEFAULT_MARGIN,
    tol: float = DEFAULT_TOL,
) -> Design:
    """Design and certify all gains: LMI (20), LMI (36) and the loop's well-posedness.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default ``Vehicle()``, the paper's quadrotor.
    solver, objective, margin, tol
        As in :func:`design_attitude`.

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        Any of its subclasses; also :class:`InfeasibleDesignError` if the designed AWC gains
        make the algebraic loop ill-posed.
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    common = dict(objective=objective, solver=solver, margin=margin, tol=tol)
    attitude = design_attitude(vehicle, **common)
    velocity = design_velocity(vehicle, **common)
    ok, loop = loop_well_posed(vehicle, velocity.k_A, attitude.k_a)
    if not ok:
        raise InfeasibleDesignError(
            "the designed AWC gains make the algebraic loop ill-posed "
            f"(min det(I + G Delta) = {loop.min_minor:.3g})"
        )
    return Design(attitude, velocity, loop, vehicle)


def design_to_json_dict(result: Design) -> dict[str, Any]:
    """The design as the JSON object printed by ``quadawc design --json``.

    Parameters
    ----------
    result : Design

    Returns
    -------
    dict
        ``{"attitude": {"k_omega", "k_a", "y", "v", "strict_feasible",
        "nonstrict_feasible", "max_eigenvalue", "solver", "status"}, "velocity": {"k_w",
        "k_A", "y", "v", ...same...}}``; ``k_a``, ``y``, ``v`` of the attitude are the
        diagonals; ``max_eigenvalue`` is that of the certified solution.
    """
    att, vel = result.attitude, result.velocity
    return {
        "attitude": {
            "k_omega": [[float(x) for x in row] for row in att.k_omega],
            "k_a": [float(x) for x in att.k_a],
            "y": [float(x) for x in att.y],
            "v": [float(x) for x in att.v],
            "strict_feasible": bool(att.strict_feasible),
            "nonstrict_feasible": bool(att.nonstrict_feasible),
            "max_eigenvalue": float(att.max_eigenvalue),
            "solver": str(att.solver),
            "status": str(att.status),
        },
        "velocity": {
            "k_w": float(vel.k_w),
            "k_A": float(vel.k_A),
            "y": float(vel.y),
            "v": float(vel.v),
            "strict_feasible": bool(vel.strict_feasible),
            "nonstrict_feasible": bool(vel.nonstrict_feasible),
            "max_eigenvalue": float(vel.max_eigenvalue),
            "solver": str(vel.solver),
            "status": str(vel.status),
        },
    }


def _vector(values: Sequence[float]) -> str:
    return "[" + ", ".join(f"{x:.7g}" for x in values) + "]"


def _times(solutions: Sequence[LmiSolution | None]) -> str:
    parts = []
    for s in solutions:
        if s is not None:
            kind = "strict" if s.strict else "non-strict"
            solver_ms, wall_ms = 1e3 * s.solve_time_s, 1e3 * s.wall_time_s
            parts.append(f"{kind} {solver_ms:.2f} ms solver / {wall_ms:.1f} ms wall")
    return "; ".join(parts)


def _feasibility_lines(
    lmi: str, d: AttitudeDesign | VelocityDesign, direction: str, face: str
) -> list[str]:
    lines = []
    t = d.strict_solution.achieved_margin
    t_text = "none" if t is None else f"{t:.3g}"
    if d.strict_feasible:
        lines.append(f"  strict {lmi} < 0:      FEASIBLE, certified with margin {d.margin:g}")
    else:
        lines.append(
            f"  strict {lmi} < 0:      NOT FEASIBLE: the form vanishes along {direction} "
            f"for every gain and multiplier (max |N' F_i N| = {d.strict_obstruction:.1e}); "
            f"solver's best normalised margin t* = {t_text} < {d.margin:g}"
        )
    how = {
        "strict": "implied by the strict certificate",
        "exact": (
            f"certified exactly: solver's point rounded onto {face}, "
            f"eigenvalues <= {d.tol:.1e} (rounding)"
        ),
        "tolerance": f"certified within tolerance: largest eigenvalue <= {d.tol:.1e}",
    }[d.certification]
    lines.append(f"  non-strict {lmi} <= 0: FEASIBLE, {how}")
    lines.append(f"    eigenvalues (NumPy): {_vector(d.eigenvalues)}, max {d.max_eigenvalue:.3e}")
    raw = d.nonstrict_solution
    if raw is not None and raw.certificate is not None and d.certification == "exact":
        lines.append(f"    the solver's own point: max eigenvalue {raw.certificate.max_eigenvalue:.3e}")
    timing = _times([d.strict_solution, d.nonstrict_solution])
    lines.append(f"  status {d.status}, solver {d.solver}; {timing}")
    return lines


def format_design(result: Design) -> str:
    """Human-readable report of a :class:`Design` (what ``quadawc design`` prints)."""
    att, vel, loop = result.attitude, result.velocity, result.loop
    k = att.k_omega
    diagonal = np.max(np.abs(k - np.diag(np.diag(k)))) == 0.0
    k_text = f"diag{_vector(np.diag(k))}" if diagonal else _vector(k.ravel())
    lines = [
        f"quadawc design: LMIs (20) and (36), solver {att.solver}, objective {att.objective.value}",
        "",
        "Attitude, Theorem 3.1, LMI (20)",
        f"  K_omega = {k_text} N m s/rad",
        f"  K_a     = diag{_vector(att.k_a)}",
        f"  Y       = diag{_vector(att.y)},  V = diag{_vector(att.v)}",
        *_feasibility_lines("(20)", att, "xi = (x, -x)", "Y + V = K_omega"),
    ]
    if not att.strict_feasible:
        lines.append(
            "  => Theorem 3.1 holds only non-strictly: V' <= -sat' K_omega^-1 sat <= 0 "
            "(stability, bounded e_omega); e_omega -> 0 needs Assumption 2.2 with a margin "
            "(docs/design.md)."
        )
    lines += [
        "",
        f"Velocity, Theorem 3.2, LMI (36), m = {vel.mass_kg:g} kg",
        f"  K_W = {vel.k_w:.6g} 1/s,  K_A = {vel.k_A:.6g},  Y = {vel.y:.6g},  V = {vel.v:.6g}",
        *_feasibility_lines("(36)", vel, "xi = (m, 1)", "Y + V = m^2 K_W"),
    ]
    if not vel.strict_feasible:
        lines.append(
            "  => Theorem 3.2 holds only non-strictly: V' <= 0 (stability, bounded e_W); e_W -> 0 needs "
            "Assumption 2.3 with a margin (docs/design.md)."
        )
    lines += [
        "",
        "Algebraic loop of Remark 4.1 with propeller saturation, G = M^-1 diag(K_A, K_a) M",
        f"  {'well-posed' if loop.well_posed else 'NOT well-posed'}: "
        f"min det(I + G Delta) over 16 Delta = {loop.min_minor:.4g}; "
        f"G + G' {'>= 0' if loop.symmetric_part_psd else 'indefinite'}",
    ]
    return "\n".join(lines)


def main_design(vehicle: Vehicle | None, solver: str | None, as_json: bool) -> int:
    """Run ``quadawc design``: design, then print the report or the JSON object to stdout.

    Parameters
    ----------
    vehicle : Vehicle or None
        None for the paper's quadrotor.
    solver : str or None
        None for Clarabel.
    as_json : bool
        Print :func:`design_to_json_dict` as JSON instead of the text report.

    Returns
    -------
    int
        0. The typed :class:`DesignError` subclasses propagate to the caller.
    """
    result = design(vehicle, solver=DEFAULT_SOLVER if solver is None else solver)
    if as_json:
        print(json.dumps(design_to_json_dict(result)))
    else:
        print(format_design(result))
    return 0


def designed_gains(
    vehicle: Vehicle | None = None,
    *,
    objective: Objective | str = Objective.PAPER,
    solver: str = DEFAULT_SOLVER,
    base: "Gains | None" = None,
) -> tuple["Gains", str]:
    """Scenario gains whose K_omega, K_a, K_W and K_A come from the LMIs, and a one-line description.

    The gains the LMIs do not involve (K_Gamma, K_U, K_V, the differentiator) are taken
    from ``base`` (default :class:`quadawc.Gains`). Raises :class:`DesignError` as :func:`design`.
    """
    import dataclasses

    from quadawc.scenario.scenario import Gains

    result = design(vehicle, solver=solver, objective=objective)
    a, v = result.attitude, result.velocity
    base = Gains() if base is None else base
    gains = dataclasses.replace(
        base,
        k_omega=tuple(tuple(float(x) for x in row) for row in a.k_omega),
        k_a=tuple(float(x) for x in a.k_a),
        k_w=float(v.k_w),
        k_A=float(v.k_A),
    )
    kind = "strict" if a.strict_feasible and v.strict_feasible else "non-strict"
    description = (
        f"objective {Objective(objective).value}, solver {a.solver}: K_omega = diag{np.diag(a.k_omega).round(4).tolist()}, "
        f"K_a = {a.k_a.round(4).tolist()}, K_W = {v.k_w:.4g}, K_A = {v.k_A:.4g} ({kind} certificates)"
    )
    return gains, description


def saturation_designed_gains(
    vehicle: Vehicle | None = None,
    deadzone: str = "box",
    *,
    solver: str = DEFAULT_SOLVER,
    base: "Gains | None" = None,
) -> tuple["Gains", str, Any]:
    """Gains with K_A, K_a chosen from the coupled saturation (:mod:`quadawc.design.awc_gains`), certified.

    K_omega and K_W keep ``base``'s values (default the paper's); LMIs (20) and (36) are
    solved at the chosen K_a, K_A for their multipliers and certified by NumPy eigenvalues
    (:func:`design_attitude`, :func:`design_velocity`), and the loop's well-posedness is
    checked (:func:`loop_well_posed`).

    Returns
    -------
    gains : Gains
    description : str
        One line: the gains, their torque survival and the certificates.
    result : (AwcGainDesign, AttitudeDesign, VelocityDesign, LoopWellPosedness)
    """
    import dataclasses

    from quadawc.design.awc_gains import design_awc_gains
    from quadawc.scenario.scenario import Gains

    vehicle = Vehicle() if vehicle is None else vehicle
    base = Gains() if base is None else base
    chosen = design_awc_gains(vehicle, deadzone)
    attitude = design_attitude(vehicle, k_omega=np.array(base.k_omega), k_a=chosen.k_a, solver=solver)
    velocity = design_velocity(vehicle, k_w=base.k_w, k_A=chosen.k_A, solver=solver)
    ok, loop = loop_well_posed(vehicle, chosen.k_A, chosen.k_a)
    if not (attitude.nonstrict_feasible and velocity.nonstrict_feasible and ok):
        raise InfeasibleDesignError(f"the saturation-designed gains K_A = {chosen.k_A:g}, K_a = {chosen.k_a:g} are "
                                    "not certified by LMIs (20), (36) and the loop's well-posedness")
    gains = dataclasses.replace(base, k_A=chosen.k_A, k_a=(chosen.k_a,) * 3)
    description = (
        f"saturation design, {deadzone} deadzone: K_A = {chosen.k_A:.4g}, K_a = {chosen.k_a:.4g} I "
        f"(torque survival {chosen.torque_survival:.3f} against {chosen.paper_torque_survival:.3f} for the paper's "
        f"gains); LMI (20) max eigenvalue {attitude.max_eigenvalue:.2e}, (36) {velocity.max_eigenvalue:.2e} "
        f"(non-strict), loop min det(I + G Delta) = {loop.min_minor:.3g}"
    )
    return gains, description, (chosen, attitude, velocity, loop)


# ----------------------------------------------------------------------- dynamic AWC
@dataclass(frozen=True, eq=False)
class DynamicDesign:
    """The MRAW compensator's gain K = -B^-1 Lambda and its sector LMI (quadawc.strategies.dynamic).

    Attributes
    ----------
    rates : ndarray, shape (4,)
        Lambda (1/s) for (W, omega1, omega2, omega3).
    k : ndarray, shape (4,)
        Diagonal of K (N s/m for thrust; N m s/rad for torques).
    q, u : ndarray, shape (4,)
        Diagonals of the certificate Q = P^-1 and U = W^-1 of the LMI below.
    matrix : ndarray, shape (8, 8)
        F = [[A Q + Q A' + B X + X' B', -B U + X'], [*, -2 U]] with A = 0, X = K Q.
    eigenvalues : ndarray
        Its eigenvalues (NumPy).
    nonstrict_feasible : bool
        F <= 0 certified by the eigenvalues.
    strict_margin : float
        The solver's best t with F <= -t I over normalised Q, U (diag, in (0, 1]) and X;
        <= 0 means F < 0 is infeasible.
    solver, status : str
    """

    rates: np.ndarray
    k: np.ndarray
    q: np.ndarray
    u: np.ndarray
    matrix: np.ndarray
    eigenvalues: np.ndarray
    nonstrict_feasible: bool
    strict_margin: float
    solver: str
    status: str


def _mraw_lmi(b: np.ndarray, q, u, x):
    """F of the MRAW sector LMI for A = 0 and diagonal B, Q, U, X (NumPy or CVXPY diagonals)."""
    import cvxpy as cp

    top_left = cp.diag(2 * cp.multiply(b, x)) if isinstance(x, cp.Expression) else np.diag(2 * b * x)
    off = (cp.diag(x - cp.multiply(b, u)) if isinstance(x, cp.Expression) else np.diag(x - b * u))
    bottom = cp.diag(-2 * u) if isinstance(u, cp.Expression) else np.diag(-2 * u)
    return cp.bmat([[top_left, off], [off, bottom]]) if isinstance(x, cp.Expression) else np.block(
        [[top_left, off], [off, bottom]])


def design_dynamic_awc(vehicle: Vehicle | None = None, rates=(5.0, 25.0, 25.0, 25.0), *,
                       solver: str = DEFAULT_SOLVER) -> DynamicDesign:
    """Gain and sector-LMI certificate of the dynamic (MRAW) AWC of :mod:`quadawc.strategies.dynamic`.

    With x_aw' = (A + B K) x_aw - B Dz and the sector condition Dz'W(K x_aw - Dz) >= 0, the
    Lyapunov function x_aw' P x_aw decreases if F(Q, U, X) <= 0 (Q = P^-1, U = W^-1, X = K Q),
    the standard MRAW LMI. For this plant A = 0 (the AW model integrates), and each channel's
    2x2 block [[2 b x, x - b u], [*, -2 u]] has determinant -(lambda q / b - b u)^2 <= 0 for
    x = -lambda q / b: F < 0 is infeasible, as for the paper's (20) and (36), and F <= 0 holds
    on the face u = lambda q / b^2, for every Lambda > 0. Stability of the AW state is then
    only non-strict (bounded x_aw for bounded Dz), not the global exponential stability MRAW
    gives for exponentially stable plants.
    """
    import cvxpy as cp

    vehicle = Vehicle() if vehicle is None else vehicle
    lam = np.asarray(rates, dtype=float)
    if lam.shape != (4,) or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise DesignError(f"rates: expected 4 positive numbers, got {rates!r}")
    solver = check_solver(solver)
    jx, jy, jz = vehicle.inertia_kg_m2
    b = np.array([-1.0 / vehicle.mass_kg, 1.0 / jx, 1.0 / jy, 1.0 / jz])  # level hover, c_phi c_theta = 1
    k = -lam / b
    q = np.ones(4)
    u = lam / b**2
    matrix = _mraw_lmi(b, q, u, k * q)
    scale = float(np.max(np.abs(matrix)))
    eigenvalues = np.linalg.eigvalsh(matrix)
    nonstrict = bool(eigenvalues[-1] <= 100 * 8 * np.finfo(float).eps * scale)
    # Strict margin: maximise t with F <= -t I over normalised diagonal variables.
    qv, uv, xv, t = cp.Variable(4), cp.Variable(4), cp.Variable(4), cp.Variable()
    f = _mraw_lmi(b / np.abs(b), qv, uv, xv)  # b normalised: the sign pattern decides feasibility
    problem = cp.Problem(cp.Maximize(t), [0.5 * (f + f.T) << -t * np.eye(8), qv >= 1e-6, qv <= 1, uv >= 1e-6,
                                           uv <= 1, cp.abs(xv) <= 1])
    try:
        problem.solve(solver=solver)
    except cp.error.SolverError as error:
        raise SolverFailedError(f"dynamic AWC LMI, solver {solver}: {error}") from None
    margin = float(t.value) if t.value is not None else float("nan")
    return DynamicDesign(lam, k, q, u, matrix, eigenvalues, nonstrict, margin, solver, str(problem.status))
