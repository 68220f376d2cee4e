//! The learners' networks on burn. Library code takes a `&Device`; only
//! `main` picks one.

pub mod actor;
pub mod advantage;
pub mod agent_linear;
pub mod attention;
pub mod critic;
pub mod dissimilarity;
pub mod grads;
pub mod snapshot;
pub mod soft_update;

use burn::tensor::{Device, Tensor, TensorData};

/// A `[1, n, n]` agent-pair matrix: `on_self` where i = j, `on_others`
/// elsewhere, broadcast over the batch by the attention and dissimilarity
/// layers.
pub(crate) fn pair_matrix(n: usize, on_self: f32, on_others: f32, device: &Device) -> Tensor<3> {
    let v: Vec<f32> = (0..n * n).map(|k| if k / n == k % n { on_self } else { on_others }).collect();
    Tensor::<2>::from_data(TensorData::new(v, [n, n]), device).unsqueeze::<3>()
}
