//! `blocksim sweep`: every combination of `--set NAME=V1,V2,…` and `--variant SLOT=A,B,…`, run in
//! parallel (rayon), one sub-folder per case, `sweep.csv` (one row per case: its settings,
//! status and metrics), `sweep.md` (the same as a table), and the diagram's figures with every
//! case overlaid in `figures/`. `--shard K/N` runs only the K-th of N deterministic slices of the
//! case list (for a Slurm job array or a Kubernetes indexed Job); `sweep-merge` joins the shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use indexmap::IndexMap;
use rayon::prelude::*;
use serde_json::Value;

use super::Exit;
use super::run::{Folder, ReportMode, RunError, RunFiles, RunSpec, Signals, execute, log_columns};
use crate::diagram::Overrides;
use crate::diagram::resolve::resolve_cached;
use crate::error::DiagramError;
use crate::interrupt::Interrupt;
use crate::output::Format;
use crate::output::OutDir;
use crate::output::folder::Policy;
use crate::output::parquet::{self, SignalsWriter};
use crate::output::plot::{Figure, RunFigures, overlaid_spread, overlay, write_figures};
use crate::output::report::{DiagramPicture, ReportInput, RunData, render_html};
use crate::pipeline::BuildCache;
use crate::pipeline::build_cached;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The case template: diagram, fixed overrides, logging. Its `out` is ignored.
    pub base: RunSpec,
    /// `--set NAME=V1,V2,…`, in order (the first varies slowest).
    pub sets: Vec<(String, Vec<String>)>,
    /// `--variant SLOT=A,B,…`, after the sets.
    pub variants: Vec<(String, Vec<String>)>,
    /// The sweep folder.
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    pub jobs: Option<usize>,
    /// `(k, n)`: run only the k-th (1-based) of n slices.
    pub shard: Option<(usize, usize)>,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Write `report.html` with every case.
    pub report: bool,
    /// Refuse sweeps of more cases than this (`--max-cases`).
    pub max_cases: usize,
    /// Replace a non-empty folder that blocksim did not write (`--force`).
    pub force: bool,
    /// Where the figures go (`--figures`).
    pub figures: Figures,
    /// The format of the signals and of the table (`--format`): with `parquet` every case's
    /// signals go into one `signals.parquet` and the table also into `sweep.parquet`.
    pub format: Format,
}

impl SweepSpec {
    /// Whether signals were asked for (`--log` naming some): only then are they written.
    fn signals_asked(&self) -> bool {
        !self.base.log.is_empty() && self.base.log != ["none"]
    }
}

/// Where a sweep draws its figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Figures {
    /// Every case overlaid in `figures/` (the default).
    Overlay,
    /// The overlays and each case's own figures in its folder.
    PerCase,
}

/// The default of `--max-cases`.
pub const DEFAULT_MAX_CASES: usize = 1_000_000;

/// Case folder names longer than this are replaced by the case's index and a hash of its
/// settings (the full settings are in its `summary.json`).
const MAX_SLUG_BYTES: usize = 48;

/// One case of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the full case list (stable across shards).
    pub index: usize,
    /// Its settings, `(name, value)`, sets then variants.
    pub settings: Vec<(String, String)>,
    /// Folder name: `003_speed_kmh-60_suspension-mr`, or `003_h1f0c…` (index and a hash of
    /// the settings) when that would be long.
    pub dir: String,
}

impl Case {
    /// `speed_kmh=60 suspension=mr`.
    pub fn label(&self) -> String {
        self.label_of(|_| true)
    }

