"""The stages of the closed loop of Figure 2, one compiled function each, in the order a control step runs them.

==========================  =========================================================  ==============
step of :func:`run_kernel`  what it does                                               equations
==========================  =========================================================  ==============
:func:`clearance`           the distance to the nearest solid (obstacles, ground)     -
:func:`pose`                sines and cosines of the attitude, R and Q at it           (3), (9)
``scan``, :func:`sense`     a range scan; its points registered in I                   Section 2.2
``repulsive_velocity``,     the repulsive, attractive and commanded velocities         (52)-(56)
:func:`guide`
``observe``                 what the controller sees of W and omega (strategy hook)    -
:func:`reference`           desired attitude and body rates, their derivatives        (49), (33)
:func:`nominal_wrench`      the nominal thrust and torques                             (11), (12)
``reachable``, ``command``  what a command may ask for; the strategy's command         (63), Rem. 4.1
:func:`actuate`             the command into arrays, the propellers' clip              (1)
:func:`lag`                 the propellers' motor lag over the first substep           -
:func:`deliver`             the wrench the propellers deliver                          (63)
:func:`measure`             the summary metrics of this step                           -
:func:`terminate`           whether the flight ends at this step, and why              -
:func:`log_row`             one row of the time series                                 -
``filter_step``,            the velocity filter and the strategy's own state           (58)
``after_step``
:func:`advance`             the vehicle over the control period                        (5)-(6), RK4
==========================  =========================================================  ==============

``scan`` is :func:`quadawc.model.sensor.scan`, ``repulsive_velocity`` and ``filter_step``
are in :mod:`quadawc.control.guidance`; ``observe``, ``reachable``, ``command`` and
``after_step`` are the strategy hooks of :mod:`quadawc.strategies.dispatch`, the only
place where a strategy is picked. The stages take arrays, scalars and tuples (4-tuples of
the wrench; per-rotor tuples of :func:`quadawc.model.saturation.rotor_slots` values), never
tuples of arrays (see :mod:`quadawc.sim.kernel` on reference counts). The same functions
fly four flights at once in SIMD lanes (:mod:`quadawc.sim.lanes`): given lanes and lane
views (:mod:`quadawc._lanes`) for numbers and arrays, so a choice that depends on a
flight's values is a select (``min``, ``max``, :func:`~quadawc._lanes.where`), not a
branch. Units are SI; the
state is (x, y, z, U, V, W, phi, theta, psi, omega1, omega2, omega3) as in
:mod:`quadawc.model.dynamics`.
"""

from __future__ import annotations

import math

from quadawc._jit import inline_jit, jit
from quadawc._lanes import all_lanes, any_lane, where
from quadawc.control.guidance import attractive_velocity
from quadawc.control.laws import (attitude_control, desired_attitude_trig, desired_body_rate, filtered_derivative,
                                  thrust_control)
from quadawc.model.actuators import motor_step
from quadawc.model.dynamics import STATE_SIZE, euler_rate_matrix_trig, rotation_matrix_trig
from quadawc.model.integrate import rk4_tuple_trig
from quadawc.model.saturation import rotor_limit, rotor_slots, saturate, wrench_from_squared_speeds
from quadawc.model.trig import sin_cos
from quadawc.model.world import world_clearance
from quadawc.sim.layout import (C_AWC, C_CLEARANCE, C_CMD, C_DELIVERED, C_DISTANCE, C_DZ, C_GAMMA_D, C_GUIDANCE,
                                C_MORE_SPEED, C_MORE_SPEED_CMD, C_NOMINAL, C_OMEGA_D, C_POINTS, C_RESIDUAL, C_SPEED,
                                C_SPEED_CMD, C_STATE, C_TIME, C_WIND, C_XD, COLLIDED, DIVERGED, M_CLEARANCE, M_MAX_CMD, M_MAX_SPEED, M_RESIDUAL,
                                M_SATURATED, M_TILT, REACHED, RUNNING, TIMED_OUT, TIPPED_OVER)

__all__ = ["clearance", "pose", "sense", "guide", "reference", "nominal_wrench", "actuate", "lag", "deliver", "measure", "terminate",
           "still_running", "log_row", "advance"]


