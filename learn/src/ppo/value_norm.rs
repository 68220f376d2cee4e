//! Value normalisation: the value network learns returns standardised by
//! their running mean and standard deviation, so its targets keep one
//! scale while the returns grow by orders of magnitude over a run (MAPPO's
//! `ValueNorm`, with the count-weighted running moments of baselines'
//! `RunningMeanStd` in place of its debiased average).

/// Running mean and variance of every return seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueNorm {
    count: f64,
    mean: f64,
    var: f64,
}

impl Default for ValueNorm {
    fn default() -> Self {
        Self { count: 0.0, mean: 0.0, var: 1.0 }
    }
}

/// The standard deviation never falls below this, so early constant
/// returns do not blow the targets up.
const MIN_STD: f64 = 1e-2;

impl ValueNorm {
    /// Merges a batch of returns into the moments (Chan et al.'s parallel
    /// update, exact for any batch sizes).
    pub fn update(&mut self, returns: &[f32]) {
        if returns.is_empty() {
            return;
        }
        let n = returns.len() as f64;
        let mean = returns.iter().map(|&r| r as f64).sum::<f64>() / n;
        let var = returns.iter().map(|&r| (r as f64 - mean).powi(2)).sum::<f64>() / n;
        if self.count == 0.0 {
            (self.count, self.mean, self.var) = (n, mean, var);
            return;
        }
        let total = self.count + n;
        let delta = mean - self.mean;
        self.mean += delta * n / total;
        self.var = (self.var * self.count + var * n + delta * delta * self.count * n / total) / total;
        self.count = total;
    }

    /// The standard deviation used.
    pub fn std(&self) -> f64 {
        self.var.sqrt().max(MIN_STD)
    }

    /// The running mean.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// A return in the network's units.
    pub fn normalise(&self, x: f32) -> f32 {
        ((x as f64 - self.mean) / self.std()) as f32
    }

    /// A network output in return units.
    pub fn denormalise(&self, x: f32) -> f32 {
        (x as f64 * self.std() + self.mean) as f32
    }

    /// The moments as bytes, for a checkpoint (exact, so a resumed run
    /// continues as if never stopped).
    pub fn to_bytes(&self) -> Vec<u8> {
        [self.count, self.mean, self.var].iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// The inverse of [`ValueNorm::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Option<Self> {
        if bytes.len() != 24 {
            return None;
        }
        let f = |i: usize| f64::from_le_bytes(bytes[i * 8..i * 8 + 8].try_into().unwrap_or_default());
        let v = Self { count: f(0), mean: f(1), var: f(2) };
        (v.count >= 0.0 && v.var >= 0.0 && v.mean.is_finite() && v.var.is_finite()).then_some(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_merge_into_the_moments_of_all_returns() {
        let all: Vec<f32> = (0..50).map(|i| (i as f32 * 0.37).sin() * 10.0 + i as f32).collect();
        let mut n = ValueNorm::default();
        for chunk in [&all[..7], &all[7..8], &all[8..31], &all[31..]] {
            n.update(chunk);
        }
        let mean = all.iter().map(|&x| x as f64).sum::<f64>() / 50.0;
        let var = all.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / 50.0;
        assert!((n.mean() - mean).abs() < 1e-9 && (n.std() - var.sqrt()).abs() < 1e-9);
        assert!((n.denormalise(n.normalise(3.5)) - 3.5).abs() < 1e-5);
        assert_eq!(ValueNorm::from_bytes(&n.to_bytes()), Some(n));
        assert_eq!(ValueNorm::from_bytes(&[0; 5]), None);
    }

    #[test]
    fn constant_returns_keep_a_floor_on_the_scale() {
        let mut n = ValueNorm::default();
        n.update(&[2.0; 10]);
        assert_eq!(n.std(), MIN_STD);
        assert_eq!(n.normalise(2.0), 0.0);
    }
}
