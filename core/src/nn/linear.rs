//! A fully connected layer, y = x W + b.

use alloc::vec::Vec;

use crate::math::Real;

/// Outputs computed together, held in registers across the input loop: 8
/// vector registers' worth (measured best for SSE2 and AVX2 alike).
#[cfg(target_feature = "avx2")]
const BLOCK: usize = 64;
#[cfg(not(target_feature = "avx2"))]
const BLOCK: usize = 32;

/// A fully connected layer with weight `[in_dim][out_dim]` (row-major) and
/// bias `[out_dim]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// Inputs.
    pub in_dim: usize,
    /// Outputs.
    pub out_dim: usize,
    /// `in_dim * out_dim` weights, row `i` holding input `i`'s weights.
    pub weight: Vec<Real>,
    /// `out_dim` biases.
    pub bias: Vec<Real>,
}

impl Linear {
    /// A layer of zeros (weights to be filled in).
    pub fn zeros(in_dim: usize, out_dim: usize) -> Self {
        Self { in_dim, out_dim, weight: alloc::vec![0.0; in_dim * out_dim], bias: alloc::vec![0.0; out_dim] }
    }

    /// `y = x W + b` for one row: `x` has `in_dim` values, `y` `out_dim`.
    ///
    /// Each output is `b + x_0 w_0 + x_1 w_1 + ...` summed in input order
    /// (zero inputs skipped, which changes no bit of the result).
    pub fn forward(&self, x: &[Real], y: &mut [Real]) {
        let (n, m) = (self.in_dim, self.out_dim);
        let (x, y) = (&x[..n], &mut y[..m]);
        let full = m - m % BLOCK;
        for o in (0..full).step_by(BLOCK) {
            let mut acc = [0.0; BLOCK];
            acc.copy_from_slice(&self.bias[o..o + BLOCK]);
            for (&xi, row) in x.iter().zip(self.weight.chunks_exact(m)) {
                if xi == 0.0 {
                    continue;
                }
                let w = &row[o..o + BLOCK];
                for k in 0..BLOCK {
                    acc[k] += xi * w[k];
                }
            }
            y[o..o + BLOCK].copy_from_slice(&acc);
        }
        // The last `m % BLOCK` outputs (all 7 of an output layer) together.
        let rest = m - full;
        if rest > 0 {
            let mut acc = [0.0; BLOCK];
            acc[..rest].copy_from_slice(&self.bias[full..]);
            for (&xi, row) in x.iter().zip(self.weight.chunks_exact(m)) {
                if xi == 0.0 {
                    continue;
                }
                for (a, w) in acc[..rest].iter_mut().zip(&row[full..]) {
                    *a += xi * w;
                }
            }
            y[full..].copy_from_slice(&acc[..rest]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_textbook_product_for_odd_sizes() {
        for (n, m) in [(3, 2), (27, 128), (5, 37), (1, 16)] {
            let mut l = Linear::zeros(n, m);
            for (k, w) in l.weight.iter_mut().enumerate() {
                *w = ((k * 7919) % 23) as Real / 23.0 - 0.5;
            }
            for (k, b) in l.bias.iter_mut().enumerate() {
                *b = k as Real * 0.01;
            }
            let x: Vec<Real> = (0..n).map(|i| if i % 4 == 1 { 0.0 } else { i as Real * 0.3 - 1.0 }).collect();
            let mut y = alloc::vec![0.0; m];
            l.forward(&x, &mut y);
            for (o, yo) in y.iter().enumerate() {
                let want = x.iter().enumerate().fold(l.bias[o], |acc, (i, xi)| acc + xi * l.weight[i * m + o]);
                assert_eq!(yo.to_bits(), want.to_bits(), "({n}, {m}) output {o}");
            }
        }
    }
}
