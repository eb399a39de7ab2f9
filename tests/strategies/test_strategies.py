import dataclasses

import numpy as np
import pytest

from quadawc import Scenario, Simulation, simulate, simulate_batch
from quadawc.strategies import STRATEGIES
from quadawc.strategies.dynamic import update
from quadawc.model.vehicle import Vehicle


def gentle():
    """A short, slow hop in which no propeller saturates."""
    base = Scenario(start_m=(0.0, 0.0, -2.0), destination_m=(0.6, 0.3, -2.1), simulation=Simulation(duration_s=10.0))
    return dataclasses.replace(base, guidance=dataclasses.replace(base.guidance, desired_speed_m_s=0.5,
                                                                  stopping_distance_m=0.5))


def test_every_strategy_reproduces_the_unsaturated_response_exactly():
    base = gentle()
    results = simulate_batch([dataclasses.replace(base, strategy=name) for name in STRATEGIES], log="full")
    reference = results[0]
    assert reference.metrics["max_commanded_propeller_speed_rad_s"] < 630.0  # nothing saturates
    assert reference.reached
    for name, r in zip(STRATEGIES, results):
        np.testing.assert_array_equal(r.data, reference.data, err_msg=name)
    # And the ideal actuator (Case 1), which applies the wrench itself rather than its
    # round trip through the mixer, flies the same flight up to rounding.
    ideal = simulate(dataclasses.replace(base, saturation=False), log="full")
    state = slice(1, 13)
    np.testing.assert_allclose(ideal.data[:, state], reference.data[:, state], rtol=1e-9, atol=1e-12)


def test_dynamic_awc_state_by_hand():
    # x_aw' = -Lambda x_aw - B Dz: constant Dz drives x_aw to -B Dz / Lambda, exponentially.
    vehicle = Vehicle().params()
    rates = np.array([5.0, 25.0, 25.0, 25.0])
    memory = (0.0, 0.0, 0.0, 0.0)
    commanded = np.array([12.0, 0.5, -0.4, 0.05])
    delivered = np.array([11.9, 0.3, -0.3, 0.05])
    h, steps = 1e-3, 300
    for _ in range(steps):
        memory = update(memory, tuple(commanded - delivered), rates, vehicle, 1.0, h)
    b = np.array([-1.0 / 1.01, 1 / 0.00585, 1 / 0.0054, 1 / 0.007])
    steady = -b * (commanded - delivered) / rates
    np.testing.assert_allclose(memory, steady * (1 - np.exp(-rates * h * steps)), rtol=1e-10, atol=1e-15)


def test_strategy_names_are_checked():
    with pytest.raises(ValueError, match="strategy: expected one of"):
        dataclasses.replace(gentle(), strategy="magic")
