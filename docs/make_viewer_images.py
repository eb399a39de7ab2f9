"""Make docs/view.png and docs/animate.png from ``quadawc paper --out paper-out``'s folder.

    python docs/make_viewer_images.py paper-out

docs/view.png: a headless Chromium's screenshot of paper-out/view.html with its slider at
2.2 s (in the gust); docs/animate.png: the replay's frame at the same time. The browser is
driven by tests/plots/browser.py, the viewer test's own CDP client.
"""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "plots"))


def main(folder: str) -> None:
    import matplotlib
    from PIL import Image

    from browser import Browser, find_chromium
    from quadawc.plots.flight import frame_times, load_flights
    from quadawc.plots.replay import STYLE, _Replay
    from quadawc.plots.viewer import view

    folder = Path(folder)
    page = view(folder, folder / "view.html", title="quadawc paper: the three cases")
    executable, why = find_chromium()
    if executable is None:
        raise SystemExit(why)
    browser = Browser(executable, width=1500, height=1060)
    try:
        browser.open(page.path.resolve().as_uri())
        browser.evaluate("new Promise(r => setTimeout(r, 1500))")
        times = browser.evaluate("window.QUADAWC_VIEW.times")
        step = int(np.argmin(np.abs(np.array(times) - 2.2)))
        browser.evaluate(f"Plotly.animate(document.getElementById(window.QUADAWC_VIEW.div), ['{step}'], "
                         "{mode: 'immediate', frame: {duration: 0, redraw: true}, transition: {duration: 0}})")
        browser.evaluate("new Promise(r => setTimeout(r, 800)).then(() => window.scrollTo(0, 0))")
        (ROOT / "docs" / "view.png").write_bytes(browser.screenshot())
    finally:
        browser.close()
    items = load_flights(folder)
    times = frame_times(items, 2 + int(round(max(f.duration_s for f in items) * 30)))
    with matplotlib.rc_context(STYLE):
        replay = _Replay(items, times, 100, True)
        replay.update(int(np.argmin(np.abs(times - 2.2))))
        size = replay.figure.canvas.get_width_height()
        Image.frombuffer("RGBA", size, bytes(replay.figure.canvas.buffer_rgba()), "raw", "RGBA", 0, 1) \
            .convert("RGB").save(ROOT / "docs" / "animate.png", optimize=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "paper-out")
