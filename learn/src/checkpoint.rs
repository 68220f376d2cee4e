//! Checkpoints: one SafeTensors file holding every network (and target),
//! every optimiser state (as burn's bytes, in `U8` tensors), the run's
//! counters and the fingerprint of its config.
//!
//! Whoever keeps the file writes it atomically (the trainer: temporary
//! file, fsync, rename), so a run killed while writing keeps its previous
//! checkpoint. Random streams
//! are derived from the seed and the episode counter at each episode
//! boundary, where checkpoints are taken, so the counters are the RNG
//! state. The replay buffer is not saved (at the paper's capacity it is
//! gigabytes): a resumed run refills it before updating again.

use std::collections::BTreeMap;

use anyhow::{Context, Result, anyhow, bail};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::learner::LearnerState;
use crate::nets::snapshot::SavedParam;

/// The `format` metadata value of a checkpoint.
pub const FORMAT: &str = "fmaac-checkpoint";
/// The checkpoint layout version this build reads and writes.
pub const VERSION: &str = "1";

/// Where a run stands.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    /// Episodes finished.
    pub episodes: u64,
    /// Environment steps taken, over all environments.
    pub env_steps: u64,
    /// Updates done.
    pub updates: u64,
    /// Training wall time so far, over all sessions (s): the batches' time
    /// ([`crate::Run::play_batch`]), without a driver's pauses between them.
    pub wall_seconds: f64,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    progress: Progress,
    fingerprint: String,
    /// Per network, its parameter ids in order.
    ids: BTreeMap<String, Vec<u64>>,
}

/// A checkpoint in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The counters.
    pub progress: Progress,
    /// [`crate::config::TrainConfig::fingerprint`] of the run.
    pub fingerprint: String,
    /// Networks and optimisers.
    pub learner: LearnerState,
}

fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Checkpoint {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut data: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = Vec::new();
        let mut ids = BTreeMap::new();
        for (name, params) in &self.learner.modules {
            ids.insert(name.clone(), params.iter().map(|p| p.id).collect());
            for (k, p) in params.iter().enumerate() {
                data.push((format!("{name}/{k}"), Dtype::F32, p.shape.clone(), le_bytes(&p.data)));
            }
        }
        for (name, bytes) in &self.learner.optimizers {
            data.push((format!("optimizer/{name}"), Dtype::U8, vec![bytes.len()], bytes.clone()));
        }
        let views: Vec<(String, TensorView<'_>)> = data
            .iter()
            .map(|(n, dt, shape, bytes)| TensorView::new(*dt, shape.clone(), bytes).map(|v| (n.clone(), v)))
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow!("cannot lay out the checkpoint: {e}"))?;
        let header = Header { progress: self.progress.clone(), fingerprint: self.fingerprint.clone(), ids };
        let md = [
            ("format", FORMAT.to_string()),
            ("format_version", VERSION.to_string()),
            ("state", serde_json::to_string(&header)?),
        ];
        fmaac_core::policy_file::serialize_sorted(views, md)
            .map_err(|e| anyhow!("cannot serialise the checkpoint: {e}"))
    }

    /// Parses a checkpoint; every damage is an error, never a default.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| anyhow!("not a readable SafeTensors file: {e}"))?;
        let (_, meta) =
            SafeTensors::read_metadata(bytes).map_err(|e| anyhow!("not a readable SafeTensors file: {e}"))?;
        let md = meta.metadata().as_ref().ok_or_else(|| anyhow!("not an fmaac checkpoint (no metadata)"))?;
        if md.get("format").map(String::as_str) != Some(FORMAT) {
            bail!("not an fmaac checkpoint (no format = \"{FORMAT}\" metadata)");
        }
        let version = md.get("format_version").map(String::as_str).unwrap_or("none");
        if version != VERSION {
            bail!("checkpoint format version {version}, this build reads version {VERSION}");
        }
        let header: Header = serde_json::from_str(md.get("state").map(String::as_str).unwrap_or(""))
            .context("the checkpoint's state metadata is damaged")?;
        let mut modules = Vec::new();
        for (name, ids) in header.ids {
            let mut params = Vec::with_capacity(ids.len());
            for (k, id) in ids.into_iter().enumerate() {
                let tname = format!("{name}/{k}");
                let t = st.tensor(&tname).map_err(|_| anyhow!("the checkpoint lacks tensor {tname}"))?;
                if t.dtype() != Dtype::F32 {
                    bail!("tensor {tname} is {:?}, not F32", t.dtype());
                }
                let data: Vec<f32> =
                    t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
                if data.iter().any(|x| !x.is_finite()) {
                    bail!("tensor {tname} holds NaN or infinite values");
                }
                params.push(SavedParam { id, shape: t.shape().to_vec(), data });
            }
            modules.push((name, params));
        }
        let mut optimizers = Vec::new();
        for (tname, t) in st.tensors() {
            if let Some(name) = tname.strip_prefix("optimizer/") {
                if t.dtype() != Dtype::U8 {
                    bail!("tensor {tname} is {:?}, not U8", t.dtype());
                }
                optimizers.push((name.to_string(), t.data().to_vec()));
            }
        }
        optimizers.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(Self {
            progress: header.progress,
            fingerprint: header.fingerprint,
            learner: LearnerState { modules, optimizers },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        let p = |id, data: Vec<f32>| SavedParam { id, shape: vec![data.len()], data };
        Checkpoint {
            progress: Progress { episodes: 3, env_steps: 3000, updates: 24, wall_seconds: 1.5 },
            fingerprint: "{}".into(),
            learner: LearnerState {
                modules: vec![("actor0".into(), vec![p(7, vec![1.0, 2.0]), p(9, vec![3.0])])],
                optimizers: vec![("actor0".into(), vec![1, 2, 3])],
            },
        }
    }

    #[test]
    fn round_trip_and_damage_is_an_error() {
        let c = sample();
        let bytes = c.to_bytes().unwrap();
        assert_eq!(Checkpoint::from_bytes(&bytes).unwrap(), c);
        let err = format!("{:#}", Checkpoint::from_bytes(&bytes[..bytes.len() / 2]).unwrap_err());
        assert!(err.contains("SafeTensors"), "{err}");
        let policy = fmaac_trainer_policy_bytes();
        let err = format!("{:#}", Checkpoint::from_bytes(&policy).unwrap_err());
        assert!(err.contains("not an fmaac checkpoint"), "{err}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x0F3A_AC03),
            ..Default::default()
        })]

        /// `--resume` reads whatever is in the folder: damaged checkpoints
        /// (bytes changed, cut short, or random) are errors, never panics.
        #[test]
        fn damaged_checkpoints_are_errors_not_panics(
            cuts in proptest::collection::vec((proptest::prelude::any::<usize>(), proptest::prelude::any::<u8>()), 0..6),
            keep in proptest::prelude::any::<usize>(),
            noise in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300),
        ) {
            let good = sample().to_bytes().unwrap();
            let mut bytes = good.clone();
            for (at, value) in cuts {
                let i = at % bytes.len();
                bytes[i] = value;
            }
            bytes.truncate(keep % (bytes.len() + 1));
            let _ = Checkpoint::from_bytes(&bytes);
            let _ = Checkpoint::from_bytes(&noise);
        }
    }

    fn fmaac_trainer_policy_bytes() -> Vec<u8> {
        crate::policy::random_policy(fmaac_core::nn::ActorArch::maac(), "maac", fmaac_core::EnvConfig::default(), 1)
            .unwrap()
            .to_bytes()
            .unwrap()
    }
}
