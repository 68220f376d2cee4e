//! The decentralised actors on burn, and their export to the plain-Rust
//! actors of `fmaac-core` that policy files hold.
//!
//! Weights keep burn's `Linear` layout, `[inputs, outputs]`, which is the
//! policy file's, so export is a copy.

use anyhow::{Context, Result, anyhow};
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{leaky_relu, relu};
use burn::tensor::{Device, Tensor};
use fmaac_core::ObsLayout;
use fmaac_core::nn::{self as core_nn, Activation, ActorArch};

/// Slope of the leaky ReLU (MAAC, F-MAAC).
const LEAKY_SLOPE: f64 = 0.01;

fn activate(x: Tensor<2>, a: Activation) -> Tensor<2> {
    match a {
        Activation::LeakyRelu => leaky_relu(x, LEAKY_SLOPE),
        Activation::Relu => relu(x),
    }
}

/// An actor: observation rows in, 7 logits per row out.
#[derive(Module, Debug)]
pub struct ActorNet {
    /// The layers, in [`ActorArch::layers`] order.
    layers: Vec<Linear>,
    #[module(skip)]
    arch: ActorArch,
    #[module(skip)]
    layout: ObsLayout,
}

impl ActorNet {
    /// A freshly initialised actor (burn's default: uniform in
    /// `±1/sqrt(inputs)`).
    pub fn init(arch: ActorArch, layout: ObsLayout, device: &Device) -> Self {
        let layers = arch.layers(&layout).iter().map(|s| LinearConfig::new(s.in_dim, s.out_dim).init(device)).collect();
        Self { layers, arch, layout }
    }

    /// Logits for a batch of observations.
    ///
    /// # Shapes
    /// - `obs`: `[batch, layout.len()]`
    /// - output: `[batch, 7]`
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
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
                let span = |s: fmaac_core::sensors::Span| obs.clone().narrow(1, s.start, s.len);
                // Sensor encoders SNE_1..3, concatenated, then FC_1, FC_2 (eq. 15).
                let fused = Tensor::cat(
                    vec![
                        ray.forward(span(self.layout.raycast)),
                        ins.forward(span(self.layout.ins)),
                        radar.forward(span(self.layout.radar)),
                    ],
                    1,
                );
                out.forward(activate(fc.forward(activate(fused, activation)), activation))
            }
        }
    }

    /// The same actor in plain Rust, for a policy file.
    pub fn to_core(&self) -> Result<core_nn::Actor> {
        let layers = self
            .layers
            .iter()
            .map(|l| {
                let w = l.weight.val();
                let [in_dim, out_dim] = w.dims();
                let weight = w.to_data().try_to_vec::<f32>().map_err(|e| anyhow!("{e:?}"))?;
                let bias = match &l.bias {
                    Some(b) => b.val().to_data().try_to_vec::<f32>().map_err(|e| anyhow!("{e:?}"))?,
                    None => vec![0.0; out_dim],
                };
                Ok(core_nn::Linear { in_dim, out_dim, weight, bias })
            })
            .collect::<Result<Vec<_>>>()?;
        core_nn::Actor::new(self.arch.clone(), self.layout, layers)
            .map_err(|l| anyhow!("layer {} does not fit", l.name))
            .context("exporting an actor")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;
    use fmaac_core::{Action, Env, EnvConfig, EnvRng};

    /// Observations from a real episode, as rows.
    fn observations(agents: usize, steps: usize) -> (Vec<f32>, ObsLayout) {
        let mut env = Env::new(EnvConfig { num_agents: agents, ..EnvConfig::default() }).unwrap();
        let mut rng = EnvRng::new(2);
        let mut rows = Vec::new();
        let mut acts = vec![Action::Hover; agents];
        for _ in 0..steps {
            acts.iter_mut().for_each(|a| *a = Action::ALL[rng.below(7)]);
            env.step(&acts).unwrap();
            rows.extend_from_slice(env.observations());
        }
        (rows, *env.layout())
    }

    #[test]
    fn exported_actors_give_the_same_logits_as_burn() {
        let device = Device::flex();
        device.seed(5);
        for arch in [ActorArch::fusion(), ActorArch::maac()] {
            let (rows, layout) = observations(5, 20);
            let n = rows.len() / layout.len();
            let net = ActorNet::init(arch.clone(), layout, &device);
            let obs = Tensor::<2>::from_data(TensorData::new(rows.clone(), [n, layout.len()]), &device);
            let burn_logits = net.forward(obs).to_data().try_to_vec::<f32>().unwrap();
            let core = net.to_core().unwrap();
            let mut scratch = core_nn::ActorScratch::default();
            let mut out = [0.0; 7];
            let mut worst = 0.0f32;
            for (r, row) in rows.chunks_exact(layout.len()).enumerate() {
                core.logits(row, &mut out, &mut scratch);
                for (a, b) in out.iter().zip(&burn_logits[r * 7..r * 7 + 7]) {
                    worst = worst.max((a - b).abs());
                }
            }
            assert!(worst <= 1e-5, "{arch:?}: largest logit difference {worst}");
        }
    }
}
