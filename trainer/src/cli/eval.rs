//! `trainer eval`: policies played on the same episodes, summarised.

use anyhow::Result;
use fmaac_core::ActMode;
use fmaac_trainer::env_args::EnvArgs;
use fmaac_trainer::eval::{self, PolicySpec};
use fmaac_trainer::io;

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The policy: `random`, `planner` (the scripted planner; `heuristic` is its older name),
    /// `constant:ACTION` (one action every step: hover, forward, backward,
    /// right, left, up or down) or the path of a policy file. A file's actors set the RADAR slot count and
    /// observation scaling of the environment; more UAVs than actors reuse
    /// them round-robin. Repeat it to compare several on the same episodes.
    #[arg(long, default_values = ["random"])]
    policy: Vec<PolicySpec>,
    /// Episodes to play (the paper's protocol: 100).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Steps per episode (the paper's protocol: 3000).
    #[arg(long, default_value_t = 3000)]
    steps: u32,
    /// Seed of the first episode; episode i uses seed + i.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sample actions from the policy instead of taking the most probable.
    #[arg(long)]
    sample: bool,
    /// Print JSON instead of a table: the report of one policy, or an
    /// array of reports.
    #[arg(long)]
    json: bool,
    /// Also write into this folder `eval-LABEL.json` per policy and the
    /// box plots of Score, movement, collisions and Score per 1000 m
    /// (`boxplots.png`, `boxplots.svg`; the paper's Fig. 11).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    #[command(flatten)]
    env: EnvArgs,
}

/// Runs `trainer eval`.
pub fn run(a: &EvalArgs) -> Result<()> {
    let mode = if a.sample { ActMode::Sample } else { ActMode::Greedy };
    let base = a.env.resolve(Some(a.steps))?;
    let mut reports = Vec::new();
    for spec in &a.policy {
        let policy = spec.load()?;
        let cfg = policy.adapt(base.clone())?;
        // Labels name the output files: make repeated ones distinct.
        let mut label = spec.label();
        let taken = |l: &str| reports.iter().any(|(r, _): &(String, _)| r == l);
        for k in 2.. {
            if !taken(&label) {
                break;
            }
            label = format!("{}-{k}", spec.label());
        }
        reports.push((label, eval::evaluate(&cfg, &policy, mode, a.episodes, a.seed, a.json)?));
    }
    if let Some(dir) = &a.out {
        for (label, r) in &reports {
            io::write_atomic(&dir.join(format!("eval-{label}.json")), serde_json::to_string_pretty(r)?.as_bytes())?;
        }
        let [png, svg] = fmaac_trainer::plot::box_plots(&dir.join("boxplots"), &reports)?;
        eprintln!(
            "wrote {}, {} and {} evaluation(s) to {}",
            png.display(),
            svg.display(),
            reports.len(),
            dir.display()
        );
    }
    if a.json {
        let all: Vec<_> = reports.iter().map(|(_, r)| r).collect();
        let text =
            if all.len() == 1 { serde_json::to_string_pretty(all[0])? } else { serde_json::to_string_pretty(&all)? };
        println!("{text}");
    } else {
        for (_, r) in &reports {
            print!("{}", r.to_table());
        }
        if reports.len() > 1 {
            print!("\n{}", eval::side_by_side(&reports));
        }
    }
    Ok(())
}
