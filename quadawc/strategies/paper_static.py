"""``paper-static``: the paper's static AWC, eqs. (11)-(12) with Remark 4.1's loop (Case 3).

The command is u_nom + u_A with u_A = -diag(K_A, K_a) Dz(u_nom + u_A), solved exactly
each control step by :func:`quadawc.awc.solve_static_awc_loop`. The deadzone is that of
the squared propeller speeds clipped to ``[lower, upper]``: ``[0, w_max^2]`` for the
paper, and, for ``paper-static-rate``, the speeds the propellers can reach within the
control step under their rate limit (the paper's future work: an AWC that accounts for
the rate at which propellers change speed).
"""

from __future__ import annotations

from .._jit import inline_jit
from ..awc import solve_static_awc_loop
from ..saturation import inverse_mixer

__all__ = ["allocate"]


@inline_jit
def allocate(nominal, gains, loop, vehicle, lower, upper, guess):
    """u_nom + u_A as squared propeller speeds, all 4-tuples; returns (residual, u_A, squared speeds, region).

    ``guess`` is the region of the last step's solution (the solver's first guess), and
    ``region`` this step's; ``loop`` is :func:`quadawc.awc.loop_matrix`, row by row.
    """
    residual, awc, region = solve_static_awc_loop(nominal, gains, loop, vehicle, lower, upper, guess)
    squared = inverse_mixer(nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3],
                            vehicle)
    return residual, awc, squared, region
