"""Running trials on a Ray cluster (or a local Ray instance)."""

from __future__ import annotations

import pathlib

from fmaac.tune.plans import Trial
from fmaac.tune.trainable import trainable


def run_trials(
    trials: list[Trial],
    runs: str | pathlib.Path,
    trainer: str | None = None,
    *,
    name: str = "fmaac",
    storage: str | pathlib.Path | None = None,
    cpus_per_trial: float = 1.0,
    gpus_per_trial: float = 0.0,
    max_failures: int = 3,
    asha: bool = False,
    grace_episodes: int | None = None,
    poll: float = 1.0,
    verbose: int = 1,
):
    """Runs every trial on the Ray instance this process is connected to
    (``ray.init`` first, e.g. with ``address="auto"``) and returns Tune's
    ``ResultGrid``. Each trial trains with :func:`fmaac.train` in its
    worker process, or as one ``trainer train`` process with ``trainer``
    (the binary's path).

    ``runs`` is where the run folders go: on a cluster, a folder every node
    sees (NFS or similar), so a trial restarted on another node finds its
    checkpoint. ``storage`` is Tune's own storage path (default: under
    ``runs``). With ``asha``, Tune's ASHA scheduler stops trials whose
    mean episode reward lags, judged by episode.
    """
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    if not trials:
        raise ValueError("no trials to run")
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise ValueError(f"trial names must be unique, got {names}")
    runs = pathlib.Path(runs).resolve()
    runs.mkdir(parents=True, exist_ok=True)
    storage = pathlib.Path(storage).resolve() if storage else runs / "tune"
    scheduler = None
    if asha:
        longest = max(t.episodes for t in trials)
        grace = grace_episodes or max(1, longest // 10)
        scheduler = ASHAScheduler(time_attr="episode", max_t=longest, grace_period=grace)
    by_name = {t.name: t.as_config(runs) for t in trials}
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial, "gpu": gpus_per_trial}),
        param_space={"trial": tune.grid_search(list(by_name.values())), "trainer": trainer, "poll": poll},
        tune_config=tune.TuneConfig(
            metric="mean_episode_reward",
            mode="max",
            scheduler=scheduler,
            trial_dirname_creator=lambda t: t.config["trial"]["name"],
            trial_name_creator=lambda t: t.config["trial"]["name"],
        ),
        run_config=tune.RunConfig(
            name=name,
            storage_path=str(storage),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            verbose=verbose,
        ),
    )
    return tuner.fit()
