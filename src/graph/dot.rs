//! Graphviz DOT of a wired diagram: one record node per block (inputs on the left, outputs on
//! the right, the block's type under its name), one cluster per subsystem instance, one edge per
//! wire labelled with its signal name, blocks coloured by family.

use std::fmt::Write;

use super::build::{Driver, Wiring};
use crate::blocks::Family;
use crate::diagram::FlatDiagram;

/// The fill colour of a block family (a light palette that prints well).
pub fn family_colour(family: Family) -> &'static str {
    match family {
        Family::Sources => "#d8ecd2",
        Family::Math => "#dde6f5",
        Family::Nonlinear => "#e8def5",
        Family::Routing => "#eeeeee",
        Family::Continuous => "#f7e3c8",
        Family::Discrete => "#f5d6d6",
        Family::Sinks => "#f3f0c4",
        Family::Vehicle => "#cfe9ee",
        Family::Fuzzy => "#f4d9ec",
    }
}

fn escape(text: &str) -> String {
    text.chars()
        .flat_map(|c| match c {
            '{' | '}' | '|' | '<' | '>' | '"' | '\\' => vec!['\\', c],
            c => vec![c],
        })
        .collect()
}

/// `text` as a DOT quoted string, quotes and backslashes escaped, so that no name (a file name ending in
/// a backslash, say) can end the string early.
fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

fn node_id(path: &str) -> String {
    quoted(path)
}

/// The DOT text of the diagram.
pub fn to_dot(flat: &FlatDiagram, wiring: &Wiring) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quoted(&flat.info.name));
    let _ = writeln!(
        out,
        "  rankdir=LR;\n  node [shape=record, style=filled, fontname=\"Helvetica\", fontsize=10];\n  edge [fontname=\"Helvetica\", fontsize=8];"
    );
    let mut open: Vec<String> = Vec::new();
    let mut order: Vec<usize> = (0..flat.blocks.len()).collect();
    order.sort_by(|a, b| flat.blocks[*a].path.cmp(&flat.blocks[*b].path));
    for b in order {
        let block = &flat.blocks[b];
        let parents: Vec<&str> = block.path.split('.').collect();
        let prefixes: Vec<String> = (1..parents.len()).map(|k| parents[..k].join(".")).collect();
        while open.last().is_some_and(|o| !prefixes.contains(o)) {
            open.pop();
            let _ = writeln!(out, "{}}}", "  ".repeat(open.len() + 1));
        }
        for prefix in prefixes.iter().skip(open.len()) {
            let indent = "  ".repeat(open.len() + 1);
            let label = flat
                .info
                .subsystems
                .iter()
                .find(|s| &s.path == prefix)
                .map(|s| {
                    let file = s
                        .file
                        .file_name()
                        .map_or(String::new(), |f| f.to_string_lossy().into_owned());
                    match &s.variant {
                        Some(v) => format!("{prefix} ({file}, variant {v})"),
                        None => format!("{prefix} ({file})"),
                    }
                })
                .unwrap_or_else(|| prefix.clone());
            let _ = writeln!(
                out,
                "{indent}subgraph {} {{\n{indent}  label={}; style=rounded; color=\"#888888\";",
                quoted(&format!("cluster_{prefix}")),
                quoted(&label)
            );
            open.push(prefix.clone());
        }
        let spec = &wiring.specs[b];
        let ports = |names: Vec<String>, tag: char| -> String {
            names
                .iter()
                .enumerate()
                .map(|(i, n)| format!("<{tag}{i}> {}", escape(n)))
                .collect::<Vec<_>>()
                .join("|")
        };
        let ins = ports(spec.inputs.iter().map(|p| p.name.clone()).collect(), 'i');
        let outs = ports(spec.outputs.iter().map(|p| p.name.clone()).collect(), 'o');
        let short = parents.last().copied().unwrap_or("");
        let mut fields = Vec::new();
        if !ins.is_empty() {
            fields.push(format!("{{{ins}}}"));
        }
        fields.push(format!(
            "{}\\n({})",
            escape(short),
            escape(block.block_type.name)
        ));
        if !outs.is_empty() {
            fields.push(format!("{{{outs}}}"));
        }
        let _ = writeln!(
            out,
            "{}{} [label=\"{{{}}}\", fillcolor=\"{}\", tooltip={}];",
            "  ".repeat(open.len() + 1),
            node_id(&block.path),
            fields.join("|"),
            family_colour(block.block_type.family),
            quoted(&block.path)
        );
    }
    while open.pop().is_some() {
        let _ = writeln!(out, "{}}}", "  ".repeat(open.len() + 1));
    }
    for (b, drivers) in wiring.drivers.iter().enumerate() {
        for (i, driver) in drivers.iter().enumerate() {
            if let Driver::Output { block, port, index } = driver {
                let name = format!(
                    "{}.{}{}",
                    flat.blocks[*block].path,
                    wiring.specs[*block].outputs[*port].name,
                    index.map_or(String::new(), |k| format!("[{k}]"))
                );
                let _ = writeln!(
                    out,
                    "  {}:o{port} -> {}:i{i} [label={}];",
                    node_id(&flat.blocks[*block].path),
                    node_id(&flat.blocks[b].path),
                    quoted(&name)
                );
            }
        }
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::quoted;

    #[test]
    fn quoted_strings_cannot_be_ended_by_a_name() {
        assert_eq!(quoted(r"a\"), r#""a\\""#);
        assert_eq!(quoted(r#"say "hi""#), r#""say \"hi\"""#);
    }
}
