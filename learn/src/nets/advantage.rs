//! MAAC's counterfactual baseline: `b_i = sum_a pi_i(a) Q_i(o, a)`, and the
//! advantage of the chosen action, `A_i = Q_i(o, a_i) - b_i`.

use burn::tensor::Tensor;

/// The advantage of the chosen actions, over the last dimension.
///
/// # Shapes
/// - `q`: `[.., actions]`, Q_i for every action of agent i
/// - `probs`: `[.., actions]`, pi_i(a | o_i)
/// - `chosen`: `[.., actions]`, one-hot of the sampled action
/// - output: `[.., 1]`
pub fn advantage<const D: usize>(q: Tensor<D>, probs: Tensor<D>, chosen: Tensor<D>) -> Tensor<D> {
    let baseline = (q.clone() * probs).sum_dim(D - 1);
    (q * chosen).sum_dim(D - 1) - baseline
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn advantage_is_chosen_q_minus_its_expectation() {
        let device = Device::flex();
        let t = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [2, 3]), &device);
        let q = t(vec![1.0, 2.0, 4.0, 0.0, -3.0, 3.0]);
        let probs = t(vec![0.5, 0.25, 0.25, 0.0, 0.5, 0.5]);
        let chosen = t(vec![0.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
        // Row 0: b = 0.5 + 0.5 + 1 = 2, A = 4 - 2. Row 1: b = 0, A = -3.
        let a = advantage(q, probs, chosen).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(a, vec![2.0, -3.0]);
    }
}
