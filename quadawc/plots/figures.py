"""Figures of flights: the paper's Figures 6-14 and the same plots for any run.

All functions take :class:`~quadawc.sim.kernel.Result` objects and return a Matplotlib
:class:`~matplotlib.figure.Figure`, written as a PNG where a ``path`` is given. They draw
on figures made without pyplot (no backend is chosen, no window opens, nothing is left
registered) and inside ``matplotlib.rc_context(STYLE)``: importing this module and
calling its functions leave Matplotlib's global state as it was. Single-axes plots take an
``ax`` to draw into instead. Heights are drawn upwards: the plots show altitude -z, since
the inertial k axis points down.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Sequence

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from quadawc.model.world import BOX, SPHERE, Box, Cylinder, Sphere, encode_world
from quadawc.plots.flight import rotor_count

__all__ = [
    "CASE_COLORS",
    "PROPELLER_COLORS",
    "STYLE",
    "cube_limits",
    "plot_trajectories",
    "plot_propeller_speeds",
    "plot_distance",
    "plot_velocities",
    "plot_euler_angles",
    "plot_top_view",
    "plot_strategy_trajectories",
    "plot_gust_sweep",
    "plot_largest_gust",
    "draw_obstacle",
    "draw_obstacles",
    "obstacles_near",
    "MOST_OBSTACLES_3D",
]

#: Colours of the paper's cases (Figure 6: Case 1 green, Case 2 blue), and Case 3 red (box
#: reading of the AWC's deadzone) or purple (propeller reading).
CASE_COLORS = {1: "#2ca02c", 2: "#1f77b4", 3: "#d62728", "3-propeller": "#9467bd"}
#: Colours of propellers 1 to 8 (a quad's four first, as they always were).
PROPELLER_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
#: The most obstacles drawn in 3-D (the figures, the replays, the viewer page): those nearest the
#: flown path. Each is a surface of 6 to 420 polygons that Matplotlib sorts and draws at every
#: draw (before this cap, 1000 obstacles took ``quadawc run``'s figures 12 s and 540 MB, and
#: 10,000 did not fit in 2.4 GB).
MOST_OBSTACLES_3D = 200
#: The largest obstacle extent and coordinate drawn (m): a solid beyond it is left out of drawings.
DRAWN_M = 1e6

#: The rcParams every figure of this module is drawn with (inside ``matplotlib.rc_context``).
STYLE = {
    "figure.dpi": 110,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.frameon": False,
}


def literal(text) -> str:
    """``text`` drawn as written: Matplotlib reads what lies between two ``$`` as mathtext,
    and a name given by the user (a scenario's, a campaign's, an axis label) may hold them."""
    return str(text).replace("$", r"\$")


def _styled(function):
    """Run a plotting function inside ``rc_context(STYLE)``: the style applies to its figure only."""
    @functools.wraps(function)
    def styled(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return function(*args, **kwargs)
    return styled


def _plottable(result):
    """The result up to the last sample whose state is finite and of sane size (a diverged run)."""
    import dataclasses

    state = result.data[:, 1:13]
    with np.errstate(invalid="ignore"):
        sane = np.all(np.isfinite(state) & (np.abs(state) < 1e6), axis=1)
    bad = np.flatnonzero(~sane)
    if bad.size == 0:
        return result
    return dataclasses.replace(result, data=result.data[: max(int(bad[0]), 1)])


def _color(result, index: int) -> str:
    case = result.scenario.case
    if case == 3 and result.scenario.awc_deadzone == "propeller":
        return CASE_COLORS["3-propeller"]
    return CASE_COLORS.get(case, f"C{index}") if case is not None else f"C{index}"


def _panels(results, labels) -> tuple[list, list[str]]:
    """``results`` as a list (one Result, or several) and a label for each ('' for one)."""
    if isinstance(results, (list, tuple)):
        results = list(results)
        labels = [literal(n) for n in (labels if labels is not None else [r.scenario.name for r in results])]
        if len(labels) != len(results):
            raise ValueError(f"labels: expected {len(results)}, got {len(labels)}")
        return results, labels
    return [results], [literal(labels[0]) if labels else ""]


def _shade_wind(ax, result) -> None:
    for model in result.scenario.wind:
        start, end = getattr(model, "start_s", None), getattr(model, "end_s", None)
        if start is not None and end is not None and start < result.duration_s:
            ax.axvspan(start, min(end, result.duration_s), color="0.85", alpha=0.5, lw=0, zorder=0)


def bounding_spheres(world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres (n, 3) and radii (n,) (m) of spheres holding each obstacle of an encoded ``world`` (n, 8)."""
    kind = world[:, 0]
    centres = world[:, 1:4].copy()
    with np.errstate(all="ignore"):  # absurd sizes become inf: such obstacles are not drawn
        radii = np.where(kind == SPHERE, world[:, 4], 0.0)
        radii = np.where(kind == BOX, np.sqrt(np.sum(world[:, 4:7] ** 2, axis=1)), radii)
        cylinder = ~np.isin(kind, (SPHERE, BOX))
        centres[cylinder, 2] = 0.5 * (world[cylinder, 5] + world[cylinder, 6])
        radii = np.where(cylinder, np.hypot(world[:, 4], 0.5 * (world[:, 6] - world[:, 5])), radii)
    return centres, radii


