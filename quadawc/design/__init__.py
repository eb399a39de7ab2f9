"""Gain design: the LMIs of Theorems 3.1 and 3.2 with NumPy certificates, and AWC gains for the coupled saturation.

* :mod:`.sdp` — LMIs posed in CVXPY, solved (Clarabel, SCS) and certified with NumPy: eigenvalue and Farkas certificates, the design errors;
* :mod:`.inputs` — the gains a design is given, checked and put in canonical form;
* :mod:`.lmi_design` — what a design by (20) or (36) runs: the strict test, the non-strict solve, the point's certificate;
* :mod:`.lmis` — the LMIs (20) and (36) and the attitude and velocity designs by them;
* :mod:`.wellposed` — unique solvability of the AWC's algebraic loop (Remark 4.1), G = M^-1 diag(K_A, K_a) M;
* :mod:`.awc_gains` — K_A, K_a chosen from the coupled propeller saturation;
* :mod:`.gains` — all gains certified together, and a scenario's :class:`quadawc.Gains` from them;
* :mod:`.mraw` — gain and sector-LMI certificate of the dynamic (MRAW) anti-windup;
* :mod:`.format` — what ``quadawc design`` prints, as text or JSON.
"""

from quadawc.design.awc_gains import AwcGainDesign, design_awc_gains, format_awc_design
from quadawc.design.format import design_to_json_dict, format_design, main_design
from quadawc.design.gains import Design, design, designed_gains, saturation_designed_gains
from quadawc.design.lmi_design import LmiDesign, Objective
from quadawc.design.lmis import (AttitudeDesign, VelocityDesign, attitude_lmi, attitude_multipliers, design_attitude,
                                 design_velocity, velocity_lmi, velocity_multipliers)
from quadawc.design.mraw import DynamicDesign, design_dynamic_awc
from quadawc.design.sdp import (Certificate, DesignError, FarkasCertificate, InfeasibleDesignError, LmiSolution,
                                SolverFailedError, SolverUnavailableError, certify, check_solver, sdp_solvers,
                                solve_lmi)
from quadawc.design.wellposed import LoopWellPosedness, loop_well_posed

__all__ = [
    # sdp
    "DesignError", "InfeasibleDesignError", "SolverUnavailableError", "SolverFailedError", "Certificate",
    "FarkasCertificate", "LmiSolution", "certify", "check_solver", "sdp_solvers", "solve_lmi",
    # lmi_design, lmis
    "Objective", "LmiDesign", "AttitudeDesign", "VelocityDesign", "attitude_lmi", "velocity_lmi",
    "attitude_multipliers", "velocity_multipliers", "design_attitude", "design_velocity",
    # wellposed
    "LoopWellPosedness", "loop_well_posed",
    # awc_gains
    "AwcGainDesign", "design_awc_gains", "format_awc_design",
    # gains
    "Design", "design", "designed_gains", "saturation_designed_gains",
    # mraw
    "DynamicDesign", "design_dynamic_awc",
    # format
    "design_to_json_dict", "format_design", "main_design",
]
