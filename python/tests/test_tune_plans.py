"""fmaac.tune's trial lists (no Ray needed): the paper's experiments as
`trainer experiment` names its runs, and sweep files."""

import pytest

from fmaac.tune import experiment_trials, sweep_trials
from fmaac.tune.__main__ import main


def test_experiments_name_their_runs_as_trainer_experiment_does():
    trials = experiment_trials("fig9", [1, 2], episodes=50, envs=2, episode_len=300)
    assert [t.name for t in trials] == [f"{a}-s{s}" for a in ("ddpg", "maddpg", "maac", "fmaac") for s in (1, 2)]
    t = trials[-1]
    assert t.args == ("--config", "paper", "--algo", "fmaac", "--seed", "2", "--episodes", "50", "--envs", "2", "--set", "env.episode_len=300")
    assert experiment_trials("table7", [1])[0].episodes == 150_000
    with pytest.raises(ValueError, match="fig9"):
        experiment_trials("fig11", [1])


def test_a_sweep_is_its_grid_times_its_samples_and_repeats():
    spec = {
        "base": {"algo": "maac", "episodes": 100, "maac.shared": True},
        "grid": {"seed": [1, 2], "team_reward": [0.25, 0.5]},
        "random": {"maac.lr_actor": {"loguniform": [1e-4, 1e-2]}, "maac.heads": {"choice": [2, 4]}},
        "samples": 3,
    }
    trials = sweep_trials(spec, rng_seed=7)
    assert len(trials) == 2 * 2 * 3 and len({t.name for t in trials}) == 12
    assert trials == sweep_trials(spec, rng_seed=7), "the same file means the same trials"
    assert trials != sweep_trials(spec, rng_seed=8)
    for t in trials:
        sets = dict(t.args[i + 1].split("=", 1) for i, a in enumerate(t.args) if a == "--set")
        assert sets["maac.shared"] == "true" and t.args[t.args.index("--algo") + 1] == "maac"
        lr = float(sets["maac.lr_actor"])
        assert 1e-4 <= lr <= 1e-2 and sets["maac.heads"] in ("2", "4")


@pytest.mark.parametrize(
    "spec, says",
    [
        ({"grid": {"seed": [1]}}, "episodes"),
        ({"base": {"episodes": 5}, "grid": {"seed": []}}, "non-empty"),
        ({"base": {"episodes": 5}, "random": {"tau": {"normal": [0, 1]}}}, "unknown distribution"),
        ({"base": {"episodes": 5}, "bogus": 1}, "unknown sweep keys"),
    ],
)
def test_bad_sweep_files_say_what_is_wrong(spec, says):
    with pytest.raises(ValueError, match=says):
        sweep_trials(spec)


def test_the_command_refuses_bad_input_before_starting_ray(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["--sweep", str(bad), "--trainer", "/bin/true"]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert main(["fig9", "--trainer", str(tmp_path / "missing")]) == 2
    assert "no trainer binary at" in capsys.readouterr().err, "a --trainer that is not there is not replaced"
    with pytest.raises(SystemExit):
        main([])
