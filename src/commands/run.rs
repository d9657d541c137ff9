//! `blocksim run`: simulate one diagram and write its signals (`signals.csv` or
//! `signals.parquet`) and `summary.json`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::diagram::{DiagramInfo, Overrides};
use crate::error::DiagramError;
use crate::interrupt::Interrupt;
use crate::metrics::MetricSet;
use crate::model::{Column, Model};
use crate::output::folder::Policy;
use crate::output::plot::{Figure, PlotSet, RunFigures, write_figures};
use crate::output::report::{DiagramPicture, ReportInput, RunData, render_html};
use crate::output::summary::Summary;
use crate::output::{Format, OutDir, csv::write_signals, parquet, write_atomic};
use crate::pipeline::BuildCache;
use crate::pipeline::{build, build_cached};
use crate::sim::{Outcome, Recorder, Recording, Status, simulate};

use super::Exit;

/// The default cap on memory for recorded signals (MiB); `--max-log-mb` changes it.
pub const DEFAULT_MAX_LOG_MB: f64 = 2048.0;

/// What to run and how.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The diagram file.
    pub diagram: PathBuf,
    /// Command-line changes to it.
    pub overrides: Overrides,
    /// `--log` entries (each may hold comma-separated names; `none` records nothing).
    pub log: Vec<String>,
    /// Keep every N-th step in `signals.csv`.
    pub log_every: u64,
    /// Refuse runs whose recordings would need more memory than this (MiB).
    pub max_log_mb: f64,
    /// Output folder; default `out/<diagram name>`.
    pub out: Option<PathBuf>,
    /// How the output folder is written.
    pub folder: Folder,
    /// `--plot` entries: extra time plots, each of comma-separated signals.
    pub plots: Vec<String>,
    /// Whether to make the HTML report of this run.
    pub report: ReportMode,
    /// The sweep case this run is (`{index, settings}`), recorded in its summary.
    pub case: Option<serde_json::Value>,
    /// Which files beside `summary.json` the run writes.
    pub files: RunFiles,
    /// What a sweep's runs share: the parsed files and the compiled structures (`None`: a
    /// run of its own).
    pub parsed: Option<Arc<BuildCache>>,
}

/// The files a run writes beside `summary.json` (always written).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunFiles {
    /// What becomes of the recorded signals.
    pub signals: Signals,
    /// The diagram's figures, SVG and PNG.
    pub figures: bool,
}

/// What becomes of a run's recorded signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signals {
    /// Written into the run's folder in this format.
    File(Format),
    /// Handed back in [`RunReport::log`] (a sweep writes every case into one file).
    HandBack,
    /// Neither.
    Dropped,
}

impl Default for RunFiles {
    fn default() -> Self {
        Self {
            signals: Signals::File(Format::Csv),
            figures: true,
        }
    }
}

/// How a run writes its output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Folder {
    /// Its own folder, replaced whole on success; a non-empty folder that blocksim did not
    /// write is refused unless `force` (see [`crate::output::folder`]).
    Own {
        /// `--force`.
        force: bool,
    },
    /// A new folder inside a sweep's staging folder (the sweep owns the folder around it).
    Case,
}

impl Default for Folder {
    fn default() -> Self {
        Folder::Own { force: false }
    }
}

/// What a run does about `report.html`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReportMode {
    /// Nothing.
    #[default]
    Off,
    /// Write `report.html` into the run's folder (`blocksim run --report`).
    Page,
    /// Hand the report data back to the caller (a sweep makes one page of all its cases).
    Data,
}

/// What a run left behind.
#[derive(Debug)]
pub struct RunReport {
    /// How it ended.
    pub status: Status,
    /// Its summary (as written).
    pub summary: Summary,
    /// Where the files are.
    pub dir: PathBuf,
    /// Its figures (also written into `dir` when its files include them).
    pub figures: RunFigures,
    /// The diagram picture and the run's data, under [`ReportMode::Data`].
    pub report: Option<(DiagramPicture, RunData)>,
    /// The recorded signals, under [`Signals::HandBack`].
    pub log: Option<Recorder>,
}

/// A run that could not start or could not write its results.
#[derive(Debug)]
pub enum RunError {
    /// The diagram or the options are wrong (exit 1).
    Diagram(DiagramError),
    /// The results could not be written (exit 1).
    Io(String),
    /// Interrupted before the run started, or a second time while writing: nothing was
    /// written and the old results are as they were (exit 130).
    Interrupted(String),
}

