"""Sweeps: spec parsing, expansion, validation, executors, resume after SIGKILL and Ctrl-C, worlds."""

import math
import re
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from quadawc import Cylinder
from quadawc.scenario.paper import paper
from quadawc.campaign import (
    SweepError,
    expand,
    load_spec,
    read_campaign,
    read_results,
    run_sweep,
    spec_from_dict,
)
from quadawc.model.world import encode_world, world_clearance
from quadawc.scenario.random_worlds import WorldError, forest, rooms

ROOT = Path(__file__).resolve().parents[2]

# Short flights of the paper's scenario: 2 s, the gust from 0.5 s to 1.5 s.
SHORT = """
base = "paper"
set = { "simulation.duration_s" = 2.0, "wind[0].start_s" = 0.5, "wind[0].end_s" = 1.5 }
"""


def write_spec(folder: Path, text: str, name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def spec_of(text: str, source: str = "spec.toml"):
    return spec_from_dict(tomllib.loads(textwrap.dedent(text)), source, ROOT / "examples")


def frames_equal(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a["run_id"]) == sorted(set(a["run_id"]))  # sorted, no duplicates
    pd.testing.assert_frame_equal(a, b, check_exact=True)


# ----------------------------------------------------------------------------- parsing and expansion

def test_grids_are_a_cartesian_product_times_the_repeats():
    spec = spec_of(SHORT + """
        repeats = 2
        [[axis]]
        field = "wind[0].magnitude_n"
        start = 0.0
        stop = 2.0
        num = 3
        [[axis]]
        field = "strategy"
        values = ["clip", "px4"]
        [[axis]]
        field = "gains.k_w"
        start = 0.5
        stop = 0.7
        step = 0.1
    """)
    assert spec.size == 3 * 2 * 3 * 2
    runs = expand(spec)
    assert [r.run_id for r in runs] == list(range(36))
    first = runs[0].parameters
    assert first["wind[0].magnitude_n"] == 0.0 and first["strategy"] == "clip" and first["gains.k_w"] == 0.5
    # First axis slowest, repeats innermost.
    assert [r.replicate for r in runs[:4]] == [0, 1, 0, 1]
    assert [r.parameters["gains.k_w"] for r in runs[:6]] == [0.5, 0.5, 0.6, 0.6, 0.7, 0.7]
    assert runs[6].parameters["strategy"] == "px4" and runs[12].parameters["wind[0].magnitude_n"] == 1.0
    for run in runs:
        s = run.scenario
        assert s.simulation.duration_s == 2.0 and s.wind[0].start_s == 0.5
        assert s.wind[0].magnitude_n == run.parameters["wind[0].magnitude_n"]
        assert s.strategy == run.parameters["strategy"] and s.gains.k_w == run.parameters["gains.k_w"]
    assert len({r.key for r in runs}) == 18  # the repeats of a grid point differ only in their index


def test_every_kind_of_random_axis_is_seeded_and_in_range():
    text = SHORT + """
        seed = 11
        repeats = 40
        [[axis]]
        field = "strategy"
        values = ["clip", "paper-static"]
        [[axis]]
        field = "vehicle.mass_kg"
        distribution = "normal"
        mean = 1.0
        std = 0.1
        low = 0.8
        high = 1.2
        relative = true
        [[axis]]
        field = "wind[0].direction"
        distribution = "direction_xy"
        [[axis]]
        field = "wind[0].magnitude_n"
        distribution = "uniform"
        low = 1.0
        high = 3.0
        [[axis]]
        field = "sensor.seed"
        distribution = "randint"
        low = 0
        high = 5
        [[axis]]
        field = "gains.k_A"
        distribution = "choice"
        values = [1.0, 7.0]
        weights = [3, 1]
        [[axis]]
        field = "vehicle.inertia_kg_m2"
        distribution = "uniform"
        low = 0.9
        high = 1.1
        relative = true
        [[axis]]
        field = "start_m"
        distribution = "uniform"
        low = [-0.4, 1.8, 2.9]
        high = [0.0, 2.2, 3.1]
    """
    runs = expand(spec_of(text))
    assert len(runs) == 80
    again = expand(spec_of(text))
    assert [r.key for r in runs] == [r.key for r in again]  # same seed, same campaign
    other = expand(spec_of(text.replace("seed = 11", "seed = 12")))
    assert [r.key for r in runs] != [r.key for r in other]
    base = paper()
    for run in runs:
        p, s = run.parameters, run.scenario
        assert 0.8 <= p["vehicle.mass_kg:factor"] <= 1.2
        assert s.vehicle.mass_kg == pytest.approx(base.vehicle.mass_kg * p["vehicle.mass_kg:factor"], rel=1e-15)
        assert p["vehicle.mass_kg"] == s.vehicle.mass_kg
        direction = s.wind[0].direction
        assert direction[2] == 0.0 and math.hypot(direction[0], direction[1]) == pytest.approx(1.0)
        azimuth = math.radians(p["wind[0].direction:azimuth_deg"])
        assert direction[0] == pytest.approx(math.cos(azimuth)) and direction[1] == pytest.approx(math.sin(azimuth))
        assert 1.0 <= s.wind[0].magnitude_n <= 3.0
        assert s.sensor.seed in range(6) and isinstance(p["sensor.seed"], int)
        assert s.gains.k_A in (1.0, 7.0)
        factors = np.array(s.vehicle.inertia_kg_m2) / np.array(base.vehicle.inertia_kg_m2)
        assert np.all((0.9 <= factors) & (factors <= 1.1)) and factors == pytest.approx(factors[0])
        assert -0.4 <= s.start_m[0] <= 0.0 and 1.8 <= s.start_m[1] <= 2.2
        assert [p[f"start_m[{i}]"] for i in range(3)] == list(s.start_m)
    # Random draws are paired across grid points: replicate r meets the same values for every strategy.
    for a, b in zip(runs[:40], runs[40:]):
        assert a.parameters["strategy"] == "clip" and b.parameters["strategy"] == "paper-static"
        assert a.scenario.wind == b.scenario.wind and a.scenario.vehicle == b.scenario.vehicle
    # ... and they vary across replicates, with the weights of the choice.
    assert len({r.scenario.wind[0].magnitude_n for r in runs[:40]}) == 40
    share = np.mean([r.scenario.gains.k_A == 1.0 for r in runs[:40]])
    assert 0.5 < share < 0.95
    # random_per = "run": every run draws afresh.
    per_run = expand(spec_of('random_per = "run"\n' + textwrap.dedent(text)))
    assert per_run[0].scenario.wind != per_run[40].scenario.wind


def test_zipped_fields_samples_and_direction_3d():
    spec = spec_of(SHORT + """
        [[axis]]
        fields = ["gains.k_A", "gains.k_a"]
        label = "AWC gains"
        values = [[1.0, 7.0], [7.0, [1.0, 1.0, 1.0]]]
        [[axis]]
        field = "guidance.desired_speed_m_s"
        distribution = "uniform"
        low = 2.0
        high = 3.0
        samples = 3
        [[axis]]
        field = "wind[0].direction"
        distribution = "direction_3d"
    """)
    assert [a.kind for a in spec.axes] == ["grid", "grid", "random"] and spec.size == 6
    runs = expand(spec)
    assert runs[0].scenario.gains.k_A == 1.0 and runs[0].scenario.gains.k_a == (7.0, 7.0, 7.0)
    assert runs[3].scenario.gains.k_A == 7.0 and runs[3].scenario.gains.k_a == (1.0, 1.0, 1.0)
    assert runs[0].parameters["gains.k_a[0]"] == 7.0  # recorded as the scenario holds it
    speeds = [r.scenario.guidance.desired_speed_m_s for r in runs[:3]]
    assert len(set(speeds)) == 3 and all(2.0 <= v <= 3.0 for v in speeds)
    assert speeds == [r.scenario.guidance.desired_speed_m_s for r in runs[3:]]
    for run in runs:
        assert np.linalg.norm(run.scenario.wind[0].direction) == pytest.approx(1.0)


def test_whole_wind_and_obstacle_tables_with_names():
    spec = spec_of("""
        base = "paper"
        [set]
        simulation.duration_s = 3.0
        [[axis]]
        field = "wind"
        names = ["calm", "breeze", "turbulence"]
        values = [[], [{type = "constant", force_n = [0.0, 0.5, 0.0]}],
                  [{type = "dryden", wind_speed_20ft_m_s = 7.7}]]
        [[axis]]
        field = "obstacles[1]"
        values = [{type = "sphere", center_m = [2.0, 1.0, 2.0], radius_m = 0.3}]
    """)
    runs = expand(spec)
    assert [r.parameters["wind:name"] for r in runs] == ["calm", "breeze", "turbulence"]
    assert runs[0].scenario.wind == () and runs[1].scenario.wind[0].force_n == (0.0, 0.5, 0.0)
    assert type(runs[2].scenario.wind[0]).__name__ == "DrydenTurbulence"
    assert all(r.scenario.obstacles[1].radius_m == 0.3 and r.scenario.simulation.duration_s == 3.0 for r in runs)
    bad = spec_of(SHORT + '[[axis]]\nfield = "wind[0]"\nvalues = [{type = "gale"}]\n')
    with pytest.raises(SweepError, match=r"axis\[0\] \(wind\[0\]\).*wind\[0\]\.type.*'gale'"):
        expand(bad)


def test_base_from_a_file_and_from_an_inline_table(tmp_path):
    (tmp_path / "scenario.toml").write_text((ROOT / "examples" / "paper.toml").read_text())
    from_file = load_spec(write_spec(tmp_path, 'base = "scenario.toml"\n[[axis]]\nfield = "gains.k_A"\nvalues = [1, 2]\n'))
    assert from_file.base == paper(3)
    assert [r.scenario.gains.k_A for r in expand(from_file)] == [1.0, 2.0]
    inline = spec_of("""
        [base]
        name = "free"
        start_m = [0.0, 0.0, 2.0]
        destination_m = [2.0, 0.0, 2.0]
        [base.simulation]
        duration_s = 1.0
        [[axis]]
        field = "destination_m[1]"
        values = [0.0, 1.0]
    """)
    runs = expand(inline)
    assert runs[1].scenario.destination_m == (2.0, 1.0, 2.0) and runs[1].scenario.name == "free"
    layout = spec_of('base = "paper"\ncase = 2\nlayout = "wall"\n')
    assert layout.base == paper(2, layout="wall") and layout.size == 1


def test_a_forest_world_per_replicate_with_free_start_and_destination():
    spec = spec_of(SHORT + """
        seed = 3
        repeats = 5
        [world]
        generator = "forest"
        radius_m = [0.2, 0.4]
        margin_m = 0.25
        [[axis]]
        field = "world.count"
        values = [4, 12]
        [[axis]]
        field = "start_m"
        values = [[-0.2, 2.0, 3.0], [0.5, -0.5, 3.0]]
    """)
    runs = expand(spec)
    assert len(runs) == 20
    for run in runs:
        s = run.scenario
        assert len(s.obstacles) == run.parameters["world.count"] == run.parameters["world_obstacles"]
        assert all(isinstance(o, Cylinder) for o in s.obstacles)
        world = encode_world(s.obstacles)
        for point in (s.start_m, s.destination_m):
            assert world_clearance(*point, world) >= s.vehicle.radius_m + 0.25
    assert runs[0].scenario.obstacles != runs[1].scenario.obstacles  # a new forest per replicate


# ----------------------------------------------------------------------------- invalid specs

INVALID = [
    ("unknown field", '[[axis]]\nfield = "vehicle.mas_kg"\nvalues = [1.0]\n', ["axis[0]", "vehicle.mas_kg", "mass_kg"]),
    ("bad value", '[[axis]]\nfield = "vehicle.mass_kg"\nvalues = [1.0, -1.0]\n',
     ["axis[0] (vehicle.mass_kg)", "run 1", "vehicle.mass_kg: must be a positive number, got -1.0"]),
    ("start inside an obstacle", '[[axis]]\nfield = "start_m"\nvalues = [[-0.2, 2.0, 3.0], [1.48, 1.2, 2.0]]\n',
     ["axis[0] (start_m)", "run 1", "inside obstacle 0"]),
    ("wrong strategy", '[[axis]]\nfield = "strategy"\nvalues = ["clip", "clap"]\n', ["axis[0] (strategy)", "clap"]),
    ("index out of range", '[[axis]]\nfield = "wind[3].magnitude_n"\nvalues = [1.0]\n', ["wind[3]", "1 item"]),
    ("malformed path", '[[axis]]\nfield = "vehicle..mass"\nvalues = [1.0]\n', ["malformed field path"]),
    ("unknown axis key", '[[axis]]\nfield = "gains.k_A"\nvalues = [1.0]\nvalue = 3\n', ["axis[0].value", "unknown key"]),
    ("unknown distribution", '[[axis]]\nfield = "gains.k_A"\ndistribution = "cauchy"\n',
     ["axis[0] (gains.k_A).distribution", "cauchy"]),
    ("missing parameter", '[[axis]]\nfield = "gains.k_A"\ndistribution = "uniform"\nlow = 1.0\n', ["needs 'high'"]),
    ("empty values", '[[axis]]\nfield = "gains.k_A"\nvalues = []\n', ["axis[0] (gains.k_A).values", "non-empty"]),
    ("same field twice", '[[axis]]\nfield = "gains.k_A"\nvalues = [1.0]\n[[axis]]\nfield = "gains"\nvalues = [1]\n',
     ["axis[1] (gains)", "also set by axis[0]"]),
    ("unknown top-level key", 'repeat = 3\n', ["repeat", "unknown key"]),
    ("bad set", 'base = "paper"\n[set]\nvehicle.radius_m = -0.1\n', ["set.vehicle.radius_m", "positive"]),
    ("bad world key", '[world]\ngenerator = "forest"\ntrees = 3\n', ["world.trees", "unknown key"]),
    ("unplaceable forest", '[world]\ngenerator = "forest"\ncount = 5\narea_m = [[-0.3, -0.1], [1.9, 2.1]]\n',
     ["world (forest)", "run 0", "could not place"]),
    ("timeseries of a missing run", '[timeseries]\nruns = [5]\n', ["timeseries.runs", "run 5"]),
]


@pytest.mark.parametrize("case, text, expected", INVALID, ids=[c[0] for c in INVALID])
def test_an_invalid_spec_names_the_field_and_writes_nothing(tmp_path, case, text, expected):
    path = write_spec(tmp_path, text if text.startswith("base") else SHORT + text)
    out = tmp_path / "out"
    with pytest.raises(SweepError) as info:
        run_sweep(path, out, progress=False)
    message = str(info.value)
    assert message.startswith(str(path)), message
    for piece in expected:
        assert piece in message, message
    assert not out.exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SweepError):
        run_sweep(path, empty, executor="dask", progress=False)  # fails before any cluster starts
    assert list(empty.iterdir()) == []


