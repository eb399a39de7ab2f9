"""PX4's cascade as the closed loop's controller (controller = "px4"): freezing, pieces, every strategy."""

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from quadawc import RectangularGust, Termination, simulate, simulate_batch
from quadawc.scenario.config import ConfigError, scenario_from_dict
from quadawc.scenario.paper import paper
from quadawc.scenario.scenario import ControllerOptions, Scenario
from quadawc.sim.controllers import PaperController, Px4Controller
from quadawc.sim.layout import COLUMNS, C_CONTROLLER
from quadawc.sim.pack import pack
from quadawc.sim.stepper import Flight
from quadawc.strategies import STRATEGIES

FROZEN = ["px4_rate_frozen_x", "px4_rate_frozen_y", "px4_rate_frozen_z"]
INTEGRAL = ["px4_rate_integral_x", "px4_rate_integral_y", "px4_rate_integral_z"]
#: Every column but the desired angles' and rates' derivatives, which PX4 does not compute (NaN).
FINITE = [i for i, name in enumerate(COLUMNS) if not name.endswith("_dot") or not name.startswith(("phi_d", "theta_d",
                                                                                                     "psi_d", "omega_d"))]


def _harder(strategy="clip", freeze=True, duration_s=15.0):
    """The paper's mission under twice its gust (4 N along +j, 1 s to 3 s), flown by PX4's cascade.

    The paper's own gust (2 N) saturates the propellers (PX4's vertical anti-windup acts) but
    leaves PX4's rate loop unsaturated with PX4's allocator; with plain clipping the torques
    are lost at full thrust, and the rate integrators' saturation flags are set.
    """
    base = paper(3, duration_s=duration_s)
    return dataclasses.replace(base, controller="px4", strategy=strategy,
                               wind=(RectangularGust(4.0, (0.0, 1.0, 0.0), 1.0, 3.0),),
                               controller_options=ControllerOptions(saturation_freeze=freeze))


def test_the_paper_controller_is_the_default_and_logs_zeros_in_the_px4_columns():
    scenario = paper(3, duration_s=0.5)
    assert scenario.controller == "paper"
    assert isinstance(pack(scenario)[-2].controller, PaperController)
    assert isinstance(pack(dataclasses.replace(scenario, controller="px4"))[-2].controller, Px4Controller)
    assert COLUMNS[C_CONTROLLER:] == (*FROZEN, "px4_vertical_frozen", *INTEGRAL)
    result = simulate(scenario, log="full")
    assert np.all(result.data[:, C_CONTROLLER:] == 0.0)


def test_the_rate_integrators_freeze_while_saturated_and_wind_up_less():
    frozen, free = simulate_batch([_harder(freeze=True), _harder(freeze=False)], log="full")
    # Frozen steps, logged, and only where the last step's torque was not delivered (clip: the
    # command is the nominal wrench, so dz = nominal - delivered is PX4's unallocated wrench).
    flags = frozen.to_dataframe()[FROZEN].to_numpy()
    assert flags[(frozen.column("time") >= 1.0) & (frozen.column("time") < 3.0)].sum() > 1000
    unallocated = frozen.to_dataframe()[["dz_tau1", "dz_tau2", "dz_tau3"]].to_numpy()
    integral = frozen.to_dataframe()[INTEGRAL].to_numpy()
    for axis in range(3):
        rows = np.flatnonzero(flags[1:, axis]) + 1
        assert rows.size > 0
        assert np.all(unallocated[rows - 1, axis] != 0.0)
        # A positive flag lets the integral only decrease, a negative one only increase.
        up = rows[unallocated[rows - 1, axis] > 0]
        down = rows[unallocated[rows - 1, axis] < 0]
        assert np.all(integral[up, axis] <= integral[up - 1, axis])
        assert np.all(integral[down, axis] >= integral[down - 1, axis])
    assert np.all(free.to_dataframe()[FROZEN].to_numpy() == 0.0)
    # Less windup: smaller integrators, a smaller rate overshoot once the gust is over, an earlier arrival.
    assert np.all(np.abs(integral).max(axis=0) < np.abs(free.to_dataframe()[INTEGRAL].to_numpy()).max(axis=0))

    def overshoot(result):
        after = (result.column("time") >= 3.0) & (result.column("time") < 5.0)
        error = [np.abs(result.column(f"omega{i}") - result.column(f"omega_d{i}"))[after].max() for i in (1, 2, 3)]
        return np.degrees(max(error))

    assert overshoot(frozen) < 0.8 * overshoot(free)
    assert frozen.termination is Termination.REACHED
    assert frozen.duration_s < free.duration_s


