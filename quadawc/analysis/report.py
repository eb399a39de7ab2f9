"""``quadawc report``: summary tables and figures of a sweep's results.

:func:`report` reads a results folder written by :func:`quadawc.campaign.execute.run_sweep` and writes

* ``summary.md`` and ``summary.json``: per strategy, the runs, the arrival rate with its
  95 % Wilson interval, the terminations, and the distributions (median, 10th and 90th
  percentiles) of path length and time to destination of the runs that arrived, of
  the time saturated and of the largest tilt; the arrival rate against gust magnitude,
  and against each other swept axis; the arrival rate over the heat map's two axes;
* ``arrival_vs_gust.png``: arrival rate against gust magnitude, one line per strategy,
  with 95 % Wilson intervals;
* ``path_length.png``: path lengths of the runs that arrived, per strategy;
* ``terminations.png``: how the runs ended, per strategy;
* ``heatmap_<x>_<y>.png``: arrival rate over two axes (by default the spec's first two
  axes with more than one value; any two columns with ``heatmap=(x, y)``).

A numeric axis with more than 12 distinct values (a random one) is grouped into 8 bins
of equal width. The figures use Matplotlib's Agg backend.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple, Sequence

import numpy as np

from quadawc.campaign.spec import SweepError
from quadawc.campaign.store import check_not_in_results, read_campaign, read_results

__all__ = ["report", "wilson_interval"]

_MAX_LEVELS = 12
_BINS = 8
_GUST = re.compile(r"wind\[\d+\]\.magnitude_n$")
_DPI = 150
_MARKERS = "osD^vP*X"
# How a run ended, and its colour in terminations.png, in the order the bars stack.
_TERMINATION_COLORS = {"reached": "#4c9a5a", "timed_out": "#e0b84a", "collided": "#c8553d",
                       "tipped_over": "#7b4ea3", "diverged": "#555555"}
_STRATEGY_COLUMNS = ("runs", "arrived", "arrival rate (95 % CI)", "collided", "tipped over", "timed out",
                     "diverged", "median path (m)", "median time to destination (s)")


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (default 95 %); (nan, nan) for no trials."""
    if trials <= 0:
        return math.nan, math.nan
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


# ---------------------------------------------------------------- small helpers

def _finite(value: float) -> float | None:
    """``value`` as a float, or None where it is missing or not finite."""
    return float(value) if value is not None and math.isfinite(value) else None


def _json_ready(value: Any) -> Any:
    """``value`` with NumPy scalars as Python numbers and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _distribution(values) -> dict:
    """Count, median, 10th and 90th percentiles and mean of the finite ``values`` (None for none)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"n": 0, "median": None, "p10": None, "p90": None, "mean": None}
    return {"n": int(values.size), "median": float(np.median(values)), "p10": float(np.percentile(values, 10)),
            "p90": float(np.percentile(values, 90)), "mean": float(values.mean())}


def _swept_fields(campaign: dict) -> Iterator[tuple[dict, str]]:
    """(axis, field) for each field of each axis in ``campaign.json``, in order."""
    for axis in campaign.get("axes", []):
        for name in axis.get("fields", []):
            yield axis, name


def _axis_columns(frame, campaign: dict) -> list[tuple[str, str]]:
    """(column, label) of each axis of the campaign that has a scalar column with several values."""
    columns = []
    for axis, name in _swept_fields(campaign):
        label = axis.get("label") or name
        if len(axis.get("fields", [])) > 1:
            label = name
        candidates = [f"{name}:name", name, f"{name}:azimuth_deg"]
        for column in candidates:
            if column in frame.columns and frame[column].nunique(dropna=True) > 1:
                columns.append((column, f"{label}: azimuth (deg)" if column.endswith(":azimuth_deg") else label))
                break
    return columns


def _gust_column(frame, campaign: dict) -> str:
    """The first swept gust magnitude column, else ``gust_magnitude_n``."""
    for _, name in _swept_fields(campaign):
        if _GUST.search(name) and name in frame.columns:
            return name
    return "gust_magnitude_n"


def _levels(series):
    """The series as plot levels: itself, or 8 equal-width bins (midpoints) for many numeric values."""
    import pandas as pd

    if pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series) \
            and series.nunique(dropna=True) > _MAX_LEVELS:
        bins = pd.cut(series, _BINS)
        return bins.map(lambda interval: round(float(interval.mid), 6)).astype(float), True
    return series, False


