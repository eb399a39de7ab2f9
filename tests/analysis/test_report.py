"""quadawc report, and the example campaign examples/sweep-gusts.toml run end to end."""

import json
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from quadawc.analysis.report import report, wilson_interval
from quadawc.campaign import SweepError, expand, load_spec, read_results, run_sweep

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "sweep-gusts.toml"


@pytest.fixture(scope="module")
def example_results(tmp_path_factory):
    """``quadawc sweep examples/sweep-gusts.toml --out DIR``, as the example says."""
    from quadawc.cli import main

    out = tmp_path_factory.mktemp("sweep-gusts") / "out"
    assert main(["sweep", str(EXAMPLE), "--out", str(out), "--quiet"]) == 0
    return out


def test_the_example_is_a_small_campaign_of_the_paper_scenario():
    spec = load_spec(EXAMPLE)
    assert spec.size == 60 and spec.base.simulation.duration_s == 15.0 and spec.base.name == "paper-case3"
    runs = expand(spec)
    assert {r.scenario.strategy for r in runs} == {"clip", "paper-static", "px4"}
    assert sorted({r.scenario.wind[0].magnitude_n for r in runs}) == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert len({r.scenario.wind[0].direction for r in runs}) == 4  # 4 random directions, paired


def test_report_on_the_example_writes_tables_and_figures(example_results, tmp_path):
    frame = read_results(example_results)
    assert len(frame) == 60 and frame.equals(
        pd.read_parquet(example_results / "runs").sort_values("run_id").reset_index(drop=True))
    written = report(example_results)
    out = example_results / "report"
    assert written["out"] == str(out)
    names = {Path(p).name for p in written["files"]}
    assert names == {"summary.md", "summary.json", "arrival_vs_gust.png", "path_length.png", "terminations.png",
                     "heatmap_wind_0_magnitude_n_strategy.png"}
    for name in names:
        assert (out / name).stat().st_size > 1000
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 60 and summary["complete"]
    assert summary["axes"][:2] == ["wind[0].magnitude_n", "strategy"]
    for strategy in ("clip", "paper-static", "px4"):
        row = summary["strategies"][strategy]
        runs = frame[frame["strategy"] == strategy]
        assert row["runs"] == 20 and row["reached"] == int(runs["reached"].sum())
        assert sum(row["terminations"].values()) == 20
        by_gust = summary["arrival_vs_gust"]["by_strategy"][strategy]
        assert set(by_gust) == {"0", "1", "2", "3", "4"}
        for level, cell in by_gust.items():
            expected = runs[runs["wind[0].magnitude_n"] == float(level)]["reached"].mean()
            assert cell["arrival_rate"] == expected and cell["runs"] == 4
    assert summary["heatmap"]["x"] == "wind[0].magnitude_n" and summary["heatmap"]["y"] == "strategy"
    markdown = (out / "summary.md").read_text()
    assert "| clip | 20 |" in markdown and "arrival_vs_gust.png" in markdown
    # Another heat map, into another folder.
    other = report(example_results, tmp_path / "r", heatmap=("wind[0].direction:azimuth_deg", "strategy"))
    assert (tmp_path / "r" / "heatmap_wind_0_direction_azimuth_deg_strategy.png").exists()
    assert other["summary"]["heatmap"]["x"] == "wind[0].direction:azimuth_deg"
    with pytest.raises(SweepError, match="no column 'nope'"):
        report(example_results, tmp_path / "r", heatmap=("nope", "strategy"))
    # A bad column is refused before any file is written.
    with pytest.raises(SweepError, match="no column 'nope'"):
        report(example_results, tmp_path / "fresh", heatmap=("nope", "strategy"))
    assert not (tmp_path / "fresh").exists()


def test_report_bins_a_random_gust_axis(tmp_path):
    spec = tmp_path / "random.toml"
    spec.write_text(textwrap.dedent("""
        base = "paper"
        seed = 1
        repeats = 30
        set = { "simulation.duration_s" = 1.0 }
        [[axis]]
        field = "strategy"
        values = ["clip", "paper-static"]
        [[axis]]
        field = "wind[0].magnitude_n"
        distribution = "uniform"
        low = 0.0
        high = 5.0
    """))
    run_sweep(spec, tmp_path / "out", progress=False)
    written = report(tmp_path / "out")
    summary = written["summary"]
    assert summary["arrival_vs_gust"]["column"] == "wind[0].magnitude_n" and summary["arrival_vs_gust"]["binned"]
    assert len(summary["arrival_vs_gust"]["by_strategy"]["clip"]) <= 8
    assert summary["heatmap"]["x"] == "strategy" and summary["heatmap"]["y"] == "wind[0].magnitude_n"


def test_report_errors_and_wilson_interval(tmp_path):
    with pytest.raises(SweepError, match="no such results folder"):
        report(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SweepError, match="not a sweep results folder"):
        report(tmp_path / "empty")
    low, high = wilson_interval(17, 20)
    assert (round(low, 3), round(high, 3)) == (0.640, 0.948)  # the textbook Wilson interval for 17/20
    assert wilson_interval(0, 4)[0] == 0.0 and wilson_interval(4, 4)[1] == 1.0


def test_a_named_strategy_axis_is_what_the_report_compares(tmp_path):
    spec = tmp_path / "readings.toml"
    spec.write_text(textwrap.dedent("""
        name = "readings"
        base = "paper"
        case = 3
        [set]
        "simulation.duration_s" = 2.0
        [[axis]]
        fields = ["strategy", "awc_deadzone"]
        names = ["clip", "box", "propeller"]
        values = [["clip", "box"], ["paper-static", "box"], ["paper-static", "propeller"]]
    """))
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out)
    summary = report(out)["summary"]
    assert set(summary["strategies"]) == {"clip", "box", "propeller"}
    frame = read_results(out)
    for name in ("box", "propeller"):
        runs = frame[frame["strategy:name"] == name]
        assert summary["strategies"][name]["runs"] == len(runs) == 1
        assert summary["strategies"][name]["terminations"] == runs["termination"].value_counts().to_dict()


def test_every_other_swept_axis_gets_its_arrival_table(tmp_path):
    # Two presets x two strategies, half a second each (no run arrives): the table's runs and
    # rates per preset and strategy are those of the results' rows.
    spec = tmp_path / "vehicles.toml"
    spec.write_text(textwrap.dedent("""
        base = "paper"
        set = { "simulation.duration_s" = 0.5 }
        [[axis]]
        field = "vehicle"
        values = ["paper", "crazyflie-2"]
        [[axis]]
        field = "strategy"
        values = ["clip", "paper-static"]
    """))
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out, progress=False)
    written = report(out)
    table = written["summary"]["arrival_by_axis"]["vehicle:name"]
    frame = read_results(out)
    for strategy in ("clip", "paper-static"):
        for name in ("paper", "crazyflie-2"):
            runs = frame[(frame["strategy"] == strategy) & (frame["vehicle:name"] == name)]
            assert table["by_strategy"][strategy][name]["runs"] == len(runs) == 1
            assert table["by_strategy"][strategy][name]["arrival_rate"] == float(runs["reached"].mean())
    assert "## Arrival rate against vehicle" in written["summary_markdown"]
    assert "| crazyflie-2 | 0.0 % | 0.0 % |" in written["summary_markdown"]
