"""Sizes derived from input are bounded before any work (quadawc.validate.LIMITS), and huge states diverge."""

import dataclasses
import re

import pytest

from quadawc import ConstantWind, Sensor, Simulation, simulate, simulate_batch
from quadawc.cli import main
from quadawc.scenario.paper import paper
from quadawc.sim.layout import N_COLUMNS, Termination
from quadawc.sim.pack import log_bytes
from quadawc.validate import LIMITS
from quadawc.model.wind import DrydenTurbulence


@pytest.mark.parametrize("settings, message", [
    ({"duration_s": 1e9}, "duration_s: 1e+12 integration steps"),
    ({"control_rate_hz": 1e7}, "duration_s: 1.5e+08 integration steps"),
    ({"integration_substeps": 10**6}, "integration_substeps: 1e+06 RK4 steps per control step"),
])
def test_a_flight_too_long_to_fly_is_refused_when_built(settings, message):
    with pytest.raises(ValueError, match=message.replace("+", r"\+")):
        Simulation(**settings)


def test_a_sensor_or_a_turbulence_table_too_large_is_refused_when_built():
    with pytest.raises(ValueError, match=r"4.68e\+09 rays, more than the 1e\+05 allowed"):
        Sensor(azimuth_resolution_deg=1e-6)
    assert LIMITS.rays >= 1170  # the paper's sensor is well inside
    turbulence = DrydenTurbulence(altitude_m=3.0, wind_speed_20ft_m_s=5.0, sample_rate_hz=1e6)
    with pytest.raises(ValueError, match=r"wind\[0\]: 6e\+07 samples"):
        dataclasses.replace(paper(3, duration_s=60.0), wind=(turbulence,))


def test_time_series_over_the_budget_are_refused_before_any_flight():
    long = paper(3, duration_s=5e4)  # 5e7 control steps: a full log would take tens of GB (8 bytes a column)
    full = (50_000_000 + 2) * N_COLUMNS * 8
    assert log_bytes(long, "full") == full
    with pytest.raises(ValueError, match=re.escape(f"paper-case3: log: {full:.3g} bytes of time series")):
        simulate(long, log="full")
    assert log_bytes(long, "summary") == 0
    with pytest.raises(ValueError, match="log: .* bytes of time series for 300 flights"):
        simulate_batch([paper(3, duration_s=60.0)] * 300, log="full")


def test_a_state_too_large_for_its_distances_diverges():
    # Before: the distance overflowed to inf or nan, so neither arrival nor collision could trigger,
    # and the run timed out.
    pushed = dataclasses.replace(paper(2, duration_s=2.0), wind=(ConstantWind(force_n=(1e300, 0.0, 0.0)),))
    assert simulate(pushed).termination is Termination.DIVERGED
    far = dataclasses.replace(paper(2, duration_s=2.0), start_m=(1e300, 0.0, 0.0))
    result = simulate(far)
    assert result.termination is Termination.DIVERGED and result.duration_s == 0.0


@pytest.mark.parametrize("argv, message", [
    (["compare", "--gust-step", "1e-9"], "gust_max_n / gust_step_n: 2e+10 gust magnitudes"),
    (["compare", "--strategies", ""], "--strategies: expected comma-separated names, got an empty list"),
    (["compare", "--strategies", "clip,nope"], "strategy: expected one of clip"),
    (["paper", "--design", "--solver", "BOGUS"], "solver 'BOGUS' is not installed"),
    (["paper", "--max-duration", "inf"], "--max-duration: must be a positive number of seconds"),
])
def test_bad_options_fail_in_one_line_before_any_flight(argv, message, tmp_path, capsys, monkeypatch):
    import quadawc.sim.runner

    def no_flight(*args, **kwargs):
        raise AssertionError("a flight started before the options were checked")

    monkeypatch.setattr(quadawc.sim.runner, "_fly", no_flight)
    assert main(argv + ["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and err[-1].startswith(f"quadawc {argv[0]}: error:")


def test_an_output_that_is_a_file_or_empty_is_refused(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    for out in (str(target), ""):
        assert main(["paper", "--out", out]) == 2
        assert "--out:" in capsys.readouterr().err


def test_awc_gains_that_make_the_loop_ill_conditioned_are_refused():
    from quadawc import Gains

    assert Gains(k_A=1000.0, k_a=1000.0).k_A == 1000.0
    with pytest.raises(ValueError, match=r"k_a: 5e\+03 \(largest AWC gain\), more than the 1e\+03 allowed"):
        Gains(k_a=(1.0, 5000.0, 1.0))
    with pytest.raises(ValueError, match=r"k_A: 1e\+06 \(largest AWC gain\)"):
        Gains(k_A=1e6)


def test_an_exact_loop_solved_worse_than_the_tolerance_warns(monkeypatch, tmp_path, capsys):
    from quadawc.sim.runner import AwcResidualWarning

    # The paper's propeller reading solves its loop to ~7e-14 N; a tolerance below that must be reported.
    monkeypatch.setattr(LIMITS, "awc_residual_n", 1e-15)
    propeller = dataclasses.replace(paper(3, duration_s=0.5), awc_deadzone="propeller")
    with pytest.warns(AwcResidualWarning, match="paper-case3: the AWC's algebraic loop was solved to .* N only"):
        simulate(propeller)
    from quadawc.sim.stepper import Flight

    flight = Flight(propeller)
    flight.advance(10**9)
    with pytest.warns(AwcResidualWarning, match="paper-case3: the AWC's algebraic loop was solved to"):
        flight.result()  # the step-wise API warns as simulate does, once
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the open loop does not solve the loop on purpose: no warning
        simulate(dataclasses.replace(propeller, awc_loop="open"))
    from pathlib import Path

    example = (Path(__file__).resolve().parents[1] / "examples" / "paper.toml").read_text()
    scenario = tmp_path / "s.toml"
    scenario.write_text(example.replace('awc_deadzone = "box"', 'awc_deadzone = "propeller"')
                        .replace("duration_s = 15.0", "duration_s = 0.5"))
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("quadawc run: warning: paper-case3: the AWC's algebraic loop")


@pytest.mark.parametrize("text, message", [
    ('repeats = 1000000000\n', "repeats: 1000000000 replicates, more than the 250000 runs"),
    ('repeats = 1000\n[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0.0\nstop = 4.0\nnum = 1000\n'
     '[[axis]]\nfield = "vehicle.mass_kg"\nstart = 0.9\nstop = 1.1\nnum = 1000\n', "axis: 1e+09 runs"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0.0\nstop = 4.0\nnum = 1000000000\n',
     "axis[0] (wind[0].magnitude_n).num: 1000000000 values"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0.0\nstop = inf\nstep = 1.0\n',
     "axis[0] (wind[0].magnitude_n).stop: must be finite, got inf"),
    ('[[axis]]\nfield = "wind[0].magnitude_n"\nstart = 0.0\nstop = 4.0\nstep = 1e-300\n',
     "axis[0] (wind[0].magnitude_n).step: gives 4e+300 values"),
])
def test_a_campaign_too_large_is_refused_before_any_scenario_is_built(text, message, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n' + text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out" / "runs").exists()