def test_a_folder_of_another_campaign_is_refused(tmp_path):
    spec = write_spec(tmp_path, SHORT + '[[axis]]\nfield = "gains.k_A"\nvalues = [1.0, 2.0]\n')
    out = tmp_path / "out"
    run_sweep(spec, out, progress=False)
    other = write_spec(tmp_path, SHORT + '[[axis]]\nfield = "gains.k_A"\nvalues = [1.0, 3.0]\n', "other.toml")
    with pytest.raises(SweepError, match="different campaign"):
        run_sweep(other, out, progress=False)
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(SweepError, match="not a sweep results folder"):
        run_sweep(spec, stray, progress=False)


# ----------------------------------------------------------------------------- running

MEDIUM = SHORT + """
seed = 5
repeats = 6
[[axis]]
field = "wind[0].magnitude_n"
values = [0.0, 2.0, 4.0]
[[axis]]
field = "strategy"
values = ["clip", "paper-static", "px4"]
[[axis]]
field = "wind[0].direction"
distribution = "direction_xy"
[timeseries]
runs = [1]
every = 20
log_every = 50
"""


def test_results_resume_and_timeseries(tmp_path):
    spec = write_spec(tmp_path, MEDIUM)
    out = tmp_path / "out"
    seen = []
    summary = run_sweep(spec, out, batch_size=10, progress=lambda done, total: seen.append((done, total)))
    assert (summary.total_runs, summary.simulated_runs, summary.skipped_runs, summary.parts_written) == (54, 54, 0, 6)
    assert seen[-1] == (54, 54)
    frame = read_results(out)
    assert list(frame["run_id"]) == list(range(54))
    expected_columns = {"run_id", "run_key", "replicate", "strategy", "saturation", "gust_magnitude_n",
                        "wind[0].magnitude_n", "wind[0].direction[0]", "wind[0].direction:azimuth_deg",
                        "termination", "reached", "path_length_m", "time_to_destination_s", "time_saturated_s",
                        "max_tilt_rad", "min_clearance_m", "duration_s", "timeseries"}
    assert expected_columns <= set(frame.columns)
    assert set(frame["termination"]) <= {"reached", "collided", "tipped_over", "diverged", "timed_out"}
    assert frame["time_to_destination_s"].isna().equals(~frame["reached"])
    # The same rows through pandas alone, and the same numbers as single runs.
    frames_equal(pd.read_parquet(out / "runs").sort_values("run_id").reset_index(drop=True), frame)
    import quadawc

    runs = expand(load_spec(spec))
    for i in (0, 7, 53):
        single = quadawc.simulate(runs[i].scenario, log="summary")
        assert frame.at[i, "path_length_m"] == single.metrics["path_length_m"]
        assert frame.at[i, "termination"] == single.termination.label
    # Time series for runs 0, 1, 20, 40 only, decimated.
    kept = sorted(p.name for p in (out / "timeseries").iterdir())
    assert kept == [f"run-{i:08d}.parquet" for i in (0, 1, 20, 40)]
    assert frame["timeseries"].sum() == 4 and frame.loc[[0, 1, 20, 40], "timeseries"].all()
    series = pd.read_parquet(out / "timeseries" / "run-00000001.parquet")
    assert series["time"].diff().dropna().round(9).eq(0.05).all() and (series["run_id"] == 1).all()
    campaign = read_campaign(out)
    assert campaign["total_runs"] == 54 and [a["fields"] for a in campaign["axes"]][1] == ["strategy"]
    assert tomllib.loads((out / "spec.toml").read_text())["repeats"] == 6
    # Running it again flies nothing; losing a part flies exactly that part again.
    again = run_sweep(spec, out, batch_size=10, progress=False)
    assert (again.simulated_runs, again.skipped_runs) == (0, 54)
    (out / "runs" / "part-00000020.parquet").unlink()
    third = run_sweep(spec, out, batch_size=4, progress=False)
    assert (third.simulated_runs, third.skipped_runs) == (10, 44)
    frames_equal(read_results(out), frame)


