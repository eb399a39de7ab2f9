"""The LMIs (20) and (36) of Theorems 3.1 and 3.2, and the gains designed and certified by them.

The controller and anti-windup (AWC) gains of eqs. (11)-(12) come from the LMIs (20)
(attitude: K_omega, K_a) and (36) (vertical velocity: K_W, K_A), solved and checked with
NumPy by :mod:`quadawc.design.sdp`.

Neither (20) nor (36) is strictly feasible, for any gains and any vehicle: the quadratic
form vanishes along xi = (x, -x) for (20) and xi = (m, 1) for (36). Their non-strict forms
hold exactly when K_omega = Y + V (positive diagonal) and Y + V = m^2 K_W; every positive
AWC gain is admitted. The proofs, and what Theorems 3.1 and 3.2 still give, are in
``docs/design.md``. Both designs therefore run the steps of
:func:`quadawc.design.lmi_design.certified_point`, each LMI described by an
:class:`~quadawc.design.lmi_design.LmiFamily`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from quadawc.design.inputs import awc_diagonal, gain_matrix, scalar
from quadawc.design.lmi_design import LmiDesign, LmiFamily, Objective, certified_point, vanishing_residual
from quadawc.design.sdp import DEFAULT_MARGIN, DEFAULT_SOLVER, DEFAULT_TOL, InfeasibleDesignError, read_only
from quadawc.model.vehicle import Vehicle

__all__ = [
    "PAPER_K_OMEGA",
    "PAPER_K_A_ATTITUDE",
    "PAPER_K_W",
    "PAPER_K_A_VELOCITY",
    "AttitudeDesign",
    "VelocityDesign",
    "attitude_lmi",
    "velocity_lmi",
    "attitude_vanishing_directions",
    "velocity_vanishing_direction",
    "attitude_multipliers",
    "velocity_multipliers",
    "design_attitude",
    "design_velocity",
]

# Gains reported in Section 4 of the paper (solved there with YALMIP and MOSEK).
PAPER_K_OMEGA = 0.8915  # N m s / rad, K_omega = 0.8915 I
PAPER_K_A_ATTITUDE = 7.0  # dimensionless, K_a = 7 I
PAPER_K_W = 0.9019  # 1/s
PAPER_K_A_VELOCITY = 1.0  # dimensionless, K_A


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
    k = gain_matrix(k_omega, "k_omega")
    if np.max(np.abs(k - np.diag(np.diag(k)))) > 0.0 or np.min(np.diag(k)) <= 0.0:
        raise InfeasibleDesignError(
            "LMI (20) admits only a positive diagonal K_omega (it forces K_omega = Y + V)"
        )
    a = awc_diagonal(k_a, "k_a")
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


# ------------------------------------------------------------------ design results
@dataclass(frozen=True, eq=False)
class AttitudeDesign(LmiDesign):
    """Gains of the attitude controller (11) from LMI (20), Theorem 3.1, and their certificate.

    Attributes
    ----------
    k_omega : ndarray, shape (3, 3)
        Controller gain K_omega (N m s / rad).
    k_a : ndarray, shape (3,)
        Diagonal of the AWC gain K_a = Y V^-1.
    y, v : ndarray, shape (3,)
        Diagonals of the multipliers Y, V (N m s / rad).
    matrix, eigenvalues, ..., nonstrict_solution
        The certificate, as in :class:`LmiDesign` (matrix 6 x 6).
    """

    k_omega: np.ndarray
    k_a: np.ndarray
    y: np.ndarray
    v: np.ndarray


@dataclass(frozen=True, eq=False)
class VelocityDesign(LmiDesign):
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
    matrix, eigenvalues, ..., nonstrict_solution
        The certificate, as in :class:`LmiDesign` (matrix 2 x 2).
    """

    k_w: float
    k_A: float
    y: float
    v: float
    mass_kg: float


# ---------------------------------------------------------------- the two families
def _attitude_positives(k: np.ndarray, y: np.ndarray, v: np.ndarray) -> list[float]:
    return [float(np.min(y)), float(np.min(v)), float(np.linalg.eigvalsh((k + k.T) / 2)[0])]


