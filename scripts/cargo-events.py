#!/usr/bin/env python3
"""Counts what happens to cargo in a policy's episodes: pick-ups, big-cargo
first holders, pairs, deliveries, drops and collisions, per 3000-step
episode (greedy, seeds 0..N-1, the policy's decision period), so a run that
carries little big cargo shows where the chain breaks. Contacts between
UAVs are also counted by where they begin (within 2.5 m of the small hub,
of the big hub, or elsewhere) and by what the two UAVs hold, so a policy
that crowds a hub shows it; contacts with buildings by what the UAV holds.

    scripts/cargo-events.py runs/five-uav/maac-all-s1/policy.safetensors [--episodes 5]
    scripts/cargo-events.py planner

Needs the `fmaac` Python package (`pip install ./python`).
"""

import argparse
import collections

import numpy as np

import fmaac

HELD = ("none", "small", "big")
NEAR_HUB = 2.5  # metres


def held_by(obs: np.ndarray, u: int, layout: dict) -> str:
    """What UAV u holds, read from its INS cargo one-hot."""
    ins = layout["ins"][0]
    return HELD[int(np.argmax(obs[u, ins + 6 : ins + 9]))]


def place_of_contact(obs: np.ndarray, u: int, j: int, layout: dict, metres: float) -> tuple[str, str]:
    """Where a contact between UAVs u and j begins, and what they hold, read
    from their observations: INS position and cargo one-hot, RADAR hub
    positions; `metres` is the position unit (half the map side for scaled
    observations)."""
    ins, radar = layout["ins"][0], layout["radar"][0] + 7 * layout["radar_slots"]
    big_hub, small_hub = obs[u, radar : radar + 3], obs[u, radar + 3 : radar + 6]
    near = lambda hub: min(metres * np.linalg.norm(obs[x, ins : ins + 3] - hub) for x in (u, j)) < NEAR_HUB
    where = "small hub" if near(small_hub) else "big hub" if near(big_hub) else "elsewhere"
    held = "-".join(sorted(held_by(obs, x, layout) for x in (u, j)))
    return where, held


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
    resolved = fmaac.Env(config).config
    metres = 0.5 * resolved["map_size"] if resolved["obs_scaling"] == "scaled" else 1.0
    counts: collections.Counter[str] = collections.Counter()
    places: collections.Counter[tuple[str, str]] = collections.Counter()
    buildings: collections.Counter[str] = collections.Counter()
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
                    if "uav" in e["with"]:
                        places[place_of_contact(obs, e["uav"], e["with"]["uav"], env.layout, metres)] += 1
                    else:
                        buildings[held_by(obs, e["uav"], env.layout)] += 1
                counts[kind] += 1
    print(f"{args.policy}: per episode of {args.steps} steps, mean of {args.episodes}")
    for kind, n in sorted(counts.items()):
        print(f"  {kind:20} {n / args.episodes:8.2f}")
    first = counts["big_first_holder"]
    if first:
        print(f"  first holds that found a partner: {counts['big_paired'] / first:.0%}; "
              f"pairs that delivered: {counts['big_delivered'] / max(counts['big_paired'], 1):.0%}")
    if places:
        print("  UAV contacts by place and what the two hold (each counted per UAV, as collision_uav):")
        for (where, held), n in places.most_common():
            print(f"    {where:10} {held:12} {n / args.episodes:8.2f}")
    if buildings:
        print("  building contacts by what the UAV holds:")
        for held, n in buildings.most_common():
            print(f"    {held:23} {n / args.episodes:8.2f}")


if __name__ == "__main__":
    main()
