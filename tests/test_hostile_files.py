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
    "a list as the case": ("case = [3]\n", "case: expected an integer, got [3]"),
    "a gust without its magnitude": ('[[wind]]\ntype = "rectangular_gust"\n', "wind[0]: missing key 'magnitude_n'"),
    "a date as a mass": ("[vehicle]\nmass_kg = 1979-05-27\n", "vehicle.mass_kg: expected a number, got a date"),
    "a megabyte string as a mass": ('[vehicle]\nmass_kg = "' + "x" * 1_000_000 + '"\n',
                                    "vehicle.mass_kg: expected a number, got a string 'xxx"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_hostile_scenario_file_ends_in_one_line(name, tmp_path, capsys):
    text, message = CASES[name]
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"quadawc run: error: {path}") and message in err[0], err
    assert len(err[0]) < 400  # a value as long as the file is cut in the message


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_device_or_a_huge_file_is_not_read_whole(tmp_path, capsys):
    assert main(["run", "/dev/zero", "--out", str(tmp_path / "out")]) == 2
    assert "/dev/zero: not a regular file" in capsys.readouterr().err
    huge = tmp_path / "huge.toml"
    huge.write_text("# " + "x" * (17 * 1024**2) + "\n")
    assert main(["run", str(huge), "--out", str(tmp_path / "out")]) == 2
    assert "larger than 16 MiB" in capsys.readouterr().err


