"""The Tune trainable: one run per trial, trained by :func:`fmaac.train` in
the trial's worker process, or by a ``trainer train`` process when a
``trainer`` binary is given (``--trainer``, ``$FMAAC_TRAINER``).

Exactly-once reporting across restarts: the trainable reports an episode to
Tune only once the trainer has checkpointed past it, and attaches a Tune
checkpoint (a cursor: episodes reported) to the last episode of each
checkpointed block. A trial that Tune restarts after its process died
continues the trainer with ``--resume`` (which replays the episodes since
the trainer's checkpoint and truncates ``metrics.jsonl`` to it) and its
reports from the cursor, so every episode reaches Tune once and
``metrics.jsonl`` holds each once. Episodes after the last checkpoint are
reported when the trainer exits cleanly.
"""

from __future__ import annotations

import ctypes
import json
import os
import pathlib
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

CHECKPOINT = "checkpoint.safetensors"
METRICS = "metrics.jsonl"
CONFIG = "config.json"


def find_trainer(given: str | None = None, required: bool = True) -> str | None:
    """The ``trainer`` binary: ``given`` (only it, when given),
    ``$FMAAC_TRAINER``, or ``trainer`` on PATH; without one, None unless
    ``required``."""
    if given is not None:
        if not os.access(given, os.X_OK):
            raise FileNotFoundError(f"no trainer binary at {given} (--trainer)")
        return os.path.abspath(given)
    for candidate in (os.environ.get("FMAAC_TRAINER"), shutil.which("trainer")):
        if candidate and os.access(candidate, os.X_OK):
            return os.path.abspath(candidate)
    if not required:
        return None
    raise FileNotFoundError(
        "no trainer binary: pass --trainer PATH, set FMAAC_TRAINER, or put `trainer` on PATH "
        "(cargo build --release --bin trainer)"
    )


def checkpoint_episodes(run: pathlib.Path) -> int:
    """Episodes a run's checkpoint holds (0 without one), read from the
    SafeTensors header the trainer writes (`state.progress.episodes`)."""
    path = run / CHECKPOINT
    try:
        with open(path, "rb") as f:
            (size,) = struct.unpack("<Q", f.read(8))
            header = json.loads(f.read(size))
        return int(json.loads(header["__metadata__"]["state"])["progress"]["episodes"])
    except FileNotFoundError:
        return 0
    except (KeyError, ValueError, struct.error) as e:
        raise RuntimeError(f"{path} is not a trainer checkpoint: {e}") from None


def read_episodes(run: pathlib.Path) -> list[dict]:
    """The complete lines of a run's metrics log."""
    try:
        text = (run / METRICS).read_text()
    except FileNotFoundError:
        return []
    return [json.loads(line) for line in text.splitlines(keepends=True) if line.endswith("\n")]


