#!/usr/bin/env python3
"""Small cargo, big cargo and collisions per training episode of runs,
averaged over windows of episodes (from their metrics.jsonl), as a
markdown table: one row per run, one `small/big/collisions` cell per
window. It shows when a run gives its deliveries up and whether they
come back, which the last episodes alone (`trainer summarize`) hide.

    scripts/training-windows.py runs/five-uav/fmaac-pairs-pairdrive-wd0-crash90-s{1,2,3} [--window 1000] [--from 3000]

Needs only the standard library.
"""

import argparse
import json
import sys
from pathlib import Path

from metrics_log import episodes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders")
    ap.add_argument("--window", type=int, default=1000, help="episodes per window")
    ap.add_argument("--from", dest="start", type=int, default=0, help="the first window's first episode (0-based)")
    args = ap.parse_args()
    if args.window < 1 or args.start < 0:
        sys.exit("training-windows.py: --window must be at least 1 and --from at least 0")
    table, longest = [], 0
    for run in args.runs:
        try:
            rows = episodes(run)
        except (OSError, json.JSONDecodeError) as e:
            sys.exit(f"training-windows.py: {run}: {e}")
        cells = []
        for a in range(args.start, len(rows), args.window):
            w = rows[a : a + args.window]
            mean = lambda k: sum(r[k] for r in w) / len(w)  # noqa: E731
            cells.append(f"{mean('small'):.1f}/{mean('big'):.2f}/{mean('collisions'):.0f}")
        longest = max(longest, len(cells))
        table.append((run.name, cells))
    heads = [f"{(args.start + i * args.window) / 1000:g}k" for i in range(longest)]
    print("| run | " + " | ".join(heads) + " |")
    print("|---|" + "---|" * longest)
    for name, cells in table:
        print(f"| {name} | " + " | ".join(cells + [""] * (longest - len(cells))) + " |")


if __name__ == "__main__":
    main()
