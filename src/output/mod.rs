//! Writing results: the output folder ([`folder`]: blocksim's own, replaced whole, never half
//! old and half new), `signals.csv` and `summary.json`.

pub mod csv;
pub mod folder;
pub mod plot;
pub mod report;
pub mod summary;

use std::path::Path;

pub use folder::OutDir;

/// Writes `bytes` to `path` through a temporary file renamed into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