@inline_jit
def clearance(state, world, ground_z, radius):
    """The distance from the vehicle's sphere to the nearest solid, the obstacles or the ground (m).

    The ground is the plane z = ``ground_z`` (k down; inf for none). NaN when the state
    is not finite, so that :func:`terminate` finds the flight diverged.
    """
    gap = world_clearance(state[0], state[1], state[2], world)
    gap = min(gap, ground_z - state[2])  # a select, not a branch: lanes of states too
    return gap - radius


@inline_jit
def pose(state, rotation, q_matrix):
    """R of eq. (3) and Q of eq. (9) at the state's attitude; returns its (sin, cos) of phi, theta, psi."""
    sf, cf = sin_cos(state[6])  # quadawc.model.trig: the same bits in SIMD lanes
    st, ct = sin_cos(state[7])
    sp, cp = sin_cos(state[8])
    rotation_matrix_trig(sf, cf, st, ct, sp, cp, rotation)
    euler_rate_matrix_trig(sf, cf, st, ct, q_matrix)
    return sf, cf, st, ct, sp, cp


@jit
def sense(n_points, scan_body, position, rotation, points):
    """The scan's ``n_points`` points (``scan_body``, in B) registered in I with the pose at the scan, into ``points``.

    The kernel scans first with :func:`quadawc.model.sensor.scan`. Kept in I, the points can
    be expressed relative to the vehicle's pose at any later step (the controller knows its
    state).
    """
    for j in range(n_points):
        for i in range(3):
            points[j, i] = (position[i] + rotation[0, i] * scan_body[j, 0] + rotation[1, i] * scan_body[j, 1]
                            + rotation[2, i] * scan_body[j, 2])


@jit
def guide(repulsive, position, destination, guidance, attractive, commanded):
    """The velocity command X_c = repulsive + attractive, eq. (52), into ``commanded`` (m/s, in I).

    ``repulsive`` is this step's repulsive velocity (55), which the kernel computes first
    with :func:`quadawc.control.guidance.repulsive_velocity` (a stage around that loop over
    the sensed points would have its arrays reference counted at every call);
    ``attractive`` receives the attractive velocity (56).
    """
    attractive_velocity(position, destination, guidance, attractive)
    for i in range(3):
        commanded[i] = repulsive[i] + attractive[i]


@inline_jit
def reference(first, state, seen_w, filter_state, yaw_trig, q_matrix, vehicle, gains, step, gamma_d, gamma_d_dot,
              omega_d, omega_d_dot, gamma_memory, omega_memory):
    """The attitude reference: Gamma_d (49), omega_d (33) and their filtered derivatives, into the four arrays.

    Parameters
    ----------
    first : bool
        The flight's first step: the differentiators start from the first desired values.
        (For flights in lanes, a lane mask: the lanes whose flight starts at this step.)
    state : ndarray, shape (12,)
    seen_w : float
        W as the controller sees it (:func:`quadawc.strategies.dispatch.observe`), m/s.
    filter_state : ndarray, shape (3, 4)
        The filter (58): column 3 the filtered velocity X_d, column 2 its derivative.
    yaw_trig : 2-tuple of float
        sin and cos of psi.
    q_matrix : ndarray, shape (3, 3)
        Q of eq. (9) at the attitude.
    vehicle : VehicleParams
    gains : ControlParams
    step : float
        The control step h (s).
    gamma_d, gamma_d_dot, omega_d, omega_d_dot : ndarray, shape (3,)
        Receive Gamma_d (rad), Gamma_d' (rad/s), omega_d (rad/s), omega_d' (rad/s^2).
    gamma_memory, omega_memory : ndarray, shape (3,)
        The filtered differentiators' states of Gamma_d and omega_d, advanced in place.
    """
    e_u = state[3] - filter_state[0, 3]
    e_v = state[4] - filter_state[1, 3]
    e_w = seen_w - filter_state[2, 3]
    desired_attitude_trig(
        filter_state[0, 2] - gains.k_u * e_u,
        filter_state[1, 2] - gains.k_v * e_v,
        filter_state[2, 2] - gains.k_w * e_w - vehicle.gravity,
        yaw_trig[0],
        yaw_trig[1],
        gamma_d,
    )
    if any_lane(first):  # a select, so that lanes whose flights start at different steps share the call
        for i in range(3):  # element by element: a slice copy compiles Numba's shape-error formatting (~1.5 s)
            gamma_memory[i] = where(first, gamma_d[i], gamma_memory[i])
    filtered_derivative(gamma_d, gamma_memory, gains.differentiator_gain, step, gamma_d_dot)
    desired_body_rate(q_matrix, (state[6], state[7], state[8]), gamma_d, gamma_d_dot, gains.k_gamma, omega_d)
    if any_lane(first):
        for i in range(3):
            omega_memory[i] = where(first, omega_d[i], omega_memory[i])
    filtered_derivative(omega_d, omega_memory, gains.differentiator_gain, step, omega_d_dot)


