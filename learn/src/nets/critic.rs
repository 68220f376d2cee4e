//! MAAC's attention critic, with F-MAAC's optional dissimilarity layer.
//!
//! Per agent i: a state encoder SE_i(o_i) and a state-action encoder
//! SAE_i(o_i, a_i). Shared by all agents, per head: key K and value V of
//! the others' SAE_j, query Q of SE_i; agent i attends over j != i. Q head
//! per agent: [SE_i, x_i (, DV_i)] -> 128 -> one Q per action of agent i,
//! so its own action is not an input (the baseline needs every action).

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::leaky_relu;
use burn::tensor::{Device, Tensor};
use fmaac_core::Action;

use super::agent_linear::AgentLinear;
use super::attention::attend_to_others;
use super::dissimilarity::dissimilarity_weights;

const SLOPE: f64 = 0.01;

/// Which encodings F-MAAC's dissimilarity layer compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Dissimilarity {
    /// No DV layer: MAAC.
    Off,
    /// Eq. 16 as written: cosines of the leaky-ReLU outputs SE_j, which
    /// almost never point apart, so the weights are almost always zero.
    Paper,
    /// The same weights from SE_j before its activation, which do point
    /// apart (the values fed to DV stay the activated SE_j).
    PreActivation,
}

/// The critic's sizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CriticShape {
    /// Agents.
    pub agents: usize,
    /// Floats per observation.
    pub obs_dim: usize,
    /// Encoder width (paper: 128).
    pub hidden: usize,
    /// Attention heads (paper: 4); each is `hidden / heads` wide.
    pub heads: usize,
    /// F-MAAC's dissimilarity layer DV, and what it compares.
    pub dissimilarity: Dissimilarity,
    /// Parameter sharing: one SE, SAE, DV and Q head for every agent
    /// instead of one each (the heads' K, Q, V are shared anyway).
    pub shared: bool,
}

/// What one forward pass of the critic gives.
#[derive(Clone, Debug)]
pub struct CriticOut {
    /// Q for each action of each agent, `[agents, batch, 7]`.
    pub q: Tensor<3>,
    /// The attention scores before masking, `[batch * heads, agents,
    /// agents]` (for the regulariser).
    pub logits: Tensor<3>,
    /// The attention weights, same shape.
    pub weights: Tensor<3>,
    /// The dissimilarity weights d_ij, `[batch, agents, agents]`, when the
    /// layer is on.
    pub dissimilarity: Option<Tensor<3>>,
}

/// The attention critic.
///
/// Per-agent layers are [`AgentLinear`]s over agent-major activations
/// `[agents, batch, .]`; the heads' keys, queries and values are each one
/// `128 -> heads x 32` layer, split into heads afterwards (the same
/// function as one small layer per head). Layers whose input the paper
/// writes as a concatenation hold one weight block per part instead, which
/// is the same product without the copy: SAE_i = o_i W_o + onehot(a_i) W_a
/// + b, and the Q head's hidden layer = SE_i W_se + x_i W_x (+ DV_i W_dv)
/// + b.
#[derive(Module, Debug)]
pub struct AttentionCritic {
    state_encoder: AgentLinear,
    sae_obs: AgentLinear,
    sae_action: AgentLinear,
    keys: Linear,
    queries: Linear,
    values: Linear,
    dv: Option<AgentLinear>,
    hidden_se: AgentLinear,
    hidden_x: AgentLinear,
    hidden_dv: Option<AgentLinear>,
    q_out: AgentLinear,
    #[module(skip)]
    shape: CriticShape,
}

