"""A scenario packed as the compiled kernel's arguments, and the size of what it logs.

:func:`pack` turns a :class:`~quadawc.scenario.scenario.Scenario` into plain floats,
named tuples of them and arrays, which is all the compiled closed loop
(:func:`quadawc.sim.kernel.run_kernel`) takes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from quadawc.control.awc import DEADZONES, LOOPS, loop_matrix
from quadawc.control.guidance import GuidanceParams, filter_discretisation
from quadawc.control.laws import ControlParams, differentiator_gain
from quadawc.model.dynamics import STATE_SIZE
from quadawc.model.sensor import rays_per_azimuth
from quadawc.model.wind import encode_wind
from quadawc.model.world import encode_world
from quadawc.scenario.scenario import Scenario
from quadawc.sim.controllers import PaperController, Px4Controller, controller_marker
from quadawc.sim.layout import N_COLUMNS, N_LOG_COLUMNS
from quadawc.strategies import STRATEGIES
from quadawc.strategies.dispatch import family
from quadawc.validate import INT64_MAX, LIMITS, within

__all__ = ["SimulationParams", "pack", "vehicle_schedule", "log_width", "flies_quad_x", "control_params", "log_bytes", "check_log_budget", "log_rows", "resolve_log", "max_steps",
           "time_series_rows"]


class SimulationParams(NamedTuple):
    """Run settings as the compiled kernel takes them."""

    control_step: float  # s
    substeps: int
    max_steps: int
    guidance_every: int
    sensor_every: int
    goal_tolerance: float  # m
    log_every: int
    saturation: bool
    sensor_range: float  # m
    noise_std: float  # m
    seed: int
    rays_per_azimuth: int  # the sensor's rays of one azimuth (quadawc.model.sensor.rays_per_azimuth)
    ground_z: float  # m, the ground plane's z in I (k down); inf for none
    # The nominal controller's marker (quadawc.sim.controllers): its type selects the compiled controller.
    controller: PaperController | Px4Controller


def max_steps(simulation) -> int:
    """Control steps of the longest flight: the duration over the control step, rounded up."""
    return int(math.ceil(simulation.duration_s / simulation.control_step_s - 1e-9))


def _settings(scenario: Scenario, log_every: int) -> SimulationParams:
    sim = scenario.simulation
    h = sim.control_step_s
    return SimulationParams(
        h, sim.integration_substeps, max_steps(sim),
        sim.steps_per(scenario.guidance.rate_hz, "guidance.rate_hz"),
        sim.steps_per(scenario.sensor.rate_hz, "sensor.rate_hz"), sim.goal_tolerance_m, log_every,
        scenario.saturation,
        float(scenario.sensor.range_m),
        float(scenario.sensor.range_noise_std_m), int(scenario.sensor.seed), rays_per_azimuth(scenario.sensor),
        math.inf if scenario.ground_z_m is None else float(scenario.ground_z_m), controller_marker(scenario),
    )


def control_params(scenario: Scenario) -> ControlParams:
    """The controller's and the AWC's gains of ``scenario`` as the kernel takes them, with the AWC's
    gain vector and its loop gain G computed once."""
    k = scenario.gains
    awc_gains = np.array([k.k_A, *np.asarray(k.k_a, dtype=float)])
    loop_gain = loop_matrix(awc_gains, np.empty((4, 4)))
    return ControlParams(
        np.array(k.k_omega), np.array(k.k_a), k.k_w, k.k_A, np.array(k.k_gamma), k.k_u, k.k_v,
        differentiator_gain(k.derivative_time_constant_s, scenario.simulation.control_step_s),
        np.array(k.dynamic_awc_rates), DEADZONES[scenario.awc_deadzone], LOOPS[scenario.awc_loop],
        *scenario.awc_box(), scenario.awc_box_limits is not None, tuple(float(g) for g in awc_gains),
        tuple(tuple(float(g) for g in row) for row in loop_gain),
    )


def vehicle_schedule(scenario: Scenario) -> tuple:
    """The vehicle's kernel parameters through the flight: ((first step, params), ...), in order.

    One entry, from step 0, unless rotors fail (``scenario.motor_failures``): then one more
    from each failure's first control step (at or after its time), with the rotors failed
    so far limited (:meth:`quadawc.model.vehicle.Vehicle.rotor_params`). The paper's quad-X
    with all its rotors is :class:`~quadawc.model.vehicle.VehicleParams`, anything else
    :class:`~quadawc.model.vehicle.RotorParams`.
    """
    vehicle = scenario.vehicle
    if flies_quad_x(scenario):
        return ((0, vehicle.params()),)
    h = scenario.simulation.control_step_s
    w_max = float(vehicle.max_propeller_speed_rad_s)
    limits = [w_max] * vehicle.rotors
    schedule = [(0, vehicle.rotor_params())]
    steps = sorted({max(0, math.ceil(f.time_s / h - 1e-9)) for f in scenario.motor_failures})
    for step in steps:
        for failure in scenario.motor_failures:
            if max(0, math.ceil(failure.time_s / h - 1e-9)) == step:
                limits[failure.rotor - 1] = min(limits[failure.rotor - 1], failure.speed_fraction * w_max)
        params = vehicle.rotor_params(tuple(limits))
        if step == 0:
            schedule[0] = (0, params)
        else:
            schedule.append((step, params))
    return tuple(schedule)


def pack(scenario: Scenario, log_every: int | None = None):
    """The compiled kernel's arguments for ``scenario`` (without the log and metrics arrays).

    Every array is the run's own: runs on other threads share none of them, so the
    reference counts the kernel's calls touch never bounce between cores.
    """
    h = scenario.simulation.control_step_s
    transition, input_gain = filter_discretisation(scenario.guidance.filter_poles, h)
    g = scenario.guidance
    guidance = GuidanceParams(
        *g.inner_semi_axes_m, *g.outer_semi_axes_m, g.desired_speed_m_s, g.stopping_distance_m,
        # Writable copies: one kernel type for single and batch runs.
        g.max_potential_m_s, transition.copy(), input_gain.copy(),
    )
    gains = control_params(scenario)
    initial = np.zeros(STATE_SIZE)
    initial[0:3] = scenario.start_m
    return (
        initial, np.array(scenario.destination_m), vehicle_schedule(scenario)[0][1], gains, guidance,
        np.ascontiguousarray(scenario.sensor.directions().T), encode_world(scenario.obstacles),
        *encode_wind(scenario.wind, scenario.simulation.duration_s),
        _settings(scenario, scenario.simulation.log_every if log_every is None else log_every),
        family(STRATEGIES[scenario.strategy].code, STRATEGIES[scenario.strategy].variant),
    )


def log_bytes(scenario: Scenario, log=None) -> int:
    """Bytes of the time series a flight of ``scenario`` keeps with ``log`` (as :func:`quadawc.simulate` takes it)."""
    every, logging = resolve_log(scenario, log)
    return time_series_rows(max_steps(scenario.simulation), every, logging) * log_width(scenario) * 8


def log_width(scenario: Scenario) -> int:
    """Columns of the log array the kernel writes for ``scenario``: :data:`~quadawc.sim.layout.COLUMNS`
    for the quad-X with all its rotors, :data:`~quadawc.sim.layout.LOG_COLUMNS` else."""
    return N_COLUMNS if flies_quad_x(scenario) else N_LOG_COLUMNS


def flies_quad_x(scenario: Scenario) -> bool:
    """Whether ``scenario`` flies the quad-X kernel (eqs. (63)-(64) written out): the quad-X with no motor failure."""
    return scenario.vehicle.is_quad_x and not scenario.motor_failures


def check_log_budget(scenario: Scenario, log=None) -> None:
    """Refuse a flight whose time series, kept with ``log``, exceeds :attr:`LIMITS.log_bytes_per_flight`."""
    within(f"{scenario.name}: log", log_bytes(scenario, log), LIMITS.log_bytes_per_flight, "bytes of time series",
           "log every k-th step (log=k, simulation.log_every) or log='summary'")


def time_series_rows(steps: int, log_every: int, logging: bool) -> int:
    """Rows of the time series: every ``log_every``-th step and the last one (0 without logging)."""
    return steps // log_every + 2 if logging else 0


def log_rows(settings: SimulationParams, logging: bool) -> int:
    """Rows of the log array the kernel needs for ``settings``."""
    return time_series_rows(settings.max_steps, settings.log_every, logging)


def resolve_log(scenario: Scenario, log) -> tuple[int, bool]:
    """(log_every, logging) for a ``log`` choice: "full", "summary" or an integer k."""
    if log is None:
        return scenario.simulation.log_every, True
    if log == "full":
        return 1, True
    if log == "summary":
        return 1, False
    if isinstance(log, int) and not isinstance(log, bool) and log >= 1:
        # Any k above the flight's steps logs the first and the last step alone; the kernel's
        # counters are 64-bit, so a larger k is the same choice as INT64_MAX.
        return min(log, INT64_MAX), True
    raise ValueError(f"log: expected 'full', 'summary' or a positive integer k, got {log!r}")
