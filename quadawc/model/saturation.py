"""Saturation (1), deadzone (2) and the propeller-speed saturation of Remark 4.2, eqs. (63)-(64).

The physical limit is on each propeller speed, ``0 <= w_i <= w_max``. A commanded wrench
``u = [T, tau1, tau2, tau3]`` (N, N m, N m, N m) is mapped to squared propeller speeds by
the inverse mixer (63), each squared speed is clipped to ``[0, w_max^2]``, and the mixer
(64) maps the clipped squares back to the wrench that acts. ``Dz(u) = u - sat(u)``.

All functions here are compiled by :mod:`quadawc._jit` and take a
:class:`quadawc.model.vehicle.VehicleParams` (the paper's quad-X, eqs. (63)-(64) written
out) or a :class:`quadawc.model.vehicle.RotorParams` (any rotor layout: ``u = B q`` and
``q = A u`` with its effectiveness matrix B and A = pinv(B), :mod:`quadawc.model.rotors`);
:func:`quadawc._jit.by_vehicle` picks the body by the vehicle's type. Per-rotor values are
4-tuples and arrays of 4 for the quad-X, and :data:`quadawc.model.rotors.MAX_ROTORS` slots
for a layout, the slots past its rotors inert.
"""

from __future__ import annotations

import numpy as np

from quadawc._jit import by_lanes, by_vehicle, inline_jit, jit
from quadawc._lanes import where
from quadawc.model.rotors import MAX_ROTORS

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
    "mix",
    "rotor_slots",
    "rotor_limit",
    "rotor_tuple",
    "speed_range",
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
def _hover_squared_speed_quad(vehicle):
    """Squared speed of N equal propellers that hold the vehicle up, m g / (N k) ((rad/s)^2)."""
    return vehicle.mass * vehicle.gravity / (4.0 * vehicle.thrust_coefficient)


@inline_jit
def _hover_squared_speed_rotors(vehicle):
    total = 0.0
    for i in range(MAX_ROTORS):
        total += vehicle.effectiveness[i]  # row 0 of B: thrust per squared speed
    return vehicle.mass * vehicle.gravity / total


hover_squared_speed = by_vehicle(_hover_squared_speed_quad, _hover_squared_speed_rotors, inline=False)


@inline_jit
def _rotor_slots_quad(vehicle):
    """How many per-rotor values the compiled loop keeps: 4, or MAX_ROTORS for a layout."""
    return 4


@inline_jit
def _rotor_slots_rotors(vehicle):
    return MAX_ROTORS


rotor_slots = by_vehicle(_rotor_slots_quad, _rotor_slots_rotors, inline=False)


@inline_jit
def _rotor_limit_quad(vehicle, i):
    """Rotor ``i``'s largest squared speed ((rad/s)^2): w_max^2, less for a limited or failed rotor, 0 for a slot without one."""
    return vehicle.max_squared_speed


@inline_jit
def _rotor_limit_rotors(vehicle, i):
    return vehicle.limits[i]


rotor_limit = by_vehicle(_rotor_limit_quad, _rotor_limit_rotors, inline=False)


@inline_jit
def _rotor_tuple_quad(values, vehicle):
    """The per-rotor entries of the array ``values`` as the tuple the strategies take (:func:`rotor_slots` of them)."""
    return values[0], values[1], values[2], values[3]


@inline_jit
def _rotor_tuple_rotors(values, vehicle):
    return values[0], values[1], values[2], values[3], values[4], values[5], values[6], values[7]


rotor_tuple = by_vehicle(_rotor_tuple_quad, _rotor_tuple_rotors)


@inline_jit
def _speed_range_quad(vehicle):
    """The squared speeds the rotors can reach: (lower, upper) tuples, [0, w_max^2] for each sound rotor."""
    top = vehicle.max_squared_speed
    return (0.0, 0.0, 0.0, 0.0), (top, top, top, top)


@inline_jit
def _speed_range_rotors(vehicle):
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), vehicle.limits


speed_range = by_vehicle(_speed_range_quad, _speed_range_rotors, inline=False)


@inline_jit
def _saturate(value, lower, upper):
    """Scalar saturation function, eq. (1): ``value`` clipped to ``[lower, upper]``."""
    if value < lower:
        return lower
    if value > upper:
        return upper
    return value


@inline_jit
def _saturate_lanes(value, lower, upper):
    """:func:`saturate` lane by lane (:mod:`quadawc._lanes`), branch-free: the same value in every lane, NaN too."""
    return where(value < lower, lower, where(value > upper, upper, value))


saturate = by_lanes(_saturate, _saturate_lanes)


@inline_jit
def deadzone(value, lower, upper):
    """Scalar deadzone function, eq. (2): ``value - sat(value)``."""
    return value - saturate(value, lower, upper)


@inline_jit
def _inverse_mixer_quad(thrust, tau1, tau2, tau3, vehicle):
    """Eq. (63) on scalars: the squared propeller speeds ((rad/s)^2) of [T, tau1, tau2, tau3], a tuple.

    The result may be negative or exceed ``w_max^2``: it is what the command asks of the
    propellers. For a layout, ``A u`` (MAX_ROTORS values).
    """
    t = thrust / (4.0 * vehicle.thrust_coefficient)
    r = tau1 / (4.0 * vehicle.thrust_coefficient * vehicle.arm_length)
    p = tau2 / (4.0 * vehicle.thrust_coefficient * vehicle.arm_length)
    y = tau3 / (4.0 * vehicle.drag_coefficient)
    return t + r + p + y, t - r + p - y, t - r - p + y, t + r - p - y