impl AttentionCritic {
    /// A freshly initialised critic (every layer uniform in ±1/sqrt(fan
    /// in), fan in counted over the whole concatenated input).
    pub fn init(shape: CriticShape, device: &Device) -> Self {
        let (n, h, o) = (shape.agents, shape.hidden, shape.obs_dim);
        // Agents with their own per-agent layers: all, or one shared.
        let own = if shape.shared { 1 } else { n };
        let bare = |i, o| LinearConfig::new(i, o).with_bias(false).init(device);
        let with_dv = shape.dissimilarity != Dissimilarity::Off;
        let head_in = if with_dv { 3 * h } else { 2 * h };
        let sae_in = o + Action::COUNT;
        let others = n.saturating_sub(1).max(1) * h;
        Self {
            state_encoder: AgentLinear::init(own, o, h, o, true, device),
            sae_obs: AgentLinear::init(own, o, h, sae_in, true, device),
            sae_action: AgentLinear::init(own, Action::COUNT, h, sae_in, false, device),
            keys: bare(h, h),
            queries: bare(h, h),
            values: LinearConfig::new(h, h).init(device),
            // One input block per agent j; agent i's own block always sees
            // d_ii = 0, so DV_i is eq. 16's Linear over the others exactly.
            dv: with_dv.then(|| AgentLinear::init(own, n * h, h, others, true, device)),
            hidden_se: AgentLinear::init(own, h, h, head_in, true, device),
            hidden_x: AgentLinear::init(own, h, h, head_in, false, device),
            hidden_dv: with_dv.then(|| AgentLinear::init(own, h, h, head_in, false, device)),
            q_out: AgentLinear::init(own, h, Action::COUNT, h, true, device),
            shape,
        }
    }

    /// The parts every agent's loss reaches (keys, queries, values and, as
    /// in the reference, the state-action encoders), whose gradients MAAC
    /// scales by 1/N.
    pub fn shared_parts(&self) -> (&Linear, &Linear, &Linear, &AgentLinear, &AgentLinear) {
        (&self.keys, &self.queries, &self.values, &self.sae_obs, &self.sae_action)
    }

    /// The sizes this critic was built with.
    pub fn shape(&self) -> CriticShape {
        self.shape
    }

    /// Q values of every agent for every one of its actions.
    ///
    /// # Shapes
    /// - `obs`: `[agents, batch, obs_dim]`, `actions`: `[agents, batch, 7]`
    ///   (one-hot)
    /// - `q`: `[agents, batch, 7]`
    pub fn forward(&self, obs: Tensor<3>, actions: Tensor<3>) -> CriticOut {
        let [n, b, _] = obs.dims();
        let (h, heads) = (self.shape.hidden, self.shape.heads);
        let d = h / heads;
        let pre = self.state_encoder.forward(obs.clone());
        let se = leaky_relu(pre.clone(), SLOPE);
        let sae = leaky_relu(self.sae_obs.forward(obs) + self.sae_action.forward(actions), SLOPE);
        // [agents, batch, heads x d] -> [batch, heads, agents, d], as a
        // strided view: the attention's matmuls read it without a copy.
        let split = |t: Tensor<3>| t.reshape([n, b, heads, d]).permute([1, 2, 0, 3]);
        let att = attend_to_others(
            split(self.queries.forward(se.clone())),
            split(self.keys.forward(sae.clone())),
            split(leaky_relu(self.values.forward(sae), SLOPE)),
        );
        let x = att.values.permute([2, 0, 1, 3]).reshape([n, b, h]);
        let mut hidden = self.hidden_se.forward(se.clone()) + self.hidden_x.forward(x);
        let dissimilarity = match self.shape.dissimilarity {
            Dissimilarity::Off => None,
            Dissimilarity::Paper => Some(dissimilarity_weights(se.clone().swap_dims(0, 1))),
            Dissimilarity::PreActivation => Some(dissimilarity_weights(pre.swap_dims(0, 1))),
        };
        if let (Some(w), Some(dv), Some(hidden_dv)) = (&dissimilarity, &self.dv, &self.hidden_dv) {
            hidden = hidden + hidden_dv.forward(dissimilarity_values(dv, w.clone(), se));
        }
        let q = self.q_out.forward(leaky_relu(hidden, SLOPE));
        let rows = |t: Tensor<4>| t.reshape([b * heads, n, n]);
        CriticOut { q, logits: rows(att.logits), weights: rows(att.weights), dissimilarity }
    }
}

/// F-MAAC's DV layer (eq. 16) for every agent i at once: `DV_i =
/// Linear_i(concat_j d_ij SE_j)`. The concatenations, `[i, batch, j x h]`,
/// are one broadcast product, and each agent's Linear reads its own in one
/// matmul (`dv` holds one `[j x h, h]` block per agent).
///
/// # Shapes
/// - `weights`: the d_ij, `[batch, agents, agents]`
/// - `se`: the SE_j, `[agents, batch, h]`
/// - output: `[agents, batch, h]`
fn dissimilarity_values(dv: &AgentLinear, weights: Tensor<3>, se: Tensor<3>) -> Tensor<3> {
    let [n, b, h] = se.dims();
    if dv.agents() == 1 && n > 1 {
        return shared_dissimilarity_values(dv, weights, se);
    }
    let dij = weights.permute([1, 0, 2]).reshape([n, b, n, 1]);
    let se_j = se.swap_dims(0, 1).reshape([1, b, n, h]);
    dv.forward((dij * se_j).reshape([n, b, n * h]))
}

