"""Figures: no side effects on Matplotlib's global state, an ``ax`` to draw into, a Figure returned."""

import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from quadawc import simulate
from quadawc.plots.figures import STYLE, plot_distance, plot_largest_gust, plot_propeller_speeds, plot_top_view
from quadawc.scenario.paper import paper

CHILD = """
import json, sys
import matplotlib
before = {k: repr(v) for k, v in dict.items(matplotlib.rcParams)}  # raw: no backend resolution
backend = matplotlib.rcParams._get_backend_or_none()
import quadawc.plots.figures, quadawc.analysis.report
from quadawc import simulate
from quadawc.scenario.paper import paper
r = simulate(paper(2, duration_s=0.2))
quadawc.plots.figures.plot_propeller_speeds(r, sys.argv[1])
after = {k: repr(v) for k, v in dict.items(matplotlib.rcParams)}
print(json.dumps({"same": before == after, "backend": [backend, matplotlib.rcParams._get_backend_or_none()],
                  "pyplot": "matplotlib.pyplot" in sys.modules}))
"""


def test_importing_and_plotting_leave_matplotlib_as_it_was(tmp_path):
    import json

    out = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path / "w.png")], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report == {"same": True, "backend": [report["backend"][0]] * 2, "pyplot": False}
    assert (tmp_path / "w.png").stat().st_size > 10_000


@pytest.fixture(scope="module")
def flight():
    return simulate(paper(2, duration_s=1.0))


def test_a_plot_draws_into_the_given_axes_and_returns_its_figure(flight, tmp_path):
    fig = Figure()
    left, right = fig.subplots(1, 2)
    assert plot_distance([flight], ["Case 2"], ax=right) is fig
    assert len(right.lines) == 1 and not left.lines
    assert plot_top_view(flight.scenario, ax=left, results=[flight], labels=["Case 2"]) is fig
    assert plot_largest_gust({"clip": 3.8, "px4": None}, ax=left) is fig
    assert not (tmp_path / "x.png").exists()


def test_a_plot_alone_makes_a_styled_figure_and_writes_it_when_asked(flight, tmp_path):
    fig = plot_propeller_speeds(flight, tmp_path / "speeds.png")
    assert isinstance(fig, Figure) and fig.dpi == STYLE["figure.dpi"]
    assert (tmp_path / "speeds.png").stat().st_size > 10_000
    assert plot_distance([flight], ["Case 2"]).axes[0].get_ylabel() == "distance to destination (m)"


def _with_far_obstacles(flight, n):
    """``flight`` with ``n`` pillars in a row from 10 m away (the nearest first), and the paper's two."""
    import dataclasses

    from quadawc.model.world import Cylinder

    far = tuple(Cylinder((10.0 + 0.5 * k, 10.0), 0.2, (0.0, 5.0)) for k in range(n))
    return dataclasses.replace(flight, scenario=dataclasses.replace(flight.scenario,
                                                                    obstacles=flight.scenario.obstacles + far))


def test_many_obstacles_draw_those_nearest_the_path_and_say_so(flight):
    from quadawc.plots.figures import MOST_OBSTACLES_3D, obstacles_near, plot_trajectories

    many = _with_far_obstacles(flight, 5000)
    chosen, total = obstacles_near(many.scenario.obstacles, many.positions)
    assert total == 5002 and len(chosen) == MOST_OBSTACLES_3D
    assert chosen[:2] == flight.scenario.obstacles and chosen[-1].center_m[0] == 10.0 + 0.5 * 197  # nearest
    fig = plot_trajectories([many], ["Case 2"])
    ax = fig.axes[0]
    assert len(ax.collections) <= MOST_OBSTACLES_3D + 3  # the surfaces, start, destination
    assert f"obstacles: {MOST_OBSTACLES_3D} of 5002 drawn (nearest the path)" in [t.get_text() for t in ax.texts]
    top = plot_top_view(many.scenario).axes[0]
    assert len(top.collections) <= 3 and top.get_xlim()[1] > 10.0 + 0.5 * 4999  # one collection, all of them


def test_a_replay_of_many_obstacles_draws_the_nearest(flight):
    pytest.importorskip("imageio_ffmpeg", reason="the 'view' extra (imageio-ffmpeg) is not installed")
    from quadawc.plots.figures import MOST_OBSTACLES_3D
    from quadawc.plots.flight import flights
    from quadawc.plots.replay import _Replay

    items = flights(_with_far_obstacles(flight, 1000))
    replay = _Replay(items, np.linspace(0.0, 1.0, 2), 30, True)
    texts = [t.get_text() for t in replay.ax3d.texts]
    assert f"obstacles: {MOST_OBSTACLES_3D} of 1002 drawn (nearest the path)" in texts
    # The scans see only what is within the sensor's range of the path: the paper's two pillars.
    assert len(items[0]._scanned_world) == 2
