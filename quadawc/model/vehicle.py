"""The quadrotor's physical parameters (Section 4 of the paper) and derived quantities.

Units are SI throughout. Frames: inertial I with k pointing down; body B at the centre of
mass with b3 pointing down through the propeller discs; thrust acts along -b3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from quadawc.model.saturation import MIXER_SIGNS, hover_squared_speed
from quadawc.validate import non_negative, number, positive, vector

__all__ = ["Vehicle", "VehicleParams"]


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "motor_time_constant_s", non_negative("motor_time_constant_s",
                                                                       self.motor_time_constant_s))
        rate = number("max_propeller_acceleration_rad_s2", self.max_propeller_acceleration_rad_s2, minimum=0.0,
                      strict=True, finite=False)  # inf: no rate limit
        object.__setattr__(self, "max_propeller_acceleration_rad_s2", rate)
        for field in fields(self):
            if field.name in ("motor_time_constant_s", "max_propeller_acceleration_rad_s2"):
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
        if not math.isfinite(4.0 * self.thrust_coefficient * w_max * w_max):  # w_max ** 2 would raise instead
            raise ValueError(f"max_propeller_speed_rad_s: {self.max_propeller_speed_rad_s!r} rad/s gives a thrust that "
                             "is not a finite number")

    # ----------------------------------------------------------------- derived
    @property
    def inertia_matrix(self) -> np.ndarray:
        """J = diag(J_x, J_y, J_z) (kg m^2)."""
        return np.diag(self.inertia_kg_m2)

    @property
    def mixer(self) -> np.ndarray:
        """Map M = diag(k, k l, k l, b) H from squared propeller speeds to [T, tau1, tau2, tau3], eq. (64)/(7).

        H is :data:`quadawc.model.saturation.MIXER_SIGNS`, the one statement of the rotor layout.
        """
        k, l, b = self.thrust_coefficient, self.arm_length_m, self.drag_coefficient
        return np.diag([k, k * l, k * l, b]) @ MIXER_SIGNS

    @property
    def inverse_mixer(self) -> np.ndarray:
        """M^-1 = H' diag(1/k, 1/(k l), 1/(k l), 1/b) / 4 (H H' = 4 I), eq. (63)."""
        k, l, b = self.thrust_coefficient, self.arm_length_m, self.drag_coefficient
        kl = k * l
        return 0.25 * (MIXER_SIGNS.T @ np.diag([1 / k, 1 / kl, 1 / kl, 1 / b]))

    @property
    def hover_thrust_n(self) -> float:
        """Thrust that balances gravity, m g (N)."""
        return self.mass_kg * self.gravity_m_s2

    @property
    def hover_propeller_speed_rad_s(self) -> float:
        """Equal propeller speed that holds hover, sqrt(m g / (4 k)) (rad/s); :func:`quadawc.model.saturation.hover_squared_speed`."""
        return math.sqrt(getattr(hover_squared_speed, "py_func", hover_squared_speed)(self.params()))

    @property
    def max_propeller_thrust_n(self) -> float:
        """Thrust of one propeller at its speed limit, k w_max^2 (N)."""
        return self.thrust_coefficient * self.max_propeller_speed_rad_s**2

    @property
    def max_thrust_n(self) -> float:
        """Total thrust with all propellers at the limit, 4 k w_max^2 (N)."""
        return 4.0 * self.max_propeller_thrust_n

    def params(self) -> VehicleParams:
        """The parameters as the compiled kernel takes them."""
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
