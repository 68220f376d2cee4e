//! `trainer compare`: several runs side by side, as the paper shows them.
//!
//! - Fig. 9 / Fig. 10: each run's mean episode reward, smoothed by a
//!   trailing moving average; the runs of one learner (its seeds) averaged,
//!   with a band: the 95% confidence interval of that mean (Student's t
//!   over the seeds), one standard deviation, or the range of the seeds;
//!   the same curves of small cargo, big cargo and collisions per episode.
//! - Table 7: each run's policy evaluated greedily (the paper: 100 episodes
//!   x 3000 steps), per learner the mean over its seeds of Score, small and
//!   big cargo, movement, collisions and Score per 1000 m, with the spread
//!   across seeds; random
//!   play and the scripted planner on the same episodes as references.
//! - Fig. 11: box plots of the pooled evaluation episodes.
//!
//! Runs are grouped by [`run_label`]: the algorithm, for F-MAAC a
//! dissimilarity layer other than the default, and the levers beyond the
//! paper's protocol (raw rewards or observations among them); and by the
//! episode budget where runs of one label differ in it ([`group_labels`]).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fmaac_core::{ActMode, ObsScaling};
use serde::Serialize;

use crate::eval::{EvalReport, LoadedPolicy, evaluate};
use crate::plot::{self, Band};
use crate::train::{Algo, EpisodeRecord, Hyper, TrainConfig};
use fmaac_learn::maac::MaacHyper;
use fmaac_learn::nets::critic::Dissimilarity;

/// What the shaded band around a learner's mean curve shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BandKind {
    /// The 95% confidence interval of the mean over seeds (Student's t;
    /// wide with few seeds: t = 12.7 for two).
    Ci95,
    /// One standard deviation across seeds either side.
    Std,
    /// The lowest to the highest seed.
    Range,
}

impl BandKind {
    /// Words for a figure title.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Ci95 => "95% confidence band of the mean over seeds",
            Self::Std => "band: ±1 std across seeds",
            Self::Range => "band: lowest to highest seed",
        }
    }
}

/// How `compare` smooths and evaluates.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// Episodes in the moving average of the curves.
    pub window: usize,
    /// What the band around each mean curve shows.
    pub band: BandKind,
    /// Evaluation episodes per run (0: curves only).
    pub eval_episodes: usize,
    /// Steps per evaluation episode.
    pub eval_steps: u32,
    /// Seed of the first evaluation episode.
    pub eval_seed: u64,
    /// Also evaluate random play and the scripted planner.
    pub references: bool,
    /// No progress bars.
    pub quiet: bool,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            window: 100,
            band: BandKind::Ci95,
            eval_episodes: 100,
            eval_steps: 3000,
            eval_seed: 1_000_000,
            references: true,
            quiet: false,
        }
    }
}

/// One run folder, read back.
#[derive(Clone, Debug)]
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// Its config.
    pub config: TrainConfig,
    /// Its episodes.
    pub log: Vec<EpisodeRecord>,
}

impl Run {
    /// Reads `config.json` and `metrics.jsonl` of `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let config = crate::train::run_config(dir)?;
        let log_path = dir.join("metrics.jsonl");
        let text = fs::read_to_string(&log_path).with_context(|| format!("cannot read {}", log_path.display()))?;
        let log = text
            .lines()
            .filter(|l| !l.trim().is_empty())
            .enumerate()
            .map(|(k, l)| {
                serde_json::from_str(l)
                    .with_context(|| format!("{} line {} is not an episode", log_path.display(), k + 1))
            })
            .collect::<Result<Vec<EpisodeRecord>>>()?;
        Ok(Self { dir: dir.to_path_buf(), config, log })
    }

    /// The folder's name.
    pub fn name(&self) -> String {
        self.dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| self.dir.display().to_string())
    }
}

