//! `trainer`: the command line of fmaac.
//!
//! Subcommands: `eval` plays a policy and summarises its episodes; `bench`
//! measures throughput.

use anyhow::Result;
use clap::{Parser, Subcommand};
use fmaac_core::ActMode;
use fmaac_core::nn::ActorArch;

use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::eval::PolicySpec;
use fmaac_trainer::{bench, eval, init, io};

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
    /// Validate a policy file and print its metadata as JSON.
    Inspect {
        /// The policy file.
        policy: std::path::PathBuf,
    },
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    /// The policy: `random`, `heuristic` (the scripted planner) or the path
    /// of a policy file. A file's actors set the RADAR slot count and
    /// observation scaling of the environment; more UAVs than actors reuse
    /// them round-robin.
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

/// Actor architectures `trainer bench actor` can time.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ArchName {
    /// The F-MAAC sensor-fusion actor.
    Fusion,
    /// The MAAC MLP actor.
    Maac,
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
    /// Forward pass of every agent's actor (plain-Rust inference, batch of
    /// one per agent), against the textbook loop in the same run.
    Actor {
        /// Actor architecture, at the paper's sizes.
        #[arg(long, value_enum, default_value_t = ArchName::Fusion)]
        arch: ArchName,
        /// Agents, each with its own actor.
        #[arg(long, default_value_t = 5)]
        agents: usize,
        /// Forward passes to time.
        #[arg(long, default_value_t = 20_000)]
        iterations: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// The architecture of a name, and the algorithm it belongs to.
fn arch_of(arch: ArchName) -> (ActorArch, &'static str) {
    match arch {
        ArchName::Fusion => (ActorArch::fusion(), "fmaac"),
        ArchName::Maac => (ActorArch::maac(), "maac"),
    }
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Eval(a) => {
            let policy = a.policy.load()?;
            let cfg = policy.adapt(a.env.resolve(Some(a.steps))?)?;
            let mode = if a.sample { ActMode::Sample } else { ActMode::Greedy };
            let report = eval::evaluate(&cfg, &policy, mode, a.episodes, a.seed, a.json)?;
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
                    b.agents, b.steps, b.seconds, b.env_steps_per_sec, b.uav_steps_per_sec, b.micros_per_step
                );
            }
        }
        Command::Bench(BenchCommand::Actor { arch, agents, iterations, json }) => {
            let (a, name) = arch_of(arch);
            let b = bench::actor(a, name, agents, iterations)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b)?);
            } else {
                println!(
                    "actor {}: {} agents, {} multiply-adds each\nmicros_per_forward {:.2}\nbaseline_micros_per_forward {:.2}\nspeedup_vs_baseline {:.2}\nburn_micros_per_forward {:.2}\nspeedup_vs_burn {:.2}",
                    b.arch,
                    b.agents,
                    b.macs_per_actor,
                    b.micros_per_forward,
                    b.baseline_micros_per_forward,
                    b.speedup_vs_baseline,
                    b.burn_micros_per_forward,
                    b.speedup_vs_burn
                );
            }
        }
        Command::PolicyInit { arch, seed, out, env } => {
            let (a, name) = arch_of(arch);
            let file = init::random_policy(a, name, env.resolve(None)?, seed)?;
            io::write_policy(&out, &file)?;
            println!("wrote {} untrained {name} actors to {}", file.actors.len(), out.display());
        }
        Command::Inspect { policy } => {
            let file = io::read_policy(&policy)?;
            println!("{}", serde_json::to_string_pretty(&file.meta)?);
        }
    }
    Ok(())
}
