//! `trainer select`: choose a run's checkpoint on validation episodes.
//!
//! Along one five-UAV run the greedy Score and collisions of the kept
//! checkpoints rise and fall together by as much as protocols differ
//! (docs/results), so the last checkpoint is partly where the run happened
//! to stop. Model selection on held-out data is the usual answer: every
//! checkpoint the run kept (`--keep-checkpoints-every`) and its latest one
//! are evaluated greedily on validation episodes, whose seeds default to
//! [`VALIDATION_SEED`] on, far from the paper's test seeds 0-99, and the
//! rule in [`choose`] picks one. The paper's protocol is then run on the
//! chosen file as on any other, so the test episodes play no part in the
//! choice.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use burn::tensor::Device;
use fmaac_core::policy_file::EvalSummary;
use fmaac_core::{ActMode, EnvConfig, PolicyFile};
use serde::Serialize;

use super::export::policy_of;
use crate::eval::{self, LoadedPolicy};
use fmaac_learn::folder::{CHECKPOINT, kept_checkpoints};

/// The first validation seed: a million, far from the paper's 0-99 and
/// from the seeds training episodes use.
pub const VALIDATION_SEED: u64 = 1_000_000;

/// How to evaluate and choose.
#[derive(Clone, Debug)]
pub struct SelectOptions {
    /// Validation episodes per checkpoint.
    pub episodes: usize,
    /// Seed of the first validation episode.
    pub seed: u64,
    /// The highest mean collisions per episode a choice may have (None:
    /// any).
    pub max_collisions: Option<f64>,
    /// Checkpoints of fewer training episodes are not considered.
    pub from_episode: u64,
    /// No progress lines on stderr.
    pub quiet: bool,
}

/// One checkpoint and how it played on the validation episodes.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The checkpoint file.
    pub checkpoint: PathBuf,
    /// Training episodes it had seen.
    pub episodes: u64,
    /// Its greedy means on the validation episodes.
    pub means: EvalSummary,
}

/// What `select` evaluated and which checkpoint it chose.
#[derive(Clone, Debug, Serialize)]
pub struct Selection {
    /// The run folder.
    pub run: PathBuf,
    /// Seed of the first validation episode.
    pub seed: u64,
    /// The scene the checkpoints were evaluated on.
    pub env: EnvConfig,
    /// The collision cap of the rule.
    pub max_collisions: Option<f64>,
    /// Every checkpoint considered, by training episodes.
    pub candidates: Vec<Candidate>,
    /// Index of the chosen one in `candidates`.
    pub chosen: usize,
    /// Whether the chosen one is within the cap (false: none was, and the
    /// one with the fewest collisions was taken).
    pub within_cap: bool,
}

/// The rule: the highest mean Score among the candidates whose mean
/// collisions are at most `max_collisions` (the earlier one on a tie); if
/// none is, the fewest collisions (then the higher Score), flagged
/// `false`. None only for no candidates.
pub fn choose(means: &[EvalSummary], max_collisions: Option<f64>) -> Option<(usize, bool)> {
    let best = means.iter().enumerate().filter(|(_, m)| within(m, max_collisions)).fold(
        None,
        |best: Option<(usize, &EvalSummary)>, (i, m)| match best {
            Some((_, b)) if b.score_mean >= m.score_mean => best,
            _ => Some((i, m)),
        },
    );
    if let Some((i, _)) = best {
        return Some((i, true));
    }
    let fewest = means.iter().enumerate().min_by(|(_, a), (_, b)| {
        a.collisions_mean.total_cmp(&b.collisions_mean).then(b.score_mean.total_cmp(&a.score_mean))
    })?;
    Some((fewest.0, false))
}

/// Whether `m`'s mean collisions are at most `max_collisions` (any, without
/// a cap): the rule's test, shared by [`choose`] and the table's note.
fn within(m: &EvalSummary, max_collisions: Option<f64>) -> bool {
    max_collisions.is_none_or(|cap| m.collisions_mean <= cap)
}

/// The run's kept checkpoints, in episode order, and its latest.
pub fn checkpoint_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = kept_checkpoints(dir)?;
    let latest = dir.join(CHECKPOINT);
    if latest.is_file() {
        files.push(latest);
    }
    if files.is_empty() {
        bail!("{} has no checkpoints: is it a run folder?", dir.display());
    }
    Ok(files)
}

