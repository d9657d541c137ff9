//! Writing results: the output folder (replaced whole, never half old and half new),
//! `signals.csv` and `summary.json`.

pub mod csv;
pub mod plot;
pub mod report;
pub mod summary;

use std::path::{Path, PathBuf};

/// An output folder being written: files go to a temporary sibling folder, which replaces the
/// real one in [`OutDir::commit`] (so a reader never sees a half-written set, and an old set is
/// replaced as a whole).
#[derive(Debug)]
pub struct OutDir {
    target: PathBuf,
    staging: PathBuf,
}

impl OutDir {
    /// Starts writing the folder `target`.
    pub fn begin(target: &Path) -> std::io::Result<Self> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging)?;
        }
        std::fs::create_dir_all(&staging)?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// Where to write the file `name` now.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// The folder being written (files placed here appear in the target on commit).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// The folder the files will be in once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Puts the written folder in place of the old one.
    pub fn commit(self) -> std::io::Result<PathBuf> {
        if self.target.exists() {
            let old = self.staging.with_extension("old");
            if old.exists() {
                std::fs::remove_dir_all(&old)?;
            }
            std::fs::rename(&self.target, &old)?;
            std::fs::rename(&self.staging, &self.target)?;
            std::fs::remove_dir_all(&old)?;
        } else {
            std::fs::rename(&self.staging, &self.target)?;
        }
        Ok(self.target)
    }
}

/// Writes `bytes` to `path` through a temporary file renamed into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