    /// The label with only the settings that `keep` accepts (those that vary across a sweep).
    fn label_of(&self, keep: impl Fn(&str) -> bool) -> String {
        self.settings
            .iter()
            .filter(|(k, _)| keep(k))
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// Parses `NAME=V1,V2,…`.
pub fn parse_list(text: &str) -> Result<(String, Vec<String>), String> {
    let (name, values) = Overrides::parse_pair(text)?;
    let values: Vec<String> = values
        .split(',')
        .map(|v| v.trim().to_string())
        .filter(|v| !v.is_empty())
        .collect();
    if values.is_empty() {
        return Err(format!("`{text}` lists no values"));
    }
    Ok((name, values))
}

/// Parses `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| format!("`{text}` is not K/N"))?;
    let (k, n) = (
        k.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{k}` is not a whole number"))?,
        n.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{n}` is not a whole number"))?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(format!("shard {k}/{n}: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

/// Every case, in order: the cartesian product of the lists, the first list varying slowest.
/// Refuses a name given twice and a product of more than `max_cases` cases (counted before
/// anything is allocated).
pub fn cases(
    sets: &[(String, Vec<String>)],
    variants: &[(String, Vec<String>)],
    max_cases: usize,
) -> Result<Vec<Case>, String> {
    let axes: Vec<(&String, &Vec<String>)> =
        sets.iter().chain(variants).map(|(k, v)| (k, v)).collect();
    for (i, (name, _)) in axes.iter().enumerate() {
        if axes[..i].iter().any(|(other, _)| other == name) {
            return Err(format!(
                "`{name}` is given twice; list all its values once (`{name}=A,B,C`)"
            ));
        }
    }
    let total = axes
        .iter()
        .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
        .filter(|n| *n <= max_cases)
        .ok_or_else(|| {
            let sizes: Vec<String> = axes.iter().map(|(_, v)| v.len().to_string()).collect();
            format!(
                "the lists make {} cases, more than the limit of {max_cases}; sweep fewer values or raise the limit with `--max-cases N`",
                sizes.join(" × ")
            )
        })?;
    Ok((0..total)
        .map(|index| {
            let mut rest = index;
            let mut settings = vec![(String::new(), String::new()); axes.len()];
            for (a, (name, values)) in axes.iter().enumerate().rev() {
                settings[a] = ((*name).clone(), values[rest % values.len()].clone());
                rest /= values.len();
            }
            Case {
                index,
                dir: case_dir(index, &settings),
                settings,
            }
        })
        .collect())
}

/// `003_speed_kmh-60_suspension-mr`, or the index and a hash of the settings when that is long.
fn case_dir(index: usize, settings: &[(String, String)]) -> String {
    let joined = settings
        .iter()
        .map(|(k, v)| format!("{k}-{v}"))
        .collect::<Vec<_>>()
        .join("_");
    if joined.len() > MAX_SLUG_BYTES {
        return format!(
            "{index:03}_h{}",
            crate::files::content_hash(joined.as_bytes())
        );
    }
    let slug: String = joined
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{index:03}_{slug}")
}

/// The cases of shard `k` of `n`: every n-th case starting at the k-th, so that each shard gets
/// a similar mix.
pub fn shard(cases: Vec<Case>, shard: Option<(usize, usize)>) -> Vec<Case> {
    match shard {
        None => cases,
        Some((k, n)) => cases.into_iter().filter(|c| c.index % n == k - 1).collect(),
    }
}

/// One finished case: its row of `sweep.csv`, and its figures when the overlays draw them
/// (filled in once the case is known to be one of those).
struct CaseResult {
    case: Case,
    row: IndexMap<String, String>,
    figures: Option<Vec<Figure>>,
    report: Option<(DiagramPicture, RunData)>,
}

/// The worst course case met so far among those the overlays' spread leaves out: (its least
/// clearance, its position, the case, its figures, drawn once the sweep is over). The sweep
/// keeps no other figures than the spread's and this one, so its memory does not grow with
/// the number of cases.
type WorstCase = Option<(f64, usize, Case, RunFigures)>;

/// Offers a finished case left out of the spread as the worst one.
fn offer_worst(worst: &Mutex<WorstCase>, at: usize, case: &Case, figures: RunFigures) {
    let Some(clearance) = figures.course_clearance() else {
        return;
    };
    let mut worst = worst.lock().unwrap_or_else(|e| e.into_inner());
    let worse = worst
        .as_ref()
        .is_none_or(|(c, p, _, _)| clearance.total_cmp(c).then(at.cmp(p)).is_lt());
    if worse {
        *worst = Some((clearance, at, case.clone(), figures));
    }
}

/// The identity of a sweep (or of one shard), written as `sweep.json`: `sweep-merge` joins only
/// shards of the same diagram files, blocksim version and grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepIdentity {
    /// The blocksim version.
    pub blocksim: String,
    /// The diagram's name.
    pub diagram: String,
    /// Content hashes of every file the diagram read, in path order.
    pub files: Vec<String>,
    /// The `--set` lists.
    pub sets: Vec<(String, Vec<String>)>,
    /// The `--variant` lists.
    pub variants: Vec<(String, Vec<String>)>,
    /// Cases in the whole sweep.
    pub total: usize,
}

/// `sweep.json`: the identity, the shard and the cases this folder holds.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SweepRecord {
    /// What was swept.
    pub identity: SweepIdentity,
    /// `[k, n]` for a shard.
    pub shard: Option<(usize, usize)>,
    /// The case indices with a row in `sweep.csv`.
    pub cases: Vec<usize>,
    /// `ok`, or `interrupted` when cases are missing because of an interrupt.
    pub status: String,
}

/// Runs the sweep; returns the exit status and what to print.
pub fn command(spec: &SweepSpec, interrupt: &Interrupt) -> Exit {
    let all = match cases(&spec.sets, &spec.variants, spec.max_cases) {
        Ok(c) => c,
        Err(m) => return Exit::message(2, m),
    };
    let total = all.len();
    let mine = shard(all, spec.shard);
    let set_names: Vec<&String> = spec.sets.iter().map(|(k, _)| k).collect();
    let (jobs, warning) = worker_count(spec.jobs);
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(p) => p,
        Err(e) => return Exit::message(1, format!("cannot start worker threads: {e}")),
    };
    // every case reads the same files: parse them once
    let parsed = Arc::new(BuildCache::default());
    let flat = match resolve_cached(&spec.base.diagram, &spec.base.overrides, &parsed.files) {
        Ok(f) => f,
        Err(e) => return Exit::diagram(e),
    };
    let identity = SweepIdentity {
        blocksim: env!("CARGO_PKG_VERSION").to_string(),
        diagram: flat.info.name.clone(),
        files: flat.info.files.iter().map(|(_, h)| h.clone()).collect(),
        sets: spec.sets.clone(),
        variants: spec.variants.clone(),
        total,
    };
    let reads = flat.info.read_paths();
    let policy = Policy {
        force: spec.force,
        reads: &reads,
    };
    let staging = match OutDir::begin(
        &spec.out,
        &policy,
        &super::run::identity(&flat.info, "sweep"),
    ) {
        Ok(s) => s,
        Err(m) => return Exit::message(1, m),
    };
    drop(flat);
    let signals = match signals_file(spec, &mine, &set_names, &parsed, staging.staging()) {
        Ok(w) => w.map(Mutex::new),
        Err(e) => return Exit::message(1, e),
    };
    let bar = progress_bar(spec.progress, mine.len());
    let spread = overlaid_spread(mine.len());
    let worst: Mutex<WorstCase> = Mutex::new(None);
    let results: Vec<Result<CaseResult, Box<(Case, RunError)>>> = pool.install(|| {
        // one case per task: cases differ in length (a slower car runs longer), and halves
        // split up front would leave one core idle at the end
        mine.par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(at, case)| {
                let result = run_case(
                    spec,
                    case,
                    &set_names,
                    (staging.staging(), &parsed, signals.as_ref()),
                    interrupt,
                )
                .map(|(mut r, figures)| {
                    if spread.binary_search(&at).is_ok() {
                        r.figures = Some(figures.draw());
                    } else {
                        offer_worst(&worst, at, case, figures);
                    }
                    r
                });
                bar.inc(1);
                result
            })
            .collect()
    });
    bar.finish_and_clear();
    // figure legends name only what varies between the cases
    let varying: Vec<&str> = spec
        .sets
        .iter()
        .chain(&spec.variants)
        .filter(|(_, values)| values.len() > 1)
        .map(|(k, _)| k.as_str())
        .collect();
    let legend = |case: &Case| {
        let short = case.label_of(|k| varying.contains(&k));
        if short.is_empty() {
            case.label()
        } else {
            short
        }
    };
    // the overlays dash each case by its choice of the first variant list (a suspension)
    let dash = |case: &Case| -> u8 {
        spec.variants.first().map_or(0, |(name, values)| {
            let chosen = case
                .settings
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v);
            chosen
                .and_then(|v| values.iter().position(|x| x == v))
                .map_or(0, |i| (i % 4) as u8)
        })
    };
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut picture = None;
    let mut runs = Vec::new();
    let mut done = Vec::new();
    for (at, result) in results.into_iter().enumerate() {
        match result.map_err(|b| *b) {
            Ok(r) => {
                if let Some(kept) = r.figures {
                    figures.push((at, (legend(&r.case), dash(&r.case), kept)));
                }
                done.push(r.case.index);
                rows.push(r.row);
                if let Some((diagram, mut run)) = r.report {
                    picture.get_or_insert(diagram);
                    run.dash = dash(&r.case);
                    runs.push(run);
                }
            }
            // not started because of an interrupt: the case is missing from the tables
            Err((_, RunError::Interrupted(_))) => {}
            // a case whose diagram does not build fails the whole sweep: its settings are wrong
            Err((case, RunError::Diagram(e))) => {
                let mut e = e;
                e.message = format!("case {} ({}): {}", case.index, case.label(), e.message);
                return Exit::diagram(e);
            }
            Err((case, RunError::Io(m))) => {
                return Exit::message(1, format!("case {} ({}): {m}", case.index, case.label()));
            }
        }
    }
    if interrupt.abandoned() {
        return Exit::message(
            130,
            format!(
                "interrupted again; nothing was written and `{}` is as it was",
                spec.out.display()
            ),
        );
    }
    let interrupted = interrupt.requested();
    let record = SweepRecord {
        identity,
        shard: spec.shard,
        cases: done,
        status: if interrupted { "interrupted" } else { "ok" }.to_string(),
    };
    let page = picture.map(|diagram| {
        render_html(&ReportInput {
            title: format!("sweep of {}", spec.base.diagram.display()),
            diagram,
            runs,
            sweep: Some(rows.clone()),
        })
    });
    let finished = match signals.map(Mutex::into_inner) {
        Some(Ok(w)) => w.finish(),
        Some(Err(_)) => Err(std::io::Error::other(
            "a case failed while writing its signals",
        )),
        None => Ok(()),
    };
    let written = finished
        .and_then(|()| write_tables(staging.staging(), &rows, &record, spec.format))
        .and_then(|()| {
            page.map_or(Ok(()), |html| {
                std::fs::write(staging.staging().join("report.html"), html)
            })
        })
        .and_then(|()| {
            let dir = staging.staging().join("figures");
            std::fs::create_dir_all(&dir)?;
            // on the sweep's workers: `--jobs 1` uses one core to the end
            if let Some((_, at, case, kept)) = worst.into_inner().unwrap_or_else(|e| e.into_inner())
            {
                figures.push((at, (legend(&case), dash(&case), kept.draw())));
            }
            pool.install(|| write_figures(&dir, &overlay(&figures, mine.len())))
        })
        .and_then(|_| staging.commit());
    let dir = match written {
        Ok(d) => d,
        Err(e) => {
            return Exit::message(
                1,
                format!("cannot write the sweep to `{}`: {e}", spec.out.display()),
            );
        }
    };
    let failed = rows
        .iter()
        .filter(|r| r.get("status").is_some_and(|s| s != "ok"))
        .count();
    let shard_note = spec.shard.map_or(String::new(), |(k, n)| {
        format!(" (shard {k}/{n} of {total} cases)")
    });
    let text = format!(
        "{} cases{shard_note}, {failed} not ok; wrote {}/sweep.csv, sweep.md, sweep.json, {}figures/ and one folder per case",
        rows.len(),
        dir.display(),
        if spec.report { "report.html, " } else { "" }
    );
    let mut exit = if interrupted {
        Exit::message(
            130,
            format!(
                "interrupted after {} of {} cases; {text}",
                rows.len(),
                mine.len()
            ),
        )
    } else if failed > 0 {
        Exit::message(3, text)
    } else {
        Exit::stdout(0, text)
    };
    if let Some(w) = warning {
        exit.stderr = Some(match exit.stderr {
            Some(m) => format!("{w}\n{m}"),
            None => w,
        });
    }
    exit
}

