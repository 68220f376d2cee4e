"""fmaac.tune on a local Ray instance: a 2-trial sweep reports every
episode of each run once, and a trial whose trainer is killed mid-run is
restarted by Tune, resumes from its checkpoint and still counts every
episode exactly once, in Tune and in metrics.jsonl."""

import json
import os
import pathlib
import signal
import threading
import time

import pytest

ray = pytest.importorskip("ray", reason="ray[tune] is not installed (.ci/run installs it)")

from fmaac.tune import run_trials, sweep_trials  # noqa: E402
from fmaac.tune.trainable import checkpoint_episodes, read_episodes  # noqa: E402

# The learning test's small scene, smaller networks, a checkpoint every 2 episodes.
SMALL = {
    "config": "paper", "algo": "fmaac", "env.num_agents": 2, "env.map_size": 4, "env.num_buildings": 0,
    "env.episode_len": 200, "envs": 2, "batch": 32, "steps_per_update": 50, "fmaac.tau": 0.01,
    "fmaac.reward_scale": 10, "fmaac.hidden": 32, "buffer": 20000, "checkpoint_every": 2,
}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def tune_episodes(result):
    df = result.metrics_dataframe
    return df["episode"].tolist(), df["mean_episode_reward"].tolist()


def test_a_two_trial_sweep_reports_every_episode_once(local_ray, trainer, tmp_path):
    trials = sweep_trials({"base": {**SMALL, "episodes": 6}, "grid": {"seed": [1, 2]}})
    assert [t.name for t in trials] == ["trial-000-seed1", "trial-001-seed2"]
    results = run_trials(trials, tmp_path / "runs", os.environ["FMAAC_TRAINER"], poll=0.2, verbose=0)
    assert not results.errors
    assert len(results) == 2
    for r in results:
        run = pathlib.Path(r.config["trial"]["run_dir"])
        assert (run / "policy.safetensors").exists() and checkpoint_episodes(run) == 6
        logged = read_episodes(run)
        episodes, rewards = tune_episodes(r)
        assert episodes == [e["episode"] for e in logged] == list(range(1, 7))
        assert rewards == [e["mean_episode_reward"] for e in logged]
        seed = json.loads((run / "config.json").read_text())["seed"]
        assert f"seed{seed}" in r.config["trial"]["name"]


def test_a_killed_trial_resumes_and_counts_every_episode_once(local_ray, trainer, tmp_path):
    (trial,) = sweep_trials({"base": {**SMALL, "episodes": 14, "seed": 3}})
    run = tmp_path / "runs" / trial.name
    killed = []

    def kill_once():
        # Once a checkpoint exists and an episode past it is logged, kill
        # the trainer process (not the trial), as a node loss would.
        deadline = time.time() + 300
        while time.time() < deadline:
            pid_file = run / "trainer.pid"
            if pid_file.exists() and checkpoint_episodes(run) >= 4 and len(read_episodes(run)) >= 5:
                pid = int(pid_file.read_text())
                os.kill(pid, signal.SIGKILL)
                killed.append((pid, checkpoint_episodes(run), len(read_episodes(run))))
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_once)
    killer.start()
    results = run_trials([trial], tmp_path / "runs", os.environ["FMAAC_TRAINER"], max_failures=2, poll=0.2, verbose=0)
    killer.join()
    assert killed, "the trainer was killed mid-run"
    assert not results.errors
    (r,) = results
    log = (run / "trainer.log").read_text()
    assert log.count("$ ") == 2 and "--resume" in log.split("$ ")[2], "restarted once, with --resume"
    logged = read_episodes(run)
    assert [e["episode"] for e in logged] == list(range(1, 15)), "every episode once in metrics.jsonl"
    episodes, rewards = tune_episodes(r)
    assert episodes == list(range(1, 15)), "and once in Tune's results"
    assert rewards == [e["mean_episode_reward"] for e in logged]


def test_the_command_runs_an_experiment_that_trainer_experiment_then_compares(local_ray, trainer, tmp_path):
    # The trials' configs must be exactly `trainer experiment`'s: it refuses
    # a folder holding a run of another config, and retrains nothing here.
    from fmaac.tune.__main__ import main

    out = tmp_path / "fig10"
    argv = ["fig10", "--seeds", "1", "--episodes", "2", "--episode-len", "100", "--out", str(out),
            "--eval-episodes", "2", "--eval-steps", "100", "--poll", "0.2", "--address", "auto"]
    assert main(argv) == 0
    for algo in ("maac", "fmaac"):
        assert [e["episode"] for e in read_episodes(out / f"{algo}-s1")] == [1, 2]
    report = json.loads((out / "compare.json").read_text())
    assert report, "trainer experiment compared the runs"
    assert (out / "table.md").exists() and (out / "rewards.png").exists()


def test_without_a_trainer_binary_trials_train_in_process(local_ray, trainer, tmp_path):
    # The same trial trained by fmaac.train in Tune's worker and by
    # `trainer train` gives the same log, reported to Tune once per episode.
    trials = sweep_trials({"base": {**SMALL, "episodes": 4, "seed": 5}})
    inproc = run_trials(trials, tmp_path / "inproc", None, poll=0.2, verbose=0)
    native = run_trials(trials, tmp_path / "native", os.environ["FMAAC_TRAINER"], poll=0.2, verbose=0)
    assert not inproc.errors and not native.errors
    (r,) = inproc
    run = pathlib.Path(r.config["trial"]["run_dir"])
    assert not (run / "trainer.log").exists(), "no trainer process ran"
    logged = read_episodes(run)
    episodes, rewards = tune_episodes(r)
    assert episodes == [e["episode"] for e in logged] == [1, 2, 3, 4]
    assert rewards == [e["mean_episode_reward"] for e in logged]
    clockless = lambda rows: [{k: v for k, v in e.items() if k != "wall_seconds"} for e in rows]  # noqa: E731
    assert clockless(logged) == clockless(read_episodes(tmp_path / "native" / trials[0].name))
