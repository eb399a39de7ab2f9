"""Saturation-handling strategies: what the controller's nominal wrench becomes before the propellers.

Each strategy is one module with compiled functions of one shape — the nominal wrench
[T, tau1, tau2, tau3] (N, N m) and the vehicle in, the commanded squared propeller speeds
((rad/s)^2) out, which the actuator (:mod:`quadawc.model.actuators`) then clips to what the
propellers can do:

============================  =====================================================
``clip``                      plain clipping, the paper's Case 2 (:mod:`.clip`)
``paper-static``              the paper's static AWC, Case 3 (:mod:`.paper_static`)
``paper-static-rate``         the same, with the deadzone of the speeds reachable
                              within a control step under the rate limit
``px4``, ``px4-airmode1/2``   PX4's sequential desaturation, airmodes 0, 1, 2 (:mod:`.px4`)
``betaflight``                Betaflight's mix normalisation with airmode (:mod:`.betaflight`)
``betaflight-no-airmode``     the same without airmode
``dynamic``                   model-recovery anti-windup (:mod:`.dynamic`)
============================  =====================================================

:data:`STRATEGIES` names them; :func:`quadawc.strategies.dispatch.allocate` is the one
place where the compiled closed loop picks a strategy's function. A new strategy is a new
module, an entry here and a branch there.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Strategy", "STRATEGIES", "CLIP", "PAPER_STATIC", "PX4", "BETAFLIGHT", "DYNAMIC"]

CLIP, PAPER_STATIC, PX4, BETAFLIGHT, DYNAMIC = range(5)


@dataclass(frozen=True)
class Strategy:
    """A strategy's name, its kernel code and variant, and one line on what it does.

    ``variant`` is what sets apart the strategies of one code: the airmode (0, 1, 2) for
    PX4, airmode off (0) or on (1) for Betaflight, and the rate-aware deadzone (1) for
    the paper's static AWC.
    """

    name: str
    code: int
    variant: int
    summary: str


STRATEGIES: dict[str, Strategy] = {
    s.name: s
    for s in (
        Strategy("clip", CLIP, 0, "plain per-propeller clipping (the paper's Case 2)"),
        Strategy("paper-static", PAPER_STATIC, 0, "the paper's static AWC, its algebraic loop solved exactly"),
        Strategy("paper-static-rate", PAPER_STATIC, 1,
                 "the paper's static AWC on the speeds reachable within a step under the rate limit"),
        Strategy("px4", PX4, 0, "PX4 sequential desaturation, airmode 0 (roll/pitch, thrust reduced, yaw last)"),
        Strategy("px4-airmode1", PX4, 1, "PX4 sequential desaturation, airmode 1 (roll/pitch, thrust both ways)"),
        Strategy("px4-airmode2", PX4, 2, "PX4 sequential desaturation, airmode 2 (roll/pitch/yaw)"),
        Strategy("betaflight", BETAFLIGHT, 1, "Betaflight mix normalisation with airmode throttle shift"),
        Strategy("betaflight-no-airmode", BETAFLIGHT, 0, "Betaflight mix normalisation without airmode"),
        Strategy("dynamic", DYNAMIC, 0, "model-recovery anti-windup (dynamic AWC)"),
    )
}