def obstacles_near(obstacles, points, most: int | None = MOST_OBSTACLES_3D,
                   within_m: float | None = None) -> tuple[tuple, int]:
    """The obstacles to draw: at most ``most``, those nearest the ``points`` (m, the flown paths), in their order.

    The distance is from the points to each obstacle's bounding sphere (a lower bound of the
    true one). Obstacles larger than :data:`DRAWN_M`, or placed beyond it, are left out; with
    ``within_m``, so are those whose bounding sphere comes no closer than that to any point.
    Returns the obstacles kept and how many there are in all.
    """
    from scipy.spatial import cKDTree

    obstacles = tuple(obstacles)
    if not obstacles:
        return (), 0
    centres, radii = bounding_spheres(encode_world(obstacles))
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        points = points[np.all(np.isfinite(points) & (np.abs(points) < DRAWN_M), axis=1)]
        drawable = np.all(np.isfinite(centres) & (np.abs(centres) < DRAWN_M), axis=1) & (radii < DRAWN_M)
    distance = np.full(len(obstacles), np.inf)
    if len(points):
        step = max(len(points) // 2000, 1)  # a tree of 2000 points at most, and how far the rest lie from it
        tree = cKDTree(points[::step])
        slack = float(np.max(tree.query(points)[0])) if step > 1 else 0.0
        distance[drawable] = tree.query(centres[drawable])[0] - radii[drawable] - slack
    else:
        distance[drawable] = 0.0
    keep = np.flatnonzero(drawable & (distance <= (np.inf if within_m is None else within_m)))
    if most is not None and len(keep) > most:
        keep = np.sort(keep[np.argsort(distance[keep], kind="stable")[:most]])
    return tuple(obstacles[i] for i in keep), len(obstacles)


def obstacles_note(drawn: int, total: int) -> str:
    """'' when every obstacle is drawn, else "obstacles: DRAWN of TOTAL drawn (nearest the path)"."""
    return "" if drawn == total else f"obstacles: {drawn} of {total} drawn (nearest the path)"


def draw_obstacles(ax, obstacles, points) -> str:
    """Draw into 3-D ``ax`` the obstacles nearest ``points`` (:func:`obstacles_near`); returns
    :func:`obstacles_note` of how many of how many are drawn."""
    chosen, total = obstacles_near(obstacles, points)
    for obstacle in chosen:
        draw_obstacle(ax, obstacle)
    return obstacles_note(len(chosen), total)


def draw_obstacle(ax, obstacle) -> None:
    """Draw one solid of :mod:`quadawc.model.world` into 3-D axes, heights upwards (-z)."""
    style = dict(color="0.55", alpha=0.35, linewidth=0)
    if isinstance(obstacle, Cylinder):
        theta = np.linspace(0, 2 * np.pi, 40)
        z = np.array(obstacle.z_range_m)
        t, zz = np.meshgrid(theta, z)
        x = obstacle.center_m[0] + obstacle.radius_m * np.cos(t)
        y = obstacle.center_m[1] + obstacle.radius_m * np.sin(t)
        ax.plot_surface(x, y, -zz, **style)
    elif isinstance(obstacle, Sphere):
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 15))
        c, r = obstacle.center_m, obstacle.radius_m
        ax.plot_surface(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v),
                        -(c[2] + r * np.cos(v)), **style)
    elif isinstance(obstacle, Box):
        c = np.array(obstacle.center_m)
        h = 0.5 * np.array(obstacle.size_m)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h + c
        corners[:, 2] *= -1
        faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
        ax.add_collection3d(Poly3DCollection([corners[f] for f in faces], facecolor="0.55", alpha=0.3,
                                             edgecolor="0.4", linewidth=0.5))


