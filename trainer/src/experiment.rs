//! `trainer experiment`: the paper's section 5 experiments, one command
//! each. Every learner is trained with its paper settings on every seed
//! (folders `OUT/ALGO-sSEED`), then [`crate::compare`] draws the curves,
//! evaluates the policies and writes the table and box plots into OUT.
//!
//! Re-running the same command continues: finished runs are kept, stopped
//! ones resume from their checkpoints, and a larger `--episodes` extends
//! them all.

use std::path::PathBuf;

use anyhow::Result;
use burn::tensor::Device;
use fmaac_core::EnvConfig;

use crate::compare::{CompareOptions, CompareReport, compare};
use crate::train::many::{Job, Start, train_all};
use crate::train::{Algo, TrainConfig};

/// The experiments of the paper's section 5.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Experiment {
    /// Fig. 9: mean episode reward of DDPG, MADDPG, MAAC and F-MAAC over
    /// 20 000 episodes.
    Fig9,
    /// Fig. 10: F-MAAC against MAAC over 150 000 episodes.
    Fig10,
    /// Table 7 and Fig. 11: the MAAC and F-MAAC models of Fig. 10 (150 000
    /// episodes) evaluated 100 episodes x 3000 steps. It shares Fig. 10's
    /// runs folder, so after `fig10` it only evaluates.
    Table7,
}

impl Experiment {
    /// The learners compared.
    pub fn algos(self) -> &'static [Algo] {
        match self {
            Self::Fig9 => &[Algo::Ddpg, Algo::Maddpg, Algo::Maac, Algo::Fmaac],
            Self::Fig10 | Self::Table7 => &[Algo::Maac, Algo::Fmaac],
        }
    }

    /// The paper's training budget in episodes.
    pub fn paper_episodes(self) -> u64 {
        match self {
            Self::Fig9 => 20_000,
            Self::Fig10 | Self::Table7 => 150_000,
        }
    }

    /// The default folder of its runs and results: Table 7 evaluates the
    /// runs of Fig. 10.
    pub fn default_out(self) -> PathBuf {
        match self {
            Self::Fig9 => "runs/fig9".into(),
            Self::Fig10 | Self::Table7 => "runs/fig10".into(),
        }
    }
}

/// How an experiment runs.
#[derive(Clone, Debug)]
pub struct ExperimentOptions {
    /// Training episodes per run (the paper's budget when `None`).
    pub episodes: Option<u64>,
    /// Seeds, one run per learner each.
    pub seeds: Vec<u64>,
    /// Where the runs and the results go.
    pub out: PathBuf,
    /// The training environment (its `episode_len` is the episode length).
    pub env: EnvConfig,
    /// Environments stepped together per run.
    pub envs: usize,
    /// Runs trained at once.
    pub parallel: usize,
    /// Progress bars.
    pub progress: bool,
    /// Where the networks train.
    pub device: Device,
    /// Curves and evaluation.
    pub compare: CompareOptions,
    /// Learners added to the experiment's own (e.g. MAPPO beside Fig. 9's
    /// four), on the same seeds and budget; on-policy ones keep their own
    /// environment count.
    pub with: Vec<Algo>,
}

/// The runs of `exp`: every learner on every seed, paper settings.
pub fn jobs(exp: Experiment, opts: &ExperimentOptions) -> Vec<Job> {
    let episodes = opts.episodes.unwrap_or(exp.paper_episodes());
    let mut jobs = Vec::new();
    let mut algos = exp.algos().to_vec();
    algos.extend(opts.with.iter().filter(|a| !exp.algos().contains(a)));
    for algo in algos {
        for &seed in &opts.seeds {
            let mut config = TrainConfig::paper(algo);
            config.seed = seed;
            config.episodes = episodes;
            if !algo.is_on_policy() {
                config.envs = opts.envs;
            }
            config.env = opts.env.clone();
            let dir = opts.out.join(format!("{}-s{seed}", algo.name()));
            jobs.push(Job { dir, config, start: Start::Auto });
        }
    }
    jobs
}

/// Checks every run's config, so nothing is written for an experiment
/// that cannot run.
pub fn validate(exp: Experiment, opts: &ExperimentOptions) -> Result<()> {
    for j in jobs(exp, opts) {
        j.config.validate().map_err(|e| e.context(format!("run {}", j.dir.display())))?;
    }
    Ok(())
}

/// Trains (or continues) the runs of `exp` and compares them in `opts.out`.
pub fn run(exp: Experiment, opts: &ExperimentOptions) -> Result<CompareReport> {
    validate(exp, opts)?;
    let jobs = jobs(exp, opts);
    train_all(&jobs, opts.parallel, opts.progress, &opts.device)?;
    let dirs: Vec<PathBuf> = jobs.into_iter().map(|j| j.dir).collect();
    compare(&dirs, &opts.out, &opts.compare)
}
