"""fmaac.train: the Rust learners from Python write the run folder that
`trainer train` writes for the same config and seed, the policy it returns
evaluates as `trainer eval` evaluates it, and Ctrl-C leaves a checkpoint
that resumes."""

import _thread
import json
import pathlib
import threading
import time

import pytest

import fmaac
from fmaac.tune.trainable import checkpoint_episodes

# The learning test's small scene with small networks: 2 UAVs, a 4 x 4 map
# without buildings, 200-step episodes, a checkpoint every 2 episodes.
SCENE = {
    "env.num_agents": 2, "env.map_size": 4, "env.num_buildings": 0, "env.episode_len": 200,
    "envs": 2, "batch": 32, "steps_per_update": 50, "buffer": 20000, "checkpoint_every": 2,
}
SMALL = {**SCENE, "fmaac.tau": 0.01, "fmaac.reward_scale": 10, "fmaac.hidden": 32}
SET_FLAGS = [a for k, v in SMALL.items() for a in ("--set", f"{k}={v}")]


def unclocked(run: pathlib.Path) -> list[dict]:
    """The metrics log without its clock, which no two runs share."""
    lines = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    for line in lines:
        line.pop("wall_seconds")
    return lines


@pytest.fixture(scope="module")
def twin_runs(tmp_path_factory, trainer):
    """The same run trained by `trainer train` and by fmaac.train."""
    base = tmp_path_factory.mktemp("train")
    native, python = base / "native", base / "python"
    trainer("train", "--config", "paper", "--algo", "fmaac", *SET_FLAGS, "--seed", "3", "--episodes", "4",
            "--out", str(native), "--final-eval", "0", "--final-select", "off", "--quiet")
    seen = []
    policy = fmaac.train("fmaac", "paper", SMALL, seed=3, episodes=4, out=python, progress=seen.append)
    return native, python, policy, seen


def test_the_run_folder_is_the_trainers(twin_runs):
    native, python, _, seen = twin_runs
    for name in ("config.json", "config.toml", "policy.safetensors"):
        assert (python / name).read_bytes() == (native / name).read_bytes(), name
    assert unclocked(python) == unclocked(native)
    assert len(unclocked(python)) == 4
    # The callback saw every batch, with the log's own records.
    assert [v["episodes"] for v in seen] == [2, 4] and all(v["total"] == 4 for v in seen)
    assert [r["episode"] for v in seen for r in v["records"]] == [1, 2, 3, 4]
    assert seen[-1]["records"][-1]["score"] == unclocked(python)[-1]["score"]


def test_the_returned_policy_evaluates_as_trainer_eval(twin_runs, trainer, tmp_path):
    _, python, policy, _ = twin_runs
    assert policy.algorithm == "fmaac" and policy.meta["episodes"] == 4
    env = policy.env_config()
    (tmp_path / "env.json").write_text(json.dumps(env))
    report = json.loads(trainer("eval", "--policy", str(python / "policy.safetensors"), "--env-file",
                                str(tmp_path / "env.json"), "--episodes", "3", "--steps", "200", "--seed", "5",
                                "--json"))
    ours = policy.evaluate(episodes=3, steps=200, seed=5, config=env)
    assert ours == report["per_episode"]
    assert [e["seed"] for e in ours] == [5, 6, 7]


def test_the_config_is_the_trainers(trainer):
    printed = trainer("train", "--config", "paper", "--algo", "fmaac", *SET_FLAGS, "--seed", "9", "--print-config")
    assert fmaac.config_toml("fmaac", "paper", SMALL, seed=9) == printed
    # A dict as the config lays its keys over the default config.
    assert fmaac.config_toml("mappo", {"episodes": 7}) == trainer("train", "--algo", "mappo", "--set", "episodes=7",
                                                                  "--print-config")


def test_bad_arguments_say_why(tmp_path):
    with pytest.raises(ValueError, match="not a learner"):
        fmaac.train("ppo", out=tmp_path / "a", progress=False)
    with pytest.raises(fmaac.ConfigError, match="no_such_key"):
        fmaac.train("mappo", settings={"no_such_key": 1}, out=tmp_path / "b", progress=False)
    with pytest.raises(fmaac.ConfigError, match="num_agents"):
        fmaac.train("mappo", settings={"env.num_agents": 0}, out=tmp_path / "c", progress=False)
    with pytest.raises(TypeError, match="settings"):
        fmaac.train("mappo", settings="episodes=3", out=tmp_path / "d", progress=False)
    with pytest.raises(fmaac.ConfigError, match="neither a bundled config"):
        fmaac.train("mappo", config="defualt", out=tmp_path / "e", progress=False)
    run = tmp_path / "f"
    fmaac.train("mappo", "paper", {**SCENE, "episodes": 2}, out=run, progress=False)
    with pytest.raises(RuntimeError, match="already holds a run"):
        fmaac.train("mappo", "paper", {**SCENE, "episodes": 2}, out=run, progress=False)
    assert len(unclocked(run)) == 2, "the refused run left the folder as it was"


def test_ctrl_c_leaves_a_checkpoint_that_resumes(tmp_path):
    # MAPPO resumes exactly (it keeps no replay buffer), so the stopped and
    # resumed run must log what an unbroken one logs.
    settings = {**SCENE, "episodes": 8}
    whole = tmp_path / "whole"
    fmaac.train("mappo", "paper", settings, out=whole, progress=False)

    run = tmp_path / "broken"

    def press_ctrl_c():
        deadline = time.time() + 120
        while time.time() < deadline:
            if (run / "metrics.jsonl").exists() and (run / "metrics.jsonl").read_text().count("\n") >= 1:
                _thread.interrupt_main()
                return
            time.sleep(0.01)

    presser = threading.Thread(target=press_ctrl_c)
    presser.start()
    with pytest.raises(KeyboardInterrupt):
        fmaac.train("mappo", "paper", settings, out=run, progress=False)
    presser.join()
    logged = len(unclocked(run))
    assert 2 <= logged < 8, "it stopped after a batch, before the budget"
    checkpoint = checkpoint_episodes(run)
    assert checkpoint == logged, "the stop wrote a checkpoint of every logged episode"

    # An exception in the callback stops the run the same way.
    def fail(view):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        fmaac.train(out=run, resume=True, progress=fail)
    assert checkpoint_episodes(run) == logged + 2

    policy = fmaac.train(out=run, resume=True, progress=False)
    assert unclocked(run) == unclocked(whole)
    assert policy.meta["episodes"] == 8