@inline_jit
def nominal_wrench(seen_w, seen_rates, filter_state, tilt, omega_d, omega_d_dot, vehicle, gains, tau_beta, tau_c,
                   nominal, parts):
    """The nominal wrench of (11)-(12), [T_beta + T_c, tau_beta + tau_c] (N, N m), into ``nominal``.

    ``seen_w`` and ``seen_rates`` (a 3-tuple) are W and omega as the controller sees them
    (:func:`quadawc.strategies.dispatch.observe`); ``tilt`` is
    c_phi c_theta; ``tau_beta`` and ``tau_c`` receive the torques' parts, ``parts`` (8,)
    all of them: T_beta, T_c, tau_beta, tau_c.
    """
    attitude_control(seen_rates, omega_d, omega_d_dot, vehicle, gains.k_omega, tau_beta, tau_c)
    t_beta, t_c = thrust_control(tilt, seen_w, filter_state[2, 3], filter_state[2, 2], vehicle, gains.k_w)
    nominal[0] = t_beta + t_c
    parts[0] = t_beta
    parts[1] = t_c
    for i in range(3):
        nominal[1 + i] = tau_beta[i] + tau_c[i]
        parts[2 + i] = tau_beta[i]
        parts[5 + i] = tau_c[i]


@inline_jit
def actuate(saturation, nominal, change, wanted, vehicle, awc, squared_cmd, commanded, squared):
    """The strategy's command into arrays, and the propellers' squared speeds it asks for, clipped.

    ``change`` (a 4-tuple) and ``wanted`` (per-rotor, :func:`quadawc.strategies.dispatch.command`) are the AWC terms and the
    commanded squared speeds; they go into ``awc`` and ``squared_cmd``, the command
    [nominal + AWC] into ``commanded``, and the commanded squared speeds clipped to
    [0, w_max^2], eq. (1), into ``squared``. Without saturation (Case 1) the nominal
    wrench is commanded and acts as it is.
    """
    for i in range(4):
        awc[i] = change[i]
        commanded[i] = nominal[i] + change[i] if saturation else nominal[i]
    for i in range(rotor_slots(vehicle)):
        squared_cmd[i] = wanted[i]
        squared[i] = saturate(wanted[i], 0.0, rotor_limit(vehicle, i)) if saturation else wanted[i]


@inline_jit
def lag(motor_speeds, target_speeds, squared, vehicle, substep):
    """Propellers with motor dynamics move from ``motor_speeds`` towards ``squared`` over ``substep`` (s).

    ``squared`` (the squared speeds asked for, (rad/s)^2) receives the squared speeds
    reached (:func:`quadawc.model.actuators.motor_step`); ``target_speeds`` the speeds
    asked for, which the later substeps of the step move towards (:func:`advance`).
    """
    for i in range(rotor_slots(vehicle)):
        target_speeds[i] = math.sqrt(squared[i])
    motor_step(motor_speeds, target_speeds, vehicle, substep)
    for i in range(rotor_slots(vehicle)):
        squared[i] = motor_speeds[i] * motor_speeds[i]


@inline_jit
def deliver(saturation, nominal, squared, vehicle, delivered):
    """The wrench the propellers deliver, eq. (63) of their squared speeds ``squared``, into ``delivered``.

    Without saturation (Case 1) the nominal wrench acts as it is.
    """
    if saturation:
        wrench_from_squared_speeds(squared, vehicle, delivered)
    else:
        for i in range(4):
            delivered[i] = nominal[i]


