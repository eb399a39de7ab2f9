import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from quadawc.cli import main
from quadawc.scenario.paper import PAPER_PATH_LENGTHS_M

ROOT = Path(__file__).resolve().parents[1]


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for command in ("paper", "run", "design", "compare", "sweep", "report"):
        assert command in out


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--out", str(out), "--layouts"]) == 0
    return out


def test_paper_writes_table1_and_figures(paper_out):
    table = json.loads((paper_out / "table1.json").read_text())
    assert set(table["cases"]) == {"1", "2", "3", "3-box", "3-propeller"}
    for case, row in table["cases"].items():
        assert row["paper_path_length_m"] == PAPER_PATH_LENGTHS_M[int(case[0])]
        for key in ("path_length_m", "max_commanded_propeller_speed_rad_s", "final_distance_m", "termination"):
            assert key in row
    assert table["cases"]["3"] == table["cases"]["3-box"] and table["default_reading"] == "box"
    assert (table["cases"]["3-box"]["reading"], table["cases"]["3-propeller"]["reading"]) == ("box", "propeller")
    text = (paper_out / "table1.md").read_text()
    for row in ("| 1 (no saturation) |", "| 2 (saturation, no AWC) |", "| 3, box (saturation with AWC) |",
                "| 3, propeller (saturation with AWC) |"):
        assert row in text
    figures = sorted(p.name for p in paper_out.glob("fig*.png"))
    assert [f[:5] for f in figures] == [f"fig{n:02d}" for n in range(6, 15)]
    for case in ("1", "2", "3-box", "3-propeller"):
        frame = pd.read_parquet(paper_out / f"case{case}.parquet")
        assert frame["time"].iloc[-1] == pytest.approx(table["cases"][case]["duration_s"])
    layouts = json.loads((paper_out / "layouts.json").read_text())
    assert {r["layout"] for r in layouts} >= {"default", "wall", "single-pillar"}
    assert {r["case"] for r in layouts} == {"1", "2", "3-box", "3-propeller"}


def test_table1_holds_the_outside_experiments_numbers(paper_out):
    """Table 1 against ../shared/paper/READINGS.md, an experiment run outside quadawc's code.

    Box deadzone, exact loop: 9.165 < 11.449 < 15.321 m on the default layout; the propeller
    deadzone (Remark 4.2) collides at 0.78 s.
    """
    table = json.loads((paper_out / "table1.json").read_text())
    cases = table["cases"]
    assert cases["1"]["path_length_m"] == pytest.approx(9.165, abs=1e-3)
    assert cases["2"]["path_length_m"] == pytest.approx(15.321, abs=1e-3)
    assert cases["3"]["path_length_m"] == pytest.approx(11.449, abs=1e-3)
    assert cases["3"]["termination"] == "reached"
    assert table["ordering_case1_lt_case3_lt_case2"] and table["readings"]["box"]["ordering_case1_lt_case3_lt_case2"]
    assert table["readings"]["box"]["ratio_case2_to_case3"] == pytest.approx(15.321 / 11.449, rel=1e-3)
    assert cases["3-propeller"]["termination"] == "collided"
    assert cases["3-propeller"]["duration_s"] == pytest.approx(0.78, abs=0.005)
    assert not table["readings"]["propeller"]["ordering_case1_lt_case3_lt_case2"]
    assert table["readings"]["propeller"]["ratio_case2_to_case3"] is None
    layouts = {(r["layout"], r["case"]): r for r in json.loads((paper_out / "layouts.json").read_text())}
    # READINGS.md, box reading on the other layouts (case 1 < case 3 < case 2, m).
    for layout, lengths in {"single-pillar": (8.683, 10.959, 12.730), "wall": (8.565, 8.809, 8.913),
                            "staggered": (9.187, 9.513, 9.679)}.items():
        got = [layouts[(layout, c)]["path_length_m"] for c in ("1", "3-box", "2")]
        assert got == pytest.approx(lengths, abs=1e-3)
        assert layouts[(layout, "3-box")]["ordering_holds"]
    assert layouts[("sphere-and-pillar", "3-box")]["path_length_m"] == pytest.approx(10.126, abs=1e-3)


