"""Flights in SIMD lanes: :data:`~quadawc._lanes.WIDTH` flights at a time flown in lockstep, in the registers' lanes.

:func:`fly_lanes` is the loop of :func:`quadawc.sim.kernel.fly_steps` over a *group* of
flights that share their vehicle, gains, guidance, sensor, run settings (but the seed) and
strategy; their start, destination, world, wind and sensor seed are their own. It runs the
same stage functions (:mod:`quadawc.sim.stages`, :mod:`quadawc.control`,
:mod:`quadawc.model`), compiled for lanes (:mod:`quadawc._lanes`): every float of the
workspace holds four flights' values, so one vector instruction does the arithmetic of
four. What branches on a flight's data runs lane by lane with the scalar functions, each
lane exactly as alone:

* the scan and the points' registration, the repulsive velocity (the sensor's and the
  guidance's work), and the clearance to the world where the flights' worlds differ;
* the strategy's command where it is not the nominal wrench (the static AWC's loop, the
  dynamic AWC's state, the flight stacks' allocators);
* the wind's tabulation, and the termination once any flight meets one.

So a flight in lanes equals the same flight alone bit for bit (the tests fly both). A
flight that ends leaves its lane: its results are taken at its last step, as the single
kernel takes them, and the lane's later values are never read again. The next flight of
the group takes the lane at the next step that is a multiple of the sensor's and the
guidance's periods (50 steps in the paper's scenario), so that the lanes scan and guide
together, or at the next step where that period is longer than :data:`ALIGN_STEPS`. Each
lane counts its own steps: its time, its wind, its first step, its step limit, and the
steps at which it scans and guides (a lane that does not guide at a step keeps its
velocity command); its workspace starts as :func:`quadawc.sim.kernel.new_workspace` makes
it. The group flies until its last flight ends.

Lanes fly the paper's controller on the quad-X with all rotors, without motor dynamics
and with summary logging; :func:`lane_key` says whether a scenario can
(:func:`quadawc.sim.runner.simulate_batch` flies the others alone).
"""

from __future__ import annotations

import math
import pickle

import numpy as np

from quadawc._jit import inline_jit, jit
from quadawc._lanes import WIDTH, keep_alive, lane, splat, view, with_lane
from quadawc.control.guidance import filter_step, repulsive_velocity
from quadawc.model.actuators import has_motor_dynamics
from quadawc.model.saturation import hover_squared_speed, rotor_tuple, squared_speeds_from_wrench
from quadawc.model.sensor import SCAN_WORK_ROWS, scan
from quadawc.model.wind import tabulate_wind
from quadawc.sim.controllers import replace_nominal, saturation_feedback
from quadawc.sim.kernel import WIND_BLOCK, finish_metrics, start_metrics
from quadawc.sim.layout import N_METRICS, RUNNING
from quadawc.sim.stages import (actuate, advance, clearance, deliver, guide, measure, nominal_wrench, pose, reference,
                                sense, still_running, terminate)
from quadawc.strategies.dispatch import WORK_SIZE, after_step, command, commands_nominal, has_own_state, observe, \
    reachable

__all__ = ["fly_lanes", "WIDTH"]


@jit
def _lane_tuple(values, index):
    """Lane ``index`` of a 4-tuple of lanes, as a 4-tuple of floats."""
    return lane(values[0], index), lane(values[1], index), lane(values[2], index), lane(values[3], index)


#: The longest wait, in control steps, for a free lane to take its flight in step with the
#: other lanes' scans and guidance (:func:`fly_lanes`).
ALIGN_STEPS = 128


@inline_jit
def _lane_wind(own_step, first_row, h, substeps, table, series, scratch, wind_block, i):
    """Lane ``i``'s wind, tabulated from its flight's own step ``own_step``, into rows ``first_row``.. of ``wind_block``.

    :func:`quadawc.model.wind.tabulate_wind` gives each row from the flight's own step and
    substep alone, so a block tabulated from any first step holds the bits that the flight
    alone tabulates for those steps.
    """
    tabulate_wind(own_step, h, substeps, table, series, scratch)
    for r in range(first_row, scratch.shape[0]):
        for c in range(3):
            wind_block[r, c, i] = scratch[r - first_row, c]


