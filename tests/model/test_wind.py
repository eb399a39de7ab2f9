"""Wind models: gusts by hand, Dryden statistics against the MIL-F-8785C model, the kernel's sum."""

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov

from quadawc.model.wind import (
    ONE_MINUS_COSINE,
    SAMPLED,
    ConstantWind,
    DrydenTurbulence,
    OneMinusCosineGust,
    RectangularGust,
    _first_order_filter,
    _second_order_filter,
    encode_wind,
    tabulate_wind,
    wind_force,
)

FT = 0.3048


def force_at(models, times, duration_s=15.0):
    table, series = encode_wind(models, duration_s)
    out = np.zeros(3)
    return np.array([wind_force(float(t), table, series, out).copy() for t in times])


# ---------------------------------------------------------------- 1-cosine gust


def test_one_minus_cosine_shape_by_hand():
    gust = OneMinusCosineGust(3.0, direction=(0.0, 3.0, 4.0), start_s=1.0, duration_s=2.0)
    unit = np.array([0.0, 0.6, 0.8])
    # (t, fraction of the peak): zero before, 1/2 at a quarter, 3/4 at a third, peak at the middle, zero at the end.
    expected = [(-1.0, 0.0), (0.999, 0.0), (1.0, 0.0), (1.5, 0.5), (1.0 + 2.0 / 3.0, 0.75), (2.0, 1.0),
                (2.5, 0.5), (3.0, 0.0), (3.5, 0.0), (100.0, 0.0)]
    forces = force_at([gust], [t for t, _ in expected])
    np.testing.assert_allclose(forces, [3.0 * f * unit for _, f in expected], atol=1e-12)
    assert gust.peak_s == 2.0 and gust.end_s == 3.0 and gust.total_duration_s == 2.0
    # Smooth: the force just after the start is (F/2)(2 pi dt / T)^2 / 2 to first order.
    small = force_at([gust], [1.0 + 1e-3])[0, 1]
    assert small == pytest.approx(3.0 * 0.6 * (math.pi * 1e-3 / 2.0) ** 2, rel=1e-5)


def test_one_minus_cosine_length_and_airspeed_equal_a_duration():
    by_length = OneMinusCosineGust(2.0, start_s=0.5, length_m=10.0, airspeed_m_s=4.0)
    by_duration = OneMinusCosineGust(2.0, start_s=0.5, duration_s=2.5)
    assert by_length.total_duration_s == 2.5 and by_length.end_s == 3.0
    row_length, series = by_length.encode()
    assert series is None
    np.testing.assert_array_equal(row_length, by_duration.encode()[0])
    np.testing.assert_array_equal(row_length, [ONE_MINUS_COSINE, 0.0, 2.0, 0.0, 0.5, 3.0, 0.0, 0.0])
    times = np.linspace(0.0, 4.0, 41)
    np.testing.assert_array_equal(force_at([by_length], times), force_at([by_duration], times))
    # MIL-F-8785C's rise (v_m / 2)(1 - cos(pi x / d_m)) over d_m = length_m / 2, x = V (t - start).
    x = 4.0 * (times - 0.5)
    rise = (x >= 0) & (x <= 5.0)
    np.testing.assert_allclose(force_at([by_length], times)[rise, 1], (1 - np.cos(np.pi * x[rise] / 5.0)), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(magnitude_n=-1.0, duration_s=1.0), "magnitude_n"),
        (dict(magnitude_n=True, duration_s=1.0), "magnitude_n"),
        (dict(magnitude_n=float("nan"), duration_s=1.0), "magnitude_n"),
        (dict(magnitude_n=1.0, duration_s=1.0, direction=(0, 0, 0)), "direction"),
        (dict(magnitude_n=1.0, duration_s=1.0, direction=(1, 0)), "direction"),
        (dict(magnitude_n=1.0, duration_s=1.0, start_s=float("inf")), "start_s"),
        (dict(magnitude_n=1.0), "duration_s, length_m"),
        (dict(magnitude_n=1.0, duration_s=1.0, length_m=2.0, airspeed_m_s=1.0), "duration_s, length_m"),
        (dict(magnitude_n=1.0, duration_s=0.0), "duration_s"),
        (dict(magnitude_n=1.0, duration_s="2"), "duration_s"),
        (dict(magnitude_n=1.0, duration_s=1.0, airspeed_m_s=2.0), "airspeed_m_s"),
        (dict(magnitude_n=1.0, length_m=-3.0, airspeed_m_s=2.0), "length_m"),
        (dict(magnitude_n=1.0, length_m=3.0), "airspeed_m_s"),
        (dict(magnitude_n=1.0, length_m=3.0, airspeed_m_s=0.0), "airspeed_m_s"),
    ],
)
def test_one_minus_cosine_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError) as error:
        OneMinusCosineGust(**kwargs)
    assert str(error.value).startswith(field + ":")


