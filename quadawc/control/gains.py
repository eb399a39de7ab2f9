"""The controller's and the AWC's gains, eqs. (11), (12), (33), (49), as one frozen dataclass.

:class:`Gains` is what a scenario flies with and what the gain design (:mod:`quadawc.design`)
produces; the compiled kernel takes them packed (:class:`quadawc.control.laws.ControlParams`).
"""

from __future__ import annotations

from dataclasses import dataclass

from quadawc.validate import LIMITS, matrix3, non_negative, positive, vector, within

__all__ = ["Gains"]


@dataclass(frozen=True)
class Gains:
    """Controller and AWC gains, eqs. (11), (12), (33), (49); defaults are the paper's.

    Parameters
    ----------
    k_omega : 3x3
        K_omega of (11) (N m s/rad); a scalar or 3 numbers give a diagonal matrix.
    k_a : 3 numbers
        Diagonal of the attitude AWC gain K_a of (11) (dimensionless).
    k_w : float
        K_W of (12) (1/s).
    k_A : float
        Thrust AWC gain K_A of (12) (dimensionless).
    k_gamma : 3x3
        K_Gamma of (33) (1/s).
    k_u, k_v : float
        K_U, K_V of (49) (1/s).
    derivative_time_constant_s : float
        Time constant tau_d of the filtered differentiator that gives Gamma_d' and
        omega_d' (s); see :mod:`quadawc.control.laws`.
    dynamic_awc_rates : 4 floats
        Lambda of the dynamic AWC (strategy "dynamic"): the rates (1/s) at which the AW
        state of W and omega1..3 is recovered.
    """

    k_omega: tuple = ((0.8915, 0.0, 0.0), (0.0, 0.8915, 0.0), (0.0, 0.0, 0.8915))
    k_a: tuple[float, float, float] = (7.0, 7.0, 7.0)
    k_w: float = 0.9019
    k_A: float = 1.0
    k_gamma: tuple = ((4.0, 0.0, 0.0), (0.0, 4.0, 0.0), (0.0, 0.0, 4.0))
    k_u: float = 2.0
    k_v: float = 2.0
    derivative_time_constant_s: float = 0.005
    dynamic_awc_rates: tuple[float, float, float, float] = (5.0, 25.0, 25.0, 25.0)

    def __post_init__(self) -> None:
        rates = vector("dynamic_awc_rates", self.dynamic_awc_rates, 4)
        if any(r <= 0 for r in rates):
            raise ValueError(f"dynamic_awc_rates: must all be positive, got {list(rates)}")
        object.__setattr__(self, "dynamic_awc_rates", rates)
        object.__setattr__(self, "k_omega", matrix3("k_omega", self.k_omega))
        object.__setattr__(self, "k_gamma", matrix3("k_gamma", self.k_gamma))
        if isinstance(self.k_a, (int, float)) and not isinstance(self.k_a, bool):
            object.__setattr__(self, "k_a", (float(self.k_a),) * 3)
        k_a = vector("k_a", self.k_a, 3)
        for v in k_a:
            if v < 0:
                raise ValueError(f"k_a: must be >= 0, got {list(k_a)}")
        object.__setattr__(self, "k_a", k_a)
        for name in ("k_w", "k_u", "k_v", "derivative_time_constant_s"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "k_A", non_negative("k_A", self.k_A))
        for name, values in (("k_A", (self.k_A,)), ("k_a", k_a)):
            within(name, max(values), LIMITS.awc_gain, "(largest AWC gain)",
                   "larger gains make the AWC's algebraic loop ill-conditioned (see quadawc.validate.Limits)")
