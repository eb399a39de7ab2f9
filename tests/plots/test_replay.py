"""quadawc animate: an MP4 of the paper's Case 2 lasts the flight at real time, and its frames change."""

import json

import numpy as np
import pytest

pytest.importorskip("imageio_ffmpeg", reason="the 'view' extra (imageio-ffmpeg) is not installed")

from quadawc import simulate
from quadawc.analysis.reproduce import LABELS, case_scenario
from quadawc.cli import main
from quadawc.plots import animate, load_flights, write_scene


@pytest.fixture(scope="module")
def case2():
    """The paper's Case 2, flown until it arrives (11.04 s)."""
    result = simulate(case_scenario("2"))
    assert result.reached and result.duration_s > 10.0
    return result


def _read_back(path):
    import imageio.v2 as imageio
    import imageio_ffmpeg

    frames_counted, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    reader = imageio.get_reader(str(path), format="ffmpeg")
    fps = reader.get_meta_data()["fps"]
    frames = [np.asarray(frame, dtype=float) for frame in reader]
    reader.close()
    return frames_counted, fps, frames


def test_the_mp4_of_case_2_lasts_the_flight_at_real_time_and_moves(case2, tmp_path):
    path = tmp_path / "case2.mp4"
    done = animate(case2, path, fps=6, dpi=50, progress=False)
    counted, fps, frames = _read_back(path)
    assert fps == pytest.approx(6.0)
    assert counted == len(frames) == done.frames
    # Real time: the video lasts the flight, to within one frame.
    assert abs(counted / fps - case2.duration_s) <= 1.0 / fps
    # The frames change: the vehicle moves, the cursor moves, the clock runs.
    changes = [np.mean(np.abs(b - a)) for a, b in zip(frames, frames[1:])]
    assert min(changes) > 0.0
    assert np.mean(np.abs(frames[-1] - frames[0])) > 1.0
    # Twice the speed: half the frames.
    fast = animate(case2, tmp_path / "fast.mp4", fps=6, dpi=40, speed=2.0, progress=False, sensed_points=False)
    assert abs(fast.frames / 6.0 - case2.duration_s / 2.0) <= 1.0 / 6.0


def test_animate_reads_a_paper_folder_and_writes_a_gif(case2, tmp_path):
    import dataclasses

    from PIL import Image

    short = dataclasses.replace(case2, data=case2.data[case2.data[:, 0] <= 1.5])
    short.save(tmp_path / "case2.parquet")
    write_scene(short, tmp_path / "case2.scene.json", LABELS["2"])
    scene = json.loads((tmp_path / "case2.scene.json").read_text())
    assert scene["vehicle"]["max_propeller_speed_rad_s"] == 630.0 and len(scene["obstacles"]) == 2
    (flight,) = load_flights(tmp_path)
    assert flight.label == "Case 2" and len(flight.obstacles) == 2 and flight.termination == "reached"
    assert main(["animate", str(tmp_path), "--out", str(tmp_path / "c.gif"), "--fps", "4", "--quiet"]) == 0
    with Image.open(tmp_path / "c.gif") as gif:
        assert gif.n_frames == round(1.5 * 4)


@pytest.mark.parametrize("argv, message", [
    (["animate", "MISSING", "--out", "x.mp4"], "no such file or folder"),
    (["animate", ".", "--out", "x.avi"], "expected a .mp4 or .gif"),
    (["animate", "README.md", "--out", "x.mp4"], "expected a .parquet or .csv"),
    (["animate", "docs", "--out", "x.mp4"], "not a quadawc run folder"),
    (["view", "MISSING", "--out", "x.html"], "no such file or folder"),
    (["view", "docs", "--out", "x.txt"], "expected an .html"),
])
def test_bad_input_is_one_line_and_exit_2(argv, message, capsys, monkeypatch):
    from pathlib import Path

    monkeypatch.chdir(Path(__file__).resolve().parents[2])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.fixture(scope="module")
def half_second(tmp_path_factory):
    """A 0.5 s flight's time series and its scene."""
    folder = tmp_path_factory.mktemp("half")
    result = simulate(case_scenario("2", max_duration_s=0.5))
    result.save(folder / "timeseries.parquet")
    write_scene(result, folder / "timeseries.scene.json")
    return folder


@pytest.mark.parametrize("speed, out", [("5e-324", "x.mp4"), ("1e-300", "x.gif"), ("1e-12", "x.mp4"),
                                        ("1e-3", "x.gif")])  # 6000 GIF frames: 12 GB of memory
def test_a_frame_count_beyond_the_limits_is_refused_before_drawing(half_second, speed, out, capsys):
    from quadawc.validate import LIMITS

    assert main(["animate", str(half_second), "--out", str(half_second / out), "--speed", speed, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--speed, --fps" in err and str(half_second) in err and "frames" in err
    assert "GIF holds every" in err if speed == "1e-3" else f"more than the {LIMITS.video_frames:.3g}" in err
    assert not (half_second / out).exists()


def test_the_python_api_refuses_the_same_counts(half_second):
    from quadawc.plots.replay import frame_count

    (flight,) = load_flights(half_second)
    assert frame_count([flight], "x.mp4", speed=0.25, fps=30) == 60
    with pytest.raises(ValueError, match=r"^speed, fps: inf frames"):
        animate(flight, half_second / "y.mp4", speed=5e-324)
    with pytest.raises(ValueError, match="^dpi: expected an integer"):
        animate(flight, half_second / "y.mp4", dpi=10**6)