def test_constant_and_rectangular_by_hand():
    models = [ConstantWind((0.5, -0.25, 1.0)), RectangularGust(2.0, direction=(0, 0, -2), start_s=1.0, end_s=3.0)]
    forces = force_at(models, [0.0, 1.0, 2.999, 3.0])
    np.testing.assert_allclose(forces, [[0.5, -0.25, 1.0], [0.5, -0.25, -1.0], [0.5, -0.25, -1.0], [0.5, -0.25, 1.0]])


# ---------------------------------------------------------------- Dryden: parameters and discretisation


def test_dryden_low_altitude_parameters_by_hand():
    # h = 100 ft, W20 = 30 kt (moderate): L_w = 100 ft, L_u = L_v = 100 / 0.2593^1.2 ft,
    # sigma_w = 3 kt, sigma_u = sigma_v = sigma_w / 0.2593^0.4.
    knot = 1852.0 / 3600.0
    model = DrydenTurbulence(altitude_m=100 * FT, wind_speed_20ft_m_s=30 * knot)
    length_u = 100 / 0.2593**1.2 * FT
    np.testing.assert_allclose(model.length_scales_m, (length_u, length_u, 100 * FT), rtol=1e-12)
    np.testing.assert_allclose(model.sigma_m_s, (3 * knot / 0.2593**0.4,) * 2 + (3 * knot,), rtol=1e-12)
    assert model.length_scales_m[0] == pytest.approx(154.0, abs=0.1)  # 505.2 ft
    explicit = DrydenTurbulence(altitude_m=2.0, intensities_m_s=(1.0, 2.0, 3.0))
    assert explicit.sigma_m_s == (1.0, 2.0, 3.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(altitude_m=-1.0), "altitude_m"),
        (dict(altitude_m=0.0), "altitude_m"),
        (dict(altitude_m=400.0), "altitude_m"),
        (dict(altitude_m="2"), "altitude_m"),
        (dict(wind_speed_20ft_m_s=None), "wind_speed_20ft_m_s, intensities_m_s"),
        (dict(intensities_m_s=(1.0, 1.0, 1.0)), "wind_speed_20ft_m_s, intensities_m_s"),
        (dict(wind_speed_20ft_m_s=-1.0), "wind_speed_20ft_m_s"),
        (dict(wind_speed_20ft_m_s=None, intensities_m_s=(1.0, 1.0)), "intensities_m_s"),
        (dict(wind_speed_20ft_m_s=None, intensities_m_s=(1.0, -1.0, 1.0)), "intensities_m_s"),
        (dict(wind_speed_20ft_m_s=None, intensities_m_s=3.0), "intensities_m_s"),
        (dict(airspeed_m_s=0.0), "airspeed_m_s"),
        (dict(airspeed_m_s=float("nan")), "airspeed_m_s"),
        (dict(heading_rad=float("inf")), "heading_rad"),
        (dict(force_per_velocity_n_s_m=-0.1), "force_per_velocity_n_s_m"),
        (dict(seed=1.5), "seed"),
        (dict(seed=True), "seed"),
        (dict(seed="1"), "seed"),
        (dict(seed=-1), "seed"),
        (dict(sample_rate_hz=0.0), "sample_rate_hz"),
    ],
)
def test_dryden_errors_name_the_field(kwargs, field):
    kwargs = {"wind_speed_20ft_m_s": 7.7, **kwargs}
    with pytest.raises(ValueError) as error:
        DrydenTurbulence(**kwargs)
    assert str(error.value).startswith(field + ":")


def test_dryden_encode_rejects_a_negative_duration():
    with pytest.raises(ValueError, match="^duration_s:"):
        DrydenTurbulence(wind_speed_20ft_m_s=7.7).encode(-1.0)


