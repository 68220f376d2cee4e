"""Which trials to run: the paper's experiments, or a sweep over config keys."""

from __future__ import annotations

import itertools
import json
import pathlib
import re
from dataclasses import dataclass, field

import numpy as np

#: The learners of each experiment, as `trainer experiment` trains them.
EXPERIMENTS = {
    "fig9": ("ddpg", "maddpg", "maac", "fmaac"),
    "fig10": ("maac", "fmaac"),
    "table7": ("maac", "fmaac"),
}
#: The paper's budget per run, in episodes.
PAPER_EPISODES = {"fig9": 20_000, "fig10": 150_000, "table7": 150_000}


@dataclass(frozen=True)
class Trial:
    """One ``trainer train`` run: its folder name and its flags (without
    ``--out`` and ``--resume``, which the trainable adds)."""

    name: str
    args: tuple[str, ...]
    episodes: int
    params: dict = field(default_factory=dict, compare=False)

    def as_config(self, runs: pathlib.Path) -> dict:
        return {"name": self.name, "run_dir": str(runs / self.name), "args": list(self.args), "episodes": self.episodes}


def experiment_trials(
    experiment: str,
    seeds: list[int],
    episodes: int | None = None,
    envs: int = 1,
    episode_len: int = 1000,
    env_flags: tuple[str, ...] = (),
) -> list[Trial]:
    """Every learner of ``experiment`` on every seed, with exactly the
    config ``trainer experiment`` gives it, in the folder it uses
    (``ALGO-sSEED``), so ``trainer experiment`` over the same folder finds
    the runs complete and only compares them."""
    if experiment not in EXPERIMENTS:
        raise ValueError(f"experiment must be one of {', '.join(EXPERIMENTS)}, got {experiment!r}")
    n = episodes if episodes is not None else PAPER_EPISODES[experiment]
    trials = []
    for algo in EXPERIMENTS[experiment]:
        for seed in seeds:
            args = ("--config", "paper", "--algo", algo, "--seed", str(seed), "--episodes", str(n), "--envs", str(envs), "--set", f"env.episode_len={episode_len}", *env_flags)
            trials.append(Trial(f"{algo}-s{seed}", args, n, {"algo": algo, "seed": seed}))
    return trials


def sweep_trials(spec: dict, rng_seed: int = 0) -> list[Trial]:
    """Trials of a sweep over ``trainer train``'s config keys.

    ``spec`` (a JSON file's content)::

        {"base": {"algo": "fmaac", "episodes": 2000, "env.num_agents": 2},
         "grid": {"fmaac.lr_actor": [0.001, 0.0005], "seed": [1, 2]},
         "random": {"fmaac.tau": {"loguniform": [0.001, 0.1]}, "fmaac.heads": {"choice": [2, 4]}},
         "samples": 3}

    ``algo``, ``config``, ``seed``, ``episodes`` and ``envs`` are
    ``trainer train``'s own options; every other key is a config key, passed
    as ``--set KEY=VALUE`` (``trainer train --print-config`` lists them).
    Every point of ``grid`` is run with ``samples``
    draws of ``random`` (uniform, loguniform, randint [low, high), choice),
    drawn from ``rng_seed``, so a sweep file always means the same trials.
    """
    unknown = set(spec) - {"base", "grid", "random", "samples"}
    if unknown:
        raise ValueError(f"unknown sweep keys {sorted(unknown)}; expected base, grid, random, samples")
    base = dict(spec.get("base", {}))
    grid = spec.get("grid", {})
    random = spec.get("random", {})
    samples = int(spec.get("samples", 1))
    if "episodes" not in base:
        raise ValueError("the sweep's base must set episodes")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"grid {key!r} must be a non-empty list")
    rng = np.random.default_rng(rng_seed)
    trials = []
    points = list(itertools.product(*grid.values())) or [()]
    for point in points:
        for _ in range(samples):
            params = {**base, **dict(zip(grid, point))}
            for key, dist in random.items():
                params[key] = _draw(key, dist, rng)
            args = _flags(params)
            name = f"trial-{len(trials):03d}-" + _slug(params, skip=base)
            trials.append(Trial(name, tuple(args), int(params["episodes"]), params))
    return trials


def load_sweep(path: str | pathlib.Path) -> dict:
    try:
        return json.loads(pathlib.Path(path).read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None


def _draw(key, dist, rng):
    if not isinstance(dist, dict) or len(dist) != 1:
        raise ValueError(f"random {key!r} must be one of {{uniform|loguniform|randint|choice: [...]}}")
    (kind, arg), = dist.items()
    if kind == "uniform":
        return float(rng.uniform(*arg))
    if kind == "loguniform":
        lo, hi = arg
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    if kind == "randint":
        return int(rng.integers(*arg))
    if kind == "choice":
        return arg[int(rng.integers(len(arg)))]
    raise ValueError(f"random {key!r}: unknown distribution {kind!r}")


#: The keys of a sweep that are ``trainer train`` options, not config keys.
OPTIONS = ("algo", "config", "seed", "episodes", "envs")


def _flags(params: dict) -> list[str]:
    args = []
    for key, value in params.items():
        if key in OPTIONS:
            args += ["--" + key, str(value)]
        else:
            text = str(value).lower() if isinstance(value, bool) else str(value)
            args += ["--set", f"{key}={text}"]
    return args


def _slug(params: dict, skip: dict) -> str:
    parts = [f"{k}{_short(v)}" for k, v in params.items() if k not in skip or params[k] != skip[k]]
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", "_".join(parts))[:80] or "base"


def _short(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)
