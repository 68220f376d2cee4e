#!/usr/bin/env python3
"""What the attention critic's two mixing layers do in a run, from its
metrics.jsonl: the attention's mean entropy (nats; ln of the number of
other UAVs is uniform attention, which averages them) and the fraction of
non-zero F-MAAC dissimilarity (DV) weights, over the last episodes, and
the last episode whose DV weights were not all zero.

    scripts/critic-signals.py runs/five-uav/fmaac-pairs-pairdrive-15k-s{1,2,3} [--last 200]

Needs only the standard library.
"""

import argparse
import json
import math
from pathlib import Path


def mean(xs: list[float]) -> float | None:
    return sum(xs) / len(xs) if xs else None


def cell(x: float | None, digits: int) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders")
    ap.add_argument("--last", type=int, default=200, help="episodes at the end to average")
    args = ap.parse_args()
    if args.last < 1:
        raise SystemExit("--last must be at least 1")
    print("| run | UAVs | attention entropy | uniform (ln(UAVs - 1)) | non-zero DV weights | last episode with a non-zero DV weight |")
    print("|---|---:|---:|---:|---:|---:|")
    for run in args.runs:
        log = run / "metrics.jsonl"
        try:
            records = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
            uavs = json.loads((run / "config.json").read_text())["env"]["num_agents"]
        except (OSError, ValueError, KeyError) as e:
            raise SystemExit(f"{run}: not a readable run folder ({e})")
        tail = records[-args.last :]
        entropy = mean([r["attention_entropy"] for r in tail if r.get("attention_entropy") is not None])
        dv = mean([r["dissimilarity_nonzero"] for r in tail if r.get("dissimilarity_nonzero") is not None])
        nonzero = [r["episode"] for r in records if r.get("dissimilarity_nonzero")]
        last_nonzero = str(nonzero[-1]) if nonzero else ("never" if dv is not None else "-")
        uniform = math.log(uavs - 1) if uavs > 1 else None
        print(f"| {run.name} | {uavs} | {cell(entropy, 4)} | {cell(uniform, 4)} | {cell(dv, 5)} | {last_nonzero} |")


if __name__ == "__main__":
    main()
