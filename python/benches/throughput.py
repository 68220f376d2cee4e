"""Throughput of the Python package against the native environment, measured
in the same run: `VecEnv` (256 environments x 5 UAVs), `parallel_env()`
(one environment through PettingZoo's dict API) and `trainer bench env` (one
thread, no Python).

    python python/benches/throughput.py [--trainer PATH] [--envs 256] [--threads N] [--json]

An env step is one step of one environment (all its UAVs). Random actions
are drawn before the clock starts; each figure is the best of --repeats
timed rounds. The targets (issue: fmaac for Python) are printed beside
the figures: VecEnv at least 1,000,000 env steps/s and at least 70% of
the native single-thread figure times the threads, parallel_env at least
30,000.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

import fmaac

REPO = pathlib.Path(__file__).resolve().parents[2]


def find_trainer(given: str | None) -> str:
    """The native trainer binary: --trainer, FMAAC_TRAINER, PATH, or the
    release build under CARGO_TARGET_DIR or target/."""
    candidates = [given, os.environ.get("FMAAC_TRAINER"), shutil.which("trainer")]
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    candidates.append(str(target / "release" / "trainer"))
    for c in candidates:
        if c and os.access(c, os.X_OK):
            return c
    sys.exit("bench.py: no trainer binary found; build it with `cargo build --release --bin trainer` or pass --trainer PATH")


def native(trainer: str, steps: int) -> float:
    out = subprocess.run([trainer, "bench", "env", "--json", "--steps", str(steps)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["env_steps_per_sec"]


def vec_env(envs: int, threads: int | None, steps: int, repeats: int) -> tuple[float, int]:
    venv = fmaac.VecEnv(envs, seed=0, threads=threads)
    venv.reset()
    actions = np.random.default_rng(0).integers(0, fmaac.NUM_ACTIONS, size=(64, envs, venv.num_agents))
    for k in range(20):
        venv.step(actions[k % 64])
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(steps):
            venv.step(actions[k % 64])
        best = max(best, envs * steps / (time.perf_counter() - start))
    return best, venv.threads


def parallel(steps: int, repeats: int) -> float:
    env = fmaac.parallel_env(episode_len=steps + 1)
    agents = env.possible_agents
    actions = np.random.default_rng(0).integers(0, fmaac.NUM_ACTIONS, size=(steps, len(agents))).tolist()
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=0)
        dicts = [dict(zip(agents, row)) for row in actions]
        start = time.perf_counter()
        for d in dicts:
            env.step(d)
        best = max(best, steps / (time.perf_counter() - start))
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trainer", help="path of the trainer binary")
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--threads", type=int, default=None, help="VecEnv threads [default: one per core]")
    p.add_argument("--steps", type=int, default=1000, help="VecEnv calls per round")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()

    trainer = find_trainer(args.trainer)
    native_sps = max(native(trainer, 300_000) for _ in range(args.repeats))
    vec_sps, threads = vec_env(args.envs, args.threads, args.steps, args.repeats)
    vec_one, _ = vec_env(args.envs, 1, args.steps // 2, args.repeats)
    pz_sps = parallel(3000, args.repeats)
    result = {
        "native_env_steps_per_sec": native_sps,
        "vecenv_env_steps_per_sec": vec_sps,
        "vecenv_threads": threads,
        "vecenv_one_thread_env_steps_per_sec": vec_one,
        "vecenv_ratio": vec_sps / (native_sps * threads),
        "vecenv_one_thread_ratio": vec_one / native_sps,
        "parallel_env_steps_per_sec": pz_sps,
        "build": fmaac.build_info(),
        "envs": args.envs,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    ok = lambda good: "ok" if good else "below target"  # noqa: E731
    print(f"native trainer bench env (1 thread):        {native_sps:12,.0f} env steps/s")
    print(
        f"VecEnv {args.envs} x 5 UAVs, {threads} threads:         {vec_sps:12,.0f} env steps/s"
        f"  ({ok(vec_sps >= 1e6)}: 1,000,000)"
    )
    print(
        f"  ratio to native x {threads} threads:               {result['vecenv_ratio']:12.2f}"
        f"  ({ok(result['vecenv_ratio'] >= 0.7)}: 0.70)"
    )
    print(f"VecEnv, 1 thread:                           {vec_one:12,.0f} env steps/s  (ratio {result['vecenv_one_thread_ratio']:.2f})")
    print(f"parallel_env() (PettingZoo dicts):          {pz_sps:12,.0f} env steps/s  ({ok(pz_sps >= 3e4)}: 30,000)")
    print(f"build: {result['build']}")


if __name__ == "__main__":
    main()
