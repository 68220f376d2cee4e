//! Runs that stop and resume: the counters, networks and optimiser states
//! come back; damaged or foreign checkpoints are errors; a kill at any
//! moment (checkpoint writes included) leaves a run that resumes.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use burn::tensor::Device;
use fmaac_trainer::io::read_checkpoint;
use fmaac_trainer::train::{Algo, EpisodeRecord, RunOptions, TrainConfig, new_learner, train};

/// A run small enough for a debug build ([`TrainConfig::tiny`]) that
/// checkpoints every 2 episodes.
fn tiny(algo: Algo, episodes: u64) -> TrainConfig {
    TrainConfig { checkpoint_every: 2, ..TrainConfig::tiny(algo, episodes) }
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmaac-resume-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn opts(resume: bool) -> RunOptions {
    RunOptions::new(resume, false, Device::flex())
}

fn episodes_logged(dir: &Path) -> Vec<u64> {
    std::fs::read_to_string(dir.join("metrics.jsonl"))
        .expect("the run has a metrics log")
        .lines()
        .map(|l| serde_json::from_str::<EpisodeRecord>(l).expect("each line is an episode record").episode)
        .collect()
}

#[test]
fn a_resumed_run_continues_with_its_state_restored() {
    resumes(Algo::Fmaac);
}

#[test]
fn a_resumed_maddpg_run_continues_with_its_state_restored() {
    resumes(Algo::Maddpg);
}

fn resumes(algo: Algo) {
    let d = dir(&format!("continue-{}", algo.name()));
    let first = train(&d, tiny(algo, 4), None, &opts(false)).unwrap();
    assert_eq!(first.episodes, 4);
    let saved = read_checkpoint(&d.join("checkpoint.safetensors")).unwrap();
    assert_eq!((saved.progress.episodes, saved.progress.updates), (4, first.updates));
    assert!(first.updates > 0, "the tiny run must update");

    // The checkpoint restores every network and optimiser exactly.
    let cfg = TrainConfig { seed: 99, ..tiny(algo, 4) };
    let mut fresh = new_learner(&cfg, &Device::flex()).unwrap();
    assert!(fresh.state().unwrap().modules != saved.learner.modules);
    fresh.restore(&saved.learner).unwrap();
    let restored = fresh.state().unwrap();
    assert!(restored.modules == saved.learner.modules, "networks and their ids come back");
    let names = |s: &fmaac_learn::learner::LearnerState| s.optimizers.iter().map(|o| o.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&restored), names(&saved.learner));

    // A second session goes on to 6 episodes; the log has each once.
    let second = train(&d, tiny(algo, 999), Some(6), &opts(true)).unwrap();
    assert_eq!(second.episodes, 6);
    assert!(second.updates > first.updates);
    assert!(second.wall_seconds >= first.wall_seconds);
    assert_eq!(episodes_logged(&d), vec![1, 2, 3, 4, 5, 6]);
    let config: TrainConfig = serde_json::from_str(&std::fs::read_to_string(d.join("config.json")).unwrap()).unwrap();
    assert_eq!((config.algo, config.episodes), (algo, 4), "config.json keeps the run's own config");
    fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap();
    std::fs::remove_dir_all(d).ok();
}

/// MAPPO's run stopped at a checkpoint and resumed is the run that never
/// stopped: the same episodes, the same actor at the end.
#[test]
fn a_resumed_mappo_run_is_the_run_that_never_stopped() {
    let (whole, split) = (dir("mappo-whole"), dir("mappo-split"));
    train(&whole, tiny(Algo::Mappo, 6), None, &opts(false)).unwrap();
    train(&split, tiny(Algo::Mappo, 2), None, &opts(false)).unwrap();
    let resumed = train(&split, tiny(Algo::Mappo, 2), Some(6), &opts(true)).unwrap();
    assert_eq!(resumed.episodes, 6);
    let records = |d: &Path| -> Vec<EpisodeRecord> {
        std::fs::read_to_string(d.join("metrics.jsonl"))
            .unwrap()
            .lines()
            .map(|l| EpisodeRecord { wall_seconds: 0.0, ..serde_json::from_str(l).unwrap() })
            .collect()
    };
    assert_eq!(records(&whole), records(&split));
    let actors = |d: &Path| fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap().actors;
    assert_eq!(actors(&whole), actors(&split));
    assert_eq!(actors(&whole).len(), 1, "one shared actor");
    std::fs::remove_dir_all(whole).ok();
    std::fs::remove_dir_all(split).ok();
}

