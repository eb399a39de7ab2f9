"""The example files: they load, and the numbers they quote are what quadawc computes."""

import tomllib
from pathlib import Path

from quadawc.design.awc_gains import design_awc_gains
from quadawc.scenario.paper import PAPER_LAYOUTS
from quadawc.campaign import expand, load_spec

ROOT = Path(__file__).resolve().parents[1]


def test_the_readings_sweep_flies_the_designed_gains_on_the_five_layouts():
    path = ROOT / "examples" / "sweep-readings.toml"
    spec = load_spec(path)
    axes = tomllib.loads(path.read_text())["axis"]
    handling = {tuple(v[:2]): tuple(v[2:]) for v in axes[1]["values"][4:]}
    for deadzone in ("box", "propeller"):
        d = design_awc_gains(deadzone=deadzone)
        assert handling[("paper-static", deadzone)] == (d.k_A, d.k_a)
    runs = expand(spec)
    assert len(runs) == 5 * 6 * 5 * 4
    layouts = {run.scenario.obstacles for run in runs}
    assert layouts == set(PAPER_LAYOUTS.values())
