"""The flight viewer: one self-contained HTML page of one or several flights (``quadawc view``).

The page (plotly; its script inlined, so it needs no network when it is opened) shows on
the left a 3-D scene the reader rotates and zooms: the obstacles, each flight's path, its
vehicle drawn as its frame (arms and rotors; a rotor's colour is its propeller speed over
w_max, a diamond marks one that the saturation holds at w_max) and the points a scan from
its pose hits (any layout of 4 to 8 rotors: the quad-X as its two crossing arms, another
layout with an arm from the centre to each rotor); on the right, linked time-series plots:
propeller speeds (one line per rotor) with the w_max line, thrust and torques commanded
(dotted) against delivered, the deadzone of eq. (2), the attitude and the distance to the
destination. A play/pause button and a time slider move the vehicles and a cursor on every
plot; the legend shows or hides a flight (all its traces form one legend group); a table
gives each run's summary.

Long flights are decimated: at most ``max_frames`` frames (evenly spaced in simulated
time; played at real time) and ``max_samples`` samples per plotted series. The page is
about 4.7 MB of plotly.js plus about 0.3 MB per flight (``quadawc paper``'s four cases:
see the README). For the tests and scripts the page names its traces in
``window.QUADAWC_VIEW`` (the plot's div, and the indices of each flight's vehicle and of
the cursors).
"""

from __future__ import annotations

import functools
import html
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadawc.model.world import Box, Cylinder, Sphere
from quadawc.plots.figures import obstacles_near, obstacles_note
from quadawc.plots.flight import Flight, decimate, flights as as_flights, frame_times

__all__ = ["view", "ViewPage", "PANELS"]

#: The linked plots, top to bottom: (title, y-axis label).
PANELS = (("propeller speeds (dotted: commanded maximum)", "rad/s"), ("thrust (dotted: commanded)", "N"),
          ("torques (dotted: commanded)", "N m"), ("deadzone, eq. (2)", "N, N m"),
          ("attitude", "deg"), ("distance to the destination", "m"))
_DIV = "quadawc-view"
_VEHICLE_SCALE = 3.0  # the frame drawn 3 times its size, as in the replays
_COLORSCALE = "Plasma"
#: Line dashes of propellers 1 to 8 on the speed panel (a quad's four first, as they always were;
#: "dot" is the commanded maximum's); torques 1 to 3 take the first three.
_DASHES = ("solid", "dash", "dashdot", "longdash", "longdashdot", "12px,3px,3px,3px,3px,3px", "2px,4px",
           "12px,6px")


@dataclass(frozen=True)
class ViewPage:
    """What :func:`view` wrote: the page, its size, its frames and flights."""

    path: Path
    bytes: int
    frames: int
    flights: int


#: What JSON inside an inline <script> must not hold as it is: "</script>" (or "<!--") would end or
#: change the script early, whatever string carried it (a run's name, a label, a file name).
_SCRIPT_UNSAFE = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}


def script_json(value) -> str:
    """``value`` as JSON that is safe inside an inline ``<script>`` element (``<``, ``>``, ``&`` as ``\\u003c``...).

    The escapes are JSON's own: the script reads back the very same strings.
    """
    text = json.dumps(value)
    for unsafe, safe in _SCRIPT_UNSAFE.items():
        text = text.replace(unsafe, safe)
    return text


def _round(values, digits: int = 4) -> list:
    """Values rounded for the page (JSON of 4 decimals, not 17 digits); non-finite become None (gaps)."""
    array = np.round(np.asarray(values, dtype=float), digits)
    return [None if not math.isfinite(v) else float(v) for v in array.ravel()]


