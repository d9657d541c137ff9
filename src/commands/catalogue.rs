//! `blocksim blocks [TYPE]`: the block catalogue — every type by family, or one type's ports
//! (with widths and units), parameters (with kinds, units, defaults) and documentation.

use super::Exit;
use crate::blocks::{BlockType, Family, Feedthrough, ParamDefault, ParamKind, registry};
use crate::suggest::did_you_mean;

/// The catalogue listing, or one type's page.
pub fn blocks(name: Option<&str>) -> Exit {
    match name {
        None => Exit::stdout(0, listing()),
        Some(name) => match registry().iter().find(|t| t.name == name) {
            Some(t) => Exit::stdout(0, page(t)),
            None => Exit::message(
                1,
                format!(
                    "unknown block type `{name}`{}; `blocksim blocks` lists them all",
                    did_you_mean(name, registry().iter().map(|t| t.name))
                ),
            ),
        },
    }
}

/// The whole catalogue as one Markdown page (`docs/blocks.md`): an index by family, then every
/// type's page.
pub fn markdown() -> String {
    let mut text = String::from(
        "# Block catalogue\n\nEvery block type, generated from the registry by `blocksim blocks --markdown` \
         (`tests/cli.rs` checks that this page is current). Units in brackets; `-` is the unit \
         of whatever signal is wired in.\n",
    );
    let mut family: Option<Family> = None;
    for t in registry() {
        if family != Some(t.family) {
            text.push_str(&format!("\n## {}\n\n", t.family));
            family = Some(t.family);
        }
        text.push_str(&format!("- [`{}`](#{}): {}\n", t.name, t.name, t.summary));
    }
    for t in registry() {
        text.push_str(&format!("\n### {}\n\n```text\n{}```\n", t.name, page(t)));
    }
    text
}

fn listing() -> String {
    let mut text = String::new();
    let mut family: Option<Family> = None;
    for t in registry() {
        if family != Some(t.family) {
            text.push_str(&format!("\n{}\n", t.family));
            family = Some(t.family);
        }
        text.push_str(&format!("  {:<20} {}\n", t.name, t.summary));
    }
    text.push_str("\n`blocksim blocks TYPE` shows a type's ports, parameters and documentation.\n");
    text.trim_start().to_string()
}

/// The full documentation page of one block type.
pub fn page(t: &BlockType) -> String {
    let mut text = format!("{} ({}): {}\n", t.name, t.family, t.summary);
    if !t.doc.is_empty() {
        text.push_str(&format!("\n{}\n", t.doc.trim_end()));
    }
    text.push_str("\nparameters:\n");
    if t.params.is_empty() {
        text.push_str("  (none)\n");
    }
    for p in t.params {
        let default = match p.default {
            ParamDefault::Value(v) => format!("default {v}"),
            ParamDefault::Required { example } => format!("required, e.g. {example}"),
            ParamDefault::Absent => "optional".to_string(),
        };
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", p.unit)
        };
        text.push_str(&format!(
            "  {}{unit} ({}; {default})\n      {}\n",
            p.name,
            p.kind.describe(),
            p.doc
        ));
    }
    if t.params.iter().any(|p| p.kind == ParamKind::Formulas) {
        text.push_str("\nexpressions:\n");
        text.push_str(&crate::expr::reference());
    }
    match t.example() {
        Ok(block) => {
            let spec = block.spec();
            text.push_str("\nports (as built from the defaults and examples above):\n");
            for p in &spec.inputs {
                let optional = p.default.map_or(String::new(), |v| {
                    format!(", optional: {v} when unconnected")
                });
                text.push_str(&format!(
                    "  in   {} (width {}, {}{optional}) {}\n",
                    p.name, p.width, p.unit, p.doc
                ));
            }
            for (o, p) in spec.outputs.iter().enumerate() {
                let direct: Vec<&str> = (0..spec.inputs.len())
                    .filter(|i| spec.feedthrough.depends(o, *i))
                    .map(|i| spec.inputs[i].name.as_str())
                    .collect();
                let reads = if direct.is_empty() {
                    String::new()
                } else {
                    format!("; reads {} directly", direct.join(", "))
                };
                text.push_str(&format!(
                    "  out  {} (width {}, {}{reads}) {}\n",
                    p.name, p.width, p.unit, p.doc
                ));
            }
            text.push_str(&format!(
                "\nstates: {} continuous, {} discrete; feedthrough: {}\n",
                spec.n_states,
                spec.n_discrete,
                match spec.feedthrough {
                    Feedthrough::None => "none",
                    Feedthrough::All => "all outputs read all inputs",
                    Feedthrough::PerOutput(_) => "per output (see ports)",
                }
            ));
        }
        Err(e) => text.push_str(&format!("\n(cannot show ports: {e})\n")),
    }
    text
}