def dryden_correlation(axis, lag_s, length_m, airspeed_m_s):
    """MIL-F-8785C autocorrelation / sigma^2: exp(-x/L) for u, (1 - x/(2L)) exp(-x/L) for v, w (x = V tau)."""
    x = np.abs(lag_s) * airspeed_m_s / length_m
    return np.exp(-x) if axis == 0 else (1 - x / 2) * np.exp(-x)


@pytest.mark.parametrize("pole, step", [(0.05, 0.01), (2.0, 0.01), (0.5, 1.7), (1e-4, 1e-3)])
def test_discretisation_is_exact(pole, step):
    """Van Loan's integral by matrix exponentials and the Lyapunov equation, against the closed forms."""
    sigma = 1.3
    for axis, filt in ((0, _first_order_filter), (1, _second_order_filter)):
        transition, gain, initial, output = (np.array(m, float) for m in filt(pole, sigma, step))
        if axis == 0:
            a, b = np.array([[-pole]]), np.array([[sigma * math.sqrt(2 * pole)]])
        else:
            a, b = np.array([[-pole, 1.0], [0.0, -pole]]), np.array([[0.0], [sigma * math.sqrt(pole)]])
        n = len(a)
        block = expm(np.block([[-a, b @ b.T], [np.zeros((n, n)), a.T]]) * step)
        phi = block[n:, n:].T
        added = phi @ block[:n, n:]
        np.testing.assert_allclose(transition, phi, rtol=1e-12, atol=0)
        np.testing.assert_allclose(gain @ gain.T, added, rtol=1e-9, atol=1e-12 * np.abs(added).max())
        stationary = initial @ initial.T
        np.testing.assert_allclose(stationary, solve_continuous_lyapunov(a, -b @ b.T), rtol=1e-9)
        np.testing.assert_allclose(transition @ stationary @ transition.T + gain @ gain.T, stationary, rtol=1e-9)
        # Covariance of the output at lags k steps: C A^k P C' = sigma^2 rho(k step).
        lags = np.arange(0, 40)
        covariance = [output @ np.linalg.matrix_power(transition, int(k)) @ stationary @ output for k in lags]
        np.testing.assert_allclose(covariance, sigma**2 * dryden_correlation(axis, lags * step, 1.0, pole),
                                   rtol=1e-9, atol=1e-12)


# ---------------------------------------------------------------- Dryden: sample statistics


def bartlett_std(rho, n, k):
    """Standard error of the sample autocorrelation at lag k from n samples (Bartlett's formula).

    ``rho`` holds the model autocorrelation at lags 0..M, with rho ~ 0 beyond M:
    Var r_k = (1/n) sum_s [rho_s^2 + rho_(s+k) rho_(s-k) - 4 rho_k rho_s rho_(s-k) + 2 rho_k^2 rho_s^2].
    """
    s = np.arange(-(len(rho) - 1), len(rho))

    def at(lag):
        lag = np.abs(lag)
        return np.where(lag < len(rho), rho[np.minimum(lag, len(rho) - 1)], 0.0)

    terms = at(s) ** 2 + at(s + k) * at(s - k) - 4 * rho[k] * at(s) * at(s - k) + 2 * rho[k] ** 2 * at(s) ** 2
    return math.sqrt(max(terms.sum(), 0.0) / n)


def hand_parameters(model):
    """(L_u, L_v, L_w) (m) and (sigma_u, sigma_v, sigma_w) (m/s) by the low-altitude formulas, h in ft."""
    h = model.altitude_m / FT
    length = h / (0.177 + 0.000823 * h) ** 1.2 * FT
    sigma_w = 0.1 * model.wind_speed_20ft_m_s
    sigma = sigma_w / (0.177 + 0.000823 * h) ** 0.4
    return (length, length, h * FT), (sigma, sigma, sigma_w)