impl From<DiagramError> for RunError {
    fn from(e: DiagramError) -> Self {
        RunError::Diagram(e)
    }
}

/// Builds, runs and writes one case. `interrupt` stops it early; an interrupt before the
/// simulation starts (or a second one while writing) leaves the output folder as it was.
pub fn execute(spec: &RunSpec, interrupt: &Interrupt) -> Result<RunReport, RunError> {
    let (model, info) = match &spec.parsed {
        Some(files) => build_cached(&spec.diagram, &spec.overrides, files)?,
        None => build(&spec.diagram, &spec.overrides)?,
    };
    if let Some(Err(reason)) = &info.acceleration {
        say_once(format!(
            "{}: not accelerated, running interpreted: {reason}",
            info.path.display()
        ));
    }
    let metrics = MetricSet::new(&info, &model)?;
    let plots = PlotSet::new(&info, &model, &spec.plots)?;
    let log = log_columns(&model, &info, &spec.log)?;
    let mut probes = metrics.probes.clone();
    probes.extend(
        plots
            .probes
            .iter()
            .filter(|c| !metrics.probes.contains(c))
            .cloned(),
    );
    check_memory(&info, &log, probes.len(), spec)?;
    let dir = spec
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&info.name));
    let own = match spec.folder {
        Folder::Own { force } => {
            let reads = info.read_paths();
            let policy = Policy {
                force,
                reads: &reads,
            };
            Some(OutDir::begin(&dir, &policy, &identity(&info, "run")).map_err(RunError::Io)?)
        }
        Folder::Case => {
            std::fs::create_dir(&dir)
                .map_err(|e| RunError::Io(format!("cannot create `{}`: {e}", dir.display())))?;
            None
        }
    };
    if interrupt.requested() {
        return Err(RunError::Interrupted(format!(
            "interrupted before the run started; nothing was written and `{}` is as it was",
            dir.display()
        )));
    }
    let bytes_per_row = 8 * (log.len() + probes.len() + 2);
    let recording = Recording {
        log,
        log_every: spec.log_every.max(1),
        probes,
        max_rows: Some((spec.max_log_mb * 1024.0 * 1024.0 / bytes_per_row as f64) as usize),
    };
    let mut outcome = simulate(&model, &info.solver, recording, Some(interrupt.stop_flag()));
    if outcome.status == Status::Interrupted && outcome.steps == 0 {
        return Err(RunError::Interrupted(format!(
            "interrupted before the first step; nothing was written and `{}` is as it was",
            dir.display()
        )));
    }
    // drawn now for the run's own files and page, else when the caller asks
    let drawn_now = spec.files.figures || spec.report != ReportMode::Off;
    let figures = if drawn_now {
        plots.figures(&outcome, &model)
    } else {
        Vec::new()
    };
    let page = |summary: &Summary| {
        let json = serde_json::to_value(summary).unwrap_or_default();
        (
            DiagramPicture::new(&model, &info),
            RunData::new(info.name.clone(), json, &model, &outcome, figures.clone()),
        )
    };
    let into = own.as_ref().map_or(dir.as_path(), OutDir::staging);
    let written = write_outputs(
        into,
        &Written {
            info: &info,
            model: &model,
            metrics: &metrics,
            outcome: &outcome,
            figures: &figures,
            case: spec.case.clone(),
            files: spec.files,
            interrupt,
        },
        |summary| {
            (spec.report == ReportMode::Page).then(|| {
                let (diagram, run) = page(summary);
                render_html(&ReportInput {
                    title: info.name.clone(),
                    diagram,
                    runs: vec![run],
                    sweep: None,
                })
            })
        },
    )
    .and_then(|summary| {
        if let Some(own) = own {
            own.commit()?;
        }
        Ok(summary)
    });
    let summary = match written {
        Ok(s) => s,
        Err(_) if interrupt.abandoned() => {
            return Err(RunError::Interrupted(format!(
                "interrupted again while writing; `{}` is as it was",
                dir.display()
            )));
        }
        Err(e) => {
            return Err(RunError::Io(format!(
                "cannot write results to `{}`: {e}",
                dir.display()
            )));
        }
    };
    let report = (spec.report == ReportMode::Data).then(|| page(&summary));
    let log = (spec.files.signals == Signals::HandBack).then(|| std::mem::take(&mut outcome.log));
    Ok(RunReport {
        status: outcome.status,
        summary,
        dir,
        figures: if drawn_now {
            RunFigures::Drawn(figures)
        } else {
            RunFigures::Undrawn(Box::new((plots, outcome, model)))
        },
        report,
        log,
    })
}

