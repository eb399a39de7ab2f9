"""Flights in SIMD lanes (quadawc._lanes, quadawc.sim.lanes): each lane equals its flight alone, bit for bit.

The references are the scalar instructions and the single-flight kernel, which the lanes
must reproduce exactly: every comparison here is of the floats' bits, not within a tolerance.
"""

import dataclasses
import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import ConstantWind, DrydenTurbulence, OneMinusCosineGust, RectangularGust, Sphere, Vehicle, simulate_batch
from quadawc.model.integrate import shifted_sin_cos
from quadawc.model.saturation import saturate
from quadawc.scenario.paper import paper
from quadawc.scenario.random_worlds import forest
from quadawc.sim.kernel import run_kernel
from quadawc.sim.lanes import WIDTH, fly_group, lane_key
from quadawc.sim.layout import N_METRICS
from quadawc.sim.pack import pack

pytestmark = pytest.mark.skipif(numba.config.DISABLE_JIT, reason="lanes exist only compiled")

from quadawc._lanes import from_scalars, lane, view, where  # noqa: E402

J = {"error_model": "numpy"}
SPECIAL = [0.0, -0.0, 1.0, -1.5, 1e-310, -1e308, 3.0e300, math.inf, -math.inf, math.nan, 0.1, -7.25]


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64)


@numba.njit(**J)
def _scalar_ops(a, b, out):
    for i in range(a.shape[0]):
        x, y = a[i], b[i]
        out[0, i] = x + y
        out[1, i] = x - y
        out[2, i] = x * y
        out[3, i] = x / y
        out[4, i] = -x
        out[5, i] = abs(x)
        out[6, i] = math.sqrt(x)
        out[7, i] = min(x, y)
        out[8, i] = max(x, y)
        out[9, i] = 2.0 * x - 1
        out[10, i] = x ** 2 + y ** 3
        out[11, i] = math.atan(x)
        out[12, i] = math.sin(x) + math.cos(y)
        out[13, i] = math.atan2(x, y)
        out[14, i] = saturate(x, -1.0, 2.0)
        out[15, i] = 1.0 if x < y else 0.0
        out[16, i] = 1.0 if x != y else 0.0
        out[17, i] = 1.0 if math.isfinite(x) else 0.0
        out[18, i] = 1.0 if math.isnan(x) else 0.0
        out[19, i] = 1.0 if math.isinf(x) else 0.0
        out[20, i] = y if x >= y else x


@numba.njit(**J)
def _lane_ops(a, b, out):
    x, y = view(a)[0], view(b)[0]  # a, b of shape (1, WIDTH)
    o = view(out)
    o[0] = x + y
    o[1] = x - y
    o[2] = x * y
    o[3] = x / y
    o[4] = -x
    o[5] = abs(x)
    o[6] = math.sqrt(x)
    o[7] = min(x, y)
    o[8] = max(x, y)
    o[9] = 2.0 * x - 1
    o[10] = x ** 2 + y ** 3
    o[11] = math.atan(x)
    o[12] = math.sin(x) + math.cos(y)
    o[13] = math.atan2(x, y)
    o[14] = saturate(x, -1.0, 2.0)
    o[15] = where(x < y, 1.0, 0.0)
    o[16] = where(x != y, 1.0, 0.0)
    o[17] = where(math.isfinite(x), 1.0, 0.0)
    o[18] = where(math.isnan(x), 1.0, 0.0)
    o[19] = where(math.isinf(x), 1.0, 0.0)
    o[20] = where(x >= y, y, x)


def _check_ops(a, b):
    scalar = np.empty((21, WIDTH))
    _scalar_ops(a, b, scalar)
    lanes = np.empty((21, WIDTH))
    _lane_ops(a.reshape(1, WIDTH).copy(), b.reshape(1, WIDTH).copy(), lanes)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(bits(lanes), bits(scalar))


def test_lane_operations_round_as_the_scalar_instructions_on_special_values():
    values = np.array(SPECIAL)
    for shift in range(len(values)):
        a = np.roll(values, shift)[:WIDTH].copy()
        b = np.roll(values[::-1], 2 * shift)[:WIDTH].copy()
        _check_ops(a, b)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=2 * WIDTH, max_size=2 * WIDTH))
def test_lane_operations_round_as_the_scalar_instructions(values):
    _check_ops(np.array(values[:WIDTH]), np.array(values[WIDTH:]))


@numba.njit(**J)
def _shifted_scalar(s, c, d, out):
    for i in range(d.shape[0]):
        out[0, i], out[1, i] = shifted_sin_cos(s[i], c[i], d[i])


@numba.njit(**J)
def _shifted_lanes(s, c, d, out):
    o = view(out)
    o[0], o[1] = shifted_sin_cos(view(s)[0], view(c)[0], view(d)[0])


