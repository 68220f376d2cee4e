//! Gradient surgery between `backward` and the optimiser step: scaling the
//! gradients of some parameters (MAAC's 1/N on the critic's shared parts)
//! and clipping a module's total gradient norm, as PyTorch's
//! `clip_grad_norm_` does. burn's own clipping works per tensor, which is
//! not what the reference code does.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};

/// The ids of every float parameter of a module.
pub fn param_ids<M: Module>(module: &M) -> Vec<ParamId> {
    struct Ids(Vec<ParamId>);
    impl ModuleVisitor for Ids {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push(param.id);
        }
    }
    let mut ids = Ids(Vec::new());
    module.visit(&mut ids);
    ids.0
}

/// Multiplies the gradients of the parameters `of` visits by `factor`.
pub fn scale<M: Module>(grads: &mut GradientsParams, of: &M, factor: f64) {
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        factor: f64,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                self.grads.register(param.id, g.mul_scalar(self.factor));
            }
        }
    }
    of.visit(&mut Scale { grads, factor });
}

/// The L2 norm of all of `module`'s gradients together.
pub fn total_norm<M: Module>(grads: &GradientsParams, module: &M) -> f64 {
    struct Norm<'a> {
        grads: &'a GradientsParams,
        squares: f64,
    }
    impl ModuleVisitor for Norm<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                self.squares += g.square().sum().into_scalar::<f32>() as f64;
            }
        }
    }
    let mut norm = Norm { grads, squares: 0.0 };
    module.visit(&mut norm);
    norm.squares.sqrt()
}

/// Scales `module`'s gradients down so their total norm is at most
/// `max_norm` (PyTorch's `clip_grad_norm_`, with its 1e-6 guard); returns
/// the norm before clipping.
pub fn clip_total_norm<M: Module>(grads: &mut GradientsParams, module: &M, max_norm: f64) -> f64 {
    let norm = total_norm(grads, module);
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        scale(grads, module, coef);
    }
    norm
}

/// [`clip_total_norm`] for a module of `agents` networks stacked along
/// dim 0 of every parameter (an [`super::actor::ActorBank`]): each agent's
/// slices together are clipped at `max_norm`, as if each were its own
/// module. Returns each agent's norm before clipping.
pub fn clip_per_agent<M: Module>(grads: &mut GradientsParams, module: &M, agents: usize, max_norm: f64) -> Vec<f64> {
    struct Squares<'a> {
        grads: &'a GradientsParams,
        agents: usize,
        total: Vec<f64>,
    }
    impl ModuleVisitor for Squares<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                let n = g.dims().iter().product::<usize>();
                let per = g.square().reshape([self.agents, n / self.agents.max(1)]).sum_dim(1);
                let v = per.into_data().try_to_vec::<f32>().unwrap_or_default();
                for (t, x) in self.total.iter_mut().zip(v) {
                    *t += x as f64;
                }
            }
        }
    }
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        coef: Tensor<1>,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                let mut shape = [1usize; D];
                shape[0] = self.coef.dims()[0];
                self.grads.register(param.id, g * self.coef.clone().reshape(shape));
            }
        }
    }
    let mut sq = Squares { grads, agents, total: vec![0.0; agents] };
    module.visit(&mut sq);
    let norms: Vec<f64> = sq.total.iter().map(|s| s.sqrt()).collect();
    let coef: Vec<f32> = norms.iter().map(|n| (max_norm / (n + 1e-6)).min(1.0) as f32).collect();
    if coef.iter().any(|&c| c < 1.0) {
        let device = module.devices().first().cloned().unwrap_or_else(Device::flex).inner();
        let coef = Tensor::<1>::from_data(TensorData::new(coef, [agents]), &device);
        module.visit(&mut Scale { grads, coef });
    }
    norms
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn clipping_uses_the_norm_of_all_parameters_together() {
        let device = Device::flex().autodiff();
        device.seed(2);
        let layer = LinearConfig::new(2, 1).init(&device);
        // loss = sum(W x + b) with x = (3, 4): dW = (3, 4), db = 1, total
        // norm sqrt(26); per-tensor clipping would have left db alone.
        let x = Tensor::<2>::from_data(TensorData::new(vec![3.0f32, 4.0], [1, 2]), &device);
        let mut grads = GradientsParams::from_grads(layer.forward(x).sum().backward(), &layer);
        let before = clip_total_norm(&mut grads, &layer, 1.0);
        assert!((before - 26f64.sqrt()).abs() < 1e-5, "{before}");
        assert!((total_norm(&grads, &layer) - 1.0).abs() < 1e-5);
        let db = grads.get::<1>(layer.bias.as_ref().unwrap().id).unwrap().into_data().try_to_vec::<f32>().unwrap();
        assert!((db[0] as f64 - 1.0 / 26f64.sqrt()).abs() < 1e-5, "{db:?}");
        // Under the limit nothing changes; scaling multiplies.
        assert!((clip_total_norm(&mut grads, &layer, 5.0) - 1.0).abs() < 1e-5);
        scale(&mut grads, &layer, 0.5);
        assert!((total_norm(&grads, &layer) - 0.5).abs() < 1e-5);
        assert_eq!(param_ids(&layer).len(), 2);
    }

    #[test]
    fn each_agent_is_clipped_on_its_own() {
        use crate::nets::agent_linear::AgentLinear;
        let device = Device::flex().autodiff();
        let bank = AgentLinear::init(2, 2, 1, 2, true, &device);
        // Agent 0 sees x = (3, 4), agent 1 x = (0.1, 0): loss = sum of outputs.
        let x = Tensor::<3>::from_data(TensorData::new(vec![3.0f32, 4.0, 0.1, 0.0], [2, 1, 2]), &device);
        let mut grads = GradientsParams::from_grads(bank.forward(x).sum().backward(), &bank);
        let norms = clip_per_agent(&mut grads, &bank, 2, 2.0);
        // Agent 0: dW = (3, 4), db = 1, norm sqrt 26; agent 1: sqrt(1.01).
        assert!((norms[0] - 26f64.sqrt()).abs() < 1e-5 && (norms[1] - 1.01f64.sqrt()).abs() < 1e-5, "{norms:?}");
        let after = clip_per_agent(&mut grads, &bank, 2, 10.0);
        assert!((after[0] - 2.0).abs() < 1e-5, "agent 0 clipped to 2: {after:?}");
        assert!((after[1] - 1.01f64.sqrt()).abs() < 1e-5, "agent 1 under the limit, untouched: {after:?}");
    }
}
