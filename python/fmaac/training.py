"""Training with the Rust learners from Python: :func:`train`.

A run is what ``trainer train`` runs for the same config and seed, through
the same code: the same run folder (``config.json``, ``config.toml``,
``metrics.jsonl``, checkpoints, ``policy.safetensors``) with the same
metrics. It plays on its own thread with the GIL released; Ctrl-C stops it
after the current batch of episodes, with a checkpoint written, and
``train(out=..., resume=True)`` continues it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from fmaac._fmaac import Policy, resolve_config
from fmaac._fmaac import train as _train


def _set_lines(settings: Mapping[str, Any] | Iterable[str] | None) -> list[str]:
    """``{"batch": 256, "env.num_agents": 3}`` or ``["batch=256"]`` as the
    trainer's ``--set KEY=VALUE`` lines (``None`` unsets an optional key)."""
    if settings is None:
        return []
    if isinstance(settings, Mapping):
        lines = []
        for key, value in settings.items():
            if value is None:
                text = ""
            elif isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, (int, float)):
                text = repr(value)
            elif isinstance(value, str):
                text = value
            else:
                raise TypeError(f"setting {key!r}: {value!r} is not a number, bool, string or None")
            lines.append(f"{key}={text}")
        return lines
    if isinstance(settings, str):
        raise TypeError("settings must be a dict or a list of KEY=VALUE strings, got one string")
    return [str(s) for s in settings]


def _progress_bar(total_hint: int | None):
    """A tqdm bar if tqdm is installed, else None."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total_hint, unit="episode", desc="train")


def config_toml(
    algo: str | None = None,
    config: str | Mapping[str, Any] = "default",
    settings: Mapping[str, Any] | Iterable[str] | None = None,
    seed: int | None = None,
    episodes: int | None = None,
) -> str:
    """The resolved config :func:`train` would run, as TOML (what ``trainer
    train --print-config`` prints for the same arguments)."""
    name, lines = _config_and_lines(config, settings)
    return resolve_config(algo, name, lines, seed, episodes)


def _config_and_lines(config, settings) -> tuple[str, list[str]]:
    if isinstance(config, Mapping):
        # A dict of config keys over the default config.
        return "default", _set_lines(config) + _set_lines(settings)
    return os.fspath(config), _set_lines(settings)


def train(
    algo: str | None = None,
    config: str | os.PathLike | Mapping[str, Any] = "default",
    settings: Mapping[str, Any] | Iterable[str] | None = None,
    *,
    seed: int | None = None,
    episodes: int | None = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    progress: bool | Callable[[dict], Any] = True,
) -> Policy:
    """Trains a run as ``trainer train`` does and returns its policy.

    - ``algo``: ``fmaac``, ``maac``, ``maddpg``, ``ddpg``, ``mappo`` or
      ``ippo`` (default: the config's ``algo``, else ``fmaac``).
    - ``config``: a bundled config (``"default"``, ``"paper"``), a TOML file
      (such as a run's ``config.toml``), or a dict of config keys over the
      default config.
    - ``settings``: config keys over it, as ``trainer train --set``:
      ``{"episodes": 500, "env.num_agents": 3, "fmaac.hidden": 64}``.
    - ``seed``, ``episodes``: the run's seed and episode budget.
    - ``out``: the run folder (default ``runs/ALGO-sSEED``); it must not
      hold a run unless ``resume``, which continues that run with its own
      config (only ``episodes`` may change its budget).
    - ``progress``: ``True`` draws a tqdm bar when tqdm is installed;
      a function is called after every batch of episodes with a dict
      (``episodes``, ``total``, ``env_steps``, ``updates``,
      ``wall_seconds``, ``env_steps_per_sec``, ``recent_mean_reward`` and
      ``records``, the batch's lines of ``metrics.jsonl``); an exception it
      raises stops the run (checkpointed) and propagates.

    Raises :class:`fmaac.ConfigError` for a config that cannot train and
    ``RuntimeError`` for a run folder that cannot be used, with the reason.
    """
    name, lines = _config_and_lines(config, settings)
    bar = None
    if callable(progress):
        callback = lambda text: progress(json.loads(text))  # noqa: E731
    elif progress:
        bar = _progress_bar(None)
        if bar is None:
            callback = None
        else:

            def callback(text: str) -> None:
                view = json.loads(text)
                bar.total = view["total"]
                bar.n = view["episodes"]
                bar.set_postfix(steps_per_s=f"{view['env_steps_per_sec']:.0f}", reward=f"{view['recent_mean_reward']:.2f}")
                bar.refresh()
    else:
        callback = None
    try:
        summary = _train(None if out is None else os.fspath(out), algo, name, lines, seed, episodes, resume, callback)
    finally:
        if bar is not None:
            bar.close()
    return Policy.load(summary["policy"])
