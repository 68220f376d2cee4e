//! Target networks: θ' ← (1 - τ) θ' + τ θ after every update.
//!
//! burn 0.22 has no helper for this, so a visitor collects the online
//! parameters in module order and a mapper blends them into the target,
//! which has the same structure. Targets stay detached from any graph.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;

/// Flattened float parameters of a module, in visiting order.
struct Collect(Vec<Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        // Off the graph: targets are plain modules, the online ones train.
        let t = param.val().inner();
        let n = t.dims().iter().product::<usize>();
        self.0.push(t.reshape([n]));
    }
}

/// Blends collected online parameters into a target, in the same order.
struct Blend {
    online: std::vec::IntoIter<Tensor<1>>,
    tau: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(online) = self.online.next() else { return param };
        let tau = self.tau;
        param.map(|target| {
            let dims = target.dims();
            (target.mul_scalar(1.0 - tau) + online.reshape(dims).mul_scalar(tau)).detach()
        })
    }
}

/// The soft (Polyak) update of `target` toward `online`, two modules of the
/// same structure: every float parameter becomes `(1 - tau) target + tau
/// online`.
pub fn soft_update<M: Module>(target: M, online: &M, tau: f64) -> M {
    let mut collect = Collect(Vec::new());
    online.visit(&mut collect);
    target.map(&mut Blend { online: collect.0.into_iter(), tau })
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::tensor::Device;

    fn values(l: &burn::nn::Linear) -> (Vec<f32>, Vec<f32>) {
        let w = l.weight.val().into_data().try_to_vec::<f32>().unwrap();
        let b = l.bias.as_ref().unwrap().val().into_data().try_to_vec::<f32>().unwrap();
        (w, b)
    }

    #[test]
    fn each_parameter_moves_tau_of_the_way() {
        let device = Device::flex();
        device.seed(1);
        let online = LinearConfig::new(3, 2).init(&device);
        let target = LinearConfig::new(3, 2).init(&device);
        let ((ow, ob), (tw, tb)) = (values(&online), values(&target));
        let updated = soft_update(target, &online, 0.25);
        let (uw, ub) = values(&updated);
        for ((u, t), o) in uw.iter().chain(&ub).zip(tw.iter().chain(&tb)).zip(ow.iter().chain(&ob)) {
            assert!((u - (0.75 * t + 0.25 * o)).abs() < 1e-6, "{u} vs {t} and {o}");
        }
        // tau = 1 copies, tau = 0 keeps.
        assert_eq!(values(&soft_update(updated.clone(), &online, 1.0)), (ow, ob));
        assert_eq!(values(&soft_update(updated, &online, 0.0)), (uw, ub));
    }
}
