//! Reading one YAML file into a [`DiagramFile`], with located errors.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::schema::{DiagramFile, FORMAT_VERSION, Spanned};
use crate::error::{DiagramError, Loc, Result, SourceFile};

/// Files larger than this are refused before parsing (a diagram is hand-written text).
pub const MAX_FILE_BYTES: usize = 16 << 20;

/// A parsed diagram file with its source kept for error messages.
#[derive(Debug)]
pub struct LoadedFile {
    /// The text and path, for snippets.
    pub source: Arc<SourceFile>,
    /// The parsed content.
    pub diagram: DiagramFile,
    /// The folder holding the file (subsystem paths are relative to it).
    pub dir: PathBuf,
}

impl LoadedFile {
    /// The location of a spanned value of this file.
    pub fn loc<T>(&self, value: &Spanned<T>) -> Option<Loc> {
        Loc::from_saphyr(&self.source, value.referenced)
    }
}

/// Reads and parses the diagram file at `path`.
pub fn load_file(path: &Path) -> Result<LoadedFile> {
    let bytes = std::fs::read(path).map_err(|e| {
        DiagramError::general(format!("cannot read diagram `{}`: {e}", path.display()))
    })?;
    if bytes.len() > MAX_FILE_BYTES {
        return Err(DiagramError::general(format!(
            "`{}` is {} bytes; a diagram file may have at most {MAX_FILE_BYTES} bytes",
            path.display(),
            bytes.len()
        )));
    }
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
    let dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let file = LoadedFile {
        source,
        diagram,
        dir,
    };
    check_version(&file)?;
    Ok(file)
}

/// The YAML reading rules: YAML 1.2 booleans (only `true`/`false`, so `unit: N` or a fuzzy set
/// called `N` stays text, as in editors), duplicate keys refused, no snippet in errors (we draw
/// our own).
pub fn yaml_options() -> serde_saphyr::Options {
    let mut options = serde_saphyr::Options::default();
    options.with_snippet = false;
    options.strict_booleans = true;
    options
}

fn check_version(file: &LoadedFile) -> Result<()> {
    match &file.diagram.blocksim {
        None => Err(DiagramError::at(
            Some(&Loc::line_start(&file.source, 1)),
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
    let raw = error.without_snippet().to_string();
    let message = strip_location_prefix(&raw);
    let message = message
        .split(", set DuplicateKeyPolicy")
        .next()
        .unwrap_or(message);
    let message = strip_location_suffix(message).trim();
    let loc = error.location().and_then(|l| Loc::from_saphyr(source, l));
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
