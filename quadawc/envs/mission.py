"""A Gymnasium environment: choose the static AWC's gains as the paper's mission is flown.

:class:`MissionEnv` flies the paper's Case 3 mission (:func:`quadawc.scenario.paper.paper`)
with the step-wise API (:class:`quadawc.sim.stepper.Flight`): each environment step holds
the agent's AWC gains for ``decision_steps`` control steps (20 steps of 1 ms: decisions at
50 Hz). Each episode draws its own rectangular gust (1 s to 3 s) and sensor noise seed from
the environment's random generator, so that ``reset(seed=s)`` replays an episode exactly.

Action
    ``Box(-1, 1, (2,))``: the AWC's thrust gain K_A = 10^(2 a_0) and attitude gain
    K_a = 10^(2 a_1) I (both in [0.01, 100]); the paper's gains are K_A = 1 (a_0 = 0),
    K_a = 7 I (a_1 = 0.4225).
Observation
    ``Box(-inf, inf, (17,))``, SI units: the position error to the destination (3, m, in I,
    destination minus position), the velocity (3, m/s, in I), the Z-Y-X Euler angles (3, rad),
    the body rates (3, rad/s), the four propeller speeds over w_max (4) and the fraction of
    the flight's duration flown (1).
Reward
    Per step, the metres of progress towards the destination minus 0.01 for each propeller
    at w_max at the end of the step; +10 on arrival, -10 on a collision, tip-over or
    divergence. An episode *terminates* on those, and is *truncated* at the mission's
    duration (15 s, 750 steps).

``gymnasium.make("quadawc/Mission-v0")`` once :mod:`quadawc.envs` is imported (or
``gymnasium.make("quadawc.envs:quadawc/Mission-v0")``); ``gymnasium.make_vec`` gives a
vector environment over many flights.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import numpy as np
from gymnasium import spaces

from quadawc.model.wind import RectangularGust
from quadawc.scenario.paper import PAPER_GUST_FRACTION, paper
from quadawc.scenario.scenario import Scenario
from quadawc.sim.layout import Termination
from quadawc.sim.stepper import Flight
from quadawc.validate import integer, number

__all__ = ["MissionEnv", "gains_of_action"]

#: Reward on arrival, and its opposite on a collision, tip-over or divergence.
END_REWARD = 10.0
#: Reward per propeller at its speed limit at the end of a step.
SATURATION_PENALTY = 0.01


def gains_of_action(action) -> tuple[float, float]:
    """The AWC's (K_A, K_a) of an action in [-1, 1]^2: 10^(2 a), clipped to the action box."""
    a = np.clip(np.asarray(action, dtype=float).reshape(2), -1.0, 1.0)
    return float(10.0 ** (2.0 * a[0])), float(10.0 ** (2.0 * a[1]))


class MissionEnv(gymnasium.Env):
    """The paper's Case 3 mission under a random gust, with the static AWC's gains as the action.

    Parameters
    ----------
    scenario : Scenario, optional
        The mission (default: ``paper(3)``); its first wind model is replaced by each episode's gust.
    decision_steps : int
        Control steps an action is held for.
    gust_range : (low, high)
        The gust's magnitude as a multiple of one propeller's maximum thrust, drawn uniformly
        (default: 0 to the paper's 0.6719); its direction is uniform in the horizontal plane.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | None = None, decision_steps: int = 20,
                 gust_range: tuple[float, float] = (0.0, PAPER_GUST_FRACTION)):
        self.base = paper(3) if scenario is None else scenario
        if not isinstance(self.base, Scenario):
            raise TypeError(f"scenario: expected a Scenario, got {type(self.base).__name__}")
        self.decision_steps = integer("decision_steps", decision_steps, minimum=1)
        low, high = (number(f"gust_range[{i}]", v, minimum=0.0) for i, v in enumerate(gust_range))
        if low > high:
            raise ValueError(f"gust_range: expected low <= high, got {list(gust_range)}")
        self.gust_range = (low, high)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(17,), dtype=np.float64)
        self.flight: Flight | None = None
        self._distance = 0.0

    def _episode(self) -> Scenario:
        """This episode's scenario: the base with a gust and a sensor seed drawn from ``np_random``."""
        rng = self.np_random
        azimuth = rng.uniform(0.0, 2.0 * math.pi)
        magnitude = rng.uniform(*self.gust_range) * self.base.vehicle.max_propeller_thrust_n
        gust = RectangularGust(magnitude_n=float(magnitude), direction=(math.cos(azimuth), math.sin(azimuth), 0.0),
                               start_s=1.0, end_s=3.0)
        sensor = dataclasses.replace(self.base.sensor, seed=int(rng.integers(0, 2**31 - 1)))
        return dataclasses.replace(self.base, wind=(gust, *self.base.wind[1:]), sensor=sensor)

    def _observation(self) -> np.ndarray:
        state = self.flight.state
        destination = np.asarray(self.flight.scenario.destination_m)
        speeds = self.flight.propeller_speeds_rad_s / self.flight.scenario.vehicle.max_propeller_speed_rad_s
        flown = self.flight.time_s / self.flight.scenario.simulation.duration_s
        return np.concatenate([destination - state[0:3], state[3:12], speeds, [flown]])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.flight = Flight(self._episode(), log="summary")
        self._distance = float(np.linalg.norm(np.asarray(self.flight.scenario.destination_m) - self.flight.state[0:3]))
        return self._observation(), {}

    def step(self, action):
        if self.flight is None:
            raise RuntimeError("step() before reset()")
        k_A, k_a = gains_of_action(action)
        self.flight.set_gains(dataclasses.replace(self.flight.scenario.gains, k_A=k_A, k_a=(k_a, k_a, k_a)))
        self.flight.advance(self.decision_steps)
        observation = self._observation()
        distance = float(np.linalg.norm(observation[0:3]))
        at_limit = int(np.count_nonzero(observation[12:16] >= 1.0 - 1e-12))
        reward = (self._distance - distance) - SATURATION_PENALTY * at_limit
        self._distance = distance
        ended = self.flight.termination
        terminated = ended is not None and ended is not Termination.TIMED_OUT
        truncated = ended is Termination.TIMED_OUT
        if ended is Termination.REACHED:
            reward += END_REWARD
        elif terminated:
            reward -= END_REWARD
        info = {"termination": ended.label if ended is not None else None, "k_A": k_A, "k_a": k_a}
        return observation, float(reward), terminated, truncated, info
