//! `trainer compare` and `trainer experiment`: runs side by side, as the
//! paper's figures and tables.

use anyhow::Result;
use fmaac_core::ObsScaling;
use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::io;
use fmaac_trainer::train::Algo;

/// How `compare` and `experiment` smooth and evaluate.
#[derive(clap::Args, Debug)]
pub struct CompareFlags {
    /// Episodes in the moving average of the reward curves.
    #[arg(long, default_value_t = 100)]
    window: usize,
    /// The band around each learner's mean curve: `ci95` (95% confidence
    /// interval of the mean over seeds), `std` or `range` (lowest to
    /// highest seed).
    #[arg(long, value_enum, default_value_t = fmaac_trainer::compare::BandKind::Ci95)]
    band: fmaac_trainer::compare::BandKind,
    /// Evaluation episodes per run (the paper: 100; 0: curves only).
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Steps per evaluation episode (the paper: 3000).
    #[arg(long, default_value_t = 3000)]
    eval_steps: u32,
    /// Seed of the first evaluation episode (the same episodes for every
    /// policy).
    #[arg(long, default_value_t = 1_000_000)]
    eval_seed: u64,
    /// Leave out the random and scripted-planner reference rows.
    #[arg(long)]
    no_references: bool,
}

impl CompareFlags {
    fn options(&self, quiet: bool) -> fmaac_trainer::compare::CompareOptions {
        fmaac_trainer::compare::CompareOptions {
            window: self.window,
            band: self.band,
            eval_episodes: self.eval_episodes,
            eval_steps: self.eval_steps,
            eval_seed: self.eval_seed,
            references: !self.no_references,
            quiet,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Run folders (from `trainer train`); runs of the same learner are
    /// its seeds.
    #[arg(required = true)]
    runs: Vec<std::path::PathBuf>,
    /// Where the figures, tables and evaluations go.
    #[arg(long)]
    out: std::path::PathBuf,
    #[command(flatten)]
    flags: CompareFlags,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Which experiment.
    #[arg(value_enum)]
    experiment: fmaac_trainer::experiment::Experiment,
    /// Training episodes per run [default: the paper's: 20000 for fig9,
    /// 150000 for fig10 and table7].
    #[arg(long)]
    episodes: Option<u64>,
    /// Seeds (comma-separated).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = [1, 2])]
    seeds: Vec<u64>,
    /// Steps per training episode.
    #[arg(long, default_value_t = 1000)]
    episode_len: u32,
    /// Environments stepped together per run (the paper's authors: 1).
    #[arg(long, default_value_t = 1)]
    envs: usize,
    /// Runs trained at once.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Learners to add to the experiment's own, comma-separated (e.g.
    /// `mappo,ippo`); on-policy ones keep their own --envs default.
    #[arg(long, value_parser = super::algo(), value_delimiter = ',', num_args = 1..)]
    with: Vec<Algo>,
    /// Folder of the runs and results [default: runs/fig9; runs/fig10 for
    /// fig10 and table7, which share their runs].
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// `cpu` or `wgpu` (see `train --device`).
    #[arg(long, default_value = "cpu")]
    device: String,
    #[command(flatten)]
    flags: CompareFlags,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    env: EnvArgs,
}

/// The table (when there is one) and the files a comparison wrote.
fn print_comparison(report: &fmaac_trainer::compare::CompareReport) {
    print!("{}", report.table_markdown);
    for f in &report.files {
        eprintln!("wrote {}", f.display());
    }
}

/// Runs `trainer compare`.
pub fn run_compare(a: &CompareArgs) -> Result<()> {
    let report = fmaac_trainer::compare::compare(&a.runs, &a.out, &a.flags.options(a.quiet))?;
    print_comparison(&report);
    Ok(())
}

/// Runs `trainer experiment`.
pub fn run_experiment(a: &ExperimentArgs) -> Result<()> {
    let exp = a.experiment;
    let mut env = a.env.resolve(Some(a.episode_len))?;
    env.obs_scaling = ObsScaling::Scaled;
    let opts = fmaac_trainer::experiment::ExperimentOptions {
        episodes: a.episodes,
        seeds: a.seeds.clone(),
        out: a.out.clone().unwrap_or_else(|| exp.default_out()),
        env,
        envs: a.envs,
        parallel: a.jobs,
        progress: !a.quiet,
        device: super::device_of(&a.device)?,
        compare: a.flags.options(a.quiet),
        with: a.with.clone(),
    };
    // The command is recorded only for an experiment that can run.
    fmaac_trainer::experiment::validate(exp, &opts)?;
    let command: Vec<String> = std::iter::once("trainer".to_string()).chain(std::env::args().skip(1)).collect();
    io::write_atomic(&opts.out.join("command.txt"), format!("{}\n", command.join(" ")).as_bytes())?;
    let report = fmaac_trainer::experiment::run(exp, &opts)?;
    print_comparison(&report);
    Ok(())
}
