"""The PettingZoo ParallelEnv: the API tests, spaces, truncation, metrics, render."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import fmaac


def test_pettingzoo_api_and_seed_tests_pass():
    parallel_api_test(fmaac.parallel_env(episode_len=150), num_cycles=400)
    parallel_seed_test(lambda: fmaac.parallel_env(num_agents=3, episode_len=150))


def test_spaces_are_the_same_objects_and_hold_every_observation():
    env = fmaac.parallel_env(num_agents=4, num_buildings=6, obs_scaling="scaled", episode_len=300)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2", "uav_3"]
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
        assert env.action_space(a).n == 7
        assert env.observation_space(a).shape == (27 + 9 + 7 * 3 + 20,)
        assert env.observation_space(a).dtype == np.float32
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    while env.agents:
        for a, o in obs.items():
            assert o.dtype == np.float32
            assert env.observation_space(a).contains(o), a
        obs, *_ = env.step({a: int(rng.integers(7)) for a in env.agents})
    assert env.state_space.contains(env.state())


def test_the_time_limit_truncates_every_agent_with_the_metrics():
    env = fmaac.parallel_env(episode_len=40)
    env.reset(seed=1)
    for t in range(40):
        obs, rewards, term, trunc, infos = env.step({a: 1 for a in env.agents})
        assert not any(term.values())
        if t < 39:
            assert not any(trunc.values()) and all(i == {} for i in infos.values())
    assert all(trunc.values()) and env.agents == []
    m = infos["uav_0"]["episode"]
    assert m["steps"] == 40 and m["movement"] > 0
    for key in ("score", "small", "big", "movement", "collisions", "score_per_1000m"):
        assert key in m
    assert m["movement"] == env.env.metrics()["movement"]
    # Each agent's own return and the length, as Gymnasium and SB3 name them.
    returns = env.env.metrics()["returns"]
    assert [infos[f"uav_{i}"]["episode"]["r"] for i in range(len(returns))] == returns.tolist()
    assert m["l"] == 40
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_reset_seeds_a_sequence_of_episodes():
    a, b = fmaac.parallel_env(episode_len=20), fmaac.parallel_env(episode_len=20)
    first = [a.reset(seed=5)[0]["uav_0"].copy(), a.reset()[0]["uav_0"].copy()]
    second = [b.reset(seed=5)[0]["uav_0"].copy(), b.reset()[0]["uav_0"].copy()]
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0], first[1])


def test_rgb_array_render_draws_the_scene():
    env = fmaac.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    picture = env.render()
    assert picture.dtype == np.uint8 and picture.ndim == 3 and picture.shape[2] == 3
    assert picture.shape[0] == picture.shape[1] == (13 + 3) * 32
    colours = {tuple(c) for c in picture.reshape(-1, 3)[::7]}
    assert (84, 88, 100) in colours, "buildings"
    assert (220, 60, 60) in colours, "the first UAV"
    assert (52, 120, 214) in colours and (226, 128, 32) in colours, "small and big cargo or hubs"
    with pytest.warns(UserWarning, match="render_mode"):
        assert fmaac.parallel_env().render() is None
    with pytest.raises(ValueError, match="render_mode"):
        fmaac.parallel_env(render_mode="human")
