//! `blocksim search`: the largest value of one parameter for which a criterion over a run's
//! metrics holds (the critical entry speed of a lane change), for every combination of the
//! other `--set` and `--variant` lists. Per combination: a coarse scan of the range (its points
//! run in parallel), then bisection between the highest passing point and the failing point
//! above it until they are `--tol` apart. A scan that finds a pass above a failure warns that
//! the criterion is not monotone in the parameter (the answer is then the highest boundary). A
//! run that fails numerically (a block fault, a non-finite value) counts as failing the
//! criterion.
//! Writes `search.csv`, `search.md`, the pass/fail figure `search.svg`/`.png` and one
//! `summary.json` per evaluation under `evals/`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use indexmap::IndexMap;
use rayon::prelude::*;
use serde_json::Value;

use super::Exit;
use super::run::{Folder, RunError, RunFiles, RunSpec, Signals, execute};
use super::sweep::{Case, cases, with_settings};
use crate::diagram::resolve::resolve_cached;
use crate::expr::{Binding, Expr};
use crate::interrupt::Interrupt;
use crate::output::OutDir;
use crate::output::folder::Policy;
use crate::output::plot::{Figure, Line, write_figures};
use crate::output::summary::Summary;
use crate::pipeline::BuildCache;
use crate::sim::Status;

/// What to search.
#[derive(Debug, Clone)]
pub struct SearchSpec {
    /// The run template: diagram, fixed overrides. Its `out` is ignored.
    pub base: RunSpec,
    /// The parameter searched (`speed_kmh`).
    pub param: String,
    /// Its range, low to high.
    pub range: (f64, f64),
    /// The criterion: an expression over the metrics and the diagram parameters
    /// (`track.passed && contact_loss_s.rr == 0`; true is non-zero).
    pub until: String,
    /// The width the bisection narrows the boundary to.
    pub tol: f64,
    /// Points of the coarse scan, the ends included.
    pub scan: usize,
    /// The other lists: every combination gets its own search.
    pub sets: Vec<(String, Vec<String>)>,
    /// The variant lists.
    pub variants: Vec<(String, Vec<String>)>,
    /// The output folder.
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    pub jobs: Option<usize>,
    /// Replace a non-empty folder that blocksim did not write.
    pub force: bool,
}

/// One evaluation: the parameter's value and whether the criterion held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The parameter's value.
    pub value: f64,
    /// Whether the criterion held.
    pub passes: bool,
}

/// The search of one combination.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The combination (the other lists' settings).
    pub combination: Case,
    /// Every evaluation, in the order made.
    pub points: Vec<Point>,
    /// The highest passing value found (`None`: the criterion fails over the whole range).
    pub critical: Option<f64>,
    /// The lowest failing value above it (`None`: it passes up to the top of the range).
    pub failing: Option<f64>,
    /// Whether the scan found a pass above a failure.
    pub non_monotone: bool,
    /// Wall time of this combination's runs (s).
    pub wall_s: f64,
}

/// The criterion compiled over the metric names it reads.
struct Criterion {
    expr: Expr,
    names: Vec<String>,
}

impl Criterion {
    fn new(source: &str) -> Result<Self, String> {
        let names = crate::expr::variables(source).map_err(|e| format!("--until: {e}"))?;
        let lookup = |n: &str| names.iter().position(|k| k == n).map(Binding::Slot);
        let known: Vec<&str> = names.iter().map(String::as_str).collect();
        let expr = Expr::compile(source, &lookup, &known).map_err(|e| format!("--until: {e}"))?;
        Ok(Self { expr, names })
    }

