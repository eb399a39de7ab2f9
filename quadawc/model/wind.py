"""Wind, as an external force on the vehicle in the inertial frame I (N).

The paper models its disturbance as a force (a rectangular gust, Section 4). Each wind
model is a frozen dataclass with ``encode(duration_s) -> (row, series)``: one row
``[kind, p0, ..., p6]`` of the table the compiled kernel evaluates with
:func:`wind_force`, and, for models that are sampled in time (turbulence), an array of
force samples (n, 3) (else None). The force of several models adds up. A new model adds
a dataclass here and, if it is not sampled, a branch in :func:`_analytic_scale`. The
closed loop reads the wind from blocks of steps (:func:`tabulate_wind`).

A sampled row is ``[SAMPLED, first_sample, n_samples, sample_step_s, start_s, 0, 0, 0]``:
the force is interpolated linearly between samples ``first_sample + k`` of the series at
times ``start_s + k * sample_step_s``, and held at the ends.

Models: :class:`ConstantWind`, the paper's :class:`RectangularGust`, a
:class:`OneMinusCosineGust` (analytic in the kernel) and :class:`DrydenTurbulence`
(MIL-F-8785C low-altitude Dryden turbulence, sampled, seeded). ``docs/wind.md`` gives the
formulas, conventions and measured statistics.

References
----------
.. [1] MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, 1980, section 3.7 (atmospheric disturbances).
.. [2] MIL-HDBK-1797, *Flying Qualities of Piloted Aircraft*, 1997 (the Dryden forms with
   lengths 2L; the same spectra).
.. [3] S. Folk, J. Paulos, V. Kumar, "RotorPy: A Python-based multirotor simulator with
   aerodynamics for education and research", 2023 (V = 1 m/s at hover; rotor drag k_d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc.validate import integer, number

__all__ = [
    "ConstantWind",
    "RectangularGust",
    "OneMinusCosineGust",
    "DrydenTurbulence",
    "dryden_low_altitude",
    "CONSTANT",
    "RECTANGULAR",
    "SAMPLED",
    "ONE_MINUS_COSINE",
    "encode_wind",
    "wind_force",
    "tabulate_wind",
]

CONSTANT = 0  #: row [0, Fx, Fy, Fz, 0, 0, 0, 0]
RECTANGULAR = 1  #: row [1, Fx, Fy, Fz, start, end, 0, 0]
SAMPLED = 2  #: row [2, first_sample, n_samples, sample_step, start, 0, 0, 0] into the series
ONE_MINUS_COSINE = 3  #: row [3, Fx, Fy, Fz, start, end, 0, 0]: F (1 - cos(2 pi (t - start) / (end - start))) / 2

FOOT_M = 0.3048  #: one foot (m)
LOW_ALTITUDE_LIMIT_M = 1000.0 * FOOT_M  #: upper end of the low-altitude Dryden form, 1000 ft (m)


def _unit(direction, name: str = "direction") -> tuple[float, float, float]:
    values = tuple(float(v) for v in direction)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name}: expected 3 finite numbers, got {list(direction)}")
    norm = math.sqrt(sum(v * v for v in values))
    if norm == 0:
        raise ValueError(f"{name}: must not be the zero vector")
    return tuple(v / norm for v in values)  # type: ignore[return-value]


@dataclass(frozen=True)
class ConstantWind:
    """A steady force (N, in I) for the whole flight."""

    force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        values = tuple(float(v) for v in self.force_n)
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise ValueError(f"force_n: expected 3 finite numbers, got {list(self.force_n)}")
        object.__setattr__(self, "force_n", values)

    def encode(self, duration_s: float = 0.0):
        return np.array([CONSTANT, *self.force_n, 0.0, 0.0, 0.0, 0.0]), None


@dataclass(frozen=True)
class RectangularGust:
    """The paper's gust: a force of ``magnitude_n`` (N) along ``direction`` (I) for start <= t < end (s)."""

    magnitude_n: float
    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    start_s: float = 1.0
    end_s: float = 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "magnitude_n", number("magnitude_n", self.magnitude_n, minimum=0.0))
        object.__setattr__(self, "direction", _unit(self.direction))
        if not (math.isfinite(self.start_s) and math.isfinite(self.end_s)) or not self.start_s < self.end_s:
            raise ValueError(f"start_s, end_s: expected start_s < end_s, got {self.start_s!r}, {self.end_s!r}")

    def encode(self, duration_s: float = 0.0):
        f = [self.magnitude_n * d for d in self.direction]
        return np.array([RECTANGULAR, *f, self.start_s, self.end_s, 0.0, 0.0]), None


