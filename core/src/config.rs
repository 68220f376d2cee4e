//! Environment configuration: the knobs of the paper's Table 4 that are not
//! about rendering, plus the options of our rebuild.

use crate::math::Real;

/// Most UAVs one environment accepts. The spawn volume (4 x 4 x 3 m) holds
/// this many non-overlapping UAVs with room to spare.
pub const MAX_AGENTS: usize = 64;
/// Largest accepted map side, in cells.
pub const MAX_MAP_SIZE: usize = 128;
/// Longest accepted episode, in steps.
pub const MAX_EPISODE_LEN: u32 = 10_000_000;

/// How observation vectors are scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsScaling {
    /// World units as the original sends them: metres and metres per second.
    #[default]
    Raw,
    /// Positions divided by half the map side, velocities by the top speed
    /// (7 m/s), distances by the map diagonal. Ray fractions and one-hots
    /// are unchanged.
    Scaled,
}

/// Everything that defines an environment, apart from the seed.
///
/// Build one with [`EnvConfig::default`] (the paper's training setup) and
/// adjust fields; [`EnvConfig::validate`] says whether it can run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Number of UAVs (paper: NumAgent = 5).
    pub num_agents: usize,
    /// Side of the square city grid, in 1 m cells (paper: 13).
    pub map_size: usize,
    /// Buildings placed on random free cells each episode (paper: 3).
    pub num_buildings: usize,
    /// Small cargo that may be spawned in one episode (paper: 100).
    pub max_small: u32,
    /// Big cargo that may be spawned in one episode (paper: 100).
    pub max_big: u32,
    /// Steps per episode (paper: 1000 for training, 3000 for evaluation).
    pub episode_len: u32,
    /// RADAR slots for other UAVs, nearest first; `None` means
    /// `num_agents - 1`, the original layout.
    pub radar_slots: Option<usize>,
    /// Raw world units or the scaled view.
    pub obs_scaling: ObsScaling,
    /// **Deviation**, off by default: clamp UAVs horizontally to the map
    /// square grown by this margin (metres). The original has no walls.
    pub arena_margin: Option<Real>,
    /// The original's motor cut-off: after a contact whose relative speed
    /// exceeds 10 m/s the UAV ignores its inputs and sinks until it chooses
    /// "up". One UAV flies at most about 8.8 m/s, so a building contact
    /// never trips it; two UAVs closing head-on (up to 14 m/s) do.
    pub motor_cutoff: bool,
    /// **Deviation**, off by default (a training lever): the two holders of
    /// a big cube are paid the driving reward for the cube's approach to
    /// its destination (the cube hangs at the pair's midpoint), not each
    /// for its own. The paper pays each holder for closing on the same pad
    /// point from about a metre apart, which draws the pair into each other
    /// on the way; with this on, flying side by side pays as much as
    /// converging. It changes only rewards, not what the actors read. Left
    /// out of the JSON when off.
    #[serde(skip_serializing_if = "is_false")]
    pub pair_drives_cube: bool,
}

/// Training levers that earlier versions had in the config and this one
/// dropped, each measured and found not to help (docs/results, "What did
/// not work"); commit 599e379 is the last that has them.
pub const REMOVED_FIELDS: [&str; 3] = ["lone_holder_waits", "partner_call", "assigned_targets"];

/// The removed training lever (see [`REMOVED_FIELDS`]) among a config's
/// fields (`has` says whether a field is set, in JSON or TOML), if any,
/// and why it cannot be read.
pub fn removed_field(has: impl Fn(&str) -> bool) -> Option<alloc::string::String> {
    let field = REMOVED_FIELDS.iter().find(|f| has(f))?;
    Some(alloc::format!(
        "`{field}` is no longer a setting: it was a training lever that did not help (docs/results, \"What did \
         not work\"); commit 599e379 still reads it"
    ))
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            num_agents: 5,
            map_size: 13,
            num_buildings: 3,
            max_small: 100,
            max_big: 100,
            episode_len: 1000,
            radar_slots: None,
            obs_scaling: ObsScaling::Raw,
            arena_margin: None,
            motor_cutoff: false,
            pair_drives_cube: false,
        }
    }
}

