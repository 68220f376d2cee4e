#!/usr/bin/env python3
"""What the learner's own signals do while a run's return moves, from its
metrics.jsonl: per window of episodes, the mean episode reward and small
cargo beside the critic's loss, its mean value Q and mean target, the
advantages' spread, the policy entropy, the temperature alpha and the
replay buffer's reward mean and std (what the sampled rewards are
normalised with; logged with --raw-rewards too, where they are not
applied). It is the table to read when a run's deliveries collapse:
which signal moves first.

    scripts/learner-signals.py runs/collapse/maac-k5-s1 [--window 250] [--from 3000] [--to 6000]

A signal a run does not log (the on-policy learners have no critic Q,
alpha or replay buffer) shows as "-". Needs only the standard library.
"""

import argparse
import json
import sys
from pathlib import Path

from metrics_log import episodes, mean

# Column label, metrics key, decimals.
SIGNALS = (
    ("reward", "mean_episode_reward", 1),
    ("small", "small", 1),
    ("collisions", "collisions", 1),
    ("critic loss", "critic_loss", 3),
    ("Q", "q_mean", 2),
    ("target", "target_mean", 2),
    ("advantage std", "advantage_std", 3),
    ("entropy", "policy_entropy", 3),
    ("alpha", "alpha", 4),
    ("normaliser mean", "reward_mean", 3),
    ("normaliser std", "reward_std", 3),
)


def table(rows: list[dict], window: int, start: int, stop: int) -> list[str]:
    """One line per window of episodes [a, a + window) within [start, stop)."""
    lines = ["| episodes | " + " | ".join(label for label, _, _ in SIGNALS) + " |",
             "|---|" + "---:|" * len(SIGNALS)]
    for a in range(start, min(stop, len(rows)), window):
        w = rows[a : min(a + window, stop)]
        cells = []
        for _, key, digits in SIGNALS:
            m = mean(w, key)
            cells.append("-" if m is None else f"{m:.{digits}f}")
        lines.append(f"| {a}-{a + len(w) - 1} | " + " | ".join(cells) + " |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders")
    ap.add_argument("--window", type=int, default=250, help="episodes per window")
    ap.add_argument("--from", dest="start", type=int, default=0, help="the first window's first episode (0-based)")
    ap.add_argument("--to", dest="stop", type=int, default=None, help="the episode (0-based) the last window stops before [default: the run's end]")
    args = ap.parse_args()
    if args.window < 1 or args.start < 0 or (args.stop is not None and args.stop <= args.start):
        sys.exit("learner-signals.py: --window must be at least 1, --from at least 0 and --to after --from")
    for i, run in enumerate(args.runs):
        try:
            rows = episodes(run)
        except (OSError, json.JSONDecodeError) as e:
            sys.exit(f"learner-signals.py: {run}: {e}")
        if i:
            print()
        print(f"{run.name}:\n")
        print("\n".join(table(rows, args.window, args.start, args.stop if args.stop is not None else len(rows))))


if __name__ == "__main__":
    main()
