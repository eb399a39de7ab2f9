"""AWC gains K_A, K_a designed for the coupled propeller saturation, not for a mission.

The LMIs (20) and (36) admit every positive K_A and K_a (docs/design.md), so they do not
choose them; what a pair does is decided by the static map from the nominal wrench u_nom
to the wrench the propellers deliver,

    u_del(u_nom) = M clip(M^-1 (u_nom + u_A)),    u_A = -K Dz(u_nom + u_A),

under the AWC's deadzone reading (box or propeller, :mod:`quadawc.control.awc`). This module
evaluates that map exactly over a set of saturating commands and chooses the gains from
it (derivation in docs/design.md, "AWC gains for the coupled saturation"):

* Command set S (derived from the vehicle): thrust from the hover thrust m g to twice
  T_max = 4 k w_max^2, torques in 40 directions of the normalised torque space
  (tau_i / tau_i,max, the box limits) at fractions 0.1 ... 1 of the box, kept where some
  squared speed leaves [0, w_max^2].
* Torque survival of a command, s = <tau_del, tau_nom>_W / <tau_nom, tau_nom>_W with
  W = diag(1 / tau_i,max^2): 1 when the torque arrives whole, 0 when none arrives, < 0
  when it is reversed.
* Thrust given away: (T_clip - T_del) / (m g), the thrust the AWC takes beyond what plain
  per-propeller clipping (Case 2) delivers, as a fraction of the hover thrust.
* Design: maximise the mean torque survival over S subject to the worst thrust given away
  being at most the vehicle's thrust margin (T_max - m g) / (m g) (20 % for the paper's
  vehicle): the AWC may trade for attitude torque at most the thrust the vehicle has beyond
  hovering. The search is a log grid of K_A, K_a in [0.1, 100]; among the pairs within
  0.5 % of the best survival, the one nearest the paper's gains (K_A = 1, K_a = 7) in log
  distance is kept, so that a gain the analysis cannot tell apart keeps its printed value.

The exact loop on the propellers is solved here by enumerating its 81 regions with NumPy
(:func:`propeller_loop_exact`), independently of the compiled active-set solver of
:func:`quadawc.control.awc.solve_static_awc_loop`; on the box it is the closed form
u_A = -K (I + K)^-1 Dz_box(u_nom).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from quadawc.control.awc import loop_matrix, vehicle_box
from quadawc.model.vehicle import Vehicle

__all__ = ["AwcGainDesign", "command_set", "propeller_loop_exact", "box_loop_exact", "delivered_wrench",
           "survival", "design_awc_gains", "format_awc_design", "GRID", "PAPER_K_A", "PAPER_K_A_ATTITUDE"]

#: The gains of the grid search, for K_A and for K_a (K_a = k I), log-spaced.
GRID = tuple(float(v) for v in np.round(np.logspace(-1, 2, 16), 4))
PAPER_K_A, PAPER_K_A_ATTITUDE = 1.0, 7.0
_TIE = 0.005  # pairs within 0.5 % of the best mean survival are ties
_REGIONS = tuple(itertools.product((-1, 0, 1), repeat=4))


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=1)


def _box(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) channel limits of the box reading for [0, w_max^2] (N, N m), :func:`quadawc.control.awc.vehicle_box`."""
    lower, upper = vehicle_box(vehicle)
    return np.array(lower), np.array(upper)


def _clip_and_mix(vehicle: Vehicle, squared: np.ndarray) -> np.ndarray:
    """The wrench of squared speeds clipped to [0, w_max^2], eqs. (63)-(64) row by row (n, 4)."""
    return np.clip(squared, 0.0, vehicle.max_propeller_speed_rad_s ** 2) @ vehicle.mixer.T


def command_set(vehicle: Vehicle, *, thrusts: int = 12, directions: int = 40,
                fractions=(0.1, 0.25, 0.5, 0.75, 1.0)) -> np.ndarray:
    """The saturating nominal commands S, shape (n, 4) (N, N m); see the module."""
    _, upper = _box(vehicle)
    thrust = np.linspace(vehicle.hover_thrust_n, 2.0 * upper[0], thrusts)
    torque = np.concatenate([f * _fibonacci_sphere(directions) for f in fractions]) * upper[1:]
    commands = np.column_stack([np.repeat(thrust, len(torque)), np.tile(torque, (len(thrust), 1))])
    q = commands @ vehicle.inverse_mixer.T
    w2 = vehicle.max_propeller_speed_rad_s ** 2
    return commands[np.any((q < 0.0) | (q > w2), axis=1)]


