//! `blocksim sweep`: every combination of `--set NAME=V1,V2,…` and `--variant SLOT=A,B,…`, run in
//! parallel (rayon), one sub-folder per case, `sweep.csv` (one row per case: its settings,
//! status and metrics), `sweep.md` (the same as a table), and the diagram's figures with every
//! case overlaid in `figures/`. `--shard K/N` runs only the K-th of N deterministic slices of the
//! case list (for a Slurm job array or a Kubernetes indexed Job); `sweep-merge` joins the shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use indexmap::IndexMap;
use rayon::prelude::*;
use serde_json::Value;

use super::Exit;
use super::run::{ReportMode, RunError, RunSpec, execute};
use crate::diagram::Overrides;
use crate::output::OutDir;
use crate::output::plot::{Figure, overlay, write_figures};
use crate::output::report::{DiagramPicture, ReportInput, RunData, render_html};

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
}

/// One case of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the full case list (stable across shards).
    pub index: usize,
    /// Its settings, `(name, value)`, sets then variants.
    pub settings: Vec<(String, String)>,
    /// Folder name: `003_speed_kmh-60_suspension-mr`.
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
pub fn cases(sets: &[(String, Vec<String>)], variants: &[(String, Vec<String>)]) -> Vec<Case> {
    let axes: Vec<(&String, &Vec<String>)> =
        sets.iter().chain(variants).map(|(k, v)| (k, v)).collect();
    let total: usize = axes.iter().map(|(_, v)| v.len()).product();
    (0..total)
        .map(|index| {
            let mut rest = index;
            let mut settings = vec![(String::new(), String::new()); axes.len()];
            for (a, (name, values)) in axes.iter().enumerate().rev() {
                settings[a] = ((*name).clone(), values[rest % values.len()].clone());
                rest /= values.len();
            }
            let slug: String = settings
                .iter()
                .map(|(k, v)| format!("{k}-{v}"))
                .collect::<Vec<_>>()
                .join("_")
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            Case {
                index,
                dir: format!("{index:03}_{slug}"),
                settings,
            }
        })
        .collect()
}

/// The cases of shard `k` of `n`: every n-th case starting at the k-th, so that each shard gets
/// a similar mix.
pub fn shard(cases: Vec<Case>, shard: Option<(usize, usize)>) -> Vec<Case> {
    match shard {
        None => cases,
        Some((k, n)) => cases.into_iter().filter(|c| c.index % n == k - 1).collect(),
    }
}

/// One finished case: its row of `sweep.csv` and its figures.
struct CaseResult {
    case: Case,
    row: IndexMap<String, String>,
    figures: Vec<Figure>,
    report: Option<(DiagramPicture, RunData)>,
}