def _attitude_face(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(20) is tight for K_omega diagonal, Y + V = K_omega: drop off-diagonal rounding."""
    off = np.max(np.abs(k - np.diag(np.diag(k))))
    k_exact = np.diag(np.diag(k)) if off <= 1e-9 * max(1.0, float(np.abs(k).max())) else k
    return k_exact, np.diag(k_exact)


_ATTITUDE = LmiFamily(
    name="(20)",
    gain_name="k_omega",
    awc_name="k_a",
    paper_gain=PAPER_K_OMEGA,
    paper_awc_gain=PAPER_K_A_ATTITUDE,
    parse_gain=gain_matrix,
    parse_awc_gain=awc_diagonal,
    gain_shape=(3, 3),
    multiplier_shape=(3,),
    lmi=attitude_lmi,
    value=np.array,
    positives=_attitude_positives,
    face=_attitude_face,
    vanishing=lambda k, y, v: vanishing_residual(attitude_lmi, [k, y, v], attitude_vanishing_directions()),
)


def _velocity_family(mass: float) -> LmiFamily:
    """(36) for the mass ``mass`` (kg); tight for Y + V = m^2 K_W."""

    def lmi(k_w: Any, y: Any, v: Any) -> Any:
        return velocity_lmi(k_w, y, v, mass)

    return LmiFamily(
        name="(36)",
        gain_name="k_w",
        awc_name="k_A",
        paper_gain=PAPER_K_W,
        paper_awc_gain=PAPER_K_A_VELOCITY,
        parse_gain=scalar,
        parse_awc_gain=scalar,
        gain_shape=(),
        multiplier_shape=(),
        lmi=lmi,
        value=float,
        positives=lambda k_w, y, v: [k_w, y, v],
        face=lambda k_w: (k_w, mass**2 * k_w),
        vanishing=lambda k_w, y, v: vanishing_residual(
            lambda a, b, c: velocity_lmi(float(a), float(b), float(c), mass),
            [np.array(k_w), np.array(y), np.array(v)],
            velocity_vanishing_direction(mass),
        ),
    )


# -------------------------------------------------------------------------- designs
def design_attitude(vehicle: Vehicle | None = None, *, k_omega: Any = None, k_a: Any = None,
                    objective: Objective | str = Objective.PAPER, solver: str = DEFAULT_SOLVER,
                    margin: float = DEFAULT_MARGIN, tol: float = DEFAULT_TOL,
                    solver_options: Mapping[str, Any] | None = None) -> AttitudeDesign:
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
        See :func:`quadawc.design.sdp.solve_lmi`; also when the solver's answer fails the NumPy check.

    References
    ----------
    Theorem 3.1, eqs. (20) and (23)-(32).
    """
    del vehicle
    (k, a, y, v), fields = certified_point(_ATTITUDE, k_omega, k_a, objective, margin, tol, solver, solver_options)
    return AttitudeDesign(k_omega=read_only(k), k_a=read_only(a), y=read_only(y), v=read_only(v), **fields)


def design_velocity(vehicle: Vehicle | None = None, *, k_w: float | None = None, k_A: float | None = None,
                    objective: Objective | str = Objective.PAPER, solver: str = DEFAULT_SOLVER,
                    margin: float = DEFAULT_MARGIN, tol: float = DEFAULT_TOL,
                    solver_options: Mapping[str, Any] | None = None) -> VelocityDesign:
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
        See :func:`quadawc.design.sdp.solve_lmi`.

    References
    ----------
    Theorem 3.2, eqs. (36) and (37)-(47).
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    mass = float(vehicle.mass_kg)
    family = _velocity_family(mass)
    (kw, a, y, v), fields = certified_point(family, k_w, k_A, objective, margin, tol, solver, solver_options)
    return VelocityDesign(k_w=float(kw), k_A=float(a), y=float(y), v=float(v), mass_kg=mass, **fields)

