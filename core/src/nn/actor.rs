//! One decentralised actor: observation in, 7 logits out.

use alloc::vec::Vec;

use super::{Activation, ActorArch, LayerShape, Linear};
use crate::action::Action;
use crate::sensors::ObsLayout;

/// A ready-to-run actor network.
#[derive(Clone, Debug, PartialEq)]
pub struct Actor {
    arch: ActorArch,
    layout: ObsLayout,
    layers: Vec<Linear>,
}

/// Reusable buffers for [`Actor::logits`].
#[derive(Clone, Debug, Default)]
pub struct ActorScratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Actor {
    /// Assembles an actor from its layers, which must match
    /// `arch.layers(layout)` in order and shape; otherwise the first layer
    /// that does not is returned as the error.
    pub fn new(arch: ActorArch, layout: ObsLayout, layers: Vec<Linear>) -> Result<Self, LayerShape> {
        let want = arch.layers(&layout);
        if want.len() != layers.len() {
            return Err(want.into_iter().nth(layers.len()).unwrap_or(LayerShape {
                name: "(extra layer)".into(),
                in_dim: 0,
                out_dim: 0,
            }));
        }
        for (w, l) in want.into_iter().zip(&layers) {
            let sound = l.weight.len() == l.in_dim * l.out_dim && l.bias.len() == l.out_dim;
            if !sound || (w.in_dim, w.out_dim) != (l.in_dim, l.out_dim) {
                return Err(w);
            }
        }
        Ok(Self { arch, layout, layers })
    }

    /// The architecture.
    pub fn arch(&self) -> &ActorArch {
        &self.arch
    }

    /// The observation layout it reads.
    pub fn layout(&self) -> &ObsLayout {
        &self.layout
    }

    /// The layers, in [`ActorArch::layers`] order.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// Writes the 7 action logits for one observation.
    pub fn logits(&self, obs: &[f32], out: &mut [f32], s: &mut ActorScratch) {
        let out = &mut out[..Action::COUNT];
        match &self.arch {
            ActorArch::Mlp { activation, .. } => {
                let Some((last, hidden)) = self.layers.split_last() else { return };
                s.a.clear();
                s.a.extend_from_slice(&obs[..self.layout.len()]);
                for l in hidden {
                    s.b.resize(l.out_dim, 0.0);
                    l.forward(&s.a, &mut s.b);
                    activation.apply(&mut s.b);
                    core::mem::swap(&mut s.a, &mut s.b);
                }
                last.forward(&s.a, out);
            }
            ActorArch::Fusion { activation, .. } => self.fusion(obs, out, *activation, s),
        }
    }

    /// Sensor encoders SNE_1..3 on their slices, concatenated, then FC_1 and
    /// FC_2 (paper eq. 15).
    fn fusion(&self, obs: &[f32], out: &mut [f32], act: Activation, s: &mut ActorScratch) {
        // `new` guarantees the five layers.
        let [ray, ins, radar, fc, head] = &self.layers[..] else { return };
        let width = ray.out_dim + ins.out_dim + radar.out_dim;
        s.a.resize(width, 0.0);
        let (r, rest) = s.a.split_at_mut(ray.out_dim);
        let (i, d) = rest.split_at_mut(ins.out_dim);
        ray.forward(&obs[self.layout.raycast.range()], r);
        ins.forward(&obs[self.layout.ins.range()], i);
        radar.forward(&obs[self.layout.radar.range()], d);
        act.apply(&mut s.a);
        s.b.resize(fc.out_dim, 0.0);
        fc.forward(&s.a, &mut s.b);
        act.apply(&mut s.b);
        head.forward(&s.b, out);
    }
}
