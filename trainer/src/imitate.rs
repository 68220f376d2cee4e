//! Behaviour cloning of the scripted planner: a warm start for the actors.
//!
//! On the full delivery task a freshly initialised learner needs far more
//! episodes than a laptop affords before its UAVs deliver anything (the
//! paper trains 20 000 to 150 000). The planner of `fmaac-core` reads only
//! each UAV's own observation, so its choices are a function an actor can
//! represent. Distilling them into the actors (cross-entropy to the
//! planner's action probabilities) gives actors that already fly to cargo
//! and hubs; `trainer train --init-actors` then trains them further with
//! any learner. This is learning from demonstrations, not the paper's
//! method: results that use it say so.
//!
//! Data are gathered in rounds, DAgger style (Ross et al., 2011): round 0
//! flies the planner; in round r each UAV follows the planner with
//! probability 2^-r at each step and its current actor otherwise, and
//! every visited observation is labelled with the planner's probabilities.
//! The actors then train on everything gathered so far, so they also learn
//! to recover from the states their own mistakes lead to.

use anyhow::{Result, bail};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::nn::{Actor, ActorArch};
use fmaac_core::sensors::Scale;
use fmaac_core::{
    ActMode, Action, Env, EnvConfig, EnvRng, HeuristicPolicy, NeuralPolicy, ObsLayout, Policy, PolicyFile,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::nets::actor::ActorBank;
use crate::nets::to_vec;
use crate::train::rollout::derive_seed;

/// Seed stream of the demonstration episodes (apart from training's).
const STREAM: u64 = 11;

/// What to imitate and how long.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ImitateConfig {
    /// The actors' architecture.
    pub arch: ActorArch,
    /// The environment the demonstrations are flown in.
    pub env: EnvConfig,
    /// Gathering rounds (the first flies the planner alone).
    pub rounds: usize,
    /// Episodes gathered per round.
    pub episodes: usize,
    /// Adam steps per round.
    pub updates: usize,
    /// Observations per agent in a minibatch.
    pub batch: usize,
    /// Adam's learning rate.
    pub lr: f64,
    /// Seed of the initialisation, the layouts and all sampling.
    pub seed: u64,
}

impl ImitateConfig {
    /// Rejects settings that cannot run, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.env.validate().map_err(|e| anyhow::anyhow!("invalid environment config: {e}"))?;
        for (name, v) in
            [("rounds", self.rounds), ("episodes", self.episodes), ("updates", self.updates), ("batch", self.batch)]
        {
            if v == 0 {
                bail!("{name} must be at least 1");
            }
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            bail!("lr must be a positive number, got {}", self.lr);
        }
        Ok(())
    }
}

/// What one round measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RoundReport {
    /// The round (0: the planner flew alone).
    pub round: usize,
    /// Observations per agent gathered so far.
    pub samples: usize,
    /// Share of this round's observations where the actors' most probable
    /// action was the planner's, before training on them (the actors'
    /// agreement on states they had not trained on).
    pub agreement_before: f64,
    /// The same share over all data trained on so far, after the round's
    /// training (how well the actors fit them).
    pub agreement_after: f64,
    /// Cross-entropy to the planner's probabilities, mean of the round's
    /// last 100 steps (nats).
    pub loss: f64,
    /// Entropy of the planner's probabilities over the data (nats): the
    /// lowest cross-entropy there is; the loss above it is the KL.
    pub planner_entropy: f64,
    /// Deliveries (Score) per gathered episode of the round.
    pub score: f64,
}

/// Observations and planner probabilities, agent-major: `obs[i]` holds
/// agent i's rows.
struct Demos {
    obs: Vec<Vec<f32>>,
    probs: Vec<Vec<f32>>,
}

