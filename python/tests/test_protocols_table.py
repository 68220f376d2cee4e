"""scripts/protocols-table.py: seeds grouped into protocols, a run seen
twice counted once, the worst seed and the bars read off the means."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "protocols-table.py"


def evaluation(policy, score, big, collisions, movement=1000.0, steps=3000):
    return {
        "policy": policy,
        "mode": "sample" if policy == "random" else "greedy",
        "seed": 0,
        "episodes": 100,
        "steps": steps,
        "env": {"num_agents": 5},
        "score_mean": score,
        "small_mean": score - 1.5 * big,
        "big_mean": big,
        "movement_mean": movement,
        "collisions_mean": collisions,
        "score_per_1000m_mean": score / movement * 1000,
    }


def table(tmp_path, evals):
    paths = []
    for i, e in enumerate(evals):
        p = tmp_path / f"{i}.json"
        p.write_text(json.dumps(e))
        paths.append(str(p))
    out = subprocess.run([sys.executable, SCRIPT, *paths], check=True, capture_output=True, text=True)
    rows = [line.split(" | ") for line in out.stdout.splitlines()[2:]]
    return {r[0].lstrip("| "): [c.rstrip(" |") for c in r[1:]] for r in rows}, out.stderr


def test_seeds_group_into_one_row_with_the_worst_seed_and_the_bars(tmp_path):
    rows, err = table(
        tmp_path,
        [
            evaluation("heuristic", 60.0, 12.0, 18.0),
            evaluation("random", 0.0, 0.0, 9.0),
            evaluation("runs/five-uav/maac-x-s1/policy.safetensors", 70.0, 10.0, 20.0),
            evaluation("runs/five-uav/maac-x-s2/policy.safetensors", 50.0, 8.0, 36.0),
            # The same policy as seed 1, evaluated under another name.
            evaluation("runs/five-uav/maac-y-s1/policy.safetensors", 70.0, 10.0, 20.0),
            # Not the paper's protocol: skipped.
            evaluation("runs/five-uav/maac-z-s1/policy.safetensors", 1.0, 0.0, 0.0, steps=1000),
        ],
    )
    assert list(rows) == ["maac-x", "planner", "random"]
    seeds, score, _small, big, collisions, _per_km, worst, bars = rows["maac-x"]
    assert seeds == "2"
    assert score == "60.00 ± 14.14"
    assert (big, collisions) == ("9.00 ± 1.41", "28.0 ± 11.3")
    assert worst == "s2: 50.00, 8.00, 36.0"
    # Score 60.00 equals the planner's; collisions 28 <= 30; big 9 >= 6.
    assert bars == "big, collisions, Score"
    assert "maac-y seed 1: the same evaluation as maac-x seed 1" in err
    assert "not the paper's protocol" in err


def test_a_seed_evaluated_twice_with_different_results_is_an_error(tmp_path):
    evals = [
        evaluation("a/maac-x-s1/policy.safetensors", 70.0, 10.0, 20.0),
        evaluation("b/maac-x-s1/policy.safetensors", 71.0, 10.0, 20.0),
    ]
    paths = []
    for i, e in enumerate(evals):
        p = tmp_path / f"{i}.json"
        p.write_text(json.dumps(e))
        paths.append(str(p))
    out = subprocess.run([sys.executable, SCRIPT, *paths], capture_output=True, text=True)
    assert out.returncode != 0
    assert "evaluated before with another Score" in out.stderr


def test_versus_prints_the_difference_with_welchs_interval(tmp_path):
    evals = [evaluation(f"runs/a-s{i}/policy.safetensors", s, 8.0, 20.0) for i, s in ((1, 1.0), (2, 2.0), (3, 3.0))]
    evals += [evaluation(f"runs/b-s{i}/policy.safetensors", s, 8.0, 20.0) for i, s in ((1, 4.0), (2, 5.0), (3, 6.0))]
    paths = []
    for i, e in enumerate(evals):
        p = tmp_path / f"{i}.json"
        p.write_text(json.dumps(e))
        paths.append(str(p))
    out = subprocess.run([sys.executable, SCRIPT, *paths, "--versus", "a", "b"], check=True, capture_output=True, text=True)
    score = next(line for line in out.stdout.splitlines() if line.startswith("| Score |"))
    # By hand: -3 +- t(0.975, 4) * sqrt(1/3 + 1/3) = -3 +- 2.7764 * 0.8165.
    assert score == "| Score | 2.00 | 5.00 | -3.00 (-5.27 to -0.73) | -60% |"
    # Equal seeds: no spread, the interval is the difference itself.
    big = next(line for line in out.stdout.splitlines() if line.startswith("| big |"))
    assert "+0.00 (+0.00 to +0.00)" in big
    missing = subprocess.run([sys.executable, SCRIPT, *paths, "--versus", "a", "c"], capture_output=True, text=True)
    assert missing.returncode != 0 and "no evaluation of protocol 'c'" in missing.stderr


def test_ablation_prints_both_sides_and_the_differences_from_the_spec(tmp_path):
    evals = [evaluation(f"runs/on-s{i}/policy.safetensors", s, 8.0, 20.0) for i, s in ((1, 1.0), (2, 2.0), (3, 3.0))]
    evals += [evaluation(f"runs/off-s{i}/policy.safetensors", s, 2.0, 10.0) for i, s in ((1, 4.0), (2, 5.0), (3, 6.0))]
    evals += [evaluation("runs/solo-s1/policy.safetensors", 9.0, 1.0, 5.0)]
    paths = []
    for i, e in enumerate(evals):
        p = tmp_path / f"{i}.json"
        p.write_text(json.dumps(e))
        paths.append(str(p))
    spec = tmp_path / "ablation.json"
    spec.write_text(json.dumps([
        {"lever": "bonus", "learner": "MAAC", "measured_in": "default", "on": "on", "off": "off"},
        {"lever": "solo", "learner": "MAAC", "measured_in": "default", "on": "on", "off": "solo"},
    ]))
    out = subprocess.run([sys.executable, SCRIPT, *paths, "--ablation", str(spec)], check=True, capture_output=True, text=True)
    lines = out.stdout.splitlines()[2:]
    on = [c.strip() for c in lines[0].strip("|").split("|")]
    off = [c.strip() for c in lines[1].strip("|").split("|")]
    assert on[:6] == ["bonus", "MAAC", "default", "on: `on`", "3", "2.00 (1.00)"]
    assert (on[7], on[8]) == ("8.00", "20.0")
    # The same hand-computed interval as --versus; big and collisions have no spread.
    assert on[10:] == ["-3.00 (-5.27 to -0.73)", "+6.00 (+6.00 to +6.00)", "+10.0 (+10.0 to +10.0)"]
    assert off[:6] == ["", "", "", "off: `off`", "3", "5.00 (4.00)"] and off[10:] == ["", "", ""]
    # A side with one seed: the difference, and no interval made up for it.
    assert "-7.00 (one seed: no interval)" in lines[2]
    solo = [c.strip() for c in lines[3].strip("|").split("|")]
    assert solo[4:6] == ["1", "9.00"]


def test_ablation_names_the_row_whose_protocol_has_no_evaluation(tmp_path):
    p = tmp_path / "0.json"
    p.write_text(json.dumps(evaluation("runs/on-s1/policy.safetensors", 1.0, 8.0, 20.0)))
    spec = tmp_path / "ablation.json"
    spec.write_text(json.dumps([{"lever": "bonus", "learner": "MAAC", "measured_in": "default", "on": "on", "off": "gone"}]))
    out = subprocess.run([sys.executable, SCRIPT, str(p), "--ablation", str(spec)], capture_output=True, text=True)
    assert out.returncode != 0 and "row 0 (bonus, MAAC)" in out.stderr and "'gone'" in out.stderr
    spec.write_text(json.dumps([{"lever": "bonus", "on": "on"}]))
    out = subprocess.run([sys.executable, SCRIPT, str(p), "--ablation", str(spec)], capture_output=True, text=True)
    assert out.returncode != 0 and "needs the text fields learner, measured_in, off" in out.stderr


def test_write_replaces_both_tables_in_the_page_and_keeps_the_rest(tmp_path):
    paths = []
    for i, e in enumerate([evaluation(f"runs/on-s{i}/policy.safetensors", 1.0 + i, 8.0, 20.0) for i in (1, 2)]
                          + [evaluation(f"runs/off-s{i}/policy.safetensors", 4.0 + i, 2.0, 10.0) for i in (1, 2)]):
        p = tmp_path / f"{i}.json"
        p.write_text(json.dumps(e))
        paths.append(str(p))
    spec = tmp_path / "ablation.json"
    spec.write_text(json.dumps([{"lever": "bonus", "learner": "MAAC", "measured_in": "default", "on": "on", "off": "off"}]))
    printed = [subprocess.run([sys.executable, SCRIPT, *paths, *extra], check=True, capture_output=True, text=True).stdout
               for extra in ([], ["--ablation", str(spec)])]
    stale = [t.splitlines()[0] + "\n" + t.splitlines()[1] + "\n| old | row |\n" for t in printed]
    page = tmp_path / "README.md"
    page.write_text(f"# Results\n\n{stale[0]}\nprose\n\n{stale[1]}\nend\n")
    subprocess.run([sys.executable, SCRIPT, *paths, "--ablation", str(spec), "--write", str(page)], check=True, capture_output=True)
    assert page.read_text() == f"# Results\n\n{printed[0]}\nprose\n\n{printed[1]}\nend\n"
    assert not (tmp_path / "README.md.tmp").exists()


def test_write_refuses_a_page_without_the_table_and_leaves_it_alone(tmp_path):
    p = tmp_path / "0.json"
    p.write_text(json.dumps(evaluation("runs/on-s1/policy.safetensors", 1.0, 8.0, 20.0)))
    page = tmp_path / "README.md"
    page.write_text("# Results\n\nno table here\n")
    out = subprocess.run([sys.executable, SCRIPT, str(p), "--write", str(page)], capture_output=True, text=True)
    assert out.returncode != 0 and "is not in the page" in out.stderr
    assert page.read_text() == "# Results\n\nno table here\n"
