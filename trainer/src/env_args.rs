//! Environment flags shared by the subcommands that play episodes (not
//! `train`, whose scene is its config file's `[env]`), and the JSON file
//! they may start from.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use fmaac_core::EnvConfig;

/// How to build the environment: a JSON config file, then flag overrides.
#[derive(Args, Clone, Debug, Default)]
pub struct EnvArgs {
    /// JSON file with environment settings (fields of `EnvConfig`; missing
    /// fields keep their defaults), before the flags below.
    #[arg(long, value_name = "FILE")]
    pub env_file: Option<PathBuf>,
    /// Number of UAVs [default: 5].
    #[arg(long)]
    pub agents: Option<usize>,
    /// Number of buildings [default: 3].
    #[arg(long)]
    pub buildings: Option<usize>,
    /// Map side in cells [default: 13].
    #[arg(long)]
    pub map_size: Option<usize>,
    /// Small cargo per episode [default: 100].
    #[arg(long)]
    pub max_small: Option<u32>,
    /// Big cargo per episode [default: 100].
    #[arg(long)]
    pub max_big: Option<u32>,
    /// Pay the two holders of a big cube the driving reward for the cube's
    /// approach to its destination, not each for its own, so a pair is not
    /// drawn together on the way (a deviation from the paper's rewards; see
    /// `EnvConfig::pair_drives_cube`).
    #[arg(long)]
    pub pair_drives_cube: bool,
}

impl EnvArgs {
    /// The resolved, validated config; `episode_len` overrides the file.
    pub fn resolve(&self, episode_len: Option<u32>) -> Result<EnvConfig> {
        let mut cfg = match &self.env_file {
            Some(path) => load_config(path)?,
            None => EnvConfig::default(),
        };
        if let Some(v) = self.agents {
            cfg.num_agents = v;
        }
        if let Some(v) = self.buildings {
            cfg.num_buildings = v;
        }
        if let Some(v) = self.map_size {
            cfg.map_size = v;
        }
        if let Some(v) = self.max_small {
            cfg.max_small = v;
        }
        if let Some(v) = self.max_big {
            cfg.max_big = v;
        }
        if let Some(v) = episode_len {
            cfg.episode_len = v;
        }
        if self.pair_drives_cube {
            cfg.pair_drives_cube = true;
        }
        cfg.validate().context("invalid environment config")?;
        Ok(cfg)
    }
}

/// Reads an `EnvConfig` from a JSON file, naming the file in every error.
pub fn load_config(path: &std::path::Path) -> Result<EnvConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read config file {}", path.display()))?;
    EnvConfig::from_json(&text)
        .with_context(|| format!("config file {} is not a valid environment config", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_then_flags_then_validation() {
        let dir = std::env::temp_dir().join(format!("fmaac-envargs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("env.json");
        std::fs::write(&file, r#"{"num_agents": 3, "obs_scaling": "scaled"}"#).unwrap();
        let args = EnvArgs { env_file: Some(file.clone()), buildings: Some(5), ..EnvArgs::default() };
        let cfg = args.resolve(Some(300)).unwrap();
        assert_eq!((cfg.num_agents, cfg.num_buildings, cfg.episode_len), (3, 5, 300));
        assert!(!cfg.pair_drives_cube);
        let pairs = EnvArgs { pair_drives_cube: true, ..args.clone() };
        assert!(pairs.resolve(None).unwrap().pair_drives_cube);
        assert_eq!(cfg.obs_scaling, fmaac_core::ObsScaling::Scaled);

        std::fs::write(&file, r#"{"num_agent": 3}"#).unwrap();
        let err = format!("{:#}", args.resolve(None).unwrap_err());
        assert!(err.contains("env.json") && err.contains("unknown field"), "{err}");
        // serde alone reads a struct from an array: `[]` would be the
        // default config.
        std::fs::write(&file, "[]").unwrap();
        let err = format!("{:#}", args.resolve(None).unwrap_err());
        assert!(err.contains("env.json") && err.contains("JSON object"), "{err}");

        let bad = EnvArgs { agents: Some(0), ..EnvArgs::default() };
        let err = format!("{:#}", bad.resolve(None).unwrap_err());
        assert!(err.contains("num_agents must be between 1 and 64, got 0"), "{err}");
        std::fs::remove_dir_all(dir).ok();
    }
}
