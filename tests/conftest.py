import matplotlib

matplotlib.use("Agg")

import os

import numpy as np
import pytest
from hypothesis import settings

# The suite draws the same hypothesis examples on every run (derandomize): a failure
# reproduces, and CI on a clean clone cannot fail on an example that no earlier run drew.
# HYPOTHESIS_PROFILE=explore draws new examples each run, to search further.
settings.register_profile("fixed", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))

from quadawc import Vehicle


@pytest.fixture
def vehicle():
    return Vehicle()


@pytest.fixture
def params(vehicle):
    return vehicle.params()


def hover_state(position=(0.0, 0.0, 0.0)):
    state = np.zeros(12)
    state[0:3] = position
    return state
