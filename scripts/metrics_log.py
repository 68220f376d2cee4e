"""A run folder's logs as the table scripts read them: its episode records
(metrics.jsonl) and its training config (config.json). Shared by
training-windows.py, learner-signals.py and return-falls.py; needs only
the standard library.
"""

import json
from pathlib import Path


def episodes(run: Path) -> list[dict]:
    """The run's episode records, in order (the other records skipped)."""
    with open(run / "metrics.jsonl") as f:
        return [r for r in map(json.loads, f) if "episode" in r and "small" in r]


def config(run: Path) -> dict:
    """The run's config.json (fields at their default may be left out)."""
    with open(run / "config.json") as f:
        return json.load(f)


def mean(window: list[dict], key: str) -> float | None:
    """The window's mean of KEY over the episodes that log it."""
    xs = [r[key] for r in window if isinstance(r.get(key), (int, float))]
    return sum(xs) / len(xs) if xs else None


def paid(record: dict, cfg: dict, price: float | None = None) -> float:
    """The mean over UAVs of what an episode pays at the collision price
    `price` per contact (the run's full price when None, its final
    reward): the env's return, less that price for each contact a UAV
    began, plus the big-cargo bonus to both holders at the pairing and
    again at the delivery of each big cube delivered.

    metrics.jsonl logs the env's return only, so this is rebuilt from the
    counts: exact for the charge (one charge per logged collision), and a
    lower bound for the bonus, which also pays pairings that an episode's
    end cut short. Team reward mixing keeps the mean, so it needs no term.
    """
    n = cfg["env"]["num_agents"]
    if price is None:
        price = cfg.get("collision_penalty", 0.0)
    bonus = 4.0 * cfg.get("big_bonus", 0.0) * record["big"]
    return record["mean_episode_reward"] + (bonus - price * record["collisions"]) / n


def price_share(cfg: dict, episode: int) -> float:
    """The share (0 to 1) of the collision charge that episode `episode`
    (0-based) pays, as the trainer's schedule has it (TrainConfig::
    collision_price_share): linear over the ramp, reaching 1 at its end."""
    start, ramp = cfg.get("collision_penalty_from", 0), cfg.get("collision_penalty_ramp", 0)
    if episode < start:
        return 0.0
    return 1.0 if ramp == 0 else min((episode - start + 1) / ramp, 1.0)


def full_price_from(cfg: dict) -> int:
    """The first episode (0-based) whose reward is the run's final one: the
    collision charge's schedule is complete (0 for a run without one)."""
    if not cfg.get("collision_penalty", 0.0):
        return 0
    return cfg.get("collision_penalty_from", 0) + max(cfg.get("collision_penalty_ramp", 0) - 1, 0)