@inline_jit
def _oldest(termination, start, step):
    """The step at which the longest-flying lane's flight started (``step`` if no lane flies)."""
    oldest = step
    for i in range(WIDTH):
        if termination[i] == RUNNING:
            oldest = min(oldest, start[i])
    return oldest


@inline_jit
def _lanes_of(values):
    """A lane mask from a float array of shape (1, WIDTH): the lanes holding more than 0.5."""
    return view(values)[0] > 0.5


@jit
def fly_lanes(initial, destination, vehicle, gains, guidance, directions, worlds, world_rows, wind_tables,
              wind_table_rows, wind_series, wind_series_rows, settings, seeds, strategy, shared_world, results):
    """Fly n flights, :data:`~quadawc._lanes.WIDTH` at a time in lockstep, to their terminations (see the module).

    The flights take the lanes in their order; a lane whose flight ends takes the next
    flight (within :data:`ALIGN_STEPS` steps, see the module), and idles once none is left.

    Parameters
    ----------
    initial : ndarray, shape (12, n)
        The flights' initial states, one column each.
    destination : ndarray, shape (3, n)
        In I (m).
    vehicle, gains, guidance, directions, settings, strategy
        As :func:`quadawc.sim.kernel.run_kernel` takes them, the same for every flight
        (``settings.seed`` is not read: ``seeds`` are).
    worlds, wind_tables, wind_series : ndarray, 2-D
        The flights' worlds, wind tables and wind series of
        :func:`~quadawc.sim.kernel.run_kernel`, one after the other: flight k's are rows
        ``world_rows[k]:world_rows[k + 1]`` and likewise (``*_rows``: int64, shape (n + 1,)).
    seeds : ndarray of int64, shape (n,)
        The sensors' noise seeds.
    shared_world : bool
        Whether all the flights' worlds are one: the clearance is then taken in lanes.
    results : ndarray, shape (n, N_METRICS)
        Receives each flight's summary metrics (:data:`quadawc.sim.layout.METRICS`).

    Returns
    -------
    steps : int
        The steps the lanes flew (each step flies every lane).
    """
    h = settings.control_step
    substep = h / settings.substeps
    n_rays = directions.shape[1]
    n_flights = initial.shape[1]
    hover = math.sqrt(min(hover_squared_speed(vehicle), vehicle.max_squared_speed))
    # A free lane waits for a step that is a multiple of both the sensor's and the guidance's
    # periods, where their least common multiple is short: the lanes then scan and guide at
    # the same steps (the guidance one call for all). Else it takes its flight at once.
    refill_every = 1
    if settings.sensor_every <= ALIGN_STEPS and settings.guidance_every <= ALIGN_STEPS:  # (no overflow below)
        a, b = settings.sensor_every, settings.guidance_every
        while b != 0:
            a, b = b, a % b
        refill_every = settings.sensor_every // a * settings.guidance_every
        if refill_every > ALIGN_STEPS:
            refill_every = 1
    # The workspace of quadawc.sim.kernel.Workspace, each float a lane array; what runs lane by lane has its own.
    state_a = np.zeros((12, WIDTH))
    position_a = np.zeros((3, WIDTH))
    goal_a = np.zeros((3, WIDTH))
    rotation_a = np.empty((3, 3, WIDTH))
    q_matrix_a = np.empty((3, 3, WIDTH))
    velocities_a = np.zeros((3, 3, WIDTH))
    filter_state_a = np.zeros((3, 4, WIDTH))
    filter_scratch_a = np.empty((4, WIDTH))
    desired_a = np.zeros((4, 3, WIDTH))
    derivative_memory_a = np.zeros((2, 3, WIDTH))
    torques_a = np.empty((2, 3, WIDTH))
    nominal_a = np.empty((4, WIDTH))
    parts_a = np.empty((8, WIDTH))
    wrenches_a = np.zeros((3, 4, WIDTH))
    squared_a = np.zeros((3, 4, WIDTH))
    motor_speeds_a = np.full((4, WIDTH), hover)
    target_speeds_a = np.empty((4, WIDTH))
    wind_block_a = np.zeros((WIND_BLOCK * settings.substeps, 3, WIDTH))
    metrics_a = np.zeros((N_METRICS, WIDTH))
    x_aw_a = np.zeros((4, WIDTH))
    residual_a = np.zeros((1, WIDTH))
    first_a = np.zeros((1, WIDTH))  # 1.0 in the lanes whose flight flies its first step
    ended_a = np.ones((1, WIDTH))  # 1.0 in the lanes with no flight flying
    controller_memory = np.zeros(1)
    controller_flags = np.zeros(1, dtype=np.int64)
    # Lane by lane: the sensed points, the scan's generator, the strategies' scratch and state.
    points = np.empty((WIDTH, n_rays, 3))
    scan_body = np.empty((n_rays, 3))
    scan_work = np.empty((SCAN_WORK_ROWS, n_rays))
    rng = np.ones((WIDTH, 1), dtype=np.int64)
    work = np.empty((WIDTH, WORK_SIZE))
    wind_scratch = np.empty((WIND_BLOCK * settings.substeps, 3))
    position_one = np.empty(3)
    rotation_one = np.empty((3, 3))
    repulsive_one = np.empty(3)
    metrics_one = np.empty(N_METRICS)
    n_points = np.zeros(WIDTH, dtype=np.int64)
    regions = np.zeros((WIDTH, 4), dtype=np.int64)
    termination = np.full(WIDTH, RUNNING + 1, dtype=np.int64)  # any code but RUNNING: no flight yet
    flight = np.full(WIDTH, -1, dtype=np.int64)  # the flight in each lane
    start = np.zeros(WIDTH, dtype=np.int64)  # the step at which it took the lane
    next_scan = np.zeros(WIDTH, dtype=np.int64)  # the steps at which each lane next scans, and next guides
    next_guide = np.zeros(WIDTH, dtype=np.int64)
    guiding = np.zeros(WIDTH, dtype=np.bool_)  # the lanes that guide at this step
    kept = np.empty((2, 3, WIDTH))  # the attractive and commanded velocities of the lanes that do not
    state, position, rotation, q_matrix = view(state_a), view(position_a), view(rotation_a), view(q_matrix_a)
    velocities, filter_state, filter_scratch = view(velocities_a), view(filter_state_a), view(filter_scratch_a)
    desired, derivative_memory, torques = view(desired_a), view(derivative_memory_a), view(torques_a)
    nominal, parts, wrenches, squared = view(nominal_a), view(parts_a), view(wrenches_a), view(squared_a)
    motor_speeds, target_speeds, wind_block, metrics = (view(motor_speeds_a), view(target_speeds_a),
                                                        view(wind_block_a), view(metrics_a))
    x_aw_v, goal = view(x_aw_a), view(goal_a)
    repulsive, attractive, commanded_velocity = velocities[0], velocities[1], velocities[2]
    gamma_d, gamma_d_dot, omega_d, omega_d_dot = desired[0], desired[1], desired[2], desired[3]
    gamma_memory, omega_memory = derivative_memory[0], derivative_memory[1]
    tau_beta, tau_c = torques[0], torques[1]
    commanded, delivered, awc = wrenches[0], wrenches[1], wrenches[2]
    nominal_squared, squared_cmd, squared_now = squared[0], squared[1], squared[2]
    controller = settings.controller
    shared = worlds[world_rows[0]:world_rows[1]]
    path_length = splat(0.0)
    gap = path_length
    running = 0  # lanes with a flight flying
    queued = 0  # the next flight to take a lane
    oldest = 0  # the step at which the longest-flying lane's flight started
    starting = False  # whether some lane flies its flight's first step
    soonest = 0  # the next step at which some lane scans or guides
    step = 0
    while running > 0 or queued < n_flights:
        if running < WIDTH and queued < n_flights and step % refill_every == 0:
            for i in range(WIDTH):  # a free lane takes the next flight, its workspace as new_workspace makes it
                if termination[i] == RUNNING or queued == n_flights:
                    continue
                k = queued
                queued += 1
                flight[i], start[i], termination[i] = k, step, RUNNING
                next_scan[i], next_guide[i] = step, step  # its step 0 scans and guides
                running += 1
                for r in range(12):
                    state_a[r, i] = initial[r, k]
                for r in range(3):
                    position_a[r, i] = initial[r, k]
                    goal_a[r, i] = destination[r, k]
                    for c in range(3):
                        velocities_a[r, c, i] = 0.0
                    for c in range(4):
                        filter_state_a[r, c, i] = 0.0
                        wrenches_a[r, c, i] = 0.0
                        squared_a[r, c, i] = 0.0
                for r in range(4):
                    motor_speeds_a[r, i] = hover
                    x_aw_a[r, i] = 0.0
                    regions[i, r] = 0
                residual_a[0, i] = 0.0
                first_a[0, i] = 1.0
                ended_a[0, i] = 0.0
                n_points[i] = 0
                rng[i, 0] = seeds[k] % 2147483646 + 1
                start_metrics(metrics_one)
                for m in range(N_METRICS):
                    metrics_a[m, i] = metrics_one[m]
                path_length = with_lane(path_length, i, 0.0)
                block_row = (step % WIND_BLOCK) * settings.substeps
                if block_row > 0:  # the wind for the rest of this block (the block's start tabulates it else)
                    _lane_wind(0, block_row, h, settings.substeps, wind_tables[wind_table_rows[k]:wind_table_rows[k + 1]],
                               wind_series[wind_series_rows[k]:wind_series_rows[k + 1]], wind_scratch, wind_block_a, i)
            oldest = _oldest(termination, start, step)
            starting = True
            soonest = step
        if shared_world:  # one world: every lane's clearance at once
            gap = clearance(state, shared, settings.ground_z, vehicle.radius)
        else:
            for i in range(WIDTH):  # the clearance to each flight's own world
                if termination[i] == RUNNING:
                    k = flight[i]
                    gap = with_lane(gap, i, clearance((state_a[0, i], state_a[1, i], state_a[2, i]),
                                                      worlds[world_rows[k]:world_rows[k + 1]], settings.ground_z,
                                                      vehicle.radius))
        trig = pose(state, rotation, q_matrix)
        tilt = trig[1] * trig[3]  # c_phi c_theta
        if step >= soonest:  # some lane scans or guides at its own step count, as alone
            any_guiding = False
            soonest = step + settings.sensor_every + settings.guidance_every
            for i in range(WIDTH):
                guiding[i] = False
                if termination[i] != RUNNING:
                    continue
                scans, guides = next_scan[i] == step, next_guide[i] == step
                if scans or guides:
                    for r in range(3):
                        position_one[r] = position_a[r, i]
                        for c in range(3):
                            rotation_one[r, c] = rotation_a[r, c, i]
                if scans:
                    k = flight[i]
                    n_points[i] = scan(position_one, rotation_one, directions, settings.rays_per_azimuth,
                                       settings.sensor_range, settings.noise_std,
                                       worlds[world_rows[k]:world_rows[k + 1]], rng[i], scan_work, scan_body)
                    sense(n_points[i], scan_body, position_one, rotation_one, points[i])
                    next_scan[i] += settings.sensor_every
                if guides:
                    repulsive_velocity(points[i], n_points[i], position_one, rotation_one, guidance,
                                       repulsive_one)  # eq. (55)
                    for r in range(3):
                        velocities_a[0, r, i] = repulsive_one[r]
                    next_guide[i] += settings.guidance_every
                    guiding[i] = any_guiding = True
                soonest = min(soonest, min(next_scan[i], next_guide[i]))
            if any_guiding:  # eq. (52) in lanes; the lanes that do not guide now keep their command
                for i in range(WIDTH):
                    if not guiding[i]:
                        for r in range(3):
                            kept[0, r, i] = velocities_a[1, r, i]
                            kept[1, r, i] = velocities_a[2, r, i]
                guide(repulsive, position, goal, guidance, attractive, commanded_velocity)
                for i in range(WIDTH):
                    if not guiding[i]:
                        for r in range(3):
                            velocities_a[1, r, i] = kept[0, r, i]
                            velocities_a[2, r, i] = kept[1, r, i]
        x_aw = (x_aw_v[0], x_aw_v[1], x_aw_v[2], x_aw_v[3])
        seen_w, seen_rates = observe(strategy, state, x_aw)
        first = _lanes_of(first_a)
        reference(first, state, seen_w, filter_state, (trig[4], trig[5]), q_matrix, vehicle, gains, h, gamma_d,
                  gamma_d_dot, omega_d, omega_d_dot, gamma_memory, omega_memory)
        nominal_wrench(seen_w, seen_rates, filter_state, tilt, omega_d, omega_d_dot, vehicle, gains, tau_beta, tau_c,
                       nominal, parts)
        replace_nominal(controller, first, state, seen_w, seen_rates, filter_state, h, gamma_d, gamma_d_dot,
                        omega_d, omega_d_dot, tau_beta, tau_c, nominal, parts, controller_memory, controller_flags)
        if starting:
            for i in range(WIDTH):
                first_a[0, i] = 0.0
            starting = False
        squared_speeds_from_wrench(nominal, vehicle, nominal_squared)  # eq. (63) of the nominal wrench
        nominal_t = (nominal[0], nominal[1], nominal[2], nominal[3])
        if commands_nominal(strategy, settings.saturation):  # every lane commands its nominal wrench
            residual = splat(0.0)
            change = (residual, residual, residual, residual)
            wanted = rotor_tuple(nominal_squared, vehicle)
        else:  # lane by lane, the strategy's command as alone
            nominal_squared_t = rotor_tuple(nominal_squared, vehicle)
            awc_t = (awc[0], awc[1], awc[2], awc[3])
            for i in range(WIDTH):
                if termination[i] != RUNNING:
                    continue
                lower, upper = reachable(strategy, _lane_tuple(rotor_tuple(motor_speeds, vehicle), i), vehicle, h)
                region = (regions[i, 0], regions[i, 1], regions[i, 2], regions[i, 3])
                res, chg, want, region = command(
                    strategy, settings.saturation, _lane_tuple(nominal_t, i), _lane_tuple(nominal_squared_t, i),
                    vehicle, gains, lower, upper, _lane_tuple(x_aw, i), lane(tilt, i), work[i], region,
                    _lane_tuple(awc_t, i))
                residual_a[0, i] = res
                for r in range(4):
                    regions[i, r] = region[r]
                    wrenches_a[2, r, i] = chg[r]  # the AWC terms, read back as lanes below
                    squared_a[1, r, i] = want[r]
            residual = view(residual_a)[0]
            change = (awc[0], awc[1], awc[2], awc[3])
            wanted = rotor_tuple(squared_cmd, vehicle)
        actuate(settings.saturation, nominal, change, wanted, vehicle, awc, squared_cmd, commanded, squared_now)
        deliver(settings.saturation, nominal, squared_now, vehicle, delivered)
        saturation_feedback(controller, settings.saturation, nominal, delivered, controller_flags)
        block_row = (step % WIND_BLOCK) * settings.substeps  # the wind, tabulated a block of steps at a time
        if block_row == 0:
            for i in range(WIDTH):
                if termination[i] != RUNNING:
                    continue
                k = flight[i]
                _lane_wind(step - start[i], 0, h, settings.substeps,
                           wind_tables[wind_table_rows[k]:wind_table_rows[k + 1]],
                           wind_series[wind_series_rows[k]:wind_series_rows[k + 1]], wind_scratch, wind_block_a, i)
        distance = math.sqrt((state[0] - goal[0]) ** 2 + (state[1] - goal[1]) ** 2 + (state[2] - goal[2]) ** 2)
        measure(metrics, settings.saturation, nominal_squared, squared_cmd, squared_now, vehicle, residual, gap,
                rotation[2, 2])
        if not still_running(state, distance, gap, step - oldest, settings.max_steps, settings.goal_tolerance,
                             _lanes_of(ended_a)):
            for i in range(WIDTH):  # some flight meets a termination: each decided as alone
                if termination[i] != RUNNING:
                    continue
                flown = step - start[i]
                code = terminate((state_a[0, i], state_a[1, i], state_a[2, i], state_a[3, i], state_a[4, i],
                                  state_a[5, i], state_a[6, i], state_a[7, i], state_a[8, i], state_a[9, i],
                                  state_a[10, i], state_a[11, i]), lane(distance, i), lane(gap, i), flown,
                                 settings.max_steps, settings.goal_tolerance)
                if code == RUNNING:
                    continue
                termination[i] = code
                ended_a[0, i] = 1.0
                running -= 1
                one = metrics_one
                for m in range(N_METRICS):
                    one[m] = metrics_a[m, i]
                finish_metrics(one, code, flown * h, lane(path_length, i), lane(distance, i), 0, h)
                for m in range(N_METRICS):
                    results[flight[i], m] = one[m]
            if running == 0 and queued == n_flights:
                break
            oldest = _oldest(termination, start, step)
        filter_step(filter_state, commanded_velocity, guidance, filter_scratch)
        if has_own_state(strategy):
            squared_cmd_t, squared_now_t = rotor_tuple(squared_cmd, vehicle), rotor_tuple(squared_now, vehicle)
            commanded_t = (commanded[0], commanded[1], commanded[2], commanded[3])
            for i in range(WIDTH):
                if termination[i] != RUNNING:
                    continue
                new = after_step(strategy, _lane_tuple(x_aw, i), _lane_tuple(squared_cmd_t, i),
                                 _lane_tuple(squared_now_t, i), _lane_tuple(commanded_t, i), vehicle, gains,
                                 lane(tilt, i), h)
                for r in range(4):
                    x_aw_a[r, i] = new[r]
        path_length = path_length + advance(state, trig, False, motor_speeds, target_speeds, squared_now, delivered,
                                            wind_block, block_row, vehicle, settings.substeps, substep)
        for i in range(3):
            position[i] = state[i]
        step += 1
    keep_alive((state_a, position_a, goal_a, rotation_a, q_matrix_a, velocities_a, filter_state_a, filter_scratch_a,
                desired_a, derivative_memory_a, torques_a, nominal_a, parts_a, wrenches_a, squared_a, motor_speeds_a,
                target_speeds_a, wind_block_a, metrics_a, x_aw_a, residual_a, first_a, ended_a))  # behind the views
    return step