/// One demonstration episode: the UAVs follow the planner with
/// probability `beta` each step, their actors otherwise.
fn episode(cfg: &EnvConfig, actors: &[Actor], beta: f64, seed: u64) -> Result<(Demos, f64)> {
    let n = cfg.num_agents;
    let mut env = Env::new(cfg.clone())?;
    env.reset(seed);
    let layout = *env.layout();
    let mut planner = HeuristicPolicy::new(Scale::for_config(cfg));
    let mut student = NeuralPolicy::new(actors.to_vec());
    let mut rng = EnvRng::new(seed ^ 0xA076_1D64_78BD_642F);
    let (mut expert, mut own) = (vec![0.0; n * Action::COUNT], vec![0.0; n * Action::COUNT]);
    let (mut expert_actions, mut own_actions) = (vec![Action::Hover; n], vec![Action::Hover; n]);
    let mut demos = Demos { obs: vec![Vec::new(); n], probs: vec![Vec::new(); n] };
    for _ in 0..cfg.episode_len {
        let obs = env.observations().to_vec();
        planner.act(&obs, &layout, ActMode::Sample, &mut rng, &mut expert, &mut expert_actions)?;
        if beta < 1.0 {
            student.act(&obs, &layout, ActMode::Sample, &mut rng, &mut own, &mut own_actions)?;
        }
        for i in 0..n {
            demos.obs[i].extend_from_slice(&obs[i * layout.len()..(i + 1) * layout.len()]);
            demos.probs[i].extend_from_slice(&expert[i * Action::COUNT..(i + 1) * Action::COUNT]);
            // Below 1 the draw decides whose action is flown.
            if f64::from(rng.unit()) >= beta {
                expert_actions[i] = own_actions[i];
            }
        }
        env.step(&expert_actions)?;
    }
    Ok((demos, env.metrics().score() as f64))
}

fn argmax(p: &[f32]) -> usize {
    let mut best = 0;
    for (k, &v) in p.iter().enumerate() {
        if v > p[best] {
            best = k;
        }
    }
    best
}

/// Share of rows where the actors' most probable action is the planner's.
fn agreement(actors: &[Actor], demos: &Demos, layout: &ObsLayout) -> f64 {
    let mut policy = NeuralPolicy::new(actors.to_vec());
    let (mut same, mut total) = (0usize, 0usize);
    let mut logits = [0.0f32; Action::COUNT];
    for (i, (obs, probs)) in demos.obs.iter().zip(&demos.probs).enumerate() {
        for (o, p) in obs.chunks_exact(layout.len()).zip(probs.chunks_exact(Action::COUNT)) {
            policy.logits(i, o, &mut logits);
            same += usize::from(argmax(&logits) == argmax(p));
            total += 1;
        }
    }
    same as f64 / total.max(1) as f64
}

