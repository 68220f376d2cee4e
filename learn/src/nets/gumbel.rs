//! The hard straight-through Gumbel-softmax of MADDPG and DDPG with
//! discrete actions (Jang et al., 2017; the PyTorch MADDPG port).
//!
//! Forward it gives the one-hot of `argmax(logits + g)`, a sample of the
//! categorical policy `softmax(logits)` (the Gumbel-max trick); backward it
//! passes the gradient of `softmax((logits + g) / T)`, so the critic's
//! gradient reaches the actor through an action that is still one-hot.
//! Because the forward sample is exactly a categorical sample, rollouts
//! explore with core's `ActMode::Sample` and need no Gumbel noise of their
//! own.

use burn::tensor::activation::softmax;
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::EnvRng;

/// Standard Gumbel noise, `-ln(-ln u)` with u uniform in (0, 1), of the
/// given shape, drawn from `rng` (the port adds 1e-20 inside both logs;
/// so do we).
pub fn gumbel_noise<const D: usize>(shape: [usize; D], rng: &mut EnvRng, device: &Device) -> Tensor<D> {
    const EPS: f64 = 1e-20;
    let len = shape.iter().product();
    let v: Vec<f32> = (0..len).map(|_| -(-((rng.unit() as f64) + EPS).ln() + EPS).ln() as f32).collect();
    Tensor::from_data(TensorData::new(v, shape), device)
}

/// One-hot rows of the largest entry along the last dimension (first one
/// on ties), as a constant (no gradient).
pub fn one_hot_argmax<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let dims = x.dims();
    let width = dims[D - 1];
    let device = x.device();
    let values = x.inner().into_data().try_to_vec::<f32>().unwrap_or_default();
    let mut hot = vec![0.0f32; values.len()];
    for (row, out) in values.chunks_exact(width.max(1)).zip(hot.chunks_exact_mut(width.max(1))) {
        let best = row.iter().enumerate().fold(0, |b, (k, &v)| if v > row[b] { k } else { b });
        out[best] = 1.0;
    }
    Tensor::from_data(TensorData::new(hot, dims), &device)
}

/// Hard straight-through Gumbel-softmax over the last dimension: the value
/// of `one_hot(argmax(logits + noise))` with the gradient of
/// `softmax((logits + noise) / temperature)`.
pub fn gumbel_softmax_hard<const D: usize>(logits: Tensor<D>, noise: Tensor<D>, temperature: f64) -> Tensor<D> {
    let soft = softmax((logits + noise).div_scalar(temperature), D - 1);
    let hard = one_hot_argmax(soft.clone().detach());
    hard - soft.clone().detach() + soft
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.inner().into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn forward_is_the_one_hot_of_the_noisy_argmax() {
        let device = Device::flex();
        let logits = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 1.0, 2.0, 3.0, 0.0, 0.0], [2, 3]), &device);
        let noise = Tensor::<2>::from_data(TensorData::new(vec![5.0f32, 0.0, 0.0, 0.0, 0.0, 0.5], [2, 3]), &device);
        // Row 0: 5, 1, 2 -> action 0; row 1: 3, 0, 0.5 -> action 0.
        assert_eq!(values(gumbel_softmax_hard(logits.clone(), noise, 1.0)), vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let zero = Tensor::<2>::zeros([2, 3], &device);
        assert_eq!(values(gumbel_softmax_hard(logits, zero, 1.0)), vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn gradient_is_the_soft_samples_gradient() {
        let device = Device::flex().autodiff();
        let raw = vec![0.3f32, -1.0, 2.0, 0.5];
        let noise = vec![0.1f32, 0.7, -0.2, 0.0];
        let weights = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -2.0, 0.5, 3.0], [1, 4]), &device);
        let grad_of = |hard: bool| {
            let logits = Tensor::<2>::from_data(TensorData::new(raw.clone(), [1, 4]), &device).require_grad();
            let g = Tensor::<2>::from_data(TensorData::new(noise.clone(), [1, 4]), &device);
            let y = if hard {
                gumbel_softmax_hard(logits.clone(), g, 0.5)
            } else {
                softmax((logits.clone() + g).div_scalar(0.5), 1)
            };
            let grads = (y * weights.clone()).sum().backward();
            logits.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap()
        };
        let (hard, soft) = (grad_of(true), grad_of(false));
        assert!(hard.iter().any(|g| g.abs() > 1e-3), "the gradient must not vanish: {hard:?}");
        for (h, s) in hard.iter().zip(&soft) {
            assert!((h - s).abs() < 1e-6, "{hard:?} vs {soft:?}");
        }
    }

    #[test]
    fn gumbel_max_samples_follow_the_softmax() {
        // argmax(logits + g) is a sample of softmax(logits): check the
        // frequencies of 20 000 draws against the probabilities.
        let device = Device::flex();
        let mut rng = EnvRng::new(3);
        let logits = [1.0f32, 0.0, -1.0];
        let z: f32 = logits.iter().map(|l| l.exp()).sum();
        let rows = 20_000;
        let l = Tensor::<2>::from_data(TensorData::new(logits.repeat(rows), [rows, 3]), &device);
        let hot = values(one_hot_argmax(l + gumbel_noise([rows, 3], &mut rng, &device)));
        for (k, lk) in logits.iter().enumerate() {
            let freq = hot.chunks_exact(3).filter(|r| r[k] == 1.0).count() as f32 / rows as f32;
            assert!((freq - lk.exp() / z).abs() < 0.015, "action {k}: {freq} vs {}", lk.exp() / z);
        }
    }
}