def _label_of(column: str, axes: list[tuple[str, str]]) -> str:
    """The label of ``column`` in tables and figures."""
    for name, label in axes:
        if name == column:
            return label
    return {"gust_magnitude_n": "gust magnitude (N)", "strategy": "strategy"}.get(column, column)


def _axis_label(column: str, axes: list[tuple[str, str]], binned: bool) -> str:
    """The label of ``column``, with ``(binned)`` where its values are grouped into bins."""
    return _label_of(column, axes) + (" (binned)" if binned else "")


def _fmt(value: Any) -> str:
    """``value`` as a level in tables, JSON keys and tick labels (floats to 4 significant digits)."""
    if isinstance(value, (float, np.floating)):
        return f"{value:.4g}"
    return str(value)


def _pct(value: float | None) -> str:
    """A share as a percentage to 0.1 %, or ``-`` where there is none."""
    return "-" if value is None or not math.isfinite(value) else f"{100.0 * value:.1f} %"


def _file_part(column: str) -> str:
    """``column`` as a part of a file name."""
    return re.sub(r"[^A-Za-z0-9]+", "_", column).strip("_") or "axis"


# ---------------------------------------------------------------- figure helpers

def _figure(size: tuple[float, float]):
    """A new figure of ``size`` (inches) and its one axes.

    No pyplot: no backend is chosen, nothing stays registered.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    return fig, fig.subplots()


def _literal(text) -> str:
    """``text`` as Matplotlib should draw it, with no mathtext (:func:`quadawc.plots.figures.literal`)."""
    from quadawc.plots.figures import literal

    return literal(text)


def _despine(ax) -> None:
    """Hide the top and right spines of ``ax``."""
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)


def _style(ax) -> None:
    """No top and right spines, a light grid behind the data."""
    _despine(ax)
    ax.grid(True, alpha=0.3, linewidth=0.6)
    ax.set_axisbelow(True)


def _colors(strategies: Sequence[str]) -> dict[str, Any]:
    """A colour of Matplotlib's ``tab10`` per strategy, in order."""
    import matplotlib

    palette = matplotlib.colormaps["tab10"]
    return {s: palette(i % 10) for i, s in enumerate(strategies)}


def _save(fig, path: Path) -> Path:
    """Lay ``fig`` out and write it to ``path`` as a PNG at 150 dpi; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path


# ---------------------------------------------------------------- the campaign

@dataclass(frozen=True)
class _Sweep:
    """What each step of the report reads: the finished runs, and how to name and colour them."""

    frame: Any                    # pandas.DataFrame, a row per run; its ``strategy`` holds the names compared
    campaign: dict                # campaign.json, or {} where it cannot be read
    name: str                     # the campaign's name, in every title
    axes: list[tuple[str, str]]   # (column, label) of each swept axis with several values
    strategies: list[str]         # sorted
    colors: dict[str, Any]        # strategy -> Matplotlib colour


def _read_runs(results_dir: Path) -> tuple[Any, dict]:
    """The finished runs of ``results_dir`` and its ``campaign.json`` ({} where it cannot be read).

    Raises
    ------
    SweepError
        If ``results_dir`` holds no finished runs.
    """
    frame = read_results(results_dir)
    if frame.empty or "reached" not in frame.columns:
        raise SweepError(f"{results_dir}: no finished runs to report on")
    try:
        campaign = read_campaign(results_dir)
    except SweepError:
        campaign = {}
    return frame, campaign


def _describe_sweep(frame, campaign: dict, default_name: str) -> _Sweep:
    """The runs with the strategy names the report compares, the swept axes and a colour per strategy."""
    axes = _axis_columns(frame, campaign)
    if "strategy:name" in frame.columns:
        # An axis over the strategy with names (e.g. with the AWC's reading and gains beside it,
        # `fields = ["strategy", "awc_deadzone", ...]`): its names are what the report compares.
        frame = frame.assign(strategy=frame["strategy:name"].astype(str))
    strategies = sorted(frame["strategy"].unique())
    return _Sweep(frame=frame, campaign=campaign, name=campaign.get("name", default_name), axes=axes,
                  strategies=strategies, colors=_colors(strategies))


# ---------------------------------------------------------------- per strategy

def _strategy_row(runs) -> dict:
    """Of one strategy's ``runs``: counts, arrival rate with its 95 % Wilson interval, terminations, distributions."""
    reached = runs[runs["reached"]]
    low, high = wilson_interval(int(runs["reached"].sum()), len(runs))
    return {
        "runs": int(len(runs)),
        "reached": int(runs["reached"].sum()),
        "arrival_rate": float(runs["reached"].mean()),
        "arrival_rate_ci95": [low, high],
        "terminations": {k: int(v) for k, v in runs["termination"].value_counts().sort_index().items()},
        "path_length_m": _distribution(reached["path_length_m"]),
        "time_to_destination_s": _distribution(reached["time_to_destination_s"]),
        "time_saturated_s": _distribution(runs["time_saturated_s"]),
        "max_tilt_deg": _distribution(np.degrees(runs["max_tilt_rad"].to_numpy(dtype=float))),
        "min_clearance_m": _distribution(runs["min_clearance_m"]),
    }


