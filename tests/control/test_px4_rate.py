"""PX4's rate PID and its saturation freeze (quadawc.control.px4.rate).

Reference values: PX4's own unit test, PX4/PX4-Autopilot ``src/lib/rate_control/rate_control_test.cpp``
(commit 1bbd11683f715ebce43c377e0c8628d783ba5b04; ``AllZeroCase``, its only case). The
rest are by hand from ``RateControl::updateIntegral`` and ``MulticopterRateControl::Run``:
with the allocator's saturation flags set, the integral does not grow in the saturated
direction but does in the other; the I-gain reduction at large errors; the limit.
"""

import math

import pytest

from quadawc.control.px4.params import Px4Parameters
from quadawc.control.px4.rate import (
    RATE_ERROR_I_REDUCTION,
    rate_control_params,
    rate_control_update,
    saturation_flags,
)

ZERO = (0.0, 0.0, 0.0)
NONE = (False, False, False)
PX4 = Px4Parameters().rate_params()


def step(rate_setpoint, integral=ZERO, positive=NONE, negative=NONE, params=PX4, dt=0.01, rate=ZERO, landed=False):
    return rate_control_update(rate, rate_setpoint, ZERO, integral, params, positive, negative, dt, landed)


def test_all_zero_case():
    params = rate_control_params(ZERO, ZERO, ZERO, ZERO, ZERO, ZERO)
    torque, integral, frozen = rate_control_update(ZERO, ZERO, ZERO, ZERO, params, NONE, NONE, 0.0, False)
    assert torque == ZERO and integral == ZERO and frozen == NONE


def test_pid_with_previous_integral_and_k_scaling():
    params = rate_control_params((2.0, 1.0, 1.0), (0.15, 0.15, 0.2), (0.2, 0.2, 0.1), (0.003, 0.003, 0.0),
                                 (0.1, 0.0, 0.0), (0.3, 0.3, 0.3))
    torque, integral, _ = rate_control_update((0.1, 0.0, 0.0), (0.5, -0.2, 0.1), (1.0, 2.0, 3.0), (0.05, 0.0, 0.0),
                                              params, NONE, NONE, 0.01, False)
    # torque uses the integral of the previous step; P, I, D scaled by K, FF not
    assert torque[0] == pytest.approx(2 * 0.15 * 0.4 + 0.05 - 2 * 0.003 * 1.0 + 0.1 * 0.5)
    assert torque[1] == pytest.approx(0.15 * -0.2 - 0.003 * 2.0)
    factor = 1.0 - (0.4 / RATE_ERROR_I_REDUCTION) ** 2
    assert integral[0] == pytest.approx(0.05 + factor * 2 * 0.2 * 0.4 * 0.01)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_positive_saturation_stops_growth_upwards_not_downwards(axis):
    positive = tuple(i == axis for i in range(3))
    up = tuple(0.5 if i == axis else 0.0 for i in range(3))
    _, integral, frozen = step(up, positive=positive)
    assert integral == ZERO and frozen == positive
    down = tuple(-v for v in up)
    _, integral, frozen = step(down, positive=positive)
    assert integral[axis] < 0.0 and frozen == NONE
    # the other axes are untouched by this axis' flag
    _, integral, _ = step((0.5, 0.5, 0.5), positive=positive)
    assert all(integral[i] > 0.0 for i in range(3) if i != axis) and integral[axis] == 0.0


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_negative_saturation_stops_growth_downwards_not_upwards(axis):
    negative = tuple(i == axis for i in range(3))
    down = tuple(-0.5 if i == axis else 0.0 for i in range(3))
    start = tuple(0.1 if i == axis else 0.0 for i in range(3))
    _, integral, frozen = step(down, integral=start, negative=negative)
    assert integral == start and frozen == negative
    _, integral, frozen = step(tuple(-v for v in down), integral=start, negative=negative)
    assert integral[axis] > start[axis] and frozen == NONE


def test_both_flags_freeze_the_axis():
    both = (True, False, False)
    for sign in (1.0, -1.0):
        _, integral, _ = step((sign, 0.0, 0.0), integral=(0.1, 0.0, 0.0), positive=both, negative=both)
        assert integral[0] == 0.1


def test_without_flags_the_integral_winds_up_to_its_limit():
    integral = ZERO
    for _ in range(2000):
        _, integral, _ = step((1.0, 1.0, 1.0), integral=integral, dt=0.02)
    assert integral == (0.3, 0.3, 0.3)  # MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM


def test_i_gain_vanishes_at_400_degrees_per_second_of_error():
    _, integral, _ = step((RATE_ERROR_I_REDUCTION, 0.0, 0.0))
    assert integral[0] == 0.0
    _, integral, _ = step((2.0 * RATE_ERROR_I_REDUCTION, 0.0, 0.0))
    assert integral[0] == 0.0
    _, integral, _ = step((0.5 * RATE_ERROR_I_REDUCTION, 0.0, 0.0))
    assert integral[0] == pytest.approx(0.75 * 0.2 * 0.5 * RATE_ERROR_I_REDUCTION * 0.01)


def test_landed_does_not_integrate_and_a_nan_is_not_propagated():
    torque, integral, _ = step((1.0, 0.0, 0.0), integral=(0.1, 0.0, 0.0), landed=True)
    assert integral == (0.1, 0.0, 0.0) and torque[0] == pytest.approx(0.15 + 0.1)
    _, integral, _ = step((math.nan, 0.0, 0.0), integral=(0.1, 0.0, 0.0))
    assert integral[0] == 0.1


def test_saturation_flags_from_unallocated_torque():
    # MulticopterRateControl::Run: positive above FLT_EPSILON, negative below -FLT_EPSILON, only when
    # the torque setpoint was not achieved (squared norm of the unallocated torque >= 1e-6).
    assert saturation_flags((0.01, -0.01, 0.0)) == ((True, False, False), (False, True, False))
    assert saturation_flags((5e-4, -5e-4, 0.0)) == ((False, False, False), (False, False, False))
    assert saturation_flags((1e-3, 1e-9, -1e-9)) == ((True, False, False), (False, False, False))