@_styled
def cube_limits(ax, points) -> float:
    """Equal limits on the three axes of a 3-D ``ax`` around ``points`` (m, in I; altitude -z drawn up).

    Non-finite points are left out; the cube is at least 1 m wide, with 0.3 m of margin.
    Returns its half-width (m).
    """
    allp = np.asarray(points, dtype=float)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = max(float(np.max(hi - lo)), 1.0) / 2 + 0.3
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(-mid[2] - span, -mid[2] + span)
    return span


def plot_trajectories(results: Sequence, labels: Sequence[str], path: str | Path | None = None,
                      title: str = "") -> Figure:
    """3-D trajectories with the obstacles, start and destination (the paper's Figure 6)."""
    fig = Figure(figsize=(8, 6.5))
    ax = fig.add_subplot(projection="3d")
    results = [_plottable(r) for r in results]
    scenario = results[0].scenario
    start, goal = np.array(scenario.start_m), np.array(scenario.destination_m)
    note = draw_obstacles(ax, scenario.obstacles, np.concatenate([r.positions for r in results]
                                                                 + [start[None], goal[None]]))
    if note:
        ax.text2D(0.01, 0.01, note, transform=ax.transAxes, fontsize=8, color="0.3")
    for i, (result, label) in enumerate(zip(results, labels)):
        p = result.positions
        ax.plot(p[:, 0], p[:, 1], -p[:, 2], color=_color(result, i), lw=2,
                label=f"{literal(label)}: {result.path_length_m:.2f} m, {result.termination.label}")
        if not result.reached:
            ax.scatter(*p[-1, :2], -p[-1, 2], color=_color(result, i), marker="x", s=60)
    ax.scatter(*start[:2], -start[2], color="k", s=50, marker="o", label="start")
    ax.scatter(*goal[:2], -goal[2], color="gold", edgecolor="k", s=120, marker="*", label="destination")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("altitude -z (m)")
    cube_limits(ax, np.concatenate([r.positions for r in results] + [start[None], goal[None]]))
    ax.view_init(elev=28, azim=-115)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(literal(title) or "Trajectories")
    return _save(fig, path)


@_styled
def plot_propeller_speeds(result, path: str | Path | None = None, title: str = "",
                          labels: Sequence[str] | None = None) -> Figure:
    """Propeller speeds (rad/s) with the limit w_max (the paper's Figures 7-9).

    Solid lines are the speeds the propellers deliver, one per rotor of the flight (its
    columns ``w1`` to ``wN``, N from 4 to 8); where they saturate, the commanded speeds
    (before saturation) are drawn thin and dashed. ``result`` may be a list of results: one
    panel each, titled by ``labels``, on a shared time axis.
    """
    results, names = _panels(result, labels)
    fig = Figure(figsize=(8, 1.0 + 3.0 * len(results)))
    axes = fig.subplots(len(results), 1, sharex=True, squeeze=False)
    for ax, result, name in zip(axes[:, 0], results, names):
        result = _plottable(result)
        t = result.time
        w_max = result.scenario.vehicle.max_propeller_speed_rad_s
        _shade_wind(ax, result)
        saturates = result.scenario.saturation
        n = rotor_count(result.columns)
        for i in range(n):
            color = PROPELLER_COLORS[i]
            if saturates:
                ax.plot(t, result.column(f"w{i + 1}_cmd"), color=color, lw=0.7, ls="--", alpha=0.6)
            ax.plot(t, result.column(f"w{i + 1}"), color=color, lw=1.2, label=f"$\\omega_{i + 1}$")
        ax.axhline(w_max, color="k", ls="--", lw=1, label=f"$\\bar\\omega$ = {w_max:g} rad/s")
        commanded = result.columns_of(*(f"w{i + 1}_cmd" for i in range(n)))
        top = min(float(np.max(commanded[np.isfinite(commanded)], initial=w_max)), 2.0 * w_max)
        ax.set_ylim(0, max(top, w_max) * 1.08)
        ax.set_ylabel("propeller speed (rad/s)")
        ax.legend(ncol=min(n + 1, 7), loc="lower right", fontsize=8)
        if len(results) > 1:
            ax.set_title(f"{name}: {result.termination.label} at {result.duration_s:.2f} s", fontsize=10)
    axes[-1, 0].set_xlabel("time (s)")
    heading = literal(title) or "Propeller speeds" + (" (dashed: commanded)" if results[0].scenario.saturation else "")
    if len(results) > 1:
        fig.suptitle(heading)
    else:
        axes[0, 0].set_title(heading)
    return _save(fig, path)


