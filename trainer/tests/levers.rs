//! The levers for the five-UAV task end to end: what a run with them
//! writes, and that evaluation plays its policy file as it was trained.

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::{ActMode, EnvConfig, NeuralPolicy, ObsScaling};
use fmaac_trainer::eval::{self, LoadedPolicy};
use fmaac_trainer::train::{Algo, EpisodeRecord, Hyper, RunOptions, TrainConfig, train};

/// A short F-MAAC run on 3 UAVs of the default map: 2 environments of
/// 200-step episodes and small networks, updating from the first cycle.
fn small_run(tag: &str, edit: impl FnOnce(&mut TrainConfig)) -> (std::path::PathBuf, TrainConfig) {
    let mut c = TrainConfig::paper(Algo::Fmaac);
    c.env = EnvConfig { num_agents: 3, episode_len: 200, obs_scaling: ObsScaling::Scaled, ..EnvConfig::default() };
    (c.episodes, c.envs, c.batch, c.buffer, c.steps_per_update) = (4, 2, 32, 10_000, 20);
    if let Hyper::Maac(h) = &mut c.hyper {
        (h.hidden, h.heads) = (16, 2);
    }
    edit(&mut c);
    let d = std::env::temp_dir().join(format!("fmaac-levers-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    train(&d, c.clone(), None, &RunOptions::new(false, false, Device::flex())).unwrap();
    (d, c)
}

fn log(d: &std::path::Path) -> Vec<EpisodeRecord> {
    std::fs::read_to_string(d.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// With parameter sharing the policy file holds one actor, says how many
/// UAVs trained it, and drives teams of 1, 5 and 12 (RADAR slots set by
/// `adapt`), every UAV by the same actor. The actions are sampled: a
/// barely trained greedy actor may hover, which says nothing about sharing.
#[test]
fn a_shared_run_writes_one_actor_that_drives_any_team() {
    let (d, _) = small_run("shared", |c| {
        if let Hyper::Maac(h) = &mut c.hyper {
            (h.shared, h.target_entropy) = (true, Some(1.0));
        }
    });
    let file = fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap();
    assert_eq!((file.meta.agents_trained, file.actors.len(), file.meta.env.num_agents), (1, 1, 3));
    let updates = log(&d).last().unwrap().updates;
    assert!(updates > 0, "the run updated");
    // alpha is learned: it moved from 1 / reward_scale.
    let alpha = log(&d).last().unwrap().alpha.unwrap();
    assert!((alpha - 0.01).abs() > 1e-6, "alpha {alpha}");
    let policy = LoadedPolicy::Neural("shared".into(), Box::new(file.clone()));
    for uavs in [1, 5, 12] {
        let cfg = policy.adapt(EnvConfig { num_agents: uavs, episode_len: 100, ..EnvConfig::default() }).unwrap();
        let mut p = NeuralPolicy::new(file.actors.clone());
        let r = eval::run_episode(&cfg, &mut p, ActMode::Sample, 3, 1).unwrap();
        assert!(r.movement > 0.0, "{uavs} UAVs fly");
        assert_eq!(p.actors().len(), 1);
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A run with a decision period records it in its config and its policy
/// file; evaluation holds the file's actions for that period, which plays
/// a different episode than deciding every step.
#[test]
fn a_decision_period_is_recorded_and_evaluation_honours_it() {
    let (d, c) = small_run("period", |c| {
        (c.decision_period, c.n_step, c.team_reward) = (4, 3, 0.5);
    });
    let back: TrainConfig = serde_json::from_str(&std::fs::read_to_string(d.join("config.json")).unwrap()).unwrap();
    assert_eq!(back, TrainConfig { episodes: back.episodes, ..c });
    let records = log(&d);
    // Physics steps are counted: 4 episodes of 200 steps.
    assert_eq!(records.last().unwrap().env_steps, 800);
    assert!(records.last().unwrap().updates > 0);
    let file = fmaac_trainer::io::read_policy(&d.join("policy.safetensors")).unwrap();
    assert_eq!(file.meta.decision_period, 4);
    let policy = LoadedPolicy::Neural("period".into(), Box::new(file.clone()));
    assert_eq!(policy.decision_period(), 4);
    let cfg = policy.adapt(EnvConfig { num_agents: 3, episode_len: 300, ..EnvConfig::default() }).unwrap();
    let report = eval::evaluate(&cfg, &policy, ActMode::Sample, 2, 5, true).unwrap();
    let played = |period| {
        (0..2)
            .map(|i| {
                let mut p = NeuralPolicy::new(file.actors.clone());
                eval::run_episode(&cfg, &mut p, ActMode::Sample, 5 + i, period).unwrap()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(report.per_episode, played(4), "eval plays the file's period");
    assert_ne!(report.per_episode, played(1));

    // The critic diagnostic runs on the same folder, in the run's units.
    let opts = fmaac_trainer::diagnose::DiagnoseOptions {
        episodes: 2,
        states_per_episode: 2,
        rollouts: 2,
        seed: 1,
        ..Default::default()
    };
    let r = fmaac_trainer::diagnose::diagnose(&d, &opts, &Device::flex()).unwrap();
    assert_eq!(r.samples.len(), 2 * 2 * 3);
    assert_eq!(r.horizon % 3, 0, "whole n-step blocks");
    assert_eq!(r.reward_std, records.last().unwrap().reward_std.unwrap());
    for x in [r.mean_q, r.mean_mc, r.rmse, r.correlation, r.mean_q_spread] {
        assert!(x.is_finite(), "{r:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A run that keeps checkpoints writes one every N episodes beside the
/// latest, the diagnostic reads a kept one in the units logged when it
/// was taken, and `trainer export` turns one into a policy file.
#[test]
fn kept_checkpoints_are_written_and_diagnosed_in_their_own_units() {
    let (d, _) = small_run("kept", |c| {
        (c.episodes, c.keep_checkpoints_every) = (6, 4);
        // The penalty starts with the last batch (episodes 5 and 6).
        (c.collision_penalty, c.collision_penalty_from) = (30.0, 4);
    });
    let mut kept: Vec<_> = std::fs::read_dir(d.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    kept.sort();
    assert_eq!(kept, ["episode-000004.safetensors"]);
    let path = fmaac_trainer::train::kept_checkpoint(&d, 4);
    let ckpt = fmaac_trainer::io::read_checkpoint(&path).unwrap();
    assert_eq!(ckpt.progress.episodes, 4);

    let records = log(&d);
    assert_eq!(records.len(), 6);
    let opts = fmaac_trainer::diagnose::DiagnoseOptions {
        episodes: 1,
        states_per_episode: 2,
        rollouts: 2,
        seed: 1,
        checkpoint: Some(path.clone()),
    };
    let r = fmaac_trainer::diagnose::diagnose(&d, &opts, &Device::flex()).unwrap();
    assert_eq!(r.episodes_trained, 4);
    assert_eq!(Some(r.reward_std), records[3].reward_std, "episode 4's normaliser");
    assert_ne!(records[3].reward_std, records[5].reward_std, "not the last episode's");
    assert_eq!(r.collision_penalty, 0.0, "no penalty yet at episode 4");
    let latest = fmaac_trainer::diagnose::DiagnoseOptions { checkpoint: None, ..opts };
    let r = fmaac_trainer::diagnose::diagnose(&d, &latest, &Device::flex()).unwrap();
    assert_eq!((r.episodes_trained, r.collision_penalty), (6, 30.0));

    // Exported, the kept checkpoint is a policy file of episode 4, whose
    // actors differ from the run's last; the latest checkpoint exports the
    // run's own policy file, actor for actor.
    use fmaac_trainer::train::export::export;
    let read = |p: &std::path::Path| fmaac_trainer::io::read_policy(p).unwrap();
    let (early, last) = (d.join("early.safetensors"), d.join("last.safetensors"));
    let file = export(&d, &path, &early, &Device::flex()).unwrap();
    assert_eq!(read(&early), file);
    let run = read(&d.join("policy.safetensors"));
    assert_eq!((file.meta.episodes, run.meta.episodes), (4, 6));
    assert_eq!((&file.meta.env, file.meta.decision_period), (&run.meta.env, run.meta.decision_period));
    assert_ne!(file.actors, run.actors);
    export(&d, &d.join("checkpoint.safetensors"), &last, &Device::flex()).unwrap();
    assert_eq!(read(&last), run);
    // An existing file is not replaced, and a checkpoint of another run is
    // refused by name.
    let before = std::fs::read(&early).unwrap();
    let err = export(&d, &path, &early, &Device::flex()).unwrap_err().to_string();
    assert!(err.contains("already exists"), "{err}");
    assert_eq!(std::fs::read(&early).unwrap(), before);
    let (other, _) = small_run("kept-other", |c| c.seed = 9);
    let err = export(&other, &path, &d.join("x.safetensors"), &Device::flex()).unwrap_err().to_string();
    assert!(err.contains("belongs to another config"), "{err}");
    std::fs::remove_dir_all(&other).ok();
    std::fs::remove_dir_all(&d).ok();
}

/// `trainer select` evaluates every kept checkpoint and the latest once
/// each, on the validation episodes it is given, chooses by its rule, and
/// returns the chosen checkpoint's own policy file.
#[test]
fn select_chooses_among_the_kept_checkpoints_on_validation_episodes() {
    use fmaac_trainer::train::select::{SelectOptions, checkpoint_files, choose, select};
    let (d, _) = small_run("select", |c| (c.episodes, c.keep_checkpoints_every) = (6, 2));
    // Kept at 2, 4 and 6; the latest (6) is evaluated once.
    assert_eq!(checkpoint_files(&d).unwrap().len(), 4);
    let base = EnvConfig { num_agents: 3, episode_len: 150, ..EnvConfig::default() };
    let opts = SelectOptions { episodes: 2, seed: 1_000_000, max_collisions: None, from_episode: 0, quiet: true };
    let (s, file) = select(&d, &base, &opts, &Device::flex()).unwrap();
    assert_eq!(s.candidates.iter().map(|c| c.episodes).collect::<Vec<_>>(), [2, 4, 6]);
    let means: Vec<_> = s.candidates.iter().map(|c| c.means.clone()).collect();
    assert_eq!(Some((s.chosen, s.within_cap)), choose(&means, None));
    let chosen = &s.candidates[s.chosen];
    let exported = fmaac_trainer::train::export::policy_of(&d, &chosen.checkpoint, &Device::flex()).unwrap();
    assert_eq!(file, exported);
    assert_eq!(file.meta.episodes, chosen.episodes);
    // Each candidate's means are its own evaluation on those episodes.
    let policy = LoadedPolicy::Neural("c".into(), Box::new(exported));
    let env = policy.adapt(base.clone()).unwrap();
    let again = eval::evaluate(&env, &policy, ActMode::Greedy, 2, 1_000_000, true).unwrap();
    assert_eq!(again.means, chosen.means);

    // At the end of `trainer train` the same choice is written into the
    // run folder; a run that kept no checkpoints has nothing to choose.
    use fmaac_trainer::train::select::{SELECTED, SELECTION_TABLE, select_in_run};
    let (s2, path) = select_in_run(&d, &base, &opts, &Device::flex()).unwrap().unwrap();
    assert_eq!((path.clone(), s2.chosen), (d.join(SELECTED), s.chosen));
    assert_eq!(fmaac_trainer::io::read_policy(&path).unwrap(), file);
    assert_eq!(std::fs::read_to_string(d.join(SELECTION_TABLE)).unwrap(), s.to_markdown());
    let (plain, _) = small_run("select-none", |c| c.episodes = 2);
    assert!(select_in_run(&plain, &base, &opts, &Device::flex()).unwrap().is_none());
    assert!(!plain.join(SELECTED).exists());
    std::fs::remove_dir_all(&plain).ok();

    // A cap no checkpoint meets takes the fewest collisions and says so;
    // --from-episode leaves the early ones out.
    let strict = SelectOptions { max_collisions: Some(-0.0), from_episode: 4, ..opts.clone() };
    let (s, _) = select(&d, &base, &strict, &Device::flex()).unwrap();
    assert_eq!(s.candidates.iter().map(|c| c.episodes).collect::<Vec<_>>(), [4, 6]);
    let none_within = s.candidates.iter().all(|c| c.means.collisions_mean > 0.0);
    assert_eq!(s.within_cap, !none_within);
    assert!(s.to_markdown().contains("chosen"));

    // Bad input is refused with its reason.
    let err = |o: &SelectOptions| select(&d, &base, o, &Device::flex()).unwrap_err().to_string();
    assert!(err(&SelectOptions { from_episode: 7, ..opts.clone() }).contains("no checkpoint of at least 7"));
    assert!(err(&SelectOptions { max_collisions: Some(-1.0), ..opts.clone() }).contains("--max-collisions"));
    assert!(err(&SelectOptions { episodes: 0, ..opts.clone() }).contains("--episodes"));
    let empty = std::env::temp_dir().join(format!("fmaac-select-empty-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let e = select(&empty, &base, &opts, &Device::flex()).unwrap_err().to_string();
    assert!(e.contains("no checkpoints"), "{e}");
    std::fs::remove_dir_all(&empty).ok();
    std::fs::remove_dir_all(&d).ok();
}