#[test]
fn episodes_logged_after_the_checkpoint_are_played_again() {
    let d = dir("relog");
    train(&d, tiny(Algo::Maac, 2), None, &opts(false)).unwrap();
    // A crash after the checkpoint: one more episode logged, one torn line.
    let log = d.join("metrics.jsonl");
    let mut text = std::fs::read_to_string(&log).unwrap();
    let extra = text.lines().last().unwrap().replace("\"episode\":2", "\"episode\":3");
    text.push_str(&format!("{extra}\n{{\"episode\":4,\"env"));
    std::fs::write(&log, text).unwrap();
    train(&d, tiny(Algo::Maac, 2), Some(4), &opts(true)).unwrap();
    assert_eq!(episodes_logged(&d), vec![1, 2, 3, 4]);
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn damaged_foreign_or_missing_state_is_a_clear_error() {
    let d = dir("errors");
    let err = format!("{:#}", train(&d, tiny(Algo::Maac, 2), None, &opts(true)).unwrap_err());
    assert!(err.contains("nothing to resume"), "{err}");

    train(&d, tiny(Algo::Maac, 2), None, &opts(false)).unwrap();
    let err = format!("{:#}", train(&d, tiny(Algo::Maac, 2), None, &opts(false)).unwrap_err());
    assert!(err.contains("already holds a run"), "{err}");

    let ckpt = d.join("checkpoint.safetensors");
    let good = std::fs::read(&ckpt).unwrap();
    std::fs::write(&ckpt, &good[..good.len() / 3]).unwrap();
    let err = format!("{:#}", train(&d, tiny(Algo::Maac, 2), Some(4), &opts(true)).unwrap_err());
    assert!(err.contains("checkpoint.safetensors") && err.contains("not usable"), "{err}");
    assert_eq!(std::fs::read(&ckpt).unwrap().len(), good.len() / 3, "a failed resume writes nothing");

    std::fs::write(&ckpt, &good).unwrap();
    let config = d.join("config.json");
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(&config, text.replace("\"seed\": 1", "\"seed\": 2")).unwrap();
    let err = format!("{:#}", train(&d, tiny(Algo::Maac, 2), Some(4), &opts(true)).unwrap_err());
    assert!(err.contains("different config"), "{err}");
    std::fs::remove_dir_all(d).ok();
}

/// `trainer train` flags for a run small enough for a debug build (2
/// UAVs, 40-step episodes, small networks) in `out`, with `sets` (config
/// keys) over it.
fn tiny_cli(out: &Path, episodes: u64, sets: &[&str]) -> Vec<String> {
    let mut a: Vec<String> =
        ["train", "--config", "paper", "--algo", "fmaac", "--envs", "1", "--quiet"].map(String::from).to_vec();
    for kv in [
        "env.num_agents=2",
        "env.map_size=4",
        "env.num_buildings=1",
        "env.episode_len=40",
        "batch=32",
        "steps_per_update=20",
        "buffer=10000",
        "fmaac.hidden=16",
        "fmaac.heads=2",
    ]
    .iter()
    .chain(sets)
    {
        a.extend(["--set".to_string(), kv.to_string()]);
    }
    a.extend(["--out".to_string(), out.display().to_string(), "--episodes".to_string(), episodes.to_string()]);
    a
}

#[test]
fn a_run_killed_at_any_moment_resumes() {
    let d = dir("kill");
    let bin = env!("CARGO_BIN_EXE_trainer");
    // A resumed run takes only its folder and a budget: its config is its own.
    let args = |resume: bool, episodes: u64| {
        let mut a = if resume {
            let run = ["train", "--resume", "--quiet", "--out", d.to_str().unwrap(), "--episodes"];
            let mut a: Vec<String> = run.map(String::from).to_vec();
            a.push(episodes.to_string());
            a
        } else {
            tiny_cli(&d, episodes, &["checkpoint_every=1"])
        };
        a.extend(["--final-eval", "2"].map(String::from));
        a
    };
    let ckpt = d.join("checkpoint.safetensors");
    // Kill three sessions at different moments; checkpoints are written
    // after every episode, so some kills land inside or near a write.
    for (round, delay_ms) in [(0, 0u64), (1, 37), (2, 83)] {
        let mut child = Command::new(bin)
            .args(args(round > 0, 10_000))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let base = read_checkpoint(&ckpt).map(|c| c.progress.episodes).unwrap_or(0);
        // Wait for this session to pass a checkpoint, then kill it.
        while read_checkpoint(&ckpt).map(|c| c.progress.episodes).unwrap_or(0) <= base {
            assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint within two minutes");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap();
        child.wait().unwrap();
        read_checkpoint(&ckpt).expect("the last checkpoint survives a kill");
    }
    // What a kill inside a checkpoint write leaves: a torn temporary file
    // beside the intact previous checkpoint.
    let torn = d.join(".checkpoint.safetensors.4242.tmp");
    let good = std::fs::read(&ckpt).unwrap();
    std::fs::write(&torn, &good[..good.len() / 2]).unwrap();
    let before = read_checkpoint(&ckpt).unwrap().progress.episodes;
    let out = Command::new(bin).args(args(true, before + 2)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The finished run is evaluated beside the planner and random play,
    // and the result is stored in its policy file.
    let text = String::from_utf8_lossy(&out.stdout);
    for label in ["planner", "random", "kill", "watch it in the playground"] {
        assert!(text.contains(label), "{label} missing from:\n{text}");
    }
    let policy = fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap();
    assert_eq!(policy.meta.eval.map(|e| (e.episodes, e.steps)), Some((2, 3000)));
    let after = read_checkpoint(&ckpt).unwrap().progress.episodes;
    assert_eq!(after, before + 2);
    assert!(!torn.exists(), "the torn temporary file is cleaned up");
    let logged = episodes_logged(&d);
    assert_eq!(logged, (1..=after).collect::<Vec<_>>(), "every episode logged once");
    std::fs::remove_dir_all(d).ok();
}

/// A run that kept checkpoints ends by choosing one on validation episodes
/// (`--final-select`), writing it beside the run's last policy, and giving
/// the chosen file the final evaluation; `off` evaluates the last policy.
#[test]
fn a_finished_run_tests_the_checkpoint_chosen_on_validation_episodes() {
    use fmaac_trainer::train::select::{SELECTED, SELECTION_TABLE};
    let bin = env!("CARGO_BIN_EXE_trainer");
    let d = dir("final-select");
    let mut args = tiny_cli(&d, 4, &["keep_checkpoints_every=2"]);
    args.extend(["--final-eval", "2", "--final-select", "30"].map(String::from));
    let out = Command::new(bin).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for label in ["rule: highest Score with at most 30 collisions", "chosen", "planner", SELECTED] {
        assert!(text.contains(label), "{label} missing from:\n{text}");
    }
    let chosen = fmaac_trainer::io::read_policy(&d.join(SELECTED)).unwrap();
    assert_eq!(chosen.meta.eval.map(|e| (e.episodes, e.steps)), Some((2, 3000)));
    assert!([2, 4].contains(&chosen.meta.episodes), "{}", chosen.meta.episodes);
    assert!(std::fs::read_to_string(d.join(SELECTION_TABLE)).unwrap().contains("| 2 |"));
    let last = fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap();
    assert!(last.meta.eval.is_none(), "the last policy is not the one tested");
    std::fs::remove_dir_all(&d).ok();

    let d = dir("final-select-off");
    let mut args = tiny_cli(&d, 2, &["keep_checkpoints_every=1"]);
    args.extend(["--final-eval", "1", "--final-select", "off"].map(String::from));
    let out = Command::new(bin).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!d.join(SELECTED).exists());
    assert!(fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap().meta.eval.is_some());
    std::fs::remove_dir_all(&d).ok();

    let mut args = tiny_cli(&dir("final-select-bad"), 1, &[]);
    args.extend(["--final-select", "many"].map(String::from));
    let out = Command::new(bin).args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("neither `off` nor a number"), "{err}");
}
