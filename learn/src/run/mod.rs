//! A training run, one batch of episodes at a time: [`Run`] holds the
//! learner, its environments and the run's counters, and
//! [`Run::play_batch`] plays the next `envs` episodes together, updating
//! as they go. Whoever drives it keeps the files (`trainer train`: a run
//! folder) and decides when to pause between batches. The same config,
//! seed and checkpoint give the same batches whoever drives.

mod on_policy;
mod replay;

pub use on_policy::new_ppo;
pub use replay::new_learner;

use anyhow::{Result, bail};
use burn::tensor::Device;
use fmaac_core::PolicyFile;
use fmaac_core::nn::Actor;
use web_time::Instant;

use crate::checkpoint::{Checkpoint, Progress};
use crate::config::TrainConfig;
use crate::learner::UpdateStats;
use crate::stats::mean;

/// One line of `metrics.jsonl`: a finished episode, and the mean of the
/// updates made while it ran.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// 1-based episode number.
    pub episode: u64,
    /// Environment steps of the run when it ended (all environments).
    pub env_steps: u64,
    /// Mean over UAVs of their episode return.
    pub mean_episode_reward: f64,
    /// Small cargo delivered.
    pub small: u32,
    /// Big cargo delivered.
    pub big: u32,
    /// The paper's Score ([`fmaac_core::EpisodeMetrics::score`]).
    pub score: f64,
    /// Distance flown by all UAVs (m).
    pub movement: f64,
    /// Collisions.
    pub collisions: u32,
    /// Updates of the run so far.
    pub updates: u64,
    /// Mean critic loss of this episode's updates (none before the first).
    pub critic_loss: Option<f64>,
    /// Mean actor loss.
    pub actor_loss: Option<f64>,
    /// Mean policy entropy (nats).
    pub policy_entropy: Option<f64>,
    /// Mean attention entropy (nats).
    pub attention_entropy: Option<f64>,
    /// Mean fraction of non-zero dissimilarity weights (F-MAAC).
    pub dissimilarity_nonzero: Option<f64>,
    /// Training wall time of the run so far (s): the time its batches took
    /// to play and update, over all sessions.
    pub wall_seconds: f64,
    /// Mean entropy weight alpha of the episode's updates (MAAC, F-MAAC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Mean critic value of the sampled transitions' actions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_mean: Option<f64>,
    /// Mean critic target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_mean: Option<f64>,
    /// Mean standard deviation of the actors' advantages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub advantage_std: Option<f64>,
    /// The reward normaliser's mean and standard deviation (the replay
    /// buffer's, averaged over UAVs) when the episode ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_mean: Option<f64>,
    /// See `reward_mean`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_std: Option<f64>,
    /// PPO: the mean share of samples whose ratio left the clip range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_fraction: Option<f64>,
}

/// What a batch's play measured besides its episodes.
#[derive(Default)]
struct Played {
    /// The updates made while it ran.
    stats: Vec<UpdateStats>,
    /// Seconds in rollouts (choosing actions and stepping), without updates.
    rollout_seconds: f64,
}

/// A finished batch of episodes.
#[derive(Clone, Debug, Default)]
pub struct BatchOutcome {
    /// One record per episode, in environment order.
    pub records: Vec<EpisodeRecord>,
    /// Seconds the batch spent in rollouts, without the updates.
    pub rollout_seconds: f64,
}

/// The learner kind's state (boxed: one lives per run).
enum Learning {
    Replay(Box<replay::ReplayRun>),
    OnPolicy(Box<on_policy::OnPolicyRun>),
}

/// A training run in memory: the learner, its environments and counters.
pub struct Run {
    cfg: TrainConfig,
    progress: Progress,
    learning: Learning,
}

