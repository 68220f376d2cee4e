"""``python -m fmaac.tune``: the paper's experiments and flag sweeps on Ray.

    python -m fmaac.tune fig9 --address auto --seeds 1,2,3 --episodes 2000
    python -m fmaac.tune --sweep sweep.json --address auto --asha

Every (learner, seed) or sweep point is a Tune trial: :func:`fmaac.train`
in the trial's worker, or one ``trainer train`` process when a ``trainer``
binary is at hand (``--trainer``, ``$FMAAC_TRAINER``, PATH). Afterwards
``trainer experiment`` (for fig9, fig10, table7) or ``trainer compare``
(for a sweep) draws the curves and evaluates the policies over the
finished run folders, exactly as on one machine; without the binary the
command to run is printed instead.
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys

from fmaac.tune.plans import EXPERIMENTS, experiment_trials, load_sweep, sweep_trials
from fmaac.tune.runner import run_trials
from fmaac.tune.trainable import find_trainer


def parse_seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be comma-separated integers, got {text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError("give at least one seed")
    return seeds


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m fmaac.tune", description=__doc__.split("\n\n")[0])
    p.add_argument(
        "what", nargs="?", choices=[*EXPERIMENTS, "sweep"], help="a paper experiment, or `sweep` (implied by --sweep FILE)"
    )
    p.add_argument("--address", help="Ray cluster address (`auto` to join the running cluster) [default: start a local Ray]")
    p.add_argument("--trainer", help="the trainer binary [default: $FMAAC_TRAINER, or `trainer` on PATH; none: train in-process]")
    p.add_argument("--out", type=pathlib.Path, help="run folders and results [default: runs/<what>]; on a cluster, a shared folder")
    p.add_argument("--storage", type=pathlib.Path, help="Tune's storage path [default: <out>/tune]")
    p.add_argument("--cpus-per-trial", type=float, default=1.0)
    p.add_argument("--gpus-per-trial", type=float, default=0.0, help="for trainers built with --features wgpu and --device wgpu")
    p.add_argument("--max-failures", type=int, default=3, help="restarts of a trial whose process or node died")
    p.add_argument("--asha", action="store_true", help="stop lagging trials early (ASHA on mean episode reward)")
    p.add_argument("--poll", type=float, default=1.0, help="seconds between reads of each run's metrics")
    e = p.add_argument_group("experiments (fig9, fig10, table7), as `trainer experiment` takes them")
    e.add_argument("--seeds", type=parse_seeds, default=[1, 2])
    e.add_argument("--episodes", type=int, help="training episodes per run [default: the paper's]")
    e.add_argument("--envs", type=int, default=1)
    e.add_argument("--episode-len", type=int, default=1000)
    e.add_argument("--eval-episodes", type=int, default=100)
    e.add_argument("--eval-steps", type=int, default=3000)
    e.add_argument("--no-compare", action="store_true", help="train only; skip the curves and the evaluation")
    s = p.add_argument_group("sweeps")
    s.add_argument("--sweep", type=pathlib.Path, help="JSON file: base flags, grid, random draws, samples")
    s.add_argument("--sweep-seed", type=int, default=0, help="seed of the sweep's random draws")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.what is None:
        if args.sweep is None:
            p.error("name an experiment (fig9, fig10, table7) or give --sweep FILE")
        args.what = "sweep"
    try:
        trainer = find_trainer(args.trainer, required=False)
        out = (args.out or pathlib.Path("runs") / args.what).resolve()
        if args.what == "sweep":
            if not args.sweep:
                raise ValueError("sweep needs --sweep FILE")
            trials = sweep_trials(load_sweep(args.sweep), args.sweep_seed)
        else:
            trials = experiment_trials(args.what, args.seeds, args.episodes, args.envs, args.episode_len)
    except (ValueError, FileNotFoundError) as e:
        print(f"fmaac.tune: {e}", file=sys.stderr)
        return 2

    import ray

    if not ray.is_initialized():
        ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    results = run_trials(
        trials,
        out,
        trainer,
        name=args.what,
        storage=args.storage,
        cpus_per_trial=args.cpus_per_trial,
        gpus_per_trial=args.gpus_per_trial,
        max_failures=args.max_failures,
        asha=args.asha,
        poll=args.poll,
    )
    failed = [r for r in results if r.error is not None]
    for r in failed:
        print(f"fmaac.tune: trial {r.config['trial']['name']} failed: {r.error}", file=sys.stderr)
    if failed or args.no_compare:
        return 1 if failed else 0
    eval_flags = ["--eval-episodes", str(args.eval_episodes), "--eval-steps", str(args.eval_steps), "--quiet"]
    if args.what == "sweep":
        # ASHA may have stopped some trials early: compare what they reached.
        cmd = [trainer, "compare", "--out", str(out / "compare"), *[str(out / t.name) for t in trials], *eval_flags]
    else:
        episodes = trials[0].episodes
        cmd = [trainer, "experiment", args.what, "--out", str(out), "--seeds", ",".join(map(str, args.seeds)),
               "--episodes", str(episodes), "--envs", str(args.envs), "--episode-len", str(args.episode_len), *eval_flags]
    if trainer is None:
        cmd[0] = "trainer"
        print("no trainer binary to compare the runs with (cargo build --release --bin trainer); then run:")
        print("$", " ".join(cmd))
        return 0
    print("$", " ".join(cmd))
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
