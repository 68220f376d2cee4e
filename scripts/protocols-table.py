#!/usr/bin/env python3
"""One row per training protocol from the evaluations that `trainer compare`
and `trainer eval --json` wrote: the mean over its seeds and the worst seed,
so protocols evaluated in different sections can be read side by side.

A protocol is a run's directory name without its `-sN` seed suffix
(`maac-big20-crash60at3000-s2` -> `maac-big20-crash60at3000`); the same run
evaluated in several folders counts once, and so does a run evaluated under
two names (the same Score, movement and collisions to the last digit): it
is kept under the alphabetically first, except in a protocol named
`...-select` (`trainer select`'s choice of checkpoint per seed), whose
files are by design checkpoints other protocols may have evaluated too. The last column says which of the
five-UAV task's bars the protocol's means meet: big cargo >= 6, collisions <= 30, Score
>= the planner's. Only evaluations of the paper's
protocol on the default scene are read (greedy, 100 episodes x 3000 steps,
seeds 0-99, 5 UAVs); anything else is skipped with a note on stderr. The
planner and random play come last, as the rows to beat.

    scripts/protocols-table.py docs/results/five-uav*/eval/*.json

Needs only the standard library.
"""

import argparse
import json
import re
import statistics
import sys
from pathlib import Path

BASELINES = ("heuristic", "random")
PROTOCOL = {"seed": 0, "episodes": 100, "steps": 3000}


def run_name(policy: str) -> str:
    """The run's directory name, or the baseline's own name."""
    p = Path(policy)
    return p.parent.name if p.name.endswith(".safetensors") else policy


def protocol_of(run: str) -> tuple[str, int | None]:
    """(protocol, seed) of a run name; baselines have no seed."""
    m = re.fullmatch(r"(.+)-s(\d+)", run)
    return (m.group(1), int(m.group(2))) if m else (run, None)


def is_paper_protocol(e: dict) -> bool:
    env = e.get("env", {})
    greedy = e.get("mode") == "greedy" or e.get("policy") == "random"
    return greedy and all(e.get(k) == v for k, v in PROTOCOL.items()) and env.get("num_agents") == 5


def fingerprint(e: dict) -> tuple:
    return (e["score_mean"], e["movement_mean"], e["collisions_mean"])


def load(paths: list[str]) -> dict[str, dict[int | None, dict]]:
    """Evaluations by protocol and seed; a run seen twice must agree."""
    found: dict[str, dict[int | None, dict]] = {}
    for path in sorted(paths):
        e = json.loads(Path(path).read_text())
        if not is_paper_protocol(e):
            print(f"skipped {path}: not the paper's protocol on 5 UAVs", file=sys.stderr)
            continue
        protocol, seed = protocol_of(run_name(e["policy"]))
        seen = found.setdefault(protocol, {}).get(seed)
        if seen is not None and seen["score_mean"] != e["score_mean"]:
            raise SystemExit(f"{path}: {protocol} seed {seed} was evaluated before with another Score")
        found[protocol][seed] = e
    # One policy under two run names: keep the first name.
    owner: dict[tuple, tuple[str, int | None]] = {}
    for protocol in sorted(found):
        for seed, e in list(found[protocol].items()):
            key = fingerprint(e)
            if protocol in BASELINES or protocol.endswith("-select"):
                continue
            if key in owner:
                print(f"skipped {protocol} seed {seed}: the same evaluation as {owner[key][0]} seed {owner[key][1]}", file=sys.stderr)
                del found[protocol][seed]
            else:
                owner[key] = (protocol, seed)
    return {p: runs for p, runs in found.items() if runs}


def bars_met(evals: list[dict], planner: dict | None) -> str:
    """Which of the bars the means meet."""
    mean = lambda k: statistics.mean(e[k] for e in evals)
    met = []
    if mean("big_mean") >= 6:
        met.append("big")
    if mean("collisions_mean") <= 30:
        met.append("collisions")
    if planner is not None and mean("score_mean") >= planner["score_mean"]:
        met.append("Score")
    return ", ".join(met) or "none"


def row(protocol: str, runs: dict[int | None, dict], planner: dict | None) -> str:
    evals = [runs[s] for s in sorted(runs, key=lambda s: -1 if s is None else s)]

    def mean_sd(key: str, digits: int) -> str:
        xs = [e[key] for e in evals]
        sd = f" ± {statistics.stdev(xs):.{digits}f}" if len(xs) > 1 else ""
        return f"{statistics.mean(xs):.{digits}f}{sd}"

    worst = min(evals, key=lambda e: e["score_mean"])
    seed = protocol_of(run_name(worst["policy"]))[1]
    worst_cell = "" if len(evals) == 1 else f"s{seed}: {worst['score_mean']:.2f}, {worst['big_mean']:.2f}, {worst['collisions_mean']:.1f}"
    cells = [
        "planner" if protocol == "heuristic" else protocol,
        str(len(evals)),
        mean_sd("score_mean", 2),
        mean_sd("small_mean", 2),
        mean_sd("big_mean", 2),
        mean_sd("collisions_mean", 1),
        mean_sd("score_per_1000m_mean", 2),
        worst_cell,
        "" if protocol in BASELINES else bars_met(evals, planner),
    ]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("evals", nargs="+", help="evaluation JSON files (trainer compare's eval/ folders)")
    args = ap.parse_args()
    found = load(args.evals)
    planner = found.get("heuristic", {}).get(None)
    print("| protocol | seeds | Score | small | big | collisions | Score per 1000 m | worst seed: Score, big, collisions | bars met |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---|")
    learned = sorted(p for p in found if p not in BASELINES)
    for p in learned + [b for b in BASELINES if b in found]:
        print(row(p, found[p], planner))


if __name__ == "__main__":
    main()