def test_a_dask_local_cluster_gives_the_same_rows_as_the_local_executor(tmp_path):
    spec = write_spec(tmp_path, MEDIUM)
    local = run_sweep(spec, tmp_path / "local", batch_size=7, progress=False)
    dask = run_sweep(spec, tmp_path / "dask", executor="dask", dask_address="local", workers=2, batch_size=5,
                     progress=False)
    assert "Dask" in dask.executor and dask.parts_written == 11 and local.parts_written == 8
    frames_equal(read_results(tmp_path / "dask"), read_results(tmp_path / "local"))
    for name in ("run-00000000.parquet", "run-00000020.parquet"):
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "dask" / "timeseries" / name),
                                      pd.read_parquet(tmp_path / "local" / "timeseries" / name), check_exact=True)


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _wait_for_port(port: int, process: subprocess.Popen, timeout: float = 60.0) -> None:
    import socket

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, "the scheduler ended early"
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
            return
        except OSError:
            time.sleep(0.1)
    raise AssertionError("the scheduler did not listen")


def test_a_scheduler_that_dies_midway_ends_the_sweep_in_one_line_and_keeps_the_parts(tmp_path, reference):
    spec, expected, _ = reference
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], **quiet)
    worker = child = None
    out = tmp_path / "out"
    try:
        _wait_for_port(port, scheduler)
        worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                                   "--no-dashboard"], **quiet)
        child = subprocess.Popen([sys.executable, "-m", "quadawc.cli", "sweep", str(spec), "--out", str(out),
                                  "--batch-size", "8", "--dask", address], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, cwd=ROOT)
        wait_for_parts(out, child, 2, timeout=300.0)
        scheduler.kill()
        _, stderr = child.communicate(timeout=120)  # ends by itself, in about a second
    finally:
        for process in (child, worker, scheduler):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()
    assert child.returncode == 2, stderr
    lines = [line for line in stderr.splitlines() if line.startswith("quadawc")]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    kept = read_results(out)
    assert f"--dask {address}: lost the scheduler midway" in lines[0]
    assert f"{len(kept)} of {len(expected)} runs are kept: run the same command again to resume" in lines[0]
    assert 0 < len(kept) < len(expected)
    frames_equal(kept, expected[expected["run_id"].isin(kept["run_id"])].reset_index(drop=True))
    run_sweep(spec, out, progress=False)  # resumes on this machine
    frames_equal(read_results(out), expected)


