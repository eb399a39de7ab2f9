"""The figures, flights, viewer page and replays draw every rotor of a hexa-X or octo-X, a failed one too."""

import dataclasses
import json
import math

import numpy as np
import pytest

from quadawc import simulate
from quadawc.model.rotors import ROTOR_LAYOUTS
from quadawc.plots import load_flights, write_scene
from quadawc.plots.figures import plot_propeller_speeds
from quadawc.plots.flight import ROTOR_OFFSETS, flights
from quadawc.scenario.paper import paper
from quadawc.scenario.scenario import MotorFailure

FAILED = 5  # rotor 5 of the hexa-X fails (speed 0) from FAILED_AT_S on
FAILED_AT_S = 1.5
SCALE = 3.0  # the frame drawn 3 times its size, as the viewer and the replays draw it


def _flown(layout: str, duration_s: float, failures=()):
    case = paper(3, duration_s=duration_s)
    vehicle = dataclasses.replace(case.vehicle, rotor_layout=layout)
    return simulate(dataclasses.replace(case, vehicle=vehicle, strategy="px4", motor_failures=failures), log="full")


@pytest.fixture(scope="module")
def hexa():
    return _flown("hexa-x", 3.0, (MotorFailure(rotor=FAILED, time_s=FAILED_AT_S),))


@pytest.fixture(scope="module")
def octo():
    return _flown("octo-x", 1.0)


@pytest.fixture(scope="module")
def quad():
    return simulate(paper(2, duration_s=0.5))


def _level(flight, psi: float = 0.0):
    """``flight`` with every sample's attitude set to phi = theta = 0 and yaw ``psi`` (rad)."""
    data = flight.data.copy()
    for name, value in (("phi", 0.0), ("theta", 0.0), ("psi", psi)):
        data[:, flight.columns.index(name)] = value
    return dataclasses.replace(flight, data=data)


def _ring(n: int, start_deg: float, arm_m: float) -> np.ndarray:
    """Rotor centres (m) in B of n rotors at start + 360 i/n deg from b1 towards b2, radius sqrt(2) l."""
    angles = np.radians(start_deg + 360.0 / n * np.arange(n))
    return math.sqrt(2.0) * arm_m * np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], axis=1)


def _after_failure(flight) -> int:
    return int(flight.rows_at([FAILED_AT_S + 0.2])[0])


@pytest.mark.parametrize("name, n", [("hexa", 6), ("octo", 8)])
def test_the_propeller_figure_draws_one_delivered_line_per_rotor(name, n, request):
    result = request.getfixturevalue(name)
    assert [c for c in result.columns if c.startswith("w") and not c.endswith("_cmd")][-1] == f"w{n}"
    ax = plot_propeller_speeds(result).axes[0]
    delivered = [line for line in ax.lines if line.get_label().startswith("$\\omega_")]
    assert [line.get_label() for line in delivered] == [f"$\\omega_{i}$" for i in range(1, n + 1)]
    for i, line in enumerate(delivered, start=1):
        np.testing.assert_array_equal(line.get_ydata(), result.column(f"w{i}"))
    # A quad's four colours as they were, then four more: every rotor its own.
    colors = [line.get_color() for line in delivered]
    assert colors[:4] == ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"] and len(set(colors)) == n
    commanded = [line for line in ax.lines if line.get_linestyle() == "--" and not line.get_label().startswith("$")]
    assert len(commanded) >= n  # the commanded speeds, and the w_max line


def test_a_failed_rotor_s_line_drops_to_zero(hexa):
    ax = plot_propeller_speeds(hexa).axes[0]
    (line,) = [line for line in ax.lines if line.get_label() == f"$\\omega_{FAILED}$"]
    after = hexa.time > FAILED_AT_S + 1e-9
    assert np.all(np.asarray(line.get_ydata())[after] == 0.0) and np.any(np.asarray(line.get_ydata())[~after] > 100)


