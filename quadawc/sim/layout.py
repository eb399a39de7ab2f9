"""What the closed loop writes: why a flight ended, its time series' columns, its summary metrics.

The compiled kernel (:mod:`quadawc.sim.kernel`) writes a flight's time series row by row,
one column per name of :data:`COLUMNS` (SI units; :data:`LOG_COLUMNS` for a vehicle of
another rotor layout, with its rotors 5 to 8), and its summary into an array laid out
as :data:`METRICS`; the ``C_*`` and ``M_*`` constants are the positions it writes at.
"""

from __future__ import annotations

import enum

__all__ = ["Termination", "COLUMNS", "LOG_COLUMNS", "EXTRA_ROTOR_COLUMNS", "METRICS", "kept_columns", "N_COLUMNS", "N_METRICS", "RUNNING", "REACHED", "COLLIDED",
           "TIPPED_OVER", "DIVERGED", "TIMED_OUT"]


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


#: The termination codes as the compiled kernel uses them (plain ints), and RUNNING: no termination yet.
REACHED, COLLIDED, TIPPED_OVER, DIVERGED, TIMED_OUT = (int(t) for t in Termination)
RUNNING = -1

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
    # PX4's cascade (controller = "px4"; zero for the paper's controller): 1 where the saturation
    # flags froze the rate integrator of body axis x, y, z this step, or the vertical velocity
    # integrator was frozen; the rate integrators after the step (normalised torque).
    + ("px4_rate_frozen_x", "px4_rate_frozen_y", "px4_rate_frozen_z", "px4_vertical_frozen")
    + ("px4_rate_integral_x", "px4_rate_integral_y", "px4_rate_integral_z")
)
N_COLUMNS = len(COLUMNS)
#: The columns of rotors 5 to 8 (rad/s, as w1..w4), after :data:`COLUMNS` in the log of a
#: vehicle of another rotor layout than the quad-X (:data:`LOG_COLUMNS`); its result keeps those
#: of its own rotors (:func:`kept_columns`).
EXTRA_ROTOR_COLUMNS = ("w5_cmd", "w6_cmd", "w7_cmd", "w8_cmd", "w5", "w6", "w7", "w8")
LOG_COLUMNS = COLUMNS + EXTRA_ROTOR_COLUMNS
N_LOG_COLUMNS = len(LOG_COLUMNS)
_COL = {name: i for i, name in enumerate(LOG_COLUMNS)}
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
C_CONTROLLER = _COL["px4_rate_frozen_x"]
C_MORE_SPEED_CMD = _COL["w5_cmd"]
C_MORE_SPEED = _COL["w5"]
#: Columns the controller writes from :data:`C_CONTROLLER` on (:mod:`quadawc.sim.controllers`).
CONTROLLER_COLUMNS = N_COLUMNS - C_CONTROLLER


def kept_columns(rotors: int) -> list[int]:
    """Indices into :data:`LOG_COLUMNS` of the columns a flight with ``rotors`` rotors has: its own rotors' only."""
    absent = {f"w{i}{suffix}" for i in range(rotors + 1, 9) for suffix in ("", "_cmd")}
    return [i for i, name in enumerate(LOG_COLUMNS) if name not in absent]

#: Summary metrics the kernel computes for every run, logged or not (SI units).
METRICS: tuple[str, ...] = (
    "termination",  # Termination value
    "duration_s",  # simulated time at the end
    "path_length_m",  # flown path until the end
    "final_distance_m",  # distance to the destination at the end
    "max_commanded_propeller_speed_rad_s",  # largest commanded speed, before saturation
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