/// Runs the sweep; returns the exit status and what to print.
pub fn command(spec: &SweepSpec, interrupt: Arc<AtomicBool>) -> Exit {
    let all = cases(&spec.sets, &spec.variants);
    let total = all.len();
    let mine = shard(all, spec.shard);
    let set_names: Vec<&String> = spec.sets.iter().map(|(k, _)| k).collect();
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(spec.jobs.unwrap_or(0))
        .build()
    {
        Ok(p) => p,
        Err(e) => return Exit::message(1, format!("cannot start worker threads: {e}")),
    };
    let staging = match OutDir::begin(&spec.out) {
        Ok(s) => s,
        Err(e) => return Exit::message(1, format!("cannot create `{}`: {e}", spec.out.display())),
    };
    let bar = progress_bar(spec.progress, mine.len());
    let results: Vec<Result<CaseResult, Box<(Case, RunError)>>> = pool.install(|| {
        mine.par_iter()
            .map(|case| {
                let result = run_case(spec, case, &set_names, staging.staging(), interrupt.clone());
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
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut picture = None;
    let mut runs = Vec::new();
    for result in results {
        match result.map_err(|b| *b) {
            Ok(r) => {
                figures.push((legend(&r.case), r.figures));
                rows.push(r.row);
                if let Some((diagram, run)) = r.report {
                    picture.get_or_insert(diagram);
                    runs.push(run);
                }
            }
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
    let page = picture.map(|diagram| {
        render_html(&ReportInput {
            title: format!("sweep of {}", spec.base.diagram.display()),
            diagram,
            runs,
            sweep: Some(rows.clone()),
        })
    });
    let written = write_tables(staging.staging(), &rows)
        .and_then(|()| {
            page.map_or(Ok(()), |html| {
                std::fs::write(staging.staging().join("report.html"), html)
            })
        })
        .and_then(|()| {
            let dir = staging.staging().join("figures");
            std::fs::create_dir_all(&dir)?;
            write_figures(&dir, &overlay(&figures))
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
        "{} cases{shard_note}, {failed} not ok; wrote {}/sweep.csv, sweep.md, {}figures/ and one folder per case",
        rows.len(),
        dir.display(),
        if spec.report { "report.html, " } else { "" }
    );
    if failed > 0 {
        Exit::message(3, text)
    } else {
        Exit::stdout(0, text)
    }
}

fn progress_bar(wanted: bool, n: usize) -> indicatif::ProgressBar {
    if !wanted || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} cases, {elapsed} elapsed, about {eta} left",
    ) {
        bar.set_style(style);
    }
    bar
}

fn run_case(
    spec: &SweepSpec,
    case: &Case,
    set_names: &[&String],
    root: &Path,
    interrupt: Arc<AtomicBool>,
) -> Result<CaseResult, Box<(Case, RunError)>> {
    let mut run = spec.base.clone();
    for (k, v) in &case.settings {
        if set_names.contains(&k) {
            run.overrides.sets.push((k.clone(), v.clone()));
        } else {
            run.overrides.variants.push((k.clone(), v.clone()));
        }
    }
    run.out = Some(root.join(&case.dir));
    run.report = if spec.report {
        ReportMode::Data
    } else {
        ReportMode::Off
    };
    let mut report = execute(&run, Some(interrupt)).map_err(|e| Box::new((case.clone(), e)))?;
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
    Ok(CaseResult {
        case: case.clone(),
        row,
        figures: report.figures,
        report: report.report,
    })
}

/// Flattens nested metrics into dotted column names; lists (geometry) are left out.
fn flatten(prefix: &str, value: &Value, row: &mut IndexMap<String, String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&name, v, row);
            }
        }
        Value::Array(_) => {}
        Value::Null => {
            row.insert(prefix.to_string(), String::new());
        }
        Value::String(s) => {
            row.insert(prefix.to_string(), s.clone());
        }
        other => {
            row.insert(prefix.to_string(), other.to_string());
        }
    }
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

fn write_tables(dir: &Path, rows: &[IndexMap<String, String>]) -> std::io::Result<()> {
    write_csv(&dir.join("sweep.csv"), rows)?;
    std::fs::write(dir.join("sweep.md"), markdown(rows))
}

fn write_csv(path: &Path, rows: &[IndexMap<String, String>]) -> std::io::Result<()> {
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
/// case index, columns united) into one `sweep.csv` and `sweep.md`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Exit {
    let mut rows: Vec<IndexMap<String, String>> = Vec::new();
    for dir in dirs {
        let path = dir.join("sweep.csv");
        let mut reader = match csv::Reader::from_path(&path) {
            Ok(r) => r,
            Err(e) => return Exit::message(1, format!("cannot read `{}`: {e}", path.display())),
        };
        let header = match reader.headers() {
            Ok(h) => h.clone(),
            Err(e) => return Exit::message(1, format!("`{}`: {e}", path.display())),
        };
        for record in reader.records() {
            match record {
                Ok(r) => rows.push(
                    header
                        .iter()
                        .map(str::to_string)
                        .zip(r.iter().map(str::to_string))
                        .collect(),
                ),
                Err(e) => return Exit::message(1, format!("`{}`: {e}", path.display())),
            }
        }
    }
    rows.sort_by_key(|r| {
        r.get("case")
            .and_then(|c| c.parse::<usize>().ok())
            .unwrap_or(usize::MAX)
    });
    let indices: Vec<&String> = rows.iter().filter_map(|r| r.get("case")).collect();
    if let Some(w) = indices.windows(2).find(|w| w[0] == w[1]) {
        return Exit::message(1, format!("case {} appears in more than one shard", w[0]));
    }
    if let Err(e) = std::fs::create_dir_all(out).and_then(|()| write_tables(out, &rows)) {
        return Exit::message(1, format!("cannot write `{}`: {e}", out.display()));
    }
    Exit::stdout(
        0,
        format!(
            "{} cases from {} shards; wrote {}/sweep.csv, sweep.md",
            rows.len(),
            dirs.len(),
            out.display()
        ),
    )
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
        let c = cases(&s, &v);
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
        let all = cases(&s, &v);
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