def _per_strategy(sweep: _Sweep) -> dict[str, dict]:
    """:func:`_strategy_row` of each strategy, in order."""
    frame = sweep.frame
    return {strategy: _strategy_row(frame[frame["strategy"] == strategy]) for strategy in sweep.strategies}


def _plot_path_lengths(sweep: _Sweep, path: Path) -> Path:
    """``path_length.png``: per strategy, the path lengths of the runs that arrived (violin, box, points)."""
    frame, strategies, colors = sweep.frame, sweep.strategies, sweep.colors
    fig, ax = _figure((7.5, 4.6))
    positions = np.arange(1, len(strategies) + 1)
    rng = np.random.default_rng(0)
    for position, strategy in zip(positions, strategies):
        values = frame[(frame["strategy"] == strategy) & frame["reached"]]["path_length_m"].to_numpy(dtype=float)
        total = int((frame["strategy"] == strategy).sum())
        if values.size == 0:
            ax.text(position, 0.5, "none\narrived", ha="center", va="center", transform=ax.get_xaxis_transform(),
                    color="0.4", fontsize=9)
            continue
        if values.size > 1:
            violin = ax.violinplot([values], positions=[position], widths=0.8, showextrema=False)
            for body in violin["bodies"]:
                body.set_facecolor(colors[strategy])
                body.set_alpha(0.25)
        ax.boxplot([values], positions=[position], widths=0.25, showfliers=False,
                   medianprops={"color": "black"}, boxprops={"color": colors[strategy]},
                   whiskerprops={"color": colors[strategy]}, capprops={"color": colors[strategy]})
        if values.size <= 400:
            jitter = rng.uniform(-0.12, 0.12, size=values.size)
            ax.scatter(position + jitter, values, s=9, color=colors[strategy], alpha=0.6, linewidths=0, zorder=3)
        ax.text(position, 1.0, f"{values.size}/{total} arrived", ha="center", va="bottom",
                transform=ax.get_xaxis_transform(), fontsize=8, color="0.3")
    ax.set_xticks(positions, strategies, rotation=20 if len(strategies) > 4 else 0)
    ax.set_ylabel("path length (m)")
    ax.set_title(f"{_literal(sweep.name)}: path length of the runs that arrived", fontsize=11, pad=16)
    _style(ax)
    return _save(fig, path)


def _plot_terminations(sweep: _Sweep, per_strategy: dict[str, dict], path: Path) -> Path:
    """``terminations.png``: per strategy, a bar of the shares of its runs by how they ended."""
    from matplotlib.ticker import PercentFormatter

    strategies = sweep.strategies
    fig, ax = _figure((7.5, 0.6 * len(strategies) + 1.6))
    left = np.zeros(len(strategies))
    for label, color in _TERMINATION_COLORS.items():
        shares = np.array([per_strategy[s]["terminations"].get(label, 0) / per_strategy[s]["runs"]
                           for s in strategies])
        if not shares.any():
            continue
        ax.barh(strategies, shares, left=left, color=color, label=label.replace("_", " "), height=0.6)
        left += shares
    ax.set_xlim(0, 1)
    ax.xaxis.set_major_formatter(PercentFormatter(1.0))
    ax.invert_yaxis()
    ax.set_title(f"{_literal(sweep.name)}: how the runs ended", fontsize=11)
    ax.legend(frameon=False, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.18 if len(strategies) > 2 else -0.3),
              fontsize=8)
    _despine(ax)
    return _save(fig, path)


# ---------------------------------------------------------------- arrival against gust