def test_the_integrator_sine_shift_takes_each_lane_s_branch_as_the_scalar_function():
    # One lane per branch: the short series, the long one, libm (|d| >= 1/16) and NaN.
    d = np.array([1e-3, 0.03, 0.5, math.nan])
    s, c = np.sin([0.3, -1.0, 2.0, 0.1]), np.cos([0.3, -1.0, 2.0, 0.1])
    scalar, lanes = np.empty((2, WIDTH)), np.empty((2, WIDTH))
    _shifted_scalar(s, c, d, scalar)
    _shifted_lanes(s.reshape(1, -1).copy(), c.reshape(1, -1).copy(), d.reshape(1, -1).copy(), lanes)
    np.testing.assert_array_equal(bits(lanes), bits(scalar))
    # And the shift is the sine and cosine of the sum (an independent reference: libm at a + d).
    angles = np.array([0.3, -1.0, 2.0])
    np.testing.assert_allclose(lanes[0, :3], np.sin(angles + d[:3]), rtol=0, atol=4e-16)
    np.testing.assert_allclose(lanes[1, :3], np.cos(angles + d[:3]), rtol=0, atol=4e-16)
    assert np.isnan(lanes[0, 3]) and np.isnan(lanes[1, 3])


@numba.njit(**J)
def _extract(a, out):
    x = from_scalars(a[0], a[1], a[2], a[3])
    for i in range(4):
        out[i] = lane(x, i)


def test_lanes_hold_their_values_in_order():
    out = np.empty(WIDTH)
    _extract(np.array([1.0, 2.0, 3.0, 4.0]), out)
    assert out.tolist() == [1.0, 2.0, 3.0, 4.0]


def _alone(packed):
    metrics = np.empty(N_METRICS)
    run_kernel(*packed, np.empty((0, 87)), metrics)
    return metrics


def _assert_lanes_equal_alone(scenarios):
    packed = [pack(s) for s in scenarios]
    keys = {lane_key(s, p, False) for s, p in zip(scenarios, packed)}
    assert len(keys) == 1 and None not in keys
    lanes = fly_group(packed)
    for i, p in enumerate(packed):
        np.testing.assert_array_equal(bits(lanes[i]), bits(_alone(p)), err_msg=f"lane {i}: {scenarios[i].name}")
    return lanes


@pytest.mark.parametrize("case", [1, 2, 3])
def test_the_paper_s_cases_in_lanes_equal_the_flights_alone(case):
    base = paper(case, duration_s=8.0)
    r = dataclasses.replace
    # Four different flights: starts, a stronger gust, a world of its own, sensor noise.
    scenarios = [
        base,
        r(base, start_m=(-0.2, 1.9, 3.0)),
        r(base, wind=(RectangularGust(3.0, (0.0, 1.0, 0.0), 1.0, 2.5),)),
        r(base, obstacles=forest(base.start_m, base.destination_m, seed=4, count=6)),
    ]
    noisy = r(base.sensor, range_noise_std_m=0.02)
    scenarios = [r(s, sensor=r(noisy, seed=i)) for i, s in enumerate(scenarios)]  # and each sensor's own noise
    lanes = _assert_lanes_equal_alone(scenarios)
    assert len({tuple(row) for row in lanes}) == WIDTH  # four different flights, not one flown four times


def test_flights_that_end_at_different_times_leave_their_lanes_as_alone():
    base = paper(2, duration_s=6.0)
    r = dataclasses.replace
    scenarios = [
        base,  # times out at 6 s
        r(base, obstacles=base.obstacles + (Sphere((1.0, 1.5, 2.4), 0.3),)),  # a sphere in the way: tips over
        r(base, wind=(ConstantWind((0.0, 0.0, 1e308)),)),  # diverges at once
        r(base, start_m=(3.9, 0.1, 1.1)),  # starts next to the goal
    ]
    lanes = _assert_lanes_equal_alone(scenarios)
    assert len(set(lanes[:, 0])) == WIDTH  # four different terminations
    assert len(set(lanes[:, 1])) == WIDTH  # at four different times


