"""The quadrotor's physical parameters (Section 4 of the paper) and derived quantities.

Units are SI throughout. Frames: inertial I with k pointing down; body B at the centre of
mass with b3 pointing down through the propeller discs; thrust acts along -b3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from quadawc.model.rotors import MAX_ROTORS, QUAD_X, ROTOR_LAYOUTS, RotorLayout, rotor_layout
from quadawc.model.saturation import MIXER_SIGNS, hover_squared_speed
from quadawc.validate import non_negative, number, positive, vector

__all__ = ["Vehicle", "VehicleParams", "RotorParams"]


class VehicleParams(NamedTuple):
    """The vehicle as the compiled kernel sees it: plain floats (SI)."""

    mass: float  # kg
    arm_length: float  # m
    thrust_coefficient: float  # N / (rad/s)^2
    drag_coefficient: float  # N m / (rad/s)^2
    max_squared_speed: float  # (rad/s)^2
    inertia_x: float  # kg m^2
    inertia_y: float  # kg m^2
    inertia_z: float  # kg m^2
    gravity: float  # m/s^2
    radius: float  # m
    motor_time_constant: float  # s, 0 for instantaneous propellers
    max_propeller_acceleration: float  # rad/s^2, inf for no rate limit


class RotorParams(NamedTuple):
    """A vehicle of any rotor layout as the compiled kernel sees it: :class:`VehicleParams`'s fields, then its rotors.

    Per-rotor values are tuples of :data:`quadawc.model.rotors.MAX_ROTORS` slots; the slots
    past ``rotors`` have zero effectiveness, zero allocation and a zero limit, so that they
    never turn and never act. Matrices are flattened row by row.
    """

    mass: float
    arm_length: float
    thrust_coefficient: float
    drag_coefficient: float
    max_squared_speed: float  # (rad/s)^2, w_max^2 of a sound rotor
    inertia_x: float
    inertia_y: float
    inertia_z: float
    gravity: float
    radius: float
    motor_time_constant: float
    max_propeller_acceleration: float
    rotors: int  # N
    effectiveness: tuple  # B, 4 x MAX_ROTORS: [T, tau1, tau2, tau3] per squared speed (N, N m per (rad/s)^2)
    allocation: tuple  # A = pinv(B), MAX_ROTORS x 4: squared speeds per unit wrench, eq. (63)
    limits: tuple  # MAX_ROTORS: each rotor's largest squared speed now ((rad/s)^2; 0 for a failed rotor)
    aware_allocation: tuple  # MAX_ROTORS x 4: pinv of B without the failed rotors (what PX4's allocator uses)

    #: Read by :func:`quadawc._jit.by_vehicle`: this type selects the N-rotor bodies.
    multirotor = True


@dataclass(frozen=True)
class Vehicle:
    """Quadrotor parameters; the defaults are the paper's (Section 4).

    Parameters
    ----------
    mass_kg : float
        Mass m (kg).
    arm_length_m : float
        Thrust moment arm l (m).
    thrust_coefficient : float
        Propeller thrust constant k (N per (rad/s)^2): T_i = k w_i^2.
    drag_coefficient : float
        Propeller drag constant b (N m per (rad/s)^2): yaw torque b w_i^2.
    max_propeller_speed_rad_s : float
        Propeller speed limit w_max (rad/s); speeds lie in [0, w_max].
    inertia_kg_m2 : tuple of 3 floats
        Principal moments of inertia diag(J) about b1, b2, b3 (kg m^2).
    gravity_m_s2 : float
        Gravitational acceleration g (m/s^2). 9.81 reproduces the paper's hover
        speed of 574.7 rad/s.
    radius_m : float
        Radius of the sphere that bounds the vehicle for collisions (m). Not in the
        paper: arm length plus a propeller of about 0.08 m.
    motor_time_constant_s : float
        Time constant of a first-order lag from commanded to actual propeller speed (s);
        0 (the paper) for propellers that follow at once.
    max_propeller_acceleration_rad_s2 : float
        Rate limit |w_i'| <= this (rad/s^2); ``inf`` (the paper) for none.
    rotor_layout : str or RotorLayout
        Where the rotors are and how they spin (:mod:`quadawc.model.rotors`): ``"quad-x"``
        (the paper's), ``"quad-plus"``, ``"hexa-x"``, ``"octo-x"`` or a layout of one's own,
        4 to 8 rotors. Every rotor has the coefficients k and b and the limit w_max above.
    """

    mass_kg: float = 1.01
    arm_length_m: float = 0.1185
    thrust_coefficient: float = 7.5e-6
    drag_coefficient: float = 1.4e-7
    max_propeller_speed_rad_s: float = 630.0
    inertia_kg_m2: tuple[float, float, float] = (0.00585, 0.0054, 0.007)
    gravity_m_s2: float = 9.81
    radius_m: float = 0.2
    motor_time_constant_s: float = 0.0
    max_propeller_acceleration_rad_s2: float = math.inf
    rotor_layout: str | RotorLayout = "quad-x"

    def __post_init__(self) -> None:
        layout = rotor_layout(self.rotor_layout)  # a ValueError names the field
        # A layout that ships is kept by its name (what a scenario file and a report show).
        object.__setattr__(self, "rotor_layout", layout.name if ROTOR_LAYOUTS.get(layout.name) == layout else layout)
        object.__setattr__(self, "motor_time_constant_s", non_negative("motor_time_constant_s",
                                                                       self.motor_time_constant_s))
        rate = number("max_propeller_acceleration_rad_s2", self.max_propeller_acceleration_rad_s2, minimum=0.0,
                      strict=True, finite=False)  # inf: no rate limit
        object.__setattr__(self, "max_propeller_acceleration_rad_s2", rate)
        for field in fields(self):
            if field.name in ("motor_time_constant_s", "max_propeller_acceleration_rad_s2", "rotor_layout"):
                continue
            value = getattr(self, field.name)
            if field.name == "inertia_kg_m2":
                moments = vector("inertia_kg_m2", value, 3)
                for moment in moments:
                    positive("inertia_kg_m2", moment)
                object.__setattr__(self, field.name, moments)
            else:
                if not (isinstance(value, (int, float)) and not isinstance(value, bool)):
                    raise ValueError(f"{field.name}: expected a number, got {value!r}")
                object.__setattr__(self, field.name, positive(field.name, value))
        w_max = self.max_propeller_speed_rad_s
        if not math.isfinite(MAX_ROTORS * self.thrust_coefficient * w_max * w_max):  # w_max ** 2 would raise instead
            raise ValueError(f"max_propeller_speed_rad_s: {self.max_propeller_speed_rad_s!r} rad/s gives a thrust that "
                             "is not a finite number")

    # ----------------------------------------------------------------- derived
    @property
    def inertia_matrix(self) -> np.ndarray:
        """J = diag(J_x, J_y, J_z) (kg m^2)."""
        return np.diag(self.inertia_kg_m2)

    @property
    def layout(self) -> RotorLayout:
        """The :class:`~quadawc.model.rotors.RotorLayout` of ``rotor_layout``."""
        return rotor_layout(self.rotor_layout)

    @property
    def rotors(self) -> int:
        """N, the number of rotors."""
        return self.layout.rotors

    @property
    def is_quad_x(self) -> bool:
        """Whether the rotors are the paper's quad-X, which the kernel flies with eqs. (63)-(64) written out."""
        return self.layout == QUAD_X

    @property
    def mixer(self) -> np.ndarray:
        """Map M from squared propeller speeds to [T, tau1, tau2, tau3], eq. (64)/(7): shape (4, N).

        For the quad-X, M = diag(k, k l, k l, b) H with H :data:`quadawc.model.saturation.MIXER_SIGNS`;
        for another layout, its effectiveness matrix B (:mod:`quadawc.model.rotors`).
        """
        k, l, b = self.thrust_coefficient, self.arm_length_m, self.drag_coefficient
        if self.is_quad_x:
            return np.diag([k, k * l, k * l, b]) @ MIXER_SIGNS
        return self.layout.effectiveness(k, l, b)

    @property
    def inverse_mixer(self) -> np.ndarray:
        """M^-1 = H' diag(1/k, 1/(k l), 1/(k l), 1/b) / 4 (H H' = 4 I), eq. (63); pinv(B), shape (N, 4), for another layout."""
        k, l, b = self.thrust_coefficient, self.arm_length_m, self.drag_coefficient
        kl = k * l
        if self.is_quad_x:
            return 0.25 * (MIXER_SIGNS.T @ np.diag([1 / k, 1 / kl, 1 / kl, 1 / b]))
        return self.layout.allocation(k, l, b)

    @property
    def hover_thrust_n(self) -> float:
        """Thrust that balances gravity, m g (N)."""
        return self.mass_kg * self.gravity_m_s2

    @property
    def hover_propeller_speed_rad_s(self) -> float:
        """Equal propeller speed that holds hover, sqrt(m g / (N k)) (rad/s); :func:`quadawc.model.saturation.hover_squared_speed`."""
        return math.sqrt(getattr(hover_squared_speed, "py_func", hover_squared_speed)(self.params()))

    @property
    def max_propeller_thrust_n(self) -> float:
        """Thrust of one propeller at its speed limit, k w_max^2 (N)."""
        return self.thrust_coefficient * self.max_propeller_speed_rad_s**2

    @property
    def max_thrust_n(self) -> float:
        """Total thrust with all propellers at the limit, N k w_max^2 (N)."""
        return self.rotors * self.max_propeller_thrust_n

    def params(self) -> VehicleParams | RotorParams:
        """The parameters as the compiled kernel takes them: :class:`VehicleParams` for the quad-X, else :meth:`rotor_params`."""
        if not self.is_quad_x:
            return self.rotor_params()
        return self._quad_params()

    def rotor_params(self, speed_limits: tuple[float, ...] | None = None) -> RotorParams:
        """:class:`RotorParams` of this vehicle, whatever its layout (the quad-X's too).

        ``speed_limits`` (one per rotor, rad/s) are the rotors' largest speeds now, w_max
        for a sound rotor and less for a limited or failed one (0); default all w_max.
        PX4's allocator (``aware_allocation``) leaves the rotors limited to 0 out.
        """
        n, k, l, b = self.rotors, float(self.thrust_coefficient), float(self.arm_length_m), float(self.drag_coefficient)
        w_max = float(self.max_propeller_speed_rad_s)
        limits = [w_max] * n if speed_limits is None else [float(v) for v in speed_limits]
        effectiveness = np.zeros((4, MAX_ROTORS))
        effectiveness[:, :n] = self.mixer
        allocation = np.zeros((MAX_ROTORS, 4))
        allocation[:n] = self.inverse_mixer
        aware = np.zeros((MAX_ROTORS, 4))
        aware[:n] = self.layout.allocation(k, l, b, tuple(i for i, v in enumerate(limits) if v <= 0.0))
        squared = tuple(min(v, w_max) ** 2 for v in limits) + (0.0,) * (MAX_ROTORS - n)
        return RotorParams(*self._quad_params(), n, tuple(effectiveness.ravel().tolist()),
                           tuple(allocation.ravel().tolist()), squared, tuple(aware.ravel().tolist()))

    def _quad_params(self) -> VehicleParams:
        jx, jy, jz = self.inertia_kg_m2
        return VehicleParams(
            float(self.mass_kg),
            float(self.arm_length_m),
            float(self.thrust_coefficient),
            float(self.drag_coefficient),
            float(self.max_propeller_speed_rad_s) ** 2,
            jx,
            jy,
            jz,
            float(self.gravity_m_s2),
            float(self.radius_m),
            float(self.motor_time_constant_s),
            float(self.max_propeller_acceleration_rad_s2),
        )
