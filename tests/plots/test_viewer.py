"""quadawc view's page as text: what reaches its inline scripts cannot end them, and many obstacles stay cheap."""

import dataclasses
import json
import re

import pytest

pytest.importorskip("plotly", reason="the 'view' extra (plotly) is not installed")

from quadawc import simulate
from quadawc.cli import main
from quadawc.model.world import Cylinder
from quadawc.plots import write_scene
from quadawc.plots.figures import MOST_OBSTACLES_3D
from quadawc.plots.viewer import script_json, view
from quadawc.scenario.paper import paper

EVIL = "$\\frac{1}{0}$ %s {0} </script><script>alert(1)</script> <!-- &"  # a run's name may hold all this


@pytest.fixture(scope="module")
def short():
    return simulate(dataclasses.replace(paper(2, duration_s=0.2), name=EVIL))


def test_script_json_reads_back_the_same_and_holds_no_tag():
    value = {EVIL: [EVIL + "\u2028", 1.5]}
    text = script_json(value)
    assert not set("<>&\u2028") & set(text)
    assert json.loads(text) == value


def test_a_name_with_a_script_tag_does_not_end_the_page_s_scripts(short, tmp_path):
    short.save(tmp_path / "timeseries.parquet")
    write_scene(short, tmp_path / "timeseries.scene.json")
    assert main(["view", str(tmp_path), "--out", str(tmp_path / "v.html")]) == 0
    page = (tmp_path / "v.html").read_text()
    # Every script element ends where it was meant to: as many ends as starts, and the name never raw.
    assert page.count("</script>") == len(re.findall(r"<script[\s>]", page)) == 4
    assert "alert(1)</script>" not in page and "<script>alert" not in page and "<!--" not in page
    info = json.loads(page.split("window.QUADAWC_VIEW = ", 1)[1].split(";</script>", 1)[0])
    assert list(info["vehicle"]) == [EVIL]
    assert "&lt;/script&gt;&lt;script&gt;alert(1)" in page  # the summary table shows it as text


def test_many_obstacles_are_one_mesh_of_those_nearest_the_path(short, tmp_path):
    far = [Cylinder((10.0 + 0.5 * k, 10.0, ), 0.2, (0.0, 5.0)) for k in range(1000)]
    many = dataclasses.replace(short, scenario=dataclasses.replace(short.scenario, obstacles=tuple(far)))
    page = view(many, tmp_path / "v.html")
    text = page.path.read_text()
    info = json.loads(text.split("window.QUADAWC_VIEW = ", 1)[1].split(";</script>", 1)[0])
    assert info["obstacles"] == [MOST_OBSTACLES_3D, 1000]
    assert text.count('"name":"obstacles"') == 1 and '"name":"obstacle"' not in text  # one trace
    assert f"Obstacles: {MOST_OBSTACLES_3D} of 1000 drawn (nearest the path)" in text
