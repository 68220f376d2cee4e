"""scripts/learner-signals.py: the learner's signals averaged per window of
episodes, a signal the run does not log shown as "-"."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "learner-signals.py"


def test_windows_average_each_signal_and_mark_the_missing_ones(tmp_path):
    records = [{"config": "ignored"}]
    for ep in range(1, 6):
        records.append({"episode": ep, "small": ep, "collisions": 1, "mean_episode_reward": 10.0 * ep,
                        "critic_loss": None if ep == 1 else 0.5, "q_mean": 2.0, "target_mean": 2.0,
                        "advantage_std": 0.1, "policy_entropy": 1.0, "alpha": 0.01})
    (tmp_path / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    out = subprocess.run([sys.executable, SCRIPT, str(tmp_path), "--window", "2", "--to", "5"],
                         check=True, capture_output=True, text=True).stdout
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in out.splitlines() if line.startswith("| ")][1:]
    assert [r[0] for r in rows] == ["0-1", "2-3", "4-4"]
    # Episodes 1 and 2: reward 15, small 1.5; the loss only from the episode that logs it.
    assert rows[0][1:5] == ["15.0", "1.5", "1.0", "0.500"]
    # No replay buffer statistics logged (as with the on-policy learners).
    assert rows[0][-2:] == ["-", "-"]
    assert rows[2][1:3] == ["50.0", "5.0"]


def test_a_window_below_one_is_refused(tmp_path):
    out = subprocess.run([sys.executable, SCRIPT, str(tmp_path), "--window", "0"], capture_output=True, text=True)
    assert out.returncode != 0 and "--window must be at least 1" in out.stderr
