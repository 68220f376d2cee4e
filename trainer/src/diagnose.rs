//! `trainer diagnose RUN`: is the critic right about the current actors?
//!
//! From states the run's actors reach (sampling, as in training, with the
//! run's decision period and team mixing), it compares the critic's
//! `Q_i(s, a)` with a Monte-Carlo estimate of the same quantity: the
//! actors' discounted return from `s` after the joint action `a`, in the
//! units the critic learns. Those are the replay buffer's rewards (n-step
//! sums over held decisions, normalised by the buffer's mean and standard
//! deviation when the run normalises) plus MAAC's soft term `-alpha log
//! pi(a' | s')` at every bootstrap. The environment is `Clone`, so every
//! rollout restarts from the very state the critic is asked about.
//!
//! A biased critic shows as a mean difference, a short-sighted or noisy one
//! as a low correlation with the returns; the spread of Q over an agent's 7
//! actions beside the error says whether it can tell the actions apart.
//!
//! The normaliser's statistics are the ones the run logged last (averaged
//! over UAVs: an approximation where UAVs' reward statistics differ), and
//! the returns are cut where gamma^H < 0.01 (episodes bootstrap through
//! their time limit, so the diagnostic episodes run on past it).

use std::path::Path;

use anyhow::{Context, Result, bail};
use fmaac_core::{ActMode, Action, Env, EnvRng, NeuralPolicy, Policy};
use rayon::prelude::*;
use serde::Serialize;

use crate::train::{EpisodeRecord, new_learner};
use fmaac_learn::rollout::{Protocol, derive_seed};
use fmaac_learn::stats::mean_std;

/// Stream of [`derive_seed`] for the diagnostic's episodes and rollouts.
const DIAGNOSE: u64 = 7;

/// What to measure.
#[derive(Clone, Debug)]
pub struct DiagnoseOptions {
    /// Episodes played to find states.
    pub episodes: usize,
    /// States taken from each episode, evenly spread over it.
    pub states_per_episode: usize,
    /// Monte-Carlo rollouts per state.
    pub rollouts: usize,
    /// Seed of the episodes and rollouts.
    pub seed: u64,
    /// A checkpoint of the run to look at instead of its latest (one the
    /// run kept in `checkpoints/`).
    pub checkpoint: Option<std::path::PathBuf>,
}

impl Default for DiagnoseOptions {
    fn default() -> Self {
        Self { episodes: 4, states_per_episode: 8, rollouts: 8, seed: 0, checkpoint: None }
    }
}

/// One agent at one state.
#[derive(Clone, Debug, Serialize)]
pub struct Sample {
    /// The critic's value of the action taken.
    pub q: f64,
    /// The Monte-Carlo return after it (mean over rollouts).
    pub mc: f64,
    /// The standard error of that mean.
    pub mc_se: f64,
    /// The standard deviation of the critic's values over the agent's 7
    /// actions (others' actions fixed).
    pub q_spread: f64,
}

/// What `trainer diagnose` found.
#[derive(Clone, Debug, Serialize)]
pub struct DiagnoseReport {
    /// Episodes the run had trained.
    pub episodes_trained: u64,
    /// Decisions summed into each return (gamma^H < 0.01).
    pub horizon: usize,
    /// The entropy weight alpha used for the soft term.
    pub alpha: f64,
    /// The training-only collision penalty per contact the returns pay, as
    /// its schedule stood at the checkpoint.
    pub collision_penalty: f64,
    /// The reward normaliser's mean and standard deviation used.
    pub reward_mean: f64,
    /// See `reward_mean`.
    pub reward_std: f64,
    /// Mean critic value.
    pub mean_q: f64,
    /// Mean Monte-Carlo return.
    pub mean_mc: f64,
    /// mean(Q - MC): positive when the critic overestimates.
    pub bias: f64,
    /// Root mean square of Q - MC.
    pub rmse: f64,
    /// Pearson correlation of Q and MC over the samples.
    pub correlation: f64,
    /// Standard deviation of the returns over the samples (what a critic
    /// must explain).
    pub mc_spread: f64,
    /// Mean standard error of a sample's Monte-Carlo mean (its noise).
    pub mean_mc_se: f64,
    /// Mean spread of Q over an agent's actions.
    pub mean_q_spread: f64,
    /// Every (state, agent) sample.
    pub samples: Vec<Sample>,
}

