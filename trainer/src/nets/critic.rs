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

use super::attention::attend_to_others;
use super::dissimilarity::dissimilarity_weights;

const SLOPE: f64 = 0.01;

/// Which encodings F-MAAC's dissimilarity layer compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
}

/// What one forward pass of the critic gives.
#[derive(Clone, Debug)]
pub struct CriticOut {
    /// Per agent, Q for each of its actions, `[batch, 7]`.
    pub q: Vec<Tensor<2>>,
    /// Per head, the attention scores, `[batch, agents, agents]` (for the
    /// regulariser).
    pub logits: Vec<Tensor<3>>,
    /// Per head, the attention weights.
    pub weights: Vec<Tensor<3>>,
    /// The dissimilarity weights, when the layer is on.
    pub dissimilarity: Option<Tensor<3>>,
}

/// The attention critic.
#[derive(Module, Debug)]
pub struct AttentionCritic {
    state_encoders: Vec<Linear>,
    state_action_encoders: Vec<Linear>,
    keys: Vec<Linear>,
    queries: Vec<Linear>,
    values: Vec<Linear>,
    dv: Vec<Linear>,
    q_hidden: Vec<Linear>,
    q_out: Vec<Linear>,
    #[module(skip)]
    shape: CriticShape,
}

impl AttentionCritic {
    /// A freshly initialised critic.
    pub fn init(shape: CriticShape, device: &Device) -> Self {
        let (n, h, d) = (shape.agents, shape.hidden, shape.hidden / shape.heads.max(1));
        let lin = |i, o| LinearConfig::new(i, o).init(device);
        let bare = |i, o| LinearConfig::new(i, o).with_bias(false).init(device);
        let with_dv = shape.dissimilarity != Dissimilarity::Off;
        let head_in = if with_dv { 3 * h } else { 2 * h };
        Self {
            state_encoders: (0..n).map(|_| lin(shape.obs_dim, h)).collect(),
            state_action_encoders: (0..n).map(|_| lin(shape.obs_dim + Action::COUNT, h)).collect(),
            keys: (0..shape.heads).map(|_| bare(h, d)).collect(),
            queries: (0..shape.heads).map(|_| bare(h, d)).collect(),
            values: (0..shape.heads).map(|_| lin(h, d)).collect(),
            dv: if with_dv { (0..n).map(|_| lin(n.saturating_sub(1).max(1) * h, h)).collect() } else { vec![] },
            q_hidden: (0..n).map(|_| lin(head_in, h)).collect(),
            q_out: (0..n).map(|_| lin(h, Action::COUNT)).collect(),
            shape,
        }
    }

    /// Q values of every agent.
    ///
    /// # Shapes
    /// - `obs[i]`: `[batch, obs_dim]`, `actions[i]`: `[batch, 7]` (one-hot)
    /// - `q[i]`: `[batch, 7]`
    pub fn forward(&self, obs: &[Tensor<2>], actions: &[Tensor<2>]) -> CriticOut {
        let n = self.shape.agents;
        let pre: Vec<Tensor<2>> = self.state_encoders.iter().zip(obs).map(|(l, o)| l.forward(o.clone())).collect();
        let se: Vec<Tensor<2>> = pre.iter().map(|p| leaky_relu(p.clone(), SLOPE)).collect();
        let sae: Vec<Tensor<2>> = self
            .state_action_encoders
            .iter()
            .zip(obs.iter().zip(actions))
            .map(|(l, (o, a))| leaky_relu(l.forward(Tensor::cat(vec![o.clone(), a.clone()], 1)), SLOPE))
            .collect();
        let se_all: Tensor<3> = Tensor::stack(se.clone(), 1);
        let sae_all: Tensor<3> = Tensor::stack(sae, 1);
        let (mut heads, mut logits, mut weights) = (Vec::new(), Vec::new(), Vec::new());
        for ((k, q), v) in self.keys.iter().zip(&self.queries).zip(&self.values) {
            let out = attend_to_others(
                q.forward(se_all.clone()),
                k.forward(sae_all.clone()),
                leaky_relu(v.forward(sae_all.clone()), SLOPE),
            );
            heads.push(out.values);
            logits.push(out.logits);
            weights.push(out.weights);
        }
        let x: Tensor<3> = Tensor::cat(heads, 2);
        let dissimilarity = match self.shape.dissimilarity {
            Dissimilarity::Off => None,
            Dissimilarity::Paper => Some(dissimilarity_weights(se_all.clone())),
            Dissimilarity::PreActivation => Some(dissimilarity_weights(Tensor::stack(pre, 1))),
        };
        let q = (0..n)
            .map(|i| {
                let xi = x.clone().narrow(1, i, 1).squeeze_dim::<2>(1);
                let mut input = vec![se[i].clone(), xi];
                if let Some(d) = &dissimilarity {
                    // DV_i = Linear(concat over j != i of d_ij SE_j) (eq. 16).
                    let weighted: Vec<Tensor<2>> = (0..n)
                        .filter(|&j| j != i)
                        .map(|j| se[j].clone() * d.clone().narrow(1, i, 1).narrow(2, j, 1).squeeze_dim::<2>(1))
                        .collect();
                    let cat = if weighted.is_empty() { se[i].clone().zeros_like() } else { Tensor::cat(weighted, 1) };
                    input.push(self.dv[i].forward(cat));
                }
                self.q_out[i].forward(leaky_relu(self.q_hidden[i].forward(Tensor::cat(input, 1)), SLOPE))
            })
            .collect();
        CriticOut { q, logits, weights, dissimilarity }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Distribution, TensorData};

