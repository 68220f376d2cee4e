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

    scripts/protocols-table.py docs/lab/five-uav*/eval/*.json

With `--versus A B` it prints instead the difference of protocol A's
seed means from protocol B's for each measure, with Welch's 95%
interval (unequal variances, Welch-Satterthwaite degrees of freedom):
the issue's "difference between them and its confidence interval".

    scripts/protocols-table.py docs/lab/five-uav*/eval/*.json \
        --versus fmaac-pairs-pairdrive maac-pairs-pairdrive

With `--ablation SPEC` it prints the ablation table: for each lever that
SPEC (a JSON list, docs/lab/ablation.json) names with the protocol it
is on in and the one it is off in, both sides' seed means of every
measure, the worst seed's Score, and on minus off of Score, big cargo and
collisions with Welch's 95% interval. The table is generated so that a
new run changes it by a line of SPEC, never by hand-copied figures.

    scripts/protocols-table.py docs/lab/five-uav*/eval/*.json \
        --ablation docs/lab/ablation.json

With `--write PAGE` the tables go into PAGE instead of stdout: the
protocols table, and with `--ablation` the ablation table too, each
replacing the table in PAGE that starts with the same header line (so a
results page is brought up to date by one command after new runs). The
page is rewritten atomically; a header that is missing or appears twice
is an error and leaves it as it was.

    scripts/protocols-table.py docs/lab/five-uav*/eval/*.json \
        --ablation docs/lab/ablation.json --write docs/lab/README.md

Needs only the standard library.
"""

import argparse
import json
import math
import os
import re
import statistics
import sys
from pathlib import Path

# The planner is `heuristic` in evaluations written before it was renamed.
BASELINES = ("planner", "heuristic", "random")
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


# The measures of both tables: label, evaluation key, decimals.
MEASURES = (
    ("Score", "score_mean", 2),
    ("small", "small_mean", 2),
    ("big", "big_mean", 2),
    ("collisions", "collisions_mean", 1),
    ("Score per 1000 m", "score_per_1000m_mean", 2),
)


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
        "planner" if protocol in ("planner", "heuristic") else protocol,
        str(len(evals)),
        *(mean_sd(key, digits) for _, key, digits in MEASURES),
        worst_cell,
        "" if protocol in BASELINES else bars_met(evals, planner),
    ]
    return "| " + " | ".join(cells) + " |"


def incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b), by its continued
    fraction (modified Lentz), on the side of x where it converges fast."""
    if x <= 0.0 or x >= 1.0:
        return 0.0 if x <= 0.0 else 1.0
    if x > (a + 1.0) / (a + b + 2.0):
        return 1.0 - incomplete_beta(b, a, 1.0 - x)
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    f = d
    for m in range(1, 300):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            f *= c * d
        if abs(c * d - 1.0) < 1e-15:
            break
    return math.exp(log_front) * f / a


def t_quantile(p: float, df: float) -> float:
    """Student's t quantile for 0.5 < p < 1 and real df > 0, by bisection
    on the CDF 1 - I_{df/(df+t^2)}(df/2, 1/2) / 2."""
    lo, hi = 0.0, 1e7
    for _ in range(200):
        mid = (lo + hi) / 2
        cdf = 1.0 - 0.5 * incomplete_beta(df / 2, 0.5, df / (df + mid * mid))
        lo, hi = (mid, hi) if cdf < p else (lo, mid)
    return (lo + hi) / 2


def welch(xs: list[float], ys: list[float]) -> tuple[float, float, float]:
    """mean(xs) - mean(ys) and its Welch 95% interval."""
    diff = statistics.mean(xs) - statistics.mean(ys)
    va, vb = statistics.variance(xs) / len(xs), statistics.variance(ys) / len(ys)
    if va + vb == 0.0:
        return diff, diff, diff
    df = (va + vb) ** 2 / (va**2 / (len(xs) - 1) + vb**2 / (len(ys) - 1))
    half = t_quantile(0.975, df) * math.sqrt(va + vb)
    return diff, diff - half, diff + half


def versus(found: dict, a: str, b: str) -> None:
    """The table of A - B for each measure."""
    for name in (a, b):
        if name not in found:
            raise SystemExit(f"--versus: no evaluation of protocol {name!r} among the files (found: {', '.join(sorted(found))})")
        if len(found[name]) < 2:
            raise SystemExit(f"--versus: {name} has {len(found[name])} seed; Welch's interval needs at least 2")
    print(f"| measure | {a} | {b} | difference (Welch's 95%) | relative to {b} |")
    print("|---|---:|---:|---|---:|")
    for label, key, digits in MEASURES:
        xs = [e[key] for e in found[a].values()]
        ys = [e[key] for e in found[b].values()]
        mean_x, mean_y = statistics.mean(xs), statistics.mean(ys)
        rel = f"{100 * (mean_x - mean_y) / mean_y:+.0f}%" if mean_y != 0 else ""
        print(f"| {label} | {mean_x:.{digits}f} | {mean_y:.{digits}f} | {interval(xs, ys, digits)} | {rel} |")


def interval(xs: list[float], ys: list[float], digits: int) -> str:
    """A - B with Welch's 95% interval, or the difference alone where a
    side has one seed (no spread to build an interval from)."""
    f = lambda v: f"{v:+.{digits}f}"
    if len(xs) < 2 or len(ys) < 2:
        return f"{f(statistics.mean(xs) - statistics.mean(ys))} (one seed: no interval)"
    diff, lo, hi = welch(xs, ys)
    return f"{f(diff)} ({f(lo)} to {f(hi)})"


ABLATION_KEYS = ("lever", "learner", "measured_in", "on", "off")


def read_ablation(path: str) -> list[dict]:
    """The ablation's rows from SPEC, each checked for the keys it needs."""
    try:
        rows = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise SystemExit(f"--ablation: cannot read {path}: {e}")
    if not isinstance(rows, list):
        raise SystemExit(f"--ablation: {path} must hold a JSON list of rows")
    for i, r in enumerate(rows):
        missing = [k for k in ABLATION_KEYS if not isinstance(r, dict) or not isinstance(r.get(k), str)]
        if missing:
            raise SystemExit(f"--ablation: {path} row {i}: needs the text fields {', '.join(missing)}")
    return rows


def ablation(found: dict, rows: list[dict], path: str) -> list[str]:
    """Two lines per lever, on and off; the differences on the first."""
    diffs = [m for m in MEASURES if m[0] in ("Score", "big", "collisions")]
    lines = ["| lever | learner | measured in | side | seeds | Score (worst seed) | small | big | collisions | Score per 1000 m "
             + "".join(f"| {label}, on − off (Welch's 95%) " for label, _, _ in diffs) + "|",
             "|---|---|---|---|---:|---:|---:|---:|---:|---:" + "|---" * len(diffs) + "|"]
    for i, r in enumerate(rows):
        for side in ("on", "off"):
            if r[side] not in found:
                raise SystemExit(f"--ablation: {path} row {i} ({r['lever']}, {r['learner']}): "
                                 f"no evaluation of its {side!r} protocol {r[side]!r}")
        for side in ("on", "off"):
            evals = list(found[r[side]].values())
            mean = lambda key: statistics.mean(e[key] for e in evals)
            worst = min(e["score_mean"] for e in evals)
            score = f"{mean('score_mean'):.2f}" + (f" ({worst:.2f})" if len(evals) > 1 else "")
            cells = [r["lever"], r["learner"], r["measured_in"]] if side == "on" else ["", "", ""]
            cells += [f"{side}: `{r[side]}`", str(len(evals)), score,
                      *(f"{mean(key):.{d}f}" for _, key, d in MEASURES[1:])]
            if side == "on":
                other = list(found[r["off"]].values())
                cells += [interval([e[k] for e in evals], [e[k] for e in other], d) for _, k, d in diffs]
            else:
                cells += [""] * len(diffs)
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def protocols(found: dict) -> list[str]:
    """One row per protocol, the planner and random play last."""
    planner = found.get("planner", found.get("heuristic", {})).get(None)
    lines = ["| protocol | seeds | Score | small | big | collisions | Score per 1000 m | worst seed: Score, big, collisions | bars met |",
             "|---|---:|---:|---:|---:|---:|---:|---|---|"]
    learned = sorted(p for p in found if p not in BASELINES)
    lines += [row(p, found[p], planner) for p in learned + [b for b in BASELINES if b in found]]
    return lines


def splice(page: str, table: list[str]) -> str:
    """PAGE with the table that starts with TABLE's header line (and runs
    to the next blank line) replaced by TABLE."""
    header = table[0] + "\n"
    lines = page.splitlines(keepends=True)
    starts = [i for i, line in enumerate(lines) if line == header]
    if len(starts) != 1:
        where = "is not in" if not starts else f"appears {len(starts)} times in"
        raise SystemExit(f"--write: the table header {table[0]!r} {where} the page")
    end = starts[0]
    while end < len(lines) and lines[end].strip():
        end += 1
    return "".join(lines[: starts[0]]) + "\n".join(table) + "\n" + "".join(lines[end:])


def write(path: str, tables: list[list[str]]) -> None:
    """Splice every table into the page at PATH, then replace the page in
    one rename, so a failed run leaves it as it was."""
    try:
        page = Path(path).read_text()
    except OSError as e:
        raise SystemExit(f"--write: cannot read {path}: {e}")
    for table in tables:
        page = splice(page, table)
    tmp = Path(path).with_name(Path(path).name + ".tmp")
    tmp.write_text(page)
    os.replace(tmp, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("evals", nargs="+", help="evaluation JSON files (trainer compare's eval/ folders)")
    ap.add_argument("--versus", nargs=2, metavar=("A", "B"), help="print protocol A minus protocol B with Welch's 95%% interval instead")
    ap.add_argument("--ablation", metavar="SPEC", help="print the ablation table of the levers SPEC (a JSON list) names instead")
    ap.add_argument("--write", metavar="PAGE", help="replace the protocols table (and with --ablation the ablation table) in PAGE instead of printing")
    args = ap.parse_args()
    if args.versus and (args.ablation or args.write):
        ap.error("--versus prints a table of its own; ask for it without --ablation or --write")
    found = load(args.evals)
    if args.versus:
        versus(found, *args.versus)
        return
    spec = ablation(found, read_ablation(args.ablation), args.ablation) if args.ablation else None
    if args.write:
        write(args.write, [protocols(found)] + ([spec] if spec else []))
        return
    print("\n".join(spec if spec else protocols(found)))


if __name__ == "__main__":
    main()
