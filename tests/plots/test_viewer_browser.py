"""quadawc view in a real headless Chromium: no console error, no network request, a scene that renders,
and a slider that moves the vehicle and the cursors (read back from the page's own plot data)."""

import io
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("plotly", reason="the 'view' extra (plotly) is not installed")
pytest.importorskip("websocket", reason="websocket-client (the test extra) is not installed")

sys.path.insert(0, str(Path(__file__).parent))
from browser import Browser, find_chromium  # noqa: E402

from quadawc import simulate  # noqa: E402
from quadawc.analysis.reproduce import LABELS, case_scenario  # noqa: E402
from quadawc.analysis.report_html import write_report_html  # noqa: E402
from quadawc.cli import main  # noqa: E402
from quadawc.plots import write_scene  # noqa: E402


@pytest.fixture(scope="module")
def browser():
    executable, why = find_chromium()
    if executable is None:
        pytest.skip(f"no headless browser: {why}")
    b = Browser(executable, width=1400, height=1000)
    yield b
    b.close()


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """``quadawc view`` of the paper's Cases 2 and 3 (box), 3 s each, read back from their files."""
    folder = tmp_path_factory.mktemp("paper")
    for case in ("2", "3-box"):
        result = simulate(case_scenario(case, max_duration_s=3.0))
        result.save(folder / f"case{case}.parquet")
        write_scene(result, folder / f"case{case}.scene.json", LABELS[case])
    out = folder / "view.html"
    assert main(["view", str(folder), "--out", str(out)]) == 0
    return out


def _network(browser, page):
    """The requests beyond the page's own file (data: URLs, inlined in the page, are none)."""
    return [u for u in browser.requests() if u != page.as_uri() and not u.startswith(("data:", "blob:"))]


PLOT = "document.getElementById(window.QUADAWC_VIEW.div)"
READY = ("new Promise(done => { const wait = () => { const d = " + PLOT + "; "
         "if (d && d._fullLayout && d.data && document.querySelector('.slider-rail-touch-rect')) done(d.data.length);"
         " else setTimeout(wait, 50); }; wait(); })")


def test_the_page_is_self_contained_and_its_slider_moves_the_vehicle(browser, page):
    text = page.read_text()
    assert "<script src=" not in text  # every script inlined (the network check below is the real test)
    browser.open(page.as_uri())
    assert browser.evaluate(READY) > 10
    info = browser.evaluate("window.QUADAWC_VIEW")
    assert set(info["vehicle"]) == {"Case 2", "Case 3, box"} and len(info["cursors"]) == 6
    arms = info["vehicle"]["Case 2"][0]
    cursor = info["cursors"][0]

    def read():
        return browser.evaluate(f"[{PLOT}.data[{arms}].x, {PLOT}.data[{arms}].y, {PLOT}.data[{cursor}].x, "
                                f"{PLOT}._fullLayout.sliders[0].active]")

    x0, y0, cursor0, step0 = read()
    assert step0 == 0 and cursor0 == [0, 0]
    # Click the slider's rail at 70 % of its length, as a user would.
    rail = browser.evaluate("(() => { const e = document.querySelector('.slider-rail-touch-rect'); "
                            "e.scrollIntoView({block: 'center'}); const r = e.getBoundingClientRect(); "
                            "return [r.left, r.top, r.width, r.height]; })()")
    browser.click(rail[0] + 0.7 * rail[2], rail[1] + rail[3] / 2)
    browser.evaluate("new Promise(r => setTimeout(r, 600))")
    x1, y1, cursor1, step1 = read()
    assert step1 > 0.5 * info["frames"]
    assert cursor1[0] == pytest.approx(info["times"][step1], abs=1e-3) and cursor1[0] > 1.5
    moved = np.hypot(np.array(x1[:2], float) - x0[:2], np.array(y1[:2], float) - y0[:2])
    assert np.all(moved > 0.05)  # the vehicle's arm moved (m)
    image = browser.screenshot()
    from PIL import Image

    pixels = np.asarray(Image.open(io.BytesIO(image)).convert("L"), dtype=float)
    assert pixels.std() > 20 and np.mean(pixels < 200) > 0.02  # not blank
    assert browser.errors() == []
    assert _network(browser, page) == []


def test_the_report_page_sorts_its_tables(browser, tmp_path):
    (tmp_path / "summary.md").write_text("# Sweep\n\nA *small* sweep.\n\n| strategy | runs | arrival |\n|---|---|---|\n"
                                         "| clip | 20 | 40.0 % |\n| paper-static | 20 | 85.0 % |\n| px4 | 20 | 5.0 % |\n")
    from PIL import Image

    Image.new("RGB", (40, 30), "red").save(tmp_path / "arrival_vs_gust.png")
    page = write_report_html(tmp_path)
    browser.open(page.as_uri())
    column = "Array.from(document.querySelectorAll('table.sortable tbody tr')).map(r => r.cells[2].textContent)"
    assert browser.evaluate(column) == ["40.0 %", "85.0 %", "5.0 %"]
    browser.evaluate("document.querySelectorAll('table.sortable th')[2].click()")
    assert browser.evaluate(column) == ["5.0 %", "40.0 %", "85.0 %"]
    browser.evaluate("document.querySelectorAll('table.sortable th')[2].click()")
    assert browser.evaluate(column) == ["85.0 %", "40.0 %", "5.0 %"]
    assert browser.evaluate("document.images[0].naturalWidth") == 40
    assert browser.errors() == [] and _network(browser, page) == []


def test_a_name_with_a_script_tag_shows_as_text_and_the_page_runs(browser, tmp_path):
    import dataclasses

    from quadawc.scenario.paper import paper

    name = "x </script><script>window.INJECTED = 1</script> <!-- & <b>y</b>"
    result = simulate(dataclasses.replace(paper(2, duration_s=0.2), name=name))
    result.save(tmp_path / "timeseries.parquet")
    write_scene(result, tmp_path / "timeseries.scene.json")
    out = tmp_path / "view.html"
    assert main(["view", str(tmp_path), "--out", str(out)]) == 0
    browser.open(out.as_uri())
    assert browser.evaluate(READY) > 10  # the page's scripts ran to the end
    assert browser.evaluate("typeof window.INJECTED") == "undefined"
    assert browser.evaluate("Object.keys(window.QUADAWC_VIEW.vehicle)") == [name]
    assert browser.evaluate("document.querySelector('#summary tbody td').textContent").strip().endswith(name)
    assert browser.errors() == []