@pytest.mark.parametrize("name, n", [("hexa", 6), ("octo", 8)])
def test_a_flight_gives_every_rotor_s_speeds(name, n, request):
    result = request.getfixturevalue(name)
    (flight,) = flights(result)
    assert flight.rotors == n and flight.scene["vehicle"]["rotor_layout"] == f"{name}-x"
    assert flight.speeds.shape == flight.commanded_speeds.shape == (len(flight.data), n)
    np.testing.assert_array_equal(flight.speeds, result.columns_of(*(f"w{i}" for i in range(1, n + 1))))
    np.testing.assert_array_equal(flight.commanded_speeds,
                                  result.columns_of(*(f"w{i}_cmd" for i in range(1, n + 1))))
    assert flight.saturated(np.arange(3)).shape == (3, n)


@pytest.mark.parametrize("name, n, start_deg", [("hexa", 6, -30.0), ("octo", 8, -22.5)])
def test_frame_puts_the_rotors_at_the_layout_s_positions(name, n, start_deg, request):
    (flight,) = flights(request.getfixturevalue(name))
    arm_m = flight.scene["vehicle"]["arm_length_m"]
    body = _ring(n, start_deg, arm_m * SCALE)
    row = len(flight.data) // 2
    centre, rotors = _level(flight).frame(row, SCALE)
    np.testing.assert_allclose(centre, flight.positions[row])
    np.testing.assert_allclose(rotors, centre + body, atol=1e-12)
    # Yawed by 90 deg, b1 points along the inertial y axis: a rotor at (x, y) in B is at (-y, x) in I.
    _, yawed = _level(flight, psi=math.pi / 2).frame(row, SCALE)
    np.testing.assert_allclose(yawed, centre + np.stack([-body[:, 1], body[:, 0], body[:, 2]], axis=1), atol=1e-12)
    # Each arm from the centre to a rotor.
    arms = flight.arms(centre, rotors)
    assert arms.shape == (n, 2, 3)
    np.testing.assert_array_equal(arms[:, 0], np.tile(centre, (n, 1)))
    np.testing.assert_array_equal(arms[:, 1], rotors)


def test_a_quad_x_frame_is_as_it_was(quad):
    (flight,) = flights(quad)
    arm_m = flight.scene["vehicle"]["arm_length_m"]
    assert flight.rotors == 4 and flight.speeds.shape == (len(flight.data), 4)
    l = arm_m * SCALE  # front-left, front-right, back-right, back-left: l from both body axes
    body = np.array([[l, -l, 0.0], [l, l, 0.0], [-l, l, 0.0], [-l, -l, 0.0]])
    row = len(flight.data) - 1
    centre, rotors = _level(flight).frame(row, SCALE)
    np.testing.assert_array_equal(rotors, centre + body)
    np.testing.assert_array_equal(flight.rotor_offsets, ROTOR_OFFSETS)
    # At the flown attitude too: the same rotation of the same offsets as before.
    from quadawc.model.dynamics import rotation_matrix

    centre, rotors = flight.frame(row, SCALE)
    angles = [flight.column(n)[row] for n in ("phi", "theta", "psi")]
    rotation = rotation_matrix.py_func(*angles, np.empty((3, 3)))
    np.testing.assert_array_equal(rotors, centre + (arm_m * SCALE * ROTOR_OFFSETS) @ rotation)
    # Two crossing arms, rotor 1 to 3 and rotor 2 to 4.
    np.testing.assert_array_equal(flight.arms(centre, rotors), [[rotors[0], rotors[2]], [rotors[1], rotors[3]]])


def test_the_layout_is_read_back_from_the_scene_file_or_the_columns(hexa, tmp_path):
    hexa.save(tmp_path / "timeseries.parquet")
    write_scene(hexa, tmp_path / "timeseries.scene.json")
    (flight,) = load_flights(tmp_path)
    assert flight.layout == ROTOR_LAYOUTS["hexa-x"] and flight.speeds.shape[1] == 6
    # A scene without a rotor_layout (written before there were other layouts): six columns, a hexa-X.
    scene = json.loads((tmp_path / "timeseries.scene.json").read_text())
    del scene["vehicle"]["rotor_layout"]
    bare = dataclasses.replace(flight, scene=scene)
    np.testing.assert_allclose(bare.rotor_offsets, _ring(6, -30.0, 1.0), atol=1e-12)
    # A layout of one's own, as a dict of positions (arm lengths) and spins.
    positions = [[2.0, 0.0], [1.0, 1.5], [-1.0, 1.5], [-2.0, 0.0], [-1.0, -1.5], [1.0, -1.5]]
    scene["vehicle"]["rotor_layout"] = {"name": "wide", "positions": positions, "spins": [1, -1, 1, -1, 1, -1]}
    own = _level(dataclasses.replace(flight, scene=scene))
    centre, rotors = own.frame(0, 1.0)
    arm_m = scene["vehicle"]["arm_length_m"]
    np.testing.assert_allclose(rotors[:, :2], centre[:2] + arm_m * np.array(positions), atol=1e-12)
    scene["vehicle"]["rotor_layout"] = "tri-y"
    with pytest.raises(ValueError, match="rotor_layout"):
        dataclasses.replace(flight, scene=scene).frame(0)


