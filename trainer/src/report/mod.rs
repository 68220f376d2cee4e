//! `trainer report`: runs of one scene, evaluated on the test episodes
//! (../shared/spec/evaluation.md: seeds 5 000 000 - 5 000 099, 100 x 3000
//! steps, greedy) beside the planner and random play, summarised as a
//! reviewer expects: per learner the mean, median and interquartile mean
//! of Score, cargo, collisions and Score per 1000 m with 95%
//! stratified-bootstrap intervals, the probability of improvement of each
//! pair, performance profiles and the Score-against-collisions frontier.
//!
//! Each run plays its `selected.safetensors` (the checkpoint chosen on
//! validation episodes) if it has one, else `policy.safetensors`. Every
//! evaluation is kept in `OUT/eval/` with the hash of the policy file and
//! the protocol, so running the report again (for other resamples or
//! figures) replays no episode that it has; the test set is played once
//! per policy file.

pub mod stats;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fmaac_core::{ActMode, EnvConfig};
use serde::{Deserialize, Serialize};

use crate::compare::{Run, group_labels};
use crate::eval::{EpisodeResult, LoadedPolicy, evaluate};
use crate::plot::{self, RunPoints};

/// The first seed of the test episodes.
pub const TEST_SEED: u64 = 5_000_000;

/// Reads one metric of an episode.
pub type Metric = fn(&EpisodeResult) -> f64;

/// The metrics reported, by name, as read from an episode.
pub const METRICS: [(&str, Metric); 6] = [
    ("score", |e| e.score),
    ("small", |e| e.small as f64),
    ("big", |e| e.big as f64),
    ("collisions", |e| e.collisions as f64),
    ("movement", |e| e.movement),
    ("score_per_1000m", |e| e.score_per_1000m),
];

/// How the report plays and resamples.
#[derive(Clone, Debug, Serialize)]
pub struct ReportOptions {
    /// Test episodes per policy (the paper's 100).
    pub episodes: usize,
    /// Steps per episode (3000).
    pub steps: u32,
    /// The seed of the first test episode.
    pub first_seed: u64,
    /// Bootstrap resamples (at least 10 000 for a claim).
    pub resamples: usize,
    /// The bootstrap's seed.
    pub bootstrap_seed: u64,
    /// No progress bars.
    #[serde(skip)]
    pub quiet: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self { episodes: 100, steps: 3000, first_seed: TEST_SEED, resamples: 10_000, bootstrap_seed: 0, quiet: false }
    }
}

/// A policy's evaluation on the test episodes, as kept in `OUT/eval/`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeptEval {
    /// The policy played (a file's path, `planner` or `random`).
    pub policy: String,
    /// FNV-1a of the policy file's bytes (empty for planner and random).
    pub policy_fnv1a: String,
    /// The scene, under the paper's rules, as played.
    pub env: EnvConfig,
    /// The first episode's seed (episode i plays seed + i).
    pub first_seed: u64,
    /// Every episode.
    pub per_episode: Vec<EpisodeResult>,
}

/// Mean, median and IQM of each metric, with their intervals.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LearnerStats {
    /// Runs of the learner.
    pub runs: usize,
    /// The run folders.
    pub dirs: Vec<String>,
    /// The interquartile mean over runs of each metric's per-run mean.
    pub iqm: BTreeMap<String, f64>,
    /// Its 95% stratified-bootstrap interval.
    pub ci: BTreeMap<String, [f64; 2]>,
    /// The mean over runs.
    pub mean: BTreeMap<String, f64>,
    /// Its interval.
    pub mean_ci: BTreeMap<String, [f64; 2]>,
    /// The median over runs.
    pub median: BTreeMap<String, f64>,
    /// Its interval.
    pub median_ci: BTreeMap<String, [f64; 2]>,
    /// Training wall time of each run (s), from its log.
    pub wall_seconds: Vec<f64>,
}

/// One pair of learners compared.
#[derive(Clone, Debug, Serialize)]
pub struct Pair {
    /// The first learner.
    pub x: String,
    /// The second.
    pub y: String,
    /// P(X > Y) on Score over runs, ties half.
    pub probability_of_improvement: f64,
    /// Its interval.
    pub probability_of_improvement_ci: [f64; 2],
    /// IQM(X) - IQM(Y) per metric.
    pub iqm_difference: BTreeMap<String, f64>,
    /// Its interval.
    pub iqm_difference_ci: BTreeMap<String, [f64; 2]>,
}

