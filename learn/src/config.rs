//! A training run's full configuration: the algorithm's hyperparameters,
//! the rollout protocol (paper Table 5) and the environment. The resolved
//! config is written to the run folder, so a run records everything it
//! depends on and `--resume` reads it back.

use anyhow::{Result, bail};
use fmaac_core::EnvConfig;

use crate::ddpg::DdpgHyper;
use crate::maac::MaacHyper;
use crate::ppo::PpoHyper;

/// The learners `trainer train` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// MAAC: MLP actors, attention critic.
    Maac,
    /// F-MAAC: sensor-fusion actors, attention critic with the
    /// dissimilarity layer.
    Fmaac,
    /// MADDPG: MLP actors, one centralised MLP critic per agent.
    Maddpg,
    /// DDPG: each agent's critic sees only its own observation and action.
    Ddpg,
    /// MAPPO: PPO with one shared actor and a centralised value function.
    Mappo,
    /// IPPO: MAPPO with each UAV's value from its own observation.
    Ippo,
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algo {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        Self::from_name(s)
    }
}

impl Algo {
    /// Every learner, in the order the docs list them.
    pub const ALL: [Algo; 6] = [Algo::Fmaac, Algo::Maac, Algo::Maddpg, Algo::Ddpg, Algo::Mappo, Algo::Ippo];

    /// The learner of a name ([`Algo::name`]).
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL.iter().copied().find(|a| a.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|a| a.name()).collect();
            anyhow::anyhow!("{name:?} is not a learner ({})", names.join(", "))
        })
    }

    /// The name in policy files and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Maac => "maac",
            Self::Fmaac => "fmaac",
            Self::Maddpg => "maddpg",
            Self::Ddpg => "ddpg",
            Self::Mappo => "mappo",
            Self::Ippo => "ippo",
        }
    }

    /// The paper's hyperparameters for this algorithm.
    pub fn hyper(self) -> Hyper {
        match self {
            Self::Maac => Hyper::Maac(MaacHyper::maac()),
            Self::Fmaac => Hyper::Maac(MaacHyper::fmaac()),
            Self::Maddpg | Self::Ddpg => Hyper::Ddpg(DdpgHyper::paper()),
            Self::Mappo => Hyper::Ppo(PpoHyper::mappo()),
            Self::Ippo => Hyper::Ppo(PpoHyper::ippo()),
        }
    }

    /// The on-policy learners (MAPPO, IPPO), which learn from rollout
    /// segments instead of a replay buffer.
    pub fn is_on_policy(self) -> bool {
        matches!(self, Self::Mappo | Self::Ippo)
    }

    /// The attention-critic learners (MAAC, F-MAAC), against the baselines.
    pub fn is_maac(self) -> bool {
        matches!(self, Self::Maac | Self::Fmaac)
    }
}

/// A learner's hyperparameters. Untagged in JSON: the two field sets
/// differ, and a run's config stays readable as it was.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Hyper {
    /// MAAC and F-MAAC.
    Maac(MaacHyper),
    /// MADDPG and DDPG.
    Ddpg(DdpgHyper),
    /// MAPPO and IPPO.
    Ppo(PpoHyper),
}

impl Hyper {
    /// The actors' architecture.
    pub fn actor(&self) -> &fmaac_core::nn::ActorArch {
        match self {
            Self::Maac(h) => &h.actor,
            Self::Ddpg(h) => &h.actor,
            Self::Ppo(h) => &h.actor,
        }
    }

    /// Rejects settings that cannot train, naming the field.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Maac(h) => h.validate(),
            Self::Ddpg(h) => h.validate(),
            Self::Ppo(h) => h.validate(),
        }
    }
}

