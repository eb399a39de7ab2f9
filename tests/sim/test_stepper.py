"""The step-wise API: a flight advanced in pieces equals the same flight flown at once, bit for bit."""

import dataclasses

import numpy as np
import pytest

from quadawc import ConstantWind, DrydenTurbulence, Simulation, Termination, simulate
from quadawc.scenario.paper import paper
from quadawc.sim.stepper import Flight


def _fly_in_pieces(scenario, pieces, log="full"):
    flight = Flight(scenario, log=log)
    index = 0
    while not flight.advance(pieces[index % len(pieces)]):
        index += 1
    return flight


def _assert_same(a, b):
    assert a.termination is b.termination
    np.testing.assert_array_equal(a.data, b.data)
    assert a.metrics == b.metrics
    assert (a.duration_s, a.path_length_m) == (b.duration_s, b.path_length_m)


@pytest.mark.parametrize("strategy", ["clip", "paper-static", "px4", "dynamic"])
def test_a_flight_in_pieces_equals_the_flight_at_once(strategy):
    # Pieces of 1, 7 and 300 steps cross the sensor's and the guidance's periods and the wind's
    # 256-step tabulation blocks at every phase; the gust (1 s to 3 s) saturates the propellers.
    scenario = dataclasses.replace(paper(3, duration_s=4.0), strategy=strategy)
    whole = simulate(scenario, log="full")
    flight = _fly_in_pieces(scenario, [1, 7, 300])
    _assert_same(flight.result(), whole)
    assert flight.termination is whole.termination and flight.done


def test_pieces_equal_the_whole_with_sampled_turbulence_and_decimated_logs():
    scenario = dataclasses.replace(paper(2, duration_s=3.0),
                                   wind=(DrydenTurbulence(wind_speed_20ft_m_s=8.0, seed=4),))
    for log in (5, "summary"):
        _assert_same(_fly_in_pieces(scenario, [13, 256, 3], log=log).result(), simulate(scenario, log=log))


def test_a_flight_reports_its_state_while_it_flies():
    flight = Flight(paper(1, duration_s=2.0), log="full")
    assert flight.step == 0 and not flight.done and flight.termination is None
    np.testing.assert_array_equal(flight.state[0:3], paper(1).start_m)
    assert flight.advance(250) is False
    assert flight.step == 250 and flight.time_s == pytest.approx(0.25)
    partial = flight.result()
    assert partial.termination is None and partial.data.shape[0] == 250
    # The row of step 249 is the state the flight had then; the state now is one step later.
    whole = simulate(paper(1, duration_s=2.0), log="full")
    np.testing.assert_array_equal(partial.data, whole.data[:250])
    assert flight.advance(0) is False and flight.step == 250
    with pytest.raises(ValueError, match="steps: must be an integer >= 0"):
        flight.advance(-1)


def test_a_destination_changed_midway_is_flown_to():
    # Half a second towards the paper's destination, then back to the start, which is reached.
    scenario = paper(1, duration_s=12.0)
    flight = Flight(scenario, log="summary")
    flight.advance(500)
    flight.set_destination(scenario.start_m)
    flight.advance(10**9)
    assert flight.termination is Termination.REACHED
    assert np.linalg.norm(flight.state[0:3] - np.array(scenario.start_m)) <= scenario.simulation.goal_tolerance_m
    with pytest.raises(ValueError, match="destination_m"):
        flight.set_destination((0.0, 1.0))


def test_wind_set_midway_acts_from_the_next_step_only():
    # A constant 3 N push along +i from step 400 on: the first 400 rows equal the calm flight's,
    # and the flight drifts towards +i relative to it.
    scenario = paper(1, duration_s=1.0)
    calm = simulate(scenario, log="full")
    flight = Flight(scenario, log="full")
    flight.advance(400)
    flight.set_wind([ConstantWind(force_n=(3.0, 0.0, 0.0))])
    flight.advance(10**9)
    pushed = flight.result()
    np.testing.assert_array_equal(pushed.data[:400], calm.data[:400])
    # Step 400 starts from the same state, and is the first to feel the wind (logged with it).
    x, wind_x = pushed.columns.index("x"), pushed.columns.index("wind_x")
    np.testing.assert_array_equal(pushed.data[400, x:x + 3], calm.data[400, x:x + 3])
    assert (calm.data[400, wind_x], pushed.data[400, wind_x]) == (0.0, 3.0)
    assert pushed.data[-1, x] - calm.data[-1, x] > 0.01


def test_gains_changed_between_calls_equal_a_flight_with_those_gains_from_the_start():
    scenario = paper(3, duration_s=3.0)
    other = dataclasses.replace(scenario.gains, k_A=3.0, k_a=(2.0, 2.0, 2.0))
    flight = Flight(scenario, log="full")
    flight.set_gains(other)
    flight.advance(10**9)
    _assert_same(flight.result(), simulate(dataclasses.replace(scenario, gains=other), log="full"))
    with pytest.raises(TypeError, match="gains: expected a Gains"):
        flight.set_gains({"k_A": 1.0})


def test_a_stepped_flight_takes_a_scenario():
    with pytest.raises(TypeError, match="scenario: expected a Scenario"):
        Flight("paper")
    with pytest.raises(ValueError, match="log"):
        Flight(paper(1), log=0)
    assert Flight(dataclasses.replace(paper(1), simulation=Simulation(duration_s=0.01))).advance(10**6)