/// One run's row.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    /// Its learner.
    pub learner: String,
    /// Its folder.
    pub dir: String,
    /// Its seed.
    pub seed: u64,
    /// The policy played.
    pub policy: String,
    /// Episodes it trained.
    pub episodes_trained: usize,
    /// Its training wall time (s).
    pub wall_seconds: f64,
    /// The mean over the test episodes of each metric.
    pub means: BTreeMap<String, f64>,
}

/// What `trainer report` writes to `report.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// How it played and resampled.
    pub protocol: ReportOptions,
    /// How the intervals were made.
    pub interval: &'static str,
    /// The scene.
    pub env: EnvConfig,
    /// Per learner (by [`crate::compare::group_labels`]).
    pub learners: BTreeMap<String, LearnerStats>,
    /// The planner's and random play's means on the same episodes.
    pub references: BTreeMap<String, BTreeMap<String, f64>>,
    /// Every pair of learners, both ways.
    pub pairs: Vec<Pair>,
    /// Every run.
    pub per_run: Vec<RunRow>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// FNV-1a, 64 bits, of a file's bytes, in hex: enough to tell two policy
/// files apart.
pub fn fnv1a(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3));
    format!("{h:016x}")
}

/// The policy file a run is reported with.
fn policy_of(dir: &Path) -> PathBuf {
    let selected = dir.join("selected.safetensors");
    if selected.exists() { selected } else { dir.join("policy.safetensors") }
}

/// `name`'s evaluation from `OUT/eval/` if it was made with the same
/// policy bytes, scene and episodes; else played now and kept. A run
/// folder without a policy file uses what is kept (or is an error).
fn evaluation(
    out: &Path,
    name: &str,
    policy: Option<&Path>,
    env: &EnvConfig,
    opts: &ReportOptions,
) -> Result<KeptEval> {
    let kept_path = out.join("eval").join(format!("{name}.json"));
    let bytes = match policy {
        Some(p) if p.exists() => Some(fs::read(p).with_context(|| format!("cannot read {}", p.display()))?),
        _ => None,
    };
    let hash = bytes.as_deref().map(fnv1a).unwrap_or_default();
    let kept: Option<KeptEval> = fs::read_to_string(&kept_path).ok().and_then(|t| serde_json::from_str(&t).ok());
    if let Some(k) = kept {
        let same_file = policy.is_none() || bytes.is_none() || k.policy_fnv1a == hash;
        if same_file
            && k.first_seed == opts.first_seed
            && k.per_episode.len() == opts.episodes
            && k.env.episode_len == opts.steps
        {
            return Ok(k);
        }
    }
    let loaded = match (policy, &bytes) {
        (None, _) => match name {
            "planner" => LoadedPolicy::Planner,
            _ => LoadedPolicy::Random,
        },
        (Some(p), Some(b)) => LoadedPolicy::Neural(
            p.display().to_string(),
            Box::new(fmaac_core::PolicyFile::from_bytes(b).with_context(|| format!("policy file {}", p.display()))?),
        ),
        (Some(p), None) => {
            bail!("{} has no policy file, and {} holds no evaluation of it", p.display(), kept_path.display())
        }
    };
    let cfg = loaded.adapt(env.clone())?;
    let report = evaluate(&cfg, &loaded, ActMode::Greedy, opts.episodes, opts.first_seed, opts.quiet)?;
    let kept = KeptEval {
        policy: policy.map_or_else(|| name.to_string(), |p| p.display().to_string()),
        policy_fnv1a: hash,
        env: env.clone(),
        first_seed: opts.first_seed,
        per_episode: report.per_episode,
    };
    crate::io::write_atomic(&kept_path, serde_json::to_string_pretty(&kept)?.as_bytes())?;
    Ok(kept)
}

/// Per metric, the episodes' values.
fn columns(per_episode: &[EpisodeResult]) -> Vec<Vec<f64>> {
    METRICS.iter().map(|(_, f)| per_episode.iter().map(f).collect()).collect()
}

