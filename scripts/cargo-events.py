#!/usr/bin/env python3
"""Counts what happens to cargo in a policy's episodes: pick-ups, big-cargo
first holders, pairs, deliveries, drops and collisions, per 3000-step
episode (greedy, seeds 0..N-1, the policy's decision period), so a run that
carries little big cargo shows where the chain breaks.

    scripts/cargo-events.py runs/five-uav/maac-all-s1/policy.safetensors [--episodes 5]
    scripts/cargo-events.py planner

Needs the `fmaac` Python package (`pip install ./python`).
"""

import argparse
import collections

import fmaac


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("policy", help="a policy file, or `planner`")
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    if args.policy == "planner":
        policy, config = fmaac.HeuristicPolicy(), {"episode_len": args.steps}
    else:
        policy = fmaac.Policy.load(args.policy)
        config = policy.env_config(episode_len=args.steps)
    k = policy.decision_period
    counts: collections.Counter[str] = collections.Counter()
    for seed in range(args.episodes):
        env = fmaac.Env(config)
        obs = env.reset(seed)
        actions = None
        for t in range(args.steps):
            if t % k == 0:
                actions = policy.act(obs, greedy=True)
            obs, _, _ = env.step(actions)
            for e in env.events():
                kind = e["type"]
                if kind == "collision":
                    kind += "_uav" if "uav" in e["with"] else "_building"
                counts[kind] += 1
    print(f"{args.policy}: per episode of {args.steps} steps, mean of {args.episodes}")
    for kind, n in sorted(counts.items()):
        print(f"  {kind:20} {n / args.episodes:8.2f}")
    first = counts["big_first_holder"]
    if first:
        print(f"  first holds that found a partner: {counts['big_paired'] / first:.0%}; "
              f"pairs that delivered: {counts['big_delivered'] / max(counts['big_paired'], 1):.0%}")


if __name__ == "__main__":
    main()
