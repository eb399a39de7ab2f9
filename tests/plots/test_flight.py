"""Flights read back for drawing: a time series of nothing finite, or going back in time, is one clear error."""

import json
import warnings

import numpy as np
import pytest

from quadawc import simulate
from quadawc.cli import main
from quadawc.plots import load_flights, write_scene
from quadawc.scenario.paper import paper


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A 0.2 s flight's time series and scene, and broken copies of it."""
    import pandas as pd

    folder = tmp_path_factory.mktemp("flights")
    result = simulate(paper(2, duration_s=0.2))
    result.save(folder / "ok.parquet")
    write_scene(result, folder / "ok.scene.json")
    frame = pd.read_parquet(folder / "ok.parquet")
    values = frame.columns.difference(["time"])
    broken = {"inf": lambda f: f.assign(**{c: np.inf for c in values}),
              "e300": lambda f: f.assign(**{c: 1e300 for c in values}),
              "time_huge": lambda f: f.assign(time=f["time"] * 1e300),
              "time_back": lambda f: f.assign(time=f["time"][::-1].to_numpy()),
              # finite at first, then a blow-up and speeds of 1e300: drawn up to the blow-up
              "diverged": lambda f: f.assign(x=np.where(f.index > 100, np.inf, f["x"]), w1=1e300, tau1_cmd=-1e300)}
    for name, change in broken.items():
        change(frame.copy()).to_parquet(folder / f"{name}.parquet")
        scene = json.loads((folder / "ok.scene.json").read_text())
        if name == "diverged":  # and an obstacle far too large to draw
            scene["obstacles"].append({"type": "sphere", "center_m": [0, 0, 0], "radius_m": 1e300})
        (folder / f"{name}.scene.json").write_text(json.dumps(scene))
    return folder


@pytest.mark.parametrize("name, message", [("inf", "first row has no finite state"),
                                           ("e300", "first row has no finite state"),
                                           ("time_back", "time goes back at row 1")])
@pytest.mark.parametrize("command", ["animate", "view"])
def test_a_series_with_nothing_to_draw_is_one_line_naming_the_file(folder, name, message, command, capsys):
    out = folder / ("x.gif" if command == "animate" else "x.html")
    assert main([command, str(folder / f"{name}.parquet"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and f"{name}.parquet" in err and not out.exists()


def test_a_diverged_flight_is_drawn_up_to_its_blow_up_without_runtime_warnings(folder, tmp_path):
    pytest.importorskip("plotly", reason="the 'view' extra (plotly) is not installed")
    from quadawc.plots import animate, view

    (flight,) = load_flights(folder / "diverged.parquet")
    assert len(flight.data) == 101 and np.all(np.isfinite(flight.positions))
    (huge,) = load_flights(folder / "time_huge.parquet")
    assert huge.duration_s == 0.0  # only the first row's time (0 s) is of sane size
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        view(flight, tmp_path / "d.html")
        animate(flight, tmp_path / "d.gif", fps=2, dpi=20, progress=False, sensed_points=True)
