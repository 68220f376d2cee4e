"""scripts/return-falls.py: the paid return at the run's final reward,
rebuilt from the logged counts, and its largest fall once that reward is
final."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import metrics_log  # noqa: E402


def test_paid_by_hand():
    cfg = {"env": {"num_agents": 5}, "collision_penalty": 60.0, "big_bonus": 20.0}
    rec = {"mean_episode_reward": 100.0, "collisions": 10, "big": 2}
    # 100 - 60 * 10 / 5 + 4 * 20 * 2 / 5 = 100 - 120 + 32
    assert metrics_log.paid(rec, cfg) == 12.0
    # The paper's rewards: nothing added.
    assert metrics_log.paid(rec, {"env": {"num_agents": 5}}) == 100.0


def test_the_reward_is_final_when_the_ramp_ends():
    # The share is (into + 1) / ramp: the full price from episode from + ramp - 1.
    assert metrics_log.full_price_from({"collision_penalty": 60.0, "collision_penalty_from": 3000,
                                        "collision_penalty_ramp": 1500}) == 4499
    assert metrics_log.full_price_from({"collision_penalty": 60.0, "collision_penalty_from": 3000}) == 3000
    assert metrics_log.full_price_from({}) == 0


def run_folder(tmp_path, rewards, collisions, cfg):
    records = [{"config": "ignored"}]
    for ep, (r, c) in enumerate(zip(rewards, collisions), 1):
        records.append({"episode": ep, "small": 1, "big": 0, "collisions": c, "mean_episode_reward": r})
    (tmp_path / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    return tmp_path


def cells(out):
    line = [l for l in out.splitlines() if l.startswith("| ") and not l.startswith("| run")][0]
    return [c.strip() for c in line.strip("|").split("|")]


def test_a_fall_counts_only_once_the_price_is_full(tmp_path):
    # Windows of 2 episodes. The charge is full from episode 3 (from 2, ramp 2):
    # the first two windows pay 10 and 50 at the full price, then 40, 30, 45.
    cfg = {"env": {"num_agents": 2}, "collision_penalty": 10.0, "collision_penalty_from": 2,
           "collision_penalty_ramp": 2}
    rewards = [10, 10, 50, 50, 60, 60, 50, 50, 65, 65]
    collisions = [0, 0, 0, 0, 4, 4, 4, 4, 4, 4]
    run = run_folder(tmp_path, rewards, collisions, cfg)
    out = subprocess.run([sys.executable, SCRIPTS / "return-falls.py", str(run), "--window", "2"],
                         check=True, capture_output=True, text=True).stdout
    c = cells(out)
    # The first window at the final reward starts at episode 4 (0-based):
    # 40 (peak), 30, 45 over the windows at 4, 6, 8.
    assert c[1:5] == ["3", "10.0", "45.0", "45.0"]
    # It falls 10 from 40 to 30; the run's gain is 50 - 10 = 40 (the
    # 50 of episodes 2-3 counts towards the gain but not as a peak).
    assert c[5:7] == ["10.0: 40.0 to 30.0 (4 to 6)", "25%"]


def test_a_run_without_a_window_at_the_final_reward_says_so(tmp_path):
    cfg = {"env": {"num_agents": 2}, "collision_penalty": 10.0, "collision_penalty_from": 100}
    run = run_folder(tmp_path, [1, 2, 3, 4], [0, 0, 0, 0], cfg)
    out = subprocess.run([sys.executable, SCRIPTS / "return-falls.py", str(run), "--window", "2"],
                         check=True, capture_output=True, text=True).stdout
    assert "no whole window at the final reward" in out


def test_a_folder_without_logs_is_a_clear_error(tmp_path):
    out = subprocess.run([sys.executable, SCRIPTS / "return-falls.py", str(tmp_path)], capture_output=True, text=True)
    assert out.returncode != 0 and "return-falls.py" in out.stderr and "config.json" in out.stderr


def test_price_share_follows_the_trainers_schedule():
    cfg = {"collision_penalty": 60.0, "collision_penalty_from": 10, "collision_penalty_ramp": 4}
    assert [metrics_log.price_share(cfg, e) for e in (9, 10, 11, 13, 50)] == [0.0, 0.25, 0.5, 1.0, 1.0]
    assert metrics_log.price_share({"collision_penalty": 60.0, "collision_penalty_from": 10}, 10) == 1.0


def test_the_series_pays_each_episode_its_own_price(tmp_path):
    # Two UAVs, a price of 10 grown over episodes 0-1 (share 0.5, then 1):
    # 2 collisions each cost 10 * 2 / 2 = 10 at the full price, 5 at half.
    cfg = {"env": {"num_agents": 2}, "collision_penalty": 10.0, "collision_penalty_ramp": 2}
    run = run_folder(tmp_path, [20, 20, 30, 30], [2, 2, 2, 2], cfg)
    out = subprocess.run([sys.executable, SCRIPTS / "return-falls.py", str(run), "--window", "2", "--series"],
                         check=True, capture_output=True, text=True).stdout
    rows = [[c.strip() for c in l.strip("|").split("|")] for l in out.splitlines() if l.startswith("| ")][1:]
    assert rows[0] == ["0-1", "1.0", "0.00", "2.0", "20.0", "8", "12.5", "10.0"]
    assert rows[1] == ["2-3", "1.0", "0.00", "2.0", "30.0", "10", "20.0", "20.0"]
