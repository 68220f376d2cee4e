//! `trainer train`: a run from a config file, then its choice and its test.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use fmaac_core::{ActMode, EnvConfig};
use fmaac_trainer::train::config_file;
use fmaac_trainer::train::many::{Job, Start};
use fmaac_trainer::train::select::{SelectOptions, VALIDATION_SEED, select_in_run};
use fmaac_trainer::train::{self, Algo, RunOptions, TrainConfig};
use fmaac_trainer::{eval, io};

/// Every other setting comes from the config file and `--set`; `trainer
/// train --print-config` lists them.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// The learner [default: the config's `algo`, else fmaac].
    #[arg(long, value_parser = super::algo())]
    algo: Option<Algo>,
    /// The config: `default` (configs/default.toml, the five-UAV protocol
    /// of docs/results), `paper` (Table 5) or a TOML file, such as a run's
    /// config.toml.
    #[arg(long, value_name = "NAME|FILE", default_value = "default")]
    config: String,
    /// Sets one config key over the file, e.g. `--set batch=256`, `--set
    /// env.num_agents=3`, `--set fmaac.hidden=64` (an empty value unsets an
    /// optional key). Repeatable; applied in order.
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Print the resolved config as TOML and exit.
    #[arg(long)]
    print_config: bool,
    /// The run's seed; several (comma-separated) train one run each, in
    /// runs/ALGO-sSEED or --out/ALGO-sSEED [default: the config's, 1].
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    seed: Vec<u64>,
    /// With several seeds: runs trained at once.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Episodes to train in total (on --resume: the new budget)
    /// [default: the config's].
    #[arg(long)]
    episodes: Option<u64>,
    /// Environments stepped together [default: the config's].
    #[arg(long)]
    envs: Option<usize>,
    /// Run folder: config.json, config.toml, metrics.jsonl, checkpoints,
    /// policy.safetensors (and, with kept checkpoints, selected.safetensors
    /// and selection.md) [default: runs/ALGO-sSEED].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in --out from its last checkpoint, with its own
    /// config (only --episodes may change it).
    #[arg(long)]
    resume: bool,
    /// Where the networks train: `cpu` (burn's flex backend) or `wgpu` (a
    /// GPU, in a build with `--features wgpu`).
    #[arg(long, default_value = "cpu")]
    device: String,
    /// When the run ends: evaluate its policy on the paper's protocol on
    /// this many 3000-step episodes beside the planner and random play, and
    /// store the result in the policy file (0: skip) [one run only].
    #[arg(long, default_value_t = 100)]
    final_eval: usize,
    /// When the run ends and it kept checkpoints: choose among them on as
    /// many validation episodes (`trainer select --max-collisions C`), the
    /// highest Score with at most C collisions per episode, into
    /// selected.safetensors, and test that file instead of the last policy
    /// (`off`: the last policy) [one run only].
    #[arg(long, value_name = "C", default_value = "30")]
    final_select: SelectCap,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `--final-select`: a collision cap, or `off`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectCap(Option<f64>);

impl std::str::FromStr for SelectCap {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s == "off" {
            return Ok(Self(None));
        }
        match s.parse::<f64>() {
            Ok(c) if c >= 0.0 && c.is_finite() => Ok(Self(Some(c))),
            _ => Err(format!("{s:?} is neither `off` nor a number of collisions of at least 0")),
        }
    }
}

impl TrainArgs {
    /// The config the flags describe: the file, each `--set`, then the
    /// flags that stand for config keys.
    pub fn config(&self) -> Result<TrainConfig> {
        let mut c = config_file::resolve(self.algo, &self.config, &self.set)?;
        if let [seed] = self.seed[..] {
            c.seed = seed;
        }
        if let Some(e) = self.episodes {
            c.episodes = e;
        }
        if let Some(k) = self.envs {
            c.envs = k;
        }
        c.validate()?;
        Ok(c)
    }
}

/// Runs `trainer train`.
pub fn run(a: &TrainArgs) -> Result<()> {
    let cfg = a.config()?;
    if a.print_config {
        print!("{}", config_file::to_toml(&cfg)?);
        return Ok(());
    }
    let device = super::device_of(&a.device)?;
    if a.seed.len() > 1 {
        let start = if a.resume { Start::Resume } else { Start::Fresh };
        let parent = a.out.clone().unwrap_or_else(|| "runs".into());
        let jobs: Vec<Job> = a
            .seed
            .iter()
            .map(|&seed| Job {
                dir: parent.join(format!("{}-s{seed}", cfg.algo.name())),
                config: TrainConfig { seed, ..cfg.clone() },
                start,
            })
            .collect();
        for s in train::many::train_all(&jobs, a.jobs, !a.quiet, &device)? {
            eprintln!(
                "trained {} episodes in {:.0} s; recent mean episode reward {:.3}; policy: {}",
                s.episodes,
                s.wall_seconds,
                s.recent_mean_reward,
                s.policy.display()
            );
        }
        return Ok(());
    }
    let opts = RunOptions::new(a.resume, !a.quiet, device);
    let out = a.out.clone().unwrap_or_else(|| format!("runs/{}-s{}", cfg.algo.name(), cfg.seed).into());
    if a.resume && (a.config != "default" || !a.set.is_empty() || a.envs.is_some()) {
        same_config(&out, &cfg)?;
    }
    let env = cfg.env.clone();
    let summary = train::train(&out, cfg, a.episodes, &opts)?;
    eprintln!(
        "trained {} episodes ({} env steps, {} updates) in {:.0} s; {:.0} env steps/s this session; recent mean \
         episode reward {:.3}\npolicy: {}",
        summary.episodes,
        summary.env_steps,
        summary.updates,
        summary.wall_seconds,
        summary.env_steps_per_sec,
        summary.recent_mean_reward,
        summary.policy.display()
    );
    if a.final_eval > 0 {
        let scene = final_scene(&env);
        let chosen = match a.final_select.0 {
            Some(cap) => final_select(&out, &scene, cap, a.final_eval, a.quiet)?,
            None => None,
        };
        final_eval(chosen.as_deref().unwrap_or(&summary.policy), &scene, a.final_eval, a.quiet)?;
    }
    Ok(())
}

