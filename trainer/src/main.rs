//! `trainer`: the command line of fmaac.
//!
//! Subcommands: `eval` plays a policy and summarises its episodes; `bench`
//! measures throughput.

mod bench;
mod env_args;
mod eval;
mod stats;

use anyhow::Result;
use clap::{Parser, Subcommand};
use fmaac_core::ActMode;

use crate::env_args::EnvArgs;
use crate::eval::PolicySpec;

/// Train, evaluate and benchmark multi-UAV delivery policies (F-MAAC paper).
#[derive(Parser, Debug)]
#[command(name = "trainer", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate a policy: episode metrics (Score, movement, collisions,
    /// Score per 1000 m), as a table or JSON.
    Eval(EvalArgs),
    /// Measure throughput.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    /// The policy: `random`.
    #[arg(long, default_value = "random")]
    policy: PolicySpec,
    /// Episodes to play.
    #[arg(long, default_value_t = 10)]
    episodes: usize,
    /// Steps per episode (the paper evaluates 3000).
    #[arg(long, default_value_t = 1000)]
    steps: u32,
    /// Seed of the first episode; episode i uses seed + i.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sample actions from the policy instead of taking the most probable.
    #[arg(long)]
    sample: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    env: EnvArgs,
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Single-thread environment throughput with random actions,
    /// observations included.
    Env {
        /// Steps to time.
        #[arg(long, default_value_t = 300_000)]
        steps: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Eval(a) => {
            let cfg = a.env.resolve(Some(a.steps))?;
            let mode = if a.sample {
                ActMode::Sample
            } else {
                ActMode::Greedy
            };
            let report = eval::evaluate(&cfg, &a.policy, mode, a.episodes, a.seed, a.json)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", report.to_table());
            }
        }
        Command::Bench(BenchCommand::Env { steps, json, env }) => {
            let cfg = env.resolve(None)?;
            let b = bench::env(&cfg, steps)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "env: {} UAVs, {} steps in {:.2} s on one thread\nenv_steps_per_sec {:.0}\nuav_steps_per_sec {:.0}\nmicros_per_step {:.2}",
                    b.agents,
                    b.steps,
                    b.seconds,
                    b.env_steps_per_sec,
                    b.uav_steps_per_sec,
                    b.micros_per_step
                );
            }
        }
    }
    Ok(())
}