@dataclass(frozen=True)
class OneMinusCosineGust:
    """A "1-cosine" gust of force: it rises from zero to ``magnitude_n`` and falls back to zero.

    The force along ``direction`` (I) is, for ``start_s <= t < start_s + T``,

        F(t) = (F_m / 2) (1 - cos(2 pi (t - start_s) / T)),

    and zero outside; it peaks at ``start_s + T / 2``. ``T`` is the whole gust: give either
    ``duration_s = T`` or ``length_m`` with ``airspeed_m_s`` (``T = length_m / airspeed_m_s``).
    In the terms of MIL-F-8785C [1]_, whose discrete gust
    ``v = (v_m / 2)(1 - cos(pi x / d_m))`` rises over the distance ``d_m`` and then holds
    ``v_m``, this gust is that rise followed by its mirror image: ``d_m = length_m / 2``
    (the "gust gradient" H of CS-25.341 [2]_, whose gust of length 2H has this shape).

    Parameters
    ----------
    magnitude_n : float
        Peak force F_m (N), >= 0.
    direction : tuple of 3 floats
        Direction of the force in I (k down); normalised.
    start_s : float
        Time the gust begins (s).
    duration_s : float, optional
        Whole duration T (s), > 0. Exactly one of ``duration_s`` and ``length_m``.
    length_m : float, optional
        Whole gust length (m), > 0, flown at ``airspeed_m_s``; ``d_m = length_m / 2``.
    airspeed_m_s : float, optional
        Speed through the gust (m/s), > 0; required with ``length_m`` and only with it.

    References
    ----------
    .. [1] MIL-F-8785C, section 3.7 (the discrete gust).
    .. [2] EASA CS-25.341(a), discrete gust design criteria.
    """

    magnitude_n: float
    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    start_s: float = 1.0
    duration_s: float | None = None
    length_m: float | None = None
    airspeed_m_s: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "magnitude_n", number("magnitude_n", self.magnitude_n, minimum=0.0))
        object.__setattr__(self, "direction", _unit(self.direction))
        object.__setattr__(self, "start_s", number("start_s", self.start_s))
        if (self.duration_s is None) == (self.length_m is None):
            raise ValueError(
                "duration_s, length_m: give exactly one (duration_s, or length_m with airspeed_m_s), "
                f"got duration_s={self.duration_s!r}, length_m={self.length_m!r}"
            )
        if self.duration_s is not None:
            object.__setattr__(self, "duration_s", number("duration_s", self.duration_s, minimum=0.0, strict=True))
            if self.airspeed_m_s is not None:
                raise ValueError(f"airspeed_m_s: only with length_m, not with duration_s; got {self.airspeed_m_s!r}")
        else:
            object.__setattr__(self, "length_m", number("length_m", self.length_m, minimum=0.0, strict=True))
            if self.airspeed_m_s is None:
                raise ValueError("airspeed_m_s: required with length_m (the gust lasts length_m / airspeed_m_s)")
            object.__setattr__(self, "airspeed_m_s",
                               number("airspeed_m_s", self.airspeed_m_s, minimum=0.0, strict=True))

    @property
    def total_duration_s(self) -> float:
        """Whole duration T of the gust (s): ``duration_s``, or ``length_m / airspeed_m_s``."""
        return self.duration_s if self.duration_s is not None else self.length_m / self.airspeed_m_s

    @property
    def end_s(self) -> float:
        """Time the gust ends (s)."""
        return self.start_s + self.total_duration_s

    @property
    def peak_s(self) -> float:
        """Time of the peak force (s)."""
        return self.start_s + 0.5 * self.total_duration_s

    def encode(self, duration_s: float = 0.0):
        f = [self.magnitude_n * d for d in self.direction]
        return np.array([ONE_MINUS_COSINE, *f, self.start_s, self.end_s, 0.0, 0.0]), None


