//! The learners' networks on burn. Library code takes a `&Device`; only
//! `main` picks one.

pub mod actor;
pub mod advantage;
pub mod agent_linear;
pub mod attention;
pub mod critic;
pub mod dissimilarity;
pub mod grads;
pub mod gumbel;
pub mod mlp_critic;
pub mod snapshot;
pub mod soft_update;
pub mod temperature;

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::Action;

/// A `[1, n, n]` agent-pair matrix: `on_self` where i = j, `on_others`
/// elsewhere, broadcast over the batch by the attention and dissimilarity
/// layers.
pub(crate) fn pair_matrix(n: usize, on_self: f32, on_others: f32, device: &Device) -> Tensor<3> {
    let v: Vec<f32> = (0..n * n).map(|k| if k / n == k % n { on_self } else { on_others }).collect();
    Tensor::<2>::from_data(TensorData::new(v, [n, n]), device).unsqueeze::<3>()
}

/// Agent-major `[agents, batch, dim]` tensor from an agent-major buffer.
pub(crate) fn agent_major(data: &[f32], agents: usize, batch: usize, dim: usize, device: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(data[..agents * batch * dim].to_vec(), [agents, batch, dim]), device)
}

/// One-hot rows `[agents, batch, 7]` of agent-major action indices.
pub(crate) fn one_hot(actions: &[u8], agents: usize, device: &Device) -> Tensor<3> {
    let mut v = vec![0.0f32; actions.len() * Action::COUNT];
    for (row, &a) in v.chunks_exact_mut(Action::COUNT).zip(actions) {
        row[a as usize] = 1.0;
    }
    Tensor::from_data(TensorData::new(v, [agents, actions.len() / agents.max(1), Action::COUNT]), device)
}

/// The values of a tensor of any rank, off the graph.
pub(crate) fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.inner().into_data().try_to_vec::<f32>().unwrap_or_default()
}

/// Seeds `device`'s random generator and runs `init` (the draws of fresh
/// parameters) under one lock: burn's CPU backend keeps one generator per
/// process, so two runs initialising at once (`train --seeds --jobs`, or
/// tests side by side) would interleave their draws, and neither run would
/// be reproducible from its seed.
///
/// burn's own layers (`LinearConfig::init`) draw lazily, at their first
/// use, which would be after the lock is gone; every parameter is drawn
/// here instead, in the order `Module::valid` (the learners' first use,
/// making the target networks) visits them, so a run alone in its process
/// draws exactly what it drew before.
pub fn seeded<M: Module>(device: &burn::tensor::Device, seed: u64, init: impl FnOnce() -> M) -> M {
    static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = INIT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    device.seed(seed);
    let module = init();
    module.visit(&mut DrawNow);
    module
}

/// Draws every lazy parameter it visits.
struct DrawNow;

impl ModuleVisitor for DrawNow {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        param.base();
    }
}

#[cfg(test)]
mod tests {
    use burn::nn::LinearConfig;
    use burn::tensor::Device;

    use super::to_vec;

    /// A burn layer made under `seeded` keeps its seed's draws even when
    /// another run reseeds the generator before the layer is first used.
    #[test]
    fn seeded_draws_lazy_layers_before_letting_go() {
        let device = Device::flex();
        let linear = || LinearConfig::new(4, 3).init(&device);
        let alone = to_vec(super::seeded(&device, 3, linear).weight.val());
        let raced = super::seeded(&device, 3, linear);
        device.seed(99);
        let _other_run = linear().weight.val();
        assert!(raced.weight.is_initialized());
        assert_eq!(to_vec(raced.weight.val()), alone);
    }
}
