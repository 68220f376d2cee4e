"""Policies from Python: a trained file gives the same episode as
`trainer eval`, the planner too, and batches act like their parts."""

import json

import numpy as np
import pytest

import fmaac
from conftest import BUNDLED


def play(policy, config, seed):
    """One greedy episode, holding the actions for the policy's decision
    period as trainer eval does; returns the metrics."""
    env = fmaac.Env(config)
    obs = env.reset(seed)
    k = policy.decision_period
    for t in range(env.episode_len):
        if t % k == 0:
            actions = policy.act(obs)
        obs, _, _ = env.step(actions)
    return env.metrics()


@pytest.mark.parametrize("name", ["fmaac", "maac", "heuristic"])
def test_a_policy_plays_the_episode_trainer_eval_plays(trainer, name):
    steps, seed = 400, 3
    if name == "heuristic":
        policy, arg = fmaac.PlannerPolicy(), "planner"
        config = {"episode_len": steps}
    else:
        path = BUNDLED / f"{name}.safetensors"
        policy, arg = fmaac.Policy.load(path), str(path)
        config = policy.env_config(episode_len=steps)
    report = json.loads(trainer("eval", "--policy", arg, "--episodes", "2", "--steps", str(steps), "--seed", str(seed), "--json"))
    for i, native in enumerate(report["per_episode"]):
        assert native["seed"] == seed + i
        m = play(policy, config, seed + i)
        assert (m["small"], m["big"], m["collisions"]) == (native["small"], native["big"], native["collisions"])
        assert m["movement"] == native["movement"], "every action the same, to the last bit of the path"


def test_bundled_files_describe_themselves():
    policy = fmaac.Policy.load(BUNDLED / "fmaac.safetensors")
    assert policy.algorithm == "fmaac" and policy.num_actors >= 1 and policy.decision_period >= 1
    meta = policy.meta
    assert meta["layout"]["radar_slots"] * 7 + 56 == policy.obs_dim
    cfg = policy.env_config(num_agents=8)
    assert cfg["num_agents"] == 8 and cfg["radar_slots"] == meta["layout"]["radar_slots"]
    assert fmaac.Env(cfg).obs_dim == policy.obs_dim
    assert "fmaac" in repr(policy)


def test_batches_act_like_their_environments():
    policy = fmaac.Policy.load(BUNDLED / "maac.safetensors")
    venv = fmaac.VecEnv(6, policy.env_config(num_agents=5), seed=4)
    obs = venv.reset()
    for _ in range(30):
        obs, *_ = venv.step(policy.act(obs))
    probs = policy.probs(obs)
    assert probs.shape == (6, 5, 7) and probs.dtype == np.float32
    np.testing.assert_allclose(probs.sum(-1), 1.0, rtol=1e-5)
    greedy = policy.act(obs)
    assert greedy.shape == (6, 5) and greedy.dtype == np.int64
    np.testing.assert_array_equal(greedy, probs.argmax(-1))
    for i in range(6):
        np.testing.assert_array_equal(policy.act(obs[i]), greedy[i])
    two_axes = policy.act(obs.reshape(2, 3, 5, -1))
    np.testing.assert_array_equal(two_axes.reshape(6, 5), greedy)
    # Sampling follows the seed.
    a = fmaac.Policy.load(BUNDLED / "maac.safetensors", seed=9).act(obs, greedy=False)
    b = fmaac.Policy.load(BUNDLED / "maac.safetensors", seed=9).act(obs, greedy=False)
    np.testing.assert_array_equal(a, b)


def test_planner_and_random_play():
    env = fmaac.Env(episode_len=1500)
    planner = fmaac.PlannerPolicy(env.config)
    obs = env.reset(0)
    while not env.done:
        obs, _, _ = env.step(planner.act(obs))
    assert env.metrics()["score"] > 10, "the planner delivers"
    rnd = fmaac.RandomPolicy(seed=1)
    p = rnd.probs(np.zeros((2, 5, env.obs_dim), dtype=np.float32))
    np.testing.assert_allclose(p, 1 / 7)
    acts = rnd.act(np.zeros((200, 5, env.obs_dim), dtype=np.float32))
    assert set(np.unique(acts)) == set(range(7))


def test_the_module_is_built_for_any_x86_64():
    info = fmaac.build_info()
    if info["target_arch"] == "x86_64":
        assert not info["avx2"] and not info["fma"], "the extension must not assume AVX2 or FMA"


def test_the_planner_keeps_its_older_name():
    assert fmaac.HeuristicPolicy is fmaac.PlannerPolicy
