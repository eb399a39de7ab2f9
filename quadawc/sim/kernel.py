"""The closed loop of Figure 2, compiled: one flight, its stages run once per control step.

:func:`run_kernel` flies a packed scenario (:func:`quadawc.sim.pack.pack`): it allocates the
loop's arrays once (:class:`Workspace`, :func:`new_workspace`), then runs the stages of
:mod:`quadawc.sim.stages` in order at each control step until a termination
(:mod:`quadawc.sim.layout`). It names no strategy: the strategy's family marker selects
the compiled hooks of :mod:`quadawc.strategies.dispatch`; nor a controller: the controller's
marker (``settings.controller``) selects those of :mod:`quadawc.sim.controllers`, the paper's
laws or PX4's cascade. The entry points
:func:`quadawc.simulate` and :func:`quadawc.simulate_batch` are in :mod:`quadawc.sim.runner`.

Timing. The controller runs every h = 1 / control_rate_hz seconds and holds its command
over the period (zero-order hold); the vehicle is integrated over the period with
``integration_substeps`` RK4 steps, the wind force held over each. The sensor scans every
``sensor_every`` control steps and the guidance recomputes X_c every ``guidance_every``
steps; the filter (58) is advanced exactly over each control step.

Layout. The stages of every step are inlined into the kernel at Numba's level and take
the kernel's arrays (rows of the 2-D ones made once, before the loop) and 4-tuples; the
strategies' hooks take only tuples. An array bound anew inside the loop (a view, a tuple
of arrays, an array argument live across a compiled call) would be reference counted at
every step, which costs as much as the physics (``benchmarks/tools/count_refcounts.py``
counts them). What runs at the sensor's and the guidance's rates (the scan, the points'
registration, the repulsive velocity, the velocity command) and the log row are compiled
on their own, so that a cold start compiles them in the helper process
(:mod:`quadawc.sim.warmup`) beside the kernel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from quadawc._jit import jit
from quadawc.control.guidance import filter_step, repulsive_velocity
from quadawc.model.actuators import has_motor_dynamics
from quadawc.model.saturation import hover_squared_speed, rotor_limit, rotor_slots, rotor_tuple, squared_speeds_from_wrench
from quadawc.model.sensor import SCAN_WORK_ROWS, scan
from quadawc.model.wind import tabulate_wind
from quadawc.sim.controllers import CONTROLLER_FLOATS, CONTROLLER_INTEGERS, replace_nominal, saturation_feedback
from quadawc.sim.layout import (C_CONTROLLER, M_CLEARANCE, M_DISTANCE, M_MAX_CMD, M_MAX_SPEED, M_PATH, M_ROWS,
                                M_SATURATED, M_TERMINATION, M_TILT, M_TIME, RUNNING)
from quadawc.sim.stages import (actuate, advance, clearance, deliver, guide, lag, log_row, measure, nominal_wrench, pose,
                                reference, sense, terminate)
from quadawc.strategies.dispatch import WORK_SIZE, after_step, command, observe, reachable

__all__ = ["run_kernel", "fly_steps", "fly_schedule", "run_schedule", "Workspace", "new_workspace", "start_metrics", "finish_metrics", "WIND_BLOCK",
           "CARRY_INTEGERS", "CARRY_FLOATS", "C_POINTS", "C_INSIDE", "C_ROWS", "C_STEP", "C_REGION", "C_TERMINATION",
           "F_PATH", "F_X_AW", "F_TIME", "F_DISTANCE"]

#: Control steps whose wind forces the kernel tabulates at once (:func:`quadawc.model.wind.tabulate_wind`).
WIND_BLOCK = 256


class Workspace(NamedTuple):
    """The arrays of one flight's loop, allocated once (:func:`new_workspace`); SI units.

    Carried from step to step: ``state``, ``position`` (its copy of x, y, z), the sensed
    ``points``, the sensor's ``rng``, the ``velocities`` of the guidance, the filter's
    ``filter_state``, the differentiators' ``derivative_memory``, the last AWC terms
    (``wrenches`` row 2), the propellers' ``motor_speeds``, the tabulated ``wind_block`` and
    the controller's ``controller_memory`` and ``controller_flags`` (:mod:`quadawc.sim.controllers`).
    The others hold this step's signals; ``strategy_work`` is the flight stacks' scratch
    space. Rows of the 2-D ones:

    * ``velocities`` (3, 3): repulsive, attractive, commanded X_c (m/s, in I);
    * ``desired`` (4, 3): Gamma_d, Gamma_d', omega_d, omega_d';
    * ``derivative_memory`` (2, 3): the filtered differentiators' states, of Gamma_d and of omega_d;
    * ``torques`` (2, 3): tau_beta, tau_c (N m);
    * ``wrenches`` (3, 4): commanded, delivered, AWC terms (N, N m);
    * ``squared`` (3, n): squared propeller speeds of the nominal wrench, commanded, delivered ((rad/s)^2),
      n the vehicle's :func:`~quadawc.model.saturation.rotor_slots` (4 for the quad-X), as
      ``motor_speeds`` and ``target_speeds``.

    The strategy's own state (the dynamic AWC's x_aw) and the static AWC's region are
    4-tuples the kernel carries from step to step.
    """

    state: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    q_matrix: np.ndarray
    points: np.ndarray
    scan_body: np.ndarray
    scan_work: np.ndarray
    rng: np.ndarray
    velocities: np.ndarray
    filter_state: np.ndarray
    filter_scratch: np.ndarray
    desired: np.ndarray
    derivative_memory: np.ndarray
    torques: np.ndarray
    nominal: np.ndarray
    parts: np.ndarray
    wrenches: np.ndarray
    squared: np.ndarray
    motor_speeds: np.ndarray
    target_speeds: np.ndarray
    wind: np.ndarray
    strategy_work: np.ndarray
    wind_block: np.ndarray
    controller_memory: np.ndarray
    controller_flags: np.ndarray


@jit
def new_workspace(initial_state, n_rays, substeps, seed, vehicle):
    """The :class:`Workspace` of a flight from ``initial_state`` with ``n_rays`` sensor rays.

    The vehicle starts in hover: its propellers at the hover speed (within w_max); the
    slots of a layout past its rotors at 0.
    """
    rng = np.empty(1, dtype=np.int64)
    rng[0] = seed % 2147483646 + 1
    hover_speed = math.sqrt(min(hover_squared_speed(vehicle), vehicle.max_squared_speed))
    n = rotor_slots(vehicle)
    motor_speeds = np.full(n, hover_speed)
    for i in range(n):
        if rotor_limit(vehicle, i) <= 0.0:  # no rotor in this slot
            motor_speeds[i] = 0.0
    return Workspace(
        initial_state.copy(), initial_state[0:3].copy(), np.empty((3, 3)), np.empty((3, 3)), np.empty((n_rays, 3)),
        np.empty((n_rays, 3)), np.empty((SCAN_WORK_ROWS, n_rays)), rng, np.zeros((3, 3)), np.zeros((3, 4)),
        np.empty(4), np.empty((4, 3)), np.empty((2, 3)), np.empty((2, 3)), np.empty(4), np.empty(8), np.zeros((3, 4)),
        np.zeros((3, n)), motor_speeds, np.empty(n), np.zeros(3), np.empty(WORK_SIZE),
        np.empty((WIND_BLOCK * substeps, 3)), np.zeros(CONTROLLER_FLOATS),
        np.zeros(CONTROLLER_INTEGERS, dtype=np.int64),
    )


@jit
def start_metrics(metrics):
    """The summary metrics before the first step: extremes to be folded in by :func:`quadawc.sim.stages.measure`."""
    metrics[:] = 0.0
    metrics[M_CLEARANCE] = math.inf
    metrics[M_TILT] = 1.0


@jit
def finish_metrics(metrics, termination, time, path_length, distance, rows, control_step):
    """The summary metrics in their units (:data:`quadawc.sim.layout.METRICS`) at the end of the flight."""
    metrics[M_TERMINATION] = termination
    metrics[M_TIME] = time
    metrics[M_PATH] = path_length
    metrics[M_DISTANCE] = distance
    metrics[M_MAX_CMD] = math.sqrt(metrics[M_MAX_CMD])
    metrics[M_MAX_SPEED] = math.sqrt(metrics[M_MAX_SPEED])
    metrics[M_SATURATED] = metrics[M_SATURATED] * control_step
    metrics[M_TILT] = math.acos(max(-1.0, min(1.0, metrics[M_TILT])))
    metrics[M_ROWS] = rows


#: What the loop carries from one call of :func:`fly_steps` to the next, besides the workspace:
#: integers (the points sensed and those inside the guidance's ellipsoid, the log rows written,
#: the step, the static AWC's region, the termination) ...
C_POINTS, C_INSIDE, C_ROWS, C_STEP, C_REGION, C_TERMINATION = 0, 1, 2, 3, 4, 8
CARRY_INTEGERS = 9
#: ... and floats (the path length, the strategy's own state x_aw, the time and the distance of the last step).
#: What the controller keeps is in the workspace (:mod:`quadawc.sim.controllers`).
F_PATH, F_X_AW, F_TIME, F_DISTANCE = 0, 1, 5, 6
CARRY_FLOATS = 7


def run_kernel(initial_state, destination, vehicle, gains, guidance, directions, world, wind_table, wind_series,
               settings, strategy, log, metrics):
    """Fly one scenario: the compiled closed loop, :func:`fly_steps`, from its first step to its termination.

    A Python function: the loop is compiled once, as :func:`fly_steps`, whether a flight
    runs at once (here), in pieces (:class:`quadawc.sim.stepper.Flight`) or with its vehicle
    changing (:func:`run_schedule`). Compiling the loop again inside a compiled caller made
    LLVM optimise it twice, 2.3 CPU s of a cold start, for 25 us of argument unboxing saved
    per flight (``benchmarks/README.md``).

    Parameters
    ----------
    initial_state : ndarray, shape (12,)
    destination : ndarray, shape (3,)
        In I (m).
    vehicle : VehicleParams
    gains : ControlParams
    guidance : GuidanceParams
    directions : ndarray, shape (3, n_rays)
        Sensor ray directions in B, one row per component (the scan's layout).
    world : ndarray, shape (n_obstacles, 8)
    wind_table : ndarray, shape (n_wind, 8)
    wind_series : ndarray, shape (n_samples, 3)
        Force samples of the sampled wind models (:mod:`quadawc.model.wind`).
    settings : SimulationParams
    strategy : PaperFamily or FlightStackFamily
        The saturation strategy's family marker (:func:`quadawc.strategies.dispatch.family`):
        each family is a specialisation of this kernel, with only its strategies compiled.
    log : ndarray, shape (n_rows, len(COLUMNS))
        Receives the time series; needs ``max_steps // log_every + 2`` rows, or 0 rows
        for no time series.
    metrics : ndarray, shape (len(METRICS),)
        Receives the summary metrics (:data:`quadawc.sim.layout.METRICS`).

    Returns
    -------
    termination : int
        A :class:`~quadawc.sim.layout.Termination` value.
    rows : int
        Rows of ``log`` written.
    time : float
        Simulated time at the end (s).
    path_length : float
        Length of the flown path (m), summed over control steps.
    """
    return run_schedule(initial_state, destination, ((0, vehicle),), gains, guidance, directions, world, wind_table,
                        wind_series, settings, strategy, log, metrics)


@jit
def fly_steps(workspace, integers, floats, stop_step, destination, vehicle, gains, guidance, directions, world,
              wind_table, wind_series, settings, strategy, log, metrics):
    """Fly control steps from the one ``integers`` holds until a termination or ``stop_step``.

    The loop of :func:`run_kernel`, resumable: what it carries from step to step is in the
    ``workspace`` (:class:`Workspace`) and in ``integers`` and ``floats`` (:data:`C_POINTS` ...,
    :data:`F_PATH` ...), read at the start and written back at the end, so that flying
    steps 0 to n in one call or in several gives the same flight bit for bit
    (:class:`quadawc.sim.stepper.Flight`). ``metrics`` holds the running extremes
    (:func:`start_metrics` before the first call, :func:`finish_metrics` after the last).
    The other arguments are :func:`run_kernel`'s; between two calls the destination, the
    gains and the wind tables may change.

    Returns
    -------
    termination : int
        A :class:`~quadawc.sim.layout.Termination` value, or ``RUNNING`` at ``stop_step``.
    """
    h = settings.control_step
    substep = h / settings.substeps
    (state, position, rotation, q_matrix, points, scan_body, scan_work, rng, velocities, filter_state, filter_scratch,
     desired, derivative_memory, torques, nominal, parts, wrenches, squared, motor_speeds, target_speeds, wind,
     work, wind_block, controller_memory, controller_flags) = workspace
    # Rows named once, before the loop (see the module's docstring).
    repulsive, attractive, commanded_velocity = velocities[0], velocities[1], velocities[2]
    gamma_d, gamma_d_dot, omega_d, omega_d_dot = desired[0], desired[1], desired[2], desired[3]
    gamma_memory, omega_memory = derivative_memory[0], derivative_memory[1]
    tau_beta, tau_c = torques[0], torques[1]
    commanded, delivered, awc = wrenches[0], wrenches[1], wrenches[2]
    nominal_squared, squared_cmd, squared_now = squared[0], squared[1], squared[2]
    motors = settings.saturation and has_motor_dynamics(vehicle)
    logging = log.shape[0] > 0
    n_points, n_inside, rows, step = integers[C_POINTS], integers[C_INSIDE], integers[C_ROWS], integers[C_STEP]
    region = (integers[C_REGION], integers[C_REGION + 1], integers[C_REGION + 2], integers[C_REGION + 3])
    x_aw = (floats[F_X_AW], floats[F_X_AW + 1], floats[F_X_AW + 2], floats[F_X_AW + 3])
    controller = settings.controller  # its type selects the controller (quadawc.sim.controllers)
    termination = integers[C_TERMINATION]
    path_length, time, distance = floats[F_PATH], floats[F_TIME], floats[F_DISTANCE]
    if step % WIND_BLOCK != 0 and termination == RUNNING:  # resumed inside a block: tabulated again, from its table
        tabulate_wind(step - step % WIND_BLOCK, h, settings.substeps, wind_table, wind_series, wind_block)
    while termination == RUNNING and step < stop_step:
        time = step * h
        gap = clearance(state, world, settings.ground_z, vehicle.radius)
        trig = pose(state, rotation, q_matrix)
        tilt = trig[1] * trig[3]  # c_phi c_theta
        if step % settings.sensor_every == 0:
            n_points = scan(position, rotation, directions, settings.rays_per_azimuth, settings.sensor_range,
                            settings.noise_std, world, rng, scan_work, scan_body)
            sense(n_points, scan_body, position, rotation, points)
        if step % settings.guidance_every == 0:
            n_inside = repulsive_velocity(points, n_points, position, rotation, guidance, repulsive)  # eq. (55)
            guide(repulsive, position, destination, guidance, attractive, commanded_velocity)
        seen_w, seen_rates = observe(strategy, state, x_aw)
        reference(step == 0, state, seen_w, filter_state, (trig[4], trig[5]), q_matrix, vehicle, gains, h, gamma_d,
                  gamma_d_dot, omega_d, omega_d_dot, gamma_memory, omega_memory)
        nominal_wrench(seen_w, seen_rates, filter_state, tilt, omega_d, omega_d_dot, vehicle, gains, tau_beta, tau_c,
                       nominal, parts)
        logged = replace_nominal(controller, step == 0, state, seen_w, seen_rates, filter_state, h, gamma_d,
                                 gamma_d_dot, omega_d, omega_d_dot, tau_beta, tau_c, nominal, parts, controller_memory,
                                 controller_flags)
        squared_speeds_from_wrench(nominal, vehicle, nominal_squared)  # eq. (63) of the nominal wrench
        lower, upper = reachable(strategy, rotor_tuple(motor_speeds, vehicle), vehicle, h)
        residual, change, wanted, region = command(
            strategy, settings.saturation, (nominal[0], nominal[1], nominal[2], nominal[3]),
            rotor_tuple(nominal_squared, vehicle), vehicle, gains, lower, upper, x_aw, tilt, work, region,
            (awc[0], awc[1], awc[2], awc[3]))
        actuate(settings.saturation, nominal, change, wanted, vehicle, awc, squared_cmd, commanded, squared_now)
        if motors:  # the propellers move towards the command over the first substep
            lag(motor_speeds, target_speeds, squared_now, vehicle, substep)
        deliver(settings.saturation, nominal, squared_now, vehicle, delivered)
        saturation_feedback(controller, settings.saturation, nominal, delivered, controller_flags)
        block_row = (step % WIND_BLOCK) * settings.substeps  # the wind, tabulated a block of steps at a time
        if block_row == 0:
            tabulate_wind(step, h, settings.substeps, wind_table, wind_series, wind_block)
        for i in range(3):
            wind[i] = wind_block[block_row, i]
        distance = math.sqrt((state[0] - destination[0]) ** 2 + (state[1] - destination[1]) ** 2
                             + (state[2] - destination[2]) ** 2)
        measure(metrics, settings.saturation, nominal_squared, squared_cmd, squared_now, vehicle, residual, gap,
                rotation[2, 2])
        termination = terminate(state, distance, gap, step, settings.max_steps, settings.goal_tolerance)
        if logging and (step % settings.log_every == 0 or termination != RUNNING):  # and the last step
            log_row(log, rows, time, state, wrenches, parts, residual, squared, filter_state, desired, velocities,
                    n_points, n_inside, wind, distance, gap)
            for i in range(len(logged)):
                log[rows, C_CONTROLLER + i] = logged[i]
            rows += 1
        if termination != RUNNING:
            break
        filter_step(filter_state, commanded_velocity, guidance, filter_scratch)
        x_aw = after_step(strategy, x_aw, rotor_tuple(squared_cmd, vehicle), rotor_tuple(squared_now, vehicle),
                          (commanded[0], commanded[1], commanded[2], commanded[3]), vehicle, gains, tilt, h)
        path_length += advance(state, trig, motors, motor_speeds, target_speeds, squared_now, delivered, wind_block,
                               block_row, vehicle, settings.substeps, substep)
        for i in range(3):
            position[i] = state[i]
        step += 1
    integers[C_POINTS], integers[C_INSIDE], integers[C_ROWS], integers[C_STEP] = n_points, n_inside, rows, step
    for i in range(4):
        integers[C_REGION + i] = region[i]
        floats[F_X_AW + i] = x_aw[i]
    integers[C_TERMINATION] = termination
    floats[F_PATH], floats[F_TIME], floats[F_DISTANCE] = path_length, time, distance
    return termination


def fly_schedule(workspace, integers, floats, stop_step, schedule, destination, gains, guidance, directions, world,
                 wind_table, wind_series, settings, strategy, log, metrics):
    """:func:`fly_steps` to ``stop_step`` with the vehicle that ``schedule`` gives each step (called from Python).

    ``schedule`` is :func:`quadawc.sim.pack.vehicle_schedule`'s ((first step, vehicle), ...):
    the flight is flown in pieces between the steps where the vehicle changes (a motor
    fails), each piece with its vehicle; pieces equal the whole bit for bit, so with one
    entry this is a single call of :func:`fly_steps`.
    """
    termination = integers[C_TERMINATION]
    for index, (start, vehicle) in enumerate(schedule):
        end = schedule[index + 1][0] if index + 1 < len(schedule) else stop_step
        end = min(end, stop_step)
        if termination != RUNNING or integers[C_STEP] >= end:
            continue
        termination = fly_steps(workspace, integers, floats, np.int64(end), destination, vehicle, gains, guidance,
                                directions, world, wind_table, wind_series, settings, strategy, log, metrics)
    return termination


def run_schedule(initial_state, destination, schedule, gains, guidance, directions, world, wind_table, wind_series,
                 settings, strategy, log, metrics):
    """:func:`run_kernel` with the vehicle of ``schedule`` (:func:`fly_schedule`): a motor failure changes it.

    Returns :func:`run_kernel`'s (termination, rows, time, path length).
    """
    workspace = new_workspace(initial_state, directions.shape[1], settings.substeps, settings.seed, schedule[0][1])
    integers = np.zeros(CARRY_INTEGERS, dtype=np.int64)
    integers[C_TERMINATION] = RUNNING
    floats = np.zeros(CARRY_FLOATS)
    start_metrics(metrics)
    termination = fly_schedule(workspace, integers, floats, settings.max_steps + 1, schedule, destination, gains,
                               guidance, directions, world, wind_table, wind_series, settings, strategy, log, metrics)
    finish_metrics(metrics, termination, floats[F_TIME], floats[F_PATH], floats[F_DISTANCE], integers[C_ROWS],
                   settings.control_step)
    return termination, int(integers[C_ROWS]), float(floats[F_TIME]), float(floats[F_PATH])