impl Run {
    /// Starts the run `cfg`, or continues it from `ckpt` (which must be
    /// this config's: [`TrainConfig::fingerprint`]).
    pub fn new(cfg: TrainConfig, ckpt: Option<&Checkpoint>, device: &Device) -> Result<Self> {
        cfg.validate()?;
        if let Some(c) = ckpt
            && c.fingerprint != cfg.fingerprint()
        {
            bail!("the checkpoint belongs to another config than this run's");
        }
        let learning = if cfg.algo.is_on_policy() {
            Learning::OnPolicy(Box::new(on_policy::OnPolicyRun::new(&cfg, ckpt, device)?))
        } else {
            Learning::Replay(Box::new(replay::ReplayRun::new(&cfg, ckpt, device)?))
        };
        let progress = ckpt.map(|c| c.progress.clone()).unwrap_or_default();
        Ok(Self { cfg, progress, learning })
    }

    /// The run's config.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Where the run stands.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// Whether the run has played its episode budget.
    pub fn is_finished(&self) -> bool {
        self.progress.episodes >= self.cfg.episodes
    }

    /// Plays the next batch: `envs` episodes together (fewer at the end of
    /// the budget), with the updates due while they run. Nothing to play
    /// once the run is finished.
    pub fn play_batch(&mut self) -> Result<BatchOutcome> {
        let left = self.cfg.episodes.saturating_sub(self.progress.episodes);
        let k = (self.cfg.envs as u64).min(left) as usize;
        if k == 0 {
            return Ok(BatchOutcome::default());
        }
        let started = Instant::now();
        let played = match &mut self.learning {
            Learning::Replay(r) => r.play(&self.cfg, k, &mut self.progress)?,
            Learning::OnPolicy(r) => r.play(&self.cfg, k, &mut self.progress)?,
        };
        // Time spent playing and updating: a driver's pauses between
        // batches (a page's Pause button) do not count.
        self.progress.wall_seconds += started.elapsed().as_secs_f64();
        let first = self.progress.episodes + 1;
        let records = match &self.learning {
            Learning::Replay(r) => r.records(first, &self.progress, &played.stats),
            Learning::OnPolicy(r) => r.records(first, &self.progress, &played.stats),
        };
        self.progress.episodes += records.len() as u64;
        Ok(BatchOutcome { records, rollout_seconds: played.rollout_seconds })
    }

    /// A checkpoint of the run as it stands.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        let learner = match &self.learning {
            Learning::Replay(r) => r.state()?,
            Learning::OnPolicy(r) => r.state()?,
        };
        Ok(Checkpoint { progress: self.progress.clone(), fingerprint: self.cfg.fingerprint(), learner })
    }

    /// The actors in plain Rust: one per UAV, or the one shared actor of
    /// the on-policy learners.
    pub fn export_actors(&self) -> Result<Vec<Actor>> {
        match &self.learning {
            Learning::Replay(r) => r.export_actors(),
            Learning::OnPolicy(r) => r.export_actors(),
        }
    }

    /// The actors as a policy file, after the episodes played so far.
    pub fn policy_file(&self) -> Result<PolicyFile> {
        policy_file(&self.cfg, self.export_actors()?, self.progress.episodes)
    }
}

/// The policy file of `actors` after `episodes` episodes of the run `cfg`.
pub fn policy_file(cfg: &TrainConfig, actors: Vec<Actor>, episodes: u64) -> Result<PolicyFile> {
    let (arch, env) = (cfg.hyper.actor().clone(), cfg.env.clone());
    let mut file = crate::policy::policy_file(cfg.algo.name(), arch, env, cfg.seed, episodes, actors)?;
    file.meta.decision_period = cfg.decision_period;
    Ok(file)
}