class _Curve(NamedTuple):
    """One strategy's arrival rate at each gust level."""

    level: np.ndarray    # gust level (N, or a bin's midpoint)
    rate: np.ndarray     # share of the runs at the level that arrived
    runs: np.ndarray     # runs at the level
    bounds: np.ndarray   # (levels, 2): the rate's 95 % Wilson interval


class _GustCurves(NamedTuple):
    """Arrival rate against gust magnitude, per strategy."""

    column: str                  # the result column of the gust magnitude
    binned: bool                 # whether its values are grouped into bins
    levels: np.ndarray           # every level of the column, sorted
    runs_per_point: str          # "4 runs per point", or a range such as "3-4 runs per point"
    curves: dict[str, _Curve]    # of each strategy with runs at some level, in order


def _arrival_vs_gust(sweep: _Sweep) -> _GustCurves:
    """Per strategy, the runs and the arrival rate (with its 95 % Wilson interval) at each gust level."""
    frame = sweep.frame
    column = _gust_column(frame, sweep.campaign)
    levels, binned = _levels(frame[column])
    grouped = frame.assign(_gust=levels).groupby(["strategy", "_gust"])["reached"].agg(["sum", "size"])
    curves = {}
    for strategy in sweep.strategies:
        if strategy not in grouped.index.get_level_values(0):
            continue
        rows = grouped.loc[strategy]
        curves[strategy] = _Curve(
            level=rows.index.to_numpy(dtype=float), rate=(rows["sum"] / rows["size"]).to_numpy(dtype=float),
            runs=rows["size"].to_numpy(),
            bounds=np.array([wilson_interval(int(s), int(n)) for s, n in zip(rows["sum"], rows["size"])]))
    counts = grouped["size"].unique()
    per_point = f"{int(counts[0])} runs per point" if len(counts) == 1 else \
        f"{int(counts.min())}-{int(counts.max())} runs per point"
    return _GustCurves(column=column, binned=binned, levels=np.sort(np.unique(levels.to_numpy(dtype=float))),
                       runs_per_point=per_point, curves=curves)


def _gust_table(gust: _GustCurves) -> dict:
    """What ``summary.json`` says of arrival against gust: per strategy and level, rate, runs and interval."""
    by_strategy = {
        strategy: {_fmt(float(v)): {"arrival_rate": float(r), "runs": int(n), "ci95": [float(b[0]), float(b[1])]}
                   for v, r, n, b in zip(curve.level, curve.rate, curve.runs, curve.bounds)}
        for strategy, curve in gust.curves.items()}
    return {"column": gust.column, "binned": gust.binned, "by_strategy": by_strategy}


def _arrival_by_level(sweep: _Sweep, column: str) -> dict:
    """As :func:`_gust_table`, against the levels of another swept ``column`` (names, numbers or their bins)."""
    frame = sweep.frame
    levels, binned = _levels(frame[column])
    grouped = frame.assign(_level=levels.astype(object).map(_fmt)).groupby(["strategy", "_level"])["reached"]
    by_strategy: dict[str, dict] = {}
    for (strategy, level), reached in grouped:
        low, high = wilson_interval(int(reached.sum()), len(reached))
        by_strategy.setdefault(strategy, {})[level] = {"arrival_rate": float(reached.mean()), "runs": int(len(reached)),
                                                       "ci95": [low, high]}
    return {"column": column, "binned": binned, "by_strategy": by_strategy}


def _other_axes(sweep: _Sweep, gust: _GustCurves) -> dict[str, dict]:
    """:func:`_arrival_by_level` of each swept column other than the strategy's and the gust's."""
    return {column: _arrival_by_level(sweep, column) for column, _ in sweep.axes
            if column not in ("strategy", "strategy:name", gust.column)}


