"""Bad input raises a Python exception that says what is wrong: configs,
actions, policy files. Nothing panics or crashes the interpreter."""

import numpy as np
import pytest

import fmaac
from conftest import BUNDLED


def test_the_exceptions_are_value_errors():
    assert issubclass(fmaac.ConfigError, ValueError)
    assert issubclass(fmaac.PolicyFileError, ValueError)


@pytest.mark.parametrize(
    "config, field",
    [
        ({"num_agentz": 5}, "num_agentz"),
        ({"num_agents": 0}, "num_agents"),
        ({"num_agents": 65}, "num_agents"),
        ({"num_agents": "5"}, "num_agents"),
        ({"num_agents": 2.5}, "num_agents"),
        ({"map_size": 1}, "map_size"),
        ({"num_buildings": 1000}, "num_buildings"),
        ({"episode_len": 0}, "episode_len"),
        ({"obs_scaling": "cubic"}, "obs_scaling"),
        ({"arena_margin": -1.0}, "arena_margin"),
        ({"motor_cutoff": [1]}, "motor_cutoff"),
    ],
)
def test_bad_config_fields_are_named(config, field):
    for make in (fmaac.Env, fmaac.parallel_env, lambda c: fmaac.VecEnv(2, c)):
        with pytest.raises(fmaac.ConfigError, match=field):
            make(config)


def test_configs_must_be_dicts_and_accept_numpy_scalars():
    for bad in ([], "num_agents=5", 5):
        with pytest.raises(fmaac.ConfigError, match="dict"):
            fmaac.Env(bad)
    env = fmaac.Env({"num_agents": np.int64(3)}, episode_len=np.uint32(20), arena_margin=np.float32(1.5))
    assert env.num_agents == 3 and env.episode_len == 20 and env.config["arena_margin"] == 1.5
    # Keywords win over the dict.
    assert fmaac.Env({"num_agents": 3}, num_agents=4).num_agents == 4


def test_bad_actions_are_value_errors_naming_the_uav():
    env = fmaac.Env(num_agents=3)
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0, 0, 0])
    env.reset(0)
    for bad, message in [
        ([0, 0], r"shape \(3,\)"),
        ([[0, 0, 0]], r"shape \(3,\)"),
        ([0, 0, 7], "action 7 at UAV 2"),
        ([0, -1, 0], "action -1 at UAV 1"),
        ([0.0, 1.0, 2.0], "integers"),
        (["up", "up", "up"], "integers"),
    ]:
        with pytest.raises(ValueError, match=message):
            env.step(bad)
    assert env.steps == 0, "a refused step changes nothing"
    pz = fmaac.parallel_env(num_agents=2)
    pz.reset(seed=0)
    with pytest.raises(ValueError, match="missing"):
        pz.step({"uav_0": 1})
    with pytest.raises(ValueError, match="unknown"):
        pz.step({"uav_0": 1, "uav_1": 1, "uav_9": 1})
    with pytest.raises(ValueError, match="uav_1"):
        pz.step({"uav_0": 1, "uav_1": 9})
    with pytest.raises(ValueError, match="uav_0"):
        pz.step({"uav_0": 1.5, "uav_1": 1})


def test_damaged_or_mismatched_policy_files_are_policy_file_errors(tmp_path):
    good = (BUNDLED / "fmaac.safetensors").read_bytes()
    with pytest.raises(fmaac.PolicyFileError):
        fmaac.Policy.from_bytes(b"not a policy file")
    with pytest.raises(fmaac.PolicyFileError):
        fmaac.Policy.from_bytes(good[: len(good) // 2])
    cut = tmp_path / "cut.safetensors"
    cut.write_bytes(good[:-100])
    with pytest.raises(fmaac.PolicyFileError, match="cut.safetensors"):
        fmaac.Policy.load(cut)
    with pytest.raises(FileNotFoundError):
        fmaac.Policy.load(tmp_path / "missing.safetensors")
    policy = fmaac.Policy.from_bytes(good)
    with pytest.raises(fmaac.PolicyFileError, match="env_config"):
        policy.act(np.zeros((5, policy.obs_dim + 7), dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        policy.act(np.zeros(policy.obs_dim, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        policy.act(np.full((5, policy.obs_dim), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="layout"):
        fmaac.PlannerPolicy().act(np.zeros((5, 50), dtype=np.float32))
    # Finite observations far outside the sensors' ranges overflow the
    # actor's logits: an error naming the actor, never a silent action.
    huge = np.zeros((5, policy.obs_dim), dtype=np.float32)
    huge[2] = np.finfo(np.float32).max
    with pytest.raises(ValueError, match="actor 0 gave UAV 2"):
        policy.act(huge)
    with pytest.raises(ValueError, match="actor 0 gave UAV 2"):
        policy.probs(huge)