/// The log line of an episode that just ended in `env`, with the mean of
/// `stats`, the updates made while it ran.
fn record(env: &fmaac_core::Env, episode: u64, progress: &Progress, stats: &[UpdateStats]) -> EpisodeRecord {
    let m = |f: fn(&UpdateStats) -> f64| mean(stats.iter().map(f));
    let mo = |f: fn(&UpdateStats) -> Option<f64>| mean(stats.iter().filter_map(f));
    let em = env.metrics();
    EpisodeRecord {
        episode,
        env_steps: progress.env_steps,
        mean_episode_reward: em.mean_return(),
        small: em.small_delivered,
        big: em.big_delivered,
        score: em.score() as f64,
        movement: em.movement,
        collisions: em.collisions,
        updates: progress.updates,
        critic_loss: m(|s| s.critic_loss),
        actor_loss: m(|s| s.actor_loss),
        policy_entropy: m(|s| s.policy_entropy),
        attention_entropy: mo(|s| s.attention_entropy),
        dissimilarity_nonzero: mo(|s| s.dissimilarity_nonzero),
        wall_seconds: progress.wall_seconds,
        alpha: mo(|s| s.alpha),
        q_mean: mo(|s| s.q_mean),
        target_mean: mo(|s| s.target_mean),
        advantage_std: mo(|s| s.advantage_std),
        reward_mean: None,
        reward_std: None,
        clip_fraction: mo(|s| s.clip_fraction),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Algo;

    /// The records without their clock, which no two runs share.
    fn unclocked(mut records: Vec<EpisodeRecord>) -> Vec<EpisodeRecord> {
        records.iter_mut().for_each(|r| r.wall_seconds = 0.0);
        records
    }

    fn play_all(run: &mut Run) -> Vec<EpisodeRecord> {
        let mut all = Vec::new();
        while !run.is_finished() {
            all.extend(run.play_batch().unwrap().records);
        }
        all
    }

    /// Batches number their episodes in order, stop at the budget (the
    /// last one short), and count the run's steps and updates.
    #[test]
    fn batches_cover_the_budget_in_order() {
        let device = Device::flex();
        for algo in [Algo::Fmaac, Algo::Mappo] {
            let mut run = Run::new(TrainConfig::tiny(algo, 5), None, &device).unwrap();
            let sizes: Vec<usize> =
                std::iter::from_fn(|| (!run.is_finished()).then(|| run.play_batch().unwrap().records.len())).collect();
            assert_eq!(sizes, [2, 2, 1], "{}", algo.name());
            assert!(run.play_batch().unwrap().records.is_empty(), "a finished run plays nothing");
            let p = run.progress();
            assert_eq!((p.episodes, p.env_steps), (5, 5 * 40), "{}", algo.name());
            assert!(p.updates > 0, "{} updated", algo.name());
            assert_eq!(run.policy_file().unwrap().meta.episodes, 5);
        }
    }

    /// The same config and seed give the same records; an on-policy run
    /// resumed from its checkpoint's bytes plays on exactly as one that
    /// never stopped (a replay learner's buffer is not in a checkpoint, so
    /// it refills instead).
    #[test]
    fn runs_repeat_and_resume_from_checkpoint_bytes() {
        let device = Device::flex();
        let cfg = TrainConfig::tiny(Algo::Mappo, 6);
        let whole = unclocked(play_all(&mut Run::new(cfg.clone(), None, &device).unwrap()));
        assert_eq!(unclocked(play_all(&mut Run::new(cfg.clone(), None, &device).unwrap())), whole);

        let mut first = Run::new(cfg.clone(), None, &device).unwrap();
        let mut head = first.play_batch().unwrap().records;
        head.extend(first.play_batch().unwrap().records);
        let bytes = first.checkpoint().unwrap().to_bytes().unwrap();
        let ckpt = Checkpoint::from_bytes(&bytes).unwrap();
        let mut resumed = Run::new(cfg.clone(), Some(&ckpt), &device).unwrap();
        assert_eq!(resumed.progress().episodes, 4);
        head.extend(play_all(&mut resumed));
        assert_eq!(unclocked(head), whole);

        let mut other = cfg.clone();
        other.seed += 1;
        let err = Run::new(other, Some(&ckpt), &device).err().expect("another config's checkpoint");
        assert!(format!("{err:#}").contains("another config"), "{err:#}");
    }
}
