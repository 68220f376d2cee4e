//! `trainer report`: runs on the test episodes, with intervals.

use anyhow::Result;
use fmaac_trainer::report::{self, ReportOptions, TEST_SEED};

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Run folders of one scene (from `trainer train`); runs of the same
    /// protocol are one learner's seeds.
    #[arg(required = true)]
    runs: Vec<std::path::PathBuf>,
    /// Where report.json, report.md, the figures and the evaluations go.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Test episodes per policy (the paper: 100).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Steps per episode (the paper: 3000).
    #[arg(long, default_value_t = 3000)]
    steps: u32,
    /// Seed of the first test episode (the test set of
    /// docs/results: 5 000 000; no choice is made on these).
    #[arg(long, default_value_t = TEST_SEED)]
    seed: u64,
    /// Bootstrap resamples.
    #[arg(long, default_value_t = 10_000)]
    resamples: usize,
    /// The bootstrap's seed.
    #[arg(long, default_value_t = 0)]
    bootstrap_seed: u64,
    /// Print report.json instead of report.md.
    #[arg(long)]
    json: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// Runs `trainer report`.
pub fn run(a: &ReportArgs) -> Result<()> {
    let opts = ReportOptions {
        episodes: a.episodes,
        steps: a.steps,
        first_seed: a.seed,
        resamples: a.resamples,
        bootstrap_seed: a.bootstrap_seed,
        quiet: a.quiet || a.json,
    };
    let r = report::report(&a.runs, &a.out, &opts)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print!("{}", report::markdown(&r));
        for f in &r.files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}
