//! Writing results: the output folder ([`folder`]: blocksim's own, replaced whole, never half
//! old and half new), the signals (`signals.csv`, or columnar `signals.parquet`) and
//! `summary.json`.

pub mod csv;
pub mod folder;
pub mod parquet;
pub mod plot;
pub mod report;
pub mod summary;

use std::path::Path;

pub use folder::OutDir;

/// The file format of recorded signals and tables (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Comma-separated text: `signals.csv` (the default).
    #[default]
    Csv,
    /// Apache Parquet, typed and compressed: `signals.parquet` (and a sweep's
    /// `sweep.parquet`).
    Parquet,
}

/// Writes `bytes` to `path` through a temporary file renamed into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