@_styled
def plot_distance(results: Sequence, labels: Sequence[str], path: str | Path | None = None, title: str = "",
                  ax=None) -> Figure:
    """Distance from the vehicle to the destination (the paper's Figure 10)."""
    results = [_plottable(r) for r in results]
    fig, ax, own = _axes(ax, (8, 4))
    _shade_wind(ax, results[0])
    for i, (result, label) in enumerate(zip(results, labels)):
        ax.plot(result.time, result.column("distance_to_goal"), color=_color(result, i), lw=1.8, label=literal(label))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance to destination (m)")
    ax.set_ylim(bottom=0)
    ax.set_title(literal(title) or "Distance to the destination")
    ax.legend()
    return _save(fig, path) if own else fig


@_styled
def _tracking(result, names, desired, ylabels, path, title, labels=None) -> Figure:
    results, headings = _panels(result, labels)
    fig = Figure(figsize=(8 if len(results) == 1 else 5.5 * len(results), 6.5))
    axes = fig.subplots(3, len(results), sharex="col", squeeze=False)
    for column, (result, heading) in enumerate(zip(results, headings)):
        result = _plottable(result)
        t = result.time
        for ax, name, want, ylabel in zip(axes[:, column], names, desired, ylabels):
            _shade_wind(ax, result)
            ax.plot(t, result.column(name), color=_color(result, column), lw=1.6, label="actual")
            ax.plot(t, result.column(want), color="k", lw=1.0, ls="--", label="desired")
            if column == 0:
                ax.set_ylabel(ylabel)
        if len(results) > 1:
            axes[0, column].set_title(f"{heading}: {result.termination.label} at {result.duration_s:.2f} s",
                                      fontsize=10)
        axes[-1, column].set_xlabel("time (s)")
    axes[0, 0].legend(ncol=2, loc="upper right", fontsize=8)
    fig.suptitle(literal(title))
    return _save(fig, path)


def plot_velocities(result, path: str | Path | None = None, title: str = "",
                    labels: Sequence[str] | None = None) -> Figure:
    """Velocities U, V, W against the desired X_d (the paper's Figures 11 and 13); a list: side by side."""
    return _tracking(result, ("U", "V", "W"), ("U_d", "V_d", "W_d"), ("U (m/s)", "V (m/s)", "W (m/s, down)"),
                     path, title or "Translational velocities", labels)


def plot_euler_angles(result, path: str | Path | None = None, title: str = "",
                      labels: Sequence[str] | None = None) -> Figure:
    """Euler angles against the desired Gamma_d (the paper's Figures 12 and 14); a list: side by side."""
    return _tracking(result, ("phi", "theta", "psi"), ("phi_d", "theta_d", "psi_d"),
                     ("$\\phi$ (rad)", "$\\theta$ (rad)", "$\\psi$ (rad)"), path, title or "Euler angles", labels)


def _save(fig, path: str | Path | None) -> Figure:
    """Lay ``fig`` out, write it to ``path`` (if not None) and return it."""
    fig.tight_layout()
    if path is not None:
        fig.savefig(Path(path), dpi=110)
    return fig


def _axes(ax, figsize):
    """``ax`` and its figure, or a new figure's single axes (``own`` True: this call lays it out and saves it)."""
    if ax is not None:
        return ax.figure, ax, False
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(), True


@_styled
def plot_top_view(scenario, path: str | Path | None = None, results: Sequence = (), labels: Sequence[str] = (),
                  title: str = "", ax=None) -> Figure:
    """Top view (x-y) of a scenario's obstacles, start and destination, with optional paths.

    The obstacles are drawn as two collections (discs, rectangles) built at once, cheap
    whatever their number; those larger than :data:`DRAWN_M`, or placed beyond it, are left out.
    """
    fig, ax, own = _axes(ax, (5, 4.2))
    _footprints(ax, scenario.obstacles)
    start, goal = scenario.start_m, scenario.destination_m
    ax.plot([start[0], goal[0]], [start[1], goal[1]], color="0.5", ls=":", lw=1)
    for i, (result, label) in enumerate(zip(results, labels)):
        p = _plottable(result).positions
        ax.plot(p[:, 0], p[:, 1], color=_color(result, i), lw=1.5, label=literal(label))
    ax.scatter(*start[:2], color="k", zorder=5, label="start")
    ax.scatter(*goal[:2], color="gold", edgecolor="k", marker="*", s=150, zorder=5, label="destination")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(literal(title or scenario.name))
    if own:
        ax.legend(fontsize=8, loc="best")
        return _save(fig, path)
    return fig


