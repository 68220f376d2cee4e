"""fmaac: the F-MAAC paper's multi-UAV cargo delivery environment, from Rust.

- :func:`parallel_env` - a PettingZoo ``ParallelEnv`` (agents ``uav_0`` ...).
- :class:`VecEnv` - many environments stepped together with the GIL released,
  NumPy arrays ``(E, N, D)`` written in place, Gymnasium's next-step autoreset.
- :class:`Env` - one environment, arrays in and out.
- :class:`Policy` - a policy file written by ``trainer`` (``Policy.load``),
  :class:`PlannerPolicy` (the scripted planner) and :class:`RandomPolicy`;
  ``Policy.evaluate`` plays the paper's evaluation as ``trainer eval`` does.
- :func:`train` - trains with the Rust learners (F-MAAC, MAAC, MADDPG, DDPG,
  MAPPO, IPPO) into a run folder, exactly as ``trainer train`` does.

Errors on bad input are :class:`ConfigError`, :class:`PolicyFileError` and
:class:`SnapshotError` (all ``ValueError``), or ``ValueError`` for wrong
actions. ``Env``, ``VecEnv`` and the PettingZoo env pickle and copy by
value: the copy continues bit for bit.
"""

from fmaac._fmaac import (
    NUM_ACTIONS,
    ConfigError,
    Env,
    PlannerPolicy,
    Policy,
    PolicyFileError,
    RandomPolicy,
    SnapshotError,
    build_info,
)
from fmaac.pettingzoo_env import ParallelEnv, parallel_env
from fmaac.training import config_toml, train
from fmaac.vector import VecEnv

#: The planner's name in earlier versions, kept so their code runs.
HeuristicPolicy = PlannerPolicy

#: The actions' names, by index.
ACTIONS = ("hover", "forward", "backward", "right", "left", "up", "down")

__version__ = build_info()["version"]

__all__ = [
    "ACTIONS",
    "NUM_ACTIONS",
    "ConfigError",
    "Env",
    "ParallelEnv",
    "PlannerPolicy",
    "Policy",
    "PolicyFileError",
    "RandomPolicy",
    "SnapshotError",
    "VecEnv",
    "build_info",
    "config_toml",
    "parallel_env",
    "train",
]