/// A state to ask about: the environment just before a decision, and the
/// joint action the actors took there.
struct Probe {
    env: Env,
    obs: Vec<f32>,
    actions: Vec<Action>,
}

/// Runs the diagnostic on the run folder `dir` (its config and its latest
/// checkpoint, or `opts.checkpoint`).
pub fn diagnose(dir: &Path, opts: &DiagnoseOptions, device: &burn::tensor::Device) -> Result<DiagnoseReport> {
    if opts.episodes == 0 || opts.states_per_episode == 0 || opts.rollouts < 2 {
        bail!("diagnose needs at least 1 episode, 1 state per episode and 2 rollouts per state");
    }
    let (cfg, ckpt) = crate::train::export::open_checkpoint(dir, opts.checkpoint.as_deref())?;
    let mut learner = new_learner(&cfg, device)?;
    learner.restore(&ckpt.learner).context("the checkpoint does not fit this run's networks")?;
    let alpha = learner.entropy_weight().unwrap_or(0.0);
    let (reward_mean, reward_std) =
        if cfg.normalise_rewards { normaliser(dir, ckpt.progress.episodes)? } else { (0.0, 1.0) };

    // The rewards of the checkpoint's time: a kept checkpoint from before
    // the collision penalty's schedule completed learned the penalty then.
    let p = cfg.protocol_at(ckpt.progress.episodes.saturating_sub(1));
    let (gamma, k) = (p.gamma as f64, p.decision_period.max(1));
    if !(gamma > 0.0 && gamma < 1.0) {
        bail!("diagnose needs a discount in (0, 1) to cut its returns; this run's gamma is {gamma}");
    }
    let n_step = p.n_step.max(1);
    let horizon = ((0.01f64.ln() / gamma.ln()).ceil() as usize).div_ceil(n_step) * n_step;
    let actors = learner.export_actors()?;
    let base = cfg.env.clone();
    // Long enough for the last probe's returns; a horizon past the env's
    // limit is refused by `Env::new` with the reason.
    let tail = u32::try_from(horizon).unwrap_or(u32::MAX).saturating_add(1).saturating_mul(k);
    let long = fmaac_core::EnvConfig { episode_len: base.episode_len.saturating_add(tail), ..base.clone() };
    let agents = base.num_agents;

    // States: evenly spread over each episode's decisions.
    let decisions = (base.episode_len / k) as usize;
    let every = (decisions / opts.states_per_episode).max(1);
    let probes: Vec<Probe> = (0..opts.episodes)
        .into_par_iter()
        .map(|e| -> Result<Vec<Probe>> {
            let mut env = Env::new(long.clone())?;
            env.reset(derive_seed(opts.seed, DIAGNOSE, e as u64));
            let mut policy = NeuralPolicy::new(actors.clone());
            let mut rng = EnvRng::new(derive_seed(opts.seed, DIAGNOSE + 1, e as u64));
            let (mut probs, mut actions) = (vec![0.0; agents * Action::COUNT], vec![Action::Hover; agents]);
            let mut out = Vec::new();
            for d in 0..decisions {
                let (before, obs) = (env.clone(), env.observations().to_vec());
                policy.act(&obs, env.layout(), ActMode::Sample, &mut rng, &mut probs, &mut actions)?;
                if d % every == every / 2 && out.len() < opts.states_per_episode {
                    out.push(Probe { env: before, obs, actions: actions.clone() });
                }
                for _ in 0..k {
                    env.step(&actions)?;
                }
            }
            Ok(out)
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();

    if probes.is_empty() {
        bail!("the run's episodes ({} steps) hold no decision to probe", base.episode_len);
    }
    // The critic's values at the probes, as one batch.
    let b = probes.len();
    let d = probes[0].obs.len() / agents;
    let mut obs = vec![0.0; agents * b * d];
    let mut acts = vec![0u8; agents * b];
    for (j, pr) in probes.iter().enumerate() {
        for i in 0..agents {
            obs[(i * b + j) * d..(i * b + j + 1) * d].copy_from_slice(&pr.obs[i * d..(i + 1) * d]);
            acts[i * b + j] = pr.actions[i] as u8;
        }
    }
    let q = learner.critic_values(&obs, &acts, b)?;

    let units = Units { alpha, reward_mean, reward_std, horizon };
    let returns: Vec<Vec<Vec<f64>>> = probes
        .par_iter()
        .enumerate()
        .map(|(j, pr)| {
            (0..opts.rollouts)
                .map(|r| {
                    let seed = derive_seed(opts.seed, DIAGNOSE + 2, (j * opts.rollouts + r) as u64);
                    soft_return(pr, &actors, &p, &units, seed)
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;

    let mut samples = Vec::with_capacity(b * agents);
    for (j, (pr, rs)) in probes.iter().zip(&returns).enumerate() {
        for i in 0..agents {
            let row = &q[(i * b + j) * Action::COUNT..(i * b + j + 1) * Action::COUNT];
            let per: Vec<f64> = rs.iter().map(|r| r[i]).collect();
            let (mc, sd) = mean_std(per.iter().copied());
            samples.push(Sample {
                q: row[pr.actions[i] as usize] as f64,
                mc,
                mc_se: sd / (per.len() as f64).sqrt(),
                q_spread: mean_std(row.iter().map(|&v| v as f64)).1,
            });
        }
    }
    let qs: Vec<f64> = samples.iter().map(|s| s.q).collect();
    let mcs: Vec<f64> = samples.iter().map(|s| s.mc).collect();
    let (mean_q, sq) = mean_std(qs.iter().copied());
    let (mean_mc, smc) = mean_std(mcs.iter().copied());
    let cov = qs.iter().zip(&mcs).map(|(a, b)| (a - mean_q) * (b - mean_mc)).sum::<f64>() / qs.len() as f64;
    let m = |f: fn(&Sample) -> f64| samples.iter().map(f).sum::<f64>() / samples.len() as f64;
    Ok(DiagnoseReport {
        episodes_trained: ckpt.progress.episodes,
        horizon,
        alpha,
        collision_penalty: p.collision_penalty as f64,
        reward_mean,
        reward_std,
        mean_q,
        mean_mc,
        bias: mean_q - mean_mc,
        rmse: m(|s| (s.q - s.mc).powi(2)).sqrt(),
        correlation: if sq > 0.0 && smc > 0.0 { cov / (sq * smc) } else { 0.0 },
        mc_spread: smc,
        mean_mc_se: m(|s| s.mc_se),
        mean_q_spread: m(|s| s.q_spread),
        samples,
    })
}

/// The units of the critic's values.
struct Units {
    alpha: f64,
    reward_mean: f64,
    reward_std: f64,
    horizon: usize,
}

/// One rollout's return per agent from `probe`, its first joint action
/// fixed, in the critic's units: blocks of n decisions, each block's
/// discounted reward sum normalised as the buffer does, and `-alpha log
/// pi(a')` at every bootstrap point, weighted as the targets weight them.
fn soft_return(
    probe: &Probe,
    actors: &[fmaac_core::nn::Actor],
    p: &Protocol,
    u: &Units,
    seed: u64,
) -> Result<Vec<f64>> {
    let mut env = probe.env.clone();
    let agents = probe.actions.len();
    let (gamma, n_step) = (p.gamma as f64, p.n_step.max(1));
    let mut policy = NeuralPolicy::new(actors.to_vec());
    let mut rng = EnvRng::new(seed);
    let (mut probs, mut actions) = (vec![0.0; agents * Action::COUNT], probe.actions.clone());
    let (mut total, mut block, mut rewards) = (vec![0.0f64; agents], vec![0.0f64; agents], vec![0.0f32; agents]);
    let (mut weight, mut within) = (1.0f64, 1.0f64);
    for j in 0..u.horizon {
        if j > 0 {
            let layout = *env.layout();
            policy.act(env.observations(), &layout, ActMode::Sample, &mut rng, &mut probs, &mut actions)?;
            if j % n_step == 0 {
                // The soft term of the bootstrap that ended the last block.
                let prev = weight / gamma.powi(n_step as i32);
                for (i, t) in total.iter_mut().enumerate() {
                    let pi = probs[i * Action::COUNT + actions[i] as usize].max(1e-30) as f64;
                    *t -= prev * u.alpha * pi.ln();
                }
            }
        }
        rewards.fill(0.0);
        for _ in 0..p.decision_period.max(1) {
            env.step(&actions)?;
            p.pay(&env, &mut rewards);
        }
        p.mix(&mut rewards);
        for (b, r) in block.iter_mut().zip(&rewards) {
            *b += within * *r as f64;
        }
        within *= gamma;
        if (j + 1) % n_step == 0 {
            for (t, b) in total.iter_mut().zip(&mut block) {
                *t += weight * (*b - u.reward_mean) / u.reward_std;
                *b = 0.0;
            }
            weight *= gamma.powi(n_step as i32);
            within = 1.0;
        }
    }
    Ok(total)
}

/// The normaliser's statistics as logged at the checkpoint's last
/// episode, `episodes` (the latest such line, should a resumed run have
/// played episodes again).
fn normaliser(dir: &Path, episodes: u64) -> Result<(f64, f64)> {
    let path = dir.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let last = text
        .lines()
        .rev()
        .filter_map(|l| serde_json::from_str::<EpisodeRecord>(l).ok())
        .find(|r| r.episode <= episodes);
    match last.and_then(|r| r.reward_mean.zip(r.reward_std)) {
        Some((m, s)) if s > 0.0 => Ok((m, s)),
        _ => bail!(
            "{} logs no reward normaliser statistics (a run from before they were logged, or none yet): \
             the critic's units are unknown",
            path.display()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The soft return against its definition written out: with n = 2,
    /// `sum_b gamma^2b ((r_2b + gamma r_2b+1 - mu) / sigma) - alpha sum_b>=1
    /// gamma^2(b-1) log pi(a_2b)`, from the per-decision rewards and
    /// log-probabilities of the same rollout replayed by hand.
    #[test]
    fn the_soft_return_weights_blocks_and_bootstraps_as_the_targets_do() {
        let cfg = fmaac_core::EnvConfig { num_agents: 2, episode_len: 500, ..Default::default() };
        let layout = fmaac_core::ObsLayout::new(cfg.resolved_radar_slots());
        let device = burn::tensor::Device::flex();
        let actors = fmaac_learn::nets::actor::ActorBank::init(fmaac_core::nn::ActorArch::maac(), layout, 2, &device)
            .to_core()
            .unwrap();
        let mut env = Env::new(cfg).unwrap();
        env.reset(9);
        let probe = Probe { obs: env.observations().to_vec(), env, actions: vec![Action::Up, Action::Forward] };
        let p = Protocol {
            decision_period: 3,
            n_step: 2,
            team_reward: 0.25,
            collision_penalty: 5.0,
            big_bonus: 0.0,
            gamma: 0.9,
        };
        let u = Units { alpha: 0.3, reward_mean: 0.2, reward_std: 2.0, horizon: 8 };
        let got = soft_return(&probe, &actors, &p, &u, 5).unwrap();

        // The same rollout by hand: rewards r_j and log pi(a_j) per decision.
        let (mut env, mut policy, mut rng) = (probe.env.clone(), NeuralPolicy::new(actors), EnvRng::new(5));
        let (mut probs, mut actions) = (vec![0.0; 14], probe.actions.clone());
        let (mut r, mut log_pi) = (Vec::new(), Vec::new());
        for j in 0..8 {
            if j > 0 {
                let layout = *env.layout();
                policy.act(env.observations(), &layout, ActMode::Sample, &mut rng, &mut probs, &mut actions).unwrap();
            }
            log_pi.push([0, 1].map(|i| (probs[i * 7 + actions[i] as usize] as f64).ln()));
            let mut sum = [0.0f32; 2];
            for _ in 0..3 {
                env.step(&actions).unwrap();
                p.pay(&env, &mut sum);
            }
            p.mix(&mut sum);
            r.push(sum.map(|x| x as f64));
        }
        assert!(r.iter().flatten().any(|&x| x != 0.0), "the rollout pays something");
        for i in 0..2 {
            let mut want = 0.0;
            for b in 0..4 {
                want += 0.81f64.powi(b) * ((r[2 * b as usize][i] + 0.9 * r[2 * b as usize + 1][i] - 0.2) / 2.0);
                if b >= 1 {
                    want -= 0.81f64.powi(b - 1) * 0.3 * log_pi[2 * b as usize][i];
                }
            }
            assert!((got[i] - want).abs() < 1e-6 * want.abs().max(1.0), "UAV {i}: {} vs {want}", got[i]);
        }
    }
}
