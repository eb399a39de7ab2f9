"""Gain and sector-LMI certificate of the dynamic, model-recovery anti-windup (MRAW) of :mod:`quadawc.strategies.dynamic`.

With x_aw' = (A + B K) x_aw - B Dz and the sector condition Dz'W(K x_aw - Dz) >= 0, the
Lyapunov function x_aw' P x_aw decreases if F(Q, U, X) <= 0 (Q = P^-1, U = W^-1, X = K Q),
the standard MRAW LMI. For this plant A = 0 (the AW model integrates), and each channel's
2x2 block [[2 b x, x - b u], [*, -2 u]] has determinant -(lambda q / b - b u)^2 <= 0 for
x = -lambda q / b: F < 0 is infeasible, as for the paper's (20) and (36), and F <= 0 holds
on the face u = lambda q / b^2, for every Lambda > 0 (docs/dynamic_awc.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from quadawc.design.sdp import DEFAULT_SOLVER, DesignError, SolverFailedError, check_solver
from quadawc.model.vehicle import Vehicle

__all__ = ["DynamicDesign", "design_dynamic_awc"]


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
    top_left = cp.diag(2 * cp.multiply(b, x)) if isinstance(x, cp.Expression) else np.diag(2 * b * x)
    off = (cp.diag(x - cp.multiply(b, u)) if isinstance(x, cp.Expression) else np.diag(x - b * u))
    bottom = cp.diag(-2 * u) if isinstance(u, cp.Expression) else np.diag(-2 * u)
    return cp.bmat([[top_left, off], [off, bottom]]) if isinstance(x, cp.Expression) else np.block(
        [[top_left, off], [off, bottom]])


def design_dynamic_awc(vehicle: Vehicle | None = None, rates=(5.0, 25.0, 25.0, 25.0), *,
                       solver: str = DEFAULT_SOLVER) -> DynamicDesign:
    """Gain and sector-LMI certificate of the dynamic (MRAW) AWC of :mod:`quadawc.strategies.dynamic`.

    The certificate is the point Q = I, U = diag(lambda / b^2) on the face where F <= 0 is
    tight (see the module), with B at level hover. Stability of the AW state is then only
    non-strict (bounded x_aw for bounded Dz), not the global exponential stability MRAW
    gives for exponentially stable plants.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Supplies the mass and inertia in B; default ``Vehicle()``.
    rates : sequence of 4 float
        Lambda (1/s) for (W, omega1, omega2, omega3), positive.
    solver : str
        CVXPY solver of the strict-margin test.

    Returns
    -------
    DynamicDesign

    Raises
    ------
    DesignError
        If ``rates`` are not 4 positive numbers.
    SolverUnavailableError, SolverFailedError
        If the solver is not available or fails.
    """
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
