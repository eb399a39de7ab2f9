"""PX4's ControlMath and matrix-library pieces (quadawc.control.px4.control_math, .matrix).

Reference values: PX4's own unit test, PX4/PX4-Autopilot
``src/modules/mc_pos_control/PositionControl/ControlMathTest.cpp`` (commit
1a0ba92f07d5042eb7d28040df3b2771eb546f6d), its inputs and expectations; ``CrossSphereLine``
is left out with the function it tests. PX4 compares in float (EXPECT_FLOAT_EQ: 4 ULP,
EXPECT_EQ on matrix types: 1e-4); the float64 port is held to 1e-6 or tighter.
"""

import math

import numpy as np
import pytest

from quadawc.control.px4.control_math import (
    add_if_not_nan,
    constrain_xy,
    limit_tilt,
    set_zero_if_nan_vector3,
    thrust_to_attitude,
)
from quadawc.control.px4.matrix import (
    dcm_from_quaternion,
    euler_from_quaternion,
    px4_constrain,
    px4_max,
    px4_min,
    quaternion_between,
    quaternion_canonical,
    quaternion_dcm_z,
    quaternion_from_axes,
    quaternion_from_euler,
    quaternion_product,
)

DEG = math.pi / 180.0
Z = (0.0, 0.0, 1.0)


def unit(v):
    v = np.asarray(v, dtype=float)
    return tuple(v / np.linalg.norm(v))


def angle_to_z(v):
    return math.acos(np.clip(np.dot(v, Z), -1.0, 1.0))


# ============================================================ ControlMathTest.cpp
def test_limit_tilt_unchanged():
    for body in (unit((0, 0, 1)), unit((0, 0.1, 1))):
        assert limit_tilt(body, Z, 45 * DEG) == pytest.approx(body, abs=1e-12)


@pytest.mark.parametrize("body", [(0.0, 0.0, -1.0), unit((0.001, 0.0, -1.0))], ids=["opposite", "almost_opposite"])
def test_limit_tilt_opposite(body):
    limited = limit_tilt(body, Z, 45 * DEG)
    assert angle_to_z(limited) / DEG == pytest.approx(45.0, abs=1e-4)
    assert np.linalg.norm(limited) == pytest.approx(1.0, rel=1e-9)


def test_limit_tilt_45_degree():
    r = math.sqrt(0.5)
    assert limit_tilt((1.0, 0.0, 0.0), Z, 45 * DEG) == pytest.approx((r, 0.0, r), abs=1e-12)
    assert limit_tilt((0.0, 1.0, 0.0), Z, 45 * DEG) == pytest.approx((0.0, r, r), abs=1e-12)


def test_limit_tilt_10_degree():
    body = limit_tilt(unit((1, 1, 0.1)), Z, 10 * DEG)
    assert angle_to_z(body) / DEG == pytest.approx(10.0, abs=1e-4)
    assert np.linalg.norm(body) == pytest.approx(1.0, rel=1e-9)
    assert body[0] == pytest.approx(body[1], rel=1e-12)
    # PX4 passes the non-unit (1, 2, .2) here; the test expects the same properties.
    body = limit_tilt((1.0, 2.0, 0.2), Z, 10 * DEG)
    assert angle_to_z(body) / DEG == pytest.approx(10.0, abs=1e-4)
    assert np.linalg.norm(body) == pytest.approx(1.0, rel=1e-9)
    assert 2.0 * body[0] == pytest.approx(body[1], rel=1e-12)


def test_throttle_attitude_mapping():
    # thrust pointing full upward: zero roll, pitch, yaw, full thrust
    q, thrust_z = thrust_to_attitude((0.0, 0.0, -1.0), 0.0)
    assert q == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-12)
    assert thrust_z == -1.0
    # same with 90 degree yaw: only yaw changed
    q, thrust_z = thrust_to_attitude((0.0, 0.0, -1.0), math.pi / 2)
    assert euler_from_quaternion(q) == pytest.approx((0.0, 0.0, math.pi / 2), abs=1e-12)
    assert thrust_z == -1.0
    # thrust straight down: roll 180 (Euler order roll, pitch, yaw)
    q, thrust_z = thrust_to_attitude((0.0, 0.0, 1.0), math.pi / 2)
    phi, theta, psi = euler_from_quaternion(q)
    assert abs(phi) == pytest.approx(math.pi, abs=1e-12)
    assert theta == pytest.approx(0.0, abs=1e-12)
    assert psi == pytest.approx(math.pi / 2, abs=1e-12)
    assert thrust_z == -1.0


