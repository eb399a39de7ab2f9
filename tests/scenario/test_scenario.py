"""Scenarios (quadawc.scenario.scenario, quadawc.scenario.paper): validation, derived values, the paper's cases."""

import dataclasses

import pytest

from quadawc import Cylinder, Gains, Guidance, Scenario, Simulation, Vehicle
from quadawc.scenario.scenario import PAPER_CASES
from quadawc.scenario.paper import PAPER_LAYOUTS, PAPER_PATH_LENGTHS_M, paper


def test_the_papers_cases_and_their_settings():
    assert [paper(c).case for c in (1, 2, 3)] == [1, 2, 3]
    assert [(c.saturation, c.strategy, c.name) for c in PAPER_CASES.values()] == [
        (False, "paper-static", "no saturation"), (True, "clip", "saturation, no AWC"),
        (True, "paper-static", "saturation with AWC")]
    assert (paper(1).saturation, paper(2).strategy, paper(3).strategy) == (False, "clip", "paper-static")
    assert (paper(3).awc_deadzone, paper(3).awc_loop, paper(3).awc_box_limits) == ("box", "exact", None)
    s = paper(3)
    assert (s.start_m, s.destination_m) == ((-0.2, 2.0, 3.0), (4.0, 0.0, 1.1))
    assert (s.gains.k_a, s.gains.k_A, s.gains.k_w) == ((7.0, 7.0, 7.0), 1.0, 0.9019)
    # The gust: 0.6719 k w_max^2 along +j from 1 s to 3 s, about 2.0 N.
    gust = s.wind[0]
    assert gust.magnitude_n == pytest.approx(0.6719 * 7.5e-6 * 630**2) == pytest.approx(2.0, abs=0.01)
    assert (gust.direction, gust.start_s, gust.end_s) == ((0.0, 1.0, 0.0), 1.0, 3.0)
    assert PAPER_PATH_LENGTHS_M == {1: 6.5729, 2: 14.9379, 3: 7.9182}
    assert set(PAPER_LAYOUTS) == {"default", "single-pillar", "wall", "staggered", "sphere-and-pillar"}
    assert dataclasses.replace(paper(3), strategy="px4").case is None
    with pytest.raises(ValueError, match="case: expected 1, 2 or 3, got 4"):
        paper(4)
    with pytest.raises(ValueError, match="layout: expected one of default"):
        paper(3, layout="forest")


def test_the_hover_speed_is_the_papers():
    # sqrt(m g / 4 k) = sqrt(1.01 * 9.81 / 3e-5) = 574.69 rad/s (Section 4: 574.7 rad/s).
    assert Vehicle().hover_propeller_speed_rad_s == pytest.approx(574.69, abs=0.01)


def test_gains_take_scalars_and_refuse_what_is_not_a_gain():
    g = Gains(k_a=3.0, k_omega=0.5)
    assert g.k_a == (3.0, 3.0, 3.0)
    assert g.k_omega == ((0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 0.5))
    for kwargs, message in (({"k_A": -1.0}, "k_A: must be a number >= 0"), ({"k_a": (1.0, -1.0, 1.0)}, "k_a: must be >= 0"),
                            ({"k_w": 0.0}, "k_w: must be a positive number"),
                            ({"k_omega": [[1, 2], [3, 4]]}, "k_omega: expected a number, 3 numbers or a 3x3 matrix"),
                            ({"dynamic_awc_rates": (1.0, 0.0, 1.0, 1.0)}, "dynamic_awc_rates: must all be positive")):
        with pytest.raises(ValueError, match=message.replace("[", "\\[")):
            Gains(**kwargs)


def test_guidance_and_simulation_checks():
    with pytest.raises(ValueError, match="outer_semi_axes_m: each must exceed the inner one"):
        Guidance(outer_semi_axes_m=(0.5, 1.15, 0.85))
    with pytest.raises(ValueError, match="filter_poles: must all be negative"):
        Guidance(filter_poles=(-10.0, -10.0, 1.0, -10.0))
    with pytest.raises(ValueError, match="integration_substeps: must be an integer >= 1, got 0"):
        Simulation(integration_substeps=0)
    sim = Simulation(control_rate_hz=1000.0)
    assert sim.control_step_s == 0.001
    assert sim.steps_per(20.0, "sensor.rate_hz") == 50
    with pytest.raises(ValueError, match="sensor.rate_hz: 30.0 Hz does not divide the control rate 1000.0 Hz"):
        sim.steps_per(30.0, "sensor.rate_hz")


def test_a_scenario_refuses_a_start_inside_an_obstacle_and_unknown_strategies():
    pillar = Cylinder((1.0, 0.0), 0.3, (-5.0, 5.0))
    with pytest.raises(ValueError, match=r"start_m: \[1.0, 0.0, 0.0\] lies inside obstacle 0 \(cylinder\)"):
        Scenario(start_m=(1.0, 0.0, 0.0), destination_m=(5.0, 0.0, 0.0), obstacles=(pillar,))
    # Within the vehicle's radius (0.2 m) of the surface counts too.
    with pytest.raises(ValueError, match="destination_m: .* within the vehicle radius 0.2 m"):
        Scenario(start_m=(-2.0, 0.0, 0.0), destination_m=(1.45, 0.0, 0.0), obstacles=(pillar,))
    with pytest.raises(ValueError, match="strategy: expected one of clip, paper-static"):
        Scenario(strategy="airmode")
    with pytest.raises(ValueError, match="saturation: expected true or false"):
        Scenario(saturation=1)
    with pytest.raises(ValueError, match="guidance.rate_hz: 300.0 Hz does not divide"):
        Scenario(guidance=Guidance(rate_hz=300.0))
