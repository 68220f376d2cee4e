//! Gradient surgery between `backward` and the optimiser step: scaling the
//! gradients of some parameters (MAAC's 1/N on the critic's shared parts)
//! and clipping a module's total gradient norm, as PyTorch's
//! `clip_grad_norm_` does. burn's own clipping works per tensor, which is
//! not what the reference code does.

use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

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
}