def check_statistics(model, duration_s, lags_s):
    """Mean, variance and autocorrelation of u, v, w within 4 standard errors of the model's."""
    times, velocity = model.velocity_samples(duration_s)
    step, n = model.sample_step_s, len(times)
    assert times[1] - times[0] == pytest.approx(step) and times[-1] >= duration_s
    report, rhos = {}, {}
    for axis in range(3):
        x = velocity[:, axis]
        length, sigma = hand_parameters(model)[0][axis], hand_parameters(model)[1][axis]
        tau_c = length / model.airspeed_m_s
        # Effective independent samples of the variance: Var(s^2)/sigma^4 = (2/T) int rho^2,
        # int over all lags of rho^2 = tau_c (u) and 5 tau_c / 8 (v, w).
        integral_rho2 = tau_c if axis == 0 else 5 * tau_c / 8
        integral_rho = 2 * tau_c if axis == 0 else tau_c
        variance_se = sigma**2 * math.sqrt(2 * integral_rho2 / (n * step))
        mean_se = sigma * math.sqrt(integral_rho / (n * step))
        assert abs(x.mean()) < 4 * mean_se, (axis, x.mean(), mean_se)
        variance = np.mean(x * x)  # the process has zero mean
        assert abs(variance - sigma**2) < 4 * variance_se, (axis, variance, sigma**2, variance_se)
        model_rho = dryden_correlation(axis, np.arange(0, int(30 * tau_c / step)) * step, length, model.airspeed_m_s)
        rhos[axis] = model_rho
        for lag in lags_s[axis]:
            k = int(round(lag / step))
            estimate = np.mean(x[:-k] * x[k:]) / variance
            standard_error = bartlett_std(model_rho, n, k)
            assert abs(estimate - model_rho[k]) < 4 * standard_error, (axis, lag, estimate, model_rho[k])
        report[axis] = (variance / sigma**2, variance_se / sigma**2)
    # The three components are independent: their cross-correlation at lag 0 is zero within its
    # standard error sqrt((1/n) sum_s rho_a(s) rho_b(s)).
    corr = np.corrcoef(velocity.T)
    for a, b in ((0, 1), (0, 2), (1, 2)):
        m = min(len(rhos[a]), len(rhos[b]))
        standard_error = math.sqrt((2 * np.sum(rhos[a][:m] * rhos[b][:m]) - 1) / n)
        assert abs(corr[a, b]) < 4 * standard_error, (a, b, corr[a, b], standard_error)
    return report


# L_u = L_v = 15.41 m, L_w = 2 m at h = 2 m; at V = 10 m/s the time scales are 1.54 s and 0.2 s.
LIGHT = dict(altitude_m=2.0, wind_speed_20ft_m_s=7.72, airspeed_m_s=10.0, seed=2024)


def test_dryden_statistics_match_the_model_at_100_hz():
    model = DrydenTurbulence(**LIGHT)
    lags = {0: (0.2, 0.75, 1.5, 3.0), 1: (0.2, 0.75, 1.5, 3.0, 4.6), 2: (0.05, 0.1, 0.2, 0.4, 0.6)}
    check_statistics(model, 2000.0, lags)


def test_dryden_statistics_do_not_depend_on_the_sample_rate():
    # At 10 Hz the same model over 20 000 s: the exact discretisation keeps variance and correlation.
    model = DrydenTurbulence(**{**LIGHT, "sample_rate_hz": 10.0, "seed": 7})
    lags = {0: (0.1, 1.5, 3.0), 1: (0.1, 1.5, 4.6), 2: (0.1, 0.2, 0.4)}
    check_statistics(model, 20000.0, lags)


def test_dryden_at_the_defaults_keeps_its_variance_at_hover_airspeed():
    # V = 1 m/s: time scales 15.4 s (u, v) and 2 s (w), so a long record at 20 Hz.
    model = DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=3, sample_rate_hz=20.0)
    lags = {0: (5.0, 15.0), 1: (5.0, 15.0), 2: (0.5, 2.0)}
    check_statistics(model, 20000.0, lags)


# ---------------------------------------------------------------- Dryden: seeds, encoding, heading


def test_dryden_seeds_reproduce_bits():
    a = DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=11).encode(15.0)
    b = DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=11).encode(15.0)
    c = DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=12).encode(15.0)
    assert a[1].tobytes() == b[1].tobytes()
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.any(a[1] == c[1])
    # A longer flight extends the same realisation.
    longer = DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=11).encode(30.0)[1]
    assert longer[: len(a[1])].tobytes() == a[1].tobytes()


