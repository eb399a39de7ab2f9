"""The Gymnasium environment: Gymnasium's own checker, seeding, the reward's parts and a vector environment."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadawc.envs  # noqa: F401 -- registers quadawc/Mission-v0
from quadawc.envs.mission import END_REWARD, SATURATION_PENALTY, MissionEnv, gains_of_action
from quadawc.scenario.paper import paper


def short(**options):
    return MissionEnv(paper(3, duration_s=1.5), **options)


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value is:UserWarning")
def test_gymnasiums_checker_passes():
    check_env(short(), skip_render_check=True)


def test_the_registered_id_makes_the_environment():
    env = gymnasium.make("quadawc/Mission-v0", scenario=paper(3, duration_s=0.2))
    observation, info = env.reset(seed=1)
    assert observation.shape == (17,) and env.unwrapped.decision_steps == 20


def test_the_same_seed_replays_the_same_episode():
    def episode(seed):
        env = short()
        observation, _ = env.reset(seed=seed)
        rewards, observations = [], [observation]
        for _ in range(30):
            observation, reward, terminated, truncated, _ = env.step(np.array([0.0, 0.4225]))
            rewards.append(reward)
            observations.append(observation)
            if terminated or truncated:
                break
        return np.array(rewards), np.array(observations), env.flight.scenario.wind[0]

    a, b, c = episode(3), episode(3), episode(4)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2] and a[2] != c[2]  # another seed, another gust


def test_the_actions_are_the_awc_gains_and_the_observation_is_the_state():
    assert gains_of_action([0.0, 0.0]) == (1.0, 1.0)
    assert gains_of_action([-1.0, 1.0]) == pytest.approx((0.01, 100.0))
    assert gains_of_action([5.0, -5.0]) == pytest.approx((100.0, 0.01))  # clipped to the box
    env = short()
    observation, _ = env.reset(seed=0)
    scenario = env.flight.scenario
    np.testing.assert_allclose(observation[0:3], np.subtract(scenario.destination_m, scenario.start_m))
    np.testing.assert_array_equal(observation[3:12], 0.0)  # at rest, level
    hover = scenario.vehicle.hover_propeller_speed_rad_s / scenario.vehicle.max_propeller_speed_rad_s
    np.testing.assert_allclose(observation[12:16], hover, rtol=1e-12)
    _, _, _, _, info = env.step(np.array([0.5, -0.5]))
    assert env.flight.scenario.gains.k_A == pytest.approx(10.0)
    assert env.flight.scenario.gains.k_a == pytest.approx((0.1, 0.1, 0.1))
    assert info["k_A"] == pytest.approx(10.0) and env.flight.step == 20


def test_progress_is_the_reward_and_the_end_is_paid():
    env = MissionEnv(paper(1, duration_s=15.0), decision_steps=100, gust_range=(0.0, 0.0))
    observation, _ = env.reset(seed=0)
    start = float(np.linalg.norm(observation[0:3]))
    total, terminated, truncated, at_limit = 0.0, False, False, 0
    while not (terminated or truncated):
        observation, reward, terminated, truncated, info = env.step(np.zeros(2))
        total += reward
        at_limit += int(np.count_nonzero(observation[12:16] >= 1.0))
    # Case 1 arrives: the rewards add up to the distance closed, plus the arrival's, less the
    # penalty of each propeller seen at (in Case 1, above: nothing clips it) its limit.
    assert terminated and not truncated and info["termination"] == "reached"
    assert at_limit > 0
    expected = start - float(np.linalg.norm(observation[0:3])) + END_REWARD - SATURATION_PENALTY * at_limit
    assert total == pytest.approx(expected, abs=1e-9)


def test_the_mission_ends_in_truncation_at_its_duration():
    env = short(decision_steps=25)
    env.reset(seed=2)
    steps, truncated, terminated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        steps += 1
    # The kernel times out at step 1500 (t = 1.5 s), the 1501st control step it flies.
    assert truncated and not terminated and steps == math.ceil(1501 / 25)


def test_a_vector_environment_over_many_flights():
    envs = gymnasium.make_vec("quadawc/Mission-v0", num_envs=3, vectorization_mode="sync",
                              scenario=paper(3, duration_s=0.5))
    observations, _ = envs.reset(seed=7)
    assert observations.shape == (3, 17)
    assert len({env.unwrapped.flight.scenario.wind[0].direction for env in envs.envs}) == 3  # a gust each
    observations, rewards, terminated, truncated, _ = envs.step(np.zeros((3, 2)))
    assert observations.shape == (3, 17) and rewards.shape == (3,)
    envs.close()


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="decision_steps"):
        MissionEnv(decision_steps=0)
    with pytest.raises(ValueError, match="gust_range"):
        MissionEnv(gust_range=(2.0, 1.0))
    with pytest.raises(TypeError, match="scenario"):
        MissionEnv(scenario="paper")
    with pytest.raises(RuntimeError, match="reset"):
        MissionEnv().step(np.zeros(2))