/// Why an [`EnvConfig`] cannot run. Each variant names the field at fault.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    /// `num_agents` is 0 or above [`MAX_AGENTS`].
    Agents {
        /// The rejected value.
        got: usize,
    },
    /// `map_size` is below 2 or above [`MAX_MAP_SIZE`].
    MapSize {
        /// The rejected value.
        got: usize,
    },
    /// The grid has fewer cells than two hubs, the buildings and one
    /// destination need.
    TooCrowded {
        /// Cells on the map (`map_size^2`).
        cells: usize,
        /// Cells needed: 2 hubs + `num_buildings` + 1 destination.
        needed: usize,
    },
    /// `episode_len` is 0 or above [`MAX_EPISODE_LEN`].
    EpisodeLen {
        /// The rejected value.
        got: u32,
    },
    /// `radar_slots` is above [`MAX_AGENTS`].
    RadarSlots {
        /// The rejected value.
        got: usize,
    },
    /// `arena_margin` is negative, infinite or NaN.
    ArenaMargin {
        /// The rejected value.
        got: Real,
    },
    /// JSON that is not an object of `EnvConfig` fields: not JSON, not an
    /// object (serde would read a struct from an array), an unknown field,
    /// or a value of the wrong type.
    Json {
        /// What is wrong, in serde's words.
        reason: alloc::string::String,
    },
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Agents { got } => {
                write!(f, "num_agents must be between 1 and {MAX_AGENTS}, got {got}")
            }
            Self::MapSize { got } => {
                write!(f, "map_size must be between 2 and {MAX_MAP_SIZE} cells, got {got}")
            }
            Self::TooCrowded { cells, needed } => write!(
                f,
                "num_buildings does not fit: the map has {cells} cells but 2 hubs, the buildings \
                 and one destination need {needed}"
            ),
            Self::EpisodeLen { got } => {
                write!(f, "episode_len must be between 1 and {MAX_EPISODE_LEN} steps, got {got}")
            }
            Self::RadarSlots { got } => {
                write!(f, "radar_slots must be at most {MAX_AGENTS}, got {got}")
            }
            Self::ArenaMargin { got } => {
                write!(f, "arena_margin must be a finite, non-negative number of metres, got {got}")
            }
            Self::Json { reason } => write!(f, "invalid config: {reason}"),
        }
    }
}

impl core::error::Error for ConfigError {}