@pytest.mark.parametrize("rates_hz", [(20.0, 100.0), (8.0, 125.0), (0.5, 100.0)])
def test_a_lane_whose_flight_ends_takes_the_next_and_every_flight_equals_its_flight_alone(rates_hz):
    # Twelve flights in four lanes: flights end at different steps (one at once, most between
    # two of the wind's blocks of 256 steps), and the next takes the lane, mid-block, with its
    # own step count, wind, seed, first step, and scans and guidance at its own steps: at the
    # paper's rates (periods of 50 and 10 steps) in step with the other lanes, at periods of
    # 125 and 8 steps (1000 in common) or 2000 and 10 at the next step, out of step.
    r = dataclasses.replace
    base = paper(2, duration_s=4.0)
    base = r(base, sensor=r(base.sensor, rate_hz=rates_hz[0]), guidance=r(base.guidance, rate_hz=rates_hz[1]))
    turbulence = DrydenTurbulence(intensities_m_s=(1.5, 1.5, 1.0), seed=3)
    scenarios = [
        r(base, start_m=(3.9, 0.1, 1.1)),  # next to the goal: reached within a few steps
        r(base, wind=(ConstantWind((0.0, 0.0, 1e308)),)),  # diverges at once
        base,  # times out at 4 s
        r(base, wind=(turbulence,)),  # sampled wind: tabulated from its own first step
        r(base, wind=(RectangularGust(3.0, (0.0, 1.0, 0.0), 0.5, 1.0), turbulence)),
        r(base, obstacles=base.obstacles + (Sphere((1.0, 1.5, 2.4), 0.3),)),
        r(base, wind=(OneMinusCosineGust(2.0, (1.0, 0.0, 0.0), 0.2, 1.0),)),
        r(base, start_m=(-0.2, 1.9, 3.0)),
    ]
    # Strong gusts that start at five times push the vehicle into an obstacle at five times.
    scenarios[4:4] = [r(base, wind=(RectangularGust(40.0, (0.0, 1.0, 0.0), t0, t0 + 0.5),))
                      for t0 in (0.3, 0.77, 1.25, 1.9, 2.6)]
    noisy = r(base.sensor, range_noise_std_m=0.02)
    scenarios = [r(s, sensor=r(noisy, seed=i)) for i, s in enumerate(scenarios)]
    lanes = _assert_lanes_equal_alone(scenarios)
    assert len({row[1] for row in lanes}) >= 9  # flights of many lengths


@pytest.mark.parametrize("strategy", ["dynamic", "paper-static-rate", "px4-airmode1", "betaflight"])
def test_every_strategy_family_flies_in_lanes(strategy):
    base = dataclasses.replace(paper(3, duration_s=4.0), strategy=strategy)
    r = dataclasses.replace
    scenarios = [base, r(base, wind=(OneMinusCosineGust(3.0, (0.0, 1.0, 0.0), 1.0, 1.0),)),
                 r(base, start_m=(-0.3, 2.1, 3.0))]  # three flights: the fourth lane flies a copy
    _assert_lanes_equal_alone(scenarios)


def test_a_batch_flies_in_lanes_what_can_share_them_and_the_rest_alone():
    base = paper(3, duration_s=3.0)
    r = dataclasses.replace
    scenarios = [r(base, name=f"lanes-{i}", start_m=(-0.2 + 0.01 * i, 2.0, 3.0)) for i in range(6)]
    scenarios += [
        r(base, controller="px4"),  # PX4's cascade flies alone
        r(base, vehicle=Vehicle(rotor_layout="hexa-x")),  # so does a hexacopter
        r(base, vehicle=r(base.vehicle, motor_time_constant_s=0.02)),  # and a vehicle with motor lag
        r(paper(2, duration_s=3.0), name="other-key"),
    ]
    scenarios.insert(3, scenarios.pop())  # keys interleaved
    in_lanes = simulate_batch(scenarios, workers=2, chunk_size=7)
    alone = simulate_batch(scenarios, workers=2, lanes=False)
    assert [x.scenario for x in in_lanes] == scenarios
    for x, y in zip(in_lanes, alone):
        assert x.termination is y.termination
        assert x.data.shape == y.data.shape == (0, x.data.shape[1])
        for name, value in y.metrics.items():
            assert bits(x.metrics[name]) == bits(value), (x.scenario.name, name)


def test_what_cannot_fly_in_lanes_says_so():
    base = paper(3, duration_s=1.0)
    r = dataclasses.replace
    assert lane_key(base, pack(base), False) is not None
    assert lane_key(base, pack(base), True) is None  # a time series is logged
    for scenario in (r(base, controller="px4"), r(base, vehicle=Vehicle(rotor_layout="quad-plus")),
                     r(base, vehicle=r(base.vehicle, max_propeller_acceleration_rad_s2=1e4))):
        assert lane_key(scenario, pack(scenario), False) is None, scenario
    # Without saturation (Case 1), motor lag is never flown: it may share lanes.
    lag = r(paper(1, duration_s=1.0), vehicle=r(base.vehicle, motor_time_constant_s=0.02))
    assert lane_key(lag, pack(lag), False) is not None
    # Seeds are each lane's own; the duration is not.
    noisy = r(base, sensor=r(base.sensor, seed=9))
    assert lane_key(noisy, pack(noisy), False) == lane_key(base, pack(base), False)
    longer = r(base, simulation=r(base.simulation, duration_s=2.0))
    assert lane_key(longer, pack(longer), False) != lane_key(base, pack(base), False)