/// The identity written into a folder's [`crate::output::folder::MARKER`]: one line of JSON.
pub fn identity(info: &DiagramInfo, kind: &str) -> String {
    serde_json::json!({
        "blocksim": env!("CARGO_PKG_VERSION"),
        "kind": kind,
        "diagram": info.path.display().to_string(),
        "pid": std::process::id(),
    })
    .to_string()
}

/// What [`write_outputs`] writes.
pub struct Written<'a> {
    /// The diagram.
    pub info: &'a DiagramInfo,
    /// The compiled model.
    pub model: &'a Model,
    /// Its metrics.
    pub metrics: &'a MetricSet,
    /// The run.
    pub outcome: &'a Outcome,
    /// Its figures.
    pub figures: &'a [Figure],
    /// The sweep case it is (index and settings), for its summary.
    pub case: Option<serde_json::Value>,
    /// Which files to write beside the summary.
    pub files: RunFiles,
    /// A second interrupt stops the writing.
    pub interrupt: &'a Interrupt,
}

/// Prints `line` to stderr unless this process printed it before (a sweep's cases share it).
fn say_once(line: String) {
    static SAID: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let mut said = SAID.lock().unwrap_or_else(|e| e.into_inner());
    if !said.contains(&line) {
        eprintln!("{line}");
        said.push(line);
    }
}

/// Writes the run's files into the folder `dir` and returns the summary written.
pub fn write_outputs(
    dir: &Path,
    w: &Written,
    html: impl FnOnce(&Summary) -> Option<String>,
) -> std::io::Result<Summary> {
    let started = Instant::now();
    match w.files.signals {
        Signals::File(Format::Csv) => write_signals(
            &dir.join("signals.csv"),
            &w.outcome.log,
            Some(w.interrupt.abandon_flag()),
        )?,
        Signals::File(Format::Parquet) => {
            parquet::write_signals(&dir.join("signals.parquet"), &w.outcome.log)?
        }
        Signals::HandBack | Signals::Dropped => {}
    }
    if w.files.figures {
        write_figures(dir, w.figures)?;
    }
    let mut summary = Summary::new(w.info, w.outcome, w.metrics.evaluate(w.outcome, w.model));
    summary.case = w.case.clone();
    summary.write_s = started.elapsed().as_secs_f64();
    write_atomic(&dir.join("summary.json"), summary.to_json().as_bytes())?;
    if let Some(page) = html(&summary) {
        std::fs::write(dir.join("report.html"), page)?;
    }
    Ok(summary)
}

/// The columns to log: `--log` if given, else the diagram's `log:` plus its scopes' inputs,
/// else every output.
pub fn log_columns(
    model: &Model,
    info: &DiagramInfo,
    cli: &[String],
) -> Result<Vec<Column>, DiagramError> {
    let names: Vec<&str> = cli
        .iter()
        .flat_map(|l| l.split(','))
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if names.contains(&"none") {
        if names.len() > 1 {
            return Err(DiagramError::general(
                "--log none records nothing; it cannot be combined with signal names",
            ));
        }
        return Ok(Vec::new());
    }
    if names.contains(&"all") {
        if names.len() > 1 {
            return Err(DiagramError::general(
                "--log all records every signal; it cannot be combined with signal names",
            ));
        }
        return Ok(model.all_columns());
    }
    let mut columns: Vec<Column> = Vec::new();
    let push = |cols: Vec<Column>, columns: &mut Vec<Column>| {
        for c in cols {
            if !columns.iter().any(|k| k.index == c.index) {
                columns.push(c);
            }
        }
    };
    if !names.is_empty() {
        for name in names {
            let cols = model.columns(name).map_err(|m| {
                DiagramError::general(format!("--log {name}: {m}"))
                    .with_help("`blocksim signals DIAGRAM` lists every signal")
            })?;
            push(cols, &mut columns);
        }
        return Ok(columns);
    }
    let scopes: Vec<usize> = (0..model.blocks.len())
        .filter(|b| model.blocks[*b].type_name == "scope")
        .collect();
    if info.log.is_none() && scopes.is_empty() {
        return Ok(model.all_columns());
    }
    for (name, loc) in info.log.iter().flatten() {
        let cols = model
            .columns(name)
            .map_err(|m| DiagramError::at(loc.as_ref(), format!("log: {m}")))?;
        push(cols, &mut columns);
    }
    for b in scopes {
        for slot in model.input_slots(b) {
            push(
                slot.range().filter_map(|i| model.column_at(i)).collect(),
                &mut columns,
            );
        }
    }
    Ok(columns)
}

