//! `trainer experiment` end to end at a toy budget: every learner (and
//! MAPPO, added with `with`) on two seeds, then the comparison's figures, table and evaluations; re-running
//! with a larger budget continues the same runs.

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::{EnvConfig, ObsScaling};
use fmaac_trainer::compare::CompareOptions;
use fmaac_trainer::experiment::{Experiment, ExperimentOptions, run};
use fmaac_trainer::train::{Algo, EpisodeRecord};

fn lines(path: &std::path::Path) -> Vec<EpisodeRecord> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn fig9_at_a_toy_budget_writes_its_figures_and_resumes() {
    let out = std::env::temp_dir().join(format!("fmaac-experiment-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 1,
        episode_len: 30,
        obs_scaling: ObsScaling::Scaled,
        ..EnvConfig::default()
    };
    let mut opts = ExperimentOptions {
        episodes: Some(2),
        seeds: vec![1, 2],
        out: out.clone(),
        env,
        envs: 1,
        parallel: 2,
        progress: false,
        device: Device::flex(),
        compare: CompareOptions {
            window: 2,
            eval_episodes: 2,
            eval_steps: 40,
            quiet: true,
            ..CompareOptions::default()
        },
        with: vec![Algo::Mappo],
    };
    let first = run(Experiment::Fig9, &opts).unwrap();
    let labels: Vec<&str> = first.table.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["ddpg", "maddpg", "maac", "fmaac", "mappo", "random", "planner"]);
    assert!(first.table[..5].iter().all(|r| r.runs == 2 && r.episodes == 2));
    for name in ["rewards.png", "rewards.svg", "boxplots.png", "boxplots.svg", "table.md", "compare.json"] {
        let len = std::fs::metadata(out.join(name)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 100, "{name}: {len} bytes");
    }
    assert!(std::fs::read_to_string(out.join("table.md")).unwrap().contains("| fmaac | 2 | 2 |"));
    assert_eq!(first.curves.len(), 5);
    assert!(first.curves.iter().all(|c| c.x.len() == 2));

    // The same command with a larger budget continues each run.
    opts.episodes = Some(3);
    opts.parallel = 1;
    let second = run(Experiment::Fig9, &opts).unwrap();
    assert!(second.curves.iter().all(|c| c.x.len() == 3));
    for run in ["ddpg-s1", "maddpg-s2", "maac-s1", "fmaac-s2", "mappo-s1"] {
        let episodes: Vec<u64> = lines(&out.join(run).join("metrics.jsonl")).iter().map(|e| e.episode).collect();
        assert_eq!(episodes, [1, 2, 3], "{run}");
    }
    std::fs::remove_dir_all(out).ok();
}

/// An experiment that cannot run says why and writes nothing, not even its
/// `command.txt`.
#[test]
fn an_invalid_experiment_writes_nothing() {
    let out = std::env::temp_dir().join(format!("fmaac-experiment-invalid-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_trainer"))
        .args(["experiment", "fig9", "--episodes", "1", "--envs", "5000", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("envs must be at most 1024"), "{err}");
    assert!(!out.exists(), "nothing written into {}", out.display());
}
