"""All the gains of a flight, designed and certified: LMIs (20) and (36) and the loop's well-posedness.

:func:`design` designs both LMIs and checks the AWC loop for their gains;
:func:`designed_gains` and :func:`saturation_designed_gains` give a scenario's
:class:`quadawc.Gains` from the LMIs alone or from the coupled saturation
(:mod:`quadawc.design.awc_gains`) certified by them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadawc.control.gains import Gains
from quadawc.design.awc_gains import design_awc_gains
from quadawc.design.lmi_design import Objective
from quadawc.design.lmis import AttitudeDesign, VelocityDesign, design_attitude, design_velocity
from quadawc.design.sdp import DEFAULT_MARGIN, DEFAULT_SOLVER, DEFAULT_TOL, InfeasibleDesignError
from quadawc.design.wellposed import LoopWellPosedness, loop_well_posed
from quadawc.model.vehicle import Vehicle


__all__ = ["Design", "design", "designed_gains", "saturation_designed_gains"]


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
        As in :func:`quadawc.design.lmis.design_attitude`.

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


def designed_gains(
    vehicle: Vehicle | None = None,
    *,
    objective: Objective | str = Objective.PAPER,
    solver: str = DEFAULT_SOLVER,
    base: Gains | None = None,
) -> tuple[Gains, str]:
    """Scenario gains whose K_omega, K_a, K_W and K_A come from the LMIs, and a one-line description.

    The gains the LMIs do not involve (K_Gamma, K_U, K_V, the differentiator) are taken
    from ``base`` (default :class:`quadawc.Gains`). Raises :class:`DesignError` as :func:`design`.
    """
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
    base: Gains | None = None,
) -> tuple[Gains, str, Any]:
    """Gains with K_A, K_a chosen from the coupled saturation (:mod:`quadawc.design.awc_gains`), certified.

    K_omega and K_W keep ``base``'s values (default the paper's); LMIs (20) and (36) are
    solved at the chosen K_a, K_A for their multipliers and certified by NumPy eigenvalues
    (:func:`quadawc.design.lmis.design_attitude`, :func:`quadawc.design.lmis.design_velocity`),
    and the loop's well-posedness is checked (:func:`quadawc.design.wellposed.loop_well_posed`).

    Returns
    -------
    gains : Gains
    description : str
        One line: the gains, their torque survival and the certificates.
    result : (AwcGainDesign, AttitudeDesign, VelocityDesign, LoopWellPosedness)
    """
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