def _loop_matrix(k_A: float, k_a: float) -> np.ndarray:
    """G = H' K H / 4 (:func:`quadawc.control.awc.loop_matrix`, its plain-Python body)."""
    return getattr(loop_matrix, "py_func", loop_matrix)(np.array([k_A, k_a, k_a, k_a]), np.empty((4, 4)))


def propeller_loop_exact(vehicle: Vehicle, commands: np.ndarray, k_A: float, k_a: float) -> np.ndarray:
    """Squared speeds q solving q + G (q - clip(q)) = M^-1 u_nom, by enumerating the 81 regions.

    In a region (each q_i below 0, inside, or above w_max^2) the loop is linear,
    (I + G D) q = q_nom + G r; the region whose solution lies in it is the answer (unique
    for positive gains). Returns shape (n, 4), NaN where no region fits (never for
    positive gains).
    """
    w2 = vehicle.max_propeller_speed_rad_s ** 2
    g = _loop_matrix(k_A, k_a)
    q_nom = np.asarray(commands, dtype=float) @ vehicle.inverse_mixer.T
    out = np.full_like(q_nom, np.nan)
    tol = 1e-9 * w2
    for region in _REGIONS:
        d = np.diag([0.0 if r == 0 else 1.0 for r in region])
        r = np.array([w2 if x == 1 else 0.0 for x in region])
        q = np.linalg.solve(np.eye(4) + g @ d, (q_nom + g @ r).T).T
        fits = np.ones(len(q), dtype=bool)
        for i, x in enumerate(region):
            fits &= (q[:, i] <= tol) if x == -1 else (q[:, i] >= w2 - tol) if x == 1 else (
                (q[:, i] >= -tol) & (q[:, i] <= w2 + tol))
        new = fits & np.isnan(out[:, 0])
        out[new] = q[new]
    return out


def box_loop_exact(vehicle: Vehicle, commands: np.ndarray, k_A: float, k_a: float) -> np.ndarray:
    """Squared speeds of u_nom + u_A with the exact box loop, u_A = -K (I + K)^-1 Dz_box(u_nom)."""
    lower, upper = _box(vehicle)
    commands = np.asarray(commands, dtype=float)
    k = np.array([k_A, k_a, k_a, k_a])
    command = commands - k / (1.0 + k) * (commands - np.clip(commands, lower, upper))
    return command @ vehicle.inverse_mixer.T


def delivered_wrench(vehicle: Vehicle, commands: np.ndarray, k_A: float, k_a: float, deadzone: str) -> np.ndarray:
    """The wrench the propellers deliver for each nominal command (exact loop), shape (n, 4)."""
    if deadzone == "box":
        q = box_loop_exact(vehicle, commands, k_A, k_a)
    elif deadzone == "propeller":
        q = propeller_loop_exact(vehicle, commands, k_A, k_a)
    else:
        raise ValueError(f"deadzone: expected 'box' or 'propeller', got {deadzone!r}")
    return _clip_and_mix(vehicle, q)


