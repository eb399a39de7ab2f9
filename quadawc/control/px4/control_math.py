"""PX4's ControlMath: thrust to attitude, tilt limit, prioritised horizontal limit, NaN-aware sums.

Port of PX4/PX4-Autopilot ``src/modules/mc_pos_control/PositionControl/ControlMath.cpp``
at commit 305966ee2fee13bc158ea566491004941dfe62ce (the version that goes with the
``PositionControl.cpp`` ported in :mod:`.position`): ``thrustToAttitude``, ``limitTilt``,
``bodyzToAttitude``, ``constrainXY``, ``addIfNotNan``, ``addIfNotNanVector3f``,
``setZeroIfNanVector3f``. ``cross_sphere_line`` (unused by the controllers, "requires
review before usage" upstream) is not ported.

Frames are PX4's NED world and FRD body, which are quadawc's (:mod:`.matrix`). A thrust
setpoint is a world-frame vector in normalised units, pointing where the thrust acts
(up is negative z); the body z axis points the other way.
"""

from __future__ import annotations

import math

from quadawc._jit import inline_jit
from quadawc.control.px4.matrix import (
    FLT_EPSILON,
    cross3,
    dot3,
    norm3,
    normalized3,
    px4_min,
    quaternion_from_axes,
    scale3,
)

__all__ = [
    "c_acos",
    "thrust_to_attitude",
    "limit_tilt",
    "body_z_to_attitude",
    "constrain_xy",
    "add_if_not_nan",
    "add_if_not_nan_vector3",
    "set_zero_if_nan_vector3",
]


@inline_jit
def c_acos(x):
    """C's ``acosf``: NaN outside [-1, 1] (Python's ``math.acos`` raises there)."""
    if -1.0 <= x <= 1.0:
        return math.acos(x)
    return math.nan


@inline_jit
def limit_tilt(body_unit, world_unit, max_angle):
    """``limitTilt``: rotate the unit vector ``body_unit`` towards ``world_unit`` to at most ``max_angle`` (rad).

    Returns the limited unit vector (a 3-tuple).
    """
    dot_product_unit = dot3(body_unit, world_unit)
    angle = px4_min(c_acos(dot_product_unit), max_angle)
    rejection = (body_unit[0] - dot_product_unit * world_unit[0], body_unit[1] - dot_product_unit * world_unit[1],
                 body_unit[2] - dot_product_unit * world_unit[2])
    # corner case exactly parallel vectors
    if dot3(rejection, rejection) < FLT_EPSILON:
        rejection = (1.0, rejection[1], rejection[2])
    unit = normalized3(rejection)
    c = math.cos(angle)
    s = math.sin(angle)
    return (c * world_unit[0] + s * unit[0], c * world_unit[1] + s * unit[1], c * world_unit[2] + s * unit[2])


@inline_jit
def body_z_to_attitude(body_z, yaw_sp):
    """``bodyzToAttitude``: attitude quaternion with body z along ``body_z`` (world frame) and heading ``yaw_sp`` (rad).

    A zero ``body_z`` gives a level attitude; upside down the nose stays in front. Returns
    the quaternion (w, x, y, z).
    """
    # zero vector, no direction, set safe level value
    if dot3(body_z, body_z) < FLT_EPSILON:
        body_z = (body_z[0], body_z[1], 1.0)
    body_z = normalized3(body_z)
    # vector of desired yaw direction in XY plane, rotated by PI/2
    y_c = (-math.sin(yaw_sp), math.cos(yaw_sp), 0.0)
    # desired body_x axis, orthogonal to body_z
    body_x = cross3(y_c, body_z)
    # keep nose to front while inverted upside down
    if body_z[2] < 0.0:
        body_x = scale3(body_x, -1.0)
    if abs(body_z[2]) < 0.000001:
        # desired thrust is in XY plane, set X downside to construct correct matrix,
        # but yaw component will not be used actually
        body_x = (0.0, 0.0, 1.0)
    body_x = normalized3(body_x)
    body_y = cross3(body_z, body_x)
    return quaternion_from_axes(body_x, body_y, body_z)


@inline_jit
def thrust_to_attitude(thr_sp, yaw_sp):
    """``thrustToAttitude``: attitude setpoint and collective thrust of a world-frame thrust vector.

    Parameters
    ----------
    thr_sp : 3 floats
        Thrust setpoint in the world (NED) frame, normalised (up is negative z).
    yaw_sp : float
        Heading setpoint (rad).

    Returns
    -------
    q_d : 4 floats
        Attitude setpoint quaternion, body z along ``-thr_sp``.
    thrust_body_z : float
        ``thrust_body[2] = -|thr_sp|``: the collective thrust along body z (negative, normalised).
    """
    return body_z_to_attitude(scale3(thr_sp, -1.0), yaw_sp), -norm3(thr_sp)


@inline_jit
def _norm2(x, y):
    return math.sqrt(x * x + y * y)


@inline_jit
def constrain_xy(v0, v1, max_norm):
    """``constrainXY``: v0 + v1 limited to length ``max_norm``, v0 (2 floats) having priority over v1."""
    sx, sy = v0[0] + v1[0], v0[1] + v1[1]
    if _norm2(sx, sy) <= max_norm:
        # vector does not exceed maximum magnitude
        return (sx, sy)
    n0 = _norm2(v0[0], v0[1])
    if n0 >= max_norm:
        # the magnitude along v0, which has priority, already exceeds maximum.
        return (v0[0] / n0 * max_norm, v0[1] / n0 * max_norm)
    if abs(_norm2(v1[0] - v0[0], v1[1] - v0[1])) < 0.001:
        # the two vectors are equal
        return (v0[0] / n0 * max_norm, v0[1] / n0 * max_norm)
    if n0 < 0.001:
        # the first vector is 0.
        n1 = _norm2(v1[0], v1[1])
        return (v1[0] / n1 * max_norm, v1[1] / n1 * max_norm)
    # vf = v0 + s u1 with |vf| = max: s = -m + sqrt(m^2 - c), m = u1.v0, c = |v0|^2 - max^2
    n1 = _norm2(v1[0], v1[1])
    u1x, u1y = v1[0] / n1, v1[1] / n1
    m = u1x * v0[0] + u1y * v0[1]
    c = v0[0] * v0[0] + v0[1] * v0[1] - max_norm * max_norm
    s = -m + math.sqrt(m * m - c)
    return (v0[0] + u1x * s, v0[1] + u1y * s)


@inline_jit
def add_if_not_nan(setpoint, addition):
    """``addIfNotNan``: setpoint + addition; a NaN setpoint takes the addition; a NaN addition changes nothing."""
    if math.isfinite(setpoint) and math.isfinite(addition):
        return setpoint + addition
    if not math.isfinite(setpoint):
        return addition
    return setpoint


@inline_jit
def add_if_not_nan_vector3(setpoint, addition):
    """``addIfNotNanVector3f``: :func:`add_if_not_nan` per component."""
    return (add_if_not_nan(setpoint[0], addition[0]), add_if_not_nan(setpoint[1], addition[1]),
            add_if_not_nan(setpoint[2], addition[2]))


@inline_jit
def set_zero_if_nan_vector3(vector):
    """``setZeroIfNanVector3f``: NaN (and infinite) components become zero."""
    return add_if_not_nan_vector3(vector, (0.0, 0.0, 0.0))