/// The learner a run belongs to: `fmaac`, `maac`, `maddpg`, `ddpg`, or
/// `fmaac (DV paper)` / `fmaac (DV off)` for the ablation, followed by the
/// levers beyond the paper that the run used (`k5 n3 team0.5 shared
/// H1`), so runs of different protocols are never pooled as seeds.
pub fn run_label(cfg: &TrainConfig) -> String {
    let mut label = match (&cfg.hyper, cfg.algo) {
        (Hyper::Maac(h), Algo::Fmaac) if h.dissimilarity != Dissimilarity::PreActivation => {
            let dv = match h.dissimilarity {
                Dissimilarity::Paper => "paper",
                Dissimilarity::Off => "off",
                Dissimilarity::PreActivation => "pre-activation",
            };
            format!("fmaac (DV {dv})")
        }
        (_, algo) => algo.name().to_string(),
    };
    let mut lever = |on: bool, tag: String| {
        if on {
            label.push(' ');
            label.push_str(&tag);
        }
    };
    lever(cfg.decision_period > 1, format!("k{}", cfg.decision_period));
    lever(cfg.n_step > 1, format!("n{}", cfg.n_step));
    lever(cfg.team_reward > 0.0, format!("team{}", cfg.team_reward));
    lever(
        cfg.collision_penalty > 0.0,
        match (cfg.collision_penalty_from, cfg.collision_penalty_ramp) {
            (0, 0) => format!("penalty{}", cfg.collision_penalty),
            (from, 0) => format!("penalty{}@{from}", cfg.collision_penalty),
            (from, ramp) => format!("penalty{}@{from}+{ramp}", cfg.collision_penalty),
        },
    );
    lever(cfg.big_bonus > 0.0, format!("big+{}", cfg.big_bonus));
    lever(cfg.env.pair_drives_cube, "pairdrive".into());
    if let Hyper::Maac(h) = &cfg.hyper {
        lever(h.shared, "shared".into());
        lever(h.target_entropy.is_some(), format!("H{}", h.target_entropy.unwrap_or_default()));
        let paper = MaacHyper::maac();
        lever(h.critic_weight_decay != paper.critic_weight_decay, format!("wd{}", h.critic_weight_decay));
        lever(h.attention_reg != paper.attention_reg, format!("attreg{}", h.attention_reg));
    }
    // The reference normalises rewards and (by batch norm) inputs; runs
    // without either learn from other numbers.
    lever(!cfg.normalise_rewards, "raw".into());
    lever(cfg.env.obs_scaling == ObsScaling::Raw, "rawobs".into());
    label
}

/// The label each run is pooled under: its [`run_label`], followed by its
/// episode budget (`10000ep`) where runs of that label were given different
/// budgets, so a longer run of the same protocol is not pooled with
/// shorter ones as a seed.
pub fn group_labels(configs: &[&TrainConfig]) -> Vec<String> {
    let base: Vec<String> = configs.iter().map(|c| run_label(c)).collect();
    configs
        .iter()
        .zip(&base)
        .map(|(c, l)| {
            let mixed = configs.iter().zip(&base).any(|(o, ol)| ol == l && o.episodes != c.episodes);
            if mixed { format!("{l} {}ep", c.episodes) } else { l.clone() }
        })
        .collect()
}

/// Trailing moving average over `window` values (shorter at the start).
pub fn smooth(values: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut sum = 0.0;
    values
        .iter()
        .enumerate()
        .map(|(k, v)| {
            sum += v;
            if k >= w {
                sum -= values[k - w];
            }
            sum / (k + 1).min(w) as f64
        })
        .collect()
}

/// The 97.5% quantile of Student's t with `df` degrees of freedom (the
/// half-width factor of a 95% interval).
pub fn t975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => TABLE[df - 1],
        31..=60 => 2.0,
        _ => 1.96,
    }
}

/// Mean and band of the runs' smoothed curves, over the episodes all of
/// them reached. One run gives a band of zero width.
pub fn band(label: &str, runs: &[&Run], window: usize, kind: BandKind) -> Band {
    band_of(label, runs, window, kind, |e| e.mean_episode_reward)
}

/// A per-episode value of a run's log.
pub type Metric = fn(&EpisodeRecord) -> f64;

