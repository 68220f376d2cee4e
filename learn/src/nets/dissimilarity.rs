//! F-MAAC's dissimilarity weights (paper eq. 16): `d_ij = max(0,
//! -cos(e_i, e_j))` between agents' encodings, zero for j = i, so that the
//! critic's DV layer weighs the agents least like agent i most.
//!
//! Which encodings go in is the choice the spec asks to measure: the paper
//! (and the authors' code) uses the leaky-ReLU outputs SE_i, whose cosines
//! are almost never negative, so the weights are almost always zero and the
//! layer passes no signal; the variant uses encodings that can point apart
//! (before the activation). This function is the same for both.

use burn::tensor::Tensor;

/// Added to the norms, as in the paper.
const EPS: f64 = 1e-8;

/// Dissimilarity weights between every pair of agents.
///
/// # Shapes
/// - `encodings`: `[batch, agents, h]`
/// - output: `[batch, agents, agents]`, zero on the diagonal
pub fn dissimilarity_weights(encodings: Tensor<3>) -> Tensor<3> {
    let [_, n, _] = encodings.dims();
    let device = encodings.device();
    let norms = encodings.clone().powf_scalar(2.0).sum_dim(2).sqrt().add_scalar(EPS);
    let unit = encodings / norms;
    let cos = unit.clone().matmul(unit.swap_dims(1, 2));
    cos.neg().clamp_min(0.0) * super::pair_matrix(n, 0.0, 1.0, &device)
}

/// The fraction of non-zero off-diagonal weights, the figure the trainer
/// logs to show whether the layer carries signal.
pub fn nonzero_fraction(weights: Tensor<3>) -> f32 {
    let [b, n, _] = weights.dims();
    let pairs = (b * n * n.saturating_sub(1)).max(1);
    let nonzero = weights.greater_elem(0.0).int().sum().into_scalar::<i64>();
    nonzero as f32 / pairs as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn weights(v: Vec<f32>, shape: [usize; 3]) -> Vec<f32> {
        let device = Device::flex();
        dissimilarity_weights(Tensor::from_data(TensorData::new(v, shape), &device)).into_data().try_to_vec().unwrap()
    }

    #[test]
    fn opposite_agents_weigh_one_alike_ones_zero() {
        // Agent 0 (1, 0); agent 1 (-2, 0) opposite it; agent 2 (-1, 1) at 135
        // degrees from agent 0 but 45 from agent 1.
        let w = weights(vec![1.0, 0.0, -2.0, 0.0, -1.0, 1.0], [1, 3, 2]);
        let c135 = std::f32::consts::FRAC_1_SQRT_2;
        let want = [0.0, 1.0, c135, 1.0, 0.0, 0.0, c135, 0.0, 0.0];
        for (g, e) in w.iter().zip(want) {
            assert!((g - e).abs() < 1e-6, "{w:?}");
        }
    }

    #[test]
    fn the_literal_layer_is_all_zero_on_leaky_relu_outputs() {
        // Leaky-ReLU outputs are positive or tiny negatives: at the critic's
        // width of 128 two of them point apart only if their positive
        // entries never meet (odds about (3/4)^128), so eq. 16 as written
        // gives zeros.
        let device = Device::flex();
        device.seed(3);
        let raw = Tensor::<3>::random([4, 5, 128], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
        let se = burn::tensor::activation::leaky_relu(raw.clone(), 0.01);
        assert_eq!(nonzero_fraction(dissimilarity_weights(se)), 0.0);
        // The same encodings before the activation do point apart.
        let before = nonzero_fraction(dissimilarity_weights(raw));
        assert!(before > 0.2, "{before}");
    }
}
