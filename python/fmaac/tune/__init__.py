"""Seeds and sweeps on Ray Tune: every trial is one ``trainer train`` process.

The trainer already has what a cluster needs: a run folder per (learner,
seed, config), atomic checkpoints and ``--resume``. So a trial here starts
``trainer train ... --out <run folder>``, reports each episode of its
``metrics.jsonl`` to Tune, and, when its process or node dies and Tune
restarts it, continues with ``--resume`` from the last checkpoint. Nothing
here schedules anything: Ray does.

From the command line (``python -m fmaac.tune --help``)::

    python -m fmaac.tune fig9 --address auto --seeds 1,2,3 --episodes 2000
    python -m fmaac.tune --sweep sweep.json --address auto --asha

From Python: :func:`experiment_trials` / :func:`sweep_trials` make the
trials, :func:`run_trials` runs them.
"""

from fmaac.tune.plans import Trial, experiment_trials, sweep_trials
from fmaac.tune.trainable import find_trainer, trainable
from fmaac.tune.runner import run_trials

__all__ = ["Trial", "experiment_trials", "find_trainer", "run_trials", "sweep_trials", "trainable"]
