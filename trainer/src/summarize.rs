//! `trainer summarize`: the training table of docs/results from run
//! folders' `metrics.jsonl`, so every column has a command behind it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Serialize;

use crate::train::EpisodeRecord;

/// Episodes in the moving mean that dates a run's first steady delivery.
pub const FIRST_WINDOW: usize = 40;

/// One run's training, from its log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// The run folder.
    pub run: PathBuf,
    /// Episodes logged.
    pub episodes: u64,
    /// Updates done by the last logged episode.
    pub updates: u64,
    /// Training wall time by the last logged episode (s).
    pub wall_seconds: f64,
    /// The first episode at which the mean small deliveries of the
    /// [`FIRST_WINDOW`] episodes ending there reached 1 (None: never).
    pub first_small_episode: Option<u64>,
    /// Episodes in the means below (the last `last`, or all if fewer).
    pub last: usize,
    /// Mean small deliveries per episode over the last episodes.
    pub small: f64,
    /// Mean big deliveries.
    pub big: f64,
    /// Mean collisions.
    pub collisions: f64,
    /// Mean of the mean episode reward per UAV.
    pub mean_reward: f64,
}

/// Reads a run's log; a damaged line is an error naming the line.
pub fn read_log(dir: &Path) -> Result<Vec<EpisodeRecord>> {
    let path = dir.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{} line {}", path.display(), i + 1)))
        .collect()
}

/// The summary of the run in `dir` over its last `last` episodes.
pub fn summarize(dir: &Path, last: usize) -> Result<RunSummary> {
    if last == 0 {
        bail!("--last must be at least 1");
    }
    let log = read_log(dir)?;
    let Some(end) = log.last() else { bail!("{} has no episodes logged yet", dir.display()) };
    let tail = &log[log.len().saturating_sub(last)..];
    let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| tail.iter().map(f).sum::<f64>() / tail.len() as f64;
    let first_small_episode = log.windows(FIRST_WINDOW.min(log.len())).find_map(|w| {
        let m = w.iter().map(|r| r.small as f64).sum::<f64>() / w.len() as f64;
        (m >= 1.0).then(|| w[w.len() - 1].episode)
    });
    Ok(RunSummary {
        run: dir.to_path_buf(),
        episodes: end.episode,
        updates: end.updates,
        wall_seconds: end.wall_seconds,
        first_small_episode,
        last: tail.len(),
        small: mean(&|r| r.small as f64),
        big: mean(&|r| r.big as f64),
        collisions: mean(&|r| r.collisions as f64),
        mean_reward: mean(&|r| r.mean_episode_reward),
    })
}

/// The summaries as the markdown table of docs/results.
pub fn markdown(rows: &[RunSummary]) -> String {
    let last = rows.first().map_or(0, |r| r.last);
    let mut s = format!(
        "| run | episodes | updates | wall time | first episode with 1 small per episode ({FIRST_WINDOW}-episode mean) \
         | last {last} episodes: small | big | collisions | mean reward |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        let name = r.run.file_name().map_or_else(|| r.run.display().to_string(), |n| n.to_string_lossy().into_owned());
        let first = r.first_small_episode.map_or("never".to_string(), |e| e.to_string());
        s += &format!(
            "| {name} | {} | {} | {:.0} min | {first} | {:.1} | {:.2} | {:.1} | {:.0} |\n",
            r.episodes,
            r.updates,
            r.wall_seconds / 60.0,
            r.small,
            r.big,
            r.collisions,
            r.mean_reward
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(episode: u64, small: u32) -> String {
        format!(
            r#"{{"episode":{episode},"env_steps":{},"mean_episode_reward":{},"small":{small},"big":{},"score":0.0,"movement":1.0,"collisions":{},"updates":{},"critic_loss":null,"actor_loss":null,"policy_entropy":null,"attention_entropy":null,"dissimilarity_nonzero":null,"wall_seconds":{}}}"#,
            episode * 1000,
            episode as f64,
            episode % 2,
            2 * episode,
            8 * episode,
            6.0 * episode as f64
        )
    }

    #[test]
    fn the_table_is_computed_from_the_log() {
        let dir = std::env::temp_dir().join(format!("fmaac-summarize-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 100 episodes: no small cargo until episode 60, then 2 each.
        let lines: Vec<String> = (1..=100).map(|e| record(e, if e > 60 { 2 } else { 0 })).collect();
        std::fs::write(dir.join("metrics.jsonl"), lines.join("\n") + "\n").unwrap();
        let s = summarize(&dir, 10).unwrap();
        assert_eq!((s.episodes, s.updates, s.last), (100, 800, 10));
        // The 40-episode mean reaches 1 when 20 of them deliver 2: episode 80.
        assert_eq!(s.first_small_episode, Some(80));
        assert_eq!((s.small, s.big), (2.0, 0.5));
        assert_eq!(s.collisions, (91..=100).map(|e| 2.0 * e as f64).sum::<f64>() / 10.0);
        assert_eq!(s.mean_reward, 95.5);
        assert!((s.wall_seconds - 600.0).abs() < 1e-9);
        let table = markdown(&[s]);
        assert!(table.contains("| 100 | 800 | 10 min | 80 | 2.0 | 0.50 | 191.0 | 96 |"), "{table}");
        std::fs::write(dir.join("metrics.jsonl"), "{\"episode\": 1}\n").unwrap();
        assert!(format!("{:#}", summarize(&dir, 10).unwrap_err()).contains("line 1"));
        assert!(summarize(&dir, 0).is_err());
        std::fs::remove_dir_all(dir).ok();
    }
}
