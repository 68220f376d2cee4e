//! The decentralised actors on burn, all agents' at once, and their export
//! to the plain-Rust actors of `fmaac-core` that policy files hold.
//!
//! Agent i's actor is slice i of every layer of an [`ActorBank`]: each
//! layer is an [`AgentLinear`] over agent-major activations `[agents,
//! batch, .]`, so the N actors run as one batched product per layer
//! instead of N small ones. They stay independent networks: no weight is
//! shared and each agent's loss reaches only its own slice. A bank of one
//! actor is shared instead: it drives every agent's rows (parameter
//! sharing), and every agent's loss reaches it. Weights keep
//! the `[inputs, outputs]` layout of the policy file, so export is a copy.

use anyhow::{Context, Result, anyhow, bail};
use burn::module::{Module, Param};
use burn::tensor::activation::{leaky_relu, relu};
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::ObsLayout;
use fmaac_core::nn::{self as core_nn, Activation, ActorArch};

use super::agent_linear::AgentLinear;

/// Slope of the leaky ReLU (MAAC, F-MAAC).
const LEAKY_SLOPE: f64 = 0.01;

fn activate(x: Tensor<3>, a: Activation) -> Tensor<3> {
    match a {
        Activation::LeakyRelu => leaky_relu(x, LEAKY_SLOPE),
        Activation::Relu => relu(x),
    }
}

/// Every agent's actor: observations in, 7 logits per row out.
#[derive(Module, Debug)]
pub struct ActorBank {
    /// The layers, in [`ActorArch::layers`] order.
    layers: Vec<AgentLinear>,
    #[module(skip)]
    arch: ActorArch,
    #[module(skip)]
    layout: ObsLayout,
    #[module(skip)]
    agents: usize,
}

impl ActorBank {
    /// `agents` freshly initialised actors (uniform in `±1/sqrt(inputs)`,
    /// burn's and PyTorch's default).
    pub fn init(arch: ActorArch, layout: ObsLayout, agents: usize, device: &Device) -> Self {
        let layers = arch
            .layers(&layout)
            .iter()
            .map(|s| AgentLinear::init(agents, s.in_dim, s.out_dim, s.in_dim, true, device))
            .collect();
        Self { layers, arch, layout, agents }
    }

    /// Burn actors holding the weights of plain-Rust ones (a policy file's),
    /// on `device`: the inverse of [`ActorBank::to_core`], for runs that
    /// start from trained actors instead of a fresh initialisation.
    pub fn from_core(actors: &[core_nn::Actor], device: &Device) -> Result<Self> {
        let first = actors.first().ok_or_else(|| anyhow!("no actors to load"))?;
        let (arch, layout) = (first.arch().clone(), *first.layout());
        if let Some(i) = actors.iter().position(|a| a.arch() != &arch || a.layout() != &layout) {
            bail!("actor {i} has another architecture or observation layout than actor 0");
        }
        let n = actors.len();
        let layers = (0..first.layers().len())
            .map(|k| {
                let (in_dim, out_dim) = (first.layers()[k].in_dim, first.layers()[k].out_dim);
                let (mut w, mut b) = (Vec::with_capacity(n * in_dim * out_dim), Vec::with_capacity(n * out_dim));
                for a in actors {
                    w.extend_from_slice(&a.layers()[k].weight);
                    b.extend_from_slice(&a.layers()[k].bias);
                }
                let param = |v: Vec<f32>, shape: [usize; 3]| {
                    Param::from_tensor(Tensor::<3>::from_data(TensorData::new(v, shape), device))
                };
                AgentLinear { weight: param(w, [n, in_dim, out_dim]), bias: Some(param(b, [n, 1, out_dim])) }
            })
            .collect();
        Ok(Self { layers, arch, layout, agents: n })
    }

    /// How many actors.
    pub fn agents(&self) -> usize {
        self.agents
    }

    /// Their architecture.
    pub fn arch(&self) -> &ActorArch {
        &self.arch
    }

    /// The observation layout they read.
    pub fn layout(&self) -> &ObsLayout {
        &self.layout
    }