def survival(vehicle: Vehicle, commands: np.ndarray, delivered: np.ndarray,
             clipped: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(torque survival s, thrust given away relative to clipping / m g) per command; see the module.

    ``clipped`` is the wrench plain clipping delivers for ``commands`` (computed if not given).
    """
    _, upper = _box(vehicle)
    weight = 1.0 / upper[1:] ** 2
    nominal_torque, torque = commands[:, 1:], delivered[:, 1:]
    s = (torque * nominal_torque * weight).sum(axis=1) / (nominal_torque ** 2 * weight).sum(axis=1)
    if clipped is None:
        clipped = _clip_and_mix(vehicle, commands @ vehicle.inverse_mixer.T)
    given_away = (clipped[:, 0] - delivered[:, 0]) / vehicle.hover_thrust_n
    return s, given_away


@dataclass(frozen=True, eq=False)
class AwcGainDesign:
    """The AWC gains chosen from the saturation map, with what the analysis measured.

    Attributes
    ----------
    deadzone : str
        The reading designed for, "box" or "propeller".
    k_A, k_a : float
        The chosen gains (K_a = k_a I).
    torque_survival : float
        Mean torque survival over S with them.
    worst_thrust_given_away : float
        Largest thrust given away beyond clipping over S (fraction of m g).
    thrust_margin : float
        The bound on it, (T_max - m g) / (m g).
    clip_torque_survival : float
        Mean torque survival of plain clipping (K = 0) over S.
    paper_torque_survival, paper_thrust_given_away : float
        The same two numbers for the paper's gains (K_A = 1, K_a = 7).
    commands : int
        Size of S.
    grid : ndarray, shape (len(GRID), len(GRID), 2)
        [i, j] = (mean survival, worst thrust given away) for K_A = GRID[i], K_a = GRID[j].
    """

    deadzone: str
    k_A: float
    k_a: float
    torque_survival: float
    worst_thrust_given_away: float
    thrust_margin: float
    clip_torque_survival: float
    paper_torque_survival: float
    paper_thrust_given_away: float
    commands: int
    grid: np.ndarray


def _evaluate(vehicle, commands, clipped, k_A, k_a, deadzone):
    s, given = survival(vehicle, commands, delivered_wrench(vehicle, commands, k_A, k_a, deadzone), clipped)
    return float(s.mean()), float(given.max())


def design_awc_gains(vehicle: Vehicle | None = None, deadzone: str = "box", *, thrust_margin: float | None = None,
                     grid=GRID) -> AwcGainDesign:
    """Choose K_A, K_a for ``deadzone`` from the saturation map (see the module).

    Parameters
    ----------
    vehicle : Vehicle, optional
        The paper's by default.
    deadzone : {"box", "propeller"}
        The AWC's deadzone reading the gains are for.
    thrust_margin : float, optional
        Largest thrust the AWC may give away beyond clipping, as a fraction of m g
        (default: the vehicle's own margin (T_max - m g) / (m g)).
    grid : sequence of float
        The candidate gains, for K_A and for K_a.

    Raises
    ------
    ValueError
        For an unknown deadzone, or a margin that is not a positive number (a vehicle
        that cannot hover has none).
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    if deadzone not in ("box", "propeller"):
        raise ValueError(f"deadzone: expected 'box' or 'propeller', got {deadzone!r}")
    margin = (vehicle.max_thrust_n - vehicle.hover_thrust_n) / vehicle.hover_thrust_n
    if thrust_margin is None:
        thrust_margin = margin
    if not (isinstance(thrust_margin, (int, float)) and math.isfinite(thrust_margin) and thrust_margin > 0):
        raise ValueError(f"thrust_margin: must be a positive number (the vehicle's is (T_max - m g) / m g = "
                         f"{margin:.3g}), got {thrust_margin!r}")
    grid = np.asarray(grid, dtype=float)
    commands = command_set(vehicle)
    clipped = _clip_and_mix(vehicle, commands @ vehicle.inverse_mixer.T)  # plain clipping, once for the whole grid
    table = np.empty((len(grid), len(grid), 2))
    for i, k_A in enumerate(grid):
        for j, k_a in enumerate(grid):
            table[i, j] = _evaluate(vehicle, commands, clipped, k_A, k_a, deadzone)
    # Equal gains are plain clipping on the propellers and give no thrust away, so some pair qualifies.
    allowed = table[:, :, 1] <= thrust_margin + 1e-12
    best = table[:, :, 0][allowed].max()
    ties = allowed & (table[:, :, 0] >= best - _TIE * abs(best))
    distance = (np.log(grid[:, None] / PAPER_K_A) ** 2 + np.log(grid[None, :] / PAPER_K_A_ATTITUDE) ** 2)
    i, j = np.unravel_index(np.argmin(np.where(ties, distance, np.inf)), distance.shape)
    clip_s, _ = survival(vehicle, commands, clipped, clipped)
    paper_s, paper_given = _evaluate(vehicle, commands, clipped, PAPER_K_A, PAPER_K_A_ATTITUDE, deadzone)
    return AwcGainDesign(deadzone, float(grid[i]), float(grid[j]), float(table[i, j, 0]), float(table[i, j, 1]),
                         float(thrust_margin), float(clip_s.mean()), paper_s, paper_given, len(commands), table)


def format_awc_design(d: AwcGainDesign) -> str:
    """What ``quadawc design --awc-gains`` prints for one reading."""
    return "\n".join([
        f"AWC gains for the coupled saturation, {d.deadzone} deadzone (exact loop), over {d.commands} saturating "
        "commands:",
        f"  K_A = {d.k_A:g}, K_a = {d.k_a:g} I: mean torque survival {d.torque_survival:.3f}, worst thrust given "
        f"away beyond clipping {d.worst_thrust_given_away:.3f} m g (bound: the vehicle's margin {d.thrust_margin:.3f})",
        f"  paper's gains (K_A = 1, K_a = 7 I): survival {d.paper_torque_survival:.3f}, thrust given away "
        f"{d.paper_thrust_given_away:.3f} m g;  plain clipping: survival {d.clip_torque_survival:.3f}",
    ])