@inline_jit
def measure(metrics, saturation, nominal_squared, squared_cmd, squared, vehicle, residual, clearance, tilt_cosine):
    """Fold this step into the summary metrics (:data:`quadawc.sim.layout.METRICS`), in place.

    The largest speeds are kept squared until the flight ends (sqrt is monotone); a step
    counts as saturated when the nominal wrench, or the command the strategy made of it,
    is out of the propellers' reach (each rotor's limit, ``vehicle``). ``metrics[M_SATURATED]`` counts steps here.
    """
    out_of_reach = False
    for i in range(rotor_slots(vehicle)):
        max_squared = rotor_limit(vehicle, i)  # w_max^2, less for a limited or failed rotor
        metrics[M_MAX_CMD] = max(metrics[M_MAX_CMD], squared_cmd[i])
        metrics[M_MAX_SPEED] = max(metrics[M_MAX_SPEED], squared[i])
        # | rather than or: the same for booleans, and lane by lane for flights in lanes (quadawc._lanes)
        out_of_reach = (out_of_reach | (squared_cmd[i] < 0.0) | (squared_cmd[i] > max_squared)
                        | (nominal_squared[i] < 0.0) | (nominal_squared[i] > max_squared))
    if saturation:
        metrics[M_SATURATED] = where(out_of_reach, metrics[M_SATURATED] + 1.0, metrics[M_SATURATED])
    metrics[M_RESIDUAL] = max(metrics[M_RESIDUAL], residual)
    metrics[M_CLEARANCE] = min(metrics[M_CLEARANCE], clearance)
    metrics[M_TILT] = min(metrics[M_TILT], tilt_cosine)  # cos(tilt) = c_phi c_theta, the angle taken at the end


@inline_jit
def terminate(state, distance, clearance, step, max_steps, goal_tolerance):
    """The termination at this step's start (:mod:`quadawc.sim.layout`), or RUNNING.

    Diverged: a non-finite state, or one so large that the distance or the clearance is
    not a number (then arrival and collision could never be decided).
    """
    finite = math.isfinite(distance) and not math.isnan(clearance)
    phi, theta = state[6], state[7]
    for i in range(STATE_SIZE):
        finite = finite and math.isfinite(state[i])
    code = RUNNING
    if not finite:
        code = DIVERGED
    elif abs(phi) >= 0.5 * math.pi or abs(theta) >= 0.5 * math.pi:
        code = TIPPED_OVER
    elif clearance <= 0.0:
        code = COLLIDED
    elif distance <= goal_tolerance:
        code = REACHED
    elif step >= max_steps:
        code = TIMED_OUT
    return code


@inline_jit
def still_running(state, distance, clearance, step, max_steps, goal_tolerance, ended):
    """Whether :func:`terminate` would surely return RUNNING: no value near any termination (lanes too).

    The same tests as :func:`terminate`'s, each the other way round, combined with ``&``,
    so that for flights in lanes (:mod:`quadawc._lanes`) one check covers every lane; where
    it is false, :func:`terminate` decides. Returns a bool, or whether every lane runs.
    ``ended`` (a bool, or a lane mask) marks lanes whose values no longer matter (their
    flight has ended): they pass. For lanes, ``step`` is the step of the lane that has
    flown longest.
    """
    running = math.isfinite(distance) & (clearance > 0.0) & (distance > goal_tolerance)
    running = running & (abs(state[6]) < 0.5 * math.pi) & (abs(state[7]) < 0.5 * math.pi)
    for i in range(STATE_SIZE):
        running = running & math.isfinite(state[i])
    return all_lanes(running | ended) and step < max_steps