def _page_traces(text: str) -> list[dict]:
    """The traces the page's Plotly.newPlot call draws first."""
    start = text.index('"quadawc-view",', text.index("Plotly.newPlot(")) + len('"quadawc-view",')
    while text[start].isspace():
        start += 1
    return json.JSONDecoder().raw_decode(text, start)[0]


def test_the_viewer_page_draws_six_rotors_a_failed_one_too(hexa, tmp_path):
    pytest.importorskip("plotly", reason="the 'view' extra (plotly) is not installed")
    from quadawc.plots.viewer import _moving, view

    page = view(hexa, tmp_path / "v.html", sensed_points=False)
    traces = {t.get("name"): t for t in _page_traces(page.path.read_text())}
    label = hexa.scenario.name
    assert [f"{label}: w{i}" in traces for i in range(1, 8)] == [True] * 6 + [False]
    rotors = traces[f"{label}: rotors"]
    assert len(rotors["x"]) == len(rotors["text"]) == 6
    arms = traces[f"{label}: vehicle"]
    assert len(arms["x"]) == 6 * 2 + 5  # six arms from the centre, broken by five gaps
    # After the failure: rotor 5 is still drawn, its colour speed 0.
    (flight,) = flights(hexa)
    vehicle, markers, _ = _moving(flight, FAILED_AT_S + 0.2, False)
    assert len(markers["x"]) == 6 and markers["marker"]["color"][FAILED - 1] == 0.0
    assert markers["text"][FAILED - 1].startswith(f"w{FAILED} = 0 rad/s")
    centre, _ = flight.frame(_after_failure(flight), 3.0)
    np.testing.assert_allclose([vehicle["x"][0], vehicle["y"][0], vehicle["z"][0]], [*centre[:2], -centre[2]],
                               atol=1e-4)


def test_the_replay_draws_six_arms_and_six_rotors(hexa, tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason="the 'view' extra (imageio-ffmpeg) is not installed")
    from quadawc.plots import animate
    from quadawc.plots.replay import VEHICLE_SCALE, _Replay

    items = flights(hexa)
    now = FAILED_AT_S + 0.2
    replay = _Replay(items, np.array([0.0, now]), 30, False)
    replay.update(1)
    art = replay.artists[0]
    assert len(art["arms"]) == 6
    speeds = [line for line in replay.figure.axes[1].lines if line.get_label().startswith("$\\omega_")]
    assert len(speeds) == 6
    flight = items[0]
    row = int(flight.rows_at([now])[0])
    centre, rotors = flight.frame(row, VEHICLE_SCALE)
    x, y, z = art["rotors"]._offsets3d
    np.testing.assert_allclose(np.stack([x, y, -np.asarray(z)], axis=1), rotors)
    assert art["rotors"].get_array()[FAILED - 1] == 0.0  # the failed rotor drawn, at speed 0
    for arm, rotor in zip(art["arms"], rotors):
        xs, ys, zs = arm.get_data_3d()
        np.testing.assert_allclose([xs[1], ys[1], -zs[1]], rotor)
        np.testing.assert_allclose([xs[0], ys[0], -zs[0]], centre)
    assert "/6, sees" in replay.status.get_text()
    video = animate(hexa, tmp_path / "h.gif", fps=1, dpi=20, progress=False, sensed_points=False)
    assert video.frames == max(round(hexa.duration_s), 2) and video.bytes > 0
