"""What ``quadawc design`` prints: a :class:`~quadawc.design.gains.Design` as a text report or as JSON."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from quadawc.design.gains import Design, design
from quadawc.design.lmi_design import LmiDesign
from quadawc.design.sdp import DEFAULT_SOLVER, LmiSolution
from quadawc.model.vehicle import Vehicle

__all__ = ["design_to_json_dict", "format_design", "main_design"]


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
            **_certificate_json(att),
        },
        "velocity": {
            "k_w": float(vel.k_w),
            "k_A": float(vel.k_A),
            "y": float(vel.y),
            "v": float(vel.v),
            **_certificate_json(vel),
        },
    }


def _certificate_json(d: LmiDesign) -> dict[str, Any]:
    """The JSON fields of a design's certificate, common to both LMIs."""
    return {
        "strict_feasible": bool(d.strict_feasible),
        "nonstrict_feasible": bool(d.nonstrict_feasible),
        "max_eigenvalue": float(d.max_eigenvalue),
        "solver": str(d.solver),
        "status": str(d.status),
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


def _feasibility_lines(lmi: str, d: LmiDesign, direction: str, face: str) -> list[str]:
    """The report's lines on the strict and non-strict LMI ``lmi`` of one design."""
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
        0. The typed :class:`~quadawc.design.sdp.DesignError` subclasses propagate to the caller.
    """
    result = design(vehicle, solver=DEFAULT_SOLVER if solver is None else solver)
    if as_json:
        print(json.dumps(design_to_json_dict(result)))
    else:
        print(format_design(result))
    return 0