/// Distils the planner into fresh actors (see the module docs); returns the
/// policy file and one report per round.
pub fn imitate(cfg: &ImitateConfig, device: &Device, progress: bool) -> Result<(PolicyFile, Vec<RoundReport>)> {
    cfg.validate()?;
    let (n, layout) = (cfg.env.num_agents, ObsLayout::new(cfg.env.resolved_radar_slots()));
    let device = device.clone().autodiff();
    let mut bank = crate::nets::seeded(&device, cfg.seed, || ActorBank::init(cfg.arch.clone(), layout, n, &device));
    let mut optim = AdamConfig::new().with_epsilon(1e-8).init();
    let mut data = Demos { obs: vec![Vec::new(); n], probs: vec![Vec::new(); n] };
    let mut rng = EnvRng::new(derive_seed(cfg.seed, STREAM, u64::MAX));
    let bar = if progress { ProgressBar::new((cfg.rounds * cfg.updates) as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("imitate {bar:30} {pos}/{len} steps  {msg}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut reports = Vec::new();
    for round in 0..cfg.rounds {
        let actors = bank.to_core()?;
        let beta = 0.5f64.powi(round as i32);
        let episodes: Vec<(Demos, f64)> = (0..cfg.episodes)
            .into_par_iter()
            .map(|e| episode(&cfg.env, &actors, beta, derive_seed(cfg.seed, STREAM, (round * cfg.episodes + e) as u64)))
            .collect::<Result<_>>()?;
        let score = episodes.iter().map(|(_, s)| s).sum::<f64>() / cfg.episodes as f64;
        let agree = episodes.iter().map(|(d, _)| agreement(&actors, d, &layout)).sum::<f64>() / cfg.episodes as f64;
        for (d, _) in episodes {
            for i in 0..n {
                data.obs[i].extend_from_slice(&d.obs[i]);
                data.probs[i].extend_from_slice(&d.probs[i]);
            }
        }
        let rows = data.obs[0].len() / layout.len();
        let planner_entropy = data
            .probs
            .iter()
            .flatten()
            .map(|&p| if p > 0.0 { -f64::from(p) * f64::from(p).ln() } else { 0.0 })
            .sum::<f64>()
            / (n * rows) as f64;
        let b = cfg.batch.min(rows);
        let mut recent = Vec::new();
        for step in 0..cfg.updates {
            let picks: Vec<usize> = (0..b).map(|_| rng.below(rows)).collect();
            let (mut obs, mut target) =
                (Vec::with_capacity(n * b * layout.len()), Vec::with_capacity(n * b * Action::COUNT));
            for i in 0..n {
                for &r in &picks {
                    obs.extend_from_slice(&data.obs[i][r * layout.len()..(r + 1) * layout.len()]);
                    target.extend_from_slice(&data.probs[i][r * Action::COUNT..(r + 1) * Action::COUNT]);
                }
            }
            let obs = Tensor::<3>::from_data(TensorData::new(obs, [n, b, layout.len()]), &device);
            let target = Tensor::<3>::from_data(TensorData::new(target, [n, b, Action::COUNT]), &device);
            // Each agent's mean cross-entropy, summed: every actor gets the
            // gradient of its own loss only.
            let loss = -(log_softmax(bank.forward(obs), 2) * target).sum().div_scalar(b as f64);
            if step + 100 >= cfg.updates {
                recent.push(to_vec(loss.clone())[0] as f64 / n as f64);
            }
            let grads = GradientsParams::from_grads(loss.backward(), &bank);
            bank = optim.step(cfg.lr, bank, grads);
            bar.inc(1);
        }
        let report = RoundReport {
            round,
            samples: rows,
            agreement_before: agree,
            agreement_after: agreement(&bank.to_core()?, &data, &layout),
            loss: recent.iter().sum::<f64>() / recent.len().max(1) as f64,
            planner_entropy,
            score,
        };
        bar.set_message(format!(
            "round {round}: agreement {:.2}, KL {:.3}, score {:.1}",
            report.agreement_before,
            report.loss - report.planner_entropy,
            report.score
        ));
        reports.push(report);
    }
    bar.finish_and_clear();
    let file =
        crate::io::policy_file("planner-imitation", cfg.arch.clone(), cfg.env.clone(), cfg.seed, 0, bank.to_core()?)?;
    Ok((file, reports))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> ImitateConfig {
        ImitateConfig {
            arch: ActorArch::fusion(),
            env: EnvConfig {
                num_agents: 2,
                map_size: 4,
                num_buildings: 0,
                episode_len: 100,
                obs_scaling: fmaac_core::ObsScaling::Scaled,
                ..EnvConfig::default()
            },
            rounds: 2,
            episodes: 4,
            updates: 300,
            batch: 128,
            lr: 1e-3,
            seed: 3,
        }
    }

    #[test]
    fn the_actors_learn_to_agree_with_the_planner() {
        let (file, reports) = imitate(&small(), &Device::flex(), false).unwrap();
        assert_eq!(reports.len(), 2);
        assert_eq!(file.actors.len(), 2);
        // The planner delivers when it flies alone; fresh actors agree with
        // it about as often as chance (1 in 7), trained ones on most of the
        // states they trained on.
        assert!(reports[0].score > 0.0, "{reports:?}");
        assert!(reports[0].agreement_before < 0.3, "{reports:?}");
        assert!(reports[1].agreement_after > 0.5, "{reports:?}");
        assert!(reports[1].loss < reports[0].loss, "{reports:?}");
        assert_eq!(reports[1].samples, 2 * 4 * 100, "two rounds of four 100-step episodes");
    }

    #[test]
    fn bad_settings_are_named() {
        let c = ImitateConfig { updates: 0, ..small() };
        assert!(imitate(&c, &Device::flex(), false).unwrap_err().to_string().contains("updates"));
        let c = ImitateConfig { lr: f64::NAN, ..small() };
        assert!(c.validate().unwrap_err().to_string().contains("lr"));
    }
}