/// The worker threads for `--jobs` (default one per core): capped at the machine's cores,
/// with a warning when more were asked for.
pub(crate) fn worker_count(asked: Option<usize>) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match asked {
        Some(n) if n > cores => (
            cores,
            Some(format!(
                "warning: --jobs {n} is more than this machine's {cores} cores; using {cores}"
            )),
        ),
        Some(n) => (n.max(1), None),
        None => (cores, None),
    }
}

fn progress_bar(wanted: bool, n: usize) -> indicatif::ProgressBar {
    if !wanted || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} cases, {per_sec}, {elapsed} elapsed, about {eta} left",
    ) {
        bar.set_style(style);
    }
    bar
}

fn run_case(
    spec: &SweepSpec,
    case: &Case,
    set_names: &[&String],
    (root, parsed, signals): (&Path, &Arc<BuildCache>, Option<&Mutex<SignalsWriter>>),
    interrupt: &Interrupt,
) -> Result<(CaseResult, RunFigures), Box<(Case, RunError)>> {
    let mut run = case_spec(spec, case, set_names);
    run.parsed = Some(parsed.clone());
    run.out = Some(root.join(&case.dir));
    run.folder = Folder::Case;
    // a case folder holds its summary always, its signals when asked (`--log`), its figures
    // with `--figures per-case`; signals neither written nor shown in the report are not
    // recorded either
    let asked = spec.signals_asked();
    if !asked && !spec.report {
        run.log = vec!["none".to_string()];
    }
    run.files = RunFiles {
        signals: match (asked, spec.format) {
            (false, _) => Signals::Dropped,
            (true, Format::Csv) => Signals::File(Format::Csv),
            (true, Format::Parquet) => Signals::HandBack,
        },
        figures: spec.figures == Figures::PerCase,
    };
    run.case = Some(serde_json::json!({
        "index": case.index,
        "settings": case.settings.iter().cloned().collect::<IndexMap<_, _>>(),
    }));
    run.report = if spec.report {
        ReportMode::Data
    } else {
        ReportMode::Off
    };
    let mut report = execute(&run, interrupt).map_err(|e| Box::new((case.clone(), e)))?;
    if let (Some(log), Some(writer)) = (report.log.take(), signals) {
        let written = match writer.lock() {
            Ok(mut w) => w.write(Some(case.index), &log),
            Err(_) => Err(std::io::Error::other("another case failed while writing")),
        };
        written.map_err(|e| {
            Box::new((
                case.clone(),
                RunError::Io(format!("cannot write its signals to signals.parquet: {e}")),
            ))
        })?;
    }
    if let Some((_, data)) = &mut report.report {
        data.label = case.label();
    }
    let mut row = IndexMap::new();
    row.insert("case".to_string(), case.index.to_string());
    for (k, v) in &case.settings {
        row.insert(k.clone(), v.clone());
    }
    let s = &report.summary;
    row.insert("status".into(), s.status.to_string());
    row.insert("error".into(), s.error.clone().unwrap_or_default());
    row.insert("steps".into(), s.steps.to_string());
    row.insert("wall_s".into(), s.wall_s.to_string());
    flatten("", &s.metrics, &mut row);
    Ok((
        CaseResult {
            case: case.clone(),
            row,
            figures: None,
            report: report.report,
        },
        report.figures,
    ))
}