/// [`dissimilarity_values`] when every agent shares one DV layer: its j-th
/// input block W_j then multiplies SE_j for every agent i alike, so
/// `DV_i = sum_j d_ij (SE_j W_j) + b` makes the N products SE_j W_j once
/// and mixes them by the d_ij: N times fewer multiplications than the
/// concatenations, and no `[i, batch, j x h]` tensor. The same function;
/// the floating-point sums run in another order.
fn shared_dissimilarity_values(dv: &AgentLinear, weights: Tensor<3>, se: Tensor<3>) -> Tensor<3> {
    let [n, _, h] = se.dims();
    let per_block = se.matmul(dv.weight.val().reshape([n, h, h]));
    let mixed = weights.matmul(per_block.swap_dims(0, 1)).swap_dims(0, 1);
    match &dv.bias {
        Some(bias) => mixed + bias.val(),
        None => mixed,
    }
}

/// MAAC's attention regulariser: per agent i and head, the mean square of
/// the scores over the other agents, summed over agents and heads (the
/// reference adds one such term per agent). `logits` as in [`CriticOut`]:
/// the scores after the 1/sqrt(d) scaling, so this is 1/d of the
/// reference's term, which squares the unscaled scores (docs/training.md);
/// scaled by the caller.
pub fn attention_regulariser(logits: Tensor<3>, batch: usize) -> Tensor<1> {
    let [_, n, _] = logits.dims();
    let others = super::pair_matrix(n, 0.0, 1.0, &logits.device());
    (logits.square() * others).sum().div_scalar((batch * n.saturating_sub(1).max(1)) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Distribution, TensorData};

    /// One-hot actions `[agents, batch, 7]`, agent i taking `acts[i]`.
    fn one_hot(batch: usize, acts: &[usize], device: &Device) -> Tensor<3> {
        let v: Vec<f32> =
            acts.iter().flat_map(|&a| (0..batch * 7).map(move |k| if k % 7 == a { 1.0 } else { 0.0 })).collect();
        Tensor::from_data(TensorData::new(v, [acts.len(), batch, 7]), device)
    }

    fn agent_q(out: &CriticOut, i: usize) -> Vec<f32> {
        out.q.clone().narrow(0, i, 1).into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn q_of_an_agent_ignores_its_own_action_but_not_the_others() {
        let device = Device::flex();
        device.seed(8);
        for dissimilarity in [Dissimilarity::Off, Dissimilarity::Paper, Dissimilarity::PreActivation] {
            let shape = CriticShape { agents: 3, obs_dim: 10, hidden: 16, heads: 4, dissimilarity, shared: false };
            let critic = AttentionCritic::init(shape, &device);
            let obs = Tensor::<3>::random([3, 5, 10], Distribution::Default, &device);
            let out = critic.forward(obs.clone(), one_hot(5, &[0, 1, 2], &device));
            assert_eq!(out.q.dims(), [3, 5, 7]);
            assert_eq!(out.weights.dims(), [5 * 4, 3, 3]);
            let mine = critic.forward(obs.clone(), one_hot(5, &[6, 1, 2], &device));
            let theirs = critic.forward(obs, one_hot(5, &[0, 4, 2], &device));
            assert_eq!(agent_q(&out, 0), agent_q(&mine, 0), "agent 0's own action is not an input of Q_0");
            let moved = agent_q(&out, 0).iter().zip(&agent_q(&theirs, 0)).any(|(a, b)| (a - b).abs() > 1e-7);
            assert!(moved, "agent 1's action reaches Q_0");
            assert_eq!(out.dissimilarity.is_some(), dissimilarity != Dissimilarity::Off);
        }
    }

    /// The batched DV layer against eq. 16 written out for each agent:
    /// the concatenation of d_ij SE_j over j, then agent i's Linear (its
    /// own, or the one all share).
    #[test]
    fn dv_is_each_agents_linear_over_its_weighted_concatenation() {
        for own in [3, 1] {
            dv_matches_eq_16(own);
        }
    }

    fn dv_matches_eq_16(own: usize) {
        let device = Device::flex();
        device.seed(4);
        let (n, b, h) = (3, 4, 5);
        let dv = AgentLinear::init(own, n * h, h, n * h, true, &device);
        let w = Tensor::<3>::random([b, n, n], Distribution::Uniform(0.0, 1.0), &device);
        let se = Tensor::<3>::random([n, b, h], Distribution::Normal(0.0, 1.0), &device);
        let got = dissimilarity_values(&dv, w.clone(), se.clone()).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(got.len(), n * b * h);
        for i in 0..n {
            let parts: Vec<Tensor<2>> = (0..n)
                .map(|j| {
                    let dij = w.clone().narrow(1, i, 1).narrow(2, j, 1).reshape([b, 1]);
                    se.clone().narrow(0, j, 1).reshape([b, h]) * dij
                })
                .collect();
            let layer = i.min(own - 1);
            let weight = dv.weight.val().narrow(0, layer, 1).reshape([n * h, h]);
            let bias = dv.bias.as_ref().unwrap().val().narrow(0, layer, 1).reshape([1, h]);
            let want = (Tensor::cat(parts, 1).matmul(weight) + bias).into_data().try_to_vec::<f32>().unwrap();
            for (k, want) in want.iter().enumerate() {
                let got = got[i * b * h + k];
                assert!((got - want).abs() < 1e-5, "{own} layers, agent {i}, element {k}: {got} vs {want}");
            }
        }
    }

    /// With shared parameters the critic treats agents alike: swapping two
    /// agents' observations and actions swaps their Q values (the DV layer
    /// reads the others by position, so it is left out here).
    #[test]
    fn a_shared_critic_is_the_same_function_for_every_agent() {
        let device = Device::flex();
        device.seed(3);
        let shape =
            CriticShape { agents: 3, obs_dim: 6, hidden: 8, heads: 2, dissimilarity: Dissimilarity::Off, shared: true };
        let critic = AttentionCritic::init(shape, &device);
        assert_eq!(critic.state_encoder.agents(), 1);
        let obs = Tensor::<3>::random([3, 4, 6], Distribution::Default, &device);
        let q = critic.forward(obs.clone(), one_hot(4, &[0, 1, 2], &device)).q;
        let swap = |t: Tensor<3>| {
            Tensor::cat(vec![t.clone().narrow(0, 1, 1), t.clone().narrow(0, 0, 1), t.narrow(0, 2, 1)], 0)
        };
        let swapped = critic.forward(swap(obs), one_hot(4, &[1, 0, 2], &device)).q;
        let (a, b) =
            (swap(q).into_data().try_to_vec::<f32>().unwrap(), swapped.into_data().try_to_vec::<f32>().unwrap());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn the_regulariser_skips_each_agents_score_for_itself() {
        let device = Device::flex();
        // Batch 1, 2 heads, 2 agents: off-diagonal scores 1 and 3, diagonal 100.
        let l = Tensor::<3>::from_data(
            TensorData::new(vec![100.0f32, 1.0, 3.0, 100.0, 100.0, 1.0, 3.0, 100.0], [2, 2, 2]),
            &device,
        );
        // Agent 0: mean(1^2) = 1; agent 1: mean(3^2) = 9; two heads alike.
        let r = attention_regulariser(l, 1).into_scalar::<f32>();
        assert!((r - 20.0).abs() < 1e-5, "{r}");
    }

    #[test]
    fn only_the_pre_activation_variant_carries_dissimilarity() {
        use crate::nets::dissimilarity::nonzero_fraction;
        let device = Device::flex();
        device.seed(9);
        let fraction = |mode| {
            let shape =
                CriticShape { agents: 5, obs_dim: 84, hidden: 128, heads: 4, dissimilarity: mode, shared: false };
            let critic = AttentionCritic::init(shape, &device);
            let obs = Tensor::<3>::random([5, 16, 84], Distribution::Normal(0.0, 1.0), &device);
            nonzero_fraction(critic.forward(obs, one_hot(16, &[0, 1, 2, 3, 4], &device)).dissimilarity.unwrap())
        };
        assert_eq!(fraction(Dissimilarity::Paper), 0.0);
        assert!(fraction(Dissimilarity::PreActivation) > 0.2);
    }
}
