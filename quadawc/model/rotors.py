"""Rotor layouts: where the rotors sit, which way they spin, and the effectiveness matrix they give.

A multirotor with N rotors, rotor i at ``(x_i, y_i)`` in the body frame B (b1 forward, b2
right, b3 down; the rotor discs in the b1-b2 plane through the centre of mass), spinning so
that its drag torque acts about ``d_i b3`` (``d_i = +-1``), delivers with squared speeds
``q_i = w_i^2`` the wrench

    T     = sum_i k q_i                 (N, along -b3)
    tau_1 = sum_i -k y_i q_i            (N m; the thrust -k q_i b3 at r_i gives r_i x F)
    tau_2 = sum_i  k x_i q_i
    tau_3 = sum_i  b d_i q_i,

``u = B q`` with the effectiveness matrix B (4 x N), eq. (64) for any layout. For the
paper's quad-X, rotors at ``(+-l, -+l)`` with ``l`` the moment arm, B is the mixer
``diag(k, k l, k l, b) H`` of :data:`quadawc.model.saturation.MIXER_SIGNS` entry for
entry. The command is allocated with the minimum-norm right inverse ``A = B' (B B')^-1``
(N x 4; ``B A = I``), eq. (63) for any layout; for N = 4 it is ``B^-1``.

Positions are given in units of the vehicle's ``arm_length_m`` (the quad-X's moment arm
``l``): the layouts that ship put their rotors on the quad-X's rotor circle, of radius
``sqrt(2) l``, numbered clockwise seen from above (by increasing angle from b1 towards
b2), the first at or just left of the nose, as the paper numbers the quad-X's (front-left,
front-right, back-right, back-left); adjacent rotors spin opposite ways.

====================  =======  ==================================================
layout                rotors   rotor i at angle (from b1 towards b2), radius
====================  =======  ==================================================
``quad-x``            4        -45, 45, 135, 225 deg, sqrt(2) l (the paper's)
``quad-plus``         4        0, 90, 180, 270 deg, sqrt(2) l
``hexa-x``            6        -30 + 60 i deg, sqrt(2) l (PX4's hexa-X geometry)
``octo-x``            8        -22.5 + 45 i deg, sqrt(2) l (PX4's octo-X geometry)
====================  =======  ==================================================

PX4's airframes of these names place and number their motors differently (PX4 numbers
by pairs); only the geometry is the same, which is what the allocation sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadawc.validate import shown

__all__ = ["MAX_ROTORS", "RotorLayout", "ROTOR_LAYOUTS", "rotor_layout", "QUAD_X"]

#: The most rotors a layout may have: the compiled loop keeps per-rotor values in tuples of this length.
MAX_ROTORS = 8


@dataclass(frozen=True)
class RotorLayout:
    """N rotors' positions and spin directions; see the module docstring for the convention.

    Parameters
    ----------
    name : str
        How reports and errors call it.
    positions : tuple of (x, y) pairs
        Rotor i's position in B, in units of the vehicle's arm length ``arm_length_m`` (b1
        forward, b2 right).
    spins : tuple of +1 or -1
        d_i: rotor i's drag torque is ``d_i b w_i^2`` about b3 (b3 points down).
    """

    name: str
    positions: tuple[tuple[float, float], ...]
    spins: tuple[int, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"rotor_layout.name: expected a non-empty string, got {shown(self.name)}")
        if not isinstance(self.positions, (tuple, list)) or not 4 <= len(self.positions) <= MAX_ROTORS:
            raise ValueError(f"rotor_layout.positions: expected 4 to {MAX_ROTORS} (x, y) pairs, got {shown(self.positions)}")
        positions = []
        for i, pair in enumerate(self.positions):
            if (not isinstance(pair, (tuple, list)) or len(pair) != 2
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                               and abs(v) <= 1e3 for v in pair)):
                raise ValueError(f"rotor_layout.positions[{i}]: expected two finite numbers (x, y) within 1000 arm "
                                 f"lengths, got {shown(pair)}")
            positions.append((float(pair[0]), float(pair[1])))
        if not isinstance(self.spins, (tuple, list)) or len(self.spins) != len(positions):
            raise ValueError(f"rotor_layout.spins: expected {len(positions)} values of +1 or -1 (one per rotor), got "
                             f"{shown(self.spins)}")
        for i, spin in enumerate(self.spins):
            if isinstance(spin, bool) or spin not in (1, -1):
                raise ValueError(f"rotor_layout.spins[{i}]: expected +1 or -1, got {shown(spin)}")
        object.__setattr__(self, "positions", tuple(positions))
        object.__setattr__(self, "spins", tuple(int(s) for s in self.spins))
        signs = self.effectiveness(1.0, 1.0, 1.0)
        if np.linalg.matrix_rank(signs, tol=1e-9) < 4:
            raise ValueError(f"rotor_layout {self.name!r}: its rotors cannot produce every thrust and torque (the "
                             "effectiveness matrix has rank below 4: rotors on one line, or spins that cancel yaw)")

    @property
    def rotors(self) -> int:
        """N, the number of rotors."""
        return len(self.positions)

    def effectiveness(self, thrust_coefficient: float, arm_length: float, drag_coefficient: float) -> np.ndarray:
        """B (4 x N), [T, tau1, tau2, tau3] per squared rotor speed (N or N m per (rad/s)^2)."""
        k, l, b = thrust_coefficient, arm_length, drag_coefficient
        kl = k * l
        out = np.empty((4, self.rotors))
        for i, ((x, y), spin) in enumerate(zip(self.positions, self.spins)):
            out[0, i] = k
            out[1, i] = -(kl * y)
            out[2, i] = kl * x
            out[3, i] = b * spin
        return out

    def allocation(self, thrust_coefficient: float, arm_length: float, drag_coefficient: float,
                   failed: tuple[int, ...] = ()) -> np.ndarray:
        """A = B' (B B')^-1 (N x 4), the minimum-norm right inverse of B; rows of ``failed`` rotors (0-based) zero.

        With rotors removed, A is that of the remaining ones (the columns of B of the
        failed rotors set to zero, as PX4's allocator does on a motor failure); it
        produces every wrench only while those still span the four channels.
        """
        b = self.effectiveness(thrust_coefficient, arm_length, drag_coefficient)
        for i in failed:
            b[:, i] = 0.0
        return np.linalg.pinv(b)


def _ring(name: str, start_deg: float, n: int) -> RotorLayout:
    radius = math.sqrt(2.0)
    angles = [math.radians(start_deg + 360.0 * i / n) for i in range(n)]
    return RotorLayout(name, tuple((radius * math.cos(a), radius * math.sin(a)) for a in angles),
                       tuple(1 if i % 2 == 0 else -1 for i in range(n)))


#: The paper's quad-X, exactly as :data:`quadawc.model.saturation.MIXER_SIGNS` writes it.
QUAD_X = RotorLayout("quad-x", ((1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)), (1, -1, 1, -1))

#: The layouts that ship, by name (the vehicle's ``rotor_layout``).
ROTOR_LAYOUTS: dict[str, RotorLayout] = {
    "quad-x": QUAD_X,
    "quad-plus": _ring("quad-plus", 0.0, 4),
    "hexa-x": _ring("hexa-x", -30.0, 6),
    "octo-x": _ring("octo-x", -22.5, 8),
}


def rotor_layout(value, where: str = "rotor_layout") -> RotorLayout:
    """The :class:`RotorLayout` a name of :data:`ROTOR_LAYOUTS` or a layout gives; ValueError naming ``where`` else."""
    if isinstance(value, RotorLayout):
        return value
    if isinstance(value, str) and value in ROTOR_LAYOUTS:
        return ROTOR_LAYOUTS[value]
    raise ValueError(f"{where}: expected one of {', '.join(map(repr, ROTOR_LAYOUTS))} or a RotorLayout, got "
                     f"{shown(value)}")