/// The report of the runs in `dirs`, written into `out` (see the module
/// docs).
pub fn report(dirs: &[PathBuf], out: &Path, opts: &ReportOptions) -> Result<Report> {
    if dirs.is_empty() {
        bail!("no run folders to report");
    }
    if opts.episodes == 0 || opts.resamples == 0 {
        bail!("--episodes and --resamples must be at least 1");
    }
    let runs = dirs.iter().map(|d| Run::read(d)).collect::<Result<Vec<_>>>()?;
    let env = EnvConfig { episode_len: opts.steps, ..runs[0].config.env.paper_rules() };
    for r in &runs {
        let theirs = EnvConfig { episode_len: opts.steps, ..r.config.env.paper_rules() };
        if theirs != env {
            bail!(
                "{} trained on another scene than {}: a report compares runs of one scene",
                r.dir.display(),
                runs[0].dir.display()
            );
        }
    }
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let labels = group_labels(&runs.iter().map(|r| &r.config).collect::<Vec<_>>());
    let mut names: Vec<String> = Vec::new();
    for l in &labels {
        if !names.contains(l) {
            names.push(l.clone());
        }
    }

    // Every run's test episodes, then the references'.
    let mut per_run = Vec::new();
    let mut strata: Vec<stats::Runs> = vec![Vec::new(); names.len()];
    for (k, (r, label)) in runs.iter().zip(&labels).enumerate() {
        let policy = policy_of(&r.dir);
        let kept = evaluation(out, &format!("run-{k:03}-{}", r.name()), Some(&policy), &env, opts)?;
        let cols = columns(&kept.per_episode);
        let means = METRICS.iter().zip(&cols).map(|((m, _), c)| (m.to_string(), stats::mean(c))).collect();
        strata[names.iter().position(|n| n == label).unwrap_or(0)].push(cols);
        per_run.push(RunRow {
            learner: label.clone(),
            dir: r.dir.display().to_string(),
            seed: r.config.seed,
            policy: kept.policy,
            episodes_trained: r.log.len(),
            wall_seconds: r.log.last().map_or(0.0, |e| e.wall_seconds),
            means,
        });
    }
    let mut references = BTreeMap::new();
    for name in ["planner", "random"] {
        let kept = evaluation(out, name, None, &env, opts)?;
        let cols = columns(&kept.per_episode);
        references.insert(
            name.to_string(),
            METRICS.iter().zip(&cols).map(|((m, _), c)| (m.to_string(), stats::mean(c))).collect(),
        );
    }

    // Point estimates, then the bootstrap's replicates of each.
    type Stat = fn(&[f64]) -> f64;
    const STATS: [Stat; 3] = [stats::iqm, stats::mean, stats::median];
    let run_means = |learner: &[Vec<f64>], m: usize| -> Vec<f64> { learner.iter().map(|r| r[m]).collect() };
    let point_means: Vec<Vec<Vec<f64>>> = strata
        .iter()
        .map(|runs| runs.iter().map(|cols| cols.iter().map(|c| stats::mean(c)).collect()).collect())
        .collect();
    let pairs_idx: Vec<(usize, usize)> =
        (0..names.len()).flat_map(|a| (0..names.len()).filter(move |&b| b != a).map(move |b| (a, b))).collect();
    // replicates[learner][stat][metric], pair_reps[pair][0: PoI, 1 + m: IQM difference]
    let mut reps = vec![vec![vec![Vec::with_capacity(opts.resamples); METRICS.len()]; STATS.len()]; names.len()];
    let mut pair_reps = vec![vec![Vec::with_capacity(opts.resamples); 1 + METRICS.len()]; pairs_idx.len()];
    stats::stratified_bootstrap(&strata, opts.resamples, opts.bootstrap_seed, |means| {
        for (l, learner) in means.iter().enumerate() {
            for (stat, per_metric) in STATS.iter().zip(reps[l].iter_mut()) {
                for (m, r) in per_metric.iter_mut().enumerate() {
                    r.push(stat(&run_means(learner, m)));
                }
            }
        }
        for (p, &(a, b)) in pairs_idx.iter().enumerate() {
            pair_reps[p][0].push(stats::probability_of_improvement(&run_means(&means[a], 0), &run_means(&means[b], 0)));
            for m in 0..METRICS.len() {
                pair_reps[p][1 + m].push(stats::iqm(&run_means(&means[a], m)) - stats::iqm(&run_means(&means[b], m)));
            }
        }
    });

    let mut learners = BTreeMap::new();
    for (l, name) in names.iter().enumerate() {
        let mut st = LearnerStats {
            runs: strata[l].len(),
            dirs: per_run.iter().filter(|r| &r.learner == name).map(|r| r.dir.clone()).collect(),
            wall_seconds: per_run.iter().filter(|r| &r.learner == name).map(|r| r.wall_seconds).collect(),
            ..LearnerStats::default()
        };
        for (m, (metric, _)) in METRICS.iter().enumerate() {
            let values = run_means(&point_means[l], m);
            let key = metric.to_string();
            st.iqm.insert(key.clone(), stats::iqm(&values));
            st.mean.insert(key.clone(), stats::mean(&values));
            st.median.insert(key.clone(), stats::median(&values));
            st.ci.insert(key.clone(), stats::interval(std::mem::take(&mut reps[l][0][m])));
            st.mean_ci.insert(key.clone(), stats::interval(std::mem::take(&mut reps[l][1][m])));
            st.median_ci.insert(key, stats::interval(std::mem::take(&mut reps[l][2][m])));
        }
        learners.insert(name.clone(), st);
    }
    let mut pairs = Vec::new();
    for (p, &(a, b)) in pairs_idx.iter().enumerate() {
        let mut pair = Pair {
            x: names[a].clone(),
            y: names[b].clone(),
            probability_of_improvement: stats::probability_of_improvement(
                &run_means(&point_means[a], 0),
                &run_means(&point_means[b], 0),
            ),
            probability_of_improvement_ci: stats::interval(std::mem::take(&mut pair_reps[p][0])),
            iqm_difference: BTreeMap::new(),
            iqm_difference_ci: BTreeMap::new(),
        };
        for (m, (metric, _)) in METRICS.iter().enumerate() {
            let d = stats::iqm(&run_means(&point_means[a], m)) - stats::iqm(&run_means(&point_means[b], m));
            pair.iqm_difference.insert(metric.to_string(), d);
            pair.iqm_difference_ci
                .insert(metric.to_string(), stats::interval(std::mem::take(&mut pair_reps[p][1 + m])));
        }
        pairs.push(pair);
    }

    let mut report = Report {
        protocol: opts.clone(),
        interval: "95% percentile interval of a stratified bootstrap: runs resampled within each learner, episodes within each run",
        env,
        learners,
        references,
        pairs,
        per_run,
        files: Vec::new(),
    };
    let points: Vec<RunPoints> = names
        .iter()
        .map(|n| RunPoints {
            label: n.clone(),
            points: report
                .per_run
                .iter()
                .filter(|r| &r.learner == n)
                .map(|r| (r.means["score"], r.means["collisions"]))
                .collect(),
        })
        .collect();
    let refs = |f: &dyn Fn(&BTreeMap<String, f64>) -> f64| -> Vec<(String, f64)> {
        report.references.iter().map(|(n, m)| (n.clone(), f(m))).collect()
    };
    let title = format!("Performance profiles: Score on {} test episodes x {} steps", opts.episodes, opts.steps);
    report.files.extend(plot::profiles(&out.join("profiles"), &title, &points, &refs(&|m| m["score"]))?);
    let frontier_refs: Vec<(String, (f64, f64))> =
        report.references.iter().map(|(n, m)| (n.clone(), (m["score"], m["collisions"]))).collect();
    let title = "Score against collisions: every run, and the planner and random play";
    report.files.extend(plot::frontier(&out.join("frontier"), title, &points, &frontier_refs)?);
    let md = out.join("report.md");
    crate::io::write_atomic(&md, markdown(&report).as_bytes())?;
    report.files.push(md);
    let json = out.join("report.json");
    report.files.push(json.clone());
    crate::io::write_atomic(&json, serde_json::to_string_pretty(&report)?.as_bytes())?;
    Ok(report)
}

