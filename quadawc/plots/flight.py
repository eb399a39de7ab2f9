"""A flight to draw: its time series and the scene around it, from a Result or from files.

The replays (:mod:`quadawc.plots.animate`) and the viewer page (:mod:`quadawc.plots.view`)
draw :class:`Flight` objects, made from a :class:`~quadawc.sim.result.Result` or read back
from what ``quadawc run`` and ``quadawc paper`` write. A time series alone does not say
where the obstacles stand or what w_max is, so beside each time series ``X.parquet`` (or
``X.csv``) these commands write its scene, ``X.scene.json``: the subset of the scenario that
a drawing needs, in the key layout of scenario TOML files (``docs/viewer.md``)::

    {"format": "quadawc-scene/1", "label": "Case 2", "name": "paper-case2", "case": 2,
     "saturation": true, "strategy": "clip", "awc_deadzone": "box",
     "start_m": [...], "destination_m": [...], "ground_z_m": null,
     "vehicle": {"max_propeller_speed_rad_s": 630.0, "arm_length_m": 0.1185, "radius_m": 0.2,
                 "rotor_layout": "quad-x"},
     "sensor": {"range_m": 5.0, ...every Sensor field},
     "obstacles": [{"type": "cylinder", "center_m": [...], "radius_m": 0.3, "z_range_m": [0, 5]}],
     "wind": [{"type": "rectangular_gust", "start_s": 1.0, "end_s": 3.0}],
     "summary": {...Result.summary()}}

The vehicle's ``rotor_layout`` is a name of :data:`quadawc.model.rotors.ROTOR_LAYOUTS` or,
for a layout of one's own, ``{"name": ..., "positions": [[x, y], ...], "spins": [1, -1, ...]}``
(positions in arm lengths, as in a scenario file). A time series without a scene file still
loads (no obstacles, the default vehicle's w_max, a warning says so); a scene without
``rotor_layout`` (written before there were other layouts) is read by the rotors its time
series has (:meth:`Flight.layout`).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from quadawc.model.dynamics import rotation_matrix
from quadawc.model.rotors import MAX_ROTORS, QUAD_X, RotorLayout, rotor_layout
from quadawc.model.saturation import MIXER_SIGNS
from quadawc.model.sensor import SCAN_WORK_ROWS, Sensor, rays_per_azimuth, scan
from quadawc.model.vehicle import Vehicle
from quadawc.model.world import Box, Cylinder, Sphere, encode_world

__all__ = ["Flight", "SCENE_FORMAT", "SCENE_SUFFIX", "scene_dict", "scene_path", "write_scene", "flights",
           "load_flights", "FLIGHT_COLORS", "rotor_count"]

SCENE_FORMAT = "quadawc-scene/1"
#: The scene file beside a time series ``X.parquet``: ``X.scene.json``.
SCENE_SUFFIX = ".scene.json"
_OBSTACLE_TYPES = {Sphere: "sphere", Box: "box", Cylinder: "cylinder"}
_OBSTACLE_KINDS = {name: kind for kind, name in _OBSTACLE_TYPES.items()}
_WIND_TYPES = {"RectangularGust": "rectangular_gust", "ConstantWind": "constant",
               "OneMinusCosineGust": "one_minus_cosine", "DrydenTurbulence": "dryden"}
_TIME_SERIES = (".parquet", ".csv")
#: The largest position (m) or angle (rad) drawn: beyond it a run has diverged (as the static figures cut it).
_SANE_M = 1e6
#: The largest time drawn (s, 32 years): a row beyond it is cut off as a blow-up is.
_SANE_S = 1e9

#: Colours of successive flights (the paper's cases keep those of Figure 6: see :func:`_case_color`).
FLIGHT_COLORS = ("#2ca02c", "#1f77b4", "#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
_CASE_COLORS = {(1, None): "#2ca02c", (2, None): "#1f77b4", (3, "box"): "#d62728", (3, "propeller"): "#9467bd"}
#: The quad-X's rotor positions in B, per unit arm length: rotor i sits where the mixer's signs H put it
#: (tau1 grows with the rotors at -b2, tau2 with those at +b1; eq. (64)), an X layout. Other
#: layouts: :meth:`Flight.rotor_offsets`.
ROTOR_OFFSETS = np.stack([MIXER_SIGNS[2], -MIXER_SIGNS[1], np.zeros(4)], axis=1)
_rotation = getattr(rotation_matrix, "py_func", rotation_matrix)  # plain Python: drawing compiles nothing


def scene_dict(scenario, summary: dict | None = None, label: str | None = None) -> dict:
    """The drawing subset of ``scenario`` as a JSON-ready dict (the layout of ``X.scene.json``)."""
    def fields_of(value) -> dict:
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}

    vehicle = scenario.vehicle
    wind = []
    for model in scenario.wind:
        entry = {"type": _WIND_TYPES.get(type(model).__name__, type(model).__name__)}
        for name in ("start_s", "end_s"):
            if hasattr(model, name):
                entry[name] = float(getattr(model, name))
        wind.append(entry)
    case = getattr(scenario, "case", None)
    return {
        "format": SCENE_FORMAT,
        "label": label or scenario.name,
        "name": scenario.name,
        "case": case,
        "saturation": bool(scenario.saturation),
        "strategy": scenario.strategy,
        "awc_deadzone": scenario.awc_deadzone,
        "start_m": list(scenario.start_m),
        "destination_m": list(scenario.destination_m),
        "ground_z_m": getattr(scenario, "ground_z_m", None),
        "vehicle": {"max_propeller_speed_rad_s": vehicle.max_propeller_speed_rad_s,
                    "arm_length_m": vehicle.arm_length_m, "radius_m": vehicle.radius_m,
                    "rotor_layout": _layout_entry(vehicle.rotor_layout)},
        "sensor": fields_of(scenario.sensor),
        "obstacles": [{"type": _OBSTACLE_TYPES[type(o)], **fields_of(o)} for o in scenario.obstacles],
        "wind": wind,
        "summary": summary or {},
    }


def _layout_entry(layout):
    """A vehicle's ``rotor_layout`` as the scene holds it: a shipped layout's name, else its positions and spins."""
    if isinstance(layout, str):
        return layout
    return {"name": layout.name, "positions": _plain(layout.positions), "spins": list(layout.spins)}


def rotor_count(columns: Sequence[str]) -> int:
    """N, how many rotors a time series logs: its columns ``w1`` to ``wN`` (0 when it has no ``w1``).

    Parameters
    ----------
    columns : sequence of str
        The time series' column names.

    Returns
    -------
    int
    """
    n = 0
    while n < MAX_ROTORS and f"w{n + 1}" in columns:
        n += 1
    return n


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def scene_path(time_series: str | Path) -> Path:
    """The scene file beside a time series: ``X.parquet`` -> ``X.scene.json``."""
    time_series = Path(time_series)
    return time_series.with_name(time_series.stem + SCENE_SUFFIX)


def write_scene(result, path: str | Path, label: str | None = None) -> Path:
    """Write ``result``'s scene (:func:`scene_dict`, with its summary) as JSON to ``path``."""
    path = Path(path)
    scene = scene_dict(result.scenario, result.summary(), label)
    # Indented for a reader; a world of thousands of obstacles compact (json's fast encoder: 100,000 in 0.3 s, not 3 s).
    indent = 1 if len(scene["obstacles"]) <= 1000 else None
    path.write_text(json.dumps(scene, indent=indent) + "\n")
    return path



