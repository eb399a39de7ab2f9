"""Hostile values through the Python API and scenario files: one ValueError (or subclass) naming the argument."""

import warnings

import pytest

from quadawc import DrydenTurbulence, Gains, Scenario, Sensor, Vehicle
from quadawc.cli import main
from quadawc.scenario.config import ConfigError, load_scenario, scenario_from_dict
from quadawc.scenario.paper import paper
from quadawc.scenario.random_worlds import WorldError, forest, rooms

HUGE = 10**400  # TOML integers have no bound; no float holds this one


@pytest.mark.parametrize("build, message", [
    (lambda: Vehicle(mass_kg=HUGE), "mass_kg: must be a positive number, got 1000"),
    (lambda: Scenario(start_m=(HUGE, 0, 0)), "start_m: expected 3 finite numbers"),
    (lambda: forest((0, 0, 0), (1, 0, 0), count=HUGE), "count: must be an integer <= 9223372036854775807"),
    (lambda: Sensor(azimuth_resolution_deg=5e-324), "inf rays, more than the 1e+05 allowed"),
    (lambda: DrydenTurbulence(altitude_m=1e-300, wind_speed_20ft_m_s=5.0), "altitude_m: the scale length 1e-300 m"),
    (lambda: forest((0, 0, 0), (1, 0, 0), padding_m=1e308), "padding_m: the area spans more than a float holds"),
    (lambda: forest((1e308, 0, 0), (-1e308, 0, 0)), "the area spans more than a float holds"),
    (lambda: forest((0, 0, 0), (1, 0, 0), area_m=((-1e308, 1e308), (0, 1))), "area_m[0]: spans more than a float"),
    (lambda: rooms((0, 0, 2), (6, 0, 2), 0, rooms=(300, 300)), "door_width_m: doors of 1 m are as wide as the longest"),
    (lambda: rooms((0, 0, 2), (0, 0, 2), 0), "no wall would be left"),
    (lambda: forest((0, 0, 0), (1, 0, 0), -1), "seed: expected an integer >= 0"),
    (lambda: forest((0, 0, 0), (5, 0, 0), radius_m=[1, HUGE]), "radius_m: expected [low, high] numbers"),
    (lambda: Gains(k_omega="1"), "k_omega: expected a number, 3 numbers or a 3x3 matrix, got '1'"),
    (lambda: Gains(k_omega=[[1, 0], [0, 1, 2]]), "k_omega: expected a number, 3 numbers or a 3x3 matrix"),
    (lambda: Scenario(vehicle=None), "vehicle: expected a Vehicle, got None"),
    (lambda: Scenario(gains=None), "gains: expected a Gains, got None"),
    (lambda: Scenario(simulation={}), "simulation: expected a Simulation, got {}"),
    (lambda: Scenario(sensor=None), "sensor: expected a Sensor, got None"),
    (lambda: Scenario(vehicle="paper", ground_z_m=5), "vehicle: expected a Vehicle, got 'paper'"),
    (lambda: scenario_from_dict([]), "expected a table of scenario keys, got an array []"),
    (lambda: load_scenario(None), "expected the name of a TOML file, got None"),
    (lambda: paper(3.0), "case: expected 1, 2 or 3, got 3.0"),
])
def test_a_hostile_value_is_one_value_error_naming_the_argument(build, message):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no RuntimeWarning on the way
        with pytest.raises(ValueError) as info:
            build()
    assert message in str(info.value) and "\n" not in str(info.value)
    assert isinstance(info.value, (ValueError, ConfigError, WorldError))


@pytest.mark.parametrize("text, message", [
    ("[vehicle]\nmass_kg = 1" + "0" * 400 + "\n", "vehicle.mass_kg: expected a number, got an integer 1000"),
    ("[gains]\nk_w = 1" + "0" * 400 + "\n", "(too large for a float)"),
    ("[sensor]\nazimuth_resolution_deg = 5e-324\n", "sensor: azimuth_resolution_deg, elevation_resolution_deg: inf rays"),
    ('[[wind]]\ntype = "dryden"\naltitude_m = 1e-300\nwind_speed_20ft_m_s = 5.0\n', "wind[0].altitude_m: the scale"),
])
def test_a_hostile_number_in_a_file_is_one_line(text, message, tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"quadawc run: error: {path}") and message in err[0], err
