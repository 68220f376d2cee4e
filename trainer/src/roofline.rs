//! How close an update runs to the machine's limit: the floating-point
//! work of one MAAC / F-MAAC update counted from its layer shapes, and the
//! throughput of burn's matrix product on this machine, measured through
//! the same kernels in the same process (`trainer bench update`).
//!
//! The count follows the usual convention for dense networks: a product
//! of an `[r, i]` input with an `[i, o]` weight is `r i o` multiply-adds
//! forward and twice that backward (the input's gradient and the
//! weight's), two FLOPs each. Element-wise work (activations, softmax,
//! Adam) is left out: it is memory-bound and small beside the products.

use std::time::Instant;

use anyhow::Result;
use burn::tensor::{Device, Distribution, Tensor};
use fmaac_core::{Action, ObsLayout};
use serde::Serialize;

use fmaac_learn::maac::MaacHyper;
use fmaac_learn::nets::critic::Dissimilarity;

/// Multiply-adds of the attention critic's forward pass for one agent's
/// row (one agent in one sample).
///
/// SE and SAE encoders, the heads' keys, queries and values, the
/// attention's scores and weighted sums over all `agents` (the masked self
/// pair is computed too), the Q head's hidden layer over `[SE, x (, DV)]`
/// and its output. DV is one block per other agent's SE, or, shared, one
/// product per SE mixed by the `d_ij` (`nets::critic`).
pub fn critic_macs_per_row(h: &MaacHyper, obs_dim: usize, agents: usize) -> usize {
    let (d, w, n, a) = (obs_dim, h.hidden, agents, Action::COUNT);
    let encoders = d * w + (d + a) * w;
    let heads = 3 * w * w;
    let attention = 2 * n * w;
    let q_head = 2 * w * w + w * a;
    let dv = match (h.dissimilarity, h.shared) {
        (Dissimilarity::Off, _) => 0,
        // The shared DV's per-SE products, their mixing, and the head's block.
        (_, true) => w * w + n * w + w * w,
        (_, false) => n * w * w + w * w,
    };
    encoders + heads + attention + q_head + dv
}

/// FLOPs of one [`fmaac_learn::maac::Maac::update`] on `batch` samples of
/// `agents` agents: the target actors and target critic forward, the
/// critic forward and backward, the actors forward and backward, and the
/// updated critic forward once more for the baseline.
pub fn maac_update_flops(h: &MaacHyper, layout: &ObsLayout, agents: usize, batch: usize) -> f64 {
    let rows = (agents * batch) as f64;
    let actor = h.actor.macs(layout) as f64;
    let critic = critic_macs_per_row(h, layout.len(), agents) as f64;
    // Forward once = 1, forward and backward = 3.
    let macs = rows * (actor * (1.0 + 3.0) + critic * (1.0 + 3.0 + 1.0));
    2.0 * macs
}

/// One matrix-product size of the micro-benchmark and its throughput.
#[derive(Clone, Debug, Serialize)]
pub struct GemmRate {
    /// `[m, k] x [k, n]`.
    pub m: usize,
    /// Inner dimension.
    pub k: usize,
    /// Columns.
    pub n: usize,
    /// Median GFLOP/s over the timed rounds.
    pub gflops: f64,
}

/// The matrix products timed by [`gemm_rates`]: square sizes where the
/// kernels approach their peak, and the shapes of a batch-128 update's
/// largest products (5 agents' rows through a 128-wide layer).
pub const GEMM_SIZES: [[usize; 3]; 5] =
    [[256, 256, 256], [512, 512, 512], [1024, 1024, 1024], [640, 128, 128], [5120, 128, 128]];

/// Times burn's `matmul` of random `f32` matrices of each of `sizes` on
/// `device`, in the calling thread pool (so with the threads an update
/// has). Each size runs for about `seconds_per_size`; its rate is the
/// median of 7 rounds.
pub fn gemm_rates(device: &Device, sizes: &[[usize; 3]], seconds_per_size: f64) -> Result<Vec<GemmRate>> {
    let mut out = Vec::with_capacity(sizes.len());
    for &[m, k, n] in sizes {
        let a = Tensor::<2>::random([m, k], Distribution::Uniform(-1.0, 1.0), device);
        let b = Tensor::<2>::random([k, n], Distribution::Uniform(-1.0, 1.0), device);
        let product = || {
            let c = a.clone().matmul(b.clone());
            // Reading one value waits for the product on lazy backends.
            let _ = c.slice([0..1, 0..1]).into_data();
        };
        product();
        let flops = 2.0 * (m * k * n) as f64;
        // Repetitions per round from one timed product.
        let start = Instant::now();
        product();
        let once = start.elapsed().as_secs_f64().max(1e-7);
        const ROUNDS: usize = 7;
        let reps = ((seconds_per_size / ROUNDS as f64 / once).ceil() as usize).max(1);
        let mut rates: Vec<f64> = (0..ROUNDS)
            .map(|_| {
                let start = Instant::now();
                for _ in 0..reps {
                    product();
                }
                flops * reps as f64 / start.elapsed().as_secs_f64().max(1e-9) / 1e9
            })
            .collect();
        rates.sort_by(f64::total_cmp);
        out.push(GemmRate { m, k, n, gflops: rates[ROUNDS / 2] });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmaac_core::EnvConfig;

    /// The count by hand for the paper's MAAC at batch 1024 on 5 UAVs
    /// (84-float observations): actor 84*128 + 128*128 + 128*7 = 28 032
    /// multiply-adds, critic 84*128 + 91*128 + 3*128^2 + 2*5*128 +
    /// 2*128^2 + 128*7 = 106 496 per row; 5 * 1024 rows * (4 * 28 032 + 5
    /// * 106 496) multiply-adds, twice that in FLOPs: 6.60 GFLOP.
    #[test]
    fn the_paper_maac_update_counts_as_by_hand() {
        let layout = ObsLayout::new(EnvConfig::default().resolved_radar_slots());
        assert_eq!(layout.len(), 84);
        let h = MaacHyper::maac();
        assert_eq!(h.actor.macs(&layout), 28_032);
        assert_eq!(critic_macs_per_row(&h, 84, 5), 106_496);
        let flops = maac_update_flops(&h, &layout, 5, 1024);
        assert_eq!(flops, 2.0 * 5.0 * 1024.0 * (4.0 * 28_032.0 + 5.0 * 106_496.0));
        // F-MAAC adds the DV products: shared is cheaper than one per agent.
        let f = MaacHyper::fmaac();
        let unshared = critic_macs_per_row(&f, 84, 5);
        let shared = critic_macs_per_row(&MaacHyper { shared: true, ..f }, 84, 5);
        assert_eq!(unshared - 106_496, 5 * 128 * 128 + 128 * 128);
        assert_eq!(shared - 106_496, 2 * 128 * 128 + 5 * 128);
    }

    /// The micro-benchmark reports a positive, finite rate for each size.
    #[test]
    fn gemm_rates_measure_every_size() {
        let rates = gemm_rates(&Device::flex(), &[[8, 16, 4], [32, 32, 32]], 0.01).unwrap();
        assert_eq!(rates.len(), 2);
        assert_eq!((rates[0].m, rates[0].k, rates[0].n), (8, 16, 4));
        assert!(rates.iter().all(|r| r.gflops.is_finite() && r.gflops > 0.0), "{rates:?}");
    }
}