def _footprints(ax, obstacles) -> None:
    """The obstacles' footprints in the x-y plane: discs (spheres, cylinders) and rectangles (boxes)."""
    from matplotlib.collections import EllipseCollection, PolyCollection

    if not obstacles:
        return
    world = encode_world(obstacles)
    with np.errstate(invalid="ignore"):
        world = world[np.all(np.isfinite(world) & (np.abs(world) < DRAWN_M), axis=1)]
    style = dict(facecolor="0.6", edgecolor="0.3", alpha=0.6, linewidth=0.8)
    corners = []
    discs = world[world[:, 0] != BOX]
    if len(discs):
        diameters = 2 * discs[:, 4]
        ax.add_collection(EllipseCollection(diameters, diameters, np.zeros(len(discs)), units="xy",
                                            offsets=discs[:, 1:3], offset_transform=ax.transData, **style),
                          autolim=False)
        corners += [discs[:, 1:3] - discs[:, 4:5], discs[:, 1:3] + discs[:, 4:5]]
    boxes = world[world[:, 0] == BOX]
    if len(boxes):
        low, high = boxes[:, 1:3] - boxes[:, 4:6], boxes[:, 1:3] + boxes[:, 4:6]
        quads = np.stack([low, np.stack([high[:, 0], low[:, 1]], 1), high, np.stack([low[:, 0], high[:, 1]], 1)], 1)
        ax.add_collection(PolyCollection(quads, **style), autolim=False)
        corners += [low, high]
    if corners:
        ax.update_datalim(np.concatenate(corners))
        ax.autoscale_view()


@_styled
def plot_strategy_trajectories(
results: dict, path: str | Path | None = None, title: str = "") -> Figure:
    """Top view and altitude of every strategy's flight, overlaid."""
    names = list(results)
    first = next(iter(results.values()))
    fig = Figure(figsize=(12, 6))
    top, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1]})
    plot_top_view(first.scenario, None, [], [], title="top view", ax=top)
    for i, name in enumerate(names):
        r = _plottable(results[name])
        p = r.positions
        style = dict(color=f"C{i}", lw=1.5)
        top.plot(p[:, 0], p[:, 1], label=f"{literal(name)} ({r.termination.label})", **style)
        if not r.reached:
            top.scatter(p[-1, 0], p[-1, 1], color=f"C{i}", marker="x", s=50, zorder=6)
        side.plot(r.time, -p[:, 2], **style)
    side.axhline(-first.scenario.destination_m[2], color="k", ls=":", lw=1)
    side.set_xlabel("time (s)")
    side.set_ylabel("altitude -z (m)")
    side.set_title("altitude")
    handles, labels = top.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(literal(title))
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    if path is not None:
        fig.savefig(Path(path), dpi=110)
    return fig


@_styled
def plot_gust_sweep(sweep: list[dict], strategies: Sequence[str], path: str | Path | None = None, ax=None) -> Figure:
    """Arrival (1) or not (0) against gust magnitude, one line per strategy, markers by termination."""
    markers = {"reached": "o", "collided": "x", "tipped_over": "v", "diverged": "s", "timed_out": "d"}
    fig, ax, own = _axes(ax, (8, 0.45 * len(strategies) + 1.8))
    for i, name in enumerate(strategies):
        rows = sorted((r for r in sweep if r["strategy"] == name), key=lambda r: r["gust_n"])
        for r in rows:
            ax.scatter(r["gust_n"], i, marker=markers.get(r["termination"], "."), color="#2ca02c" if r["reached"]
                       else "#d62728", s=40)
    ax.set_yticks(range(len(strategies)), strategies)
    ax.set_xlabel("gust magnitude (N)")
    ax.set_title("Gust sweep: o reached, x collided, v tipped over, d timed out, s diverged")
    ax.grid(True, axis="x")
    return _save(fig, path) if own else fig


@_styled
def plot_largest_gust(largest: dict, path: str | Path | None = None, title: str = "", ax=None) -> Figure:
    """Bar chart of the largest gust each strategy survives."""
    names = list(largest)
    values = [largest[n] if largest[n] is not None else 0.0 for n in names]
    fig, ax, own = _axes(ax, (8, 0.45 * len(names) + 1.5))
    bars = ax.barh(names, values, color=[f"C{i}" for i in range(len(names))])
    for bar, value, name in zip(bars, values, names):
        label = "none" if largest[name] is None else f"{value:.2f} N"
        ax.text(bar.get_width(), bar.get_y() + bar.get_height() / 2, f" {label}", va="center", fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("largest gust survived (N)")
    ax.set_title(literal(title) or "Largest gust survived")
    return _save(fig, path) if own else fig