def test_constrain_xy_priorities():
    top = 5.0
    # v0 already at max
    v0 = (top, 0.0)
    v1 = (v0[1], -v0[0])
    assert constrain_xy(v0, v1, top) == pytest.approx((top, 0.0))
    # norm of v1 exceeds max but v0 is zero
    assert constrain_xy((0.0, 0.0), v1, top) == pytest.approx((0.0, -top))
    # the sum is within the limit
    v0, v1 = (0.5, 0.5), (0.5, -0.5)
    assert constrain_xy(v0, v1, top) == pytest.approx((1.0, 0.0), abs=1e-12)
    # v0 and v1 exceed max and are perpendicular
    v0, v1 = (4.0, 0.0), (0.0, -4.0)
    result = constrain_xy(v0, v1, top)
    assert result[0] == pytest.approx(v0[0]) and result[0] > 0.0
    assert result[1] == pytest.approx(-math.sqrt(top * top - v0[0] * v0[0]), rel=1e-12)


def test_add_if_not_nan():
    v = add_if_not_nan(1.0, 2.0)  # regular addition
    assert v == 3.0
    assert add_if_not_nan(v, math.nan) == 3.0  # addition is NAN and has no influence
    assert math.isnan(add_if_not_nan(math.nan, math.nan))  # both summands are NAN
    assert add_if_not_nan(math.nan, 3.0) == 3.0  # regular value overwrites NAN


# ==================================================================== by hand
def test_nan_semantics_of_px4_limits():
    # math::min/max return their second argument when either is NaN; constrain keeps a NaN.
    assert px4_min(math.nan, -0.1) == -0.1 and px4_max(math.nan, 2.0) == 2.0
    assert math.isnan(px4_min(1.0, math.nan)) and math.isnan(px4_constrain(math.nan, -1.0, 1.0))
    assert set_zero_if_nan_vector3((math.nan, 1.0, math.inf)) == (0.0, 1.0, 0.0)


@pytest.mark.parametrize("euler", [(0.1, -0.2, 0.3), (-1.0, 0.5, 2.5), (0.0, 0.0, -3.0), (2.0, -1.2, 0.7)])
def test_quaternion_of_euler_is_the_transpose_of_eq_3(euler):
    # quadawc's O (eq. 3) maps I to B; PX4's dcm(q) maps body to world, so dcm(q) = O'.
    from quadawc.model.dynamics import rotation_matrix

    o = rotation_matrix(*euler, np.zeros((3, 3)))
    q = quaternion_from_euler(*euler)
    np.testing.assert_allclose(np.array(dcm_from_quaternion(q)), o.T, atol=1e-14)
    np.testing.assert_allclose(quaternion_dcm_z(q), o.T[:, 2], atol=1e-14)
    # from the matrix (columns = rows of O), up to the sign every quaternion has
    q_back = quaternion_from_axes(*(tuple(c) for c in o))
    np.testing.assert_allclose(quaternion_canonical(q_back), quaternion_canonical(q), atol=1e-14)
    assert euler_from_quaternion(q) == pytest.approx(euler, abs=1e-12)


def test_quaternion_between_rotates_source_onto_destination():
    rng = np.random.default_rng(3)
    for _ in range(20):
        src, dst = unit(rng.normal(size=3)), unit(rng.normal(size=3))
        q = quaternion_between(src, dst)
        rotated = np.array(dcm_from_quaternion(q)) @ np.array(src)
        np.testing.assert_allclose(rotated, dst, atol=1e-12)
    # the 180 degree corner case: a rotation about an axis normal to the source
    q = quaternion_between((0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
    np.testing.assert_allclose(np.array(dcm_from_quaternion(q)) @ np.array(Z), (0.0, 0.0, -1.0), atol=1e-12)
    assert q[0] == 0.0


def test_hamilton_product_composes_rotations():
    a, b = quaternion_from_euler(0.3, 0.0, 0.0), quaternion_from_euler(0.0, 0.0, 0.5)
    np.testing.assert_allclose(np.array(dcm_from_quaternion(quaternion_product(b, a))),
                               np.array(dcm_from_quaternion(b)) @ np.array(dcm_from_quaternion(a)), atol=1e-14)
