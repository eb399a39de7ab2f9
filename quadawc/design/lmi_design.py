"""A design by an LMI in (gain, Y, V) that the paper's (20) and (36) share: solve, then certify the point.

Neither LMI (20) nor (36) is strictly feasible, and both hold non-strictly exactly on a
face Y + V = (a function of the controller gain) (docs/design.md). A design by either
therefore runs the same steps (:func:`certified_point`): the strict test, then, as it
fails, the non-strict solve (:func:`quadawc.design.sdp.solve_lmi`), then a NumPy
certificate of the solver's point, preferably rounded onto that face. What differs between
the two LMIs is described by an :class:`LmiFamily`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import cvxpy as cp
import numpy as np

from quadawc.design.sdp import (
    Certificate,
    DesignError,
    InfeasibleDesignError,
    LmiSolution,
    SolverFailedError,
    certify,
    read_only,
    rounding_tol,
    solve_lmi,
)

__all__ = ["Objective", "objective_of", "LmiDesign", "LmiFamily", "vanishing_residual", "certified_point"]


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


def objective_of(objective: Objective | str) -> Objective:
    """``objective`` as an :class:`Objective`; :class:`DesignError` naming the choices otherwise."""
    try:
        return Objective(objective)
    except ValueError:
        choices = ", ".join(o.value for o in Objective)
        raise DesignError(f"unknown objective {objective!r}; choose one of {choices}") from None


def vanishing_residual(build: Any, point: Sequence[np.ndarray], basis: np.ndarray) -> float:
    """max over the affine basis of ||N' F_i N||: zero proves N' F(x) N = 0 for all x.

    Parameters
    ----------
    build : callable
        F(*point) with NumPy arguments, affine in each.
    point : sequence of ndarray
        The design point; F is evaluated at zero, at each unit entry and at the point.
    basis : ndarray, shape (n, r)
        N, the directions on which the form is claimed to vanish.

    Returns
    -------
    float
    """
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


@dataclass(frozen=True, eq=False)
class LmiDesign:
    """The certificate of a design by LMI (20) or (36), common to :class:`quadawc.design.lmis.AttitudeDesign`
    and :class:`quadawc.design.lmis.VelocityDesign`.

    Attributes
    ----------
    matrix : ndarray, shape (n, n)
        The LMI rebuilt with NumPy at the certified solution.
    eigenvalues : ndarray, shape (n,)
        Its eigenvalues (NumPy, ascending).
    strict_feasible, nonstrict_feasible : bool
        Whether F < 0 (with ``margin``, normalised) and F <= 0 are certified.
    certification : str
        How: "strict" (F <= -margin I), "exact" (the solver's point rounded onto the face
        where the LMI is tight, Y + V = K_omega or Y + V = m^2 K_W, F <= 0 up to rounding,
        100 n eps ||F||), or "tolerance" (the solver's point, largest eigenvalue <= tol ||F||).
    strict_obstruction : float
        max ||N' F_i N|| over F's affine basis, N the directions on which the form
        vanishes (:func:`quadawc.design.lmis.attitude_vanishing_directions`,
        :func:`quadawc.design.lmis.velocity_vanishing_direction`):
        0 proves F < 0 infeasible for all variables.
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
        """Largest eigenvalue of the LMI at the certified solution."""
        return float(self.eigenvalues[-1])


@dataclass(frozen=True)
class LmiFamily:
    """One LMI F(gain, Y, V) as :func:`certified_point` solves it, with Y = K V for the AWC gain K.

    Attributes
    ----------
    name : str
        The paper's label, "(20)" or "(36)", for messages.
    gain_name, awc_name : str
        Names of the controller gain and of the AWC gain (arguments, messages; the
        controller gain's CVXPY variable).
    paper_gain, paper_awc_gain : float
        The paper's gains, taken under ``Objective.PAPER`` where none is given.
    parse_gain, parse_awc_gain : callable
        (value, name) -> the given gain in canonical form (:mod:`quadawc.design.inputs`).
    gain_shape, multiplier_shape : tuple of int
        Shapes of the controller gain and of the diagonals of Y, V.
    lmi : callable
        F(gain, y, v), NumPy for NumPy arguments, CVXPY otherwise.
    value : callable
        A solver value as an entry of the point (``numpy.array`` or ``float``).
    positives : callable
        (gain, y, v) -> the smallest entry or eigenvalue of each quantity that must be positive.
    face : callable
        gain -> (the gain on the face where F <= 0 is tight, Y + V there).
    vanishing : callable
        (gain, y, v) -> the strict obstruction, :func:`vanishing_residual` on F's null directions.
    """

    name: str
    gain_name: str
    awc_name: str
    paper_gain: float
    paper_awc_gain: float
    parse_gain: Callable[[Any, str], Any]
    parse_awc_gain: Callable[[Any, str], Any]
    gain_shape: tuple[int, ...]
    multiplier_shape: tuple[int, ...]
    lmi: Callable[..., Any]
    value: Callable[[Any], Any]
    positives: Callable[[Any, Any, Any], list[float]]
    face: Callable[[Any], tuple[Any, Any]]
    vanishing: Callable[[Any, Any, Any], float]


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


def _pose(family: LmiFamily, fixed_gain: Any, fixed_ratio: Any) -> tuple[cp.Expression, list, list]:
    """F over the free ones of (gain, Y, V), Y = K_a V for a fixed AWC gain; and the positive and normalised expressions."""
    gain_var = cp.Variable(family.gain_shape, name=family.gain_name) if fixed_gain is None else None
    v_var = cp.Variable(family.multiplier_shape, name="v")
    y_var = cp.Variable(family.multiplier_shape, name="y") if fixed_ratio is None else None
    gain_expr = gain_var if gain_var is not None else cp.Constant(fixed_gain)
    y_expr = y_var if y_var is not None else cp.multiply(fixed_ratio, v_var)
    positive = [y_expr, v_var]
    bounded: list[cp.Expression] = []
    if gain_var is not None:  # homogeneous in (gain, Y, V): normalise
        positive.insert(0, gain_var)
        bounded = [gain_var, y_expr, v_var]
    return family.lmi(gain_expr, y_expr, v_var), positive, bounded


def _solve_both(
    family: LmiFamily, fixed_gain: Any, fixed_ratio: Any, goal: Objective, common: Mapping[str, Any]
) -> tuple[LmiSolution, LmiSolution | None]:
    """The strict test, then (if it is not certified) the non-strict solve, status 'optimal'."""
    lmi, positive, bounded = _pose(family, fixed_gain, fixed_ratio)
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
        _raise_uncertified(family.name, nonstrict)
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
            cert = certify(exact_matrix, strict=False, tol=rounding_tol(exact_matrix))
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


def _fixed_gains(family: LmiFamily, gain: Any, awc_gain: Any, goal: Objective) -> tuple[Any, Any]:
    """The given gains in canonical form, the paper's where not given under ``Objective.PAPER``; None: free."""
    if goal is Objective.PAPER:
        gain = family.paper_gain if gain is None else gain
        awc_gain = family.paper_awc_gain if awc_gain is None else awc_gain
    fixed_gain = None if gain is None else family.parse_gain(gain, family.gain_name)
    fixed_ratio = None if awc_gain is None else family.parse_awc_gain(awc_gain, family.awc_name)
    return fixed_gain, fixed_ratio


def _checked_point(
    family: LmiFamily,
    strict: LmiSolution,
    nonstrict: LmiSolution | None,
    fixed_gain: Any,
    fixed_ratio: Any,
    margin: float,
    tol: float,
) -> tuple[tuple[Any, Any, Any], np.ndarray, Certificate, str]:
    """The solver's point (gain, Y, V), or its rounding onto ``family.face``, with F there, its certificate and how."""
    values = (nonstrict or strict).values
    v = family.value(values["v"])
    point = (family.value(values[family.gain_name]) if fixed_gain is None else fixed_gain,
             family.value(values["y"]) if fixed_ratio is None else fixed_ratio * v, v)
    matrix = family.lmi(*point)
    exact = None
    if nonstrict is not None:  # round onto the face where the LMI is tight
        ratio = point[1] / point[2] if fixed_ratio is None else fixed_ratio
        gain_exact, total = family.face(point[0])
        v_exact = total / (1.0 + ratio)
        exact_point = (gain_exact, ratio * v_exact, v_exact)
        exact = (family.lmi(*exact_point), family.positives(*exact_point))
    cert, how = _check_point(family.name, matrix, family.positives(*point), strict, nonstrict, exact, margin, tol)
    if how == "exact":
        point, matrix = exact_point, exact[0]
    return point, matrix, cert, how


def certified_point(
    family: LmiFamily,
    gain: Any,
    awc_gain: Any,
    objective: Objective | str,
    margin: float,
    tol: float,
    solver: str,
    solver_options: Mapping[str, Any] | None,
) -> tuple[tuple[Any, Any, Any, Any], dict[str, Any]]:
    """Solve ``family``'s LMI for the free ones of (gain, Y, V) and certify the point with NumPy.

    First the strict test (:func:`quadawc.design.sdp.solve_lmi`, maximise t); if it is not
    certified with ``margin``, the non-strict LMI, whose point is certified preferably after
    rounding it onto ``family.face`` ("exact", eigenvalues at rounding level), else as the
    solver gave it ("tolerance").

    Parameters
    ----------
    family : LmiFamily
    gain, awc_gain : optional
        The controller gain and the AWC gain K (Y = K V) when given; None: the paper's
        under ``Objective.PAPER``, free under ``Objective.MAX_MARGIN``.
    objective : Objective or str
        ``MAX_MARGIN`` also maximises the floor of the positive variables in the non-strict solve.
    margin, tol, solver, solver_options
        As in :func:`quadawc.design.sdp.solve_lmi`.

    Returns
    -------
    point : tuple
        The certified (gain, AWC gain Y / V, Y, V).
    fields : dict
        The :class:`LmiDesign` fields of its certificate.

    Raises
    ------
    DesignError
        For an unknown objective or a gain of the wrong shape.
    InfeasibleDesignError, SolverFailedError
        When the LMI has no solution, or the solver's answer is not certified.
    """
    goal = objective_of(objective)
    fixed_gain, fixed_ratio = _fixed_gains(family, gain, awc_gain, goal)
    common = dict(margin=margin, tol=tol, solver=solver, solver_options=solver_options)
    strict, nonstrict = _solve_both(family, fixed_gain, fixed_ratio, goal, common)
    (gain, y, v), matrix, cert, how = _checked_point(family, strict, nonstrict, fixed_gain, fixed_ratio, margin, tol)
    chosen = nonstrict or strict
    fields = dict(
        matrix=read_only(matrix),
        eigenvalues=cert.eigenvalues,
        strict_feasible=how == "strict",
        nonstrict_feasible=True,
        certification=how,
        strict_obstruction=family.vanishing(gain, y, v),
        margin=float(margin),
        tol=float(cert.tol),
        objective=goal,
        solver=chosen.solver,
        status=chosen.status,
        solve_time_s=float(np.nansum([s.solve_time_s for s in (strict, nonstrict) if s is not None])),
        strict_solution=strict,
        nonstrict_solution=nonstrict,
    )
    return (gain, y / v if fixed_ratio is None else fixed_ratio, y, v), fields