@jit
def log_row(log, row, time, state, wrenches, parts, residual, squared, filter_state, desired, velocities, n_points,
            n_inside, wind, distance, clearance):
    """Write one row of the time series (:data:`quadawc.sim.layout.COLUMNS`).

    ``wrenches`` (3, 4): commanded, delivered and AWC wrenches (N, N m); ``squared`` (3, rotor slots)
    the squared speeds, of which rows 1 (commanded) and 2 (delivered) are logged as speeds
    (rad/s, :func:`quadawc.model.saturation.propeller_speeds_from_squared`); ``desired``
    (4, 3): Gamma_d, Gamma_d', omega_d, omega_d'; ``velocities`` (3, 3): repulsive,
    attractive and commanded velocities (m/s).
    """
    out = log  # indexed as log[row, column]: no row view in the hot loop
    out[row, C_TIME] = time
    for i in range(STATE_SIZE):
        out[row, C_STATE + i] = state[i]
    for i in range(4):
        out[row, C_CMD + i] = wrenches[0, i]
        out[row, C_DELIVERED + i] = wrenches[1, i]
        out[row, C_DZ + i] = wrenches[0, i] - wrenches[1, i]
        out[row, C_AWC + i] = wrenches[2, i]
        out[row, C_SPEED_CMD + i] = math.sqrt(squared[1, i]) if squared[1, i] > 0.0 else 0.0
        out[row, C_SPEED + i] = math.sqrt(squared[2, i]) if squared[2, i] > 0.0 else 0.0
    for i in range(4, squared.shape[1]):  # rotors 5 to 8 of a layout that has them (NaN columns otherwise)
        out[row, C_MORE_SPEED_CMD + i - 4] = math.sqrt(squared[1, i]) if squared[1, i] > 0.0 else 0.0
        out[row, C_MORE_SPEED + i - 4] = math.sqrt(squared[2, i]) if squared[2, i] > 0.0 else 0.0
    for i in range(8):
        out[row, C_NOMINAL + i] = parts[i]
    out[row, C_RESIDUAL] = residual
    for i in range(3):
        out[row, C_XD + i] = filter_state[i, 3]
        out[row, C_XD + 3 + i] = filter_state[i, 2]
        out[row, C_GAMMA_D + i] = desired[0, i]
        out[row, C_GAMMA_D + 3 + i] = desired[1, i]
        out[row, C_OMEGA_D + i] = desired[2, i]
        out[row, C_OMEGA_D + 3 + i] = desired[3, i]
        out[row, C_GUIDANCE + i] = velocities[0, i]
        out[row, C_GUIDANCE + 3 + i] = velocities[1, i]
        out[row, C_GUIDANCE + 6 + i] = velocities[2, i]
        out[row, C_WIND + i] = wind[i]
    out[row, C_POINTS] = n_points
    out[row, C_POINTS + 1] = n_inside
    out[row, C_DISTANCE] = distance
    out[row, C_CLEARANCE] = clearance


@inline_jit
def advance(state, trig, motors, motor_speeds, target_speeds, squared, delivered, wind_block, block_row, vehicle,
            substeps, substep):
    """Integrate the vehicle over one control period: ``substeps`` RK4 steps of ``substep`` seconds.

    The wrench is held over each RK4 step, the wind force of ``wind_block`` (row
    ``block_row + k`` for the k-th) too; with ``motors`` (saturation and motor dynamics)
    the propellers move towards ``target_speeds`` at every substep after the first
    (:func:`lag` moved them over the first). ``trig`` is the attitude's (sin, cos) at the step's start. Returns the
    length of the path flown (m).
    """
    x0, y0, z0 = state[0], state[1], state[2]
    sf, cf, st, ct, sp, cp = trig
    for sub in range(substeps):
        if sub > 0 and motors:
            motor_step(motor_speeds, target_speeds, vehicle, substep)
            for i in range(rotor_slots(vehicle)):
                squared[i] = motor_speeds[i] * motor_speeds[i]
            wrench_from_squared_speeds(squared, vehicle, delivered)
        if sub > 0:  # the first substep's attitude trig is the step's, known
            sf, cf = sin_cos(state[6])
            st, ct = sin_cos(state[7])
            sp, cp = sin_cos(state[8])
        wind = (wind_block[block_row + sub, 0], wind_block[block_row + sub, 1], wind_block[block_row + sub, 2])
        new_state = rk4_tuple_trig(state, sf, cf, st, ct, sp, cp, delivered, wind, vehicle, substep)
        for i in range(STATE_SIZE):
            state[i] = new_state[i]
    return math.sqrt((state[0] - x0) ** 2 + (state[1] - y0) ** 2 + (state[2] - z0) ** 2)