@inline_jit
def _allocated(a, i, thrust, tau1, tau2, tau3):
    """Row ``i`` of the flattened allocation ``a`` (MAX_ROTORS x 4) times the wrench."""
    return a[4 * i] * thrust + a[4 * i + 1] * tau1 + a[4 * i + 2] * tau2 + a[4 * i + 3] * tau3


@inline_jit
def _inverse_mixer_rotors(thrust, tau1, tau2, tau3, vehicle):
    a = vehicle.allocation
    return (_allocated(a, 0, thrust, tau1, tau2, tau3), _allocated(a, 1, thrust, tau1, tau2, tau3),
            _allocated(a, 2, thrust, tau1, tau2, tau3), _allocated(a, 3, thrust, tau1, tau2, tau3),
            _allocated(a, 4, thrust, tau1, tau2, tau3), _allocated(a, 5, thrust, tau1, tau2, tau3),
            _allocated(a, 6, thrust, tau1, tau2, tau3), _allocated(a, 7, thrust, tau1, tau2, tau3))


inverse_mixer = by_vehicle(_inverse_mixer_quad, _inverse_mixer_rotors, inline=False)


@inline_jit
def mixer(s1, s2, s3, s4, vehicle):
    """Eqs. (4), (7), (64) on scalars: [T, tau1, tau2, tau3] of the squared propeller speeds, a 4-tuple."""
    k = vehicle.thrust_coefficient
    kl = k * vehicle.arm_length
    b = vehicle.drag_coefficient
    return k * (s1 + s2 + s3 + s4), kl * (s1 - s2 - s3 + s4), kl * (s1 + s2 - s3 - s4), b * (s1 - s2 + s3 - s4)


@inline_jit
def _mix_quad(squared, vehicle):
    """Eq. (64) of a tuple of squared speeds ((rad/s)^2): [T, tau1, tau2, tau3] (N, N m), a 4-tuple; ``B q`` for a layout."""
    return mixer(squared[0], squared[1], squared[2], squared[3], vehicle)


@inline_jit
def _mix_rotors(squared, vehicle):
    b = vehicle.effectiveness
    t, r, p, y = 0.0, 0.0, 0.0, 0.0
    for i in range(MAX_ROTORS):
        t += b[i] * squared[i]
        r += b[MAX_ROTORS + i] * squared[i]
        p += b[2 * MAX_ROTORS + i] * squared[i]
        y += b[3 * MAX_ROTORS + i] * squared[i]
    return t, r, p, y


mix = by_vehicle(_mix_quad, _mix_rotors, inline=False)


@inline_jit
def _squared_speeds_from_wrench_quad(wrench, vehicle, out):
    """Inverse mixer, eq. (63) (:func:`inverse_mixer`), of the wrench array into ``out`` (shape (:func:`rotor_slots`,))."""
    out[0], out[1], out[2], out[3] = inverse_mixer(wrench[0], wrench[1], wrench[2], wrench[3], vehicle)
    return out


@inline_jit
def _squared_speeds_from_wrench_rotors(wrench, vehicle, out):
    a = vehicle.allocation
    for i in range(out.shape[0]):
        out[i] = _allocated(a, i, wrench[0], wrench[1], wrench[2], wrench[3])
    return out


squared_speeds_from_wrench = by_vehicle(_squared_speeds_from_wrench_quad, _squared_speeds_from_wrench_rotors)


@inline_jit
def _wrench_from_squared_speeds_quad(squared, vehicle, out):
    """Mixer, eqs. (4), (7), (64) (:func:`mixer`), of the squared speeds (an array of :func:`rotor_slots`) into ``out`` (shape (4,))."""
    out[0], out[1], out[2], out[3] = mixer(squared[0], squared[1], squared[2], squared[3], vehicle)
    return out


@inline_jit
def _wrench_from_squared_speeds_rotors(squared, vehicle, out):
    b = vehicle.effectiveness
    for c in range(4):
        out[c] = 0.0
    for i in range(squared.shape[0]):
        for c in range(4):
            out[c] += b[c * MAX_ROTORS + i] * squared[i]
    return out


wrench_from_squared_speeds = by_vehicle(_wrench_from_squared_speeds_quad, _wrench_from_squared_speeds_rotors)


@jit
def saturate_wrench(wrench, vehicle, squared_out, delivered_out):
    """Propeller-speed saturation of a wrench, Remark 4.2.

    Parameters
    ----------
    wrench : ndarray, shape (4,)
        Commanded [T, tau1, tau2, tau3] (N, N m).
    vehicle : VehicleParams
    squared_out : ndarray, shape (:func:`rotor_slots`,)
        Receives the clipped squared propeller speeds, in ``[0, w_max^2]`` (each rotor's limit).
    delivered_out : ndarray, shape (4,)
        Receives the delivered wrench ``sat(wrench)``, eq. (64).

    Returns
    -------
    delivered_out : ndarray
        The delivered wrench; ``wrench - delivered_out`` is the deadzone Dz, eq. (2).
    """
    squared_speeds_from_wrench(wrench, vehicle, squared_out)
    for i in range(squared_out.shape[0]):
        squared_out[i] = saturate(squared_out[i], 0.0, rotor_limit(vehicle, i))
    return wrench_from_squared_speeds(squared_out, vehicle, delivered_out)


@jit
def propeller_speeds_from_squared(squared, out):
    """Propeller speeds (rad/s) from squared speeds; a negative square (unreachable) maps to 0."""
    for i in range(out.shape[0]):
        out[i] = np.sqrt(squared[i]) if squared[i] > 0.0 else 0.0
    return out
