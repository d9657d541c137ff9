//! The command-line commands, as library functions that return what to print and the exit
//! status (`src/main.rs` only parses arguments). Exit statuses: 0 ok, 1 diagram or model error,
//! 2 usage error, 3 the simulation failed numerically, 130 interrupted.

pub mod catalogue;
pub mod export_fmu;
pub mod run;
pub mod search;
pub mod sweep;

use std::path::Path;

use crate::diagram::Overrides;
use crate::error::DiagramError;
use crate::metrics::MetricSet;
use crate::pipeline::Checked;

/// What a command wants printed, and its exit status.
#[derive(Debug)]
pub struct Exit {
    /// Process exit status.
    pub code: u8,
    /// Text for standard output.
    pub stdout: Option<String>,
    /// Text for standard error.
    pub stderr: Option<String>,
    /// A located error, rendered with its snippet on standard error.
    pub diagnostic: Option<DiagramError>,
}

impl Exit {
    /// Success with text on standard output.
    pub fn stdout(code: u8, text: String) -> Self {
        Self {
            code,
            stdout: Some(text),
            stderr: None,
            diagnostic: None,
        }
    }

    /// A status with a message on standard error.
    pub fn message(code: u8, text: String) -> Self {
        Self {
            code,
            stdout: None,
            stderr: Some(text),
            diagnostic: None,
        }
    }

    /// A diagram error (status 1).
    pub fn diagram(error: DiagramError) -> Self {
        Self {
            code: 1,
            stdout: None,
            stderr: None,
            diagnostic: Some(error),
        }
    }
}

/// `blocksim check`: validate the diagram (and its metrics) and print the schedule.
pub fn check(path: &Path, overrides: &Overrides) -> Exit {
    let checked = match Checked::load(path, overrides) {
        Ok(c) => c,
        Err(e) => return Exit::diagram(e),
    };
    let lines = checked.schedule_lines();
    let n_conn = checked.flat.connections.len();
    let (model, info) = checked.compile();
    if let Err(e) = MetricSet::new(&info, &model) {
        return Exit::diagram(e);
    }
    if let Err(e) = run::log_columns(&model, &info, &[]) {
        return Exit::diagram(e);
    }
    let mut text = format!(
        "ok: `{}`: {} blocks, {} connections, {} continuous and {} discrete states, {} steps of {} s ({})\n",
        info.name,
        model.blocks.len(),
        n_conn,
        model.n_states(),
        model.n_discrete(),
        info.solver.steps(),
        info.solver.dt,
        info.solver.method.name()
    );
    if !info.interface.is_empty() {
        text.push_str("interface:\n");
        for port in &info.interface {
            let (direction, detail) = match port.direction {
                crate::diagram::Direction::Input => {
                    ("input ", format!("default {:?}", port.default))
                }
                crate::diagram::Direction::Output => ("output", format!("from {}", port.signal)),
            };
            text.push_str(&format!(
                "  {direction}  {}  width {}  [{}]  {detail}\n",
                port.name, port.width, port.unit
            ));
        }
    }
    text.push_str("schedule:\n");
    for (i, line) in lines.iter().enumerate() {
        text.push_str(&format!("  {:>4}  {line}\n", i + 1));
    }
    Exit::stdout(0, text)
}

/// `blocksim signals`: every loggable signal of the flattened diagram.
pub fn signals(path: &Path, overrides: &Overrides) -> Exit {
    let (model, _) = match crate::pipeline::build(path, overrides) {
        Ok(m) => m,
        Err(e) => return Exit::diagram(e),
    };
    let mut text = String::new();
    for s in &model.signals {
        text.push_str(&format!(
            "{}  width {}  [{}]  {}\n",
            s.name, s.slot.len, s.unit, s.doc
        ));
    }
    for (alias, signal, index) in &model.aliases {
        let target = &model.signals[*signal].name;
        let target = index.map_or(target.clone(), |k| format!("{target}[{k}]"));
        text.push_str(&format!("{alias}  = {target}\n"));
    }
    Exit::stdout(0, text)
}

/// `blocksim graph`: the diagram as Graphviz DOT, or rendered to SVG through `dot`.
pub fn graph(path: &Path, overrides: &Overrides, format: &str) -> Exit {
    let checked = match Checked::load(path, overrides) {
        Ok(c) => c,
        Err(e) => return Exit::diagram(e),
    };
    let dot = checked.dot();
    match format {
        "dot" => Exit::stdout(0, dot),
        "svg" => match render_svg(&dot) {
            Ok(svg) => Exit::stdout(0, svg),
            Err(m) => Exit::message(1, m),
        },
        other => Exit::message(2, format!("unknown graph format `{other}`; use dot or svg")),
    }
}

/// Renders DOT text to SVG with Graphviz's `dot`, when it is installed.
pub fn render_svg(dot: &str) -> Result<String, String> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new("dot")
        .arg("-Tsvg")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|_| {
            "Graphviz's `dot` is not installed, so the diagram cannot be rendered to SVG; install Graphviz (`apt-get install graphviz`) or use `--format dot` and render it elsewhere".to_string()
        })?;
    child
        .stdin
        .take()
        .ok_or("cannot write to `dot`")?
        .write_all(dot.as_bytes())
        .map_err(|e| format!("cannot write to `dot`: {e}"))?;
    let out = child
        .wait_with_output()
        .map_err(|e| format!("`dot` failed: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "`dot` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8(out.stdout).map_err(|e| format!("`dot` wrote non-UTF-8 output: {e}"))
}
