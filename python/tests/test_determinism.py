"""The same seed and actions give bit-identical observations and rewards
from Env, parallel_env and VecEnv, and the native episode (the fingerprint
that core/tests/python_fingerprint.rs pins)."""

import numpy as np

import fmaac
from conftest import FINGERPRINT, Hasher, scenario_action

STEPS, SEED = 400, 11


def actions_at(t, n=5):
    return np.array([scenario_action(t, u) for u in range(n)], dtype=np.int64)


def test_env_matches_the_native_fingerprint():
    env = fmaac.Env(episode_len=STEPS)
    h = Hasher()
    h.put(env.reset(SEED))
    for t in range(STEPS):
        obs, rewards, done = env.step(actions_at(t))
        h.put(obs, rewards)
    assert done
    assert h.hexdigest() == FINGERPRINT["sha256"]
    m = env.metrics()
    assert m["movement"] == FINGERPRINT["movement"] and m["collisions"] == FINGERPRINT["collisions"]
    assert m["returns"].tolist() == FINGERPRINT["returns"]


def test_parallel_env_matches_the_native_fingerprint():
    env = fmaac.parallel_env(episode_len=STEPS)
    h = Hasher()
    obs, _ = env.reset(seed=SEED)
    h.put(np.stack([obs[a] for a in env.possible_agents]))
    for t in range(STEPS):
        obs, rewards, *_ = env.step({a: int(x) for a, x in zip(env.agents, actions_at(t))})
        h.put(np.stack([obs[a] for a in env.possible_agents]), np.array([rewards[a] for a in env.possible_agents], dtype=np.float32))
    assert h.hexdigest() == FINGERPRINT["sha256"]


def test_vec_env_matches_the_native_fingerprint_in_every_slot_it_plays():
    # Environment 1 of 3 from base seed 10 plays seed 11; the others get
    # other actions and must not disturb it, whatever the thread count.
    for threads in (1, 2):
        venv = fmaac.VecEnv(3, seed=SEED - 1, threads=threads, episode_len=STEPS)
        h = Hasher()
        obs = venv.reset()
        h.put(obs[1])
        rng = np.random.default_rng(threads)
        for t in range(STEPS):
            acts = rng.integers(0, 7, size=(3, 5))
            acts[1] = actions_at(t)
            obs, rewards, terminated, truncated, infos = venv.step(acts)
            h.put(obs[1], rewards[1])
        assert h.hexdigest() == FINGERPRINT["sha256"], f"{threads} threads"
        assert truncated.all() and not terminated.any()
        assert infos["_episode"].all()
        assert infos["episode"]["movement"][1] == FINGERPRINT["movement"]
        assert infos["episode"]["seed"].tolist() == [10, 11, 12]
