//! Reading one YAML file into a [`DiagramFile`], with located errors.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use super::schema::{DiagramFile, FORMAT_VERSION, Spanned};
use crate::error::{DiagramError, Loc, Result, SourceFile};

pub use crate::files::MAX_FILE_BYTES;

/// A parsed diagram file with its source kept for error messages.
#[derive(Debug)]
pub struct LoadedFile {
    /// The text and path, for snippets.
    pub source: Arc<SourceFile>,
    /// The parsed content.
    pub diagram: DiagramFile,
    /// The folder holding the file, canonical (subsystem paths are relative to it, however the
    /// file's own path was typed).
    pub dir: PathBuf,
    /// Its parameters' expressions as compiled by a first resolution, by name (a sweep's runs
    /// evaluate them again with other values).
    formulas: Mutex<HashMap<String, Arc<ParameterFormula>>>,
}

/// A parameter's expression, compiled: the names it reads, in the order of its slots.
#[derive(Debug)]
pub struct ParameterFormula {
    /// The names its slots read.
    pub reads: Vec<String>,
    /// The expression.
    pub expr: crate::expr::Expr,
}

impl LoadedFile {
    /// The location of a spanned value of this file.
    pub fn loc<T>(&self, value: &Spanned<T>) -> Option<Loc> {
        Loc::from_saphyr(&self.source, value.referenced)
    }

    /// The compiled expression of the file's parameter `name`, if a resolution kept one.
    pub fn parameter_formula(&self, name: &str) -> Option<Arc<ParameterFormula>> {
        self.formulas.lock().ok()?.get(name).cloned()
    }

    /// Keeps the compiled expression of the file's parameter `name` (as the file declares it).
    pub fn keep_parameter_formula(&self, name: &str, formula: ParameterFormula) {
        if let Ok(mut formulas) = self.formulas.lock() {
            formulas.insert(name.to_string(), Arc::new(formula));
        }
    }
}

/// Reads and parses the diagram file at `path` (a regular file of at most [`MAX_FILE_BYTES`]).
pub fn load_file(path: &Path) -> Result<LoadedFile> {
    parse_bytes(path, read_diagram(path)?)
}

/// The bytes of the diagram file at `path`.
fn read_diagram(path: &Path) -> Result<Vec<u8>> {
    crate::files::read_limited(path, MAX_FILE_BYTES, "diagram").map_err(DiagramError::general)
}

/// Parsed diagram files kept across the runs of a sweep, so that each file is parsed once:
/// keyed by the path as named and a hash of the bytes read, so a file edited meanwhile is
/// parsed again.
#[derive(Debug, Default)]
pub struct ParsedFiles(Mutex<HashMap<(PathBuf, String), Arc<LoadedFile>>>);

impl ParsedFiles {
    /// The file at `path`, parsed now or taken from an earlier parse of the same bytes.
    pub fn load(&self, path: &Path) -> Result<Arc<LoadedFile>> {
        let bytes = read_diagram(path)?;
        let key = (path.to_path_buf(), crate::files::content_hash(&bytes));
        let parsed = |files: &Self| files.0.lock().ok()?.get(&key).cloned();
        if let Some(hit) = parsed(self) {
            return Ok(hit);
        }
        let file = Arc::new(parse_bytes(path, bytes)?);
        if let Ok(mut files) = self.0.lock() {
            files.insert(key, file.clone());
        }
        Ok(file)
    }
}