def dryden_low_altitude(altitude_m: float, wind_speed_20ft_m_s: float):
    """Scale lengths and intensities of the low-altitude Dryden model (h <= 1000 ft).

    With h in ft: ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``,
    ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``.

    Parameters
    ----------
    altitude_m : float
        Height above ground h (m), 0 < h <= 304.8.
    wind_speed_20ft_m_s : float
        Mean wind speed W20 at 20 ft (6.1 m) (m/s).

    Returns
    -------
    lengths_m : tuple of 3 floats
        (L_u, L_v, L_w) (m).
    sigma_m_s : tuple of 3 floats
        (sigma_u, sigma_v, sigma_w) (m/s).

    References
    ----------
    .. [1] MIL-F-8785C, section 3.7 (low-altitude Dryden model); MIL-HDBK-1797 writes L_u = 2 L_v.
    """
    h_ft = altitude_m / FOOT_M
    factor = 0.177 + 0.000823 * h_ft
    length_u = h_ft / factor**1.2 * FOOT_M
    sigma_w = 0.1 * wind_speed_20ft_m_s
    sigma_u = sigma_w / factor**0.4
    return (length_u, length_u, altitude_m), (sigma_u, sigma_u, sigma_w)


def _decay_moments(rate: float, step: float) -> tuple[float, float, float]:
    """``I_n = int_0^step s^n exp(-rate s) ds`` for n = 0, 1, 2, without cancellation for small rate*step."""
    x = rate * step
    if x < 1.0:
        # Taylor series of exp: I_n = step^(n+1) sum_k (-x)^k / (k! (n + k + 1)); 25 terms reach 1e-25.
        sums = [0.0, 0.0, 0.0]
        term = 1.0
        for k in range(25):
            for n in range(3):
                sums[n] += term / (n + k + 1)
            term *= -x / (k + 1)
        return sums[0] * step, sums[1] * step**2, sums[2] * step**3
    e = math.exp(-x)
    return ((1.0 - e) / rate, (1.0 - e * (1.0 + x)) / rate**2, (2.0 - e * (x * x + 2.0 * x + 2.0)) / rate**3)


def _first_order_filter(pole: float, sigma: float, step: float):
    """Exact discretisation of the longitudinal Dryden filter ``H_u`` (one state).

    ``x' = -a x + noise`` with stationary variance sigma^2 and output ``x``: returns
    (transition, noise gain, initial-state gain, output), each as nested lists (1 state),
    so that ``x_{k+1} = transition x_k + gain e_k`` with e_k ~ N(0, 1) has the continuous
    autocorrelation ``sigma^2 exp(-a |tau|)`` at the sample times, and ``x_0`` is stationary.
    """
    transition = math.exp(-pole * step)
    gain = sigma * math.sqrt(-math.expm1(-2.0 * pole * step))
    return [[transition]], [[gain]], [[sigma]], [1.0]


def _second_order_filter(pole: float, sigma: float, step: float):
    """Exact discretisation of the lateral/vertical Dryden filter (two states).

    ``H(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) s / a) / (1 + s / a)^2`` with ``a = V / L``
    as the chain ``x2' = -a x2 + b w``, ``x1' = -a x1 + x2``, ``y = a (1 - sqrt(3)) x1 +
    sqrt(3) x2`` (w unit white noise; ``b^2 = a sigma^2`` gives Var y = sigma^2). The state
    transition over ``step`` is ``exp(-a step) [[1, step], [0, 1]]``; the covariance it adds
    is ``b^2 int_0^step exp(-2 a s) [[s^2, s], [s, 1]] ds``; its Cholesky factor is the noise
    gain. The stationary covariance ``b^2 [[1/(4a^3), 1/(4a^2)], [1/(4a^2), 1/(2a)]]`` gives
    the initial-state gain. Output autocorrelation: ``sigma^2 (1 - a|tau|/2) exp(-a|tau|)``.
    """
    decay = math.exp(-pole * step)
    transition = [[decay, decay * step], [0.0, decay]]
    i0, i1, i2 = _decay_moments(2.0 * pole, step)
    b = sigma * math.sqrt(pole)
    l11 = math.sqrt(i2)
    l21 = i1 / l11
    l22 = math.sqrt(max(i0 - l21 * l21, 0.0))
    gain = [[b * l11, 0.0], [b * l21, b * l22]]
    initial = [[b / (2.0 * pole**1.5), 0.0], [b / (2.0 * math.sqrt(pole)), b / (2.0 * math.sqrt(pole))]]
    output = [pole * (1.0 - math.sqrt(3.0)), math.sqrt(3.0)]
    return transition, gain, initial, output


