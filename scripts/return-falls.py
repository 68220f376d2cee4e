#!/usr/bin/env python3
"""Did a run give back what it had learned? Per window of episodes, the
return a run's UAVs are paid at its final reward (the env's return, less
the collision charge at its full price, plus the big-cargo bonus; see
metrics_log.paid), and its largest fall below its running
peak from the first window whose reward is final, also as a share of
the run's gain (its best window less its first): one row per run.

A collision charge that grows changes the reward under the learners, so
their deliveries can fall while they learn what the new price asks (fewer
contacts). Measured at one fixed price, such a fall can be an
improvement; a collapse is a fall of this return. Deliveries' own largest
fall (small + big per episode, over the whole run) stands beside it.

    scripts/return-falls.py runs/five-uav/*-s[123] [--window 250]
    scripts/return-falls.py RUN --series [--window 500]   # the windows themselves, one table per run

Needs only the standard library.
"""

import argparse
import json
import sys
from pathlib import Path

from metrics_log import config, episodes, full_price_from, paid, price_share


def largest_fall(series: list[tuple[int, float]]) -> tuple[float, int, int] | None:
    """The largest drop of a value below its running peak: (fall, the
    peak's window start, the trough's window start), or None if empty."""
    best, peak = None, None
    for start, v in series:
        if peak is None or v > peak[1]:
            peak = (start, v)
        if best is None or peak[1] - v > best[0]:
            best = (peak[1] - v, peak[0], start)
    return best


def windows(rows: list[dict], window: int, value) -> list[tuple[int, float]]:
    """(first episode, mean of value) per whole window of episodes."""
    return [(a, sum(map(value, rows[a : a + window])) / window) for a in range(0, len(rows) - window + 1, window)]


def row(run: Path, window: int) -> str:
    cfg, rows = config(run), episodes(run)
    full = windows(rows, window, lambda r: paid(r, cfg))
    delivered = windows(rows, window, lambda r: r["small"] + r["big"])
    fixed_from = full_price_from(cfg)
    fixed = [(a, v) for a, v in full if a >= fixed_from]
    if not fixed:
        return f"| {run.name} | {fixed_from} | no whole window at the final reward | | | | | |"
    fall, peak_at, trough_at = largest_fall(fixed)
    d_fall, d_peak, d_trough = largest_fall(delivered)
    values = dict(fixed)
    gain = max(v for _, v in full) - full[0][1]
    share = f"{100 * fall / gain:.0f}%" if gain > 0 else "-"
    return (
        f"| {run.name} | {fixed_from} | {full[0][1]:.1f} | {max(values.values()):.1f} | {fixed[-1][1]:.1f} "
        f"| {fall:.1f}: {values[peak_at]:.1f} to {values[trough_at]:.1f} ({peak_at} to {trough_at}) | {share} "
        f"| {d_fall:.1f} ({d_peak} to {d_trough}) |"
    )


def series(run: Path, window: int) -> list[str]:
    """One line per whole window: deliveries, collisions, the env's return,
    the mean price the window paid and the return at each episode's own
    price, and the return at the full price."""
    cfg, rows = config(run), episodes(run)
    full = cfg.get("collision_penalty", 0.0)
    lines = [
        "| episodes | small | big | collisions | env return | mean price | paid at its price | paid at the full price |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for a in range(0, len(rows) - window + 1, window):
        w = rows[a : a + window]
        prices = [full * price_share(cfg, a + i) for i in range(window)]
        at_price = [paid(r, cfg, p) for r, p in zip(w, prices)]
        m = lambda k: sum(r[k] for r in w) / window  # noqa: E731
        lines.append(
            f"| {a}-{a + window - 1} | {m('small'):.1f} | {m('big'):.2f} | {m('collisions'):.1f} "
            f"| {m('mean_episode_reward'):.1f} | {sum(prices) / window:.0f} | {sum(at_price) / window:.1f} "
            f"| {sum(paid(r, cfg) for r in w) / window:.1f} |"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders")
    ap.add_argument("--window", type=int, default=250, help="episodes per window")
    ap.add_argument("--series", action="store_true", help="print each run's windows instead of one row per run")
    args = ap.parse_args()
    if args.window < 1:
        sys.exit("return-falls.py: --window must be at least 1")
    rows = []
    for run in args.runs:
        try:
            rows.append("\n".join([f"{run.name}:", "", *series(run, args.window), ""]) if args.series else row(run, args.window))
        except (OSError, json.JSONDecodeError) as e:
            sys.exit(f"return-falls.py: {run}: {e}")
        except KeyError as e:
            sys.exit(f"return-falls.py: {run}: a metrics record or config.json has no {e}")
    if args.series:
        print("\n".join(rows).rstrip())
        return
    print(
        "| run | final reward from | first window | best window after | last window "
        "| largest fall after (windows) | share of the gain | deliveries' largest fall (windows) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
