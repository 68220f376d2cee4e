//! `trainer export`: the policy file of a checkpoint a run kept.
//!
//! A run rewrites `policy.safetensors` with every checkpoint, so only its
//! latest actors are a policy file; the checkpoints kept with
//! `--keep-checkpoints-every` hold the actors of earlier episodes, and this
//! turns one of them into a policy file that `trainer eval`, `trainer
//! compare`, Python's `Policy.load` and the playground read, so a run's
//! progress can be evaluated on the paper's protocol, not only in its
//! training log.

use std::path::Path;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_core::PolicyFile;

use fmaac_learn::run::{new_learner, new_ppo, policy_file};
use fmaac_learn::{Checkpoint, TrainConfig};

use fmaac_learn::folder::{CHECKPOINT, CONFIG};

/// The run folder's config and a checkpoint of it (`checkpoint`, or the
/// latest when `None`), refused when the checkpoint belongs to another
/// config.
pub fn open_checkpoint(dir: &Path, checkpoint: Option<&Path>) -> Result<(TrainConfig, Checkpoint)> {
    let config_path = dir.join(CONFIG);
    let cfg = super::run_config(dir)?;
    cfg.validate()?;
    let latest = dir.join(CHECKPOINT);
    let path = checkpoint.unwrap_or(&latest);
    let ckpt = crate::io::read_checkpoint(path)?;
    if ckpt.fingerprint != cfg.fingerprint() {
        bail!("the checkpoint {} belongs to another config than {}", path.display(), config_path.display());
    }
    Ok((cfg, ckpt))
}

/// Writes the policy file of the run's `checkpoint` to `out` (atomically,
/// refusing to replace a file) and returns it. The file says the episodes
/// the checkpoint had trained, not the run's budget.
pub fn export(dir: &Path, checkpoint: &Path, out: &Path, device: &Device) -> Result<PolicyFile> {
    if out.exists() {
        bail!("{} already exists; choose another --out or remove it first", out.display());
    }
    let file = policy_of(dir, checkpoint, device)?;
    crate::io::write_policy(out, &file)?;
    Ok(file)
}

/// The policy file of the run's `checkpoint`, in memory.
pub fn policy_of(dir: &Path, checkpoint: &Path, device: &Device) -> Result<PolicyFile> {
    let (cfg, ckpt) = open_checkpoint(dir, Some(checkpoint))?;
    let actors = if cfg.algo.is_on_policy() {
        let mut ppo = new_ppo(&cfg, device)?;
        ppo.restore(&ckpt.learner).context("the checkpoint does not fit this run's networks")?;
        vec![ppo.export_actor()?]
    } else {
        let mut learner = new_learner(&cfg, device)?;
        learner.restore(&ckpt.learner).context("the checkpoint does not fit this run's networks")?;
        learner.export_actors()?
    };
    policy_file(&cfg, actors, ckpt.progress.episodes)
}