def _propagate(transition, gain, initial, output, noise: np.ndarray) -> np.ndarray:
    """Output samples ``y_k = C x_k`` of ``x_{k+1} = A x_k + G e_{k+1}``, ``x_0 = P^(1/2) e_0``.

    ``noise`` is (n, n_states) standard normal; row 0 draws the initial state. The state
    chain is upper triangular (each state is driven by the next one), so each state is a
    first-order recursion, run by :func:`scipy.signal.lfilter` from the last state up.
    """
    from scipy.signal import lfilter

    transition, gain, initial = (np.asarray(m, dtype=float) for m in (transition, gain, initial))
    size = transition.shape[0]
    driven = noise[1:] @ gain.T  # G e_{k+1}
    x0 = initial @ noise[0]
    states = np.empty((noise.shape[0], size))
    for i in range(size - 1, -1, -1):
        forcing = driven[:, i].copy()
        for j in range(i + 1, size):  # coupling to the states below, at the previous step
            forcing += transition[i, j] * states[:-1, j]
        decay = transition[i, i]
        states[0, i] = x0[i]
        states[1:, i] = lfilter([1.0], [1.0, -decay], forcing, zi=[decay * x0[i]])[0]
    return states @ np.asarray(output, dtype=float)


@dataclass(frozen=True)
class DrydenTurbulence:
    """Dryden turbulence, low-altitude form of MIL-F-8785C, as a force on the vehicle (N).

    The turbulent wind velocity (u, v, w) is generated along a path flown at
    ``airspeed_m_s`` through a frozen field (Taylor), in axes u horizontal along the
    heading, v horizontal to its right, w down; it acts on the vehicle as the force
    ``F = force_per_velocity_n_s_m * (u, v, w)`` rotated into I by ``heading_rad``. Scale
    lengths and intensities follow :func:`dryden_low_altitude` (or ``intensities_m_s``);
    the shaping filters are MIL-F-8785C's

        H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s),
        H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2,

    and H_w as H_v with (sigma_w, L_w). They are discretised exactly (zero-mean Gaussian
    samples whose covariances at the sample times equal the continuous model's, for any
    sample rate) and started in their stationary distribution, driven by
    ``numpy.random.default_rng(seed)``. A longer flight extends the same realisation.

    Parameters
    ----------
    altitude_m : float
        Height above ground h (m), 0 < h <= 304.8 (1000 ft). Default 2 m, RotorPy's and
        about the paper's flight height. It sets the scale lengths, and the intensities
        with ``wind_speed_20ft_m_s``.
    wind_speed_20ft_m_s : float, optional
        Mean wind speed at 20 ft, W20 (m/s), >= 0: sigma_w = 0.1 W20. MIL-F-8785C names
        15, 30 and 45 kt (7.7, 15.4, 23.2 m/s) light, moderate and severe. Exactly one of
        this and ``intensities_m_s``.
    intensities_m_s : tuple of 3 floats, optional
        Explicit (sigma_u, sigma_v, sigma_w) (m/s), each >= 0, instead of W20.
    airspeed_m_s : float
        Speed V of the vehicle relative to the frozen field (m/s), > 0; the time scales
        are L / V. The model is singular at V = 0 (hover); the default 1 m/s is RotorPy's.
        A hovering vehicle in a mean wind sees the field pass at the mean wind speed.
    heading_rad : float
        Angle of the u axis from i towards j, about k (rad).
    force_per_velocity_n_s_m : float
        Linear drag c converting wind velocity to force (N s/m), >= 0. Default 0.3: the
        rotor drag of RotorPy's Hummingbird (k_d = 1.19e-4 N s/m per rad/s and rotor)
        times four rotors at the paper vehicle's hover speed 574.7 rad/s is 0.27 N s/m,
        and 0.32 N s/m when scaled with the square root of the hover thrust instead.
    seed : int
        Seed of ``numpy.random.default_rng``, >= 0. Same seed, same bits.
    sample_rate_hz : float
        Sample rate of the force series (Hz), > 0; the kernel interpolates linearly.

    References
    ----------
    .. [1] MIL-F-8785C, section 3.7 (Dryden form, low altitude).
    .. [2] RotorPy, ``rotorpy/wind/dryden_winds.py`` and ``vehicles/hummingbird_params.py``.
    """

    altitude_m: float = 2.0
    wind_speed_20ft_m_s: float | None = None
    intensities_m_s: tuple[float, float, float] | None = None
    airspeed_m_s: float = 1.0
    heading_rad: float = 0.0
    force_per_velocity_n_s_m: float = 0.3
    seed: int = 0
    sample_rate_hz: float = 100.0

    def __post_init__(self) -> None:
        altitude = number("altitude_m", self.altitude_m, minimum=0.0, strict=True)
        if altitude > LOW_ALTITUDE_LIMIT_M:
            raise ValueError(
                f"altitude_m: the low-altitude Dryden form holds up to {LOW_ALTITUDE_LIMIT_M:g} m (1000 ft), "
                f"got {self.altitude_m!r}"
            )
        object.__setattr__(self, "altitude_m", altitude)
        if (self.wind_speed_20ft_m_s is None) == (self.intensities_m_s is None):
            raise ValueError(
                "wind_speed_20ft_m_s, intensities_m_s: give exactly one, "
                f"got wind_speed_20ft_m_s={self.wind_speed_20ft_m_s!r}, intensities_m_s={self.intensities_m_s!r}"
            )
        if self.wind_speed_20ft_m_s is not None:
            object.__setattr__(self, "wind_speed_20ft_m_s",
                               number("wind_speed_20ft_m_s", self.wind_speed_20ft_m_s, minimum=0.0))
        else:
            try:
                values = tuple(self.intensities_m_s)
            except TypeError:
                raise ValueError(f"intensities_m_s: expected 3 numbers, got {self.intensities_m_s!r}") from None
            if len(values) != 3:
                raise ValueError(f"intensities_m_s: expected 3 numbers, got {len(values)}")
            object.__setattr__(self, "intensities_m_s",
                               tuple(number("intensities_m_s", v, minimum=0.0) for v in values))
        object.__setattr__(self, "airspeed_m_s", number("airspeed_m_s", self.airspeed_m_s, minimum=0.0, strict=True))
        object.__setattr__(self, "heading_rad", number("heading_rad", self.heading_rad))
        object.__setattr__(self, "force_per_velocity_n_s_m",
                           number("force_per_velocity_n_s_m", self.force_per_velocity_n_s_m, minimum=0.0))
        object.__setattr__(self, "seed", integer("seed", self.seed, minimum=0))
        object.__setattr__(self, "sample_rate_hz",
                           number("sample_rate_hz", self.sample_rate_hz, minimum=0.0, strict=True))
        # The shaping filters relax at V / L per second; far faster than the samples, their
        # discretisation overflows (exp, and the rate cubed) and they are white noise anyway.
        relaxations = self.airspeed_m_s / min(self.length_scales_m) / self.sample_rate_hz
        if not relaxations <= 1e6:
            raise ValueError(f"altitude_m: the scale length {min(self.length_scales_m):.3g} m at airspeed_m_s "
                             f"{self.airspeed_m_s:g} relaxes {relaxations:.3g} times a sample, more than the 1e+06 "
                             "allowed; a higher altitude_m or a lower airspeed_m_s")

    @property
    def length_scales_m(self) -> tuple[float, float, float]:
        """Scale lengths (L_u, L_v, L_w) (m)."""
        return dryden_low_altitude(self.altitude_m, 0.0)[0]

    @property
    def sigma_m_s(self) -> tuple[float, float, float]:
        """Intensities (sigma_u, sigma_v, sigma_w) (m/s): the standard deviations of u, v, w."""
        if self.intensities_m_s is not None:
            return self.intensities_m_s
        return dryden_low_altitude(self.altitude_m, self.wind_speed_20ft_m_s)[1]

    @property
    def sample_step_s(self) -> float:
        """Time between samples (s)."""
        return 1.0 / self.sample_rate_hz

    def sample_count(self, duration_s: float) -> int:
        """Samples that cover [0, duration_s] and one step more: ``ceil(duration_s f_s) + 2``."""
        duration_s = number("duration_s", duration_s, minimum=0.0)
        return int(math.ceil(duration_s * self.sample_rate_hz - 1e-9)) + 2

    def velocity_samples(self, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Turbulent wind velocity at the sample times, in the turbulence axes (u, v, w).

        Parameters
        ----------
        duration_s : float
            Time to cover (s), >= 0.

        Returns
        -------
        times_s : ndarray, shape (n,)
            ``k / sample_rate_hz`` (s).
        velocity_m_s : ndarray, shape (n, 3)
            (u, v, w) (m/s).
        """
        count = self.sample_count(duration_s)
        step = self.sample_step_s
        noise = np.random.default_rng(self.seed).standard_normal((count, 5))
        velocity = np.empty((count, 3))
        columns = (slice(0, 1), slice(1, 3), slice(3, 5))
        for axis, (length, sigma, cols) in enumerate(zip(self.length_scales_m, self.sigma_m_s, columns)):
            pole = self.airspeed_m_s / length
            filt = _first_order_filter if axis == 0 else _second_order_filter
            velocity[:, axis] = _propagate(*filt(pole, sigma, step), noise[:, cols])
        return np.arange(count) * step, velocity

    def rotation(self) -> np.ndarray:
        """Matrix (3, 3) whose columns are the u, v, w axes in I."""
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def encode(self, duration_s: float = 0.0):
        _, velocity = self.velocity_samples(duration_s)
        force = self.force_per_velocity_n_s_m * velocity @ self.rotation().T
        row = np.array([SAMPLED, 0.0, len(force), self.sample_step_s, 0.0, 0.0, 0.0, 0.0])
        return row, np.ascontiguousarray(force)


def encode_wind(models, duration_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's (n, 8) table and (m, 3) sample series for a sequence of wind models.

    ``duration_s`` is the longest flight the samples must cover (s).
    """
    rows, chunks, used = [], [], 0
    for model in models:
        row, series = model.encode(duration_s)
        row = np.array(row, dtype=float)
        if series is not None:
            series = np.asarray(series, dtype=float).reshape(-1, 3)
            row[1], row[2] = used, len(series)
            chunks.append(series)
            used += len(series)
        rows.append(row)
    table = np.array(rows, dtype=float).reshape(len(rows), 8)
    samples = np.concatenate(chunks) if chunks else np.zeros((0, 3))
    return table, np.ascontiguousarray(samples)


@inline_jit
def _sample_position(time, start, step, count):
    """(k, k + 1 clipped, fraction) of ``time`` (s) in a series of ``count`` samples ``step`` apart from ``start``."""
    position = (time - start) / step
    if position <= 0.0:
        k, fraction = 0, 0.0
    elif position >= count - 1:
        k, fraction = count - 1, 0.0
    else:
        k = int(position)
        fraction = position - k
    return k, min(k + 1, count - 1), fraction


@inline_jit
def _analytic_scale(time, kind, start, end):
    """The factor of the force vector of an analytic model (CONSTANT, RECTANGULAR, ONE_MINUS_COSINE) at ``time``."""
    if kind == CONSTANT:
        return 1.0
    if kind == RECTANGULAR:
        return 1.0 if start <= time < end else 0.0
    if kind == ONE_MINUS_COSINE:
        if start <= time < end:
            return 0.5 * (1.0 - math.cos(2.0 * math.pi * (time - start) / (end - start)))
        return 0.0
    return 0.0


@jit
def wind_force(time, table, series, out):
    """Total wind force at ``time`` (s), in I (N), from the kernel's wind table and samples.

    :func:`tabulate_wind` for one time (``(1 + 0) * time`` is ``time`` exactly).
    """
    tabulate_wind(1, time, 1, table, series, out.reshape((1, 3)))
    return out


@jit
def tabulate_wind(first_step, step, substeps, table, series, out):
    """The wind force at the integration times of a block of control steps, in I (N).

    Row ``j * substeps + sub`` of ``out`` (shape (n * substeps, 3)) receives the force at
    ``(first_step + j) * step + sub * (step / substeps)``, the time of the ``sub``-th
    integration substep of control step ``first_step + j``, exactly as
    :func:`wind_force` gives it. The closed loop tabulates its wind a block at a time:
    one call, instead of one per step whose array arguments cost reference counting.
    """
    sub_h = step / substeps
    for r in range(out.shape[0]):
        for i in range(3):
            out[r, i] = 0.0
    for row in range(table.shape[0]):  # models outside, times inside: no call in the inner loop
        kind = int(table[row, 0])
        for r in range(out.shape[0]):
            time = (first_step + r // substeps) * step + (r % substeps) * sub_h
            if kind == SAMPLED:
                first, count = int(table[row, 1]), int(table[row, 2])
                if count == 0:
                    continue
                k, nxt, fraction = _sample_position(time, table[row, 4], table[row, 3], count)
                for i in range(3):
                    out[r, i] += (1.0 - fraction) * series[first + k, i] + fraction * series[first + nxt, i]
            else:
                scale = _analytic_scale(time, kind, table[row, 4], table[row, 5])
                out[r, 0] += scale * table[row, 1]
                out[r, 1] += scale * table[row, 2]
                out[r, 2] += scale * table[row, 3]
    return out
