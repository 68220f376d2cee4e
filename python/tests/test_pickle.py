"""Pickling and copying by value: Env, VecEnv and the PettingZoo env continue
bit for bit after pickle, copy.copy, copy.deepcopy and a trip through a
worker process; bad bytes raise SnapshotError."""

import copy
import multiprocessing
import pickle

import numpy as np
import pytest

import fmaac


def actions(rng, shape):
    return rng.integers(0, fmaac.NUM_ACTIONS, size=shape)


def play_env(env, seed, steps):
    """(observations, rewards, events, metrics) of `steps` random steps."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        if env.done:
            break
        obs, rewards, _ = env.step(actions(rng, env.num_agents))
        out.append((obs.tobytes(), rewards.tobytes(), repr(env.events())))
    metrics = {k: v.tobytes() if isinstance(v, np.ndarray) else v for k, v in env.metrics().items()}
    return out, metrics


def mid_episode_env():
    env = fmaac.Env(num_agents=3, episode_len=400)
    env.reset(7)
    play_env(env, 1, 150)
    return env


@pytest.mark.parametrize(
    "make_copy",
    [
        lambda e: pickle.loads(pickle.dumps(e)),
        lambda e: pickle.loads(pickle.dumps(e, protocol=2)),
        copy.copy,
        copy.deepcopy,
        lambda e: fmaac.Env.from_snapshot(e.snapshot()),
    ],
    ids=["pickle", "pickle-protocol-2", "copy", "deepcopy", "snapshot"],
)
def test_a_copied_env_continues_bit_for_bit(make_copy):
    env = mid_episode_env()
    twin = make_copy(env)
    assert type(twin) is fmaac.Env and twin is not env
    assert twin.steps == env.steps == 150 and twin.config == env.config
    np.testing.assert_array_equal(twin.observations(), env.observations())
    assert play_env(twin, 2, 400) == play_env(env, 2, 400)
    # The copy is its own env: stepping it left the original where it was.
    assert env.done and twin.done


def test_a_fresh_env_pickles_and_still_asks_for_reset():
    twin = pickle.loads(pickle.dumps(fmaac.Env(num_agents=2)))
    with pytest.raises(RuntimeError, match="reset"):
        twin.step([0, 0])


def test_bad_snapshots_raise_snapshot_error():
    good = mid_episode_env().snapshot()
    for bad in [b"", b"\x01", b"not a snapshot\x00", good[:-2] + good[-1:], good[:40] + good[-1:]]:
        with pytest.raises(fmaac.SnapshotError):
            fmaac.Env.from_snapshot(bad)
    assert issubclass(fmaac.SnapshotError, ValueError)
    env = fmaac.Env()
    with pytest.raises(fmaac.SnapshotError):
        env.__setstate__(b"garbage\x00")


def play_vec(venv, seed, steps):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        obs, rewards, term, trunc, infos = venv.step(actions(rng, (venv.num_envs, venv.num_agents)))
        episode = {k: v.tobytes() for k, v in infos.get("episode", {}).items()}
        out.append((obs.tobytes(), rewards.tobytes(), trunc.tobytes(), episode))
    return out


@pytest.mark.parametrize("make_copy", [lambda v: pickle.loads(pickle.dumps(v)), copy.copy, copy.deepcopy])
def test_a_copied_vec_env_continues_across_autoresets(make_copy):
    venv = fmaac.VecEnv(3, seed=40, threads=2, num_agents=2, episode_len=25)
    venv.reset()
    # 60 steps: every env is past its second autoreset, one step short of
    # the end of an episode, with a reset pending on the next call.
    play_vec(venv, 3, 49)
    twin = make_copy(venv)
    assert type(twin) is fmaac.VecEnv and twin.num_envs == 3 and twin.threads == 2
    assert twin.single_observation_space == venv.single_observation_space
    assert play_vec(twin, 4, 60) == play_vec(venv, 4, 60)


def test_an_unstarted_vec_env_pickles_unstarted():
    twin = pickle.loads(pickle.dumps(fmaac.VecEnv(2, num_agents=2)))
    with pytest.raises(RuntimeError, match="reset"):
        twin.step(np.zeros((2, 2), dtype=np.int64))


def test_a_vec_env_snapshot_must_fit():
    venv = fmaac.VecEnv(2, num_agents=2)
    venv.reset()
    state = venv._snapshot()
    for other in [fmaac.VecEnv(3, num_agents=2), fmaac.VecEnv(2, num_agents=3)]:
        with pytest.raises(fmaac.SnapshotError):
            other._restore(state)
    for bad in [b"", state[:-1], state + b"\x00", b"fmaacvec" + state[8:20]]:
        with pytest.raises(fmaac.SnapshotError):
            venv._restore(bad)
    # A refused snapshot changed nothing.
    np.testing.assert_array_equal(venv.reset(), fmaac.VecEnv(2, num_agents=2).reset())


def test_a_copied_parallel_env_continues_bit_for_bit():
    env = fmaac.parallel_env(num_agents=2, episode_len=100)
    env.reset(seed=3)
    rng = np.random.default_rng(5)

    def play(e, rng, steps):
        out = []
        for _ in range(steps):
            if not e.agents:
                break
            obs, rewards, term, trunc, infos = e.step({a: int(rng.integers(7)) for a in e.agents})
            out.append(({a: o.tobytes() for a, o in obs.items()}, rewards, trunc))
        return out

    play(env, rng, 30)
    for twin in [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]:
        assert twin.agents == env.agents
        r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
        assert play(twin, r1, 100) == play(copy.deepcopy(env), r2, 100)


def step_in_worker(env, seed, steps):
    """Runs in a worker process: the env arrived pickled."""
    return play_env(env, seed, steps)


def test_an_env_steps_in_a_worker_process_as_here():
    env = mid_episode_env()
    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    with ctx.Pool(1) as pool:
        there = pool.apply(step_in_worker, (env, 6, 300))
    assert there == play_env(env, 6, 300)
