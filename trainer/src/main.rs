//! `trainer`: the command line of fmaac.
//!
//! Subcommands: `train` runs a learner (one seed or several) from a config
//! file; `eval` plays policies and summarises their episodes; `compare`
//! puts runs side by side; `experiment` runs one of the paper's
//! experiments; `bench` measures throughput; `select` and `export` choose
//! and write a run's checkpoints; `summarize` and `diagnose` look into
//! runs; `inspect` and `policy-init` handle policy files. Each lives in
//! its module of [`cli`].

use anyhow::Result;
use clap::{Parser, Subcommand};
use fmaac_trainer::env_args::EnvArgs;

mod alloc;
mod cli;

use cli::ArchName;

/// Train, evaluate and benchmark multi-UAV delivery policies (F-MAAC paper).
#[derive(Parser, Debug)]
#[command(name = "trainer", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Train F-MAAC, MAAC, MADDPG, DDPG, MAPPO or IPPO from a config file:
    /// a run folder with the resolved config, a per-episode metrics log,
    /// checkpoints and the policy file.
    Train(Box<cli::train::TrainArgs>),
    /// Evaluate a policy: episode metrics (Score, movement, collisions,
    /// Score per 1000 m), as a table or JSON.
    Eval(cli::eval::EvalArgs),
    /// Measure throughput.
    #[command(subcommand)]
    Bench(cli::bench::BenchCommand),
    /// Write a policy file of untrained actors (uniform initialisation), to
    /// wire up a consumer before any training.
    PolicyInit {
        /// Actor architecture, at the paper's sizes.
        #[arg(long, value_enum, default_value_t = ArchName::Fusion)]
        arch: ArchName,
        /// Initialisation seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Where to write the file.
        #[arg(long)]
        out: std::path::PathBuf,
        #[command(flatten)]
        env: EnvArgs,
    },
    /// Compare runs: reward curves (Fig. 9 / 10 style, mean and 95% band
    /// over seeds), each run's policy evaluated (Table 7 style markdown
    /// table, Fig. 11 box plots), all written into --out.
    Compare(cli::compare::CompareArgs),
    /// Report runs on the test episodes (seeds 5 000 000..): per learner
    /// the IQM, mean and median of Score, cargo and collisions with 95%
    /// stratified-bootstrap intervals, each pair's probability of
    /// improvement, performance profiles and the Score-against-collisions
    /// frontier, beside the planner and random play.
    Report(cli::report::ReportArgs),
    /// Run one of the paper's experiments: train every learner on every
    /// seed (resuming what is there), then compare. Re-run to continue.
    Experiment(cli::compare::ExperimentArgs),
    /// Validate a policy file and print its metadata as JSON.
    Inspect {
        /// The policy file.
        policy: std::path::PathBuf,
    },
    /// Compare a run's critic with Monte-Carlo returns of its current
    /// actors on the same states (MAAC, F-MAAC): bias, error, correlation.
    Diagnose {
        /// The run folder (config.json, checkpoint.safetensors,
        /// metrics.jsonl).
        run: std::path::PathBuf,
        /// Episodes played to find states.
        #[arg(long, default_value_t = 4)]
        episodes: usize,
        /// States per episode.
        #[arg(long, default_value_t = 8)]
        states: usize,
        /// Monte-Carlo rollouts per state.
        #[arg(long, default_value_t = 8)]
        rollouts: usize,
        /// Seed of the episodes and rollouts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A checkpoint the run kept (RUN/checkpoints/episode-N.safetensors,
        /// config key keep_checkpoints_every) instead of its latest.
        #[arg(long, value_name = "FILE")]
        checkpoint: Option<std::path::PathBuf>,
        /// Print the report, every sample included, as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the policy file of a checkpoint a run kept
    /// (`keep_checkpoints_every`), so its actors at that episode can be
    /// evaluated (`trainer eval`, `trainer compare`) or watched.
    Export {
        /// The run folder (config.json).
        run: std::path::PathBuf,
        /// The checkpoint (RUN/checkpoints/episode-N.safetensors, or the
        /// run's checkpoint.safetensors).
        #[arg(long, value_name = "FILE")]
        checkpoint: std::path::PathBuf,
        /// Where to write the policy file (refused if it exists).
        #[arg(long, value_name = "FILE")]
        out: std::path::PathBuf,
    },
    /// Choose a run's checkpoint on validation episodes: evaluate every
    /// checkpoint it kept (`keep_checkpoints_every`) and its latest,
    /// greedily, on episodes far from the paper's test seeds, and write the
    /// policy file of the one with the highest Score (within
    /// --max-collisions), so the paper's protocol can then test it without
    /// having chosen it.
    Select(cli::runs::SelectArgs),
    /// Summarise runs' training from their metrics.jsonl: episodes,
    /// updates, wall time, when they first delivered, and their last
    /// episodes' small and big cargo, collisions and reward (a markdown
    /// table, the one in docs/results).
    Summarize {
        /// Run folders.
        #[arg(required = true)]
        runs: Vec<std::path::PathBuf>,
        /// Episodes at the end of each run to average.
        #[arg(long, default_value_t = 200)]
        last: usize,
        /// Print JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> Result<()> {
    alloc::keep_freed_memory();
    match Cli::parse().command {
        Command::Train(a) => cli::train::run(&a),
        Command::Eval(a) => cli::eval::run(&a),
        Command::Bench(c) => cli::bench::run(c),
        Command::PolicyInit { arch, seed, out, env } => cli::runs::policy_init(arch, seed, &out, &env),
        Command::Compare(a) => cli::compare::run_compare(&a),
        Command::Experiment(a) => cli::compare::run_experiment(&a),
        Command::Report(a) => cli::report::run(&a),
        Command::Inspect { policy } => cli::runs::inspect(&policy),
        Command::Diagnose { run, episodes, states, rollouts, seed, checkpoint, json } => {
            cli::runs::diagnose(&run, episodes, states, rollouts, seed, checkpoint, json)
        }
        Command::Export { run, checkpoint, out } => cli::runs::export(&run, &checkpoint, &out),
        Command::Select(a) => cli::runs::select(&a),
        Command::Summarize { runs, last, json } => cli::runs::summarize(&runs, last, json),
    }
}