impl EnvConfig {
    /// Checks that the config can run; the first problem found is returned.
    ///
    /// # Example
    /// ```
    /// use fmaac_core::{ConfigError, EnvConfig};
    /// assert!(EnvConfig::default().validate().is_ok());
    /// let crowded = EnvConfig { map_size: 3, num_buildings: 7, ..EnvConfig::default() };
    /// assert_eq!(crowded.validate(), Err(ConfigError::TooCrowded { cells: 9, needed: 10 }));
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.num_agents == 0 || self.num_agents > MAX_AGENTS {
            return Err(ConfigError::Agents { got: self.num_agents });
        }
        if self.map_size < 2 || self.map_size > MAX_MAP_SIZE {
            return Err(ConfigError::MapSize { got: self.map_size });
        }
        let cells = self.map_size * self.map_size;
        let needed = self.num_buildings.saturating_add(3);
        if needed > cells {
            return Err(ConfigError::TooCrowded { cells, needed });
        }
        if self.episode_len == 0 || self.episode_len > MAX_EPISODE_LEN {
            return Err(ConfigError::EpisodeLen { got: self.episode_len });
        }
        if let Some(slots) = self.radar_slots
            && slots > MAX_AGENTS
        {
            return Err(ConfigError::RadarSlots { got: slots });
        }
        if let Some(m) = self.arena_margin
            && !(m.is_finite() && m >= 0.0)
        {
            return Err(ConfigError::ArenaMargin { got: m });
        }
        Ok(())
    }

    /// A config from JSON: an object whose fields (any subset of
    /// `EnvConfig`'s; missing ones keep their defaults) are then validated.
    ///
    /// # Example
    /// ```
    /// use fmaac_core::{ConfigError, EnvConfig};
    /// assert_eq!(EnvConfig::from_json(r#"{"num_agents": 3}"#).unwrap().num_agents, 3);
    /// assert!(matches!(EnvConfig::from_json("[]"), Err(ConfigError::Json { .. })));
    /// ```
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let json = |e: serde_json::Error| ConfigError::Json { reason: alloc::format!("{e}") };
        let value: serde_json::Value = serde_json::from_str(text).map_err(json)?;
        let kind = match &value {
            serde_json::Value::Object(_) => None,
            serde_json::Value::Array(_) => Some("an array"),
            serde_json::Value::String(_) => Some("a string"),
            serde_json::Value::Number(_) => Some("a number"),
            serde_json::Value::Bool(_) => Some("a boolean"),
            serde_json::Value::Null => Some("null"),
        };
        if let Some(kind) = kind {
            return Err(ConfigError::Json {
                reason: alloc::format!("a config must be a JSON object of EnvConfig fields, got {kind}"),
            });
        }
        if let serde_json::Value::Object(fields) = &value
            && let Some(reason) = removed_field(|k| fields.contains_key(k))
        {
            return Err(ConfigError::Json { reason });
        }
        let cfg: Self = serde_json::from_value(value).map_err(json)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The same scene under the paper's rules: without the training lever
    /// `pair_drives_cube` (it changes only rewards). Evaluations score every
    /// policy on it.
    pub fn paper_rules(&self) -> Self {
        Self { pair_drives_cube: false, ..self.clone() }
    }

    /// RADAR slots for other UAVs after resolving the default.
    pub fn resolved_radar_slots(&self) -> usize {
        self.radar_slots.unwrap_or(self.num_agents.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_training_levers_are_written_only_when_on() {
        let off = serde_json::to_string(&EnvConfig::default()).unwrap();
        assert!(!off.contains("pair_drives_cube"), "{off}");
        assert_eq!(EnvConfig::from_json(&off).unwrap(), EnvConfig::default());
        let on = EnvConfig { pair_drives_cube: true, ..EnvConfig::default() };
        let text = serde_json::to_string(&on).unwrap();
        assert!(text.contains("\"pair_drives_cube\":true"), "{text}");
        assert_eq!(EnvConfig::from_json(&text).unwrap(), on);
        assert_eq!(on.paper_rules(), EnvConfig::default());
        // A lever this version dropped is refused with its reason.
        let err = alloc::format!("{}", EnvConfig::from_json(r#"{"partner_call": true}"#).unwrap_err());
        assert!(err.contains("partner_call") && err.contains("no longer a setting"), "{err}");
    }

    #[test]
    fn json_configs_must_be_objects_of_known_fields() {
        for (text, says) in [
            ("[]", "got an array"),
            ("[5, 13]", "got an array"),
            ("5", "got a number"),
            ("null", "got null"),
            ("{not json", "key must be a string"),
            (r#"{"num_agent": 3}"#, "unknown field `num_agent`"),
            (r#"{"num_agents": "3"}"#, "invalid type"),
        ] {
            let err = EnvConfig::from_json(text).unwrap_err();
            assert!(matches!(err, ConfigError::Json { .. }), "{text}: {err:?}");
            assert!(alloc::format!("{err}").contains(says), "{text}: {err}");
        }
        assert_eq!(EnvConfig::from_json(r#"{"num_agents": 0}"#), Err(ConfigError::Agents { got: 0 }));
        assert_eq!(EnvConfig::from_json("{}"), Ok(EnvConfig::default()));
    }

    #[test]
    fn each_invalid_field_is_named() {
        let base = EnvConfig::default();
        let cases = [
            (EnvConfig { num_agents: 0, ..base.clone() }, ConfigError::Agents { got: 0 }),
            (EnvConfig { num_agents: 1000, ..base.clone() }, ConfigError::Agents { got: 1000 }),
            (EnvConfig { map_size: 1, ..base.clone() }, ConfigError::MapSize { got: 1 }),
            (EnvConfig { map_size: 100_000, ..base.clone() }, ConfigError::MapSize { got: 100_000 }),
            (
                EnvConfig { map_size: 2, num_buildings: 2, ..base.clone() },
                ConfigError::TooCrowded { cells: 4, needed: 5 },
            ),
            (
                EnvConfig { num_buildings: usize::MAX, ..base.clone() },
                ConfigError::TooCrowded { cells: 169, needed: usize::MAX },
            ),
            (EnvConfig { episode_len: 0, ..base.clone() }, ConfigError::EpisodeLen { got: 0 }),
            (EnvConfig { radar_slots: Some(65), ..base.clone() }, ConfigError::RadarSlots { got: 65 }),
            (EnvConfig { arena_margin: Some(-1.0), ..base.clone() }, ConfigError::ArenaMargin { got: -1.0 }),
        ];
        for (cfg, want) in cases {
            assert_eq!(cfg.validate(), Err(want.clone()), "{cfg:?}");
            let msg = alloc::format!("{want}");
            assert!(msg.contains("must") || msg.contains("does not fit"), "{msg}");
        }
        let nan = EnvConfig { arena_margin: Some(Real::NAN), ..base.clone() };
        assert!(matches!(nan.validate(), Err(ConfigError::ArenaMargin { .. })));
    }

    #[test]
    fn smallest_valid_configs_pass() {
        let tiny = EnvConfig { num_agents: 1, map_size: 2, num_buildings: 1, ..EnvConfig::default() };
        assert_eq!(tiny.validate(), Ok(()));
        assert_eq!(EnvConfig { max_small: 0, max_big: 0, ..tiny }.validate(), Ok(()));
    }
}