def test_run_example_gives_the_papers_case_3(paper_out, tmp_path):
    assert main(["run", str(ROOT / "examples" / "paper.toml"), "--out", str(tmp_path), "--format", "csv"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    table = json.loads((paper_out / "table1.json").read_text())
    case3 = table["cases"]["3"]
    # The example flies up to 15 s, the paper command up to 60 s; both stop on arrival, at 8.41 s.
    assert case3["duration_s"] < 15.0
    assert summary["path_length_m"] == case3["path_length_m"]
    assert summary["termination"] == case3["termination"] == "reached"
    assert (summary["strategy"], summary["awc_deadzone"], summary["awc_loop"]) == ("paper-static", "box", "exact")
    assert (tmp_path / "timeseries.csv").exists()
    for name in ("trajectory", "propeller_speeds", "distance", "velocities", "euler_angles"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "content, fragment",
    [(None, "no such file"), ("[vehicle]\nmass_kg = -1\n", "vehicle.mass_kg"), ("bogus = 1\n", "unknown key 'bogus'")],
)
def test_bad_input_exits_2_with_one_line_and_no_traceback(tmp_path, content, fragment):
    path = tmp_path / "bad.toml"
    if content is not None:
        path.write_text(content)
    proc = subprocess.run([sys.executable, "-m", "quadawc.cli", "run", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert fragment in lines[0] and str(path) in lines[0]
    assert "Traceback" not in proc.stderr


def test_a_diverging_run_ends_with_its_reason_and_still_writes(tmp_path):
    scenario = tmp_path / "blowup.toml"
    scenario.write_text(
        'saturation = false\nstart_m = [0, 0, 0]\ndestination_m = [5, 0, 0]\n[simulation]\nduration_s = 5.0\n'
        '[[wind]]\ntype = "constant"\nforce_n = [0, 0, 1e308]\n'
    )
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())  # strict JSON: no Infinity
    assert summary["termination"] == "diverged"
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert frame["time"].iloc[-1] == pytest.approx(summary["duration_s"])
    assert (out / "trajectory.png").exists()


def test_paper_with_designed_gains(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--design", "--objective", "max_margin"]) == 0
    out = capsys.readouterr().out
    assert "Table 1 (designed gains: objective max_margin" in out
    designed = json.loads((tmp_path / "table1_designed.json").read_text())
    assert set(designed["cases"]) == {"1", "2", "3", "3-box", "3-propeller"}
    assert (tmp_path / "fig06_trajectories_designed.png").exists()


def test_paper_with_saturation_designed_gains(tmp_path, capsys):
    """The issue's bar: designed gains arrive under both readings, no longer than Case 2, on every layout."""
    assert main(["paper", "--out", str(tmp_path), "--design", "--layouts"]) == 0
    assert "saturation design, box deadzone" in capsys.readouterr().out
    rows = json.loads((tmp_path / "layouts_designed.json").read_text())
    by = {(r["layout"], r["case"]): r for r in rows}
    assert len({r["layout"] for r in rows}) == 5
    for layout in {r["layout"] for r in rows}:
        for case in ("3-box", "3-propeller"):
            assert by[(layout, case)]["termination"] == "reached", (layout, case)
            assert by[(layout, case)]["path_length_m"] < by[(layout, "2")]["path_length_m"], (layout, case)
    table = json.loads((tmp_path / "table1_designed.json").read_text())
    assert table["readings"]["box"]["ordering_case1_lt_case3_lt_case2"]
    assert table["readings"]["propeller"]["ordering_case1_lt_case3_lt_case2"]


def test_design_awc_gains_prints_both_readings(capsys):
    assert main(["design", "--awc-gains", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {"box", "propeller"}
    for reading in report.values():
        assert reading["lmi20_max_eigenvalue"] <= 1e-12 and reading["lmi36_max_eigenvalue"] <= 1e-12
        assert reading["worst_thrust_given_away_mg"] <= reading["thrust_margin_mg"]
        assert reading["torque_survival"] > reading["paper_torque_survival"]


def test_design_json_and_errors(capsys, tmp_path):
    assert main(["design", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"attitude", "velocity"}
    assert data["attitude"]["strict_feasible"] is False and data["attitude"]["nonstrict_feasible"] is True
    assert main(["design", "--solver", "NO_SUCH_SOLVER"]) == 2
    assert "not installed" in capsys.readouterr().err
    bad = tmp_path / "v.toml"
    bad.write_text("[vehicle]\nmass_kg = 0\n")
    assert main(["design", "--vehicle", str(bad)]) == 2
    assert "vehicle.mass_kg" in capsys.readouterr().err


def test_compare_on_a_short_horizon(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--out", str(out), "--duration", "2.0", "--gust-max", "4", "--gust-step", "2",
                 "--strategies", "clip,paper-static,px4,dynamic"]) == 0
    table = json.loads((out / "compare.json").read_text())
    assert set(table["strategies"]) == {"clip", "paper-static", "px4", "dynamic"}
    # The values are those of the flights themselves (2 s of the paper's scenario).
    from quadawc import simulate
    from quadawc.scenario.paper import paper

    for name, row in table["strategies"].items():
        flight = simulate(dataclasses.replace(paper(3, duration_s=2.0), strategy=name), log="summary")
        assert row["path_length_m"] == flight.path_length_m and row["termination"] == flight.termination.label
        assert row["time_saturated_s"] == flight.metrics["time_saturated_s"]
        assert (row["awc_deadzone"], row["k_A"]) == ("box", 1.0)
    sweep = json.loads((out / "gust_sweep.json").read_text())
    assert len([r for r in sweep if not r.get("refined")]) == 4 * 3
    # Nothing arrives within 2 s: no gust is survived, so nothing is refined.
    assert all(row["largest_gust_survived_n"] is None for row in table["strategies"].values())
    for name in ("trajectories", "gust_sweep", "largest_gust"):
        assert (out / f"{name}.png").stat().st_size > 5_000
    assert "| clip |" in capsys.readouterr().out
    assert main(["compare", "--out", str(out), "--strategies", "nope"]) == 2


def test_paper_outputs_are_the_same_drawn_in_one_process_or_two(tmp_path):
    from quadawc.analysis.reproduce import run_cases, write_paper_outputs

    results = run_cases(max_duration_s=0.3)
    names = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        write_paper_outputs(results, out, workers=workers)
        names[workers] = sorted(p.name for p in out.iterdir())
        for case in ("1", "2", "3-box", "3-propeller"):
            pd.testing.assert_frame_equal(pd.read_parquet(out / f"case{case}.parquet"), results[case].to_dataframe())
    assert names[1] == names[2]
    assert len([n for n in names[2] if n.startswith("fig")]) == 9


def _fails(path):
    raise OSError(f"cannot write {path}")


def test_an_error_in_the_other_process_reaches_the_caller(tmp_path):
    from quadawc.analysis.reproduce import _run_jobs

    with pytest.raises(OSError, match="cannot write"):
        _run_jobs([], [[(_fails, (tmp_path / "x.png",))]], workers=2)
    with pytest.raises(OSError, match="cannot write"):  # from the third process too
        _run_jobs([], [[], [(_fails, (tmp_path / "y.png",))]], workers=2)


def test_vehicles_lists_the_presets_with_margins_and_sources(capsys):
    from quadawc.model.presets import PRESETS

    assert main(["vehicles"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["name", "mass", "kg"]
    crazyflie = next(line for line in lines if line.startswith("crazyflie-2 "))
    assert crazyflie.split()[1:4] == ["0.03", "1.954", "1788.6"]  # kg, T/W, hover rad/s
    assert "github.com/spencerfolk/rotorpy/blob/fd0c03966a00be2c938b95ca1b61ccddf575973b" in out
    assert main(["vehicles", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["name"] for row in rows] == list(PRESETS)
    assert rows[0]["thrust_margin"] == pytest.approx(0.2017, abs=1e-4)  # the paper's 20 %


def test_a_sweep_over_vehicle_presets(tmp_path, capsys):
    """field = "vehicle" takes preset names: each run flies that preset, named in the column vehicle:name."""
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n[set]\nsimulation.duration_s = 0.05\n'
                    '[[axis]]\nfield = "vehicle"\nvalues = ["paper", "crazyflie-2", "x500"]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 0, capsys.readouterr().err
    frame = pd.read_parquet(tmp_path / "out" / "runs").sort_values("run_id")
    assert list(frame["vehicle:name"]) == ["paper", "crazyflie-2", "x500"]
    spec.write_text('base = "paper"\n[[axis]]\nfield = "vehicle"\nvalues = ["paper", "cf2"]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "axis[0] (vehicle).values[1]: unknown vehicle preset 'cf2'; expected one of paper" in err[0]
