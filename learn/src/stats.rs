//! Summary statistics of per-episode values.

use serde::Serialize;

/// Mean, spread and quartiles of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for fewer than two values.
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// First quartile (linear interpolation).
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// Summarises `values`; all zeros for an empty sample.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self { mean: 0.0, std: 0.0, min: 0.0, q1: 0.0, median: 0.0, q3: 0.0, max: 0.0 };
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var =
            if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let pos = p * (sorted.len() - 1) as f64;
            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
            sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
        };
        Self {
            mean,
            std: var.sqrt(),
            min: sorted[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: sorted[sorted.len() - 1],
        }
    }
}

/// The mean of `v`, none if it is empty.
pub fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

/// Mean and population standard deviation (n, not n - 1) of `v`: the
/// spread of a whole batch or sample set, where [`Summary`] estimates a
/// population from a few seeds. (0, 0) for no values.
pub fn mean_std(v: impl ExactSizeIterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.clone().sum::<f64>() / n;
    (mean, (v.map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_population_std() {
        assert_eq!(mean_std([1.0, 3.0].into_iter()), (2.0, 1.0));
        assert_eq!(mean_std(std::iter::empty::<f64>()), (0.0, 0.0));
    }

    #[test]
    fn hand_computed_summary() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!((s.mean, s.min, s.q1, s.median, s.q3, s.max), (3.0, 1.0, 2.0, 3.0, 4.0, 5.0));
        assert!((s.std - 2.5f64.sqrt()).abs() < 1e-12);
        let one = Summary::of(&[7.0]);
        assert_eq!((one.mean, one.std, one.q1, one.q3), (7.0, 0.0, 7.0, 7.0));
        assert_eq!(Summary::of(&[]).mean, 0.0);
    }
}