def view(results, path: str | Path, *, labels=None, max_frames: int = 120, max_samples: int = 600,
         sensed_points: bool = True, title: str = "quadawc flights") -> ViewPage:
    """Write the viewer page of one or several flights to ``path`` (.html).

    Parameters
    ----------
    results : Result, Flight, str or Path, or a list or dict of them
        As for :func:`quadawc.plots.replay.animate`.
    path : str or Path
        Output ``.html`` file.
    labels : list of str, optional
    max_frames : int
        Most frames of the animation (positions of the slider).
    max_samples : int
        Most samples of each plotted series and of each path.
    sensed_points : bool
        Draw the points a scan from each frame's pose hits.
    title : str

    Returns
    -------
    ViewPage
    """
    import plotly.graph_objects as go
    import plotly.io as pio
    from plotly.subplots import make_subplots

    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"{path}: expected an .html file name")
    if not (isinstance(max_frames, int) and max_frames >= 2 and isinstance(max_samples, int) and max_samples >= 2):
        raise ValueError("max_frames and max_samples: expected integers of at least 2")
    items = as_flights(results, labels)
    end = max(f.duration_s for f in items)
    times = frame_times(items, min(max_frames, max(int(end / 0.02) + 1, 2)))
    rows = len(PANELS)
    fig = make_subplots(rows=rows, cols=2, column_widths=[0.52, 0.48], horizontal_spacing=0.06,
                        vertical_spacing=0.035, shared_xaxes=True,
                        specs=[[{"type": "scene", "rowspan": rows}, {"type": "xy"}]] + [[None, {"type": "xy"}]] * (rows - 1),
                        subplot_titles=[""] + [p[0] for p in PANELS])
    drawn = _obstacles(fig, items[0], items)
    ranges = [[math.inf, -math.inf] for _ in PANELS]
    for flight in items:
        _static(fig, flight, max_samples, ranges)
    animated: dict[str, list[int]] = {}
    for flight in items:
        first = len(fig.data)
        for trace in _moving(flight, 0.0, sensed_points):
            fig.add_trace(trace, row=1, col=1)
        animated[flight.label] = list(range(first, len(fig.data)))
    limits = []
    for i, (lo, hi) in enumerate(ranges):
        lo, hi = (0.0, 1.0) if not lo < hi else (lo, hi)
        pad = 0.05 * (hi - lo)
        limits.append((lo - pad, hi + pad))
        fig.update_yaxes(range=list(limits[-1]), title_text=PANELS[i][1], row=i + 1, col=2)
    cursors = []
    for i, (lo, hi) in enumerate(limits):
        cursors.append(len(fig.data))
        fig.add_trace(go.Scatter(x=[0.0, 0.0], y=[lo, hi], mode="lines", line=dict(color="black", width=1.2),
                                 showlegend=False, hoverinfo="skip", name="cursor"), row=i + 1, col=2)
    moving = [i for indices in animated.values() for i in indices] + cursors
    frames = []  # plain dicts, added to the figure's own dict unvalidated (see _moving)
    for k, now in enumerate(times):
        data = [t for f in items for t in _moving(f, float(now), sensed_points)]
        data += [dict(type="scatter", x=[float(now)] * 2, y=list(lim)) for lim in limits]
        frames.append(dict(name=f"{k}", data=data, traces=moving))
    step_ms = 1000.0 * float(times[1] - times[0])
    _controls(fig, times, step_ms)
    _layout(fig, items, end, title)
    info = {"div": _DIV, "vehicle": animated, "cursors": cursors, "frames": len(times),
            "times": _round(times, 4), "obstacles": list(drawn)}
    figure = fig.to_dict()
    figure["frames"] = frames
    body = pio.to_html(figure, validate=False, include_plotlyjs=True, full_html=False, div_id=_DIV, auto_play=False,
                       config={"displaylogo": False, "responsive": True, "scrollZoom": True})
    page = _page(title, body, items, info, len(times), max_samples, obstacles_note(*drawn))
    size = len(page.encode())
    page = page.replace("@@SIZE@@", f"{size / 1e6:.1f} MB")
    path.write_text(page, encoding="utf-8")
    return ViewPage(path, path.stat().st_size, len(times), len(items))


def _obstacles(fig, flight: Flight, items: list[Flight]) -> tuple[int, int]:
    """The solids nearest the paths (at most :data:`~quadawc.plots.figures.MOST_OBSTACLES_3D`) as one light
    grey mesh; returns how many of how many are drawn."""
    import plotly.graph_objects as go

    start, goal = flight.scene.get("start_m"), flight.scene.get("destination_m")
    points = [f.positions for f in items] + [np.array([p], dtype=float) for p in (start, goal) if p is not None]
    chosen, total = obstacles_near(flight.obstacles, np.concatenate(points))
    if chosen:
        x, y, z, i, j, k = [], [], [], [], [], []
        for obstacle in chosen:
            xo, yo, zo, io, jo, ko = _mesh(obstacle)
            base = sum(len(v) for v in x)
            x.append(xo), y.append(yo), z.append(zo)
            i += [base + v for v in io]
            j += [base + v for v in jo]
            k += [base + v for v in ko]
        fig.add_trace(go.Mesh3d(x=_round(np.concatenate(x), 3), y=_round(np.concatenate(y), 3),
                                z=_round(-np.concatenate(z), 3), i=i, j=j, k=k, color="#999999", opacity=0.35,
                                hoverinfo="skip", showlegend=False, name="obstacles", flatshading=True),
                      row=1, col=1)
    for point, name, symbol, color in ((start, "start", "circle", "black"), (goal, "destination", "diamond", "gold")):
        if point is not None:
            fig.add_trace(go.Scatter3d(x=[point[0]], y=[point[1]], z=[-point[2]], mode="markers", name=name,
                                       marker=dict(size=6, symbol=symbol, color=color, line=dict(color="black",
                                                                                                  width=1))),
                          row=1, col=1)
    return len(chosen), total


