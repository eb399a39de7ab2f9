"""Semidefinite programs with independent certificates: the layer every LMI of quadawc is solved by.

An LMI F(x) < 0 or F(x) <= 0 is posed in CVXPY and solved with an open-source conic solver
(Clarabel by default, SCS or any other installed solver that takes semidefinite cones). A
solver's status is never taken as proof: every answer is re-checked with NumPy.

* Feasible: the LMI matrix at the solution is checked by its eigenvalues, computed with
  :func:`numpy.linalg.eigvalsh` (:func:`certify`).
* Infeasible: the solver's dual values, a Farkas certificate, are projected onto the
  dual cones and checked against the LMI's coefficient matrices (:class:`FarkasCertificate`).
* Strict against non-strict: CVXPY has no strict inequalities. The strict LMI F < 0 is
  decided with a margin on normalised variables (maximise t with F <= -t I), and the
  non-strict F <= 0 separately (:func:`solve_lmi`).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

__all__ = [
    "DEFAULT_SOLVER",
    "DEFAULT_MARGIN",
    "DEFAULT_TOL",
    "DesignError",
    "InfeasibleDesignError",
    "SolverUnavailableError",
    "SolverFailedError",
    "Certificate",
    "FarkasCertificate",
    "LmiSolution",
    "read_only",
    "rounding_tol",
    "certify",
    "sdp_solvers",
    "check_solver",
    "solve_lmi",
]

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


# ---------------------------------------------------------------------- certificates
def read_only(array: Any) -> np.ndarray:
    """A read-only float copy of ``array``, for the fields of frozen results."""
    out = np.array(array, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def rounding_tol(matrix: np.ndarray) -> float:
    """Eigenvalue tolerance at floating-point rounding level for ``matrix``: 100 n eps max(1, ||F||_2)."""
    return 100.0 * matrix.shape[0] * np.finfo(float).eps * max(1.0, float(np.linalg.norm(matrix, 2)))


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
    return Certificate(read_only(eigenvalues), largest, bool(strict), float(tol), bool(holds))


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


# ------------------------------------------------------------------------- solvers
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


def _solve(problem: cp.Problem, name: str, options: Mapping[str, Any]) -> None:
    try:
        with warnings.catch_warnings():
            # CVXPY warns on inaccurate solutions; the status is reported and never certified
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=name, **options)
    except cp.error.SolverError as exc:
        raise SolverFailedError(f"solver {name} failed: {exc}".splitlines()[0]) from exc


def _solve_with_retry(problem: cp.Problem, name: str, solver_options: Mapping[str, Any] | None) -> float:
    """Solve with the solver's defaults updated by ``solver_options``, once more with the retry options
    when that ends "optimal_inaccurate" and no options were given; returns the wall time (s)."""
    options = dict(_SOLVER_DEFAULT_OPTIONS.get(name, {}))
    options.update(solver_options or {})
    start = time.perf_counter()
    _solve(problem, name, options)
    if problem.status == cp.OPTIMAL_INACCURATE and not solver_options and name in _SOLVER_RETRY_OPTIONS:
        _solve(problem, name, {**options, **_SOLVER_RETRY_OPTIONS[name]})
    return time.perf_counter() - start


# --------------------------------------------------------------- Farkas certificates
def _cone_constraint(expr: cp.Expression, kind: str) -> cp.Constraint:
    if kind == "psd":
        return expr >> 0
    return expr >= 0


def _unit_directions(var: cp.Variable) -> list[np.ndarray]:
    """A basis of the values of ``var``: symmetric unit pairs for a symmetric matrix, unit entries otherwise."""
    units = []
    if var.is_symmetric() and len(var.shape) == 2:
        n = var.shape[0]
        for i in range(n):
            for j in range(i, n):
                unit = np.zeros(var.shape)
                unit[i, j] = unit[j, i] = 1.0
                units.append(unit)
        return units
    for index in np.ndindex(*var.shape):
        unit = np.zeros(var.shape)
        unit[index] = 1.0
        units.append(unit)
    return units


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
            for unit in _unit_directions(var):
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


# ----------------------------------------------------------------------- solve_lmi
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


def _cones(
    f: cp.Expression,
    positive: Sequence[cp.Expression],
    bounded: Sequence[cp.Expression],
    t: cp.Variable | None,
    strict: bool,
    margin: float,
) -> list[tuple[cp.Expression, str]]:
    """The cone constraints of :func:`solve_lmi`, each as (expression, "psd" or "nonneg")."""
    n = f.shape[0]
    floor = t if t is not None else margin
    cones: list[tuple[cp.Expression, str]] = [((-f - t * np.eye(n)) if strict else -f, "psd")]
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
    return cones


def _check_solution(
    f: cp.Expression,
    problem: cp.Problem,
    t: cp.Variable | None,
    positive: Sequence[cp.Expression],
    strict: bool,
    margin: float,
    tol: float,
) -> dict[str, Any]:
    """The NumPy check of a solved problem: the :class:`LmiSolution` fields from ``values`` to ``certified``."""
    own = [var for var in problem.variables() if t is None or var.id != t.id]
    matrix = read_only(f.value)
    positivity = _min_positive([expr.value for expr in positive]) if positive else None
    if strict:
        certificate = certify(matrix, strict=True, tol=margin)
        positive_ok = positivity is None or positivity >= margin
    else:
        scale = max(1.0, float(np.linalg.norm(matrix, 2)))
        certificate = certify(matrix, strict=False, tol=tol * scale)
        positive_ok = positivity is None or positivity > 0.0
    return dict(
        values={var.name(): read_only(var.value) for var in own},
        matrix=matrix,
        certificate=certificate,
        positivity_min=positivity,
        achieved_margin=float(t.value) if t is not None else None,
        certified=problem.status == cp.OPTIMAL and certificate.holds and positive_ok,
    )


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
    f = 0.5 * (lmi + lmi.T)
    t = cp.Variable(name="_margin") if (strict or maximise_floor) else None
    cones = _cones(f, positive, bounded, t, strict, margin)
    constraints = [_cone_constraint(expr, kind) for expr, kind in cones]
    if t is not None:
        problem = cp.Problem(cp.Maximize(t), constraints)
    else:
        problem = cp.Problem(objective if objective is not None else cp.Minimize(0), constraints)
    wall = _solve_with_retry(problem, name, solver_options)
    status = str(problem.status)
    solve_time = problem.solver_stats.solve_time if problem.solver_stats else None
    fields: dict[str, Any] = dict(values=None, matrix=None, certificate=None, positivity_min=None,
                                  achieved_margin=None, certified=False, infeasibility=None)
    if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and f.value is not None:
        fields.update(_check_solution(f, problem, t, positive, strict, margin, tol))
    elif status == cp.INFEASIBLE and not strict:
        fields["infeasibility"] = _farkas(cones, constraints)
    return LmiSolution(
        strict=bool(strict),
        status=status,
        solver=name,
        solve_time_s=float(solve_time) if solve_time is not None else math.nan,
        wall_time_s=wall,
        **fields,
    )
