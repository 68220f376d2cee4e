//! Config files for `trainer train --config`: a bundled name or a path,
//! read here and laid over the paper's settings by
//! [`fmaac_learn::config_file`], which holds the rules and their tests.

use std::path::Path;

use anyhow::{Context, Result, bail};
pub use fmaac_learn::config_file::{BUNDLED, bundled, resolve_text, to_toml};
use fmaac_learn::{Algo, TrainConfig};

/// The text of a config: a bundled name (`default`, `paper`) or a path,
/// with the name its errors give it. A value with a `/` or a `.toml`
/// ending is always a path.
pub fn read(config: &str) -> Result<(String, String)> {
    let is_path = config.contains('/') || config.contains('\\') || config.ends_with(".toml");
    if !is_path && let Some(text) = fmaac_learn::config_file::bundled_text(config) {
        return Ok((format!("{config} (configs/{config}.toml)"), text.to_string()));
    }
    if !is_path && !Path::new(config).exists() {
        let names: Vec<&str> = BUNDLED.iter().map(|(n, _)| *n).collect();
        bail!("--config {config:?} is neither a bundled config ({}) nor a file", names.join(", "));
    }
    let text = std::fs::read_to_string(config).with_context(|| format!("cannot read config file {config}"))?;
    Ok((config.to_string(), text))
}

/// The config of a run: the paper's settings for the learner, the config
/// (`read`'s name or path) over them, then each `KEY=VALUE` of `set`. The
/// learner is `algo`, else the config's `algo`, else F-MAAC.
pub fn resolve(algo: Option<Algo>, config: &str, set: &[String]) -> Result<TrainConfig> {
    let (name, text) = read(config)?;
    resolve_text(algo, &name, &text, set)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_paths_resolve_and_bad_ones_say_why() {
        assert_eq!(resolve(Some(Algo::Maac), "default", &[]).unwrap(), bundled("default", Algo::Maac));
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
        assert_eq!(resolve(Some(Algo::Maac), path.to_str().unwrap(), &[]).unwrap(), bundled("default", Algo::Maac));
        let e = format!("{:#}", resolve(None, "defualt", &[]).unwrap_err());
        assert!(e.contains("defualt") && e.contains("default, paper"), "{e}");
        let e = format!("{:#}", resolve(None, "missing/run.toml", &[]).unwrap_err());
        assert!(e.contains("cannot read config file missing/run.toml"), "{e}");
    }
}
