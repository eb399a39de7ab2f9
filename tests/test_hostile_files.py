"""Hostile and careless scenario files: each ends in exit status 2 and one line naming the file and the field."""

import os

import pytest

from quadawc.cli import main

CASES = {
    "a list as a type name": ('[[obstacles]]\ntype = ["sphere"]\ncenter_m = [1, 1, 1]\nradius_m = 0.1\n',
                              "obstacles[0].type: expected one of 'sphere', 'box', 'cylinder', got ['sphere']"),
    "arrays nested 100,000 deep": ("x = " + "[" * 100_000 + "]" * 100_000 + "\n", "nested too deeply"),
    "a speed limit whose thrust overflows": ("[vehicle]\nmax_propeller_speed_rad_s = 1e200\n",
                                             "vehicle.max_propeller_speed_rad_s: 1e+200 rad/s gives a thrust"),
    "a duration of 1e308 s": ("[simulation]\nduration_s = 1e308\n", "simulation.duration_s: inf integration steps"),
    "a guidance rate of 1e-300 Hz": ("[guidance]\nrate_hz = 1e-300\n", "guidance.rate_hz: 1e-300 Hz is too slow"),
    "an infinite sensor range": ("[sensor]\nrange_m = inf\n", "sensor.range_m: must be a positive number, got inf"),
    "an infinite thrust AWC gain": ("[gains]\nk_A = inf\n", "gains.k_A: must be a number >= 0, got inf"),
    "a NaN mass": ("[vehicle]\nmass_kg = nan\n", "vehicle.mass_kg: must be a positive number, got nan"),
    "an empty file": ("", "no keys: a scenario file says at least what it changes"),
    "a name of a million characters": ('name = "' + "x" * 1_000_000 + '"\n', "name: expected 1 to 200 printable characters"),
    "a name with a newline": ('name = "a\\nb"\n', "name: expected 1 to 200 printable characters"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_hostile_scenario_file_ends_in_one_line(name, tmp_path, capsys):
    text, message = CASES[name]
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"quadawc run: error: {path}") and message in err[0], err


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_device_or_a_huge_file_is_not_read_whole(tmp_path, capsys):
    assert main(["run", "/dev/zero", "--out", str(tmp_path / "out")]) == 2
    assert "/dev/zero: not a regular file" in capsys.readouterr().err
    huge = tmp_path / "huge.toml"
    huge.write_text("# " + "x" * (17 * 1024**2) + "\n")
    assert main(["run", str(huge), "--out", str(tmp_path / "out")]) == 2
    assert "larger than 16 MiB" in capsys.readouterr().err


@pytest.mark.parametrize("text, message", [
    ('[set]\nvehicle = "heavy"\n', "set.vehicle: is a table of Vehicle fields"),
    ('[[axis]]\nfield = "vehicle.mass_kg"\ndistribution = "uniform"\nlow = -1e308\nhigh = 1e308\n',
     "high - low must be a finite number"),
])
def test_a_hostile_sweep_spec_ends_in_one_line(text, message, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n' + text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
