//! Generalised advantage estimation (Schulman et al. 2016) over one
//! rollout segment.
//!
//! Episodes here end by their time limit only, which is not a terminal
//! state, so every segment bootstraps: the last decision's successor value
//! is the value of the observation the segment stopped at, whether the
//! episode goes on or was cut off there (the "partial episode bootstrap"
//! of Pardo et al. 2018, which MAPPO also uses).

/// Advantages and returns for `steps` decisions of `lanes` independent
/// sequences (environment x UAV), stored step-major: index `t * lanes + l`.
///
/// - `rewards`, `values`: `[steps * lanes]`; `bootstrap`: `[lanes]`, the
///   value after the last decision.
/// - Returns `(advantages, returns)` with `returns = advantages + values`.
///
/// `delta_t = r_t + gamma V_{t+1} - V_t`, `A_t = delta_t + gamma lambda
/// A_{t+1}`, with `V_steps = bootstrap` and `A_steps = 0`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    bootstrap: &[f32],
    lanes: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let steps = rewards.len().checked_div(lanes).unwrap_or(0);
    let mut adv = vec![0.0f32; steps * lanes];
    for (l, &last) in bootstrap.iter().enumerate().take(lanes) {
        let (mut next_value, mut next_adv) = (last, 0.0f32);
        for t in (0..steps).rev() {
            let k = t * lanes + l;
            let delta = rewards[k] + gamma * next_value - values[k];
            next_adv = delta + gamma * lambda * next_adv;
            adv[k] = next_adv;
            next_value = values[k];
        }
    }
    let returns = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three steps of two lanes against the sums written out by hand.
    #[test]
    fn gae_matches_a_hand_computed_return() {
        let (gamma, lambda) = (0.9f32, 0.5f32);
        // Lane 0: rewards 1, 0, 2; values 0.5, 1, 1.5; bootstrap 2.
        // Lane 1: rewards -1, 3, 0; values 0, 0, 0; bootstrap 0.
        let rewards = [1.0, -1.0, 0.0, 3.0, 2.0, 0.0];
        let values = [0.5, 0.0, 1.0, 0.0, 1.5, 0.0];
        let (adv, ret) = gae(&rewards, &values, &[2.0, 0.0], 2, gamma, lambda);
        // Lane 0: deltas d2 = 2 + 0.9*2 - 1.5 = 2.3, d1 = 0 + 0.9*1.5 - 1 = 0.35,
        // d0 = 1 + 0.9*1 - 0.5 = 1.4; A2 = 2.3, A1 = 0.35 + 0.45*2.3 = 1.385,
        // A0 = 1.4 + 0.45*1.385 = 2.02325.
        let want0 = [2.02325, 1.385, 2.3];
        // Lane 1: values 0, so A_t = sum of (0.45)^k r_{t+k}: A2 = 0, A1 = 3, A0 = -1 + 1.35.
        let want1 = [0.35, 3.0, 0.0];
        for t in 0..3 {
            assert!((adv[2 * t] - want0[t]).abs() < 1e-5, "lane 0, t {t}: {}", adv[2 * t]);
            assert!((adv[2 * t + 1] - want1[t]).abs() < 1e-5, "lane 1, t {t}: {}", adv[2 * t + 1]);
            assert!((ret[2 * t] - (want0[t] + values[2 * t])).abs() < 1e-5);
        }
        // lambda = 1 is the discounted return to the bootstrap, minus V.
        let (adv, ret) = gae(&rewards, &values, &[2.0, 0.0], 2, gamma, 1.0);
        let mc = 1.0 + 0.9 * 0.0 + 0.81 * 2.0 + 0.729 * 2.0;
        assert!((ret[0] - mc).abs() < 1e-5 && (adv[0] - (mc - 0.5)).abs() < 1e-5, "{}", ret[0]);
    }
}