    /// Whether the criterion holds over a run's metrics (booleans count as 1 and 0) and its
    /// diagram parameters (a metric of the same name comes first).
    fn holds(&self, summary: &Summary) -> Result<bool, String> {
        let mut flat = IndexMap::new();
        numbers("", &summary.metrics, &mut flat);
        for (name, value) in &summary.parameters {
            flat.entry(name.clone()).or_insert(*value);
        }
        let values = self
            .names
            .iter()
            .map(|n| {
                flat.get(n.as_str()).copied().ok_or_else(|| {
                    format!(
                        "--until reads `{n}`, which is neither a metric nor a parameter of the run{}; the metrics are {}",
                        crate::suggest::did_you_mean(n, flat.keys().map(String::as_str)),
                        numbered_metrics(&summary.metrics).join(", ")
                    )
                })
            })
            .collect::<Result<Vec<f64>, String>>()?;
        let v = self.expr.eval(&values);
        Ok(v != 0.0 && !v.is_nan())
    }
}

/// The names of a run's numeric metrics.
fn numbered_metrics(metrics: &Value) -> Vec<String> {
    let mut flat = IndexMap::new();
    numbers("", metrics, &mut flat);
    flat.into_keys().collect()
}

/// The numeric leaves of nested metrics by dotted name (`track.passed`, `contact_loss_s.rr`),
/// booleans as 1 and 0.
fn numbers(prefix: &str, value: &Value, out: &mut IndexMap<String, f64>) {
    crate::metrics::for_each_leaf(prefix, value, &mut |name, leaf| {
        let x = match leaf {
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            Value::Number(n) => n.as_f64(),
            _ => None,
        };
        if let Some(x) = x {
            out.insert(name, x);
        }
    });
}

/// The evaluations of a search, and where their summaries go.
struct Evaluator<'a> {
    spec: &'a SearchSpec,
    criterion: Criterion,
    parsed: Arc<BuildCache>,
    evals: PathBuf,
    interrupt: &'a Interrupt,
}

impl Evaluator<'_> {
    /// Runs the combination with the parameter at `value`: whether the criterion holds.
    fn passes(&self, combination: &Case, value: f64) -> Result<bool, String> {
        let set_names: Vec<&String> = self.spec.sets.iter().map(|(k, _)| k).collect();
        let mut run = with_settings(&self.spec.base, &combination.settings, &set_names);
        run.overrides
            .sets
            .push((self.spec.param.clone(), format!("{value:?}")));
        let dir = format!("{}_{}-{value:?}", combination.dir, self.spec.param);
        run.out = Some(self.evals.join(dir));
        run.folder = Folder::Case;
        run.log = vec!["none".into()];
        run.files = RunFiles {
            signals: Signals::Dropped,
            figures: false,
        };
        run.parsed = Some(self.parsed.clone());
        let at = |m: String| {
            format!(
                "{} = {value} ({}): {m}",
                self.spec.param,
                combination.label()
            )
        };
        match execute(&run, self.interrupt) {
            // a run the simulation could not finish (a fault, a non-finite value) fails
            Ok(report) if report.status == Status::Failed => Ok(false),
            Ok(report) if report.status == Status::Interrupted => Err(at("interrupted".into())),
            Ok(report) => self.criterion.holds(&report.summary).map_err(at),
            Err(RunError::Diagram(e)) => Err(at(e.message)),
            Err(RunError::Io(m) | RunError::Interrupted(m)) => Err(at(m)),
        }
    }

    /// The search of one combination: scan, then bisect.
    fn search(&self, combination: &Case) -> Result<Outcome, String> {
        let started = Instant::now();
        let (lo, hi) = self.spec.range;
        let n = self.spec.scan.max(2);
        let grid: Vec<f64> = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect();
        let scanned: Vec<bool> = grid
            .par_iter()
            .with_max_len(1) // one run per task: runs differ in length
            .map(|&v| self.passes(combination, v))
            .collect::<Result<_, _>>()?;
        let mut points: Vec<Point> = grid
            .iter()
            .zip(&scanned)
            .map(|(&value, &passes)| Point { value, passes })
            .collect();
        let non_monotone = scanned.windows(2).any(|w| !w[0] && w[1]);
        // the highest pass of the scan that a failure follows, or the top of the range
        let (critical, failing) = match scanned.iter().rposition(|&p| p) {
            None => (None, Some(lo)),
            Some(i) if i == n - 1 => (Some(hi), None),
            Some(i) => {
                let (mut pass, mut fail) = (grid[i], grid[i + 1]);
                while fail - pass > self.spec.tol {
                    if self.interrupt.requested() {
                        return Err("interrupted".into());
                    }
                    let mid = 0.5 * (pass + fail);
                    let passes = self.passes(combination, mid)?;
                    points.push(Point { value: mid, passes });
                    if passes {
                        pass = mid;
                    } else {
                        fail = mid;
                    }
                }
                (Some(pass), Some(fail))
            }
        };
        Ok(Outcome {
            combination: combination.clone(),
            points,
            critical,
            failing,
            non_monotone,
            wall_s: started.elapsed().as_secs_f64(),
        })
    }
}

