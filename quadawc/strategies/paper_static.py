"""``paper-static``: the paper's static AWC, eqs. (11)-(12) with Remark 4.1's loop (Case 3).

The command is u_nom + u_A with u_A = -diag(K_A, K_a) Dz(u_nom + u_A), computed each
control step by :func:`quadawc.control.awc.static_awc` under the scenario's reading:

* ``awc_deadzone = "propeller"``: Dz is the deadzone of the squared propeller speeds
  clipped to ``[lower, upper]``: ``[0, w_max^2]`` for ``paper-static``, and, for
  ``paper-static-rate``, the speeds the propellers can reach within the control step
  under their rate limit (the paper's future work: an AWC that accounts for the rate at
  which propellers change speed).
* ``awc_deadzone = "box"``: Dz is that of fixed channel limits, the box of eqs. (1)-(2):
  each channel's range over ``[lower, upper]`` (:func:`quadawc.control.awc.box_limits`), so that
  ``paper-static-rate`` narrows the box to what the step can reach; limits given in the
  scenario (``awc_box_limits``) replace it in every step, for both strategies.
* ``awc_loop``: the loop solved exactly, broken by a one-step memory, or left open.
"""

from __future__ import annotations

from quadawc._jit import inline_jit
from quadawc.control.awc import EXACT_LOOP, PROPELLER_DEADZONE, solve_static_awc_loop, static_awc
from quadawc.model.saturation import inverse_mixer

__all__ = ["allocate"]


@inline_jit
def allocate(nominal, gains, loop, vehicle, lower, upper, box_lower, box_upper, reading, previous, guess):
    """u_nom + u_A as squared propeller speeds, all 4-tuples; returns (residual, u_A, squared speeds, region).

    ``guess`` is the region of the last step's solution (the solver's first guess), and
    ``region`` this step's; ``loop`` is :func:`quadawc.control.awc.loop_matrix`, row by row;
    ``reading`` is (deadzone model, loop treatment, whether the box is derived from
    ``[lower, upper]``) as :func:`quadawc.control.awc.static_awc` takes them, ``previous`` the last
    step's u_A.
    """
    if reading[0] == PROPELLER_DEADZONE and reading[1] == EXACT_LOOP:  # Remark 4.2's reading: the solver, directly
        residual, awc, region = solve_static_awc_loop(nominal, gains, loop, vehicle, lower, upper, guess)
    else:
        residual, awc, region = static_awc(nominal, gains, loop, vehicle, lower, upper, box_lower, box_upper,
                                           reading[2], reading[0], reading[1], previous, guess)
    squared = inverse_mixer(nominal[0] + awc[0], nominal[1] + awc[1], nominal[2] + awc[2], nominal[3] + awc[3],
                            vehicle)
    return residual, awc, squared, region
