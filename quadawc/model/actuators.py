"""Propeller dynamics: a first-order motor lag and a rate limit (the paper's future work).

The paper's propellers follow their command at once, within ``[0, w_max]``. A real motor
lags (time constant tau_m) and cannot change speed faster than w'_max. Over a step of
length h with the command w_c held, quadawc moves each propeller speed by the exact
solution of the lag, w + (w_c - w)(1 - exp(-h / tau_m)), limits the change to
+-w'_max h, and keeps the result in ``[0, w_max]``. With tau_m = 0 and no rate limit this
is the paper's instantaneous propeller.
"""

from __future__ import annotations

import math

from quadawc._jit import by_vehicle, inline_jit, jit
from quadawc.model.saturation import rotor_limit

__all__ = ["motor_step", "reachable_squared_speeds", "has_motor_dynamics"]


@inline_jit
def has_motor_dynamics(vehicle):
    """Whether the propellers lag or are rate limited."""
    return vehicle.motor_time_constant > 0.0 or math.isfinite(vehicle.max_propeller_acceleration)


@inline_jit
def motor_step(speeds, target, vehicle, step):
    """Advance the propeller speeds (rad/s, in place) towards ``target`` over ``step`` seconds.

    Each stays within [0, its rotor's limit] (w_max; less for a limited or failed rotor).
    """
    tau = vehicle.motor_time_constant
    follow = 1.0 if tau <= 0.0 else -math.expm1(-step / tau)
    limit = vehicle.max_propeller_acceleration * step
    for i in range(speeds.shape[0]):
        change = (target[i] - speeds[i]) * follow
        if change > limit:
            change = limit
        elif change < -limit:
            change = -limit
        speeds[i] = min(max(speeds[i] + change, 0.0), math.sqrt(rotor_limit(vehicle, i)))
    return speeds


@jit
def _reachable_squared_speeds_quad(speeds, vehicle, step):
    """Bounds of the squared speeds the propellers can reach within ``step`` under the rate limit: (lower, upper).

    ``[max(0, w - w'_max h)^2, min(w_max, w + w'_max h)^2]`` per propeller ((rad/s)^2),
    from the speeds ``speeds`` (a 4-tuple), as two 4-tuples; ``[0, w_max^2]`` without a
    rate limit. Compiled on its own (the kernel reaches it for the rate-aware AWC only).
    """
    w_max = math.sqrt(vehicle.max_squared_speed)
    limit = vehicle.max_propeller_acceleration * step
    lo0, lo1, lo2, lo3 = (max(speeds[0] - limit, 0.0), max(speeds[1] - limit, 0.0), max(speeds[2] - limit, 0.0),
                          max(speeds[3] - limit, 0.0))
    hi0, hi1, hi2, hi3 = (min(speeds[0] + limit, w_max), min(speeds[1] + limit, w_max), min(speeds[2] + limit, w_max),
                          min(speeds[3] + limit, w_max))
    return (lo0 * lo0, lo1 * lo1, lo2 * lo2, lo3 * lo3), (hi0 * hi0, hi1 * hi1, hi2 * hi2, hi3 * hi3)


@inline_jit
def _reach(speed, limit, top):
    """(lower, upper) squared speed one rotor at ``speed`` reaches within a change of ``limit`` under ``top`` (rad/s)."""
    lo, hi = max(speed - limit, 0.0), min(speed + limit, top)
    if hi < lo:  # a failed rotor still spinning down: what it reaches is its speed's span, capped at its limit
        lo = hi
    return lo * lo, hi * hi


@jit
def _reachable_squared_speeds_rotors(speeds, vehicle, step):
    limit = vehicle.max_propeller_acceleration * step
    caps = vehicle.limits
    l0, h0 = _reach(speeds[0], limit, math.sqrt(caps[0]))
    l1, h1 = _reach(speeds[1], limit, math.sqrt(caps[1]))
    l2, h2 = _reach(speeds[2], limit, math.sqrt(caps[2]))
    l3, h3 = _reach(speeds[3], limit, math.sqrt(caps[3]))
    l4, h4 = _reach(speeds[4], limit, math.sqrt(caps[4]))
    l5, h5 = _reach(speeds[5], limit, math.sqrt(caps[5]))
    l6, h6 = _reach(speeds[6], limit, math.sqrt(caps[6]))
    l7, h7 = _reach(speeds[7], limit, math.sqrt(caps[7]))
    return (l0, l1, l2, l3, l4, l5, l6, l7), (h0, h1, h2, h3, h4, h5, h6, h7)


reachable_squared_speeds = by_vehicle(_reachable_squared_speeds_quad, _reachable_squared_speeds_rotors)
