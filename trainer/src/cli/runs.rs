//! The subcommands that work on run folders and policy files: `select`,
//! `export`, `summarize`, `diagnose`, `inspect`, `policy-init`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::io;

use super::ArchName;

#[derive(clap::Args, Debug)]
pub struct SelectArgs {
    /// The run folder (config.json, checkpoints/, checkpoint.safetensors).
    run: std::path::PathBuf,
    /// Where to write the chosen checkpoint's policy file (refused if it
    /// exists).
    #[arg(long, value_name = "FILE")]
    out: std::path::PathBuf,
    /// Only checkpoints whose mean collisions per validation episode are at
    /// most this may be chosen; if none is, the one with the fewest is,
    /// and the table says so [default: any].
    #[arg(long, value_name = "C")]
    max_collisions: Option<f64>,
    /// Leave out checkpoints of fewer training episodes.
    #[arg(long, value_name = "EPISODE", default_value_t = 0)]
    from_episode: u64,
    /// Validation episodes per checkpoint.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Steps per validation episode.
    #[arg(long, default_value_t = 3000)]
    steps: u32,
    /// Seed of the first validation episode (the paper's test episodes are
    /// seeds 0-99).
    #[arg(long, default_value_t = fmaac_trainer::train::select::VALIDATION_SEED)]
    seed: u64,
    /// Print the selection as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// Runs `trainer select`.
pub fn select(a: &SelectArgs) -> Result<()> {
    if a.out.exists() {
        anyhow::bail!("{} already exists; choose another --out or remove it first", a.out.display());
    }
    let base = a.env.resolve(Some(a.steps))?;
    let opts = fmaac_trainer::train::select::SelectOptions {
        episodes: a.episodes,
        seed: a.seed,
        max_collisions: a.max_collisions,
        from_episode: a.from_episode,
        quiet: a.quiet,
    };
    let (selection, file) = fmaac_trainer::train::select::select(&a.run, &base, &opts, &burn::tensor::Device::flex())?;
    io::write_policy(&a.out, &file)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&selection)?);
    } else {
        print!("{}", selection.to_markdown());
        println!("\nwrote {} (episode {})", a.out.display(), selection.candidates[selection.chosen].episodes);
    }
    Ok(())
}

/// Runs `trainer export`.
pub fn export(run: &Path, checkpoint: &Path, out: &Path) -> Result<()> {
    let file = fmaac_trainer::train::export::export(run, checkpoint, out, &burn::tensor::Device::flex())?;
    println!(
        "wrote {} ({}, seed {}, {} episodes, {} actor(s))",
        out.display(),
        file.meta.algorithm,
        file.meta.seed,
        file.meta.episodes,
        file.actors.len()
    );
    Ok(())
}

/// Runs `trainer summarize`.
pub fn summarize(runs: &[PathBuf], last: usize, json: bool) -> Result<()> {
    let rows = runs.iter().map(|r| fmaac_trainer::summarize::summarize(r, last)).collect::<Result<Vec<_>>>()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", fmaac_trainer::summarize::markdown(&rows));
    }
    Ok(())
}

/// Runs `trainer diagnose`.
pub fn diagnose(
    run: &Path,
    episodes: usize,
    states: usize,
    rollouts: usize,
    seed: u64,
    checkpoint: Option<PathBuf>,
    json: bool,
) -> Result<()> {
    let opts =
        fmaac_trainer::diagnose::DiagnoseOptions { episodes, states_per_episode: states, rollouts, seed, checkpoint };
    let r = fmaac_learn::fpenv::with_flushed_denormals(|| {
        fmaac_trainer::diagnose::diagnose(run, &opts, &burn::tensor::Device::flex())
    })?;
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "critic of {} after {} episodes, on {} (state, UAV) samples",
            run.display(),
            r.episodes_trained,
            r.samples.len()
        );
        println!(
            "  returns over {} decisions, alpha {:.4}, reward normaliser mean {:.3} std {:.3}, \
                     collision penalty {}",
            r.horizon, r.alpha, r.reward_mean, r.reward_std, r.collision_penalty
        );
        println!("  mean Q {:.3}   mean Monte-Carlo return {:.3}   bias (Q - MC) {:+.3}", r.mean_q, r.mean_mc, r.bias);
        println!("  RMSE {:.3}   correlation {:.3}   spread of the returns {:.3}", r.rmse, r.correlation, r.mc_spread);
        println!(
            "  noise of a return estimate (mean s.e.) {:.3}   spread of Q over a UAV's 7 actions {:.3}",
            r.mean_mc_se, r.mean_q_spread
        );
    }
    Ok(())
}

/// Runs `trainer inspect`.
pub fn inspect(policy: &Path) -> Result<()> {
    let file = io::read_policy(policy)?;
    println!("{}", serde_json::to_string_pretty(&file.meta)?);
    Ok(())
}

/// Runs `trainer policy-init`.
pub fn policy_init(arch: ArchName, seed: u64, out: &Path, env: &EnvArgs) -> Result<()> {
    let (a, name) = super::arch_of(arch);
    let file = fmaac_learn::policy::random_policy(a, name, env.resolve(None)?, seed)?;
    io::write_policy(out, &file)?;
    println!("wrote {} untrained {name} actors to {}", file.actors.len(), out.display());
    Ok(())
}
