//! The policy file: the trained decentralised actors of one run, shared
//! between the trainer, the evaluator, the browser and anyone else.
//!
//! It is a SafeTensors file,
//! readable by any SafeTensors library:
//! - tensors `actor{i}.{layer}.weight` (`[inputs, outputs]`, f32) and
//!   `actor{i}.{layer}.bias` (`[outputs]`), for each trained actor `i` and
//!   each layer of [`ActorArch::layers`];
//! - metadata `format = "fmaac-policy"`, `format_version = "1"` and
//!   `policy` = the JSON of [`PolicyMeta`].
//!
//! Reading validates everything and returns a [`PolicyError`] that says what
//! is wrong; it never panics, whatever the bytes.

use alloc::collections::BTreeMap;
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec;
use alloc::vec::Vec;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::config::{EnvConfig, MAX_AGENTS, ObsScaling};
use crate::nn::{Actor, ActorArch, Linear};
use crate::sensors::ObsLayout;

/// The `format` metadata value that marks a policy file.
pub const FORMAT: &str = "fmaac-policy";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Largest layer width accepted on reading.
pub const MAX_WIDTH: usize = 4096;
/// Most hidden layers accepted on reading.
pub const MAX_HIDDEN_LAYERS: usize = 8;

/// How the policy scored when it was exported (`trainer eval`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalSummary {
    /// Episodes evaluated.
    pub episodes: u32,
    /// Steps per episode.
    pub steps: u32,
    /// Mean Score (small + 1.5 big).
    pub score_mean: f64,
    /// Mean small deliveries.
    pub small_mean: f64,
    /// Mean big deliveries.
    pub big_mean: f64,
    /// Mean movement (m).
    pub movement_mean: f64,
    /// Mean collisions.
    pub collisions_mean: f64,
    /// Mean Score per 1000 m.
    pub score_per_1000m_mean: f64,
}

/// Everything a policy file says about its actors.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// The learner that trained it: `fmaac`, `maac`, `maddpg`, `ddpg`, ...
    pub algorithm: String,
    /// The actor architecture, shared by every actor in the file.
    pub arch: ActorArch,
    /// The observation layout the actors read.
    pub layout: ObsLayout,
    /// The observation scaling they were trained on.
    pub obs_scaling: ObsScaling,
    /// Number of actors: one per UAV in training, or one shared by every
    /// UAV (parameter sharing; `env.num_agents` says how many flew).
    pub agents_trained: usize,
    /// The training environment.
    pub env: EnvConfig,
    /// The training seed.
    pub seed: u64,
    /// Training episodes.
    pub episodes: u64,
    /// Evaluation at export time, if one was run.
    #[serde(default)]
    pub eval: Option<EvalSummary>,
    /// Physics steps each decision lasts: the actors choose every `k`
    /// steps and the action is held in between (ML-Agents'
    /// DecisionPeriod). Files written before it existed, and files with
    /// k = 1, leave it out.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub decision_period: u32,
}

/// Longest decision period accepted (a tenth of the default episode).
pub const MAX_DECISION_PERIOD: u32 = 100;

fn one() -> u32 {
    1
}

fn is_one(k: &u32) -> bool {
    *k == 1
}

/// A policy file in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyFile {
    /// The metadata.
    pub meta: PolicyMeta,
    /// One actor per trained agent, in agent order.
    pub actors: Vec<Actor>,
}

/// Why bytes are not a usable policy file.
#[derive(Clone, Debug, PartialEq)]
pub enum PolicyError {
    /// Not a SafeTensors container, or a damaged one (truncated, bad header).
    Container(String),
    /// A SafeTensors file, but without the `format = "fmaac-policy"` mark.
    NotAPolicy,
    /// A policy file of a format version this build cannot read.
    Version {
        /// The version in the file.
        found: String,
    },
    /// The `policy` metadata is not valid JSON for [`PolicyMeta`].
    Metadata(String),
    /// The metadata contradicts itself (layout, env, sizes).
    Inconsistent(String),
    /// A tensor the architecture needs is missing.
    MissingTensor(String),
    /// A tensor is not f32.
    Dtype {
        /// Tensor name.
        name: String,
        /// Its dtype.
        found: String,
    },
    /// A tensor's shape differs from the declared architecture.
    Shape {
        /// Tensor name.
        name: String,
        /// Shape the architecture and layout require.
        expected: Vec<usize>,
        /// Shape in the file.
        found: Vec<usize>,
    },
    /// A tensor holds NaN or infinite values.
    NonFinite {
        /// Tensor name.
        name: String,
    },
    /// A tensor that no layer of the architecture uses.
    UnexpectedTensor(String),
    /// The file is fine, but does not fit the environment it should drive.
    Incompatible(String),
}

