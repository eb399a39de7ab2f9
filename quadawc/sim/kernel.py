"""The closed loop of Figure 2 (sensor, guidance, filter, control, AWC, saturation, vehicle).

:func:`run_kernel` is the compiled closed loop of one flight; :func:`pack` turns a
:class:`~quadawc.scenario.scenario.Scenario` into its arguments, and :class:`Result` holds what it
logged. The entry points :func:`quadawc.simulate` and :func:`quadawc.simulate_batch` are in
:mod:`quadawc.sim.runner`.

Timing. The controller runs every h = 1 / control_rate_hz seconds and holds its command
over the period (zero-order hold); the vehicle is integrated over the period with
``integration_substeps`` RK4 steps, the wind force held over each. The sensor scans every
``sensor_every`` control steps and the guidance recomputes X_c every ``guidance_every``
steps; the filter (58) is advanced exactly over each control step. Scanned points are
registered in I with the pose at the scan (the controller knows its state exactly), so
that the guidance can express them relative to the vehicle's current pose in B.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from quadawc._jit import jit
from quadawc.model.actuators import has_motor_dynamics, motor_step, reachable_squared_speeds
from quadawc.control.awc import BOX_DEADZONE, DEADZONES, LOOPS, loop_matrix, rows4, tuple4
from quadawc.control.laws import (
    ControlParams,
    attitude_control,
    desired_body_rate,
    differentiator_gain,
    filtered_derivative,
    thrust_control,
)
from quadawc.control.laws import desired_attitude_trig
from quadawc.model.dynamics import STATE_SIZE, euler_rate_matrix_trig, rotation_matrix_trig
from quadawc.control.guidance import GuidanceParams, attractive_velocity, filter_discretisation, filter_step, repulsive_velocity
from quadawc.model.integrate import rk4_tuple_trig
from quadawc.model.saturation import (hover_squared_speed, propeller_speeds_from_squared, saturate, squared_speeds_from_wrench,
                         wrench_from_squared_speeds)
from quadawc.strategies import CLIP, DYNAMIC, PAPER_STATIC, STRATEGIES
from quadawc.strategies import dynamic as dynamic_awc
from quadawc.strategies.dispatch import WORK_SIZE, allocate, family
from quadawc.scenario.scenario import Scenario
from quadawc.model.sensor import SCAN_WORK_ROWS, rays_per_azimuth, scan
from quadawc.model.wind import encode_wind, tabulate_wind
from quadawc.model.world import encode_world, world_clearance

__all__ = ["Termination", "Result", "run_kernel", "COLUMNS", "METRICS", "pack", "log_bytes"]


class Termination(enum.IntEnum):
    """Why a run ended."""

    REACHED = 0  #: within the goal tolerance of the destination
    COLLIDED = 1  #: the vehicle's sphere touched a solid
    TIPPED_OVER = 2  #: |roll| or |pitch| reached 90 deg (Assumption 2.1 violated)
    DIVERGED = 3  #: a state, or the distance to the destination or to an obstacle, became non-finite
    TIMED_OUT = 4  #: the simulated time reached the scenario's duration

    @property
    def label(self) -> str:
        return self.name.lower()



_STATE_NAMES = ("x", "y", "z", "U", "V", "W", "phi", "theta", "psi", "omega1", "omega2", "omega3")

#: Names of the logged time-series columns, in the kernel's order (SI units).
COLUMNS: tuple[str, ...] = (
    ("time",)
    + _STATE_NAMES
    + ("thrust_cmd", "tau1_cmd", "tau2_cmd", "tau3_cmd")  # commanded = nominal + AWC (N, N m)
    + ("thrust_delivered", "tau1_delivered", "tau2_delivered", "tau3_delivered")
    + ("dz_thrust", "dz_tau1", "dz_tau2", "dz_tau3")  # deadzone, eq. (2)
    + ("T_beta", "T_c", "tau_beta1", "tau_beta2", "tau_beta3", "tau_c1", "tau_c2", "tau_c3")
    + ("T_A", "tau_A1", "tau_A2", "tau_A3", "awc_residual")
    + ("w1_cmd", "w2_cmd", "w3_cmd", "w4_cmd", "w1", "w2", "w3", "w4")  # rad/s
    + ("U_d", "V_d", "W_d", "U_d_dot", "V_d_dot", "W_d_dot")
    + ("phi_d", "theta_d", "psi_d", "phi_d_dot", "theta_d_dot", "psi_d_dot")
    + ("omega_d1", "omega_d2", "omega_d3", "omega_d1_dot", "omega_d2_dot", "omega_d3_dot")
    + ("U_rep", "V_rep", "W_rep", "U_attr", "V_attr", "W_attr", "U_c", "V_c", "W_c")
    + ("sensed_points", "points_in_outer_ellipsoid")
    + ("wind_x", "wind_y", "wind_z", "distance_to_goal", "clearance")
)
_COL = {name: i for i, name in enumerate(COLUMNS)}
N_COLUMNS = len(COLUMNS)
C_TIME = _COL["time"]
C_STATE = _COL["x"]
C_CMD = _COL["thrust_cmd"]
C_DELIVERED = _COL["thrust_delivered"]
C_DZ = _COL["dz_thrust"]
C_NOMINAL = _COL["T_beta"]
C_AWC = _COL["T_A"]
C_RESIDUAL = _COL["awc_residual"]
C_SPEED_CMD = _COL["w1_cmd"]
C_SPEED = _COL["w1"]
C_XD = _COL["U_d"]
C_GAMMA_D = _COL["phi_d"]
C_OMEGA_D = _COL["omega_d1"]
C_GUIDANCE = _COL["U_rep"]
C_POINTS = _COL["sensed_points"]
C_WIND = _COL["wind_x"]
C_DISTANCE = _COL["distance_to_goal"]
C_CLEARANCE = _COL["clearance"]

#: Summary metrics the kernel computes for every run, logged or not (SI units).
METRICS: tuple[str, ...] = (
    "termination",  # Termination value
    "duration_s",  # simulated time at the end
    "path_length_m",  # flown path until the end
    "final_distance_m",  # distance to the destination at the end
    "max_propeller_speed_rad_s",  # largest commanded speed, before saturation
    "max_delivered_propeller_speed_rad_s",
    "max_awc_residual",  # largest residual of the AWC's algebraic loop (N, N m)
    "min_clearance_m",  # smallest distance between the vehicle's sphere and a solid
    "time_saturated_s",  # time with the nominal or the commanded wrench out of the propellers' reach
    "max_tilt_rad",  # largest angle between b3 and k
    "rows",  # rows of the time series written
)
N_METRICS = len(METRICS)
M_TERMINATION, M_TIME, M_PATH, M_DISTANCE, M_MAX_CMD, M_MAX_SPEED, M_RESIDUAL, M_CLEARANCE, M_SATURATED, M_TILT, \
    M_ROWS = range(N_METRICS)


#: Control steps whose wind forces the kernel tabulates at once (:func:`quadawc.model.wind.tabulate_wind`).
WIND_BLOCK = 256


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


@jit
def _log_row(log, row, time, state, commanded, delivered, nominal_parts, awc, residual, speeds_cmd, speeds,
             filter_state, gamma_d, gamma_d_dot, omega_d, omega_d_dot, repulsive, attractive, command,
             n_points, n_inside, wind, distance, clearance):
    out = log  # indexed as log[row, column]: no row view in the hot loop
    out[row, C_TIME] = time
    for i in range(STATE_SIZE):
        out[row, C_STATE + i] = state[i]
    for i in range(4):
        out[row, C_CMD + i] = commanded[i]
        out[row, C_DELIVERED + i] = delivered[i]
        out[row, C_DZ + i] = commanded[i] - delivered[i]
        out[row, C_AWC + i] = awc[i]
        out[row, C_SPEED_CMD + i] = speeds_cmd[i]
        out[row, C_SPEED + i] = speeds[i]
    for i in range(8):
        out[row, C_NOMINAL + i] = nominal_parts[i]
    out[row, C_RESIDUAL] = residual
    for i in range(3):
        out[row, C_XD + i] = filter_state[i, 3]
        out[row, C_XD + 3 + i] = filter_state[i, 2]
        out[row, C_GAMMA_D + i] = gamma_d[i]
        out[row, C_GAMMA_D + 3 + i] = gamma_d_dot[i]
        out[row, C_OMEGA_D + i] = omega_d[i]
        out[row, C_OMEGA_D + 3 + i] = omega_d_dot[i]
        out[row, C_GUIDANCE + i] = repulsive[i]
        out[row, C_GUIDANCE + 3 + i] = attractive[i]
        out[row, C_GUIDANCE + 6 + i] = command[i]
        out[row, C_WIND + i] = wind[i]
    out[row, C_POINTS] = n_points
    out[row, C_POINTS + 1] = n_inside
    out[row, C_DISTANCE] = distance
    out[row, C_CLEARANCE] = clearance


@jit
def run_kernel(initial_state, destination, vehicle, gains, guidance, directions, world, wind_table, wind_series,
               settings, strategy, log, metrics):
    """Fly one scenario; the compiled closed loop.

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
        Receives the summary metrics (:data:`METRICS`).

    Returns
    -------
    termination : int
        A :class:`Termination` value.
    rows : int
        Rows of ``log`` written.
    time : float
        Simulated time at the end (s).
    path_length : float
        Length of the flown path (m), summed over control steps.
    """
    h = settings.control_step
    sub_h = h / settings.substeps
    state = initial_state.copy()
    # Copies of parts of the state, kept current: passing slices would cost reference counting.
    position = state[0:3].copy()
    attitude = state[6:9].copy()
    body_rates = state[9:12].copy()
    rotation = np.empty((3, 3))
    q_matrix = np.empty((3, 3))
    n_rays = directions.shape[1]
    scan_body = np.empty((n_rays, 3))
    scan_work = np.empty((SCAN_WORK_ROWS, n_rays))
    points = np.empty((n_rays, 3))
    n_points = np.int64(0)
    n_inside = np.int64(0)
    rng = np.empty(1, dtype=np.int64)
    rng[0] = settings.seed % 2147483646 + 1
    filter_state = np.zeros((3, 4))
    filter_scratch = np.empty(4)
    repulsive = np.zeros(3)
    attractive = np.zeros(3)
    command = np.zeros(3)
    gamma_d = np.empty(3)
    gamma_d_dot = np.empty(3)
    gamma_memory = np.empty(3)
    omega_d = np.empty(3)
    omega_d_dot = np.empty(3)
    omega_memory = np.empty(3)
    tau_beta = np.empty(3)
    tau_c = np.empty(3)
    nominal = np.empty(4)
    nominal_parts = np.empty(8)
    awc = np.zeros(4)
    commanded = np.empty(4)
    delivered = np.empty(4)
    squared = np.empty(4)
    squared_cmd = np.empty(4)
    speeds = np.empty(4)
    speeds_cmd = np.empty(4)
    wind = np.zeros(3)
    wind_block = np.empty((WIND_BLOCK * settings.substeps, 3))
    awc_gains = np.empty(4)
    awc_gains[0] = gains.k_A
    for i in range(3):
        awc_gains[1 + i] = gains.k_a[i]
    awc_loop = np.empty((4, 4))
    loop_matrix(awc_gains, awc_loop)
    # The strategies take tuples (:func:`quadawc.strategies.dispatch.allocate`).
    awc_gains_t, awc_loop_t = tuple4(awc_gains), rows4(awc_loop)
    awc_work = np.empty(WORK_SIZE)
    region = (np.int64(0), np.int64(0), np.int64(0), np.int64(0))  # the static AWC's, kept between steps
    lower = np.zeros(4)
    upper = np.full(4, vehicle.max_squared_speed)
    rate_aware = strategy.code == PAPER_STATIC and strategy.option == 1
    # The static AWC's reading; a rate-aware AWC derives its box from the reachable speeds.
    reading = (gains.awc_deadzone, gains.awc_loop, rate_aware and not gains.awc_box_fixed)
    dynamic = strategy.code == DYNAMIC
    aw_state = np.zeros(4)  # the dynamic AWC's x_aw: (W, omega1, omega2, omega3) mismatch
    seen_rates = np.empty(3)
    nominal_squared = np.empty(4)
    lost_wrench = np.empty(4)
    motors = has_motor_dynamics(vehicle)
    hover_speed = math.sqrt(min(hover_squared_speed(vehicle), vehicle.max_squared_speed))
    motor_speeds = np.full(4, hover_speed)  # the vehicle starts in hover
    target_speeds = np.empty(4)
    position_before = np.empty(3)

    logging = log.shape[0] > 0
    max_cmd = 0.0
    max_speed = 0.0
    max_residual = 0.0
    min_clearance = math.inf
    saturated_steps = 0
    min_tilt_cosine = 1.0
    termination = 4  # TIMED_OUT unless something else happens first
    # np.int64(0), not 0: a literal 0 would compile the callees that take these twice.
    rows = np.int64(0)
    path_length = 0.0
    step = np.int64(0)
    time = 0.0
    distance = 0.0
    clearance = 0.0
    while True:
        time = step * h
        clearance = world_clearance(state[0], state[1], state[2], world) - vehicle.radius
        # The attitude's sines and cosines, once per step for eq. (3), (9), (12) and (49).
        sf, cf = math.sin(state[6]), math.cos(state[6])
        st, ct = math.sin(state[7]), math.cos(state[7])
        sp, cp = math.sin(state[8]), math.cos(state[8])
        rotation_matrix_trig(sf, cf, st, ct, sp, cp, rotation)
        euler_rate_matrix_trig(sf, cf, st, ct, q_matrix)
        # Sensor: points in B, registered in I with the pose at the scan.
        if step % settings.sensor_every == 0:
            n_points = scan(position, rotation, directions, settings.rays_per_azimuth, settings.sensor_range,
                            settings.noise_std, world, rng, scan_work, scan_body)
            for j in range(n_points):
                for i in range(3):
                    points[j, i] = (state[i] + rotation[0, i] * scan_body[j, 0] + rotation[1, i] * scan_body[j, 1]
                                    + rotation[2, i] * scan_body[j, 2])
        # Guidance, eq. (52).
        if step % settings.guidance_every == 0:
            n_inside = repulsive_velocity(points, n_points, position, rotation, guidance, repulsive)
            attractive_velocity(position, destination, guidance, attractive)
            for i in range(3):
                command[i] = repulsive[i] + attractive[i]
        # The dynamic AWC's controller sees y - x_aw (W and omega); the others see y.
        seen_w = state[5] - aw_state[0] if dynamic else state[5]
        for i in range(3):
            seen_rates[i] = body_rates[i] - aw_state[1 + i] if dynamic else body_rates[i]
        # Desired attitude (49) from the filtered velocities and their derivatives (58).
        e_u = state[3] - filter_state[0, 3]
        e_v = state[4] - filter_state[1, 3]
        e_w = seen_w - filter_state[2, 3]
        desired_attitude_trig(
            filter_state[0, 2] - gains.k_u * e_u,
            filter_state[1, 2] - gains.k_v * e_v,
            filter_state[2, 2] - gains.k_w * e_w - vehicle.gravity,
            sp,
            cp,
            gamma_d,
        )
        if step == 0:
            for i in range(3):  # element by element: a slice copy compiles Numba's shape-error formatting (~1.5 s)
                gamma_memory[i] = gamma_d[i]
        filtered_derivative(gamma_d, gamma_memory, gains.differentiator_gain, h, gamma_d_dot)
        desired_body_rate(q_matrix, attitude, gamma_d, gamma_d_dot, gains.k_gamma, omega_d)
        if step == 0:
            for i in range(3):
                omega_memory[i] = omega_d[i]
        filtered_derivative(omega_d, omega_memory, gains.differentiator_gain, h, omega_d_dot)
        # Attitude (11) and thrust (12) control, nominal parts.
        attitude_control(seen_rates, omega_d, omega_d_dot, vehicle, gains.k_omega, tau_beta, tau_c)
        t_beta, t_c = thrust_control(cf * ct, seen_w, filter_state[2, 3], filter_state[2, 2],
                                     vehicle, gains.k_w)
        nominal[0] = t_beta + t_c
        nominal_parts[0] = t_beta
        nominal_parts[1] = t_c
        for i in range(3):
            nominal[1 + i] = tau_beta[i] + tau_c[i]
            nominal_parts[2 + i] = tau_beta[i]
            nominal_parts[5 + i] = tau_c[i]
        # Saturation handling (quadawc.strategies) and the propellers (quadawc.model.actuators).
        residual = 0.0
        if settings.saturation:
            if rate_aware:
                reachable_squared_speeds(motor_speeds, vehicle, h, lower, upper)
            squared_speeds_from_wrench(nominal, vehicle, nominal_squared)  # eq. (63) of the nominal wrench
            if strategy.code == CLIP:  # the common case, without the dispatcher's call
                for i in range(4):
                    squared_cmd[i] = nominal_squared[i]
                    awc[i] = 0.0
            else:
                residual, change, wanted, region = allocate(
                    strategy, tuple4(nominal), vehicle, awc_gains_t, awc_loop_t, tuple4(lower), tuple4(upper),
                    tuple4(aw_state), gains.dynamic_rates, cf * ct, awc_work, region, gains.awc_box_lower,
                    gains.awc_box_upper, reading, tuple4(awc))
                for i in range(4):
                    awc[i] = change[i]
                    squared_cmd[i] = wanted[i]
            for i in range(4):
                commanded[i] = nominal[i] + awc[i]
                squared[i] = saturate(squared_cmd[i], 0.0, vehicle.max_squared_speed)
            if motors:  # the first substep's propellers: they move towards the command first
                for i in range(4):
                    target_speeds[i] = math.sqrt(squared[i])
                motor_step(motor_speeds, target_speeds, vehicle, sub_h)
                for i in range(4):
                    squared[i] = motor_speeds[i] * motor_speeds[i]
            wrench_from_squared_speeds(squared, vehicle, delivered)
        else:  # Case 1: the commanded wrench acts as it is
            for i in range(4):
                awc[i] = 0.0
                commanded[i] = nominal[i]
                delivered[i] = nominal[i]
            squared_speeds_from_wrench(commanded, vehicle, squared_cmd)
            for i in range(4):
                squared[i] = squared_cmd[i]
        # The wind at this step's integration times, tabulated a block of steps at a time.
        block_row = (step % WIND_BLOCK) * settings.substeps
        if block_row == 0:
            tabulate_wind(step, h, settings.substeps, wind_table, wind_series, wind_block)
        for i in range(3):
            wind[i] = wind_block[block_row, i]
        distance = math.sqrt((state[0] - destination[0]) ** 2 + (state[1] - destination[1]) ** 2
                             + (state[2] - destination[2]) ** 2)
        for i in range(4):  # squared speeds: sqrt (monotone) is taken once, at the end
            max_cmd = max(max_cmd, squared_cmd[i])
            max_speed = max(max_speed, squared[i])
        if settings.saturation:
            # Saturated: the nominal wrench, or the command the strategy made of it, is out of reach.
            for i in range(4):
                if (squared_cmd[i] < 0.0 or squared_cmd[i] > vehicle.max_squared_speed or nominal_squared[i] < 0.0
                        or nominal_squared[i] > vehicle.max_squared_speed):
                    saturated_steps += 1
                    break
        max_residual = max(max_residual, residual)
        min_clearance = min(min_clearance, clearance)
        min_tilt_cosine = min(min_tilt_cosine, rotation[2, 2])  # cos(tilt) = c_phi c_theta
        # Terminations, checked on the state at this step's start.
        # Diverged: a non-finite state, or one so large that the distance or the clearance is
        # not a number (then arrival and collision could never be decided).
        finite = math.isfinite(distance) and not math.isnan(clearance)
        for i in range(STATE_SIZE):
            if not math.isfinite(state[i]):
                finite = False
        if not finite:
            termination = 3
        elif abs(state[6]) >= 0.5 * math.pi or abs(state[7]) >= 0.5 * math.pi:
            termination = 2
        elif clearance <= 0.0:
            termination = 1
        elif distance <= settings.goal_tolerance:
            termination = 0
        elif step >= settings.max_steps:
            termination = 4
        else:
            termination = -1
        # Every log_every-th step is logged, and the last one.
        if logging and (step % settings.log_every == 0 or termination >= 0):
            propeller_speeds_from_squared(squared_cmd, speeds_cmd)
            propeller_speeds_from_squared(squared, speeds)
            _log_row(log, rows, time, state, commanded, delivered, nominal_parts, awc, residual, speeds_cmd, speeds,
                     filter_state, gamma_d, gamma_d_dot, omega_d, omega_d_dot, repulsive, attractive, command,
                     n_points, n_inside, wind, distance, clearance)
            rows += 1
        if termination >= 0:
            break
        # Advance the filter (58) and the vehicle over one control period.
        filter_step(filter_state, command, guidance, filter_scratch)
        for i in range(3):
            position_before[i] = state[i]
        if dynamic:
            dynamic_awc.lost_wrench(squared_cmd, squared, commanded, vehicle, gains.awc_box_lower, gains.awc_box_upper,
                                    gains.awc_deadzone == BOX_DEADZONE, lost_wrench)
            dynamic_awc.update(aw_state, lost_wrench, gains.dynamic_rates, vehicle, cf * ct, h)
        for sub in range(settings.substeps):
            if sub > 0 and motors and settings.saturation:
                motor_step(motor_speeds, target_speeds, vehicle, sub_h)
                for i in range(4):
                    squared[i] = motor_speeds[i] * motor_speeds[i]
                wrench_from_squared_speeds(squared, vehicle, delivered)
            if sub > 0:  # the first substep's wind and attitude trig are the step's, known above
                for i in range(3):
                    wind[i] = wind_block[block_row + sub, i]
                sf, cf = math.sin(state[6]), math.cos(state[6])
                st, ct = math.sin(state[7]), math.cos(state[7])
                sp, cp = math.sin(state[8]), math.cos(state[8])
            new_state = rk4_tuple_trig(state, sf, cf, st, ct, sp, cp, delivered, wind, vehicle, sub_h)
            for i in range(STATE_SIZE):
                state[i] = new_state[i]
        for i in range(3):
            position[i] = state[i]
            attitude[i] = state[6 + i]
            body_rates[i] = state[9 + i]
        path_length += math.sqrt((state[0] - position_before[0]) ** 2 + (state[1] - position_before[1]) ** 2
                                 + (state[2] - position_before[2]) ** 2)
        step += 1
    metrics[M_TERMINATION] = termination
    metrics[M_TIME] = time
    metrics[M_PATH] = path_length
    metrics[M_DISTANCE] = distance
    metrics[M_MAX_CMD] = math.sqrt(max_cmd)
    metrics[M_MAX_SPEED] = math.sqrt(max_speed)
    metrics[M_RESIDUAL] = max_residual
    metrics[M_CLEARANCE] = min_clearance
    metrics[M_SATURATED] = saturated_steps * h
    metrics[M_TILT] = math.acos(max(-1.0, min(1.0, min_tilt_cosine)))
    metrics[M_ROWS] = rows
    return termination, rows, time, path_length


@dataclass(frozen=True, eq=False)
class Result:
    """The outcome of one flight.

    Attributes
    ----------
    scenario : Scenario
    termination : Termination
    duration_s : float
        Simulated time until the run ended (s).
    path_length_m : float
        Length of the path flown until the run ended (m).
    data : ndarray, shape (n_samples, len(columns))
        Logged time series, SI units (see :data:`COLUMNS`); no rows when the run was
        made with ``log="summary"``.
    metrics : dict
        The kernel's summary metrics (:data:`METRICS`), computed at every control step
        whatever was logged.
    columns : tuple of str
    """

    scenario: Scenario
    termination: Termination
    duration_s: float
    path_length_m: float
    data: np.ndarray = field(repr=False)
    metrics: dict = field(repr=False, default_factory=dict)
    columns: tuple[str, ...] = COLUMNS

    @classmethod
    def from_kernel(cls, scenario: Scenario, metrics: np.ndarray, data: np.ndarray) -> "Result":
        values = {name: float(metrics[i]) for i, name in enumerate(METRICS)}
        return cls(
            scenario=scenario,
            termination=Termination(int(metrics[M_TERMINATION])),
            duration_s=values["duration_s"],
            path_length_m=values["path_length_m"],
            data=data,
            metrics=values,
        )

    def column(self, name: str) -> np.ndarray:
        """One logged series by name (see :data:`COLUMNS`)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {', '.join(self.columns)}") from None

    def columns_of(self, *names: str) -> np.ndarray:
        """Several series, shape (n_samples, len(names))."""
        return np.stack([self.column(n) for n in names], axis=1)

    @property
    def time(self) -> np.ndarray:
        return self.column("time")

    @property
    def positions(self) -> np.ndarray:
        """Positions in I (m), shape (n_samples, 3)."""
        return self.columns_of("x", "y", "z")

    @property
    def reached(self) -> bool:
        return self.termination is Termination.REACHED

    @property
    def final_distance_m(self) -> float:
        """Distance to the destination at the end of the run (m)."""
        return self.metrics["final_distance_m"]

    @property
    def max_commanded_propeller_speed_rad_s(self) -> float:
        """Largest commanded propeller speed, before saturation (rad/s)."""
        return self.metrics["max_propeller_speed_rad_s"]

    @property
    def max_delivered_propeller_speed_rad_s(self) -> float:
        """Largest propeller speed the vehicle received (rad/s)."""
        return self.metrics["max_delivered_propeller_speed_rad_s"]

    @property
    def max_awc_residual(self) -> float:
        """Largest residual of the AWC algebraic loop over the run (N, N m)."""
        return self.metrics["max_awc_residual"]

    def summary(self) -> dict:
        """Headline numbers as a JSON-ready dict (non-finite numbers become None)."""
        values = {"termination": self.termination.label}
        for name in METRICS:
            if name not in ("termination", "rows"):
                value = self.metrics[name]
                values[name] = value if math.isfinite(value) else None
        return values

    def to_dataframe(self):
        """The time series as a :class:`pandas.DataFrame`, one column per logged signal."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=list(self.columns))

    def save(self, path: str | Path) -> Path:
        """Write the time series as CSV (``.csv``) or Parquet (``.parquet``)."""
        path = Path(path)
        frame = self.to_dataframe()
        if path.suffix == ".csv":
            frame.to_csv(path, index=False)
        elif path.suffix == ".parquet":
            frame.to_parquet(path, index=False)
        else:
            raise ValueError(f"{path}: expected a .csv or .parquet file name")
        return path


def _max_steps(simulation) -> int:
    """Control steps of the longest flight: the duration over the control step, rounded up."""
    return int(math.ceil(simulation.duration_s / simulation.control_step_s - 1e-9))


def _settings(scenario: Scenario, log_every: int) -> SimulationParams:
    sim = scenario.simulation
    h = sim.control_step_s
    return SimulationParams(
        h, sim.integration_substeps, _max_steps(sim),
        sim.steps_per(scenario.guidance.rate_hz, "guidance.rate_hz"),
        sim.steps_per(scenario.sensor.rate_hz, "sensor.rate_hz"), sim.goal_tolerance_m, log_every,
        scenario.saturation,
        float(scenario.sensor.range_m),
        float(scenario.sensor.range_noise_std_m), int(scenario.sensor.seed), rays_per_azimuth(scenario.sensor),
    )


def pack(scenario: Scenario, log_every: int | None = None):
    """The compiled kernel's arguments for ``scenario`` (without the log and metrics arrays).

    Every array is the run's own: runs on other threads share none of them, so the
    reference counts the kernel's calls touch never bounce between cores.
    """
    h = scenario.simulation.control_step_s
    phi, gamma = filter_discretisation(scenario.guidance.filter_poles, h)
    g = scenario.guidance
    guidance = GuidanceParams(
        *g.inner_semi_axes_m, *g.outer_semi_axes_m, g.desired_speed_m_s, g.stopping_distance_m,
        g.max_potential_m_s, phi.copy(), gamma.copy(),  # writable copies: one kernel type for single and batch
    )
    k = scenario.gains
    gains = ControlParams(
        np.array(k.k_omega), np.array(k.k_a), k.k_w, k.k_A, np.array(k.k_gamma), k.k_u, k.k_v,
        differentiator_gain(k.derivative_time_constant_s, h), np.array(k.dynamic_awc_rates),
        DEADZONES[scenario.awc_deadzone], LOOPS[scenario.awc_loop], *scenario.awc_box(),
        scenario.awc_box_limits is not None,
    )
    initial = np.zeros(STATE_SIZE)
    initial[0:3] = scenario.start_m
    return (
        initial, np.array(scenario.destination_m), scenario.vehicle.params(), gains, guidance,
        np.ascontiguousarray(scenario.sensor.directions().T), encode_world(scenario.obstacles),
        *encode_wind(scenario.wind, scenario.simulation.duration_s),
        _settings(scenario, scenario.simulation.log_every if log_every is None else log_every),
        family(STRATEGIES[scenario.strategy].code, STRATEGIES[scenario.strategy].option),
    )


def log_bytes(scenario: Scenario, log=None) -> int:
    """Bytes of the time series a flight of ``scenario`` keeps with ``log`` (as :func:`quadawc.simulate` takes it)."""
    every, logging = _resolve_log(scenario, log)
    return _rows(_max_steps(scenario.simulation), every, logging) * N_COLUMNS * 8


def _rows(max_steps: int, log_every: int, logging: bool) -> int:
    """Rows of the time series: every ``log_every``-th step and the last one (0 without logging)."""
    return max_steps // log_every + 2 if logging else 0


def _log_rows(settings: SimulationParams, logging: bool) -> int:
    return _rows(settings.max_steps, settings.log_every, logging)


def _resolve_log(scenario: Scenario, log) -> tuple[int, bool]:
    """(log_every, logging) for a ``log`` choice: "full", "summary" or an integer k."""
    if log is None:
        return scenario.simulation.log_every, True
    if log == "full":
        return 1, True
    if log == "summary":
        return 1, False
    if isinstance(log, int) and not isinstance(log, bool) and log >= 1:
        return log, True
    raise ValueError(f"log: expected 'full', 'summary' or a positive integer k, got {log!r}")