/// [`band`] of any per-episode metric.
pub fn band_of(label: &str, runs: &[&Run], window: usize, kind: BandKind, metric: Metric) -> Band {
    let curves: Vec<Vec<f64>> =
        runs.iter().map(|r| smooth(&r.log.iter().map(metric).collect::<Vec<_>>(), window)).collect();
    let len = curves.iter().map(Vec::len).min().unwrap_or(0);
    let n = curves.len();
    let mut b = Band { label: format!("{label} ({n} seed{})", if n == 1 { "" } else { "s" }), ..Band::default() };
    for k in 0..len {
        let column: Vec<f64> = curves.iter().map(|c| c[k]).collect();
        let s = fmaac_learn::stats::Summary::of(&column);
        let (lo, hi) = match kind {
            BandKind::Ci95 => {
                let half = if n > 1 { t975(n - 1) * s.std / (n as f64).sqrt() } else { 0.0 };
                (s.mean - half, s.mean + half)
            }
            BandKind::Std => (s.mean - s.std, s.mean + s.std),
            BandKind::Range => (s.min, s.max),
        };
        // The run's own episode numbers (a log may start late).
        b.x.push(runs.first().and_then(|r| r.log.get(k)).map_or((k + 1) as f64, |e| e.episode as f64));
        b.mean.push(s.mean);
        b.lo.push(lo);
        b.hi.push(hi);
    }
    b
}

/// A Table 7 row: per-seed means of the evaluation, then their mean and
/// standard deviation across seeds.
#[derive(Clone, Debug, Serialize)]
pub struct TableRow {
    /// Learner (or `random`, `planner`).
    pub label: String,
    /// Runs (seeds) evaluated.
    pub runs: usize,
    /// Training episodes of the runs (smallest).
    pub episodes: u64,
    /// Score: mean over seeds, std across seeds.
    pub score: (f64, f64),
    /// Small cargo delivered.
    pub small: (f64, f64),
    /// Big cargo delivered.
    pub big: (f64, f64),
    /// Movement (m).
    pub movement: (f64, f64),
    /// Collisions.
    pub collisions: (f64, f64),
    /// Score per 1000 m.
    pub score_per_1000m: (f64, f64),
}

fn row(label: &str, episodes: u64, reports: &[&EvalReport]) -> TableRow {
    let across = |f: fn(&EvalReport) -> f64| {
        let s = fmaac_learn::stats::Summary::of(&reports.iter().map(|r| f(r)).collect::<Vec<_>>());
        (s.mean, s.std)
    };
    TableRow {
        label: label.to_string(),
        runs: reports.len(),
        episodes,
        score: across(|r| r.means.score_mean),
        small: across(|r| r.means.small_mean),
        big: across(|r| r.means.big_mean),
        movement: across(|r| r.means.movement_mean),
        collisions: across(|r| r.means.collisions_mean),
        score_per_1000m: across(|r| r.means.score_per_1000m_mean),
    }
}

/// The rows as a markdown table (Table 7 style).
pub fn markdown(rows: &[TableRow], eval_episodes: usize, eval_steps: u32) -> String {
    let mut s = format!(
        "Greedy evaluation, {eval_episodes} episodes x {eval_steps} steps per run; mean over runs (seeds) \
         ± standard deviation across them.\n\n"
    );
    s += "| policy | runs | training episodes | Score | small | big | movement (m) | collisions | Score per 1000 m |\n";
    s += "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for r in rows {
        let f = |(m, sd): (f64, f64)| if r.runs > 1 { format!("{m:.2} ± {sd:.2}") } else { format!("{m:.2}") };
        let episodes = if r.episodes == 0 { "-".to_string() } else { r.episodes.to_string() };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.label,
            r.runs,
            episodes,
            f(r.score),
            f(r.small),
            f(r.big),
            f(r.movement),
            f(r.collisions),
            f(r.score_per_1000m)
        );
    }
    s
}

/// What `compare` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    /// The reward curves (mean and band per learner).
    pub curves: Vec<Band>,
    /// Table 7 rows (empty without evaluations).
    pub table: Vec<TableRow>,
    /// The same as markdown (empty without evaluations).
    pub table_markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Compares the runs in `dirs`, writing into `out`: `rewards.png/.svg`,