def _plot_arrival_vs_gust(sweep: _Sweep, gust: _GustCurves, path: Path) -> Path:
    """``arrival_vs_gust.png``: a line per strategy, with its 95 % Wilson intervals as error bars."""
    from matplotlib.ticker import PercentFormatter

    fig, ax = _figure((8.5, 4.6))
    spacing = float(np.min(np.diff(gust.levels))) if gust.levels.size > 1 else 1.0
    count = len(sweep.strategies)
    for k, strategy in enumerate(sweep.strategies):
        if strategy not in gust.curves:
            continue
        curve = gust.curves[strategy]
        # Dodge the strategies sideways a little, so that equal curves stay visible.
        dodge = 0.06 * spacing * (k - 0.5 * (count - 1)) if count > 1 else 0.0
        error = [np.maximum(curve.rate - curve.bounds[:, 0], 0.0), np.maximum(curve.bounds[:, 1] - curve.rate, 0.0)]
        ax.errorbar(curve.level + dodge, curve.rate, yerr=error, color=sweep.colors[strategy], label=strategy,
                    linewidth=2, marker=_MARKERS[k % len(_MARKERS)], markersize=6, capsize=3, elinewidth=1,
                    alpha=0.9)
    ax.set_xlabel(_literal(_axis_label(gust.column, sweep.axes, gust.binned)))
    ax.set_ylabel("arrival rate")
    ax.set_ylim(-0.03, 1.03)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax.set_title(f"{_literal(sweep.name)}: arrival rate against gust magnitude\n"
                 f"({gust.runs_per_point}; bars: 95 % Wilson interval)", fontsize=11)
    _style(ax)
    ax.legend(title="strategy", frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


# ---------------------------------------------------------------- heat map

class _HeatMap(NamedTuple):
    """Arrival rate over two columns."""

    x: str           # column across
    y: str           # column down
    x_binned: bool   # whether x's values are grouped into bins
    y_binned: bool
    rates: Any       # pandas.DataFrame of the arrival rate: index the y levels, columns the x levels
    sizes: Any       # the same frame of the runs in each cell


def _heatmap_columns(sweep: _Sweep, heatmap: tuple[str, str] | None) -> tuple[str, str] | None:
    """The heat map's (x, y): ``heatmap``, else the first two swept axes (the strategy second where
    only one axis is swept); None for no heat map.

    Raises
    ------
    SweepError
        If a column of ``heatmap`` does not exist.
    """
    frame = sweep.frame
    if heatmap is not None:
        x, y = heatmap
        for column in (x, y):
            if column not in frame.columns:
                raise SweepError(f"--heatmap: no column {column!r}; columns are {', '.join(frame.columns)}")
    else:
        candidates = [c for c, _ in sweep.axes]
        if len(candidates) < 2 and "strategy" not in candidates and frame["strategy"].nunique() > 1:
            candidates.append("strategy")
        if len(candidates) < 2:
            return None
        x, y = candidates[0], candidates[1]
    return (x, y) if x != y else None


def _arrival_over(sweep: _Sweep, x: str, y: str) -> _HeatMap:
    """Arrival rate and runs in each cell of the levels of ``x`` and ``y``."""
    frame = sweep.frame
    x_levels, x_binned = _levels(frame[x])
    y_levels, y_binned = _levels(frame[y])
    table = frame.assign(_x=x_levels, _y=y_levels).groupby(["_y", "_x"])["reached"].agg(["mean", "size"])
    return _HeatMap(x=x, y=y, x_binned=x_binned, y_binned=y_binned, rates=table["mean"].unstack("_x"),
                    sizes=table["size"].unstack("_x"))


def _heatmap_table(heat: _HeatMap) -> dict:
    """What ``summary.json`` says of the heat map: its columns, and the arrival rate by y then x level."""
    rates = heat.rates
    return {"x": heat.x, "y": heat.y,
            "arrival_rate": {_fmt(y): {_fmt(x): _finite(rates.at[y, x]) for x in rates.columns}
                             for y in rates.index}}


def _plot_heatmap(sweep: _Sweep, heat: _HeatMap, out: Path) -> Path:
    """``heatmap_<x>_<y>.png``: the arrival rate and runs of each cell, coloured red to green."""
    import pandas as pd
    from matplotlib.ticker import PercentFormatter

    rates, sizes = heat.rates, heat.sizes
    fig, ax = _figure((max(5.5, 0.9 * rates.shape[1] + 3), max(3.5, 0.55 * rates.shape[0] + 2)))
    numeric_y = pd.api.types.is_numeric_dtype(rates.index) and not pd.api.types.is_bool_dtype(rates.index)
    image = ax.imshow(rates.to_numpy(dtype=float), cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto",
                      origin="lower" if numeric_y else "upper")
    for i in range(rates.shape[0]):
        for j in range(rates.shape[1]):
            value = rates.iat[i, j]
            if np.isfinite(value):
                ax.text(j, i, f"{100 * value:.0f}%\n(n={int(sizes.iat[i, j])})", ha="center", va="center",
                        fontsize=7 if rates.size > 30 else 8,
                        color="white" if value < 0.15 or value > 0.85 else "black")
    ax.set_xticks(range(rates.shape[1]), [_literal(_fmt(v)) for v in rates.columns],
                  rotation=30 if rates.shape[1] > 6 else 0)
    ax.set_yticks(range(rates.shape[0]), [_literal(_fmt(v)) for v in rates.index])
    ax.set_xlabel(_literal(_axis_label(heat.x, sweep.axes, heat.x_binned)))
    ax.set_ylabel(_literal(_axis_label(heat.y, sweep.axes, heat.y_binned)))
    colorbar = fig.colorbar(image, ax=ax, format=PercentFormatter(1.0))
    colorbar.set_label("arrival rate")
    ax.set_title(f"{_literal(sweep.name)}: arrival rate", fontsize=11)
    return _save(fig, out / f"heatmap_{_file_part(heat.x)}_{_file_part(heat.y)}.png")


# ---------------------------------------------------------------- summary.json and summary.md

def _summary(sweep: _Sweep, per_strategy: dict[str, dict], gust: _GustCurves, heat: _HeatMap | None,
             figures: list[Path]) -> dict:
    """What ``summary.json`` holds."""
    frame, campaign = sweep.frame, sweep.campaign
    return {
        "campaign": sweep.name,
        "description": campaign.get("description", ""),
        "runs": int(len(frame)),
        "total_runs": campaign.get("total_runs"),
        "complete": campaign.get("total_runs") in (None, len(frame)),
        "axes": [c for c, _ in sweep.axes],
        "strategies": per_strategy,
        "arrival_vs_gust": _gust_table(gust),
        "arrival_by_axis": _other_axes(sweep, gust),
        "heatmap": _heatmap_table(heat) if heat is not None else None,
        "figures": [p.name for p in figures],
    }


def _markdown_table(corner: str, columns: Sequence[str], rows: Iterable[tuple[Any, Sequence[str]]]) -> list[str]:
    """The lines of a Markdown table: a header of ``corner`` and ``columns``, then a row per (label, cells)."""
    lines = [f"| {corner} | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    return lines + [f"| {label} | " + " | ".join(cells) + " |" for label, cells in rows]


def _strategy_lines(per_strategy: dict[str, dict]) -> list[str]:
    """The table of runs, arrivals and terminations, and median path and time, per strategy."""
    rows = []
    for strategy, row in per_strategy.items():
        terminations = row["terminations"]
        low, high = row["arrival_rate_ci95"]
        path_median = row["path_length_m"]["median"]
        time_median = row["time_to_destination_s"]["median"]
        rows.append((strategy, [
            str(row["runs"]), str(row["reached"]), f"{_pct(row['arrival_rate'])} ({_pct(low)} to {_pct(high)})",
            *(str(terminations.get(k, 0)) for k in ("collided", "tipped_over", "timed_out", "diverged")),
            "-" if path_median is None else f"{path_median:.3f}",
            "-" if time_median is None else f"{time_median:.2f}"]))
    return _markdown_table("strategy", _STRATEGY_COLUMNS, rows)


def _level_order(level: str) -> tuple:
    """Levels as tables list them: numbers in their order, then names in theirs."""
    try:
        return (0, float(level), "")
    except ValueError:
        return (1, 0.0, level)


def _gust_lines(table: dict, strategies: list[str], axes: list[tuple[str, str]]) -> list[str]:
    """The section of the arrival rate against gust magnitude: a row per level, a column per strategy."""
    by_strategy = table["by_strategy"]
    levels = sorted({v for rates in by_strategy.values() for v in rates}, key=_level_order)
    rows = [(level, [_pct(by_strategy.get(s, {}).get(level, {}).get("arrival_rate")) for s in strategies])
            for level in levels]
    return [f"## Arrival rate against {_axis_label(table['column'], axes, table['binned'])}", "",
            *_markdown_table(_label_of(table["column"], axes), strategies, rows)]


def _heatmap_lines(heat: dict, axes: list[tuple[str, str]]) -> list[str]:
    """The section of the heat map's arrival rates: a row per y level, a column per x level."""
    rates = heat["arrival_rate"]
    xs = list(next(iter(rates.values())).keys()) if rates else []
    rows = [(y, [_pct(row.get(x)) for x in xs]) for y, row in rates.items()]
    return [f"## Arrival rate over {_label_of(heat['x'], axes)} (columns) and {_label_of(heat['y'], axes)} (rows)",
            "", *_markdown_table(_label_of(heat["y"], axes), xs, rows)]


def _markdown(summary: dict, axes: list[tuple[str, str]]) -> str:
    """What ``summary.md`` holds: the tables of ``summary`` and links to the figures."""
    name, runs, total = summary["campaign"], summary["runs"], summary["total_runs"]
    lines = [f"# Sweep report: {name}", ""]
    if summary["description"]:
        lines += [summary["description"], ""]
    lines += [f"{runs} runs" + (f" of {total}" if total and total != runs else "") + ".", ""]
    lines += _strategy_lines(summary["strategies"])
    lines += ["", *_gust_lines(summary["arrival_vs_gust"], list(summary["strategies"]), axes)]
    for table in summary["arrival_by_axis"].values():
        lines += ["", *_gust_lines(table, list(summary["strategies"]), axes)]
    if summary["heatmap"] is not None:
        lines += ["", *_heatmap_lines(summary["heatmap"], axes)]
    lines += ["", "## Figures", ""] + [f"![{Path(figure).stem}]({figure})" for figure in summary["figures"]]
    return "\n".join(lines) + "\n"


def _write_summaries(out: Path, summary: dict, markdown: str) -> list[Path]:
    """Write ``summary.md`` and ``summary.json`` into ``out``; their paths."""
    (out / "summary.md").write_text(markdown)
    (out / "summary.json").write_text(json.dumps(_json_ready(summary), indent=2, allow_nan=False) + "\n")
    return [out / "summary.md", out / "summary.json"]


# ---------------------------------------------------------------- the report

def _check_out(out: Path) -> None:
    """Refuse an output folder that is a file, or lies in a results folder's ``runs/`` or ``timeseries/``."""
    check_not_in_results(out, "--out")
    if out.exists() and not out.is_dir() or out.is_symlink() and not out.exists():
        raise SweepError(f"--out: {out} exists and is not a folder")



def report(results_dir: str | Path, out_dir: str | Path | None = None,
           heatmap: tuple[str, str] | None = None) -> dict:
    """Write summary tables and figures of a sweep's results.

    Parameters
    ----------
    results_dir : path
        A folder written by ``quadawc sweep`` (or :func:`quadawc.campaign.execute.run_sweep`).
    out_dir : path, optional
        Where to write; default ``results_dir/report``.
    heatmap : (x, y), optional
        Two result columns for the heat map (default: the first two swept axes).

    Returns
    -------
    dict
        ``out`` (the folder), ``files`` (paths written), ``summary`` (what summary.json
        holds) and ``summary_markdown`` (what summary.md holds).

    Raises
    ------
    SweepError
        If ``results_dir`` holds no results, a ``heatmap`` column does not exist, or ``out_dir`` is a
        file or lies inside a results folder's ``runs/`` or ``timeseries/``.
    """
    results_dir = Path(results_dir)
    if results_dir.name == "runs" and not (results_dir / "runs").is_dir():  # OUT/runs names the results OUT
        results_dir = results_dir.parent
    frame, campaign = _read_runs(results_dir)
    out = Path(out_dir) if out_dir is not None else results_dir / "report"
    _check_out(out)
    sweep = _describe_sweep(frame, campaign, results_dir.name)
    columns = _heatmap_columns(sweep, heatmap)  # a bad column fails before anything is written
    out.mkdir(parents=True, exist_ok=True)
    per_strategy = _per_strategy(sweep)
    gust = _arrival_vs_gust(sweep)
    figures = [_plot_arrival_vs_gust(sweep, gust, out / "arrival_vs_gust.png"),
               _plot_path_lengths(sweep, out / "path_length.png"),
               _plot_terminations(sweep, per_strategy, out / "terminations.png")]
    heat = None
    if columns is not None:
        heat = _arrival_over(sweep, *columns)
        figures.append(_plot_heatmap(sweep, heat, out))
    summary = _summary(sweep, per_strategy, gust, heat, figures)
    markdown = _markdown(summary, sweep.axes)
    files = [*_write_summaries(out, summary, markdown), *figures]
    return {"out": str(out), "files": [str(p) for p in files], "summary": summary, "summary_markdown": markdown}
