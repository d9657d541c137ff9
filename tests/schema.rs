//! The JSON Schema for editors: the shipped copy is current, every diagram and library file
//! validates against it, and it refuses what blocksim refuses (it is not vacuous).

mod common;

use std::path::{Path, PathBuf};

use blocksim::diagram::json_schema::diagram_schema;
use serde_json::Value;

fn yaml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            yaml_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "yaml") {
            out.push(path);
        }
    }
}

fn as_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_saphyr::from_str_with_options(&text, blocksim::diagram::load::yaml_options())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_shipped_schema_is_the_generated_one() {
    let shipped: Value = serde_json::from_str(
        &std::fs::read_to_string(common::path("docs/blocksim.schema.json")).unwrap(),
    )
    .unwrap();
    assert!(
        shipped == diagram_schema(),
        "docs/blocksim.schema.json is stale: run `cargo run --release -- schema > docs/blocksim.schema.json`"
    );
}

#[test]
fn every_diagram_and_library_file_validates() {
    let validator =
        jsonschema::validator_for(&diagram_schema()).expect("the schema is valid JSON Schema");
    let mut files = Vec::new();
    yaml_files(&common::path("diagrams"), &mut files);
    yaml_files(&common::path("blocks"), &mut files);
    assert!(files.len() >= 10, "only {} files", files.len());
    for file in files {
        let doc = as_json(&file);
        let errors: Vec<String> = validator
            .iter_errors(&doc)
            .map(|e| format!("{} at {}", e, e.instance_path))
            .collect();
        assert!(
            errors.is_empty(),
            "{}: {}",
            file.display(),
            errors.join("; ")
        );
    }
}

#[test]
fn the_schema_refuses_unknown_types_parameters_and_keys() {
    let validator = jsonschema::validator_for(&diagram_schema()).unwrap();
    for bad in [
        "blocksim: 1\nblocks: {x: {type: integrater}}\n",
        "blocksim: 1\nblocks: {g: {type: gain, params: {kk: 2}}}\n",
        "blocksim: 1\nblocks: {p: {type: polynomial}}\n",
        "blocksim: 1\nblocks: {f: {type: trig, params: {fn: sinn}}}\n",
        "blocksim: 1\nblokcs: {}\n",
    ] {
        let doc: Value = serde_saphyr::from_str(bad).unwrap();
        assert!(!validator.is_valid(&doc), "accepted:\n{bad}");
    }
    let good: Value =
        serde_saphyr::from_str("blocksim: 1\nblocks: {g: {type: gain, params: {k: \"2*m\"}}}\n")
            .unwrap();
    assert!(validator.is_valid(&good));
}
