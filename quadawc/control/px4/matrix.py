"""The pieces of PX4's matrix and math libraries that the controller cascade uses.

Ports of PX4/PX4-Autopilot ``src/lib/matrix/matrix/Quaternion.hpp`` (commit
0e28953f86a6e63b4ab88d23739017b7ffdfaae9: the Hamilton product ``operator*``,
``inversed``, ``canonical``, ``dcm_z``, the constructor from two vectors, and
``detail::quaternion_from_dcm``, ``quaternion_from_euler``, ``quaternion_from_axis_angle``),
of ``Dcm(Quaternion)`` and ``Euler(Dcm)`` (``Dcm.hpp``, ``Euler.hpp``), and of
``math::min``, ``math::max``, ``math::constrain`` and ``math::sign`` of
``src/lib/mathlib/math/Limits.hpp`` / ``Functions.hpp``.

Conventions are PX4's: a quaternion is ``(w, x, y, z)``, Hamilton, and an attitude
quaternion ``q`` rotates body (FRD) vectors into the world (NED) frame,
``v_world = q * v_body * q^-1``; its rotation matrix is ``R = dcm(q)``, whose third column
``dcm_z(q)`` is the body z axis (down through the propeller discs) in world axes.
quadawc's frames are the same (:mod:`quadawc.model.dynamics`: inertial frame with k down,
body frame with b3 down, Z-Y-X Euler angles): the attitude quaternion of a quadawc state
is ``quaternion_from_euler(phi, theta, psi)`` and ``dcm(q)`` is the transpose of eq. (3)'s O.

``min``, ``max`` and ``constrain`` are written as PX4 writes them, ``(a < b) ? a : b``:
with a NaN argument they return what PX4 returns (Python's ``min`` and ``max`` do not), and
PX4's controllers rely on it (a NaN collective thrust becomes ``-MPC_THR_MIN``).

Vectors are tuples of three floats, quaternions tuples of four, so that the compiled
kernel can call these functions without allocating.
"""

from __future__ import annotations

import math

from quadawc._jit import inline_jit
from quadawc.model.saturation import saturate

__all__ = [
    "FLT_EPSILON",
    "px4_min",
    "px4_max",
    "px4_constrain",
    "px4_sign",
    "add3",
    "sub3",
    "scale3",
    "dot3",
    "cross3",
    "norm3",
    "normalized3",
    "quaternion_product",
    "quaternion_inverse",
    "quaternion_canonical",
    "quaternion_normalized",
    "quaternion_dcm_z",
    "quaternion_between",
    "quaternion_from_axes",
    "quaternion_from_euler",
    "quaternion_from_axis_angle",
    "quaternion_rotate_vector",
    "dcm_from_quaternion",
    "euler_from_quaternion",
]

#: C's FLT_EPSILON, as PX4 uses it (PX4 computes in float; quadawc in float64).
FLT_EPSILON = 1.1920928955078125e-07


# ------------------------------------------------------------------ mathlib
@inline_jit
def px4_min(a, b):
    """``math::min``: ``(a < b) ? a : b`` (``b`` when either is NaN)."""
    return a if a < b else b


@inline_jit
def px4_max(a, b):
    """``math::max``: ``(a > b) ? a : b`` (``b`` when either is NaN)."""
    return a if a > b else b


#: ``math::constrain``: ``(v < lo) ? lo : ((v > hi) ? hi : v)`` (a NaN value stays NaN), which is
#: the saturation function of eq. (1) as quadawc writes it.
px4_constrain = saturate


@inline_jit
def px4_sign(value):
    """``math::sign``: ``(0 < v) - (v < 0)``, so 0 for 0 and NaN."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0


# ------------------------------------------------------------------ vectors
@inline_jit
def add3(a, b):
    """a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@inline_jit
def sub3(a, b):
    """a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@inline_jit
def scale3(a, s):
    """s a."""
    return (a[0] * s, a[1] * s, a[2] * s)


@inline_jit
def dot3(a, b):
    """a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@inline_jit
def cross3(a, b):
    """a x b (PX4's ``a % b``)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@inline_jit
def norm3(a):
    """|a|."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@inline_jit
def normalized3(a):
    """a / |a| (``normalized()`` and ``unit()``; NaN for the zero vector, as in PX4)."""
    n = norm3(a)
    return (a[0] / n, a[1] / n, a[2] / n)


# -------------------------------------------------------------- quaternions
@inline_jit
def quaternion_product(q, p):
    """Hamilton product ``q * p`` (``Quaternion::operator*``): first p, then q."""
    return (
        q[0] * p[0] - q[1] * p[1] - q[2] * p[2] - q[3] * p[3],
        q[1] * p[0] + q[0] * p[1] - q[3] * p[2] + q[2] * p[3],
        q[2] * p[0] + q[3] * p[1] + q[0] * p[2] - q[1] * p[3],
        q[3] * p[0] - q[2] * p[1] + q[1] * p[2] + q[0] * p[3],
    )


@inline_jit
def quaternion_inverse(q):
    """``Quaternion::inversed``: the conjugate divided by the squared norm."""
    n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    return (q[0] / n, -q[1] / n, -q[2] / n, -q[3] / n)


@inline_jit
def quaternion_canonical(q):
    """``Quaternion::canonical``: the sign that makes the first element above FLT_EPSILON positive."""
    for i in range(4):
        if abs(q[i]) > FLT_EPSILON:
            s = px4_sign(q[i])
            return (q[0] * s, q[1] * s, q[2] * s, q[3] * s)
    return q


