//! Helpers shared by the integration tests: run a diagram in-process, read its series.
#![allow(dead_code)]

pub mod problems;

use std::path::{Path, PathBuf};

use blocksim::diagram::{DiagramInfo, Overrides};
use blocksim::model::Model;
use blocksim::pipeline::build;
use blocksim::sim::{Outcome, Recording, simulate};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A path under the repository root.
pub fn path(rel: &str) -> PathBuf {
    root().join(rel)
}

/// Overrides from `--set` pairs.
pub fn sets(pairs: &[(&str, &str)]) -> Overrides {
    Overrides {
        sets: pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        ..Overrides::default()
    }
}

/// Runs a diagram in-process, logging every output.
pub fn run(path: &Path, overrides: &Overrides) -> (Model, DiagramInfo, Outcome) {
    let (model, info) = build(path, overrides).unwrap_or_else(|e| panic!("{e}"));
    let recording = Recording {
        log: model.all_columns(),
        log_every: 1,
        probes: Vec::new(),
        max_rows: None,
    };
    let outcome = simulate(&model, &info.solver, recording, None);
    (model, info, outcome)
}

/// The logged series of column `name`.
pub fn series(outcome: &Outcome, name: &str) -> Vec<f64> {
    let c = outcome
        .log
        .columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    outcome.log.series(c).collect()
}

/// Writes `yaml` to a file `name` in a fresh temporary folder (kept alive by the guard).
pub fn temp_diagram(name: &str, yaml: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join(name);
    std::fs::write(&file, yaml).expect("write diagram");
    (dir, file)
}

/// The rows of a CSV table by column name.
pub fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader
        .records()
        .map(|r| {
            header
                .iter()
                .cloned()
                .zip(r.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}
