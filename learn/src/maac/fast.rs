//! The critic half of a MAAC / F-MAAC update on the fast path
//! ([`crate::nets::fast::critic`]): targets, the critic's loss, its
//! gradients and the baseline's Q values, for a shared critic. The
//! optimiser step, the actors and the targets' soft updates stay burn's,
//! so checkpoints and every other part of the update are the reference's.

use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::{Action, EnvRng};

use super::{CriticHalf, Maac, actor_forward, critic_optimiser_step, sample_rows};
use crate::learner::ActorCritic;
use crate::nets::fast::critic::{self as fc, Activations, Scratch, Shape, Weights};
use crate::nets::fast::gemm::Threads;
use crate::nets::{one_hot, to_vec};
use crate::profile::{Phase, Span, time};
use crate::replay::Batch;

const A: usize = Action::COUNT;

/// The fast path's buffers, kept between updates.
pub(super) struct FastCritic {
    shape: Shape,
    /// The current critic's parameters, copied in at each use.
    weights: Weights,
    /// The target critic's.
    target_weights: Weights,
    current: Activations,
    target: Activations,
    baseline: Activations,
    scratch: Scratch,
    grads: Weights,
    dq: Vec<f32>,
}

impl FastCritic {
    pub fn new(shape: Shape) -> Self {
        Self {
            shape,
            weights: Weights::default(),
            target_weights: Weights::default(),
            current: Activations::default(),
            target: Activations::default(),
            baseline: Activations::default(),
            scratch: Scratch::default(),
            grads: Weights::default(),
            dq: Vec::new(),
        }
    }
}

/// The mean entropy of attention rows `[.., agents]` (zeros skipped).
fn attention_entropy(weights: &[f32], n: usize) -> f64 {
    let rows = weights.len() / n.max(1);
    let total: f64 = weights
        .iter()
        .filter(|&&p| p > 0.0)
        .map(|&p| {
            let p = p as f64;
            -p * p.ln()
        })
        .sum();
    total / rows.max(1) as f64
}

/// The share of non-zero off-diagonal dissimilarity weights.
fn nonzero_fraction(d: &[f32], n: usize) -> f64 {
    let pairs = (d.len() / (n * n).max(1) * n * n.saturating_sub(1)).max(1);
    d.iter().filter(|&&x| x > 0.0).count() as f64 / pairs as f64
}

impl Maac {
    /// The critic half of [`Maac::update`] on the fast path (see the
    /// module docs); the same steps as the reference half.
    pub(super) fn fast_critic_half(&mut self, batch: &Batch, rng: &mut EnvRng, alpha: f64) -> CriticHalf {
        let (n, b, d) = (self.agents, batch.size, self.obs_dim);
        let plain: Device = self.device.clone().inner();
        let Some(fast) = self.fast.as_mut() else { unreachable!("fast_critic_half without the fast path") };
        let (obs, next_obs, taken) = (&batch.obs[..n * b * d], &batch.next_obs[..n * b * d], &batch.actions[..n * b]);
        self.nets.critic.fast_weights(&mut fast.weights);
        self.nets.target_critic.fast_weights(&mut fast.target_weights);
        let FastCritic { shape, weights, target_weights, current, target, baseline, scratch, grads, dq } = fast;

        // Targets y_i beside the critic's forward pass, as in the reference.
        let target_actors = &self.nets.target_actors;
        let targets = || {
            let _targets = Span::new(Phase::Targets);
            let next = crate::nets::agent_major(next_obs, n, b, d, &plain);
            let (next_actions, next_log_pi) = sample_rows(&to_vec(log_softmax(target_actors.forward(next), 2)), rng);
            fc::forward(shape, target_weights, next_obs, &next_actions, target, Threads::One);
            let y: Vec<f32> = (0..n * b)
                .map(|k| {
                    let (r, discount) = (batch.rewards[k] as f64, batch.discounts[k] as f64);
                    let next_q = target.q[k * A + next_actions[k] as usize] as f64;
                    (r + discount * next_q - alpha * next_log_pi[k] as f64) as f32
                })
                .collect();
            let mean = y.iter().map(|&v| v as f64).sum::<f64>() / y.len().max(1) as f64;
            (y, mean)
        };
        let forward = || time(Phase::CriticForward, || fc::forward(shape, weights, obs, taken, current, Threads::One));
        let ((y, target_mean), ()) = crate::par::join(targets, forward);

        // The loss: sum over agents of each agent's MSE, and the attention
        // regulariser; dq is its gradient at Q.
        let _loss = Span::new(Phase::CriticBackward);
        dq.clear();
        dq.resize(n * b * A, 0.0);
        let (mut squares, mut q_sum) = (0.0f64, 0.0f64);
        for (k, (&a, &y)) in taken.iter().zip(&y).enumerate() {
            let q = current.q[k * A + a as usize];
            let e = q - y;
            squares += (e as f64) * (e as f64);
            q_sum += q as f64;
            dq[k * A + a as usize] = 2.0 * e / b as f32;
        }
        let off_diagonal: f64 = current
            .logits
            .chunks_exact(n * n)
            .map(|m| (0..n * n).filter(|k| k / n != k % n).map(|k| (m[k] as f64).powi(2)).sum::<f64>())
            .sum();
        let reg = self.hyper.attention_reg;
        let critic_loss = squares / b as f64 + reg * off_diagonal / (b * (n - 1)) as f64;
        drop(_loss);

        // Its backward pass and step beside the actors' forward pass.
        let ActorCritic { actors, critic, target_critic, critic_optim, .. } = &mut self.nets;
        let hyper = &self.hyper;
        let critic_step = || {
            let g = time(Phase::CriticBackward, || {
                fc::backward(shape, weights, obs, taken, current, dq, reg as f32, scratch, grads, Threads::One);
                critic.fast_gradients(grads, &plain)
            });
            critic_optimiser_step(critic, target_critic, critic_optim, hyper, n, g)
        };
        let (critic_grad_norm, actor) =
            crate::par::join(critic_step, || actor_forward(actors, obs, n, b, d, &plain, rng));

        // The baseline's Q of the re-sampled actions, from the updated critic.
        let _baseline = Span::new(Phase::Baseline);
        self.nets.critic.fast_weights(weights);
        fc::forward(shape, weights, obs, &actor.sampled_indices, baseline, Threads::Pool);
        let judged_q = Tensor::<3>::from_data(TensorData::new(baseline.q.clone(), [n, b, A]), &plain);
        let dissimilarity_nonzero =
            (!baseline.dissimilarity.is_empty()).then(|| nonzero_fraction(&baseline.dissimilarity, n));
        CriticHalf {
            critic_loss,
            q_mean: q_sum / (n * b) as f64,
            target_mean,
            critic_grad_norm,
            sampled: one_hot(&actor.sampled_indices, n, &plain),
            actor,
            judged_q,
            attention_entropy: attention_entropy(&baseline.weights, n),
            dissimilarity_nonzero,
        }
    }
}