impl core::fmt::Display for PolicyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Container(e) => write!(f, "not a readable SafeTensors file: {e}"),
            Self::NotAPolicy => {
                write!(f, "a SafeTensors file, but not an fmaac policy (no format = \"{FORMAT}\" metadata)")
            }
            Self::Version { found } => {
                write!(f, "policy format version {found} is not supported (this build reads version {FORMAT_VERSION})")
            }
            Self::Metadata(e) => write!(f, "the policy metadata is invalid: {e}"),
            Self::Inconsistent(e) => write!(f, "the policy metadata is inconsistent: {e}"),
            Self::MissingTensor(n) => write!(f, "tensor {n} is missing"),
            Self::Dtype { name, found } => write!(f, "tensor {name} is {found}, expected F32"),
            Self::Shape { name, expected, found } => {
                write!(f, "tensor {name} has shape {found:?}, but the declared architecture needs {expected:?}")
            }
            Self::NonFinite { name } => write!(f, "tensor {name} holds NaN or infinite values"),
            Self::UnexpectedTensor(n) => write!(f, "tensor {n} is not part of the declared architecture"),
            Self::Incompatible(e) => write!(f, "the policy does not fit this environment: {e}"),
        }
    }
}

impl core::error::Error for PolicyError {}

fn tensor_name(actor: usize, layer: &str, part: &str) -> String {
    format!("actor{actor}.{layer}.{part}")
}

impl PolicyMeta {
    /// Checks the metadata against itself: sizes in range, the layout is the
    /// one the env config produces, the scaling matches.
    pub fn check(&self) -> Result<(), PolicyError> {
        let bad = |s: String| Err(PolicyError::Inconsistent(s));
        if self.agents_trained == 0 || self.agents_trained > MAX_AGENTS {
            return bad(format!("agents_trained must be between 1 and {MAX_AGENTS}, got {}", self.agents_trained));
        }
        if let Err(e) = self.env.validate() {
            return bad(format!("env: {e}"));
        }
        if !(1..=MAX_DECISION_PERIOD).contains(&self.decision_period) {
            return bad(format!(
                "decision_period must be between 1 and {MAX_DECISION_PERIOD}, got {}",
                self.decision_period
            ));
        }
        let expected = ObsLayout::new(self.env.resolved_radar_slots());
        if self.layout != expected {
            return bad(format!("layout {:?} is not the layout of its env config ({:?})", self.layout, expected));
        }
        if self.env.obs_scaling != self.obs_scaling {
            return bad("obs_scaling differs from env.obs_scaling".to_string());
        }
        let widths: Vec<usize> = match &self.arch {
            ActorArch::Mlp { hidden, .. } => {
                if hidden.len() > MAX_HIDDEN_LAYERS {
                    return bad(format!("at most {MAX_HIDDEN_LAYERS} hidden layers, got {}", hidden.len()));
                }
                hidden.clone()
            }
            ActorArch::Fusion { raycast, ins, radar, hidden, .. } => vec![*raycast, *ins, *radar, *hidden],
        };
        if let Some(w) = widths.iter().find(|&&w| w == 0 || w > MAX_WIDTH) {
            return bad(format!("layer widths must be between 1 and {MAX_WIDTH}, got {w}"));
        }
        Ok(())
    }
}

impl PolicyFile {
    /// Builds a policy file from metadata and actors, checking that they
    /// agree.
    pub fn new(meta: PolicyMeta, actors: Vec<Actor>) -> Result<Self, PolicyError> {
        meta.check()?;
        if actors.len() != meta.agents_trained {
            return Err(PolicyError::Inconsistent(format!(
                "{} actors for agents_trained = {}",
                actors.len(),
                meta.agents_trained
            )));
        }
        if let Some(a) = actors.iter().find(|a| a.arch() != &meta.arch || a.layout() != &meta.layout) {
            return Err(PolicyError::Inconsistent(format!("an actor has architecture {:?}", a.arch())));
        }
        Ok(Self { meta, actors })
    }

