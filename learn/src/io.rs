//! Files of a run folder: atomic writes, policy files and checkpoints
//! (feature `folder`).

use std::fs;
use std::io::Write;
use std::path::Path;

use crate::Checkpoint;
use anyhow::{Context, Result};
use fmaac_core::PolicyFile;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder,
/// flushed to disk, then renamed over `path`. A crash leaves either the old
/// file or the new one, never a torn one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).with_context(|| format!("cannot create folder {}", dir.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Reads and validates a policy file, naming the file in every error.
pub fn read_policy(path: &Path) -> Result<PolicyFile> {
    let bytes = fs::read(path).with_context(|| format!("cannot read policy file {}", path.display()))?;
    PolicyFile::from_bytes(&bytes).with_context(|| format!("policy file {} is not usable", path.display()))
}

/// Writes a policy file atomically.
pub fn write_policy(path: &Path, policy: &PolicyFile) -> Result<()> {
    let bytes = policy.to_bytes().context("cannot serialise the policy")?;
    write_atomic(path, &bytes)
}

/// Writes a checkpoint atomically: a run killed while writing keeps its
/// previous one.
pub fn write_checkpoint(path: &Path, ckpt: &Checkpoint) -> Result<()> {
    write_atomic(path, &ckpt.to_bytes()?)
}

/// Reads a checkpoint, naming the file in every error.
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint> {
    let bytes = fs::read(path).with_context(|| format!("cannot read checkpoint {}", path.display()))?;
    Checkpoint::from_bytes(&bytes).with_context(|| format!("checkpoint {} is not usable", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let dir = std::env::temp_dir().join(format!("fmaac-io-{}", std::process::id()));
        let path = dir.join("sub/x.bin");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(path.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        let err = format!("{:#}", read_policy(&path).unwrap_err());
        assert!(err.contains("x.bin") && err.contains("SafeTensors"), "{err}");
        fs::remove_dir_all(dir).ok();
    }
}