/// `blocksim search`: exit status and what to print.
pub fn command(spec: &SearchSpec, interrupt: &Interrupt) -> Exit {
    let (lo, hi) = spec.range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Exit::message(
            2,
            format!("--range {lo},{hi}: need LOW,HIGH with LOW < HIGH"),
        );
    }
    if !(spec.tol > 0.0 && spec.tol.is_finite()) {
        return Exit::message(2, format!("--tol {}: must be a positive number", spec.tol));
    }
    if spec.sets.iter().any(|(k, _)| *k == spec.param) {
        return Exit::message(
            2,
            format!(
                "`{}` is the searched parameter; it cannot also be a --set list",
                spec.param
            ),
        );
    }
    let criterion = match Criterion::new(&spec.until) {
        Ok(c) => c,
        Err(m) => return Exit::message(2, m),
    };
    let combinations = match cases(&spec.sets, &spec.variants, super::sweep::DEFAULT_MAX_CASES) {
        Ok(c) => c,
        Err(m) => return Exit::message(2, m),
    };
    let parsed = Arc::new(BuildCache::default());
    let flat = match resolve_cached(&spec.base.diagram, &spec.base.overrides, &parsed.files) {
        Ok(f) => f,
        Err(e) => return Exit::diagram(e),
    };
    if !flat.info.parameters.contains_key(&spec.param) {
        return Exit::message(
            1,
            format!(
                "--param {}: the diagram has no parameter `{}`{}",
                spec.param,
                spec.param,
                crate::suggest::did_you_mean(
                    &spec.param,
                    flat.info.parameters.keys().map(String::as_str)
                )
            ),
        );
    }
    let reads = flat.info.read_paths();
    let staging = match OutDir::begin(
        &spec.out,
        &Policy {
            force: spec.force,
            reads: &reads,
        },
        &super::run::identity(&flat.info, "search"),
    ) {
        Ok(s) => s,
        Err(m) => return Exit::message(1, m),
    };
    drop(flat);
    let evals = staging.staging().join("evals");
    if let Err(e) = std::fs::create_dir_all(&evals) {
        return Exit::message(1, format!("cannot create `{}`: {e}", evals.display()));
    }
    let (jobs, jobs_warning) = super::sweep::worker_count(spec.jobs);
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(p) => p,
        Err(e) => return Exit::message(1, format!("cannot start worker threads: {e}")),
    };
    let evaluator = Evaluator {
        spec,
        criterion,
        parsed,
        evals,
        interrupt,
    };
    let started = Instant::now();
    let outcomes: Result<Vec<Outcome>, String> = pool.install(|| {
        combinations
            .par_iter()
            .with_max_len(1)
            .map(|c| evaluator.search(c))
            .collect()
    });
    let outcomes = match outcomes {
        Ok(o) => o,
        Err(m) => return Exit::message(if interrupt.requested() { 130 } else { 1 }, m),
    };
    let wall = started.elapsed().as_secs_f64();
    let written = write_results(staging.staging(), spec, &outcomes)
        .and_then(|()| {
            pool.install(|| write_figures(staging.staging(), &[figure(spec, &outcomes)]))
        })
        .and_then(|_| staging.commit());
    if let Err(e) = written {
        return Exit::message(
            1,
            format!("cannot write the search to `{}`: {e}", spec.out.display()),
        );
    }
    let evaluations: usize = outcomes.iter().map(|o| o.points.len()).sum();
    let mut text = String::new();
    for o in &outcomes {
        text.push_str(&format!("{}: {}\n", label(o), answer(spec, o)));
    }
    text.push_str(&format!(
        "{evaluations} runs in {wall:.1} s; wrote {}/search.csv, search.md, search.svg",
        spec.out.display()
    ));
    let warnings: Vec<String> = outcomes
        .iter()
        .filter(|o| o.non_monotone)
        .map(|o| {
            format!(
                "warning: {}: the criterion passes above a failure in the scan (not monotone in {}); the answer is the highest boundary",
                label(o),
                spec.param
            )
        })
        .collect();
    let warnings: Vec<String> = jobs_warning.into_iter().chain(warnings).collect();
    let mut exit = Exit::stdout(0, text);
    if !warnings.is_empty() {
        exit.stderr = Some(warnings.join("\n"));
    }
    exit
}

