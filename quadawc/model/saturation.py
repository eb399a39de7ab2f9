"""Saturation (1), deadzone (2) and the propeller-speed saturation of Remark 4.2, eqs. (63)-(64).

The physical limit is on each propeller speed, ``0 <= w_i <= w_max``. A commanded wrench
``u = [T, tau1, tau2, tau3]`` (N, N m, N m, N m) is mapped to squared propeller speeds by
the inverse mixer (63), each squared speed is clipped to ``[0, w_max^2]``, and the mixer
(64) maps the clipped squares back to the wrench that acts. ``Dz(u) = u - sat(u)``.

All functions here are compiled by :mod:`quadawc._jit` and take a
:class:`quadawc.model.vehicle.VehicleParams`.
"""

from __future__ import annotations

import numpy as np

from quadawc._jit import inline_jit, jit

__all__ = [
    "saturate",
    "deadzone",
    "inverse_mixer",
    "mixer",
    "squared_speeds_from_wrench",
    "wrench_from_squared_speeds",
    "saturate_wrench",
    "MIXER_SIGNS",
    "hover_squared_speed",
    "propeller_speeds_from_squared",
]


#: The rotor layout H of the mixer M = diag(k, k l, k l, b) H, eq. (64): row c, column i is the
#: sign with which propeller i's squared speed enters channel c (T, tau1, tau2, tau3). H H' = 4 I.
#: :func:`mixer` and :func:`inverse_mixer` are this matrix written out for the compiled loop.
MIXER_SIGNS = np.array(
    [
        [1.0, 1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0, 1.0],
        [1.0, 1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0, -1.0],
    ]
)
MIXER_SIGNS.flags.writeable = False


@inline_jit
def hover_squared_speed(vehicle):
    """Squared speed of four equal propellers that hold the vehicle up, m g / (4 k) ((rad/s)^2)."""
    return vehicle.mass * vehicle.gravity / (4.0 * vehicle.thrust_coefficient)


@inline_jit
def saturate(value, lower, upper):
    """Scalar saturation function, eq. (1): ``value`` clipped to ``[lower, upper]``."""
    if value < lower:
        return lower
    if value > upper:
        return upper
    return value


@inline_jit
def deadzone(value, lower, upper):
    """Scalar deadzone function, eq. (2): ``value - sat(value)``."""
    return value - saturate(value, lower, upper)


@inline_jit
def inverse_mixer(thrust, tau1, tau2, tau3, vehicle):
    """Eq. (63) on scalars: the squared propeller speeds ((rad/s)^2) of [T, tau1, tau2, tau3], a 4-tuple.

    The result may be negative or exceed ``w_max^2``: it is what the command asks of the
    propellers.
    """
    t = thrust / (4.0 * vehicle.thrust_coefficient)
    r = tau1 / (4.0 * vehicle.thrust_coefficient * vehicle.arm_length)
    p = tau2 / (4.0 * vehicle.thrust_coefficient * vehicle.arm_length)
    y = tau3 / (4.0 * vehicle.drag_coefficient)
    return t + r + p + y, t - r + p - y, t - r - p + y, t + r - p - y


@inline_jit
def mixer(s1, s2, s3, s4, vehicle):
    """Eqs. (4), (7), (64) on scalars: [T, tau1, tau2, tau3] of the squared propeller speeds, a 4-tuple."""
    k = vehicle.thrust_coefficient
    kl = k * vehicle.arm_length
    b = vehicle.drag_coefficient
    return k * (s1 + s2 + s3 + s4), kl * (s1 - s2 - s3 + s4), kl * (s1 + s2 - s3 - s4), b * (s1 - s2 + s3 - s4)


@inline_jit
def squared_speeds_from_wrench(wrench, vehicle, out):
    """Inverse mixer, eq. (63) (:func:`inverse_mixer`), of the wrench array into ``out`` (shape (4,))."""
    out[0], out[1], out[2], out[3] = inverse_mixer(wrench[0], wrench[1], wrench[2], wrench[3], vehicle)
    return out


@inline_jit
def wrench_from_squared_speeds(squared, vehicle, out):
    """Mixer, eqs. (4), (7), (64) (:func:`mixer`), of the squared speeds into ``out`` (shape (4,))."""
    out[0], out[1], out[2], out[3] = mixer(squared[0], squared[1], squared[2], squared[3], vehicle)
    return out


@jit
def saturate_wrench(wrench, vehicle, squared_out, delivered_out):
    """Propeller-speed saturation of a wrench, Remark 4.2.

    Parameters
    ----------
    wrench : ndarray, shape (4,)
        Commanded [T, tau1, tau2, tau3] (N, N m).
    vehicle : VehicleParams
    squared_out : ndarray, shape (4,)
        Receives the clipped squared propeller speeds, in ``[0, w_max^2]``.
    delivered_out : ndarray, shape (4,)
        Receives the delivered wrench ``sat(wrench)``, eq. (64).

    Returns
    -------
    delivered_out : ndarray
        The delivered wrench; ``wrench - delivered_out`` is the deadzone Dz, eq. (2).
    """
    squared_speeds_from_wrench(wrench, vehicle, squared_out)
    for i in range(4):
        squared_out[i] = saturate(squared_out[i], 0.0, vehicle.max_squared_speed)
    return wrench_from_squared_speeds(squared_out, vehicle, delivered_out)


@jit
def propeller_speeds_from_squared(squared, out):
    """Propeller speeds (rad/s) from squared speeds; a negative square (unreachable) maps to 0."""
    for i in range(4):
        out[i] = np.sqrt(squared[i]) if squared[i] > 0.0 else 0.0
    return out
