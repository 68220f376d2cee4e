"""VecEnv: shapes, in-place buffers, next-step autoreset, seeds, spaces."""

import numpy as np
import pytest

import fmaac


def test_shapes_spaces_and_buffers_written_in_place():
    venv = fmaac.VecEnv(4, num_agents=3, episode_len=50, threads=2)
    obs = venv.reset()
    assert obs.shape == (4, 3, venv.obs_dim) and obs.dtype == np.float32
    assert venv.single_observation_space.shape == (3, venv.obs_dim)
    assert venv.observation_space.shape == (4, 3, venv.obs_dim)
    assert venv.action_space.shape == (4, 3) and venv.single_action_space.shape == (3,)
    assert str(venv.metadata["autoreset_mode"]).lower().replace("_", "").endswith("nextstep")
    assert len(venv) == 4 and venv.threads == 2
    first = venv.step(np.zeros((4, 3), dtype=np.int64))
    second = venv.step(np.ones((4, 3), dtype=np.int32))
    for a, b in zip(first[:4], second[:4]):
        assert a is b, "the same preallocated arrays every call"
    assert venv.observation_space.contains(obs)
    assert first[1].shape == (4, 3) and first[2].shape == (4,) and first[3].dtype == np.bool_


def test_next_step_autoreset_plays_the_next_seed():
    e, steps = 2, 30
    venv = fmaac.VecEnv(e, seed=100, episode_len=steps)
    venv.reset()
    acts = np.full((e, 5), 5)
    for t in range(steps):
        obs, rewards, term, trunc, infos = venv.step(acts)
    assert trunc.all() and "episode" in infos
    last = obs.copy()
    # The next call resets: its action is ignored, the reward is 0, and
    # environment i starts episode 1 with seed 100 + i + E.
    obs, rewards, term, trunc, infos = venv.step(np.full((e, 5), 3))
    assert not trunc.any() and not rewards.any() and "episode" not in infos
    for i in range(e):
        np.testing.assert_array_equal(obs[i], fmaac.Env(episode_len=steps).reset(100 + i + e))
        assert not np.array_equal(obs[i], last[i])


def test_finished_episodes_report_the_metrics_of_a_replay():
    venv = fmaac.VecEnv(2, seed=7, episode_len=25)
    venv.reset()
    rng = np.random.default_rng(3)
    history = []
    for _ in range(25):
        acts = rng.integers(0, 7, size=(2, 5))
        history.append(acts)
        *_, infos = venv.step(acts)
    for i in range(2):
        env = fmaac.Env(episode_len=25)
        env.reset(7 + i)
        for acts in history:
            env.step(acts[i])
        m = env.metrics()
        for key in ("score", "small", "big", "movement", "collisions"):
            assert infos["episode"][key][i] == m[key], key


def test_reset_with_a_seed_restarts_the_sequence():
    venv = fmaac.VecEnv(2, seed=1, episode_len=10)
    a = venv.reset().copy()
    b = venv.reset(seed=1).copy()
    c = venv.reset(seed=2).copy()
    np.testing.assert_array_equal(a, b)
    # Environment 0 of base seed 2 plays seed 2, as environment 1 of base 1 did.
    np.testing.assert_array_equal(c[0], a[1])


def test_bad_construction_and_steps_are_clear_errors():
    with pytest.raises(ValueError, match="num_envs"):
        fmaac.VecEnv(0)
    with pytest.raises(ValueError, match="threads"):
        fmaac.VecEnv(2, threads=0)
    with pytest.raises(fmaac.ConfigError, match="num_agents"):
        fmaac.VecEnv(2, num_agents=0)
    venv = fmaac.VecEnv(2, num_agents=3)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 3), dtype=np.int64))
    venv.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        venv.step(np.zeros((3, 2), dtype=np.int64))
    with pytest.raises(ValueError, match="action 7 at env 1, UAV 2"):
        venv.step(np.array([[0, 0, 0], [0, 0, 7]]))
    with pytest.raises(ValueError, match="integers"):
        venv.step(np.zeros((2, 3)))
    # A refused step changes nothing: no environment moved.
    before = venv.reset().copy()
    with pytest.raises(ValueError):
        venv.step([[0, 0, 0], [0, 0, -1]])
    assert [m["steps"] for m in venv.metrics()] == [0, 0]
    np.testing.assert_array_equal(before, venv.reset())