@pytest.mark.parametrize("text, message", [
    ('case = [3]\n', "case: expected an integer, got [3]"),
    ('[world]\ngenerator = "forest"\ncount = 1000000000\n', "world.count: 1e+09 pillars, more than the 1e+05"),
    ('[world]\ngenerator = "forest"\nmax_tries = 1000000000000\n', "world.max_tries: 1e+12 draws per obstacle"),
    ('[world]\ngenerator = "rooms"\nrooms = [100000, 100000]\n', "world.rooms: 1e+10 rooms"),
    ('[world]\ngenerator = "forest"\n[[axis]]\nfield = "world.count"\nvalues = [1, 1000000000]\n',
     "world (forest): run 1 (world.count=1000000000): world.count: 1e+09 pillars"),
    # A choice value that the field refuses is refused when the spec is read, drawn or not.
    ('[[axis]]\nfield = "gains.k_A"\ndistribution = "choice"\nvalues = [1.0, -5.0]\nweights = [1, 0]\n',
     "axis[0] (gains.k_A).values[1]: gains.k_A: must be a number >= 0, got -5.0"),
    ('[[axis]]\nfield = "strategy"\ndistribution = "choice"\nvalues = ["clip", "nope"]\n',
     "axis[0] (strategy).values[1]: strategy: expected one of clip"),
    ('[[axis]]\nfields = ["gains.k_A", "gains.k_a"]\ndistribution = "choice"\nvalues = [[1.0, 7.0], [2.0]]\n',
     "axis[0] (gains.k_A, gains.k_a).values[1]: expected 2 values, one per field, got [2.0]"),
    ('[[axis]]\nfield = "obstacles"\ndistribution = "choice"\nvalues = [[{type = "sphere", radius_m = 1}]]\n',
     "axis[0] (obstacles).values[0]: obstacles[0]: missing key 'center_m'"),
    ('[[axis]]\nfield = "vehicle.mass_kg"\nrelative = true\ndistribution = "choice"\nvalues = [1.0, -1.0]\n',
     "axis[0] (vehicle.mass_kg).values[1]: vehicle.mass_kg: must be a positive number, got -1.01"),
    ('[set]\nvehicle = "heavy"\n', "set.vehicle: is a table of Vehicle fields"),
    ('[set]\nwind = " "\n', "set.wind[0]: expected a wind model, got ' '"),  # a string has an encode()
    ('[set]\nobstacles = "ab"\n', "set.obstacles[0]: expected a Sphere, Box or Cylinder, got 'a'"),
    ('[[axis]]\nfield = "vehicle.mass_kg"\ndistribution = "uniform"\nlow = -1e308\nhigh = 1e308\n',
     "high - low must be a finite number"),
])
def test_a_hostile_sweep_spec_ends_in_one_line(text, message, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n' + text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_a_choice_value_valid_with_another_axis_is_not_refused_by_the_base(tmp_path, capsys):
    """A start inside the base's obstacles is fine where an axis replaces the obstacles: only the field is checked."""
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n[set]\nsimulation.duration_s = 0.05\n'
                    '[[axis]]\nfield = "obstacles"\nvalues = [[]]\n'
                    '[[axis]]\nfield = "start_m"\ndistribution = "choice"\nvalues = [[1.48, 1.2, 3.0]]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 0, capsys.readouterr().err


def test_a_position_near_1e300_builds_without_a_runtime_warning(recwarn):
    import dataclasses

    from quadawc.scenario.paper import paper

    dataclasses.replace(paper(3), start_m=(-2e299, 2.0, 3.0))
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize("argv, message", [
    (["run", "--format", "xml", "x.toml"], "quadawc run: error: argument --format: invalid choice: 'xml'"),
    (["compare", "--duration", "abc"], "quadawc compare: error: argument --duration: invalid float value: 'abc'"),
    (["sweep", "spec.toml"], "quadawc sweep: error: the following arguments are required: --out"),
    (["nope"], "quadawc: error: argument COMMAND: invalid choice: 'nope'"),
])
def test_a_malformed_command_line_is_one_line_without_the_usage(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(message) and err[0].endswith("--help)"), err


@pytest.mark.parametrize("argv, message", [
    (["sweep", "SPEC", "--out", ""], "--out: expected a file or folder name, got ''"),
    (["report", ""], "results: expected a file or folder name, got ''"),
    (["report", "RESULTS", "--out", ""], "--out: expected a file or folder name, got ''"),
    (["sweep", "SPEC", "--out", "OUT", "--dask", "tcp://127.0.0.1:1", "--dask-timeout", "1e308"],
     "dask_timeout_s: 1e+308 s, more than the 3.6e+03 allowed"),
    (["sweep", "SPEC", "--out", "OUT", "--dask", "tcp://[::1"], "--dask tcp://[::1: expected HOST:PORT"),
])
def test_an_empty_folder_name_or_an_unbounded_wait_is_refused(argv, message, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('base = "paper"\n[set]\nsimulation.duration_s = 0.05\n')
    argv = [{"SPEC": str(spec), "OUT": str(tmp_path / "out"), "RESULTS": str(tmp_path)}.get(a, a) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A small sweep's results folder."""
    folder = tmp_path_factory.mktemp("results")
    spec = folder / "spec.toml"
    spec.write_text('base = "paper"\n[set]\nsimulation.duration_s = 0.05\n'
                    '[[axis]]\nfield = "strategy"\nvalues = ["clip", "paper-static"]\n')
    assert main(["sweep", str(spec), "--out", str(folder / "out"), "--quiet"]) == 0
    return spec, folder / "out"


def _damaged(results, tmp_path, target, content):
    import shutil

    spec, out = results
    copy = tmp_path / "damaged"
    shutil.copytree(out, copy)
    path = copy / target
    if content == "a folder":
        path.unlink()
        path.mkdir()
    elif content == "/dev/zero":
        path.unlink()
        path.symlink_to("/dev/zero")
    elif content == "foreign":
        import pandas as pd

        pd.DataFrame({"a": [1.0]}).to_parquet(path)
    else:
        path.write_bytes(content)
    return spec, copy


@pytest.mark.parametrize("target, content, message", [
    ("campaign.json", b"[]", "campaign.json: expected a JSON object, got list"),
    ("campaign.json", b"\xff\xfe", "campaign.json: cannot read: 'utf-8' codec can't decode"),
    ("campaign.json", b"[" * 100_000 + b"]" * 100_000, "campaign.json: cannot read: RecursionError"),
    ("campaign.json", b'{"axes": 5}', "campaign.json: axes: expected an array of objects, got 5"),
    ("campaign.json", b'{"axes": [{"fields": 7}]}', "campaign.json: axes[0].fields: expected an array of field names"),
    ("campaign.json", b'{"fingerprint": 3}', "campaign.json: fingerprint: expected a string, got 3"),
    ("campaign.json", "/dev/zero", "campaign.json: not a regular file"),
    ("runs/part-00000000.parquet", "foreign", "part-00000000.parquet: not a part of sweep results: column 'run_id'"),
    ("runs/part-00000000.parquet", "a folder", "part-00000000.parquet: not a regular file"),
    ("runs/part-00000000.parquet", "/dev/zero", "part-00000000.parquet: not a regular file"),
])
@pytest.mark.parametrize("command", ["sweep", "report"])
def test_a_damaged_results_folder_ends_in_one_line(results, tmp_path, capsys, target, content, message, command):
    spec, damaged = _damaged(results, tmp_path, target, content)
    if command == "report" and target == "campaign.json":
        # The report reads the runs without campaign.json's labels, as where it is missing.
        assert main(["report", str(damaged), "--out", str(tmp_path / "report")]) == 0
        return
    argv = ["sweep", str(spec), "--out", str(damaged), "--quiet"] if command == "sweep" else ["report", str(damaged)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(damaged) in err[0] and message in err[0], err


def test_dollar_signs_in_names_are_drawn_as_written(tmp_path, capsys):
    # Matplotlib reads "$...$" as mathtext and "\frac{" there does not parse: the names a user
    # gives (scenario, campaign, axis label and value names) must reach the figures as text.
    name = "a $\\frac{$ b"
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'name = "{name.replace(chr(92), chr(92) * 2)}"\ncase = 3\n[simulation]\nduration_s = 0.3\n')
    assert main(["run", str(scenario), "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "trajectory.png").stat().st_size > 0
    spec = tmp_path / "sweep.toml"
    spec.write_text('name = "cost $\\\\frac{$"\nbase = "paper"\n[set]\nsimulation.duration_s = 0.05\n'
                    '[[axis]]\nfield = "wind[0].magnitude_n"\nlabel = "gust $\\\\frac{$ (N)"\nvalues = [0.0, 1.0]\n'
                    'names = ["$\\\\frac{$", "b"]\n'
                    '[[axis]]\nfield = "strategy"\nvalues = ["clip", "paper-static"]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "sweep"), "--quiet"]) == 0
    assert main(["report", str(tmp_path / "sweep"), "--out", str(tmp_path / "report")]) == 0
    assert len(list((tmp_path / "report").glob("*.png"))) >= 2
    assert "error" not in capsys.readouterr().err