def tune_metrics(record: dict) -> dict:
    """One metrics line as Tune results: its numbers (``episode`` is Tune's
    time attribute for schedulers)."""
    return {k: v for k, v in record.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def command(trainer: str, run: pathlib.Path, args: list[str], episodes: int) -> list[str]:
    """The trainer command for the run folder's state: continue it if it
    has a checkpoint, else start it afresh (clearing a run that stopped
    before its first checkpoint, which saved nothing)."""
    tail = ["--quiet", "--final-eval", "0"]
    if (run / CHECKPOINT).exists():
        return [trainer, "train", "--resume", "--out", str(run), "--episodes", str(episodes), *tail]
    for name in (CONFIG, METRICS):
        (run / name).unlink(missing_ok=True)
    return [trainer, "train", *args, "--out", str(run), *tail]


def _die_with_parent() -> None:
    """In the child: be killed when the trial's worker dies (Linux), so a
    stopped or failed trial leaves no trainer behind."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def train_arguments(args: list[str]) -> dict:
    """A trial's ``trainer train`` flags as :func:`fmaac.train`'s arguments."""
    import argparse

    p = argparse.ArgumentParser(prog="trial", add_help=False, exit_on_error=False)
    for flag in ("--algo", "--config"):
        p.add_argument(flag)
    for flag in ("--seed", "--episodes", "--envs"):
        p.add_argument(flag, type=int)
    p.add_argument("--set", action="append", default=[])
    try:
        a = p.parse_args(args)
    except (argparse.ArgumentError, SystemExit) as e:
        raise ValueError(f"a trial's flags {args} are not trainer train's: {e}") from None
    settings = list(a.set) + ([f"envs={a.envs}"] if a.envs is not None else [])
    return {"algo": a.algo, "config": a.config or "default", "settings": settings, "seed": a.seed, "episodes": a.episodes}


class _Reporter:
    """Reports a run's episodes to Tune once each (see the module docs)."""

    def __init__(self, run: pathlib.Path, reported: int):
        self.run, self.reported = run, reported

    def up_to(self, saved: int) -> None:
        from ray import tune

        episodes = read_episodes(self.run)
        saved = min(saved, len(episodes))
        for i in range(self.reported, saved):
            metrics = tune_metrics(episodes[i])
            if i + 1 == saved:
                with tempfile.TemporaryDirectory() as d:
                    (pathlib.Path(d) / "cursor.json").write_text(json.dumps({"reported": saved}))
                    tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(d))
            else:
                tune.report(metrics)
        self.reported = max(self.reported, saved)


def _in_process(trial: dict, run: pathlib.Path, reporter: _Reporter) -> None:
    """Trains the trial with :func:`fmaac.train` in this process; a
    restarted trial resumes the folder's run from its checkpoint (a run
    stopped before its first starts again)."""
    import fmaac

    resume = (run / CHECKPOINT).exists()
    if not resume:
        for name in (CONFIG, METRICS):
            (run / name).unlink(missing_ok=True)
    kwargs = train_arguments(trial["args"])
    if resume:
        kwargs = {"episodes": trial["episodes"]}
    fmaac.train(**kwargs, out=run, resume=resume, progress=lambda view: reporter.up_to(checkpoint_episodes(run)))
    reporter.up_to(len(read_episodes(run)))


def trainable(config: dict) -> None:
    """Ray Tune function trainable. ``config``: ``trial`` (a dict from
    :meth:`Trial.as_config`), ``trainer`` (binary path, or None to train
    in this process), ``poll`` (seconds between reads of the log)."""
    from ray import tune

    trial, trainer, poll = config["trial"], config.get("trainer"), float(config.get("poll", 1.0))
    run = pathlib.Path(trial["run_dir"])
    run.mkdir(parents=True, exist_ok=True)
    reported = 0
    restored = tune.get_checkpoint()
    if restored is not None:
        with restored.as_directory() as d:
            reported = json.loads((pathlib.Path(d) / "cursor.json").read_text())["reported"]
    reporter = _Reporter(run, reported)
    if trainer is None:
        _in_process(trial, run, reporter)
    else:
        _subprocess(trial, run, trainer, poll, reporter)
    if reporter.reported < trial["episodes"]:
        raise RuntimeError(f"{run}: the run stopped after {reporter.reported} of {trial['episodes']} episodes")


def _subprocess(trial: dict, run: pathlib.Path, trainer: str, poll: float, reporter: _Reporter) -> None:
    """Trains the trial in a ``trainer train`` process, reading its log
    every ``poll`` seconds."""
    cmd = command(trainer, run, trial["args"], trial["episodes"])
    with open(run / "trainer.log", "ab") as log:
        log.write(f"\n$ {' '.join(cmd)}\n".encode())
        log.flush()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, preexec_fn=_die_with_parent)
    (run / "trainer.pid").write_text(str(proc.pid))
    try:
        while True:
            rc = proc.poll()
            saved = len(read_episodes(run)) if rc == 0 else checkpoint_episodes(run)
            reporter.up_to(saved)
            if rc is not None:
                break
            time.sleep(poll)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if rc != 0:
        tail = (run / "trainer.log").read_text(errors="replace")[-2000:]
        raise RuntimeError(f"trainer exited with status {rc} in {run}; the end of trainer.log:\n{tail}")