fn check_memory(
    info: &DiagramInfo,
    log: &[Column],
    probes: usize,
    spec: &RunSpec,
) -> Result<(), DiagramError> {
    if info.solver.method.is_variable_step() {
        // rows unknown in advance: the recorders stop at the limit while the run goes
        return Ok(());
    }
    let steps = info.solver.steps();
    let rows_log = Recorder::rows(spec.log_every.max(1), steps) as f64;
    let rows_all = Recorder::rows(1, steps) as f64;
    let bytes = 8.0 * (rows_log * (log.len() as f64 + 1.0) + rows_all * (probes as f64 + 1.0));
    let mib = bytes / (1024.0 * 1024.0);
    if mib > spec.max_log_mb {
        return Err(DiagramError::general(format!(
            "recording this run would need {mib:.0} MiB ({} steps × {} logged columns), more than the limit of {} MiB",
            steps,
            log.len(),
            spec.max_log_mb
        ))
        .with_help("log fewer signals (`--log chassis.euler,chassis.position`), keep every N-th step (`--log-every 10`), or raise the limit (`--max-log-mb`)"));
    }
    Ok(())
}

/// `blocksim run`: the exit status and what to print.
pub fn command(spec: &RunSpec) -> Exit {
    match execute(spec, &Interrupt::installed()) {
        Err(RunError::Diagram(e)) => Exit::diagram(e),
        Err(RunError::Io(m)) => Exit::message(1, m),
        Err(RunError::Interrupted(m)) => Exit::message(130, m),
        Ok(report) => {
            let s = &report.summary;
            let signals = match spec.files.signals {
                Signals::File(Format::Parquet) => "signals.parquet, ",
                Signals::File(Format::Csv) => "signals.csv, ",
                Signals::HandBack | Signals::Dropped => "",
            };
            let files = format!(
                "{}/{signals}summary.json{}",
                report.dir.display(),
                if spec.report == ReportMode::Page {
                    ", report.html"
                } else {
                    ""
                }
            );
            match report.status {
                Status::Ok => {
                    let steps = if s.stats.steps_rejected > 0 || s.stats.h_min != s.stats.h_max {
                        format!(
                            "{} steps of {:.3e} to {:.3e} s ({} rejected)",
                            s.steps, s.stats.h_min, s.stats.h_max, s.stats.steps_rejected
                        )
                    } else {
                        format!("{} steps of {} s", s.steps, s.dt)
                    };
                    Exit::stdout(
                        0,
                        format!(
                            "ok: {steps} ({}) in {:.3} s; wrote {files}",
                            s.solver, s.wall_s
                        ),
                    )
                }
                Status::Failed => Exit::message(
                    3,
                    format!(
                        "{}\nkept {} steps up to t = {} s in {files}",
                        s.error.clone().unwrap_or_default(),
                        s.steps,
                        seconds(s.t_reached)
                    ),
                ),
                Status::Stopped => Exit::stdout(
                    0,
                    format!(
                        "stopped at t = {} s: {}; kept {} steps in {files}",
                        seconds(s.t_reached),
                        s.message.clone().unwrap_or_default(),
                        s.steps
                    ),
                ),
                Status::Interrupted => Exit::message(
                    130,
                    format!(
                        "interrupted at t = {} s; kept {} steps in {files}",
                        seconds(s.t_reached),
                        s.steps
                    ),
                ),
            }
        }
    }
}

/// A time for messages: `t0 + n·h` rounded to the nanosecond, so 1.001 s does not print as
/// 1.0010000000000001 s.
pub fn seconds(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}