/// Evaluates the checkpoints of the run in `dir` on `base` (its episode
/// length is the validation episodes' length) and returns the selection
/// with the chosen checkpoint's policy file.
pub fn select(dir: &Path, base: &EnvConfig, opts: &SelectOptions, device: &Device) -> Result<(Selection, PolicyFile)> {
    if opts.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    if let Some(cap) = opts.max_collisions
        && (cap.is_nan() || cap < 0.0)
    {
        bail!("--max-collisions must be a number of at least 0, not {cap}");
    }
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut env = base.clone();
    for path in checkpoint_files(dir)? {
        let file = policy_of(dir, &path, device)?;
        let episodes = file.meta.episodes;
        // The latest checkpoint is often also a kept one.
        if episodes < opts.from_episode || candidates.iter().any(|c| c.episodes == episodes) {
            continue;
        }
        let policy = LoadedPolicy::Neural(path.display().to_string(), Box::new(file));
        env = policy.adapt(base.clone())?;
        let report = eval::evaluate(&env, &policy, ActMode::Greedy, opts.episodes, opts.seed, opts.quiet)?;
        if !opts.quiet {
            let m = &report.means;
            eprintln!(
                "{} episode {episodes}: Score {:.2}, big {:.2}, collisions {:.1}",
                dir.display(),
                m.score_mean,
                m.big_mean,
                m.collisions_mean
            );
        }
        candidates.push(Candidate { checkpoint: path, episodes, means: report.means });
    }
    let means: Vec<_> = candidates.iter().map(|c| c.means.clone()).collect();
    let Some((chosen, within_cap)) = choose(&means, opts.max_collisions) else {
        bail!("{} has no checkpoint of at least {} episodes", dir.display(), opts.from_episode);
    };
    // Rebuilt from its checkpoint (exactly), rather than every candidate's
    // file held in memory for one to be returned.
    let file = policy_of(dir, &candidates[chosen].checkpoint, device)?;
    let selection = Selection {
        run: dir.to_path_buf(),
        seed: opts.seed,
        env,
        max_collisions: opts.max_collisions,
        candidates,
        chosen,
        within_cap,
    };
    Ok((selection, file))
}

/// Where [`select_in_run`] writes the chosen policy file, in the run folder.
pub const SELECTED: &str = "selected.safetensors";
/// Where [`select_in_run`] writes the validation table, in the run folder.
pub const SELECTION_TABLE: &str = "selection.md";

/// The end of a `trainer train` run that kept checkpoints: [`select`] on
/// `base` with `opts`, the chosen policy written to [`SELECTED`] and the
/// table to [`SELECTION_TABLE`] in the run folder (both replaced: they
/// follow from the run's files), so that the run's own evaluation tests
/// the checkpoint chosen on validation episodes rather than wherever the
/// run stopped. None if the run kept no checkpoints beside its latest.
pub fn select_in_run(
    dir: &Path,
    base: &EnvConfig,
    opts: &SelectOptions,
    device: &Device,
) -> Result<Option<(Selection, PathBuf)>> {
    if kept_checkpoints(dir)?.is_empty() {
        return Ok(None);
    }
    let (selection, file) = select(dir, base, opts, device)?;
    let out = dir.join(SELECTED);
    crate::io::write_policy(&out, &file)?;
    crate::io::write_atomic(&dir.join(SELECTION_TABLE), selection.to_markdown().as_bytes())?;
    Ok(Some((selection, out)))
}

impl Selection {
    /// A markdown table of the candidates, the chosen one marked.
    pub fn to_markdown(&self) -> String {
        let first = self.seed;
        let last = self.seed + self.candidates.first().map_or(0, |c| c.means.episodes as u64).saturating_sub(1);
        let mut s = format!(
            "{}: validation episodes, seeds {first}-{last}, greedy, {} steps; rule: highest Score{}\n\n",
            self.run.display(),
            self.env.episode_len,
            match self.max_collisions {
                Some(cap) => format!(" with at most {cap} collisions"),
                None => String::new(),
            }
        );
        s.push_str(
            "| episodes | Score | small | big | collisions | per 1000 m | |\n|---:|---:|---:|---:|---:|---:|---|\n",
        );
        for (i, c) in self.candidates.iter().enumerate() {
            let m = &c.means;
            let mark = match (i == self.chosen, self.within_cap) {
                (true, true) => "chosen",
                (true, false) => "chosen: fewest collisions, none within the cap",
                _ => "",
            };
            s.push_str(&format!(
                "| {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {mark} |\n",
                c.episodes, m.score_mean, m.small_mean, m.big_mean, m.collisions_mean, m.score_per_1000m_mean
            ));
        }
        if let Some(note) = self.left_out_by_cap() {
            s.push_str(&format!("\n{note}\n"));
        }
        s
    }