/// A resumed run keeps its own config; one named beside `--resume` must
/// be that config (so a job script can resume-or-start with one command).
fn same_config(run: &Path, cfg: &TrainConfig) -> Result<()> {
    if !train::holds_run(run) {
        return Ok(());
    }
    if train::run_config(run)?.fingerprint() != cfg.fingerprint() {
        bail!(
            "{} holds a run of another config than --config/--set/--envs describe; a resumed run keeps its own: \
             resume it with --resume and --out alone (and --episodes)",
            run.display()
        );
    }
    Ok(())
}

/// The paper's evaluation of a finished run's policy (greedy, on `base`
/// from [`final_scene`], seeds 0..episodes) beside the planner and random
/// play on the same episodes, stored in the policy file and printed with
/// how to watch it.
fn final_eval(policy: &Path, base: &EnvConfig, episodes: usize, quiet: bool) -> Result<()> {
    let mut reports = Vec::new();
    for spec in [eval::PolicySpec::File(policy.to_path_buf()), eval::PolicySpec::Planner, eval::PolicySpec::Random] {
        let loaded = spec.load()?;
        let cfg = loaded.adapt(base.clone())?;
        reports.push((spec.label(), eval::evaluate(&cfg, &loaded, ActMode::Greedy, episodes, 0, quiet)?));
    }
    let mut file = io::read_policy(policy)?;
    file.meta.eval = Some(reports[0].1.means.clone());
    io::write_policy(policy, &file)?;
    println!(
        "\nevaluation: {episodes} episodes x 3000 steps, greedy, seeds 0..{episodes}, {} UAVs\n{}",
        base.num_agents,
        eval::side_by_side(&reports)
    );
    println!(
        "watch it in the playground: scripts/build-web && scripts/serve-web, open http://localhost:8000/ and \
         load {} under \"Policy file\"",
        policy.display()
    );
    Ok(())
}

/// The scene of a finished run's choice and test: the run's, 3000 steps,
/// on the paper's rules (a file trained with an observation lever turns it
/// back on for its own actors only).
fn final_scene(env: &EnvConfig) -> EnvConfig {
    EnvConfig { episode_len: 3000, ..env.paper_rules() }
}

/// The run's checkpoint chosen on `episodes` validation episodes of `base`
/// from `trainer select`'s validation seed, or None if it kept none.
fn final_select(run: &Path, base: &EnvConfig, cap: f64, episodes: usize, quiet: bool) -> Result<Option<PathBuf>> {
    let opts = SelectOptions { episodes, seed: VALIDATION_SEED, max_collisions: Some(cap), from_episode: 0, quiet };
    if !quiet {
        eprintln!("choosing among the kept checkpoints on validation episodes (trainer select --max-collisions {cap})");
    }
    let Some((selection, path)) = select_in_run(run, base, &opts, &burn::tensor::Device::flex())? else {
        return Ok(None);
    };
    println!("\n{}", selection.to_markdown());
    println!("wrote {} (episode {})", path.display(), selection.candidates[selection.chosen].episodes);
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    /// `trainer train ARGS`, parsed.
    fn train_args(args: &[&str]) -> TrainArgs {
        let argv = ["trainer", "train"].into_iter().chain(args.iter().copied());
        let crate::Command::Train(t) = crate::Cli::try_parse_from(argv).unwrap().command else {
            unreachable!("a train command")
        };
        *t
    }

    /// A bare `trainer train` runs the default config with F-MAAC, and the
    /// flags that stand for keys are those keys.
    #[test]
    fn flags_are_the_keys_they_stand_for() {
        let default = train_args(&[]).config().unwrap();
        assert_eq!(default, TrainConfig::default_protocol(Algo::Fmaac));
        let flags = train_args(&["--algo", "maac", "--seed", "4", "--episodes", "30", "--envs", "2"]).config().unwrap();
        let sets = train_args(&["--algo", "maac", "--set", "seed=4", "--set", "episodes=30", "--set", "envs=2"]);
        assert_eq!(flags, sets.config().unwrap());
        assert_eq!(train_args(&["--config", "paper"]).config().unwrap(), TrainConfig::paper(Algo::Fmaac));
    }

    /// `trainer train --help` keeps to the options a user reaches for.
    #[test]
    fn train_has_at_most_fifteen_options() {
        use clap::CommandFactory;
        let mut cli = crate::Cli::command();
        cli.build();
        let train = cli.find_subcommand("train").unwrap();
        let n = train.get_arguments().filter(|a| !a.is_hide_set()).count();
        assert!(n <= 15 && train.get_arguments().any(|a| a.get_id() == "help"), "{n} options");
    }
}