def test_dryden_encoding_covers_the_flight_and_converts_to_force():
    model = DrydenTurbulence(wind_speed_20ft_m_s=7.72, heading_rad=math.pi / 2, force_per_velocity_n_s_m=0.5,
                             sample_rate_hz=50.0, seed=5)
    row, series = model.encode(15.0)
    assert row[0] == SAMPLED and row[3] == 0.02 and row[4] == 0.0
    assert int(row[2]) == len(series) == 15 * 50 + 2  # samples at 0, 0.02, ..., 15.02 s
    _, velocity = model.velocity_samples(15.0)
    # Heading pi/2: u along j, v along -i, w along k (down).
    np.testing.assert_allclose(series, 0.5 * np.column_stack([-velocity[:, 1], velocity[:, 0], velocity[:, 2]]),
                               atol=1e-15)
    zero = DrydenTurbulence(wind_speed_20ft_m_s=0.0).encode(2.0)[1]
    assert np.all(zero == 0.0)


def test_models_combine_in_the_kernel_as_the_sum():
    duration = 15.0
    turbulence = [DrydenTurbulence(wind_speed_20ft_m_s=7.72, seed=1),
                  DrydenTurbulence(altitude_m=10.0, wind_speed_20ft_m_s=15.4, heading_rad=0.7, seed=2,
                                   sample_rate_hz=37.0)]
    paper_gust = RectangularGust(2.0, direction=(0.0, 1.0, 0.0), start_s=1.0, end_s=3.0)
    cosine = OneMinusCosineGust(1.5, direction=(1.0, 0.0, 0.0), start_s=4.0, duration_s=3.0)
    steady = ConstantWind((0.2, -0.1, 0.05))
    models = [turbulence[0], paper_gust, steady, turbulence[1], cosine]
    table, series = encode_wind(models, duration)
    assert table.shape == (5, 8) and table[3, 1] == table[0, 2]  # the second series follows the first

    rng = np.random.default_rng(0)
    times = np.concatenate([rng.uniform(-0.5, duration + 0.5, 200), [0.0, 1.0, 3.0, 4.0, 5.5, 7.0, duration]])
    out = np.zeros(3)
    kernel = np.array([wind_force(float(t), table, series, out).copy() for t in times])

    expected = np.zeros((len(times), 3))
    for model in turbulence:
        sample_times, velocity = model.velocity_samples(duration)
        force = model.force_per_velocity_n_s_m * velocity @ model.rotation().T
        for i in range(3):
            expected[:, i] += np.interp(times, sample_times, force[:, i])  # holds the end values
    expected[:, 1] += np.where((times >= 1.0) & (times < 3.0), 2.0, 0.0)
    phase = np.clip((times - 4.0) / 3.0, 0.0, 1.0)
    expected[:, 0] += 1.5 * 0.5 * (1 - np.cos(2 * np.pi * phase))
    expected += [0.2, -0.1, 0.05]
    np.testing.assert_allclose(kernel, expected, rtol=1e-12, atol=1e-12)


def test_tabulated_blocks_equal_wind_force_at_every_integration_time():
    """The closed loop reads its wind from blocks (tabulate_wind): the same numbers as wind_force.

    To rounding: the compiler fuses multiply-adds (fastmath "contract") differently in the
    two compiled callers of the same code.
    """
    models = [DrydenTurbulence(altitude_m=10.0, wind_speed_20ft_m_s=15.4, seed=4, sample_rate_hz=50.0),
              RectangularGust(2.0, direction=(0.0, 1.0, 0.0), start_s=0.011, end_s=0.02),
              OneMinusCosineGust(1.5, direction=(1.0, 0.0, 1.0), start_s=0.005, duration_s=0.03),
              ConstantWind((0.2, -0.1, 0.05))]
    table, series = encode_wind(models, 1.0)
    step, substeps, first = 0.001, 3, 7
    block = tabulate_wind(first, step, substeps, table, series, np.full((40 * substeps, 3), np.nan))
    out = np.zeros(3)
    for r in range(block.shape[0]):
        time = (first + r // substeps) * step + (r % substeps) * (step / substeps)
        np.testing.assert_allclose(block[r], wind_force(time, table, series, out), rtol=1e-14, atol=1e-15)
    assert np.any(block[:, 1] != block[0, 1])  # the gusts switch on and off within the block
    # No wind: zeros.
    empty, no_series = encode_wind([], 1.0)
    assert not tabulate_wind(0, step, 1, empty, no_series, np.full((5, 3), np.nan)).any()