/// Everything a run depends on.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The learner.
    pub algo: Algo,
    /// Episodes to train in total (the paper: 20 000 and 150 000).
    pub episodes: u64,
    /// Environments stepped together (the reference MAAC: 12; the paper's
    /// authors: 1). Each counts its own episodes.
    pub envs: usize,
    /// Environment steps, summed over the environments, between update
    /// cycles (MAAC: 250; MADDPG, DDPG: 100).
    pub steps_per_update: usize,
    /// Updates per cycle (MAAC: 2; MADDPG, DDPG: 1).
    pub updates_per_cycle: usize,
    /// Minibatch size (1024).
    pub batch: usize,
    /// Replay capacity in joint transitions (1e6).
    pub buffer: usize,
    /// Normalise sampled rewards by the buffer's mean and std (the
    /// reference's default).
    pub normalise_rewards: bool,
    /// Seed of everything: initialisation, environments, sampling.
    pub seed: u64,
    /// Episodes between checkpoints.
    pub checkpoint_every: u64,
    /// Episodes between checkpoints kept in `checkpoints/` beside the
    /// latest one (0: only the latest), so `trainer diagnose --checkpoint`
    /// can look at the critic before, during and after a collapse.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub keep_checkpoints_every: u64,
    /// The learner's hyperparameters.
    pub hyper: Hyper,
    /// The environment (its `episode_len` is the training episode length).
    pub env: EnvConfig,
    /// Physics steps per decision: the actors act every k steps and hold
    /// the action, and one transition sums the held steps' rewards (1: the
    /// paper's, a decision every 0.02 s step). `steps_per_update` then
    /// counts decisions, and `gamma` discounts per decision. Recorded in
    /// the policy file, so `eval` and the playground play it as trained.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub decision_period: u32,
    /// Decisions in one target's return: `y = sum_t gamma^t r_t + gamma^n
    /// Q'(o_n, a_n)` (1: the paper's one-step targets).
    #[serde(default = "one_usize", skip_serializing_if = "is_one_usize")]
    pub n_step: usize,
    /// Team reward mixing w in [0, 1]: each UAV learns from `(1 - w) r_i +
    /// w mean_j r_j`, so crowding one cube is no UAV's best reply (0: the
    /// paper's individual rewards). Metrics still report the env's own.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub team_reward: f64,
    /// The collision penalty: a training-only cost per contact that begins, on top of the env's
    /// -10 (0: the paper's rewards). Learned policies that rush cargo accept
    /// a -10 contact for a +40 delivery; the penalty makes a crash cost more than that.
    /// Metrics and evaluation still count the env's own rewards.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub collision_penalty: f64,
    /// The first episode (0-based) that pays `collision_penalty` (0: from
    /// the start). Paid from the start, the penalty stops the exploration
    /// that finds the first deliveries (docs/results); paid later, it
    /// meets actors that already know what flying is for.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub collision_penalty_from: u64,
    /// Episodes over which the penalty grows linearly from 0 to
    /// `collision_penalty`, from `collision_penalty_from` on (0: all at
    /// once), so the critic's targets do not jump.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub collision_penalty_ramp: u64,
    /// A training-only bonus to each holder of a big cube when a second UAV
    /// joins it and again when the pair delivers it, on top of the env's
    /// rewards (0: the paper's). Per UAV the paper pays about as much for a
    /// big cube (+40 or +50) as for a small one (+40), though a big one
    /// takes two UAVs that must meet; learned policies carry a third of the
    /// planner's. Metrics and evaluation still count the env's own rewards.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub big_bonus: f64,
}

/// Environments of the on-policy learners by default.
pub const ON_POLICY_ENVS: usize = 32;

fn one() -> u32 {
    1
}

fn is_one(v: &u32) -> bool {
    *v == 1
}

fn one_usize() -> usize {
    1
}

fn is_one_usize(v: &usize) -> bool {
    *v == 1
}

/// Leaves a count that is off (zero) out of `config.json`, so configs
/// without the field read back the same.
fn is_zero<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

impl TrainConfig {
    /// The paper's settings for `algo` on the default environment, with
    /// observations scaled (our stand-in for the reference's input batch
    /// norm).
    pub fn paper(algo: Algo) -> Self {
        let env = EnvConfig { obs_scaling: fmaac_core::ObsScaling::Scaled, ..EnvConfig::default() };
        Self {
            algo,
            episodes: 20_000,
            // The on-policy learners need many environments at once (the
            // paper has none; MAPPO's reference uses 8 to 128).
            envs: if algo.is_on_policy() { ON_POLICY_ENVS } else { 1 },
            steps_per_update: if algo.is_maac() { 250 } else { 100 },
            updates_per_cycle: if algo.is_maac() { 2 } else { 1 },
            batch: 1024,
            buffer: 1_000_000,
            normalise_rewards: true,
            seed: 1,
            checkpoint_every: 25,
            keep_checkpoints_every: 0,
            hyper: algo.hyper(),
            env,
            decision_period: 1,
            n_step: 1,
            team_reward: 0.0,
            collision_penalty: 0.0,
            collision_penalty_from: 0,
            collision_penalty_ramp: 0,
            big_bonus: 0.0,
        }
    }

