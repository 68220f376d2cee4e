//! The entropy weight alpha of soft actor-critic, learned toward a target
//! entropy instead of fixed (discrete SAC, Christodoulou 2019): with
//! `J(alpha) = alpha (H(pi) - H_target)`, gradient descent lowers alpha
//! while the policies are more random than the target and raises it when
//! they are less, so exploration cannot collapse to a deterministic policy
//! before the critic knows better. It is learned as `log alpha`, which
//! keeps alpha positive.

use burn::module::{Module, Param};
use burn::tensor::{Device, Tensor, TensorData};

/// `log alpha` as a one-element parameter.
#[derive(Module, Debug)]
pub struct Temperature {
    log_alpha: Param<Tensor<1>>,
}

impl Temperature {
    /// A temperature starting at `alpha` (> 0).
    pub fn new(alpha: f64, device: &Device) -> Self {
        let v = TensorData::new(vec![alpha.ln() as f32], [1]);
        Self { log_alpha: Param::from_tensor(Tensor::from_data(v, device)) }
    }

    /// The current alpha.
    pub fn alpha(&self) -> f64 {
        (self.log_alpha.val().inner().into_scalar::<f32>() as f64).exp()
    }

    /// `J = alpha (H - target)` for the batch's mean entropy `entropy`;
    /// its gradient reaches only `log alpha`.
    pub fn loss(&self, entropy: f64, target: f64) -> Tensor<1> {
        self.log_alpha.val().exp().mul_scalar(entropy - target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::optim::{AdamConfig, GradientsParams};

    /// Steps toward the target from both sides: too much entropy lowers
    /// alpha, too little raises it.
    #[test]
    fn alpha_falls_above_the_target_entropy_and_rises_below() {
        let device = Device::flex().autodiff();
        for (entropy, falls) in [(1.5, true), (0.2, false)] {
            let mut t = Temperature::new(0.01, &device);
            assert!((t.alpha() - 0.01).abs() < 1e-6);
            let mut optim = AdamConfig::new().init();
            for _ in 0..10 {
                let g = GradientsParams::from_grads(t.loss(entropy, 0.8).backward(), &t);
                t = optim.step(0.01, t, g);
            }
            // Adam's first steps are lr-sized in log alpha: 10 x 0.01.
            let moved = t.alpha().ln() - 0.01f64.ln();
            assert!(if falls { moved < -0.09 } else { moved > 0.09 }, "entropy {entropy}: log alpha moved {moved}");
        }
    }
}