# A campaign of a few seconds in a child process: 3 s flights, small batches, and a pause
# after each batch so that the interruption lands midway whatever the machine's speed.
LONG = SHORT.replace("= 2.0,", "= 3.0,") + """
seed = 9
repeats = 40
[[axis]]
field = "wind[0].magnitude_n"
values = [0.0, 1.0, 2.0, 3.0, 4.0]
[[axis]]
field = "strategy"
values = ["clip", "px4"]
[[axis]]
field = "wind[0].direction"
distribution = "direction_xy"
[timeseries]
every = 37
log_every = 100
"""

CHILD = """
import sys, time
from quadawc.campaign import rows
write = rows.PartWriter.write
def slow_write(self, *args):
    write(self, *args)
    time.sleep({pause})
rows.PartWriter.write = slow_write
from quadawc.cli import main
sys.exit(main(["sweep", sys.argv[1], "--out", sys.argv[2], "--batch-size", "{batch}"]))
"""


def start_child(spec: Path, out: Path, pause: float, batch: int) -> subprocess.Popen:
    code = CHILD.format(pause=pause, batch=batch)
    return subprocess.Popen([sys.executable, "-c", code, str(spec), str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)


def wait_for_parts(out: Path, child: subprocess.Popen, count: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if len(list((out / "runs").glob("part-*.parquet"))) >= count if (out / "runs").is_dir() else False:
            return
        if child.poll() is not None:
            raise AssertionError(f"the sweep ended early: {child.communicate()}")
        time.sleep(0.005)
    child.kill()
    raise AssertionError("no part appeared")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The LONG campaign, uninterrupted."""
    folder = tmp_path_factory.mktemp("reference")
    spec = write_spec(folder, LONG)
    run_sweep(spec, folder / "out", batch_size=64, progress=False)
    return spec, read_results(folder / "out"), folder / "out"


@pytest.mark.parametrize("parts_before_kill", [1, 4])
def test_a_sweep_killed_midway_and_rerun_equals_an_uninterrupted_one(tmp_path, reference, parts_before_kill):
    spec, expected, reference_out = reference
    out = tmp_path / "out"
    child = start_child(spec, out, pause=0.03, batch=12)
    wait_for_parts(out, child, parts_before_kill)
    time.sleep(0.013 * parts_before_kill)  # land anywhere: in a flight, a write or the pause
    child.send_signal(signal.SIGKILL)
    child.communicate()
    assert child.returncode == -signal.SIGKILL
    partial = read_results(out)
    assert 0 < len(partial) < len(expected)
    frames_equal(partial, expected[expected["run_id"].isin(partial["run_id"])].reset_index(drop=True))
    summary = run_sweep(spec, out, batch_size=31, progress=False)  # another batch size: the same rows
    assert summary.skipped_runs == len(partial) and summary.kept_runs == len(expected)
    frames_equal(read_results(out), expected)
    assert not [p for p in out.rglob(".*") if p.name != ".lock"]  # no temporary files left
    assert sorted(p.name for p in (out / "timeseries").iterdir()) == sorted(
        p.name for p in (reference_out / "timeseries").iterdir())


def test_ctrl_c_stops_cleanly_keeps_finished_runs_and_exits_130(tmp_path, reference):
    spec, expected, _ = reference
    out = tmp_path / "out"
    child = start_child(spec, out, pause=0.05, batch=10)
    wait_for_parts(out, child, 2)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == 130, stderr
    assert "interrupted" in stderr and "run the same command again to resume" in stderr
    kept = read_results(out)
    assert 0 < len(kept) < len(expected) and f"{len(kept)} of {len(expected)} runs are kept" in stderr
    frames_equal(kept, expected[expected["run_id"].isin(kept["run_id"])].reset_index(drop=True))
    run_sweep(spec, out, progress=False)
    frames_equal(read_results(out), expected)


def test_the_cli_has_sweep_and_report(tmp_path, capsys):
    from quadawc.cli import build_parser

    parser = build_parser()
    spec = write_spec(tmp_path, SHORT + '[[axis]]\nfield = "strategy"\nvalues = ["clip", "px4"]\n')
    out = tmp_path / "out"
    args = parser.parse_args(["sweep", str(spec), "--out", str(out), "--batch-size", "1", "--quiet"])
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert "2 runs" in printed and "clip" in printed
    assert len(list((out / "runs").glob("part-*.parquet"))) == 2
    args = parser.parse_args(["report", str(out), "--out", str(tmp_path / "report")])
    assert args.func(args) == 0
    assert (tmp_path / "report" / "summary.md").exists()
    bad = write_spec(tmp_path, SHORT + '[[axis]]\nfield = "strategy"\nvalues = ["clap"]\n', "bad.toml")
    args = parser.parse_args(["sweep", str(bad), "--out", str(tmp_path / "bad-out")])
    with pytest.raises(ValueError, match="clap"):
        args.func(args)
    child = subprocess.run([sys.executable, "-m", "quadawc.cli", "sweep", str(bad), "--out", str(tmp_path / "x")],
                           capture_output=True, text=True, cwd=ROOT)
    assert child.returncode == 2 and child.stderr.count("\n") == 1 and "axis[0] (strategy)" in child.stderr


# ----------------------------------------------------------------------------- worlds

def _clearances(obstacles, points):
    world = encode_world(obstacles)
    return [world_clearance(*p, world) for p in points]


@pytest.mark.parametrize("generator", ["forest", "rooms"])
def test_random_worlds_keep_start_and_destination_free_for_every_seed(generator):
    rng = np.random.default_rng(0)
    make = forest if generator == "forest" else rooms
    for seed in range(150):
        start = tuple(rng.uniform([-1, -1, 1], [1, 1, 3]))
        destination = tuple(rng.uniform([3, -1, 1], [5, 1, 3]))
        radius, margin = rng.uniform(0.1, 0.3), rng.uniform(0.0, 0.4)
        if generator == "forest":
            options = dict(count=int(rng.integers(0, 40)), radius_m=(0.1, 0.6))
        else:
            options = dict(rooms=(int(rng.integers(1, 4)), int(rng.integers(1, 4))), door_width_m=0.8,
                           outer_walls=bool(seed % 2), clutter=int(rng.integers(0, 8)))
        obstacles = make(start, destination, seed, vehicle_radius_m=radius, margin_m=margin, **options)
        assert min(_clearances(obstacles, [start, destination]), default=math.inf) >= radius + margin
        assert make(start, destination, seed, vehicle_radius_m=radius, margin_m=margin, **options) == obstacles
        if generator == "forest":
            assert len(obstacles) == options["count"] and all(isinstance(o, Cylinder) for o in obstacles)


@pytest.mark.parametrize("make, options, message", [
    (forest, dict(count=10**9), "forest.count: 1e+09 pillars, more than the 1e+05 allowed"),
    (forest, dict(max_tries=10**9), "forest.max_tries: 1e+09 draws per obstacle, more than the 1e+05 allowed"),
    (rooms, dict(rooms=(10**4, 10**4)), "rooms.rooms: 1e+08 rooms, more than the 1e+05 allowed"),
    (rooms, dict(clutter=10**6), "rooms.clutter: 1e+06 clutter boxes, more than the 1e+05 allowed"),
])
def test_a_generator_called_directly_refuses_a_world_beyond_the_limits(make, options, message):
    # Refused before the first draw: a billion pillars would otherwise be built one by one.
    with pytest.raises(WorldError, match=re.escape(message)):
        make((0, 0, 2), (6, 0, 2), 0, **options)


def test_forest_spacing_rooms_doors_and_errors():
    trees = forest((0, 0, 2), (6, 0, 2), 1, count=12, radius_m=(0.2, 0.3), area_m=((0, 6), (-2, 2)), min_gap_m=0.5)
    assert len(trees) == 12
    for a in trees:
        for b in trees:
            if a is not b:
                gap = math.dist(a.center_m, b.center_m) - a.radius_m - b.radius_m
                assert gap >= 0.5
    walls = rooms((0.5, 0.5, 2), (5.5, 3.5, 2), 2, rooms=(3, 2), area_m=((0, 6), (0, 4)), door_width_m=1.0)
    # 2 interior x-walls x 2 rows + 1 interior y-wall x 3 columns = 7 walls, each split by its door in two.
    assert 7 <= len(walls) <= 14
    for box in walls:
        assert any(abs(size - 0.1) < 1e-12 for size in box.size_m[:2]) and box.size_m[2] == pytest.approx(4.0)
    with pytest.raises(WorldError, match="count"):
        forest((0, 0, 0), (1, 0, 0), 0, count=-1)
    with pytest.raises(WorldError, match="could not place"):
        forest((0, 0, 0), (0.1, 0, 0), 0, count=3, area_m=((-0.1, 0.2), (-0.1, 0.1)), max_tries=50)


@pytest.mark.parametrize("change", [
    ('values = [1.0, 2.0]\n', 'values = [1.0, 2.0]\nnames = ["one", "two"]\n'),  # names added
    ('field = "gains.k_A"\n', 'field = "gains.k_A"\nlabel = "thrust AWC gain"\n'),  # a label
    ('[timeseries]\nevery = 2\nlog_every = 50\n', '[timeseries]\nevery = 2\nlog_every = 25\n'),  # time-series rate
    ('[timeseries]\nevery = 2\nlog_every = 50\n', '[timeseries]\nevery = 2\nlog_every = 50\ncolumns = ["x", "y"]\n'),
])
def test_resuming_with_any_change_that_shapes_a_row_or_a_file_is_refused(tmp_path, change):
    text = SHORT + '[[axis]]\nfield = "gains.k_A"\nvalues = [1.0, 2.0]\n[timeseries]\nevery = 2\nlog_every = 50\n'
    out = tmp_path / "out"
    run_sweep(write_spec(tmp_path, text), out, progress=False)
    run_sweep(write_spec(tmp_path, text), out, progress=False)  # the same spec resumes (nothing left to fly)
    old, new = change
    assert old in text
    with pytest.raises(SweepError, match="different campaign"):
        run_sweep(write_spec(tmp_path, text.replace(old, new)), out, progress=False)