/// Flattens nested metrics into dotted column names; lists (geometry) are left out.
fn flatten(prefix: &str, value: &Value, row: &mut IndexMap<String, String>) {
    crate::metrics::for_each_leaf(prefix, value, &mut |name, leaf| {
        let text = match leaf {
            Value::Null => String::new(),
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        row.insert(name, text);
    });
}

/// The union of the rows' columns, in first-seen order.
fn header(rows: &[IndexMap<String, String>]) -> Vec<String> {
    let mut columns: Vec<String> = Vec::new();
    for row in rows {
        for k in row.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    columns
}

/// The run of one case: the sweep's template with the case's settings.
fn case_spec(spec: &SweepSpec, case: &Case, set_names: &[&String]) -> RunSpec {
    with_settings(&spec.base, &case.settings, set_names)
}

/// `base` with `settings` added: the names in `set_names` as `--set` values, the others as
/// `--variant` choices (a sweep's case, a search's combination).
pub(crate) fn with_settings(
    base: &RunSpec,
    settings: &[(String, String)],
    set_names: &[&String],
) -> RunSpec {
    let mut run = base.clone();
    for (k, v) in settings {
        if set_names.contains(&k) {
            run.overrides.sets.push((k.clone(), v.clone()));
        } else {
            run.overrides.variants.push((k.clone(), v.clone()));
        }
    }
    run
}

/// With `--format parquet` and signals asked for (`--log`), the one signals file of the
/// sweep: its columns are those the cases log, over every distinct choice of variants (a
/// signal some cases lack is null in their rows).
fn signals_file(
    spec: &SweepSpec,
    cases: &[Case],
    set_names: &[&String],
    parsed: &Arc<BuildCache>,
    dir: &Path,
) -> Result<Option<SignalsWriter>, String> {
    if spec.format != Format::Parquet || !spec.signals_asked() {
        return Ok(None);
    }
    let mut seen: Vec<Vec<&(String, String)>> = Vec::new();
    let mut columns: Vec<String> = Vec::new();
    for case in cases {
        let variants: Vec<&(String, String)> = (case.settings.iter())
            .filter(|(k, _)| !set_names.contains(&k))
            .collect();
        if seen.contains(&variants) {
            continue;
        }
        seen.push(variants);
        let run = case_spec(spec, case, set_names);
        let at = |e: DiagramError| format!("case {} ({}): {}", case.index, case.label(), e.message);
        let (model, info) = build_cached(&run.diagram, &run.overrides, parsed).map_err(at)?;
        for c in log_columns(&model, &info, &run.log).map_err(at)? {
            if !columns.contains(&c.name) {
                columns.push(c.name);
            }
        }
    }
    SignalsWriter::create(&dir.join("signals.parquet"), columns, true)
        .map(Some)
        .map_err(|e| format!("cannot create signals.parquet: {e}"))
}

/// `sweep.csv`, `sweep.md` and `sweep.json` (the record [`read_record`] reads back).
fn write_tables(
    dir: &Path,
    rows: &[IndexMap<String, String>],
    record: &SweepRecord,
    format: Format,
) -> std::io::Result<()> {
    if format == Format::Parquet {
        parquet::write_table(&dir.join("sweep.parquet"), rows)?;
    }
    write_csv(&dir.join("sweep.csv"), rows)?;
    std::fs::write(dir.join("sweep.md"), markdown(rows))?;
    let json = serde_json::to_string_pretty(record).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("sweep.json"), json)
}

/// The rows as CSV, the union of their columns in first-seen order.
pub(crate) fn write_csv(path: &Path, rows: &[IndexMap<String, String>]) -> std::io::Result<()> {
    let columns = header(rows);
    let mut w = csv::Writer::from_path(path).map_err(std::io::Error::other)?;
    w.write_record(&columns).map_err(std::io::Error::other)?;
    for row in rows {
        w.write_record(
            columns
                .iter()
                .map(|c| row.get(c).map_or("", String::as_str)),
        )
        .map_err(std::io::Error::other)?;
    }
    w.flush()
}

/// The rows as a Markdown table, one column per case, one row per setting or metric (numbers
/// rounded to four significant digits).
fn markdown(rows: &[IndexMap<String, String>]) -> String {
    let columns: Vec<String> = header(rows)
        .into_iter()
        .filter(|c| c != "error" && c != "case")
        .collect();
    let mut text = String::from("| |");
    for row in rows {
        text.push_str(&format!(
            " case {} |",
            row.get("case").map_or("", String::as_str)
        ));
    }
    text.push_str("\n|---|");
    text.push_str(&"---|".repeat(rows.len()));
    text.push('\n');
    for c in &columns {
        text.push_str(&format!("| {c} |"));
        for row in rows {
            let v = row.get(c).map_or("", String::as_str);
            let v = match v.parse::<f64>() {
                Ok(x) if v.contains('.') || v.contains('e') => format!("{}", round_sig(x, 4)),
                _ => v.to_string(),
            };
            text.push_str(&format!(" {v} |"));
        }
        text.push('\n');
    }
    text
}

fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// `blocksim sweep-merge DIR… --out DIR`: joins the shards' `sweep.csv` files (rows sorted by
/// case index, columns united) into one `sweep.csv`, `sweep.md` and `sweep.json`. Refuses
/// shards of different diagram files, blocksim versions or grids (naming the shard that
/// differs), a case in two shards, and a merge that misses cases (naming them).
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Exit {
    let mut rows: Vec<IndexMap<String, String>> = Vec::new();
    let mut first: Option<(SweepIdentity, &Path)> = None;
    let mut seen: IndexMap<usize, &Path> = IndexMap::new();
    let mut reads = Vec::new();
    for dir in dirs {
        let record = match read_record(dir) {
            Ok(r) => r,
            Err(m) => return Exit::message(1, m),
        };
        if let Some((identity, first_dir)) = &first {
            if let Some(what) = differs(identity, &record.identity) {
                return Exit::message(
                    1,
                    format!(
                        "shard `{}` is not of the same sweep as `{}`: {what}",
                        dir.display(),
                        first_dir.display()
                    ),
                );
            }
        } else {
            first = Some((record.identity.clone(), dir));
        }
        for &case in &record.cases {
            if let Some(other) = seen.insert(case, dir) {
                return Exit::message(
                    1,
                    format!(
                        "case {case} appears in more than one shard: `{}` and `{}`",
                        other.display(),
                        dir.display()
                    ),
                );
            }
        }
        let path = dir.join("sweep.csv");
        reads.push(std::fs::canonicalize(&path).unwrap_or(path.clone()));
        match read_rows(&path) {
            Ok(r) => rows.extend(r),
            Err(m) => return Exit::message(1, m),
        }
    }
    let Some((identity, _)) = first else {
        return Exit::message(2, "sweep-merge needs at least one shard folder".into());
    };
    let all = match cases(&identity.sets, &identity.variants, usize::MAX) {
        Ok(c) => c,
        Err(m) => return Exit::message(1, m),
    };
    let missing: Vec<String> = all
        .iter()
        .filter(|c| !seen.contains_key(&c.index))
        .map(|c| format!("{} ({})", c.index, c.label()))
        .collect();
    if !missing.is_empty() {
        let shown: Vec<&str> = missing.iter().take(20).map(String::as_str).collect();
        return Exit::message(
            1,
            format!(
                "{} of the sweep's {} cases are in no shard: {}{}; merge every shard (or re-run the missing ones)",
                missing.len(),
                identity.total,
                shown.join(", "),
                if missing.len() > shown.len() {
                    ", …"
                } else {
                    ""
                }
            ),
        );
    }
    rows.sort_by_key(|r| {
        r.get("case")
            .and_then(|c| c.parse::<usize>().ok())
            .unwrap_or(usize::MAX)
    });
    let record = SweepRecord {
        identity,
        shard: None,
        cases: all.iter().map(|c| c.index).collect(),
        status: "ok".into(),
    };
    let policy = Policy {
        force,
        reads: &reads,
    };
    let marker = serde_json::json!({"blocksim": env!("CARGO_PKG_VERSION"), "kind": "sweep-merge"});
    let written = OutDir::begin(out, &policy, &marker.to_string()).and_then(|staging| {
        let io = |e: std::io::Error| format!("cannot write `{}`: {e}", out.display());
        write_tables(staging.staging(), &rows, &record, Format::Csv).map_err(io)?;
        staging.commit().map_err(io)
    });
    if let Err(m) = written {
        return Exit::message(1, m);
    }
    Exit::stdout(
        0,
        format!(
            "{} cases from {} shards; wrote {}/sweep.csv, sweep.md, sweep.json",
            rows.len(),
            dirs.len(),
            out.display()
        ),
    )
}

/// Reads a shard folder's `sweep.json`.
fn read_record(dir: &Path) -> Result<SweepRecord, String> {
    let path = dir.join("sweep.json");
    let bytes = crate::files::read_limited(&path, crate::files::MAX_FILE_BYTES, "sweep record")
        .map_err(|m| {
            format!("{m} (a shard folder holds the sweep.json that `blocksim sweep` wrote)")
        })?;
    serde_json::from_slice(&bytes)
        .map_err(|e| format!("`{}` is not a sweep record: {e}", path.display()))
}

/// What makes two identities different sweeps, if anything.
fn differs(a: &SweepIdentity, b: &SweepIdentity) -> Option<String> {
    if a.blocksim != b.blocksim {
        return Some(format!(
            "written by blocksim {} and {}",
            b.blocksim, a.blocksim
        ));
    }
    if a.diagram != b.diagram || a.files != b.files {
        return Some(format!(
            "the diagram `{}` or its subsystem files differ from `{}`",
            b.diagram, a.diagram
        ));
    }
    if a.sets != b.sets || a.variants != b.variants || a.total != b.total {
        return Some("the --set or --variant lists differ".into());
    }
    None
}

/// The rows of a `sweep.csv` (a regular file of at most 16 MiB).
fn read_rows(path: &Path) -> Result<Vec<IndexMap<String, String>>, String> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_FILE_BYTES, "sweep table")?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader
        .headers()
        .map_err(|e| format!("`{}`: {e}", path.display()))?
        .clone();
    reader
        .records()
        .map(|record| {
            record
                .map(|r| {
                    header
                        .iter()
                        .map(str::to_string)
                        .zip(r.iter().map(str::to_string))
                        .collect()
                })
                .map_err(|e| format!("`{}`: {e}", path.display()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    type Axes = Vec<(String, Vec<String>)>;

    fn lists() -> (Axes, Axes) {
        (
            vec![parse_list("speed_kmh=40,60").unwrap()],
            vec![parse_list("suspension=passive,mr").unwrap()],
        )
    }

    #[test]
    fn cases_are_the_product_with_the_first_list_slowest() {
        let (s, v) = lists();
        let c = cases(&s, &v, DEFAULT_MAX_CASES).unwrap();
        let labels: Vec<String> = c.iter().map(Case::label).collect();
        assert_eq!(
            labels,
            [
                "speed_kmh=40 suspension=passive",
                "speed_kmh=40 suspension=mr",
                "speed_kmh=60 suspension=passive",
                "speed_kmh=60 suspension=mr"
            ]
        );
        assert_eq!(c[3].dir, "003_speed_kmh-60_suspension-mr");
    }

    #[test]
    fn shards_partition_the_cases() {
        let (s, v) = lists();
        let all = cases(&s, &v, DEFAULT_MAX_CASES).unwrap();
        let mut seen: Vec<usize> = (1..=3)
            .flat_map(|k| {
                shard(all.clone(), Some((k, 3)))
                    .into_iter()
                    .map(|c| c.index)
            })
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, [0, 1, 2, 3]);
        assert!(parse_shard("0/3").is_err() && parse_shard("4/3").is_err());
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
    }

    #[test]
    fn metrics_flatten_to_dotted_columns() {
        let mut row = IndexMap::new();
        let v: Value = serde_json::json!({"a": 1.5, "b": {"c": true, "d": null}, "g": [1, 2]});
        flatten("", &v, &mut row);
        assert_eq!(row["a"], "1.5");
        assert_eq!(row["b.c"], "true");
        assert_eq!(row["b.d"], "");
        assert!(!row.contains_key("g"));
    }
}
