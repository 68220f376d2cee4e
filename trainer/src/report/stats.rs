//! The statistics of `trainer report` (Agarwal et al. 2021, rliable):
//! interquartile means, stratified-bootstrap intervals and the probability
//! of improvement, over runs whose per-episode results are known.

use fmaac_core::EnvRng;

/// The mean of the values.
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The median (the mean of the two middle values for an even count).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => 0.0,
        n if n % 2 == 1 => s[n / 2],
        n => (s[n / 2 - 1] + s[n / 2]) / 2.0,
    }
}

/// The interquartile mean: the mean of the values left after cutting
/// `floor(n / 4)` from each end, as rliable's `aggregate_iqm` (SciPy's
/// `trim_mean(x, 0.25)`) does.
pub fn iqm(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    mean(&s[cut..s.len() - cut])
}

/// P(X > Y) over runs: the share of pairs (x, y) with x > y, ties
/// counting half (the Mann-Whitney statistic over `x.len() * y.len()`).
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> f64 {
    let mut wins = 0.0;
    for a in x {
        for b in y {
            wins += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    wins / (x.len() * y.len()).max(1) as f64
}

/// The `p` quantile of sorted values, linearly interpolated.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = p * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The 95% percentile interval of bootstrap replicates.
pub fn interval(mut replicates: Vec<f64>) -> [f64; 2] {
    replicates.sort_by(f64::total_cmp);
    [quantile(&replicates, 0.025), quantile(&replicates, 0.975)]
}

/// One learner's runs: per run, per metric, the per-episode values
/// (`runs[r][m][e]`).
pub type Runs = Vec<Vec<Vec<f64>>>;

/// Stratified bootstrap resamples: each draws, for every learner, as many
/// runs as it has (with replacement) and, within each drawn run, as many
/// episodes as it has (with replacement), and hands `replicate` the
/// resampled per-run means (`means[learner][run][metric]`).
pub fn stratified_bootstrap(
    learners: &[Runs],
    resamples: usize,
    seed: u64,
    mut replicate: impl FnMut(&[Vec<Vec<f64>>]),
) {
    let mut rng = EnvRng::new(seed);
    let mut means: Vec<Vec<Vec<f64>>> =
        learners.iter().map(|runs| runs.iter().map(|m| vec![0.0; m.len()]).collect()).collect();
    let mut picks = Vec::new();
    for _ in 0..resamples {
        for (runs, out) in learners.iter().zip(means.iter_mut()) {
            for slot in out.iter_mut() {
                let run = &runs[rng.below(runs.len())];
                let episodes = run.first().map_or(0, Vec::len);
                picks.clear();
                picks.extend((0..episodes).map(|_| rng.below(episodes)));
                for (m, values) in run.iter().enumerate() {
                    slot[m] = picks.iter().map(|&e| values[e]).sum::<f64>() / episodes.max(1) as f64;
                }
            }
        }
        replicate(&means);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_cuts_a_quarter_from_each_end() {
        // Ten runs: cut 2 from each end, mean of 3..=8.
        let v: Vec<f64> = [10.0, 1.0, 9.0, 2.0, 8.0, 3.0, 7.0, 4.0, 6.0, 5.0].into();
        assert_eq!(iqm(&v), (3.0 + 4.0 + 5.0 + 6.0 + 7.0 + 8.0) / 6.0);
        // Three runs: nothing to cut.
        assert_eq!(iqm(&[1.0, 2.0, 9.0]), 4.0);
        // Four: one from each end.
        assert_eq!(iqm(&[100.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[5.0, 1.0, 3.0]), 3.0);
    }

    #[test]
    fn probability_of_improvement_counts_pairs_and_halves_ties() {
        // Pairs (3,1) (3,3) (3,5) (1,1) (1,3) (1,5): wins 1 + 0.5 + 0 + 0.5 + 0 + 0.
        assert_eq!(probability_of_improvement(&[3.0, 1.0], &[1.0, 3.0, 5.0]), 2.0 / 6.0);
        assert_eq!(probability_of_improvement(&[2.0], &[1.0]), 1.0);
    }

    #[test]
    fn the_bootstrap_is_fixed_by_its_seed_and_resamples_within_strata() {
        // One learner, two runs, one metric: run 0 always 1, run 1 always 3.
        let learner: Runs = vec![vec![vec![1.0; 5]], vec![vec![3.0; 5]]];
        let mut seen = Vec::new();
        stratified_bootstrap(std::slice::from_ref(&learner), 200, 7, |m| seen.push(m[0][0][0] + m[0][1][0]));
        // Each resample draws two runs: sums 2, 4 or 6 only.
        assert!(seen.iter().all(|s| [2.0, 4.0, 6.0].contains(s)), "{seen:?}");
        assert!([2.0, 4.0, 6.0].iter().all(|v| seen.contains(v)), "all three draws occur");
        let mut again = Vec::new();
        stratified_bootstrap(std::slice::from_ref(&learner), 200, 7, |m| again.push(m[0][0][0] + m[0][1][0]));
        assert_eq!(seen, again);
        // Episodes are resampled within a run: a run of 0s and 10s gives
        // means in between.
        let mixed: Runs = vec![vec![vec![0.0, 10.0, 0.0, 10.0]]];
        let mut means = Vec::new();
        stratified_bootstrap(std::slice::from_ref(&mixed), 500, 1, |m| means.push(m[0][0][0]));
        assert!(means.iter().any(|&x| x > 0.0 && x < 10.0) && means.iter().all(|&x| (0.0..=10.0).contains(&x)));
        let [lo, hi] = interval(means);
        assert!(lo < 5.0 && hi > 5.0, "{lo} {hi}");
    }

    #[test]
    fn percentile_intervals_interpolate() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(interval(v), [2.5, 97.5]);
    }
}