    /// A run small enough for tests in a debug build: the paper's settings
    /// for `algo` on 2 UAVs, a 4 x 4 map with one building and 40-step
    /// episodes, 2 environments, and 16-wide networks.
    pub fn tiny(algo: Algo, episodes: u64) -> Self {
        let mut c = Self::paper(algo);
        c.env = EnvConfig {
            num_agents: 2,
            map_size: 4,
            num_buildings: 1,
            episode_len: 40,
            obs_scaling: fmaac_core::ObsScaling::Scaled,
            ..EnvConfig::default()
        };
        (c.episodes, c.envs, c.batch, c.steps_per_update, c.buffer) = (episodes, 2, 32, 20, 10_000);
        match &mut c.hyper {
            Hyper::Maac(h) => (h.hidden, h.heads) = (16, 2),
            Hyper::Ddpg(h) => h.hidden = 16,
            Hyper::Ppo(h) => (h.value_hidden, h.rollout_len, h.epochs, h.minibatches) = (16, 10, 2, 2),
        }
        c
    }

    /// The default protocol of `trainer train` for `algo`:
    /// `configs/default.toml` (docs/results reports it).
    pub fn default_protocol(algo: Algo) -> Self {
        super::config_file::bundled("default", algo)
    }

    /// The learner's discount per decision.
    pub fn gamma(&self) -> f64 {
        match &self.hyper {
            Hyper::Maac(h) => h.gamma,
            Hyper::Ddpg(h) => h.gamma,
            Hyper::Ppo(h) => h.gamma,
        }
    }

    /// How the rollouts turn steps into transitions once the collision
    /// penalty's schedule is complete.
    pub fn protocol(&self) -> super::rollout::Protocol {
        self.protocol_at(u64::MAX)
    }

    /// How the rollouts turn the steps of episode `episode` (0-based) into
    /// transitions: the collision penalty follows its schedule. A batch of
    /// `envs` episodes played together pays the penalty of its first.
    pub fn protocol_at(&self, episode: u64) -> super::rollout::Protocol {
        super::rollout::Protocol {
            decision_period: self.decision_period,
            n_step: self.n_step,
            team_reward: self.team_reward as f32,
            collision_penalty: (self.collision_penalty * self.collision_penalty_share(episode)) as f32,
            big_bonus: self.big_bonus as f32,
            gamma: self.gamma() as f32,
        }
    }

    /// The share (0 to 1) of `collision_penalty` that episode `episode`
    /// pays.
    fn collision_penalty_share(&self, episode: u64) -> f64 {
        let Some(into) = episode.checked_sub(self.collision_penalty_from) else {
            return 0.0;
        };
        match self.collision_penalty_ramp {
            0 => 1.0,
            ramp => ((into + 1) as f64 / ramp as f64).min(1.0),
        }
    }

