"""Well-posedness of the AWC's algebraic loop (Remark 4.1) with the coupled propeller saturation.

The loop (T_A, tau_A) = -diag(K_A, K_a) Dz(nominal + (T_A, tau_A)) has exactly one solution
for every nominal command if and only if det(I + G Delta) > 0 for the 16 diagonal Delta in
{0, 1}^4, with G = M^-1 diag(K_A, K_a) M the loop gain in squared-propeller-speed space
(:func:`quadawc.control.awc.general_loop_matrix`). Proofs in ``docs/design.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from quadawc.control.awc import general_loop_matrix
from quadawc.design.inputs import gain_matrix, scalar
from quadawc.design.sdp import read_only
from quadawc.model.vehicle import Vehicle

__all__ = ["LoopWellPosedness", "loop_gain_matrix", "loop_well_posed"]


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
    block = np.zeros((4, 4))
    block[0, 0] = scalar(k_A, "k_A")
    block[1:, 1:] = gain_matrix(k_a, "k_a")
    return general_loop_matrix(vehicle.mixer, block)


def loop_well_posed(
    vehicle: Vehicle, k_A: float, k_a: Any, *, tol: float = 1e-12
) -> tuple[bool, LoopWellPosedness]:
    """Whether (T_A, tau_A) = -diag(K_A, K_a) Dz(nominal + (T_A, tau_A)) has exactly one solution.

    The condition, necessary and sufficient for exactly one solution for every nominal
    command (and every w_max), is that all 16 principal minors det(I + G Delta) of I + G are
    positive; G + G' >= 0 is sufficient. Proofs in docs/design.md.

    Parameters
    ----------
    vehicle, k_A, k_a
        As in :func:`loop_gain_matrix`.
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
        gain_matrix=read_only(g),
        minors=read_only(minors),
        min_minor=float(minors.min()),
        p_matrix=p_matrix,
        symmetric_part_psd=sym_psd,
        well_posed=p_matrix,
    )
    return p_matrix, details