@inline_jit
def quaternion_normalized(q):
    """q / |q|."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@inline_jit
def quaternion_dcm_z(q):
    """``Quaternion::dcm_z``: the third column of dcm(q), the body z axis in the world frame."""
    a, b, c, d = q[0], q[1], q[2], q[3]
    return (2.0 * (a * c + b * d), 2.0 * (c * d - a * b), a * a - b * b - c * c + d * d)


@inline_jit
def quaternion_between(src, dst):
    """Shortest rotation from ``src`` to ``dst`` (``Quaternion(src, dst, eps=1e-5)``), normalised."""
    cr = cross3(src, dst)
    dt = dot3(src, dst)
    if norm3(cr) < 1e-5 and dt < 0.0:
        # 180 degree corner case: rotate about an axis normal to src.
        a0, a1, a2 = abs(src[0]), abs(src[1]), abs(src[2])
        if a0 < a1:
            axis = (1.0, 0.0, 0.0) if a0 < a2 else (0.0, 0.0, 1.0)
        else:
            axis = (0.0, 1.0, 0.0) if a1 < a2 else (0.0, 0.0, 1.0)
        w = 0.0
        cr = cross3(src, axis)
    else:
        w = dt + math.sqrt(dot3(src, src) * dot3(dst, dst))
    return quaternion_normalized((w, cr[0], cr[1], cr[2]))


@inline_jit
def quaternion_from_axes(x, y, z):
    """Quaternion of the rotation matrix with columns x, y, z (``detail::quaternion_from_dcm``)."""
    r00, r01, r02 = x[0], y[0], z[0]
    r10, r11, r12 = x[1], y[1], z[1]
    r20, r21, r22 = x[2], y[2], z[2]
    t = r00 + r11 + r22
    if t > 0.0:
        t = math.sqrt(1.0 + t)
        w = 0.5 * t
        t = 0.5 / t
        return (w, (r21 - r12) * t, (r02 - r20) * t, (r10 - r01) * t)
    if r00 > r11 and r00 > r22:
        t = math.sqrt(1.0 + r00 - r11 - r22)
        b = 0.5 * t
        t = 0.5 / t
        return ((r21 - r12) * t, b, (r10 + r01) * t, (r02 + r20) * t)
    if r11 > r22:
        t = math.sqrt(1.0 - r00 + r11 - r22)
        c = 0.5 * t
        t = 0.5 / t
        return ((r02 - r20) * t, (r10 + r01) * t, c, (r21 + r12) * t)
    t = math.sqrt(1.0 - r00 - r11 + r22)
    d = 0.5 * t
    t = 0.5 / t
    return ((r10 - r01) * t, (r02 + r20) * t, (r21 + r12) * t, d)


@inline_jit
def quaternion_from_euler(phi, theta, psi):
    """Attitude of Z-Y-X Euler angles (rad) (``detail::quaternion_from_euler``)."""
    cphi, sphi = math.cos(phi / 2.0), math.sin(phi / 2.0)
    cthe, sthe = math.cos(theta / 2.0), math.sin(theta / 2.0)
    cpsi, spsi = math.cos(psi / 2.0), math.sin(psi / 2.0)
    return (
        cphi * cthe * cpsi + sphi * sthe * spsi,
        sphi * cthe * cpsi - cphi * sthe * spsi,
        cphi * sthe * cpsi + sphi * cthe * spsi,
        cphi * cthe * spsi - sphi * sthe * cpsi,
    )


@inline_jit
def quaternion_from_axis_angle(v):
    """Rotation by |v| about v (rad) (``detail::quaternion_from_axis_angle``)."""
    angle = norm3(v)
    if angle < 1e-10:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(angle / 2.0) / angle
    return (math.cos(angle / 2.0), v[0] * s, v[1] * s, v[2] * s)


@inline_jit
def quaternion_rotate_vector(q, v):
    """``q * [0, v] * q^-1`` (``Quaternion::rotateVector``)."""
    r = quaternion_product(quaternion_product(q, (0.0, v[0], v[1], v[2])), quaternion_inverse(q))
    return (r[1], r[2], r[3])


@inline_jit
def dcm_from_quaternion(q):
    """Rotation matrix of q as three rows of three (``Dcm(Quaternion)``)."""
    a, b, c, d = q[0], q[1], q[2], q[3]
    aa, ab, ac, ad = a * a, a * b, a * c, a * d
    bb, bc, bd = b * b, b * c, b * d
    cc, cd, dd = c * c, c * d, d * d
    return (
        (aa + bb - cc - dd, 2.0 * (bc - ad), 2.0 * (ac + bd)),
        (2.0 * (bc + ad), aa - bb + cc - dd, 2.0 * (cd - ab)),
        (2.0 * (bd - ac), 2.0 * (ab + cd), aa - bb - cc + dd),
    )


@inline_jit
def euler_from_quaternion(q):
    """Z-Y-X Euler angles (phi, theta, psi) of q (``Euler(Dcm)``; PX4 uses them for logging only)."""
    r = dcm_from_quaternion(q)
    theta = math.asin(-r[2][0]) if -1.0 <= -r[2][0] <= 1.0 else math.nan
    if abs(theta - math.pi / 2.0) < 1.0e-3:
        return (0.0, theta, math.atan2(r[1][2], r[0][2]))
    if abs(theta + math.pi / 2.0) < 1.0e-3:
        return (0.0, theta, math.atan2(-r[1][2], -r[0][2]))
    return (math.atan2(r[2][1], r[2][2]), theta, math.atan2(r[1][0], r[0][0]))