def lane_key(scenario, packed, logging: bool):
    """What flights must share to fly in one group of lanes, or None if ``scenario`` cannot fly in lanes.

    ``packed`` is :func:`quadawc.sim.pack.pack`'s for the scenario. Flights with equal keys
    share their vehicle, gains, guidance, sensor directions, settings but the seed, and
    strategy (:func:`fly_lanes`). Lanes fly the paper's controller on the quad-X with all
    its rotors, without motor dynamics, with summary logging, compiled (not with
    ``NUMBA_DISABLE_JIT``).
    """
    import numba

    from quadawc.sim.controllers import PaperController
    from quadawc.sim.pack import flies_quad_x

    vehicle, settings = packed[2], packed[9]
    motors = getattr(has_motor_dynamics, "py_func", has_motor_dynamics)(vehicle)  # as the kernel decides it
    if (numba.config.DISABLE_JIT or logging or not flies_quad_x(scenario)
            or not isinstance(settings.controller, PaperController) or (settings.saturation and motors)):
        return None
    # Pickled: equal bytes only for equal types and bits (0.0 and -0.0, 1 and 1.0 differ), which
    # is what flying as alone asks; and pickle is C code, several times faster than a walk in Python.
    return pickle.dumps((packed[2], packed[3], packed[4], packed[5], settings._replace(seed=0), packed[10]),
                        protocol=pickle.HIGHEST_PROTOCOL)