fn label(o: &Outcome) -> String {
    let l = o.combination.label();
    if l.is_empty() { "all".into() } else { l }
}

fn answer(spec: &SearchSpec, o: &Outcome) -> String {
    match (o.critical, o.failing) {
        (None, _) => format!("fails over the whole range (already at {})", spec.range.0),
        (Some(c), None) => format!("passes up to the top of the range ({c})"),
        (Some(c), Some(f)) => format!("{} = {c:.4} passes, {f:.4} fails", spec.param),
    }
}

fn write_results(dir: &Path, spec: &SearchSpec, outcomes: &[Outcome]) -> std::io::Result<()> {
    let mut rows: Vec<IndexMap<String, String>> = Vec::new();
    for o in outcomes {
        let mut row = IndexMap::new();
        for (k, v) in &o.combination.settings {
            row.insert(k.clone(), v.clone());
        }
        let show = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        row.insert(format!("{}_critical", spec.param), show(o.critical));
        row.insert(format!("{}_failing", spec.param), show(o.failing));
        row.insert("evaluations".into(), o.points.len().to_string());
        row.insert("monotone".into(), (!o.non_monotone).to_string());
        row.insert("wall_s".into(), format!("{:.3}", o.wall_s));
        rows.push(row);
    }
    let header: Vec<String> = rows
        .first()
        .map_or_else(Vec::new, |r| r.keys().cloned().collect());
    super::sweep::write_csv(&dir.join("search.csv"), &rows)?;
    let mut md = format!(
        "Search of `{}` over [{}, {}] to {} for `{}`\n\n| {} |\n|{}\n",
        spec.param,
        spec.range.0,
        spec.range.1,
        spec.tol,
        spec.until,
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for row in &rows {
        md.push_str(&format!(
            "| {} |\n",
            row.values().cloned().collect::<Vec<_>>().join(" | ")
        ));
    }
    std::fs::write(dir.join("search.md"), md)
}

/// Pass (1) or fail (0) against the parameter, one line per combination.
fn figure(spec: &SearchSpec, outcomes: &[Outcome]) -> Figure {
    Figure {
        name: "search".into(),
        title: format!("`{}` against {}", spec.until, spec.param),
        xlabel: spec.param.clone(),
        ylabel: "passes (1) or fails (0)".into(),
        lines: outcomes
            .iter()
            .map(|o| {
                let mut points: Vec<(f64, f64)> = o
                    .points
                    .iter()
                    .map(|p| (p.value, f64::from(u8::from(p.passes))))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Line {
                    label: label(o),
                    points,
                    look: Default::default(),
                }
            })
            .collect(),
        gates: Vec::new(),
        footprints: None,
    }
}
