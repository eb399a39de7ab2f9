import textwrap
from pathlib import Path

import pytest

from quadawc.scenario.config import ConfigError, load_scenario
from quadawc.scenario.paper import paper

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "paper.toml"


def test_example_is_the_paper_scenario():
    assert load_scenario(EXAMPLE) == paper(3)


def write(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("[vehicle]\nmasss_kg = 1.0\n", "vehicle: unknown key 'masss_kg'"),
        ("colour = 'red'\n", "unknown key 'colour'"),
        ("[vehicle]\nmass_kg = 'heavy'\n", "vehicle.mass_kg: expected a number, got a string"),
        ("[vehicle]\nmass_kg = -1.0\n", "vehicle.mass_kg: must be a positive number, got -1.0"),
        ("[vehicle]\ninertia_kg_m2 = [1.0, 2.0]\n", "vehicle.inertia_kg_m2: expected 3 numbers, got 2"),
        ("[simulation]\nintegration_substeps = 1.5\n", "simulation.integration_substeps: expected an integer"),
        ("[gains]\nk_w = 0.0\n", "gains.k_w: must be a positive number"),
        ("[guidance]\nfilter_poles = [-10, -10, -10, 1]\n", "guidance.filter_poles: must all be negative"),
        ("[sensor]\nrate_hz = 30.0\n", "sensor.rate_hz: 30.0 Hz does not divide the control rate"),
        ("case = 4\n", "case: expected 1, 2 or 3"),
        ("case = 2\nstrategy = 'paper-static'\n", "strategy: 'paper-static' contradicts case = 2"),
        ("strategy = 'magic'\n", "strategy: expected one of"),
        ("start_m = [0, 0]\n", "start_m: expected 3 numbers"),
        ("vehicle = 3\n", "vehicle: expected a table"),
        ("[[obstacles]]\ntype = 'cone'\n", "obstacles[0].type: expected one of"),
        ("[[obstacles]]\ntype = 'sphere'\ncenter_m = [0, 0, 0]\nradius_m = -2\n", "obstacles[0].radius_m: must be"),
        ("[[wind]]\ntype = 'rectangular_gust'\nmagnitude_n = 1.0\nstart_s = 3.0\nend_s = 1.0\n", "wind[0]"),
        ("start_m = [0, 0, 0]\n[[obstacles]]\ntype = 'sphere'\ncenter_m = [0.1, 0, 0]\nradius_m = 1.0\n",
         "start_m: [0.0, 0.0, 0.0] lies inside obstacle 0 (sphere)"),
        ("destination_m = [5, 0, 0]\n[[obstacles]]\ntype = 'box'\ncenter_m = [5, 0, 0]\nsize_m = [1, 1, 1]\n",
         "destination_m: [5.0, 0.0, 0.0] lies inside obstacle 0 (box)"),
        ("[vehicle\n", "invalid TOML"),
        ("ground_z_m = 'low'\n", "ground_z_m: expected a number, got a string"),
        ("start_m = [0, 0, 6]\nground_z_m = 5.0\n", "start_m: z = 6.0 m is not above the ground at ground_z_m = 5.0 m"),
    ],
)
def test_bad_files_name_the_file_and_field(tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(str(path))
    assert fragment in message
    assert "\n" not in message


def test_ground_plane_from_a_file(tmp_path):
    """A file's ground_z_m is the Scenario field; without it there is no ground."""
    assert load_scenario(write(tmp_path, "ground_z_m = 12.5\n")).ground_z_m == 12.5
    assert load_scenario(write(tmp_path, "name = 'no ground'\n")).ground_z_m is None


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")


def test_gust_in_propeller_thrusts_or_newtons(tmp_path):
    common = "[[wind]]\ntype = 'rectangular_gust'\ndirection = [0, 1, 0]\nstart_s = 1.0\nend_s = 3.0\n"
    a = load_scenario(write(tmp_path, common + "magnitude_propeller_thrusts = 0.5\n"))
    assert a.wind[0].magnitude_n == pytest.approx(0.5 * 7.5e-6 * 630**2)
    with pytest.raises(ConfigError, match="not both"):
        load_scenario(write(tmp_path, common + "magnitude_propeller_thrusts = 0.5\nmagnitude_n = 1.0\n"))


def test_designed_gains_from_a_file(tmp_path):
    text = EXAMPLE.read_text()
    start = text.index("[gains]")
    end = text.index("[guidance]")
    designed = text[:start] + text[end:]
    designed = designed.replace('case = 3 ', 'gains = "design"\ncase = 3 ')
    scenario = load_scenario(write(tmp_path, designed))
    # K_A, K_a from the saturation analysis for the file's box deadzone; the rest stays the paper's.
    from quadawc.design.awc_gains import design_awc_gains

    chosen = design_awc_gains(deadzone="box")
    assert (scenario.gains.k_A, scenario.gains.k_a) == (chosen.k_A, (chosen.k_a,) * 3)
    assert scenario.gains.k_omega == paper(3).gains.k_omega and scenario.gains.k_w == paper(3).gains.k_w
    propeller = load_scenario(write(tmp_path, designed.replace('awc_deadzone = "box"', 'awc_deadzone = "propeller"')))
    assert propeller.gains.k_A == design_awc_gains(deadzone="propeller").k_A != chosen.k_A
    with pytest.raises(ConfigError, match="gains: expected a table"):
        load_scenario(write(tmp_path, 'gains = "designed"\n'))


def test_turbulence_and_one_minus_cosine_from_a_file(tmp_path):
    text = (
        "[[wind]]\ntype = 'dryden'\naltitude_m = 3.0\nwind_speed_20ft_m_s = 5.0\nseed = 4\n"
        "[[wind]]\ntype = 'one_minus_cosine'\nmagnitude_propeller_thrusts = 1.0\nduration_s = 2.0\nstart_s = 0.5\n"
    )
    scenario = load_scenario(write(tmp_path, text))
    dryden, gust = scenario.wind
    assert dryden.seed == 4 and dryden.wind_speed_20ft_m_s == 5.0
    assert gust.magnitude_n == pytest.approx(7.5e-6 * 630**2)
    with pytest.raises(ConfigError, match=r"wind\[0\]\.seed"):
        load_scenario(write(tmp_path, "[[wind]]\ntype = 'dryden'\nwind_speed_20ft_m_s = 5.0\nseed = 1.5\n"))


def test_a_vehicle_preset_by_name_and_with_changed_fields(tmp_path):
    """vehicle = "name" is the preset; a [vehicle] table with preset = "name" changes the fields it gives."""
    import dataclasses

    from quadawc.model.presets import preset

    assert load_scenario(write(tmp_path, 'vehicle = "crazyflie-2"\n')).vehicle == preset("crazyflie-2")
    paper_vehicle = load_scenario(write(tmp_path, 'vehicle = "paper"\n'))
    assert paper_vehicle == load_scenario(write(tmp_path, 'name = "scenario"\n'))
    changed = load_scenario(write(tmp_path, '[vehicle]\npreset = "x500"\nmass_kg = 2.5\nradius_m = 0.3\n')).vehicle
    assert changed == dataclasses.replace(preset("x500"), mass_kg=2.5, radius_m=0.3)
    # A gust given in propeller thrusts is the preset's propeller thrust.
    gust = load_scenario(write(tmp_path, 'vehicle = "crazyflie-2"\n[[wind]]\ntype = "rectangular_gust"\n'
                                         'magnitude_propeller_thrusts = 0.5\nstart_s = 1.0\nend_s = 2.0\n')).wind[0]
    assert gust.magnitude_n == pytest.approx(0.5 * 2.3e-08 * 2500**2)
    from quadawc.scenario.config import load_vehicle

    assert load_vehicle(write(tmp_path, 'vehicle = "hummingbird"\n')) == preset("hummingbird")


@pytest.mark.parametrize("text, fragment", [
    ('vehicle = "crazyflie"\n', "vehicle: unknown vehicle preset 'crazyflie'; expected one of paper, crazyflie-2, "
                                "hummingbird, x500"),
    ('[vehicle]\npreset = "nope"\nmass_kg = 1.0\n', "vehicle.preset: unknown vehicle preset 'nope'; expected one of "
                                                     "paper, crazyflie-2"),
    ('[vehicle]\npreset = 3\n', "vehicle.preset: unknown vehicle preset 3"),
    ('[vehicle]\npreset = "x500"\nmass = 1.0\n', "vehicle: unknown key 'mass'; expected one of preset, mass_kg"),
    ('[vehicle]\npreset = "x500"\nmass_kg = -1.0\n', "vehicle.mass_kg: must be a positive number, got -1.0"),
])
def test_a_bad_vehicle_preset_is_one_line_naming_the_field(tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as error:
        load_scenario(path)
    message = str(error.value)
    assert message.startswith(f"{path}: ") and fragment in message and "\n" not in message, message