def _rows(arrays: list) -> tuple[np.ndarray, np.ndarray]:
    """2-D arrays one after the other, and where each starts: (concatenated, int64 offsets of shape (n + 1,))."""
    rows = np.zeros(len(arrays) + 1, dtype=np.int64)
    rows[1:] = np.cumsum([a.shape[0] for a in arrays])
    return np.ascontiguousarray(np.concatenate(arrays), dtype=float), rows


def fly_group(packed: list) -> np.ndarray:
    """Fly packed flights of one :func:`lane_key` in lanes, :data:`WIDTH` at a time; their metrics, shape (n, N_METRICS).

    The flights take the lanes in their order, and a lane whose flight ends takes the next
    (:func:`fly_lanes`).
    """
    n = len(packed)
    if n < 1:
        raise ValueError("fly_group: expected at least one flight")
    first = packed[0]
    initial = np.ascontiguousarray(np.stack([p[0] for p in packed], axis=1), dtype=float)
    destination = np.ascontiguousarray(np.stack([p[1] for p in packed], axis=1), dtype=float)
    seeds = np.array([p[9].seed for p in packed], dtype=np.int64)
    results = np.empty((n, N_METRICS))
    shared_world = all(p[6].shape == first[6].shape and np.array_equal(p[6], first[6]) for p in packed)
    worlds, world_rows = _rows([p[6] for p in packed])
    tables, table_rows = _rows([p[7] for p in packed])
    series, series_rows = _rows([p[8] for p in packed])
    fly_lanes(initial, destination, first[2], first[3], first[4], first[5], worlds, world_rows, tables, table_rows,
              series, series_rows, first[9], seeds, first[10], shared_world, results)
    return results