/// and with evaluations `table.md`, `boxplots.png/.svg` and
/// `eval/RUN.json`; `compare.json` holds the numbers behind them all.
pub fn compare(dirs: &[PathBuf], out: &Path, opts: &CompareOptions) -> Result<CompareReport> {
    if dirs.is_empty() {
        bail!("no run folders to compare");
    }
    let runs = dirs.iter().map(|d| Run::read(d)).collect::<Result<Vec<_>>>()?;
    let run_labels = group_labels(&runs.iter().map(|r| &r.config).collect::<Vec<_>>());
    let mut labels: Vec<String> = Vec::new();
    for l in &run_labels {
        if !labels.contains(l) {
            labels.push(l.clone());
        }
    }
    let group =
        |l: &str| runs.iter().zip(&run_labels).filter(|(_, rl)| rl.as_str() == l).map(|(r, _)| r).collect::<Vec<_>>();
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut files = Vec::new();

    let curves: Vec<Band> = labels.iter().map(|l| band(l, &group(l), opts.window, opts.band)).collect();
    let title = format!("Mean episode reward (moving average of {} episodes; {})", opts.window, opts.band.describe());
    files.extend(plot::curves(&out.join("rewards"), &title, "mean episode reward", &curves)?);
    // Score alone hides crashes: the cargo and the collisions, per episode.
    let metrics: [(&str, &str, Metric); 3] = [
        ("small", "small cargo per episode", |e| e.small as f64),
        ("big", "big cargo per episode", |e| e.big as f64),
        ("collisions", "collisions per episode", |e| e.collisions as f64),
    ];
    for (stem, y, metric) in metrics {
        let bands: Vec<Band> = labels.iter().map(|l| band_of(l, &group(l), opts.window, opts.band, metric)).collect();
        let title = format!("{y} (moving average of {} episodes; {})", opts.window, opts.band.describe());
        files.extend(plot::curves(&out.join(stem), &title, y, &bands)?);
    }

    let mut table = Vec::new();
    let mut table_markdown = String::new();
    if opts.eval_episodes > 0 {
        let mut pooled: Vec<(String, EvalReport)> = Vec::new();
        let mut by_label: Vec<(String, u64, Vec<EvalReport>)> = Vec::new();
        for l in &labels {
            let mut reports = Vec::new();
            for r in group(l) {
                let path = r.dir.join("policy.safetensors");
                let policy = LoadedPolicy::Neural(path.display().to_string(), Box::new(crate::io::read_policy(&path)?));
                // The paper's rules; the file turns its own observation
                // levers back on.
                let env = fmaac_core::EnvConfig { episode_len: opts.eval_steps, ..r.config.env.paper_rules() };
                let env = policy.adapt(env)?;
                let rep = evaluate(&env, &policy, ActMode::Greedy, opts.eval_episodes, opts.eval_seed, opts.quiet)?;
                let path = out.join("eval").join(format!("{}.json", r.name()));
                crate::io::write_atomic(&path, serde_json::to_string_pretty(&rep)?.as_bytes())?;
                files.push(path);
                reports.push(rep);
            }
            let episodes = group(l).iter().map(|r| r.log.len() as u64).min().unwrap_or(0);
            by_label.push((l.clone(), episodes, reports));
        }
        if opts.references {
            let env = fmaac_core::EnvConfig { episode_len: opts.eval_steps, ..runs[0].config.env.paper_rules() };
            for (name, p) in [("random", LoadedPolicy::Random), ("planner", LoadedPolicy::Planner)] {
                let rep = evaluate(&env, &p, ActMode::Greedy, opts.eval_episodes, opts.eval_seed, opts.quiet)?;
                let path = out.join("eval").join(format!("{name}.json"));
                crate::io::write_atomic(&path, serde_json::to_string_pretty(&rep)?.as_bytes())?;
                files.push(path);
                by_label.push((name.to_string(), 0, vec![rep]));
            }
        }
        for (label, episodes, reports) in &by_label {
            table.push(row(label, *episodes, &reports.iter().collect::<Vec<_>>()));
            // Fig. 11 pools a learner's episodes over its seeds.
            let mut all = reports[0].clone();
            all.per_episode = reports.iter().flat_map(|r| r.per_episode.iter().cloned()).collect();
            pooled.push((label.clone(), all));
        }
        let md = out.join("table.md");
        table_markdown = markdown(&table, opts.eval_episodes, opts.eval_steps);
        crate::io::write_atomic(&md, table_markdown.as_bytes())?;
        files.push(md);
        files.extend(plot::box_plots(&out.join("boxplots"), &pooled)?);
    }
    let report = CompareReport { curves, table, table_markdown, files };
    let json = out.join("compare.json");
    crate::io::write_atomic(&json, serde_json::to_string_pretty(&report)?.as_bytes())?;
    Ok(CompareReport { files: [report.files, vec![json]].concat(), ..report })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_is_trailing_and_shorter_at_the_start() {
        assert_eq!(smooth(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
        assert_eq!(smooth(&[2.0, 4.0], 10), vec![2.0, 3.0]);
    }

    #[test]
    fn band_is_the_t_interval_of_the_seed_mean() {
        let log = |v: &[f64]| -> Vec<EpisodeRecord> {
            v.iter()
                .enumerate()
                .map(|(k, &r)| EpisodeRecord {
                    episode: k as u64 + 1,
                    env_steps: 0,
                    mean_episode_reward: r,
                    ..EpisodeRecord::default()
                })
                .collect()
        };
        let run = |v: &[f64]| Run { dir: PathBuf::from("x"), config: TrainConfig::paper(Algo::Maac), log: log(v) };
        let (a, b) = (run(&[0.0, 2.0, 4.0]), run(&[2.0, 4.0]));
        let ci = band("maac", &[&a, &b], 1, BandKind::Ci95);
        // Two seeds, common length 2: means 1 and 3, std sqrt(2), half-width
        // 12.706 * sqrt(2) / sqrt(2).
        assert_eq!(ci.x, vec![1.0, 2.0]);
        assert_eq!(ci.mean, vec![1.0, 3.0]);
        assert!((ci.hi[0] - (1.0 + 12.706)).abs() < 1e-9 && (ci.lo[1] - (3.0 - 12.706)).abs() < 1e-9);
        assert_eq!(ci.label, "maac (2 seeds)");
        let range = band("maac", &[&a, &b], 1, BandKind::Range);
        assert_eq!((range.lo, range.hi), (vec![0.0, 2.0], vec![2.0, 4.0]));
        let std = band("maac", &[&a, &b], 1, BandKind::Std);
        assert!((std.hi[1] - (3.0 + 2f64.sqrt())).abs() < 1e-9);
    }

    #[test]
    fn runs_are_grouped_by_learner_and_dissimilarity_variant() {
        let mut c = TrainConfig::paper(Algo::Fmaac);
        assert_eq!(run_label(&c), "fmaac");
        if let Hyper::Maac(h) = &mut c.hyper {
            h.dissimilarity = Dissimilarity::Paper;
        }
        assert_eq!(run_label(&c), "fmaac (DV paper)");
        if let Hyper::Maac(h) = &mut c.hyper {
            (h.dissimilarity, h.critic_weight_decay, h.attention_reg) = (Dissimilarity::Off, 0.0, 0.01);
        }
        assert_eq!(run_label(&c), "fmaac (DV off) wd0 attreg0.01");
        assert_eq!(run_label(&TrainConfig::paper(Algo::Maddpg)), "maddpg");
        let mut c = TrainConfig { decision_period: 5, n_step: 3, team_reward: 0.5, ..TrainConfig::paper(Algo::Maac) };
        if let Hyper::Maac(h) = &mut c.hyper {
            (h.shared, h.target_entropy) = (true, Some(1.0));
        }
        assert_eq!(run_label(&c), "maac k5 n3 team0.5 shared H1");
        c.env.pair_drives_cube = true;
        assert_eq!(run_label(&c), "maac k5 n3 team0.5 pairdrive shared H1");
        c.normalise_rewards = false;
        assert_eq!(run_label(&c), "maac k5 n3 team0.5 pairdrive shared H1 raw");
        c.env.obs_scaling = ObsScaling::Raw;
        assert_eq!(run_label(&c), "maac k5 n3 team0.5 pairdrive shared H1 raw rawobs");
    }

    /// Runs of one protocol with different episode budgets are told apart
    /// by the budget; runs with the same budget keep the plain label.
    #[test]
    fn different_budgets_of_one_protocol_are_not_pooled() {
        let short = TrainConfig { episodes: 6000, ..TrainConfig::paper(Algo::Maac) };
        let long = TrainConfig { episodes: 10_000, ..short.clone() };
        let other = TrainConfig::paper(Algo::Fmaac);
        assert_eq!(
            group_labels(&[&short, &long, &short, &other]),
            ["maac 6000ep", "maac 10000ep", "maac 6000ep", "fmaac"]
        );
        assert_eq!(group_labels(&[&short, &short]), ["maac", "maac"]);
    }

    #[test]
    fn a_folder_that_is_not_a_run_is_a_clear_error() {
        let err = format!(
            "{:#}",
            compare(&[PathBuf::from("/no/such/run")], Path::new("/tmp"), &CompareOptions::default()).unwrap_err()
        );
        assert!(err.contains("/no/such/run") && err.contains("not a run folder"), "{err}");
    }
}
