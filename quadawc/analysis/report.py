"""``quadawc report``: summary tables and figures of a sweep's results.

:func:`report` reads a results folder written by :func:`quadawc.campaign.execute.run_sweep` and writes

* ``summary.md`` and ``summary.json``: per strategy, the runs, the arrival rate with its
  95 % Wilson interval, the terminations, and the distributions (median, 10th and 90th
  percentiles) of path length and time to destination of the runs that arrived, of
  the time saturated and of the largest tilt; the arrival rate against gust magnitude;
  the arrival rate over the heat map's two axes;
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
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from quadawc.campaign.spec import SweepError
from quadawc.campaign.store import read_campaign, read_results

__all__ = ["report", "wilson_interval"]

_MAX_LEVELS = 12
_BINS = 8
_GUST = re.compile(r"wind\[\d+\]\.magnitude_n$")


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


def _finite(value: float) -> float | None:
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
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"n": 0, "median": None, "p10": None, "p90": None, "mean": None}
    return {"n": int(values.size), "median": float(np.median(values)), "p10": float(np.percentile(values, 10)),
            "p90": float(np.percentile(values, 90)), "mean": float(values.mean())}


def _axis_columns(frame, campaign: dict) -> list[tuple[str, str]]:
    """(column, label) of each axis of the campaign that has a scalar column with several values."""
    columns = []
    for axis in campaign.get("axes", []):
        for name in axis.get("fields", []):
            label = axis.get("label") or name
            if len(axis.get("fields", [])) > 1:
                label = name
            candidates = [f"{name}:name", name, f"{name}:azimuth_deg"]
            for column in candidates:
                if column in frame.columns and frame[column].nunique(dropna=True) > 1:
                    columns.append((column, f"{label}: azimuth (deg)" if column.endswith(":azimuth_deg") else label))
                    break
    return columns


def _levels(series):
    """The series as plot levels: itself, or 8 equal-width bins (midpoints) for many numeric values."""
    import pandas as pd

    if pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series) \
            and series.nunique(dropna=True) > _MAX_LEVELS:
        bins = pd.cut(series, _BINS)
        return bins.map(lambda interval: round(float(interval.mid), 6)).astype(float), True
    return series, False


def _label_of(column: str, axes: list[tuple[str, str]]) -> str:
    for name, label in axes:
        if name == column:
            return label
    return {"gust_magnitude_n": "gust magnitude (N)", "strategy": "strategy"}.get(column, column)


def _style(ax) -> None:
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)
    ax.grid(True, alpha=0.3, linewidth=0.6)
    ax.set_axisbelow(True)


def _colors(strategies: Sequence[str]) -> dict[str, Any]:
    import matplotlib

    palette = matplotlib.colormaps["tab10"]
    return {s: palette(i % 10) for i, s in enumerate(strategies)}


def _fmt(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{value:.4g}"
    return str(value)


def _pct(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{100.0 * value:.1f} %"


def _file_part(column: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", column).strip("_") or "axis"


def _gust_column(frame, campaign: dict) -> str:
    for axis in campaign.get("axes", []):
        for name in axis.get("fields", []):
            if _GUST.search(name) and name in frame.columns:
                return name
    return "gust_magnitude_n"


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
        If ``results_dir`` holds no results, or a ``heatmap`` column does not exist.
    """
    import matplotlib
    import pandas as pd
    from matplotlib.figure import Figure  # no pyplot: no backend is chosen, nothing stays registered

    results_dir = Path(results_dir)
    frame = read_results(results_dir)
    if frame.empty or "reached" not in frame.columns:
        raise SweepError(f"{results_dir}: no finished runs to report on")
    try:
        campaign = read_campaign(results_dir)
    except SweepError:
        campaign = {}
    out = Path(out_dir) if out_dir is not None else results_dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    axes = _axis_columns(frame, campaign)
    if "strategy:name" in frame.columns:
        # An axis over the strategy with names (e.g. with the AWC's reading and gains beside it,
        # `fields = ["strategy", "awc_deadzone", ...]`): its names are what the report compares.
        frame = frame.assign(strategy=frame["strategy:name"].astype(str))
    strategies = sorted(frame["strategy"].unique())
    colors = _colors(strategies)
    name = campaign.get("name", results_dir.name)

    # ------------------------------------------------------------ per strategy
    per_strategy = {}
    for strategy in strategies:
        runs = frame[frame["strategy"] == strategy]
        reached = runs[runs["reached"]]
        low, high = wilson_interval(int(runs["reached"].sum()), len(runs))
        per_strategy[strategy] = {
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

    # ------------------------------------------------------------ arrival against gust
    gust = _gust_column(frame, campaign)
    gust_levels, gust_binned = _levels(frame[gust])
    grouped = frame.assign(_gust=gust_levels).groupby(["strategy", "_gust"])["reached"].agg(["sum", "size"])
    arrival_vs_gust: dict[str, dict] = {}
    fig = Figure(figsize=(8.5, 4.6))
    ax = fig.subplots()
    levels_x = np.sort(np.unique(gust_levels.to_numpy(dtype=float)))
    spacing = float(np.min(np.diff(levels_x))) if levels_x.size > 1 else 1.0
    markers = "osD^vP*X"
    for k, strategy in enumerate(strategies):
        rows = grouped.loc[strategy] if strategy in grouped.index.get_level_values(0) else None
        if rows is None:
            continue
        x = rows.index.to_numpy(dtype=float)
        # Dodge the strategies sideways a little, so that equal curves stay visible.
        dodge = 0.06 * spacing * (k - 0.5 * (len(strategies) - 1)) if len(strategies) > 1 else 0.0
        rate = (rows["sum"] / rows["size"]).to_numpy(dtype=float)
        bounds = np.array([wilson_interval(int(s), int(n)) for s, n in zip(rows["sum"], rows["size"])])
        arrival_vs_gust[strategy] = {
            _fmt(float(v)): {"arrival_rate": float(r), "runs": int(n), "ci95": [float(b[0]), float(b[1])]}
            for v, r, n, b in zip(x, rate, rows["size"], bounds)}
        ax.errorbar(x + dodge, rate, yerr=[np.maximum(rate - bounds[:, 0], 0.0), np.maximum(bounds[:, 1] - rate, 0.0)], color=colors[strategy],
                    label=strategy, linewidth=2, marker=markers[k % len(markers)], markersize=6, capsize=3,
                    elinewidth=1, alpha=0.9)
    counts = grouped["size"].unique()
    per_point = f"{int(counts[0])} runs per point" if len(counts) == 1 else f"{int(counts.min())}-{int(counts.max())} runs per point"
    ax.set_xlabel(_label_of(gust, axes) + (" (binned)" if gust_binned else ""))
    ax.set_ylabel("arrival rate")
    ax.set_ylim(-0.03, 1.03)
    ax.yaxis.set_major_formatter(matplotlib.ticker.PercentFormatter(1.0))
    ax.set_title(f"{name}: arrival rate against gust magnitude\n({per_point}; bars: 95 % Wilson interval)",
                 fontsize=11)
    _style(ax)
    ax.legend(title="strategy", frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    path = out / "arrival_vs_gust.png"
    fig.savefig(path, dpi=150)
    files.append(path)

    # ------------------------------------------------------------ path lengths
    fig = Figure(figsize=(7.5, 4.6))
    ax = fig.subplots()
    data = [frame[(frame["strategy"] == s) & frame["reached"]]["path_length_m"].to_numpy(dtype=float)
            for s in strategies]
    positions = np.arange(1, len(strategies) + 1)
    rng = np.random.default_rng(0)
    for position, strategy, values in zip(positions, strategies, data):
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
        jitter = rng.uniform(-0.12, 0.12, size=values.size) if values.size <= 400 else None
        if jitter is not None:
            ax.scatter(position + jitter, values, s=9, color=colors[strategy], alpha=0.6, linewidths=0, zorder=3)
        ax.text(position, 1.0, f"{values.size}/{total} arrived", ha="center", va="bottom",
                transform=ax.get_xaxis_transform(), fontsize=8, color="0.3")
    ax.set_xticks(positions, strategies, rotation=20 if len(strategies) > 4 else 0)
    ax.set_ylabel("path length (m)")
    ax.set_title(f"{name}: path length of the runs that arrived", fontsize=11, pad=16)
    _style(ax)
    fig.tight_layout()
    path = out / "path_length.png"
    fig.savefig(path, dpi=150)
    files.append(path)

    # ------------------------------------------------------------ terminations
    order = ["reached", "timed_out", "collided", "tipped_over", "diverged"]
    shade = {"reached": "#4c9a5a", "timed_out": "#e0b84a", "collided": "#c8553d", "tipped_over": "#7b4ea3",
             "diverged": "#555555"}
    fig = Figure(figsize=(7.5, 0.6 * len(strategies) + 1.6))
    ax = fig.subplots()
    left = np.zeros(len(strategies))
    for label in order:
        shares = np.array([per_strategy[s]["terminations"].get(label, 0) / per_strategy[s]["runs"]
                           for s in strategies])
        if not shares.any():
            continue
        ax.barh(strategies, shares, left=left, color=shade[label], label=label.replace("_", " "), height=0.6)
        left += shares
    ax.set_xlim(0, 1)
    ax.xaxis.set_major_formatter(matplotlib.ticker.PercentFormatter(1.0))
    ax.invert_yaxis()
    ax.set_title(f"{name}: how the runs ended", fontsize=11)
    ax.legend(frameon=False, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.18 if len(strategies) > 2 else -0.3),
              fontsize=8)
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)
    fig.tight_layout()
    path = out / "terminations.png"
    fig.savefig(path, dpi=150)
    files.append(path)

    # ------------------------------------------------------------ heat map
    heat: dict | None = None
    if heatmap is not None:
        x_col, y_col = heatmap
        for column in (x_col, y_col):
            if column not in frame.columns:
                raise SweepError(f"--heatmap: no column {column!r}; columns are {', '.join(frame.columns)}")
    else:
        candidates = [c for c, _ in axes]
        if len(candidates) < 2 and "strategy" not in candidates and frame["strategy"].nunique() > 1:
            candidates.append("strategy")
        x_col, y_col = (candidates[0], candidates[1]) if len(candidates) >= 2 else (None, None)
    if x_col is not None and x_col != y_col:
        x_levels, x_binned = _levels(frame[x_col])
        y_levels, y_binned = _levels(frame[y_col])
        table = frame.assign(_x=x_levels, _y=y_levels).groupby(["_y", "_x"])["reached"].agg(["mean", "size"])
        rates = table["mean"].unstack("_x")
        sizes = table["size"].unstack("_x")
        fig = Figure(figsize=(max(5.5, 0.9 * rates.shape[1] + 3), max(3.5, 0.55 * rates.shape[0] + 2)))
        ax = fig.subplots()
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
        ax.set_xticks(range(rates.shape[1]), [_fmt(v) for v in rates.columns],
                      rotation=30 if rates.shape[1] > 6 else 0)
        ax.set_yticks(range(rates.shape[0]), [_fmt(v) for v in rates.index])
        ax.set_xlabel(_label_of(x_col, axes) + (" (binned)" if x_binned else ""))
        ax.set_ylabel(_label_of(y_col, axes) + (" (binned)" if y_binned else ""))
        colorbar = fig.colorbar(image, ax=ax, format=matplotlib.ticker.PercentFormatter(1.0))
        colorbar.set_label("arrival rate")
        ax.set_title(f"{name}: arrival rate", fontsize=11)
        fig.tight_layout()
        path = out / f"heatmap_{_file_part(x_col)}_{_file_part(y_col)}.png"
        fig.savefig(path, dpi=150)
        files.append(path)
        heat = {"x": x_col, "y": y_col,
                "arrival_rate": {_fmt(y): {_fmt(x): _finite(rates.at[y, x]) for x in rates.columns}
                                 for y in rates.index}}

    # ------------------------------------------------------------ tables
    summary = {
        "campaign": name,
        "description": campaign.get("description", ""),
        "runs": int(len(frame)),
        "total_runs": campaign.get("total_runs"),
        "complete": campaign.get("total_runs") in (None, len(frame)),
        "axes": [c for c, _ in axes],
        "strategies": per_strategy,
        "arrival_vs_gust": {"column": gust, "binned": gust_binned, "by_strategy": arrival_vs_gust},
        "heatmap": heat,
        "figures": [p.name for p in files],
    }
    lines = [f"# Sweep report: {name}", ""]
    if summary["description"]:
        lines += [summary["description"], ""]
    total = summary["total_runs"]
    lines += [f"{len(frame)} runs" + (f" of {total}" if total and total != len(frame) else "") + ".", ""]
    lines += ["| strategy | runs | arrived | arrival rate (95 % CI) | collided | tipped over | timed out | "
              "diverged | median path (m) | median time to destination (s) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for strategy, row in per_strategy.items():
        t = row["terminations"]
        low, high = row["arrival_rate_ci95"]
        path_median = row["path_length_m"]["median"]
        time_median = row["time_to_destination_s"]["median"]
        lines.append(
            f"| {strategy} | {row['runs']} | {row['reached']} | {_pct(row['arrival_rate'])} "
            f"({_pct(low)} to {_pct(high)}) | {t.get('collided', 0)} | {t.get('tipped_over', 0)} | "
            f"{t.get('timed_out', 0)} | {t.get('diverged', 0)} | "
            f"{'-' if path_median is None else f'{path_median:.3f}'} | "
            f"{'-' if time_median is None else f'{time_median:.2f}'} |")
    levels = sorted({v for table in arrival_vs_gust.values() for v in table}, key=float)
    lines += ["", f"## Arrival rate against {_label_of(gust, axes)}" + (" (binned)" if gust_binned else ""), "",
              "| " + _label_of(gust, axes) + " | " + " | ".join(strategies) + " |",
              "|---|" + "---|" * len(strategies)]
    for level in levels:
        cells = [_pct(arrival_vs_gust.get(s, {}).get(level, {}).get("arrival_rate")) for s in strategies]
        lines.append(f"| {level} | " + " | ".join(cells) + " |")
    if heat is not None:
        xs = list(next(iter(heat["arrival_rate"].values())).keys()) if heat["arrival_rate"] else []
        lines += ["", f"## Arrival rate over {_label_of(heat['x'], axes)} (columns) and "
                      f"{_label_of(heat['y'], axes)} (rows)", "",
                  "| " + _label_of(heat["y"], axes) + " | " + " | ".join(xs) + " |", "|---|" + "---|" * len(xs)]
        for y, row in heat["arrival_rate"].items():
            lines.append(f"| {y} | " + " | ".join(_pct(row.get(x)) for x in xs) + " |")
    lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.name})" for p in files]
    markdown = "\n".join(lines) + "\n"
    (out / "summary.md").write_text(markdown)
    (out / "summary.json").write_text(json.dumps(_json_ready(summary), indent=2, allow_nan=False) + "\n")
    files = [out / "summary.md", out / "summary.json", *files]
    return {"out": str(out), "files": [str(p) for p in files], "summary": summary, "summary_markdown": markdown}