    fn one_hot(batch: usize, a: usize, device: &Device) -> Tensor<2> {
        let v: Vec<f32> = (0..batch * 7).map(|k| if k % 7 == a { 1.0 } else { 0.0 }).collect();
        Tensor::from_data(TensorData::new(v, [batch, 7]), device)
    }

    #[test]
    fn q_of_an_agent_ignores_its_own_action_but_not_the_others() {
        let device = Device::flex();
        device.seed(8);
        for dissimilarity in [Dissimilarity::Off, Dissimilarity::Paper, Dissimilarity::PreActivation] {
            let shape = CriticShape { agents: 3, obs_dim: 10, hidden: 16, heads: 4, dissimilarity };
            let critic = AttentionCritic::init(shape, &device);
            let obs: Vec<Tensor<2>> = (0..3).map(|_| Tensor::random([5, 10], Distribution::Default, &device)).collect();
            let base = vec![one_hot(5, 0, &device), one_hot(5, 1, &device), one_hot(5, 2, &device)];
            let out = critic.forward(&obs, &base);
            assert_eq!(out.q.len(), 3);
            assert_eq!(out.q[0].dims(), [5, 7]);
            assert_eq!((out.logits.len(), out.weights[0].dims()), (4, [5, 3, 3]));
            let q0 = out.q[0].clone().into_data().try_to_vec::<f32>().unwrap();
            let mine = critic.forward(&obs, &[one_hot(5, 6, &device), base[1].clone(), base[2].clone()]);
            let theirs = critic.forward(&obs, &[base[0].clone(), one_hot(5, 4, &device), base[2].clone()]);
            let same = mine.q[0].clone().into_data().try_to_vec::<f32>().unwrap();
            let other = theirs.q[0].clone().into_data().try_to_vec::<f32>().unwrap();
            assert_eq!(q0, same, "agent 0's own action is not an input of Q_0");
            assert!(q0.iter().zip(&other).any(|(a, b)| (a - b).abs() > 1e-7), "agent 1's action reaches Q_0");
            assert_eq!(out.dissimilarity.is_some(), dissimilarity != Dissimilarity::Off);
        }
    }

    #[test]
    fn only_the_pre_activation_variant_carries_dissimilarity() {
        use crate::nets::dissimilarity::nonzero_fraction;
        let device = Device::flex();
        device.seed(9);
        let fraction = |mode| {
            let shape = CriticShape { agents: 5, obs_dim: 84, hidden: 128, heads: 4, dissimilarity: mode };
            let critic = AttentionCritic::init(shape, &device);
            let obs: Vec<Tensor<2>> =
                (0..5).map(|_| Tensor::random([16, 84], Distribution::Normal(0.0, 1.0), &device)).collect();
            let acts: Vec<Tensor<2>> = (0..5).map(|a| one_hot(16, a, &device)).collect();
            nonzero_fraction(critic.forward(&obs, &acts).dissimilarity.unwrap())
        };
        assert_eq!(fraction(Dissimilarity::Paper), 0.0);
        assert!(fraction(Dissimilarity::PreActivation) > 0.2);
    }
}