@dataclass(frozen=True, eq=False)
class Flight:
    """One flight as the replays draw it: a time series (SI units, :data:`~quadawc.sim.layout.COLUMNS`) and its scene.

    Attributes
    ----------
    label : str
        Its name in legends and titles.
    data : ndarray, shape (n_samples, len(columns))
        The logged rows up to the last finite, sane state (a diverged run's blow-up is cut off).
    columns : tuple of str
    scene : dict
        What :func:`scene_dict` holds.
    color : str
    """

    label: str
    data: np.ndarray = field(repr=False)
    columns: tuple[str, ...]
    scene: dict = field(repr=False)
    color: str = "#1f77b4"

    def column(self, name: str) -> np.ndarray:
        """One series by name; NaN where the time series lacks it (an older or a reduced file)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            return np.full(len(self.data), np.nan)

    @property
    def time(self) -> np.ndarray:
        return self.column("time")

    @property
    def positions(self) -> np.ndarray:
        """Positions in I (m), shape (n_samples, 3)."""
        return np.stack([self.column(n) for n in ("x", "y", "z")], axis=1)

    @functools.cached_property
    def layout(self) -> RotorLayout:
        """The vehicle's rotor layout (:mod:`quadawc.model.rotors`): where its rotors are, in arm lengths.

        The scene's ``vehicle.rotor_layout``, a layout's name or a dict of its positions and
        spins. A scene without one is read by the rotors the time series logs (:func:`rotor_count`):
        up to 4, the paper's quad-X; N more, N rotors on the quad-X's rotor circle (radius
        sqrt(2) arm lengths) at -180/N + 360 i/N deg from b1 towards b2 (``hexa-x`` and
        ``octo-x`` for 6 and 8). A ``rotor_layout`` that is no layout raises a one-line ValueError.
        """
        vehicle = self.scene.get("vehicle")
        entry = vehicle.get("rotor_layout") if isinstance(vehicle, dict) else None
        if entry is None:
            n = rotor_count(self.columns)
            if n <= 4:
                return QUAD_X
            angles = [math.radians(-180.0 / n + 360.0 * i / n) for i in range(n)]
            return RotorLayout(f"{n} rotors", tuple((math.sqrt(2.0) * math.cos(a), math.sqrt(2.0) * math.sin(a))
                                                    for a in angles), tuple(1 if i % 2 == 0 else -1 for i in range(n)))
        try:
            if isinstance(entry, dict):
                return RotorLayout(entry.get("name", "custom"), entry.get("positions"), entry.get("spins"))
            return rotor_layout(entry)
        except (TypeError, ValueError) as error:
            raise ValueError(f"{self.label}: its scene's vehicle.rotor_layout: {str(error)[:200]}") from None

    @property
    def rotors(self) -> int:
        """N, the number of rotors (of :attr:`layout`)."""
        return self.layout.rotors

    @property
    def rotor_offsets(self) -> np.ndarray:
        """The rotor positions in B per unit arm length, shape (N, 3) (in the rotor plane: b3 component 0).

        For the quad-X these are :data:`ROTOR_OFFSETS`.
        """
        return np.array([[x, y, 0.0] for x, y in self.layout.positions])

    @property
    def speeds(self) -> np.ndarray:
        """Delivered propeller speeds (rad/s), shape (n_samples, N); NaN for a rotor the time series lacks."""
        return np.stack([self.column(f"w{i}") for i in range(1, self.rotors + 1)], axis=1)

    @property
    def commanded_speeds(self) -> np.ndarray:
        """Commanded propeller speeds, before saturation (rad/s), shape (n_samples, N)."""
        return np.stack([self.column(f"w{i}_cmd") for i in range(1, self.rotors + 1)], axis=1)

    @property
    def max_speed_rad_s(self) -> float:
        """w_max (rad/s)."""
        return float(self.scene["vehicle"]["max_propeller_speed_rad_s"])

    @property
    def duration_s(self) -> float:
        return float(self.time[-1]) if len(self.data) else 0.0

    @property
    def summary(self) -> dict:
        return self.scene.get("summary") or {}

    @property
    def termination(self) -> str:
        return str(self.summary.get("termination", "ended"))

    @functools.cached_property
    def obstacles(self) -> tuple:
        """The scene's solids as :mod:`quadawc.model.world` objects (built once)."""
        out = []
        for i, entry in enumerate(self.scene.get("obstacles", ())):
            try:
                entry = dict(entry)
                out.append(_OBSTACLE_KINDS[entry.pop("type")](**entry))
            except (KeyError, TypeError, ValueError) as error:
                raise ValueError(f"{self.label}: its scene's obstacles[{i}]: not a sphere, box or cylinder "
                                 f"({type(error).__name__}: {str(error)[:120]})") from None
        return tuple(out)

    @functools.cached_property
    def _scanned_world(self) -> np.ndarray:
        """The encoded obstacles that a scan from the path can hit: those within the sensor's range of it."""
        from quadawc.plots.figures import obstacles_near

        sensor = self._sensor()
        if sensor is None or not self.obstacles:
            return encode_world(())
        near, _ = obstacles_near(self.obstacles, self.positions, most=None, within_m=float(sensor.range_m))
        return encode_world(near)

    @property
    def gust_intervals(self) -> list[tuple[float, float]]:
        """(start, end) of the scene's gusts (s)."""
        return [(w["start_s"], w["end_s"]) for w in self.scene.get("wind", ()) if "start_s" in w and "end_s" in w]

    def rows_at(self, times: np.ndarray) -> np.ndarray:
        """Index of the last sample at or before each time (the end once the flight is over)."""
        return np.clip(np.searchsorted(self.time, np.asarray(times), side="right") - 1, 0, len(self.data) - 1)

    def saturated(self, rows: np.ndarray) -> np.ndarray:
        """Whether each propeller is held at w_max by the saturation at ``rows``, shape (len(rows), N)."""
        if not self.scene.get("saturation", True):
            return np.zeros((len(rows), self.rotors), dtype=bool)
        return self.commanded_speeds[rows] >= self.max_speed_rad_s * (1 - 1e-9)

    def frame(self, row: int, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """The vehicle drawn at one sample: (centre (3,), rotor centres (N, 3)) in I (m).

        The rotors sit at their layout's positions times the arm length l (:attr:`rotor_offsets`;
        for the quad-X, l from both body axes, :data:`ROTOR_OFFSETS`), turned by the logged
        attitude, the frame drawn ``scale`` times its size (a 0.12 m arm is invisible in a 5 m scene).
        """
        state = self.data[row]
        centre = np.array([state[self.columns.index(n)] for n in ("x", "y", "z")])
        angles = [state[self.columns.index(n)] for n in ("phi", "theta", "psi")]
        rotation = _rotation(*angles, np.empty((3, 3)))  # O: I to B
        arm = float(self.scene["vehicle"]["arm_length_m"]) * scale
        return centre, centre + (arm * self.rotor_offsets) @ rotation

    def arms(self, centre: np.ndarray, rotors: np.ndarray) -> np.ndarray:
        """The arms drawn between a :meth:`frame`'s points (m, in I): shape (n_arms, 2, 3), each arm's two ends.

        The quad-X is drawn as its two crossing arms, rotor 1 to 3 and rotor 2 to 4; any
        other layout with one arm from the centre to each rotor (N arms).
        """
        if self.layout == QUAD_X:
            return np.array([[rotors[0], rotors[2]], [rotors[1], rotors[3]]])
        return np.array([[centre, rotor] for rotor in rotors])

    def sensed_points(self, row: int) -> np.ndarray:
        """The points a scan from the pose at ``row`` hits, in I (m), shape (n, 3).

        The sensor's own ray cast (:func:`quadawc.model.sensor.scan`) from the logged pose,
        without its range noise: the time series logs how many points the vehicle saw, not
        where they were.
        """
        sensor = self._sensor()
        world = self._scanned_world
        if sensor is None or not len(world):
            return np.empty((0, 3))
        centre, _ = self.frame(row)
        state = self.data[row]
        angles = [state[self.columns.index(n)] for n in ("phi", "theta", "psi")]
        rotation = _rotation(*angles, np.empty((3, 3)))
        directions = np.ascontiguousarray(sensor.directions().T)
        n_rays = directions.shape[1]
        out = np.empty((n_rays, 3))
        n = scan(centre, rotation, directions, rays_per_azimuth(sensor), sensor.range_m, 0.0,
                 world, np.ones(1, dtype=np.int64), np.empty((SCAN_WORK_ROWS, n_rays)), out)

        return centre + out[:n] @ rotation

    def _sensor(self) -> Sensor | None:
        fields = self.scene.get("sensor")
        if not fields:
            return None
        return Sensor(**{k: v for k, v in fields.items() if k in {f.name for f in dataclasses.fields(Sensor)}})


def _case_color(scene: dict, index: int) -> str:
    key = (scene.get("case"), scene.get("awc_deadzone") if scene.get("case") == 3 else None)
    return _CASE_COLORS.get(key, FLIGHT_COLORS[index % len(FLIGHT_COLORS)])


def _sane_rows(data: np.ndarray, columns: Sequence[str], where: str) -> np.ndarray:
    """``data`` up to the last row whose time is finite and whose state is finite and of sane size.

    A diverged run's blow-up is cut off, as the static figures cut it. ``where`` (a file, a
    label) names the flight in the ValueError raised when not even the first row is sane or
    when the time goes backwards: there is nothing to draw then.
    """
    names = ("x", "y", "z", "phi", "theta", "psi")
    index = [columns.index(n) for n in names if n in columns]
    state = data[:, index]
    time = data[:, columns.index("time")] if "time" in columns else np.zeros(len(data))
    with np.errstate(invalid="ignore"):
        sane = np.all(np.isfinite(state) & (np.abs(state) < _SANE_M), axis=1) & (np.abs(time) < _SANE_S)
    bad = np.flatnonzero(~sane)
    if bad.size and bad[0] == 0:
        raise ValueError(f"{where}: its first row has no finite state of sane size (x, y, z, phi, theta, psi "
                         f"below {_SANE_M:g} in size, time below {_SANE_S:g} s): nothing to draw")
    data = data if bad.size == 0 else data[: int(bad[0])]
    back = np.flatnonzero(np.diff(time[: len(data)]) < 0)
    if back.size:
        k = int(back[0]) + 1
        raise ValueError(f"{where}: time goes back at row {k} ({time[k - 1]:g} s, then {time[k]:g} s): "
                         "expected one flight's time series")
    return data


def _from_result(result, label: str | None, index: int) -> Flight:
    scene = scene_dict(result.scenario, result.summary(), label)
    if len(result.data) == 0:
        raise ValueError(f"{scene['label']}: the result has no time series (flown with log='summary')")
    return Flight(scene["label"], _sane_rows(result.data, result.columns, scene["label"]), tuple(result.columns), scene,
                  _case_color(scene, index))


def flights(items, labels: Sequence[str] | None = None) -> list[Flight]:
    """Flights from a Result, a Flight, a file or folder name, or a list or dict of them (keys: labels)."""
    if isinstance(items, dict):
        labels = list(items) if labels is None else labels
        items = list(items.values())
    if not isinstance(items, (list, tuple)):
        items = [items]
    out: list[Flight] = []
    for i, item in enumerate(items):
        label = labels[i] if labels is not None and i < len(labels) else None
        if isinstance(item, Flight):
            out.append(dataclasses.replace(item, label=label or item.label))
        elif isinstance(item, (str, Path)):
            out += load_flights(item)
        else:
            out.append(_from_result(item, label, len(out)))
    if not out:
        raise ValueError("no flight to draw")
    return out


def load_flights(path: str | Path) -> list[Flight]:
    """Read flights back from a ``quadawc run`` folder, a ``quadawc paper`` folder or a time-series file.

    A paper folder gives its cases (``case*.parquet`` or ``.csv``, the paper gains' flights,
    not ``*_designed``) in the order of Table 1. Every problem raises a one-line ValueError.
    """
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file or folder")
    if path.is_dir():
        files = _folder_time_series(path)
        return [_read_flight(f, i) for i, f in enumerate(files)]
    if path.suffix not in _TIME_SERIES:
        raise ValueError(f"{path}: expected a .parquet or .csv time series, or a quadawc run or paper folder")
    return [_read_flight(path, 0)]


def _folder_time_series(folder: Path) -> list[Path]:
    for suffix in _TIME_SERIES:
        run = folder / f"timeseries{suffix}"
        if run.is_file():
            return [run]
    cases = [p for suffix in _TIME_SERIES for p in folder.glob(f"case*{suffix}") if "_designed" not in p.stem]
    if cases:
        return sorted(cases, key=lambda p: p.stem)  # case1, case2, case3-box, case3-propeller
    raise ValueError(f"{folder}: not a quadawc run folder (timeseries.parquet) or paper folder (case*.parquet)")


def _read_flight(path: Path, index: int) -> Flight:
    import pandas as pd

    try:
        frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except Exception as error:  # pyarrow and pandas raise many kinds; the user needs one line
        raise ValueError(f"{path}: not a readable time series ({type(error).__name__}: {str(error)[:120]})") from None
    missing = [n for n in ("time", "x", "y", "z", "phi", "theta", "psi") if n not in frame.columns]
    if missing or len(frame) == 0:
        raise ValueError(f"{path}: not a quadawc time series (" + (f"no column {', '.join(missing)})" if missing
                                                                    else "no rows)"))
    columns = tuple(str(c) for c in frame.columns)
    try:
        values = frame.to_numpy(dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: not a time series of numbers ({type(error).__name__}: {str(error)[:120]})") from None
    data = _sane_rows(values, columns, str(path))  # before the scene: an unusable file is one error, no warning
    scene = _read_scene(path)
    return Flight(scene["label"], data, columns, scene, _case_color(scene, index))


def _read_scene(path: Path) -> dict:
    scene_file = scene_path(path)
    if scene_file.is_file():
        try:
            scene = json.loads(scene_file.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise ValueError(f"{scene_file}: not valid JSON ({error})") from None
        if not isinstance(scene, dict) or scene.get("format") != SCENE_FORMAT:
            raise ValueError(f"{scene_file}: not a quadawc scene file (format {SCENE_FORMAT!r})")
        return scene
    warnings.warn(f"{path}: no {scene_file.name} beside it: drawn without obstacles, with the default vehicle's "
                  "w_max")
    vehicle = Vehicle()
    scene = {"format": SCENE_FORMAT, "label": path.stem, "saturation": True, "obstacles": [], "wind": [],
             "vehicle": {"max_propeller_speed_rad_s": vehicle.max_propeller_speed_rad_s,
                         "arm_length_m": vehicle.arm_length_m, "radius_m": vehicle.radius_m}}
    summary = path.with_name("summary.json")
    if summary.is_file():
        try:
            scene["summary"] = json.loads(summary.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            pass
    return scene


def decimate(n_samples: int, most: int) -> np.ndarray:
    """Indices of at most ``most`` evenly spaced samples of ``n_samples``, the last one included."""
    if n_samples <= most:
        return np.arange(n_samples)
    return np.unique(np.linspace(0, n_samples - 1, most).round().astype(int))


def frame_times(items: Iterable[Flight], count: int) -> np.ndarray:
    """``count`` evenly spaced times from 0 to the longest flight's end (s)."""
    end = max(f.duration_s for f in items)
    return np.linspace(0.0, end, max(int(count), 2))
