//! Errors that reach the user: located in a YAML file (line, column, with a snippet) or named by
//! block and port, each with what is wrong and what would be right.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use miette::{Diagnostic, LabeledSpan, NamedSource, SourceCode};

/// A loaded YAML file: its path as the user wrote it and its text, kept for error snippets.
#[derive(Debug)]
pub struct SourceFile {
    /// Path as shown in messages.
    pub path: PathBuf,
    /// The text, as a miette source.
    pub source: NamedSource<String>,
}

impl SourceFile {
    /// A source file from its path and text.
    pub fn new(path: &Path, text: String) -> Arc<Self> {
        Arc::new(Self {
            path: path.to_path_buf(),
            source: NamedSource::new(path.display().to_string(), text),
        })
    }

    /// The file's text.
    pub fn text(&self) -> &str {
        self.source.inner()
    }
}

/// A place in a YAML file.
#[derive(Debug, Clone)]
pub struct Loc {
    /// The file.
    pub file: Arc<SourceFile>,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Byte offset of the start.
    pub offset: usize,
    /// Length in bytes (at least 1 for the snippet's caret).
    pub len: usize,
    /// Whether the snippet shows this line alone: the file did not parse as a diagram (it may
    /// be any file at all, so nothing more of it is echoed).
    pub alone: bool,
}

impl Loc {
    /// The location of a serde-saphyr value in `file`.
    pub fn from_saphyr(file: &Arc<SourceFile>, loc: serde_saphyr::Location) -> Option<Self> {
        if loc.line() == 0 {
            return None;
        }
        let span = loc.span();
        let text = file.text();
        let offset = span
            .byte_offset()
            .map(|o| o as usize)
            .unwrap_or_else(|| offset_of(text, loc.line() as usize, loc.column() as usize));
        let offset = offset.min(text.len());
        let len = span.byte_len().map_or(1, |l| l as usize).max(1);
        Some(Self {
            file: file.clone(),
            line: loc.line() as usize,
            column: loc.column() as usize,
            offset,
            len: len.min(text.len() - offset),
            alone: false,
        })
    }

    /// The same place, shown without the lines around it.
    pub fn alone(mut self) -> Self {
        self.alone = true;
        self
    }

    /// The start of line `line` (1-based) of `file`.
    pub fn line_start(file: &Arc<SourceFile>, line: usize) -> Self {
        let offset = offset_of(file.text(), line, 1);
        Self {
            file: file.clone(),
            line,
            column: 1,
            offset,
            len: usize::from(offset < file.text().len()),
            alone: false,
        }
    }
}

fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let line_start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let rest = &text[line_start.min(text.len())..];
    line_start
        + rest
            .char_indices()
            .nth(column.saturating_sub(1))
            .map_or(rest.len(), |(i, _)| i)
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}",
            self.file.path.display(),
            self.line,
            self.column
        )
    }
}

/// The part of a file that an error shows: the error's line, cut to a window around the column
/// when it is long, and (unless the place is [`Loc::alone`]) the lines around it; every other
/// line is left blank so that line numbers stay right. It keeps a snippet small whatever the file
/// holds (miette panics on a caret past column 65 535).
#[derive(Debug, Clone)]
struct Snippet {
    source: NamedSource<String>,
    offset: usize,
    len: usize,
}

/// Lines longer than this (bytes) are cut to a window around the error's column.
const SNIPPET_LINE_BYTES: usize = 160;
/// Lines shown before and after the error's line.
const SNIPPET_CONTEXT: usize = 2;

impl Snippet {
    fn of(loc: &Loc) -> Self {
        let text = loc.file.text();
        let offset = loc.offset.min(text.len());
        let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
        let context = if loc.alone { 0 } else { SNIPPET_CONTEXT };
        let first = loc.line.saturating_sub(context).max(1);
        let mut out = "\n".repeat(first - 1);
        let (mut new_offset, mut new_len) = (0, 1);
        let lines = text
            .split_inclusive('\n')
            .skip(first - 1)
            .take(loc.line - first + 1 + context);
        let mut start = text
            .split_inclusive('\n')
            .take(first - 1)
            .map(str::len)
            .sum::<usize>();
        for line in lines {
            let body = line.trim_end_matches(['\n', '\r']);
            if start == line_start {
                let col = offset - start;
                let (from, to) = window(body, col);
                let cut_before = from > 0;
                if cut_before {
                    out.push('…');
                }
                new_offset = out.len() + col.min(to) - from;
                new_len = loc.len.min(to.saturating_sub(col)).max(1);
                out.push_str(&body[from..to]);
                if to < body.len() {
                    out.push('…');
                }
            } else {
                let (_, to) = window(body, 0);
                out.push_str(&body[..to]);
            }
            out.push('\n');
            start += line.len();
        }
        new_len = new_len
            .min(out.len().saturating_sub(new_offset))
            .max(usize::from(new_offset < out.len()));
        Self {
            source: NamedSource::new(loc.file.path.display().to_string(), out),
            offset: new_offset,
            len: new_len,
        }
    }
}

/// The byte range of `line` to show around byte `col`: all of it when short, else a window of
/// about [`SNIPPET_LINE_BYTES`] on character boundaries.
fn window(line: &str, col: usize) -> (usize, usize) {
    if line.len() <= SNIPPET_LINE_BYTES {
        return (0, line.len());
    }
    let boundary = |mut i: usize| {
        i = i.min(line.len());
        while !line.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let from = boundary(col.saturating_sub(SNIPPET_LINE_BYTES / 2));
    (from, boundary(from + SNIPPET_LINE_BYTES))
}

/// A fault in a diagram or its use: bad YAML, unknown names, wiring errors, bad parameters.
/// Its `Display` is one line `file:line:col: message` (or just the message when it has no
/// place in a file); as a miette diagnostic it shows the snippet and the help.
#[derive(Debug, Clone)]
pub struct DiagramError {
    /// What is wrong.
    pub message: String,
    /// Where, when the fault has a place in a file.
    pub loc: Option<Loc>,
    /// What would be right, when that is more than the message says.
    pub help: Option<String>,
    /// The snippet shown, made when the error is first rendered.
    snippet: std::sync::OnceLock<Box<Snippet>>,
}

impl DiagramError {
    /// An error at `loc`.
    pub fn at(loc: Option<&Loc>, message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            loc: loc.cloned(),
            help: None,
            snippet: std::sync::OnceLock::new(),
        }
    }

    /// An error with no place in a file (a command-line argument, a whole-model property).
    pub fn general(message: impl Into<String>) -> Self {
        Self::at(None, message)
    }

    /// Adds a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for DiagramError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.loc {
            Some(loc) => write!(f, "{loc}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for DiagramError {}

impl Diagnostic for DiagramError {
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        let loc = self.loc.as_ref()?;
        Some(
            &self
                .snippet
                .get_or_init(|| Box::new(Snippet::of(loc)))
                .source as &dyn SourceCode,
        )
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let loc = self.loc.as_ref()?;
        let snippet = self.snippet.get_or_init(|| Box::new(Snippet::of(loc)));
        Some(Box::new(std::iter::once(
            LabeledSpan::new_primary_with_span(
                Some("here".to_string()),
                (snippet.offset, snippet.len),
            ),
        )))
    }
}

/// Shorthand for results of the diagram pipeline.
pub type Result<T, E = DiagramError> = std::result::Result<T, E>;