    /// A note when the cap left out a checkpoint that scores more than the
    /// choice: how many collide over it, and the best of those. A run that
    /// never got under the cap (one trained without a collision penalty, say)
    /// ends with an early, untrained choice, and should not be read from
    /// that choice alone. None without a cap or when nothing better was
    /// left out.
    pub fn left_out_by_cap(&self) -> Option<String> {
        let cap = self.max_collisions?;
        let chosen = &self.candidates.get(self.chosen)?.means;
        let over: Vec<&Candidate> = self.candidates.iter().filter(|c| !within(&c.means, Some(cap))).collect();
        let best = over.iter().max_by(|a, b| a.means.score_mean.total_cmp(&b.means.score_mean))?;
        (best.means.score_mean > chosen.score_mean).then(|| {
            format!(
                "Left out by the cap: {} of {} checkpoints collide more than {cap} times per episode; the best of them, \
                 episode {} (Score {:.2}, {:.1} collisions), scores more than the choice ({:.2}). `trainer select RUN --out \
                 FILE --max-collisions C` chooses again; `trainer train --final-select off` ends with the last policy.",
                over.len(),
                self.candidates.len(),
                best.episodes,
                best.means.score_mean,
                best.means.collisions_mean,
                chosen.score_mean
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(score: f64, collisions: f64) -> EvalSummary {
        EvalSummary {
            episodes: 100,
            steps: 3000,
            score_mean: score,
            small_mean: score,
            big_mean: 0.0,
            movement_mean: 1000.0,
            collisions_mean: collisions,
            score_per_1000m_mean: score,
        }
    }

    #[test]
    fn the_best_score_within_the_cap_is_chosen() {
        let means = [m(50.0, 20.0), m(70.0, 35.0), m(60.0, 30.0), m(55.0, 10.0)];
        assert_eq!(choose(&means, Some(30.0)), Some((2, true)), "30 is within a cap of 30");
        assert_eq!(choose(&means, None), Some((1, true)), "no cap: the best Score");
        assert_eq!(choose(&means, Some(5.0)), Some((3, false)), "none within: the fewest collisions");
        assert_eq!(choose(&[], Some(5.0)), None);
    }

    /// The note names the best checkpoint over the cap only when it
    /// scores more than the choice, and never without a cap.
    #[test]
    fn the_table_says_what_the_cap_left_out() {
        let means = [m(1.0, 8.0), m(90.0, 280.0), m(100.0, 300.0), m(0.5, 40.0)];
        let (chosen, within_cap) = choose(&means, Some(30.0)).unwrap();
        let candidates = means
            .iter()
            .enumerate()
            .map(|(i, m)| Candidate {
                checkpoint: PathBuf::from(format!("c{i}")),
                episodes: 250 * (i as u64 + 1),
                means: m.clone(),
            })
            .collect();
        let mut selection = Selection {
            run: PathBuf::from("runs/x"),
            seed: VALIDATION_SEED,
            env: EnvConfig::default(),
            max_collisions: Some(30.0),
            candidates,
            chosen,
            within_cap,
        };
        let note = selection.left_out_by_cap().expect("two checkpoints over the cap score more");
        assert!(note.contains("3 of 4 checkpoints") && note.contains("episode 750 (Score 100.00"), "{note}");
        assert!(selection.to_markdown().ends_with(&format!("{note}\n")));
        selection.chosen = 2;
        assert_eq!(selection.left_out_by_cap(), None, "nothing left out scores more");
        selection.max_collisions = None;
        assert_eq!(selection.left_out_by_cap(), None);
        assert!(!selection.to_markdown().contains("Left out"));
    }

    #[test]
    fn ties_go_to_the_earlier_checkpoint_and_the_higher_score() {
        assert_eq!(choose(&[m(60.0, 20.0), m(60.0, 10.0)], Some(30.0)), Some((0, true)));
        assert_eq!(choose(&[m(40.0, 50.0), m(60.0, 50.0)], Some(30.0)), Some((1, false)));
    }
}
