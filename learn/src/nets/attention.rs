//! The attention of MAAC's critic: each agent i attends over the other
//! agents j != i, `w_ij = softmax_j(q_i . k_j / sqrt(d))`, `x_i = sum_j
//! w_ij v_j`. The critic runs all its heads in one call and concatenates
//! their outputs.

use burn::tensor::Tensor;
use burn::tensor::activation::softmax;

/// Added to an agent's score for itself, so its weight is zero.
const MASKED: f32 = -1e9;

/// What the attention produced.
#[derive(Clone, Debug)]
pub struct Attended<const D: usize> {
    /// The attended values x_i, `[.., agents, value_dim]`.
    pub values: Tensor<D>,
    /// The weights w_ij, zero on the diagonal, `[.., agents, agents]`.
    pub weights: Tensor<D>,
    /// The scaled scores q_i . k_j / sqrt(d) before masking, for the
    /// attention regulariser, `[.., agents, agents]`.
    pub logits: Tensor<D>,
}

/// Attention over the other agents, for every leading index at once (the
/// critic passes `[batch, heads, agents, d]`: all heads in one call).
///
/// # Shapes
/// - `queries`, `keys`: `[.., agents, d]`
/// - `values`: `[.., agents, value_dim]`
///
/// The inputs may be strided views (the critic's heads are a permuted
/// view of its `[agents, batch, heads x d]` activations): burn's flex
/// matmul reads them in place, where a reshape would copy them first.
///
/// With a single agent there is no one to attend to: `values` comes back
/// as zeros.
pub fn attend_to_others<const D: usize>(queries: Tensor<D>, keys: Tensor<D>, values: Tensor<D>) -> Attended<D> {
    let dims = queries.dims();
    let (n, d) = (dims[D - 2], dims[D - 1]);
    let device = queries.device();
    let logits = queries.matmul(keys.swap_dims(D - 2, D - 1)).div_scalar((d as f64).sqrt());
    let mask = super::pair_matrix(n, MASKED, 0.0, &device).unsqueeze::<D>();
    let mut weights = softmax(logits.clone() + mask, D - 1);
    if n < 2 {
        weights = weights.zeros_like();
    }
    Attended { values: weights.clone().matmul(values), weights, logits }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn tensor(v: Vec<f32>, shape: [usize; 3], device: &Device) -> Tensor<3> {
        Tensor::from_data(TensorData::new(v, shape), device)
    }

    #[test]
    fn weights_follow_the_scaled_dot_products_and_skip_self() {
        let device = Device::flex();
        // 3 agents, d = 2: q_0 = (1, 0), keys k_1 = (2, 0), k_2 = (0, 0).
        let q = tensor(vec![1.0, 0.0, 0.0, 1.0, 1.0, 1.0], [1, 3, 2], &device);
        let k = tensor(vec![5.0, 5.0, 2.0, 0.0, 0.0, 0.0], [1, 3, 2], &device);
        let v = tensor(vec![100.0, 1.0, 2.0], [1, 3, 1], &device);
        let out = attend_to_others(q, k, v);
        let w = out.weights.into_data().try_to_vec::<f32>().unwrap();
        // Agent 0: scores 2/sqrt 2 and 0 for agents 1 and 2.
        let e = (2.0f64 / 2f64.sqrt()).exp();
        let (w01, w02) = (e / (e + 1.0), 1.0 / (e + 1.0));
        assert_eq!(w[0], 0.0, "no weight on itself");
        assert!((w[1] as f64 - w01).abs() < 1e-6 && (w[2] as f64 - w02).abs() < 1e-6, "{w:?}");
        // Agent 1: q = (0, 1) meets k_0 = (5, 5) and k_2 = (0, 0).
        let e = (5.0f64 / 2f64.sqrt()).exp();
        assert!((w[3] as f64 - e / (e + 1.0)).abs() < 1e-6 && w[4] == 0.0, "{w:?}");
        for row in w.chunks(3) {
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
        // x_0 = w01 * v_1 + w02 * v_2: agent 0's own value (100) plays no part.
        let x = out.values.into_data().try_to_vec::<f32>().unwrap();
        assert!((x[0] as f64 - (w01 * 1.0 + w02 * 2.0)).abs() < 1e-5, "{x:?}");
        let logits = out.logits.into_data().try_to_vec::<f32>().unwrap();
        assert!((logits[0] as f64 - 5.0 / 2f64.sqrt()).abs() < 1e-5, "unmasked scores for the regulariser");
    }

    #[test]
    fn a_lone_agent_attends_to_nothing() {
        let device = Device::flex();
        let one = tensor(vec![1.0, 2.0], [1, 1, 2], &device);
        let out = attend_to_others(one.clone(), one.clone(), one);
        assert_eq!(out.values.into_data().try_to_vec::<f32>().unwrap(), vec![0.0, 0.0]);
    }
}