    /// Rejects a config that cannot run, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.env.validate().map_err(|e| anyhow::anyhow!("invalid environment config: {e}"))?;
        self.hyper.validate()?;
        for (name, v) in [
            ("envs", self.envs),
            ("steps_per_update", self.steps_per_update),
            ("updates_per_cycle", self.updates_per_cycle),
            ("batch", self.batch),
            ("buffer", self.buffer),
        ] {
            if v == 0 {
                bail!("{name} must be at least 1");
            }
        }
        if self.envs > 1024 {
            bail!("envs must be at most 1024, got {}", self.envs);
        }
        if self.checkpoint_every == 0 {
            bail!("checkpoint_every must be at least 1");
        }
        let max_k = fmaac_core::policy_file::MAX_DECISION_PERIOD;
        if !(1..=max_k).contains(&self.decision_period) {
            bail!("decision_period must be between 1 and {max_k}, got {}", self.decision_period);
        }
        if !(1..=100).contains(&self.n_step) {
            bail!("n_step must be between 1 and 100, got {}", self.n_step);
        }
        if !(0.0..=1.0).contains(&self.team_reward) {
            bail!("team_reward must be in [0, 1], got {}", self.team_reward);
        }
        if !(0.0..=1000.0).contains(&self.collision_penalty) {
            bail!("collision_penalty must be between 0 and 1000, got {}", self.collision_penalty);
        }
        if !(0.0..=1000.0).contains(&self.big_bonus) {
            bail!("big_bonus must be between 0 and 1000, got {}", self.big_bonus);
        }
        match (&self.hyper, self.algo) {
            (Hyper::Maac(h), Algo::Maac) if h.dissimilarity != crate::nets::critic::Dissimilarity::Off => {
                bail!("MAAC has no dissimilarity layer; train --algo fmaac, or set maac.dissimilarity = \"off\"")
            }
            (Hyper::Maac(_) | Hyper::Ddpg(_), a) if a.is_on_policy() => {
                bail!("{} needs PPO hyperparameters", a.name())
            }
            (Hyper::Ppo(_), a) if !a.is_on_policy() => bail!("{} needs its own hyperparameters, not PPO's", a.name()),
            (Hyper::Maac(_), a) if !a.is_maac() => bail!("{} needs DDPG hyperparameters, not MAAC's", a.name()),
            (Hyper::Ddpg(_), a) if a.is_maac() => bail!("{} needs MAAC hyperparameters, not DDPG's", a.name()),
            (Hyper::Ppo(h), a) if h.centralised_value != (a == Algo::Mappo) => bail!(
                "{} has {} value function; centralised_value must be {}",
                a.name(),
                if a == Algo::Mappo { "a centralised" } else { "each UAV's own" },
                a == Algo::Mappo
            ),
            _ => {}
        }
        if self.algo.is_on_policy() && self.n_step > 1 {
            bail!("n_step is a replay learners' setting; {} learns on-policy (GAE: set gae_lambda)", self.algo.name());
        }
        Ok(())
    }

    /// A run's `config.json`, naming any setting this version no longer
    /// has ([`super::config_file::REMOVED`]) rather than an unknown field.
    pub fn from_json(text: &str) -> Result<Self> {
        let value: serde_json::Value = serde_json::from_str(text)?;
        if let Some((key, why)) =
            super::config_file::REMOVED.iter().find(|(k, _)| *k != "hyper" && value.get(k).is_some())
        {
            bail!("`{key}` is no longer a setting: {why}; commit 599e379 still trains this run");
        }
        if let Some(serde_json::Value::Object(env)) = value.get("env")
            && let Some(reason) = fmaac_core::config::removed_field(|k| env.contains_key(k))
        {
            bail!("its env config cannot be read: {reason}");
        }
        Ok(serde_json::from_value(value)?)
    }

    /// The config with the fields that may change on resume (the episode
    /// budget, the checkpoint interval) cleared, to compare a checkpoint
    /// with the run it claims to belong to.
    pub fn fingerprint(&self) -> String {
        let mut c = self.clone();
        c.episodes = 0;
        c.checkpoint_every = 0;
        c.keep_checkpoints_every = 0;
        serde_json::to_string(&c).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_validate_and_bad_fields_are_named() {
        for algo in [Algo::Maac, Algo::Fmaac, Algo::Maddpg, Algo::Ddpg] {
            TrainConfig::paper(algo).validate().unwrap();
        }
        let mut c = TrainConfig::paper(Algo::Fmaac);
        c.batch = 0;
        assert!(c.validate().unwrap_err().to_string().contains("batch"));
        let mut c = TrainConfig::paper(Algo::Maac);
        c.hyper = Hyper::Maac(MaacHyper { heads: 3, ..MaacHyper::maac() });
        assert!(c.validate().unwrap_err().to_string().contains("heads"));
        c.hyper =
            Hyper::Maac(MaacHyper { dissimilarity: crate::nets::critic::Dissimilarity::Paper, ..MaacHyper::maac() });
        assert!(c.validate().unwrap_err().to_string().contains("dissimilarity"));
        c.hyper = Hyper::Ddpg(DdpgHyper::paper());
        assert!(c.validate().unwrap_err().to_string().contains("DDPG"));
        let mut c = TrainConfig::paper(Algo::Ddpg);
        c.hyper = Hyper::Ddpg(DdpgHyper { tau: 2.0, ..DdpgHyper::paper() });
        assert!(c.validate().unwrap_err().to_string().contains("tau"));
        // Both hyperparameter sets read back as what they were.
        for algo in [Algo::Maac, Algo::Ddpg] {
            let c = TrainConfig::paper(algo);
            let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
            assert_eq!(back, c);
        }
        let json = serde_json::to_string(&TrainConfig::paper(Algo::Fmaac)).unwrap();
        for field in ["decision_period", "n_step", "team_reward", "collision_penalty", "big_bonus"] {
            // (also rules out collision_penalty_from and _ramp)
            assert!(!json.contains(field), "the paper's protocol writes no {field}");
        }
        let back: TrainConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, TrainConfig::paper(Algo::Fmaac));
        assert!(serde_json::from_str::<TrainConfig>(&json.replace("\"batch\"", "\"batchh\"")).is_err());
    }

    /// An earlier run's config.json that uses a removed setting names it.
    #[test]
    fn a_run_config_with_a_removed_setting_names_it() {
        let plain = serde_json::to_value(TrainConfig::paper(Algo::Maac)).unwrap();
        assert_eq!(TrainConfig::from_json(&plain.to_string()).unwrap(), TrainConfig::paper(Algo::Maac));
        let mut v = plain.clone();
        v["guide_envs"] = 1.into();
        let e = TrainConfig::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(e.contains("guide_envs") && e.contains("599e379"), "{e}");
        let mut v = plain;
        v["env"]["partner_call"] = true.into();
        let e = TrainConfig::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(e.contains("partner_call") && e.contains("no longer a setting"), "{e}");
    }

    #[test]
    fn the_on_policy_learners_refuse_replay_settings_and_foreign_hyperparameters() {
        for algo in [Algo::Mappo, Algo::Ippo] {
            TrainConfig::paper(algo).validate().unwrap();
            let c = super::super::config_file::bundled("default", algo);
            c.validate().unwrap();
            assert_eq!((c.decision_period, c.n_step, c.envs), (5, 1, ON_POLICY_ENVS));
            let bad = TrainConfig { n_step: 3, ..c.clone() };
            assert!(bad.validate().unwrap_err().to_string().contains("n_step"), "{}", algo.name());
            let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
            assert_eq!(back, c, "PPO's settings read back as PPO's");
        }
        let mut c = TrainConfig::paper(Algo::Ippo);
        c.hyper = Hyper::Ppo(PpoHyper::mappo());
        assert!(c.validate().unwrap_err().to_string().contains("centralised_value"));
        c.hyper = Algo::Maac.hyper();
        assert!(c.validate().unwrap_err().to_string().contains("PPO"));
        let mut c = TrainConfig::paper(Algo::Maac);
        c.hyper = Algo::Mappo.hyper();
        assert!(c.validate().unwrap_err().to_string().contains("PPO's"));
    }

    #[test]
    fn the_levers_are_checked_and_recorded() {
        let mut c = TrainConfig {
            decision_period: 5,
            n_step: 3,
            team_reward: 0.5,
            collision_penalty: 30.0,
            ..TrainConfig::paper(Algo::Fmaac)
        };
        c.validate().unwrap();
        let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        assert_ne!(c.fingerprint(), TrainConfig::paper(Algo::Fmaac).fingerprint());
        let p = c.protocol();
        assert_eq!((p.decision_period, p.n_step, p.team_reward, p.collision_penalty, p.gamma), (5, 3, 0.5, 30.0, 0.99));
        for (bad, field) in [
            (TrainConfig { decision_period: 0, ..c.clone() }, "decision_period"),
            (TrainConfig { n_step: 0, ..c.clone() }, "n_step"),
            (TrainConfig { team_reward: 1.5, ..c.clone() }, "team_reward"),
            (TrainConfig { collision_penalty: -1.0, ..c.clone() }, "collision_penalty"),
            (TrainConfig { collision_penalty: f64::NAN, ..c.clone() }, "collision_penalty"),
            (TrainConfig { big_bonus: -5.0, ..c.clone() }, "big_bonus"),
            (TrainConfig { big_bonus: f64::NAN, ..c.clone() }, "big_bonus"),
        ] {
            assert!(bad.validate().unwrap_err().to_string().contains(field), "{field}");
        }
        c.team_reward = f64::NAN;
        assert!(c.validate().is_err());
    }

    #[test]
    fn the_collision_penalty_starts_late_and_ramps() {
        let c = TrainConfig {
            collision_penalty: 20.0,
            collision_penalty_from: 100,
            collision_penalty_ramp: 4,
            ..TrainConfig::paper(Algo::Maac)
        };
        c.validate().unwrap();
        let penalty = |e| c.protocol_at(e).collision_penalty;
        assert_eq!(
            [penalty(0), penalty(99), penalty(100), penalty(101), penalty(103), penalty(5000)],
            [0.0, 0.0, 5.0, 10.0, 20.0, 20.0]
        );
        assert_eq!(c.protocol().collision_penalty, 20.0, "the completed schedule's penalty");
        let at_once = TrainConfig { collision_penalty_ramp: 0, ..c.clone() };
        assert_eq!(
            (at_once.protocol_at(99).collision_penalty, at_once.protocol_at(100).collision_penalty),
            (0.0, 20.0)
        );
        let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        assert_ne!(c.fingerprint(), at_once.fingerprint());
        // A schedule of no penalty is no penalty.
        let unpenalised = TrainConfig { collision_penalty: 0.0, ..c };
        unpenalised.validate().unwrap();
        assert_eq!(unpenalised.protocol_at(5000).collision_penalty, 0.0);
    }
}