def _mesh(obstacle):
    """Vertices and triangles of one solid (k down: the caller turns z into altitude)."""
    if isinstance(obstacle, Cylinder):
        n = 32
        angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
        (cx, cy), r, (z0, z1) = obstacle.center_m, obstacle.radius_m, obstacle.z_range_m
        x = np.concatenate([cx + r * np.cos(angle)] * 2)
        y = np.concatenate([cy + r * np.sin(angle)] * 2)
        z = np.concatenate([np.full(n, z0), np.full(n, z1)])
        i, j, k = [], [], []
        for a in range(n):
            b = (a + 1) % n
            i += [a, b]
            j += [b, b + n]
            k += [a + n, a + n]
        for ring in (0, n):  # the caps, as fans
            for a in range(1, n - 1):
                i.append(ring)
                j.append(ring + a)
                k.append(ring + a + 1)
        return x, y, z, i, j, k
    if isinstance(obstacle, Sphere):
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
        c, r = obstacle.center_m, obstacle.radius_m
        x, y, z = (c[0] + r * np.cos(u) * np.sin(v)).ravel(), (c[1] + r * np.sin(u) * np.sin(v)).ravel(), \
            (c[2] + r * np.cos(v)).ravel()
        rows, cols = u.shape
        i, j, k = [], [], []
        for a in range(rows - 1):
            for b in range(cols - 1):
                p = a * cols + b
                i += [p, p + 1]
                j += [p + 1, p + cols + 1]
                k += [p + cols, p + cols]
        return x, y, z, i, j, k
    if isinstance(obstacle, Box):
        c, h = np.array(obstacle.center_m), 0.5 * np.array(obstacle.size_m)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h + c
        faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
        i, j, k = [], [], []
        for a, b, cc, d in faces:
            i += [a, a]
            j += [b, cc]
            k += [cc, d]
        return corners[:, 0], corners[:, 1], corners[:, 2], i, j, k
    raise ValueError(f"cannot draw {type(obstacle).__name__}")


def _static(fig, flight: Flight, most: int, ranges: list) -> None:
    """A flight's path and its series on the linked plots (one legend group)."""
    import plotly.graph_objects as go

    group = dict(legendgroup=flight.label, showlegend=False)
    rows = decimate(len(flight.data), most)
    t = _round(flight.time[rows], 4)
    p = flight.positions[rows]
    fig.add_trace(go.Scatter3d(x=_round(p[:, 0]), y=_round(p[:, 1]), z=_round(-p[:, 2]), mode="lines",
                               line=dict(color=flight.color, width=4), name=flight.label,
                               legendgroup=flight.label, showlegend=True,
                               hovertemplate=flight.label + "<br>x %{x} m<br>y %{y} m<br>altitude %{z} m"),
                  row=1, col=1)
    w_max = flight.max_speed_rad_s
    dashes = _DASHES
    series = [[(f"w{i}", flight.column(f"w{i}"), dashes[i - 1], 1.2) for i in range(1, flight.rotors + 1)]
              + [("max commanded", np.max(flight.commanded_speeds, axis=1), "dot", 1.0),
                 ("w_max", np.full(len(flight.data), w_max), "dash", 0.8)],
              [("commanded", flight.column("thrust_cmd"), "dot", 1.0),
               ("delivered", flight.column("thrust_delivered"), "solid", 1.4)],
              [(f"tau{i} {kind}", flight.column(f"tau{i}_{kind}"), style, width)
               for i in (1, 2, 3) for kind, style, width in (("cmd", "dot", 0.9), ("delivered", dashes[i - 1], 1.3))],
              [(name, flight.column(name), style, 1.2) for name, style in
               (("dz_thrust", "solid"), ("dz_tau1", "dash"), ("dz_tau2", "dashdot"), ("dz_tau3", "longdash"))],
              [(f"{name} (deg)", np.degrees(flight.column(name)), style, 1.2) for name, style in
               (("phi", "solid"), ("theta", "dash"), ("psi", "dot"))],
              [("distance", flight.column("distance_to_goal"), "solid", 1.6)]]
    for panel, entries in enumerate(series):
        for name, values, dash, width in entries:
            values = values[rows]
            finite = values[np.isfinite(values)]
            if finite.size:
                lo, hi = np.percentile(finite, [0.5, 99.5])
                ranges[panel][0], ranges[panel][1] = min(ranges[panel][0], lo), max(ranges[panel][1], hi)
            fig.add_trace(go.Scatter(x=t, y=_round(values), mode="lines", name=f"{flight.label}: {name}",
                                     line=dict(color="black" if name == "w_max" else flight.color, dash=dash,
                                               width=width),
                                     hovertemplate=f"{flight.label}<br>{name} %{{y}}<br>t %{{x}} s<extra></extra>",
                                     **group), row=panel + 2 - 1, col=2)