/// A value and its interval, as the tables show them.
fn with_ci(v: f64, ci: [f64; 2]) -> String {
    format!("{v:.2} [{:.2}, {:.2}]", ci[0], ci[1])
}

/// `report.md`: the learners' table, the references, the pairs and the
/// runs.
pub fn markdown(r: &Report) -> String {
    let p = &r.protocol;
    let mut s = format!(
        "Test episodes: seeds {}..{} ({} episodes x {} steps, greedy), {} UAVs. Interquartile mean (IQM) over runs of \
         each run's mean, with its {}; {} resamples, bootstrap seed {}.\n\n",
        p.first_seed,
        p.first_seed + p.episodes as u64,
        p.episodes,
        p.steps,
        r.env.num_agents,
        r.interval,
        p.resamples,
        p.bootstrap_seed
    );
    s.push_str("| learner | runs | Score IQM | big cargo IQM | collisions IQM | Score per 1000 m IQM | Score mean | Score median |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (name, l) in &r.learners {
        let f = |m: &str| with_ci(l.iqm[m], l.ci[m]);
        s.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} |\n",
            l.runs,
            f("score"),
            f("big"),
            f("collisions"),
            f("score_per_1000m"),
            with_ci(l.mean["score"], l.mean_ci["score"]),
            with_ci(l.median["score"], l.median_ci["score"]),
        ));
    }
    for (name, m) in &r.references {
        s.push_str(&format!(
            "| {name} (same episodes) | | {:.2} | {:.2} | {:.2} | {:.2} | | |\n",
            m["score"], m["big"], m["collisions"], m["score_per_1000m"]
        ));
    }
    if !r.pairs.is_empty() {
        s.push_str("\n| X vs Y | P(X > Y), Score | IQM(X) - IQM(Y), Score | big cargo | collisions |\n|---|---:|---:|---:|---:|\n");
        for pair in r.pairs.iter().filter(|p| p.x < p.y) {
            let d = |m: &str| with_ci(pair.iqm_difference[m], pair.iqm_difference_ci[m]);
            s.push_str(&format!(
                "| {} vs {} | {} | {} | {} | {} |\n",
                pair.x,
                pair.y,
                with_ci(pair.probability_of_improvement, pair.probability_of_improvement_ci),
                d("score"),
                d("big"),
                d("collisions")
            ));
        }
    }
    s.push_str("\n| run | learner | seed | Score | small | big | collisions | Score per 1000 m | trained episodes | training wall (min) |\n");
    s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for run in &r.per_run {
        let m = &run.means;
        s.push_str(&format!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:.1} |\n",
            run.dir,
            run.learner,
            run.seed,
            m["score"],
            m["small"],
            m["big"],
            m["collisions"],
            m["score_per_1000m"],
            run.episodes_trained,
            run.wall_seconds / 60.0
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::{Algo, EpisodeRecord, TrainConfig};

    /// A run folder by hand: its config and a two-line log, no policy
    /// file; its test episodes are kept in `out/eval/` as `run-K-NAME`.
    fn hand_made(root: &Path, out: &Path, k: usize, algo: Algo, seed: u64, scores: [f64; 3]) -> PathBuf {
        let dir = root.join(format!("{}-s{seed}", algo.name()));
        fs::create_dir_all(&dir).unwrap();
        let cfg = TrainConfig { seed, ..TrainConfig::default_protocol(algo) };
        fs::write(dir.join("config.json"), serde_json::to_string(&cfg).unwrap()).unwrap();
        let line = |e: u64| {
            serde_json::to_string(&EpisodeRecord { episode: e, wall_seconds: 60.0 * e as f64, ..Default::default() })
        };
        fs::write(dir.join("metrics.jsonl"), format!("{}\n{}\n", line(1).unwrap(), line(2).unwrap())).unwrap();
        let env = EnvConfig { episode_len: 50, ..cfg.env.paper_rules() };
        keep(out, &format!("run-{k:03}-{}", dir.file_name().unwrap().to_string_lossy()), &env, scores, 2);
        dir
    }

    /// Kept test episodes of Scores `scores` and `collisions` each.
    fn keep(out: &Path, name: &str, env: &EnvConfig, scores: [f64; 3], collisions: u32) {
        let per_episode = scores
            .iter()
            .enumerate()
            .map(|(i, &score)| EpisodeResult {
                seed: TEST_SEED + i as u64,
                small: score as u32,
                big: 0,
                score,
                movement: 1000.0,
                collisions,
                score_per_1000m: score,
                mean_return: 0.0,
            })
            .collect();
        let kept = KeptEval {
            policy: name.into(),
            policy_fnv1a: String::new(),
            env: env.clone(),
            first_seed: TEST_SEED,
            per_episode,
        };
        let path = out.join("eval").join(format!("{name}.json"));
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(path, serde_json::to_string(&kept).unwrap()).unwrap();
    }

    #[test]
    fn hand_made_runs_give_the_hand_computed_statistics() {
        let root = std::env::temp_dir().join(format!("fmaac-report-{}", std::process::id()));
        fs::remove_dir_all(&root).ok();
        let out = root.join("out");
        // F-MAAC: runs of mean Score 10, 20, 30 and 100; MAAC: 15 and 25.
        let mut dirs = Vec::new();
        for (k, (algo, seed, c)) in [
            (Algo::Fmaac, 1, 10.0),
            (Algo::Fmaac, 2, 20.0),
            (Algo::Fmaac, 3, 30.0),
            (Algo::Fmaac, 4, 100.0),
            (Algo::Maac, 1, 15.0),
            (Algo::Maac, 2, 25.0),
        ]
        .into_iter()
        .enumerate()
        {
            dirs.push(hand_made(&root, &out, k, algo, seed, [c - 1.0, c, c + 1.0]));
        }
        let env = EnvConfig { episode_len: 50, ..TrainConfig::default_protocol(Algo::Fmaac).env.paper_rules() };
        keep(&out, "planner", &env, [5.0, 6.0, 7.0], 1);
        keep(&out, "random", &env, [0.0; 3], 9);
        let opts = ReportOptions {
            episodes: 3,
            steps: 50,
            resamples: 2000,
            bootstrap_seed: 3,
            quiet: true,
            ..Default::default()
        };
        let r = report(&dirs, &out, &opts).unwrap();

        assert_eq!(r.learners.len(), 2);
        let (f, m) = {
            let mut it = r.learners.values();
            let (a, b) = (it.next().unwrap(), it.next().unwrap());
            if a.dirs[0].contains("fmaac") { (a, b) } else { (b, a) }
        };
        assert_eq!((f.runs, m.runs), (4, 2));
        // IQM of 10, 20, 30, 100 cuts one from each end: 25; mean 40.
        assert!((f.iqm["score"] - 25.0).abs() < 1e-12 && (f.mean["score"] - 40.0).abs() < 1e-12);
        assert!((f.median["score"] - 25.0).abs() < 1e-12 && (m.iqm["score"] - 20.0).abs() < 1e-12);
        assert_eq!(f.iqm["collisions"], 2.0);
        let [lo, hi] = f.ci["score"];
        assert!(lo <= 25.0 && 25.0 <= hi && lo >= 9.0 && hi <= 101.0, "{lo} {hi}");
        assert_eq!(f.wall_seconds, vec![120.0; 4]);
        // P(F-MAAC > MAAC) over the 8 pairs of run means: 5 of 8.
        let pair = r.pairs.iter().find(|p| p.x.starts_with("fmaac")).unwrap();
        assert_eq!(pair.probability_of_improvement, 0.625);
        assert!((pair.iqm_difference["score"] - 5.0).abs() < 1e-12);
        let back = r.pairs.iter().find(|p| p.x.starts_with("maac")).unwrap();
        assert_eq!(back.probability_of_improvement, 0.375);
        assert_eq!(r.references["planner"]["score"], 6.0);

        // The same seed gives the same intervals; another seed others.
        let again = report(&dirs, &out, &opts).unwrap();
        assert_eq!(again.learners.values().next().unwrap().ci, r.learners.values().next().unwrap().ci);
        let other = report(&dirs, &out, &ReportOptions { bootstrap_seed: 4, ..opts.clone() }).unwrap();
        assert_ne!(other.learners.values().next().unwrap().ci, r.learners.values().next().unwrap().ci);

        let md = fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("| 4 | 25.00 [") && md.contains("planner (same episodes)"), "{md}");
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
        let first = json["learners"].as_object().unwrap().values().next().unwrap();
        assert!(first["iqm"]["score"].is_number() && first["ci"]["score"].as_array().unwrap().len() == 2);
        for f in ["profiles.png", "profiles.svg", "frontier.png", "frontier.svg"] {
            assert!(out.join(f).exists(), "{f}");
        }

        // A run of another scene is refused, naming it.
        let odd = root.join("odd");
        fs::create_dir_all(&odd).unwrap();
        let mut cfg = TrainConfig::default_protocol(Algo::Maac);
        cfg.env.num_agents = 3;
        fs::write(odd.join("config.json"), serde_json::to_string(&cfg).unwrap()).unwrap();
        fs::write(odd.join("metrics.jsonl"), "").unwrap();
        let e = format!("{:#}", report(&[dirs[0].clone(), odd], &out, &opts).unwrap_err());
        assert!(e.contains("another scene") && e.contains("odd"), "{e}");
        fs::remove_dir_all(&root).ok();
    }
}