/// Parses the bytes of a diagram file read from `path`.
fn parse_bytes(path: &Path, bytes: Vec<u8>) -> Result<LoadedFile> {
    let text = String::from_utf8(bytes).map_err(|e| {
        DiagramError::general(format!(
            "`{}` is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse_str(path, text)
}

/// Parses diagram text as if read from `path` (which only names it in messages and anchors
/// relative subsystem paths).
pub fn parse_str(path: &Path, text: String) -> Result<LoadedFile> {
    let source = SourceFile::new(path, text);
    let options = yaml_options();
    let diagram: DiagramFile = serde_saphyr::from_str_with_options(source.text(), options)
        .map_err(|e| yaml_error(&source, &e))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    let file = LoadedFile {
        source,
        diagram,
        dir,
        formulas: Mutex::default(),
    };
    check_version(&file)?;
    Ok(file)
}

/// The most YAML nodes (mappings, sequences, scalars) one file may have: about 300 000 blocks.
pub const MAX_YAML_NODES: usize = 2_000_000;

/// The YAML reading rules: YAML 1.2 booleans (only `true`/`false`, so `unit: N` or a fuzzy set
/// called `N` stays text, as in editors), duplicate keys refused, no snippet in errors (we draw
/// our own), and the parser's budget (anchors, aliases, depth) with room for large diagrams.
pub fn yaml_options() -> serde_saphyr::Options {
    let mut options = serde_saphyr::Options::default();
    options.with_snippet = false;
    options.strict_booleans = true;
    let mut budget = options.budget.clone().unwrap_or_default();
    budget.max_nodes = MAX_YAML_NODES;
    budget.max_events = 2 * MAX_YAML_NODES;
    options.budget = Some(budget);
    options
}

/// The message for a breached parser budget (a billion-laughs file, too many nodes): which
/// limit, and what to do.
fn budget_message(error: &serde_saphyr::Error) -> Option<String> {
    use serde_saphyr::Error;
    use serde_saphyr::budget::BudgetBreach;
    let mut e = error;
    let breach = loop {
        match e {
            Error::AliasError { error, .. } | Error::WithSnippet { error, .. } => e = error,
            Error::Budget { breach, .. } => break breach,
            _ => return None,
        }
    };
    let budget = yaml_options().budget.unwrap_or_default();
    let limit = match breach {
        BudgetBreach::Nodes { .. } => format!("more than {} YAML nodes", budget.max_nodes),
        BudgetBreach::Events { .. } => format!("more than {} YAML events", budget.max_events),
        BudgetBreach::Aliases { .. } => {
            format!("more than {} aliases (`*name`)", budget.max_aliases)
        }
        BudgetBreach::Anchors { .. } => {
            format!("more than {} anchors (`&name`)", budget.max_anchors)
        }
        BudgetBreach::RecordedAnchorEvents { .. } => format!(
            "more than {} copies of anchored content (each alias `*name` copies its anchor)",
            budget.max_recorded_anchor_events
        ),
        BudgetBreach::Depth { .. } => format!("nesting deeper than {} levels", budget.max_depth),
        other => format!("more than a YAML reading limit allows ({other:?})"),
    };
    Some(format!(
        "the file has {limit}, the most blocksim reads from one file (aliases count each time they are used); split the diagram into subsystem files (`use:`)"
    ))
}

fn check_version(file: &LoadedFile) -> Result<()> {
    match &file.diagram.blocksim {
        None => Err(DiagramError::at(
            Some(&Loc::line_start(&file.source, 1).alone()),
            "missing `blocksim:` format version",
        )
        .with_help(format!("start the file with `blocksim: {FORMAT_VERSION}`"))),
        Some(v) if v.value != FORMAT_VERSION => Err(DiagramError::at(
            file.loc(v).as_ref(),
            format!(
                "format version {} is not supported; this blocksim reads version {FORMAT_VERSION}",
                v.value
            ),
        )
        .with_help(if v.value > FORMAT_VERSION {
            "the file was written for a newer blocksim: upgrade blocksim".to_string()
        } else {
            format!("write `blocksim: {FORMAT_VERSION}`")
        })),
        Some(_) => Ok(()),
    }
}

/// Turns a serde-saphyr error into a located diagram error, keeping its message but not its
/// own `line N column M:` prefix or its advice about parser options.
fn yaml_error(source: &Arc<SourceFile>, error: &serde_saphyr::Error) -> DiagramError {
    let loc = error
        .location()
        .and_then(|l| Loc::from_saphyr(source, l))
        .map(Loc::alone);
    if let Some(message) = budget_message(error) {
        return DiagramError::at(loc.as_ref(), format!("invalid diagram: {message}"));
    }
    let raw = error.without_snippet().to_string();
    let message = strip_location_prefix(&raw);
    let message = message
        .split(", set DuplicateKeyPolicy")
        .next()
        .unwrap_or(message);
    let message = strip_location_suffix(message).trim();
    DiagramError::at(loc.as_ref(), format!("invalid diagram: {message}"))
}

/// Drops a trailing ` at line N, column M` (the location is shown separately).
fn strip_location_suffix(text: &str) -> &str {
    match text.rfind(" at line ") {
        Some(i) if text[i..].contains(", column ") => &text[..i],
        _ => text,
    }
}

fn strip_location_prefix(raw: &str) -> &str {
    let text = raw.strip_prefix("error: ").unwrap_or(raw);
    if text.starts_with("line ")
        && let Some(i) = text.find(": ")
        && text[..i].contains("column")
    {
        return &text[i + 2..];
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<LoadedFile> {
        parse_str(Path::new("t.yaml"), text.to_string())
    }

    #[test]
    fn duplicate_keys_are_located() {
        let err = parse("blocksim: 1\nblocks: {}\nblocks: {}\n").unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("t.yaml:3:1: "), "{text}");
        assert!(text.contains("duplicate"), "{text}");
        assert!(!text.contains("DuplicateKeyPolicy"), "{text}");
    }

    #[test]
    fn unknown_keys_are_refused_with_the_known_ones() {
        let err = parse("blocksim: 1\nblokcs: {}\n").unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("t.yaml:2:1: "), "{text}");
        assert!(
            text.contains("unknown field `blokcs`") && text.contains("`blocks`"),
            "{text}"
        );
    }

    #[test]
    fn version_is_required_and_checked() {
        assert!(
            parse("name: x\n")
                .unwrap_err()
                .to_string()
                .contains("missing `blocksim:`")
        );
        let err = parse("blocksim: 2\n").unwrap_err();
        assert!(
            err.to_string().starts_with("t.yaml:1:11: format version 2"),
            "{err}"
        );
    }

    #[test]
    fn yaml_syntax_errors_are_located() {
        let err = parse("blocksim: 1\nblocks: [\n").unwrap_err();
        assert!(err.loc.is_some(), "{err}");
        assert!(err.to_string().contains("invalid diagram"), "{err}");
    }
}
