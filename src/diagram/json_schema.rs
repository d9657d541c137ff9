//! A JSON Schema of the diagram format, for editors (`blocksim schema`): generated from the serde
//! types with schemars, then given the block catalogue — the `type:` names as an enum and, per
//! type, its parameters (with kinds, units, defaults and descriptions) and its ports.
//!
//! Put `# yaml-language-server: $schema=<path or URL of docs/blocksim.schema.json>` on the first
//! line of a diagram and VS Code (with the YAML extension) completes and checks it.

use serde_json::{Map, Value, json};

use super::schema::DiagramFile;
use crate::blocks::{BlockType, ParamDefault, ParamKind, registry};

/// The schema as JSON.
pub fn diagram_schema() -> Value {
    let mut schema = schemars::schema_for!(DiagramFile).to_value();
    schema["$id"] = json!("https://blocksim.dev/schema/diagram-1.json");
    schema["title"] = json!("blocksim diagram, format version 1");
    if let Some(entry) = schema.pointer_mut("/$defs/BlockEntry") {
        let names: Vec<&str> = registry().iter().map(|t| t.name).collect();
        entry["properties"]["type"] = json!({
            "description": "a primitive block type (`blocksim blocks` lists them)",
            "enum": names,
        });
        entry["allOf"] = Value::Array(registry().iter().map(type_rule).collect());
    }
    schema
}

/// `if type is T then params follow T's declarations`.
fn type_rule(t: &BlockType) -> Value {
    let mut params = Map::new();
    for p in t.params {
        let mut s = kind_schema(p.kind);
        let default = match p.default {
            ParamDefault::Value(v) => format!("; default {v}"),
            ParamDefault::Required { example } => format!("; required, e.g. {example}"),
            ParamDefault::Absent => "; optional".to_string(),
        };
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", p.unit)
        };
        s["description"] = json!(format!("{}{unit}{default}", p.doc));
        params.insert(p.name.to_string(), s);
    }
    let required: Vec<&str> = t
        .params
        .iter()
        .filter(|p| matches!(p.default, ParamDefault::Required { .. }))
        .map(|p| p.name)
        .collect();
    let ports = t.example().map(|b| b.spec()).ok();
    let (inputs, outputs): (Vec<String>, Vec<String>) =
        ports.map_or((Vec::new(), Vec::new()), |s| {
            (
                s.inputs
                    .iter()
                    .map(|p| format!("{} ({} {})", p.name, p.width, p.unit))
                    .collect(),
                s.outputs
                    .iter()
                    .map(|p| format!("{} ({} {})", p.name, p.width, p.unit))
                    .collect(),
            )
        });
    let mut then = json!({
        "description": format!(
            "{}: {}. Inputs: {}. Outputs: {}.",
            t.name,
            t.summary.trim_end_matches('.'),
            if inputs.is_empty() { "none".to_string() } else { inputs.join(", ") },
            if outputs.is_empty() { "none".to_string() } else { outputs.join(", ") },
        ),
        "properties": {
            "params": {"type": "object", "properties": params, "additionalProperties": false}
        },
        "x-ports": {"inputs": inputs, "outputs": outputs},
    });
    if !required.is_empty() {
        then["required"] = json!(["params"]);
        then["properties"]["params"]["required"] = json!(required);
    }
    json!({
        "if": {"properties": {"type": {"const": t.name}}, "required": ["type"]},
        "then": then,
    })
}

fn kind_schema(kind: ParamKind) -> Value {
    let number = json!({"anyOf": [{"type": "number"}, {"type": "string"}]});
    match kind {
        ParamKind::Number | ParamKind::Integer => number,
        ParamKind::Bool => json!({"type": "boolean"}),
        ParamKind::Text => json!({"type": "string"}),
        ParamKind::Choice(words) => json!({"enum": words}),
        ParamKind::Vector => json!({"anyOf": [number, {"type": "array", "items": number}]}),
        ParamKind::Matrix => json!({"anyOf": [
            number,
            {"type": "array", "items": {"anyOf": [number, {"type": "array", "items": number}]}}
        ]}),
        ParamKind::Tree => json!({}),
        ParamKind::File => json!({"type": "string", "minLength": 1}),
        ParamKind::Names => json!({"anyOf": [
            {"type": "string"}, {"type": "array", "items": {"type": "string"}}
        ]}),
        ParamKind::Formulas => json!({"anyOf": [
            number, {"type": "array", "items": number, "minItems": 1}
        ]}),
    }
}