    /// Reads and validates a policy file.
    ///
    /// # Example
    /// ```
    /// use fmaac_core::policy_file::{PolicyError, PolicyFile};
    /// assert!(matches!(PolicyFile::from_bytes(b"not a policy"), Err(PolicyError::Container(_))));
    /// ```
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, PolicyError> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| PolicyError::Container(format!("{e}")))?;
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| PolicyError::Container(format!("{e}")))?;
        let md = header.metadata().as_ref().ok_or(PolicyError::NotAPolicy)?;
        if md.get("format").map(String::as_str) != Some(FORMAT) {
            return Err(PolicyError::NotAPolicy);
        }
        let version = md.get("format_version").cloned().unwrap_or_default();
        if version != FORMAT_VERSION.to_string() {
            return Err(PolicyError::Version { found: version });
        }
        let json = md.get("policy").ok_or_else(|| PolicyError::Metadata("no \"policy\" entry".into()))?;
        let bad = |e: serde_json::Error| PolicyError::Metadata(format!("{e}"));
        let value: serde_json::Value = serde_json::from_str(json).map_err(bad)?;
        // A file trained with a lever this version dropped says which.
        if let Some(serde_json::Value::Object(env)) = value.get("env")
            && let Some(reason) = crate::config::removed_field(|k| env.contains_key(k))
        {
            return Err(PolicyError::Metadata(format!("its env config cannot be read: {reason}")));
        }
        let meta: PolicyMeta = serde_json::from_value(value).map_err(bad)?;
        meta.check()?;

        let shapes = meta.arch.layers(&meta.layout);
        let mut used = 0;
        let mut actors = Vec::with_capacity(meta.agents_trained);
        for a in 0..meta.agents_trained {
            let mut layers = Vec::with_capacity(shapes.len());
            for s in &shapes {
                let weight = read_tensor(&st, &tensor_name(a, &s.name, "weight"), &[s.in_dim, s.out_dim])?;
                let bias = read_tensor(&st, &tensor_name(a, &s.name, "bias"), &[s.out_dim])?;
                used += 2;
                layers.push(Linear { in_dim: s.in_dim, out_dim: s.out_dim, weight, bias });
            }
            let actor = Actor::new(meta.arch.clone(), meta.layout, layers)
                .map_err(|l| PolicyError::Inconsistent(format!("layer {} does not fit", l.name)))?;
            actors.push(actor);
        }
        if st.len() != used {
            let expected: Vec<String> = (0..meta.agents_trained)
                .flat_map(|a| {
                    shapes
                        .iter()
                        .flat_map(move |s| [tensor_name(a, &s.name, "weight"), tensor_name(a, &s.name, "bias")])
                })
                .collect();
            let extra = st.names().into_iter().find(|n| !expected.iter().any(|e| e == n)).unwrap_or("?");
            return Err(PolicyError::UnexpectedTensor(extra.into()));
        }
        Ok(Self { meta, actors })
    }

    /// Serialises the file (write it atomically: temp file, then rename).
    pub fn to_bytes(&self) -> Result<Vec<u8>, PolicyError> {
        let mut data: BTreeMap<String, (Vec<usize>, Vec<u8>)> = BTreeMap::new();
        let shapes = self.meta.arch.layers(&self.meta.layout);
        for (a, actor) in self.actors.iter().enumerate() {
            for (s, l) in shapes.iter().zip(actor.layers()) {
                data.insert(tensor_name(a, &s.name, "weight"), (vec![l.in_dim, l.out_dim], le_bytes(&l.weight)));
                data.insert(tensor_name(a, &s.name, "bias"), (vec![l.out_dim], le_bytes(&l.bias)));
            }
        }
        let views: Vec<(String, TensorView<'_>)> = data
            .iter()
            .map(|(n, (shape, bytes))| TensorView::new(Dtype::F32, shape.clone(), bytes).map(|v| (n.clone(), v)))
            .collect::<Result<_, _>>()
            .map_err(|e| PolicyError::Container(format!("{e}")))?;
        let meta_json = serde_json::to_string(&self.meta).map_err(|e| PolicyError::Metadata(format!("{e}")))?;
        let md =
            [("format", FORMAT.to_string()), ("format_version", FORMAT_VERSION.to_string()), ("policy", meta_json)];
        serialize_sorted(views, md).map_err(PolicyError::Container)
    }

    /// Checks that the actors can drive an environment built from `cfg`:
    /// the same observation layout and scaling.
    pub fn check_env(&self, cfg: &EnvConfig) -> Result<(), PolicyError> {
        let layout = ObsLayout::new(cfg.resolved_radar_slots());
        if layout != self.meta.layout {
            return Err(PolicyError::Incompatible(format!(
                "the actors read {} RADAR slots ({} floats), the environment gives {} ({} floats); \
                 set radar_slots to {}",
                self.meta.layout.radar_slots,
                self.meta.layout.len(),
                layout.radar_slots,
                layout.len(),
                self.meta.layout.radar_slots
            )));
        }
        if cfg.obs_scaling != self.meta.obs_scaling {
            return Err(PolicyError::Incompatible(format!(
                "the actors were trained on {:?} observations, the environment gives {:?}",
                self.meta.obs_scaling, cfg.obs_scaling
            )));
        }
        Ok(())
    }

    /// `cfg` with the observation settings these actors need (RADAR slots
    /// and scaling), so any number of UAVs can be driven round-robin.
    pub fn adapt_env(&self, cfg: EnvConfig) -> EnvConfig {
        EnvConfig { radar_slots: Some(self.meta.layout.radar_slots), obs_scaling: self.meta.obs_scaling, ..cfg }
    }
}

fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn read_tensor(st: &SafeTensors<'_>, name: &str, shape: &[usize]) -> Result<Vec<f32>, PolicyError> {
    let t = st.tensor(name).map_err(|_| PolicyError::MissingTensor(name.into()))?;
    if t.dtype() != Dtype::F32 {
        return Err(PolicyError::Dtype { name: name.into(), found: format!("{:?}", t.dtype()) });
    }
    if t.shape() != shape {
        return Err(PolicyError::Shape { name: name.into(), expected: shape.to_vec(), found: t.shape().to_vec() });
    }
    let values: Vec<f32> = t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    if values.iter().any(|x| !x.is_finite()) {
        return Err(PolicyError::NonFinite { name: name.into() });
    }
    Ok(values)
}

/// `safetensors::serialize` with its header in sorted key order, so that
/// the same tensors and metadata always give the same bytes.
///
/// safetensors takes the metadata as a `HashMap`, whose order changes from
/// one map to the next: two writes of one policy file differed in their
/// bytes (and so in any hash of them) though not in what they hold. The
/// header is re-written with its keys sorted (`serde_json`'s map is a
/// `BTreeMap`) and padded with spaces to 8 bytes, as safetensors pads it;
/// tensor entries carry their own data offsets, so their order in the
/// header does not matter to readers.
pub fn serialize_sorted<const M: usize>(
    views: Vec<(String, TensorView<'_>)>,
    metadata: [(&str, String); M],
) -> Result<Vec<u8>, String> {
    let md = metadata.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    let bytes = safetensors::serialize(views, Some(md)).map_err(|e| format!("{e}"))?;
    let mut len = [0u8; 8];
    len.copy_from_slice(bytes.get(..8).ok_or("safetensors wrote no header")?);
    let n = usize::try_from(u64::from_le_bytes(len)).map_err(|e| format!("{e}"))?;
    let header = bytes.get(8..8 + n).ok_or("safetensors wrote a header past its end")?;
    let value: serde_json::Value = serde_json::from_slice(header).map_err(|e| format!("{e}"))?;
    let mut text = serde_json::to_vec(&value).map_err(|e| format!("{e}"))?;
    text.resize(text.len().next_multiple_of(8), b' ');
    let mut out = Vec::with_capacity(bytes.len() - n + text.len());
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(&bytes[8 + n..]);
    Ok(out)
}
