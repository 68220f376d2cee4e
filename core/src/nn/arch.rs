//! Actor architectures, as declared in a policy file.

use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use crate::action::Action;
use crate::sensors::ObsLayout;

/// The hidden-layer nonlinearity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Leaky ReLU with slope 0.01 (MAAC, F-MAAC).
    LeakyRelu,
    /// ReLU (MADDPG, DDPG).
    Relu,
}

impl Activation {
    /// Applies the nonlinearity in place.
    #[inline]
    pub fn apply(self, x: &mut [f32]) {
        match self {
            Self::LeakyRelu => x.iter_mut().for_each(|v| *v = if *v < 0.0 { *v * 0.01 } else { *v }),
            Self::Relu => x.iter_mut().for_each(|v| *v = v.max(0.0)),
        }
    }
}

/// The shape of an actor network.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ActorArch {
    /// obs -> hidden[0] -> hidden[1] -> ... -> 7 logits (MAAC: [128, 128]).
    Mlp {
        /// Hidden layer widths.
        hidden: Vec<usize>,
        /// Hidden nonlinearity.
        activation: Activation,
    },
    /// The F-MAAC sensor-fusion actor (paper Fig. 5, eq. 15): one encoder
    /// per sensor slice, concatenated, then `hidden`, then 7 logits.
    Fusion {
        /// Ray-cast encoder width (paper: 128).
        raycast: usize,
        /// INS encoder width (paper: 64).
        ins: usize,
        /// RADAR encoder width (paper: 128).
        radar: usize,
        /// Width after fusion (paper: 128).
        hidden: usize,
        /// Nonlinearity after fusion and after `hidden`.
        activation: Activation,
    },
}

/// One layer's tensor name and shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LayerShape {
    /// Name within an actor (`fc1`, `ray`, `out`, ...).
    pub name: String,
    /// Inputs.
    pub in_dim: usize,
    /// Outputs.
    pub out_dim: usize,
}

fn layer(name: &str, in_dim: usize, out_dim: usize) -> LayerShape {
    LayerShape { name: name.into(), in_dim, out_dim }
}

impl ActorArch {
    /// The paper's MAAC actor: 128 -> 128, leaky ReLU.
    pub fn maac() -> Self {
        Self::Mlp { hidden: vec![128, 128], activation: Activation::LeakyRelu }
    }

    /// The paper's F-MAAC fusion actor: ray 128, INS 64, RADAR 128, then 128.
    pub fn fusion() -> Self {
        Self::Fusion { raycast: 128, ins: 64, radar: 128, hidden: 128, activation: Activation::LeakyRelu }
    }

    /// The layers, in order, for observations laid out as `layout`.
    pub fn layers(&self, layout: &ObsLayout) -> Vec<LayerShape> {
        match self {
            Self::Mlp { hidden, .. } => {
                let mut v = Vec::new();
                let mut prev = layout.len();
                for (k, &h) in hidden.iter().enumerate() {
                    v.push(layer(&alloc::format!("fc{}", k + 1), prev, h));
                    prev = h;
                }
                v.push(layer("out", prev, Action::COUNT));
                v
            }
            Self::Fusion { raycast, ins, radar, hidden, .. } => vec![
                layer("ray", layout.raycast.len, *raycast),
                layer("ins", layout.ins.len, *ins),
                layer("radar", layout.radar.len, *radar),
                layer("fc", raycast + ins + radar, *hidden),
                layer("out", *hidden, Action::COUNT),
            ],
        }
    }

    /// Multiply-adds of one forward pass (for benchmarks).
    pub fn macs(&self, layout: &ObsLayout) -> usize {
        self.layers(layout).iter().map(|l| l.in_dim * l.out_dim).sum()
    }
}