    /// Logits of every agent for its observations.
    ///
    /// # Shapes
    /// - `obs`: `[agents, batch, layout.len()]`
    /// - output: `[agents, batch, 7]`
    pub fn forward(&self, obs: Tensor<3>) -> Tensor<3> {
        match self.arch.clone() {
            ActorArch::Mlp { activation, .. } => {
                let (last, hidden) = self.layers.split_last().expect("an MLP actor has an output layer");
                let mut x = obs;
                for l in hidden {
                    x = activate(l.forward(x), activation);
                }
                last.forward(x)
            }
            ActorArch::Fusion { activation, .. } => {
                let [ray, ins, radar, fc, out] = &self.layers[..] else {
                    unreachable!("a fusion actor has five layers")
                };
                let span = |s: fmaac_core::sensors::Span| obs.clone().narrow(2, s.start, s.len);
                // Sensor encoders SNE_1..3, concatenated, then FC_1, FC_2 (eq. 15).
                let fused = Tensor::cat(
                    vec![
                        ray.forward(span(self.layout.raycast)),
                        ins.forward(span(self.layout.ins)),
                        radar.forward(span(self.layout.radar)),
                    ],
                    2,
                );
                out.forward(activate(fc.forward(activate(fused, activation)), activation))
            }
        }
    }

    /// The actors in plain Rust, one per agent, for a policy file.
    pub fn to_core(&self) -> Result<Vec<core_nn::Actor>> {
        let values = |t: Tensor<3>| t.inner().into_data().try_to_vec::<f32>().map_err(|e| anyhow!("{e:?}"));
        let mut per_layer = Vec::with_capacity(self.layers.len());
        for l in &self.layers {
            let [n, in_dim, out_dim] = l.weight.val().dims();
            let w = values(l.weight.val())?;
            let b = match &l.bias {
                Some(b) => values(b.val())?,
                None => vec![0.0; n * out_dim],
            };
            per_layer.push((in_dim, out_dim, w, b));
        }
        (0..self.agents)
            .map(|i| {
                let layers = per_layer
                    .iter()
                    .map(|(in_dim, out_dim, w, b)| core_nn::Linear {
                        in_dim: *in_dim,
                        out_dim: *out_dim,
                        weight: w[i * in_dim * out_dim..(i + 1) * in_dim * out_dim].to_vec(),
                        bias: b[i * out_dim..(i + 1) * out_dim].to_vec(),
                    })
                    .collect();
                core_nn::Actor::new(self.arch.clone(), self.layout, layers)
                    .map_err(|l| anyhow!("layer {} does not fit", l.name))
                    .with_context(|| format!("exporting actor {i}"))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmaac_core::{Action, Env, EnvConfig, EnvRng};

    /// Observations from a real episode, agent-major: `[agents, steps, len]`.
    fn observations(agents: usize, steps: usize) -> (Vec<f32>, ObsLayout) {
        let mut env = Env::new(EnvConfig { num_agents: agents, ..EnvConfig::default() }).unwrap();
        let mut rng = EnvRng::new(2);
        let len = env.layout().len();
        let mut rows = vec![0.0; agents * steps * len];
        let mut acts = vec![Action::Hover; agents];
        for t in 0..steps {
            acts.iter_mut().for_each(|a| *a = Action::ALL[rng.below(7)]);
            env.step(&acts).unwrap();
            for (u, o) in env.observations().chunks_exact(len).enumerate() {
                rows[(u * steps + t) * len..(u * steps + t + 1) * len].copy_from_slice(o);
            }
        }
        (rows, *env.layout())
    }

    #[test]
    fn exported_actors_give_the_same_logits_as_burn() {
        let device = Device::flex();
        device.seed(5);
        let (agents, steps) = (5, 20);
        for arch in [ActorArch::fusion(), ActorArch::maac()] {
            let (rows, layout) = observations(agents, steps);
            let bank = ActorBank::init(arch.clone(), layout, agents, &device);
            let obs = Tensor::<3>::from_data(TensorData::new(rows.clone(), [agents, steps, layout.len()]), &device);
            let burn_logits = bank.forward(obs).into_data().try_to_vec::<f32>().unwrap();
            let core = bank.to_core().unwrap();
            assert_eq!(core.len(), agents);
            let mut scratch = core_nn::ActorScratch::default();
            let mut out = [0.0; 7];
            let mut worst = 0.0f32;
            for (r, row) in rows.chunks_exact(layout.len()).enumerate() {
                core[r / steps].logits(row, &mut out, &mut scratch);
                for (a, b) in out.iter().zip(&burn_logits[r * 7..r * 7 + 7]) {
                    worst = worst.max((a - b).abs());
                }
            }
            assert!(worst <= 1e-5, "{arch:?}: largest logit difference {worst}");
            // Each agent has its own weights.
            assert_ne!(core[0], core[1]);
            // Loading the exported actors back gives the same networks.
            assert_eq!(ActorBank::from_core(&core, &device).unwrap().to_core().unwrap(), core);
        }
    }
}