@pytest.mark.parametrize("strategy", ["clip", "px4"])
def test_a_px4_flight_in_pieces_equals_the_flight_at_once(strategy):
    scenario = _harder(strategy, duration_s=4.0)
    whole = simulate(scenario, log="full")
    flight = Flight(scenario, log="full")
    index = 0
    while not flight.advance([1, 7, 300][index % 3]):
        index += 1
    pieces = flight.result()
    assert pieces.termination is whole.termination
    np.testing.assert_array_equal(pieces.data, whole.data)
    assert pieces.metrics == whole.metrics
    if strategy == "clip":
        assert whole.to_dataframe()[FROZEN].to_numpy().sum() > 0  # the carried flags were exercised


def test_the_cascade_flies_with_every_strategy_and_without_saturation():
    base = dataclasses.replace(paper(3, duration_s=1.0), controller="px4")
    scenarios = [dataclasses.replace(base, strategy=name) for name in STRATEGIES]
    scenarios.append(dataclasses.replace(base, saturation=False))
    for scenario, result in zip(scenarios, simulate_batch(scenarios, log="full")):
        assert result.termination is Termination.TIMED_OUT, scenario.strategy
        assert np.all(np.isfinite(result.data[:, FINITE])), scenario.strategy
        # The nominal wrench is PX4's: in T_beta, tau_beta, with T_c and tau_c zero.
        assert np.all(result.column("T_c") == 0.0) and np.all(result.column("tau_c1") == 0.0)
    # Without saturation nothing is unallocated: no flag is ever set.
    assert np.all(result.to_dataframe()[FROZEN].to_numpy() == 0.0)


def test_the_cascade_flies_the_papers_mission_with_pxs_allocator():
    result = simulate(dataclasses.replace(paper(3), controller="px4", strategy="px4"), log="summary")
    assert result.termination is Termination.REACHED


def test_a_scenario_file_chooses_the_controller_and_its_options():
    s = scenario_from_dict({"case": 3, "controller": "px4", "controller_options": {"saturation_freeze": False}})
    assert (s.controller, s.controller_options) == ("px4", ControllerOptions(False, True))
    with pytest.raises(ConfigError, match="controller: expected one of paper, px4, got 'betaflight'"):
        scenario_from_dict({"controller": "betaflight"})
    with pytest.raises(ConfigError, match="controller_options: unknown key 'freeze'"):
        scenario_from_dict({"controller_options": {"freeze": True}})
    with pytest.raises(ValueError, match="saturation_freeze: expected true or false"):
        ControllerOptions(saturation_freeze=1)
    with pytest.raises(ValueError, match="controller_options: expected a ControllerOptions"):
        Scenario(controller_options={"saturation_freeze": False})


PURE_PYTHON = """
import dataclasses, json, sys
import quadawc
from quadawc.scenario.paper import paper
s = dataclasses.replace(paper(3, duration_s=0.1), controller="px4", strategy=sys.argv[1])
json.dump(quadawc.simulate(s, log="full").data.tolist(), sys.stdout)
"""


@pytest.mark.parametrize("strategy", ["clip", "px4"])
def test_pure_python_execution_of_the_cascade_agrees_with_the_compiled_kernel(strategy):
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", PURE_PYTHON, strategy], env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    compiled = simulate(dataclasses.replace(paper(3, duration_s=0.1), controller="px4", strategy=strategy),
                        log="full").data
    np.testing.assert_allclose(np.array(json.loads(proc.stdout), dtype=float), compiled, rtol=1e-9,
                               atol=1e-9)