@functools.lru_cache(maxsize=1)
def _colorscale() -> list:
    """:data:`_COLORSCALE` as Plotly's validation spells it out, which an unvalidated dict must do itself."""
    import plotly.graph_objects as go

    return [list(pair) for pair in go.scatter3d.Marker(colorscale=_COLORSCALE).colorscale]


def _moving(flight: Flight, now: float, sensed: bool) -> list:
    """The traces of ``flight`` that the frames move: its vehicle's arms, rotors and the points seen.

    The arms (:meth:`~quadawc.plots.flight.Flight.arms`) are one line trace, broken between
    arms; the rotors one marker each, N of them (a failed rotor too: its colour shows its speed).
    """
    row = int(flight.rows_at([now])[0])
    centre, rotors = flight.frame(row, _VEHICLE_SCALE)
    points = []
    for start, end in flight.arms(centre, rotors):
        points += [start, end, [np.nan] * 3]
    arms = np.array(points[:-1])  # one line, broken (NaN) between arms
    closeness = np.clip(flight.speeds[row] / flight.max_speed_rad_s, 0.0, 1.0)
    held = flight.saturated(np.array([row]))[0]
    seen = flight.sensed_points(row) if sensed else np.empty((0, 3))
    group = dict(legendgroup=flight.label, showlegend=False)
    # Plain dicts, as Plotly's JSON has them: each frame repeats these traces, and building
    # them as validated graph objects took most of the page's time (benchmarks/README.md).
    return [
        dict(type="scatter3d", x=_round(arms[:, 0]), y=_round(arms[:, 1]), z=_round(-arms[:, 2]), mode="lines",
             line=dict(color="#222222", width=6), name=f"{flight.label}: vehicle", hoverinfo="skip", **group),
        dict(type="scatter3d", x=_round(rotors[:, 0]), y=_round(rotors[:, 1]), z=_round(-rotors[:, 2]),
             mode="markers",
             marker=dict(size=[9 if h else 6 for h in held], color=_round(closeness, 3),
                         colorscale=_colorscale(), cmin=0.0, cmax=1.0,
                         symbol=["diamond" if h else "circle" for h in held],
                         line=dict(color="red", width=2)),
             name=f"{flight.label}: rotors",
             text=[f"w{i + 1} = {flight.speeds[row, i]:.0f} rad/s" + (" (held at w_max)" if held[i] else "")
                   for i in range(flight.rotors)],
             hovertemplate="%{text}<extra>" + html.escape(flight.label) + f" t = {now:.2f} s</extra>", **group),
        dict(type="scatter3d", x=_round(seen[:, 0], 3), y=_round(seen[:, 1], 3), z=_round(-seen[:, 2], 3),
             mode="markers", marker=dict(size=2, color=flight.color, opacity=0.6),
             name=f"{flight.label}: sensed points", hoverinfo="skip", **group),
    ]


