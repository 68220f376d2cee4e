//! `trainer bench`: throughput of the environment, the actors, training
//! and one update, each against a baseline measured in the same run.

use anyhow::Result;
use clap::Subcommand;
use fmaac_trainer::bench;
use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::train::{Algo, config_file};

use super::ArchName;

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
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
    /// A short training run of a learner beside a baseline learner, both
    /// of the default config on the same scene, in one process:
    /// environment steps per second end to end and in the rollout phase
    /// alone.
    Train {
        /// The learner.
        #[arg(long, value_parser = super::algo(), default_value_t = Algo::Mappo)]
        algo: Algo,
        /// The baseline learner.
        #[arg(long, value_parser = super::algo(), default_value_t = Algo::Fmaac)]
        baseline: Algo,
        /// Episodes each trains (1000 steps each).
        #[arg(long, default_value_t = 64)]
        episodes: u64,
        /// Also print where the learner's run spends its time: rollouts,
        /// inference, sampling, each part of the update, allocations.
        #[arg(long)]
        profile: bool,
        /// `cpu` or `wgpu` (see `train --device`).
        #[arg(long, default_value = "cpu")]
        device: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
    /// One learner update (critic, all actors, targets) at the paper's
    /// shapes: 5 agents, 84-float observations, batch 1024; with its FLOPs,
    /// the GFLOP/s achieved and the machine's matrix-product peak measured
    /// in the same run.
    Update {
        /// The learner.
        #[arg(long, value_parser = super::algo(), default_value_t = Algo::Maac)]
        algo: Algo,
        /// Whose hyperparameters: a config as `train --config` takes
        /// (`default`: the default protocol's shared parameters and learned
        /// temperature).
        #[arg(long, value_name = "NAME|FILE", default_value = "paper")]
        config: String,
        /// Minibatch size.
        #[arg(long, default_value_t = 1024)]
        batch: usize,
        /// Updates to time.
        #[arg(long, default_value_t = 20)]
        updates: usize,
        /// `cpu` or `wgpu` (see `train --device`).
        #[arg(long, default_value = "cpu")]
        device: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        env: EnvArgs,
    },
}

/// Prints `b` as one JSON object with `--json`, else as `text` prints it.
fn show<T: serde::Serialize>(json: bool, b: &T, text: impl FnOnce()) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(b)?);
    } else {
        text();
    }
    Ok(())
}

/// Runs `trainer bench`.
pub fn run(command: BenchCommand) -> Result<()> {
    match command {
        BenchCommand::Env { steps, json, env } => {
            let cfg = env.resolve(None)?;
            let b = bench::env(&cfg, steps)?;
            show(json, &b, || {
                println!(
                    "env: {} UAVs, {} steps in {:.2} s on one thread\nenv_steps_per_sec {:.0}\nuav_steps_per_sec {:.0}\nmicros_per_step {:.2}",
                    b.agents, b.steps, b.seconds, b.env_steps_per_sec, b.uav_steps_per_sec, b.micros_per_step
                );
            })?;
        }
        BenchCommand::Actor { arch, agents, iterations, json } => {
            let (a, name) = super::arch_of(arch);
            let b = bench::actor(a, name, agents, iterations)?;
            show(json, &b, || {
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
            })?;
        }
        BenchCommand::Train { algo, baseline, episodes, profile, device, json, env } => {
            let device = super::device_of(&device)?;
            let b = bench::train(algo, baseline, &env.resolve(None)?, episodes, &device, profile)?;
            show(json, &b, || {
                for r in [&b.learner, &b.baseline] {
                    println!(
                        "{}: {} episodes, {} env steps, {} updates in {:.1} s\n  env_steps_per_sec {:.0}\n  rollout_env_steps_per_sec {:.0}",
                        r.algo,
                        r.episodes,
                        r.env_steps,
                        r.updates,
                        r.seconds,
                        r.env_steps_per_sec,
                        r.rollout_env_steps_per_sec
                    );
                }
                println!(
                    "speedup_vs_baseline {:.2}\nrollout_speedup_vs_baseline {:.2}",
                    b.speedup_vs_baseline, b.rollout_speedup_vs_baseline
                );
                if let Some(p) = &b.profile {
                    println!(
                        "\nprofile of the {} run ({:.1} s of wall time):\n{}",
                        b.learner.algo,
                        p.wall_seconds,
                        p.table()
                    );
                }
            })?;
        }
        BenchCommand::Update { algo, config, batch, updates, device, json, env } => {
            let device = super::device_of(&device)?;
            let b = bench::update(
                &config_file::resolve(Some(algo), &config, &[])?,
                &env.resolve(None)?,
                batch,
                updates,
                &device,
            )?;
            show(json, &b, || {
                println!(
                    "update {}: {} agents, {}-float observations, batch {}\nms_per_update {:.1}\nmin_ms {:.1}\nmax_ms {:.1}",
                    b.algo, b.agents, b.obs_dim, b.batch, b.ms_per_update, b.min_ms, b.max_ms
                );
                if let (Some(f), Some(g), Some(r)) = (b.flops_per_update, b.gflops, b.fraction_of_peak) {
                    println!(
                        "gflop_per_update {:.3}\ngflops {g:.1}\npeak_gflops {:.1}\nfraction_of_peak {r:.2}",
                        f / 1e9,
                        b.peak_gflops
                    );
                }
                for g in &b.gemm {
                    println!("  matmul [{} x {}] x [{} x {}]: {:.1} GFLOP/s", g.m, g.k, g.k, g.n, g.gflops);
                }
            })?;
        }
    }
    Ok(())
}