def _controls(fig, times: np.ndarray, step_ms: float) -> None:
    """The play/pause buttons and the time slider (one step per frame)."""
    still = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
    play = {"frame": {"duration": step_ms, "redraw": True}, "fromcurrent": True, "transition": {"duration": 0},
            "mode": "immediate"}
    fig.update_layout(
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=-0.04, xanchor="left", yanchor="top",
                          showactive=False, pad=dict(t=0, r=8),
                          buttons=[dict(label="Play", method="animate", args=[None, play]),
                                   dict(label="Pause", method="animate",
                                        args=[[None], {"mode": "immediate", "frame": {"duration": 0, "redraw": False},
                                                       "transition": {"duration": 0}}])])],
        sliders=[dict(active=0, x=0.1, y=-0.02, len=0.9, xanchor="left", yanchor="top", pad=dict(t=0),
                      currentvalue=dict(prefix="simulated time t = ", suffix=" s", font=dict(size=13, color="#222")),
                      font=dict(color="rgba(0,0,0,0)"),  # 120 step labels are unreadable; the value above says t
                      transition=dict(duration=0),
                      steps=[dict(label=f"{t:.2f}", method="animate", args=[[f"{k}"], still])
                             for k, t in enumerate(times)])])


def _layout(fig, items: list[Flight], end: float, title: str) -> None:
    """Axes titles, the camera, the legend (the page's heading carries ``title``)."""
    fig.update_xaxes(range=[0, end], row=len(PANELS), col=2, title_text="time (s)")
    fig.update_scenes(xaxis_title="x (m)", yaxis_title="y (m)", zaxis_title="altitude -z (m)", aspectmode="data",
                      camera=dict(eye=dict(x=-0.9, y=-1.9, z=0.9)))
    fig.update_layout(height=900, margin=dict(l=10, r=10, t=40, b=90),
                      legend=dict(orientation="h", x=0.0, y=1.03, yanchor="bottom"), hovermode="closest",
                      template="plotly_white")
    fig.update_annotations(font_size=11)


def _page(title: str, body: str, items: list[Flight], info: dict, frames: int, most: int, note: str = "") -> str:
    """The whole page: heading, the plot, each run's summary table and a note on decimation and size."""
    def number(value, digits: int) -> str:
        return "" if value is None or not isinstance(value, (int, float)) or not math.isfinite(value) \
            else f"{value:.{digits}f}"

    rows = []
    for f in items:
        s = f.summary
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in (
            f'<span style="color:{f.color}">&#9632;</span> {html.escape(f.label)}',
            html.escape(f.termination), number(s.get("duration_s", f.duration_s), 2),
            number(s.get("path_length_m"), 3), number(s.get("time_saturated_s"), 3),
            number(s.get("max_commanded_propeller_speed_rad_s"), 1),
            number(s.get("max_delivered_propeller_speed_rad_s"), 1), number(s.get("min_clearance_m"), 3),
            f"{min(len(f.data), most)} of {len(f.data)}")) + "</tr>")
    head = ("flight", "termination", "ended at (s)", "path length (m)", "time saturated (s)",
            "max commanded speed (rad/s)", "max delivered speed (rad/s)", "min clearance (m)", "samples plotted")
    note = f" {html.escape(note[:1].upper() + note[1:])}." if note else ""  # "Obstacles: 200 of 1000 drawn (...)."
    table = ("<table id='summary'><thead><tr>"
 + "".join(f"<th>{h}</th>" for h in head) + "</tr></thead><tbody>"
             + "".join(rows) + "</tbody></table>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 12px 18px; color: #222; }}
table {{ border-collapse: collapse; font-size: 13px; margin: 8px 0; }}
th, td {{ border-bottom: 1px solid #ddd; padding: 3px 9px; text-align: right; }}
th:first-child, td:first-child {{ text-align: left; }}
p.note {{ font-size: 12px; color: #555; }}
</style></head><body>
<h2 style="margin:4px 0">{html.escape(title)}</h2>
{table}
{body}
<p class="note">Drag to rotate the scene, scroll to zoom; click a flight in the legend to hide or show it.
Rotor colour: propeller speed / w_max (diamond: held at w_max by the saturation); the vehicle's frame is drawn
{_VEHICLE_SCALE:g} times its size; sensed points: a scan from the shown pose, without range noise.
Decimated: {frames} frames, at most {most} samples per series.{note}
Page size @@SIZE@@ (plotly.js inlined: no network needed). Made by quadawc.</p>

<script>window.QUADAWC_VIEW = {script_json(info)};</script>
</body></html>
"""
