//! The `blocksim` command line: argument parsing only; the commands live in
//! `blocksim::commands`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use blocksim::commands::{self, Exit, run::RunSpec};
use blocksim::diagram::{Access, Overrides};
use blocksim::interrupt::Interrupt;
use clap::{Args, Parser, Subcommand};

/// blocksim: block-diagram dataflow simulation (YAML diagrams, typed blocks, fixed-step RK4).
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a diagram; write DIR/signals.csv and DIR/summary.json.
    Run(RunArgs),
    /// Validate a diagram and print its evaluation schedule.
    Check(DiagramArgs),
    /// The block catalogue: every type, or one type's ports, parameters and docs.
    Blocks {
        /// A block type to document.
        #[arg(value_name = "TYPE")]
        name: Option<String>,
        /// The whole catalogue as one Markdown page (docs/blocks.md).
        #[arg(long, conflicts_with = "name")]
        markdown: bool,
    },
    /// Every loggable signal of the flattened diagram.
    Signals(DiagramArgs),
    /// Run every combination of --set and --variant lists in parallel; write DIR/sweep.csv.
    Sweep(SweepArgs),
    /// The largest value of a parameter for which a criterion over the metrics holds, per
    /// combination of the other lists (coarse scan, then bisection); write DIR/search.csv.
    Search(SearchArgs),
    /// Join the sweep.csv files of several shards (`sweep --shard K/N`) into one.
    SweepMerge {
        /// The shards' sweep folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged sweep.csv and sweep.md.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Replace DIR even if it is a non-empty folder that blocksim did not write.
        #[arg(long)]
        force: bool,
    },
    /// Export the diagram as a co-simulation FMU (FMI 2.0 or 3.0, x86_64 Linux).
    ExportFmu {
        #[command(flatten)]
        diagram: DiagramArgs,
        /// The FMU to write: NAME.fmu (NAME becomes its model identifier).
        #[arg(long, value_name = "NAME.fmu")]
        out: PathBuf,
        /// The FMI version: 2 or 3.
        #[arg(long, value_name = "2|3", default_value = "3", value_parser = blocksim::fmi::description::FmiVersion::parse)]
        fmi: blocksim::fmi::description::FmiVersion,
        /// Replace the FMU if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Print the JSON Schema of the diagram format (for editor completion and checks).
    Schema,
    /// The diagram as Graphviz DOT (or SVG through Graphviz).
    Graph {
        #[command(flatten)]
        diagram: DiagramArgs,
        /// Output format: dot, or svg (needs Graphviz's `dot`).
        #[arg(long, default_value = "dot")]
        format: String,
    },
}

#[derive(Args)]
struct DiagramArgs {
    /// The diagram file (YAML).
    diagram: PathBuf,
    /// Set a parameter: NAME=VALUE (diagram) or PATH.NAME=VALUE (block or subsystem).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = Overrides::parse_pair)]
    sets: Vec<(String, String)>,
    /// Choose a variant: SLOT=CHOICE (a diagram-level variant name or a variant block path).
    #[arg(long = "variant", value_name = "SLOT=CHOICE", value_parser = Overrides::parse_pair)]
    variants: Vec<(String, String)>,
    #[command(flatten)]
    access: AccessArgs,
}

#[derive(Args)]
struct AccessArgs {
    /// Also read `use:` subsystem files from this folder (repeatable).
    #[arg(long = "lib", value_name = "DIR")]
    libs: Vec<PathBuf>,
    /// Read `use:` files from anywhere, not only the diagram's project and --lib folders.
    #[arg(long)]
    allow_outside: bool,
    /// The most primitive blocks the flattened diagram may have.
    #[arg(long, value_name = "N", default_value_t = blocksim::diagram::resolve::DEFAULT_MAX_BLOCKS)]
    max_blocks: usize,
}

impl AccessArgs {
    fn apply(&self, overrides: &mut Overrides) {
        overrides.access = Access {
            libs: self.libs.clone(),
            allow_outside: self.allow_outside,
        };
        overrides.max_blocks = Some(self.max_blocks);
    }
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    diagram: DiagramArgs,
    #[command(flatten)]
    solver: SolverArgs,
    #[command(flatten)]
    logging: LogArgs,
    /// Output folder (default out/<diagram name>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace the output folder even if it is a non-empty folder that blocksim did not write.
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
struct SolverArgs {
    /// End time (s), instead of the diagram's.
    #[arg(long, value_name = "S", value_parser = finite)]
    t_end: Option<f64>,
    /// Fixed step (s), instead of the diagram's.
    #[arg(long, value_name = "S", value_parser = finite)]
    dt: Option<f64>,
    /// Solver method, instead of the diagram's.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(blocksim::solver::Method::NAMES))]
    solver: Option<String>,
    /// Relative tolerance of a variable-step method.
    #[arg(long, value_name = "X", value_parser = finite)]
    rtol: Option<f64>,
    /// Absolute tolerance of a variable-step method.
    #[arg(long, value_name = "X", value_parser = finite)]
    atol: Option<f64>,
    /// The longest step of a variable-step method (s).
    #[arg(long, value_name = "S", value_parser = finite)]
    max_step: Option<f64>,
    /// Log rows on this regular grid (s) instead of at the steps.
    #[arg(long, value_name = "S", value_parser = positive)]
    output_dt: Option<f64>,
    /// Compile the model's evaluations to machine code (same results, faster; see
    /// docs/accelerate.md).
    #[arg(long)]
    accelerate: bool,
}

#[derive(Args)]
struct LogArgs {
    /// Record only these signals (repeatable or comma-separated); `none` records none, `all`
    /// every output of every block.
    #[arg(long = "log", value_name = "SIGNAL")]
    log: Vec<String>,
    /// Keep every N-th step in signals.csv (metrics still use every step).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    log_every: u64,
    /// Refuse to start a run whose recordings would need more memory than this (MiB).
    #[arg(long, value_name = "MIB", default_value_t = commands::run::DEFAULT_MAX_LOG_MB, value_parser = positive)]
    max_log_mb: f64,
    /// Also draw these signals against time as DIR/plotN.svg (repeatable; comma-separated).
    #[arg(long = "plot", value_name = "SIGNAL[,SIGNAL...]")]
    plots: Vec<String>,
    /// Also write DIR/report.html: one offline page to inspect the signals and the diagram.
    #[arg(long)]
    report: bool,
    /// The signals' file format: csv (signals.csv) or parquet (signals.parquet; a sweep writes
    /// one file of every case and also sweep.parquet).
    #[arg(long, value_enum, default_value_t = blocksim::output::Format::Csv)]
    format: blocksim::output::Format,
}

/// The lists of a sweep or a search, its folder and its workers.
#[derive(Args)]
struct GridArgs {
    /// A parameter and its values: NAME=V1,V2,… (repeatable; every combination runs).
    #[arg(long = "set", value_name = "NAME=V1,V2,...", value_parser = commands::sweep::parse_list)]
    sets: Vec<(String, Vec<String>)>,
    /// A variant slot and its choices: SLOT=A,B,… (repeatable).
    #[arg(long = "variant", value_name = "SLOT=A,B,...", value_parser = commands::sweep::parse_list)]
    variants: Vec<(String, Vec<String>)>,
    /// The output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    jobs: Option<u64>,
    /// Replace the folder even if it is a non-empty folder that blocksim did not write.
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
struct SweepArgs {
    /// The diagram file (YAML).
    diagram: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// Run only the K-th of N deterministic slices of the cases (1 ≤ K ≤ N).
    #[arg(long, value_name = "K/N", value_parser = commands::sweep::parse_shard)]
    shard: Option<(usize, usize)>,
    /// No progress bar, even on a terminal.
    #[arg(long)]
    no_progress: bool,
    /// Refuse sweeps of more cases than this.
    #[arg(long, value_name = "N", default_value_t = commands::sweep::DEFAULT_MAX_CASES)]
    max_cases: usize,
    /// Figures: `overlay` (every case in one figure, in DIR/figures/) or also `per-case` (in
    /// each case's folder).
    #[arg(long, value_enum, default_value_t = commands::sweep::Figures::Overlay)]
    figures: commands::sweep::Figures,
    #[command(flatten)]
    access: AccessArgs,
    #[command(flatten)]
    solver: SolverArgs,
    #[command(flatten)]
    logging: LogArgs,
}

#[derive(Args)]
struct SearchArgs {
    /// The diagram file (YAML).
    diagram: PathBuf,
    /// The diagram parameter searched (`speed_kmh`).
    #[arg(long, value_name = "NAME")]
    param: String,
    /// Its range: LOW,HIGH.
    #[arg(long, value_name = "LOW,HIGH", value_parser = range)]
    range: (f64, f64),
    /// The criterion, an expression over the metrics (`track.passed && contact_loss_s.rr == 0`).
    #[arg(long, value_name = "EXPR")]
    until: String,
    /// How close the bisection brings the boundary (in the parameter's unit).
    #[arg(long, value_name = "X", default_value_t = 0.1, value_parser = positive)]
    tol: f64,
    /// Points of the coarse scan, both ends included (at least 2).
    #[arg(long, value_name = "N", default_value_t = 9, value_parser = clap::value_parser!(u64).range(2..=1000))]
    scan: u64,
    /// The other lists (one search per combination), the folder and the workers.
    #[command(flatten)]
    grid: GridArgs,
    #[command(flatten)]
    access: AccessArgs,
    #[command(flatten)]
    solver: SolverArgs,
}

/// `LOW,HIGH`.
fn range(text: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = text
        .split_once(',')
        .ok_or_else(|| format!("`{text}` is not LOW,HIGH"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{s}` is not a number"))
    };
    Ok((number(lo)?, number(hi)?))
}

impl SolverArgs {
    fn apply(&self, overrides: &mut Overrides) {
        overrides.t_end = self.t_end;
        overrides.dt = self.dt;
        overrides.method = self.solver.clone();
        overrides.rtol = self.rtol;
        overrides.atol = self.atol;
        overrides.max_step = self.max_step;
        overrides.output_dt = self.output_dt;
        overrides.accelerate = self.accelerate;
    }
}

impl LogArgs {
    fn spec(&self, diagram: PathBuf, overrides: Overrides, out: Option<PathBuf>) -> RunSpec {
        RunSpec {
            diagram,
            overrides,
            log: self.log.clone(),
            log_every: self.log_every,
            max_log_mb: self.max_log_mb,
            out,
            folder: commands::run::Folder::default(),
            plots: self.plots.clone(),
            report: commands::run::ReportMode::Off,
            case: None,
            files: commands::run::RunFiles {
                signals: commands::run::Signals::File(self.format),
                figures: true,
            },
            parsed: None,
        }
    }
}

impl DiagramArgs {
    fn overrides(&self) -> Overrides {
        let mut overrides = Overrides {
            sets: self.sets.clone(),
            variants: self.variants.clone(),
            ..Overrides::default()
        };
        self.access.apply(&mut overrides);
        overrides
    }
}

/// A finite number (`inf` and `nan` are refused).
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(format!("{x} is not a finite number")),
        Err(_) => Err(format!("`{text}` is not a number")),
    }
}

/// A finite number above zero.
fn positive(text: &str) -> Result<f64, String> {
    match finite(text)? {
        x if x > 0.0 => Ok(x),
        x => Err(format!("{x} is not above zero")),
    }
}

fn main() -> ExitCode {
    let color = std::io::stderr().is_terminal();
    let _ = miette::set_hook(Box::new(move |_| {
        Box::new(
            miette::MietteHandlerOpts::new()
                .color(color)
                .unicode(color)
                .wrap_lines(color)
                .build(),
        )
    }));
    let cli = Cli::parse();
    let exit = match cli.command {
        Command::Run(args) => {
            let mut overrides = args.diagram.overrides();
            args.solver.apply(&mut overrides);
            let mut spec = args.logging.spec(args.diagram.diagram, overrides, args.out);
            spec.folder = commands::run::Folder::Own { force: args.force };
            if args.logging.report {
                spec.report = commands::run::ReportMode::Page;
            }
            commands::run::command(&spec)
        }
        Command::Sweep(args) => {
            let mut overrides = Overrides::default();
            args.solver.apply(&mut overrides);
            args.access.apply(&mut overrides);
            let spec = commands::sweep::SweepSpec {
                base: args.logging.spec(args.diagram, overrides, None),
                sets: args.grid.sets,
                variants: args.grid.variants,
                out: args.grid.out,
                jobs: args.grid.jobs.map(|j| j as usize),
                shard: args.shard,
                progress: !args.no_progress,
                report: args.logging.report,
                max_cases: args.max_cases,
                force: args.grid.force,
                figures: args.figures,
                format: args.logging.format,
            };
            commands::sweep::command(&spec, &Interrupt::installed())
        }
        Command::Search(args) => {
            let mut overrides = Overrides::default();
            args.solver.apply(&mut overrides);
            args.access.apply(&mut overrides);
            let logging = LogArgs {
                log: vec!["none".into()],
                log_every: 1,
                max_log_mb: commands::run::DEFAULT_MAX_LOG_MB,
                plots: Vec::new(),
                report: false,
                format: blocksim::output::Format::Csv,
            };
            let spec = commands::search::SearchSpec {
                base: logging.spec(args.diagram, overrides, None),
                param: args.param,
                range: args.range,
                until: args.until,
                tol: args.tol,
                scan: args.scan as usize,
                sets: args.grid.sets,
                variants: args.grid.variants,
                out: args.grid.out,
                jobs: args.grid.jobs.map(|j| j as usize),
                force: args.grid.force,
            };
            commands::search::command(&spec, &Interrupt::installed())
        }
        Command::SweepMerge { dirs, out, force } => commands::sweep::merge(&dirs, &out, force),
        Command::Schema => Exit::stdout(
            0,
            serde_json::to_string_pretty(&blocksim::diagram::json_schema::diagram_schema())
                .unwrap_or_default(),
        ),
        Command::Check(d) => commands::check(&d.diagram, &d.overrides()),
        Command::ExportFmu {
            diagram,
            out,
            fmi,
            force,
        } => commands::export_fmu::command(&commands::export_fmu::ExportSpec {
            diagram: diagram.diagram.clone(),
            overrides: diagram.overrides(),
            out,
            version: fmi,
            force,
        }),
        Command::Blocks { markdown: true, .. } => {
            commands::Exit::stdout(0, commands::catalogue::markdown())
        }
        Command::Blocks { name, .. } => commands::catalogue::blocks(name.as_deref()),
        Command::Signals(d) => commands::signals(&d.diagram, &d.overrides()),
        Command::Graph { diagram, format } => {
            commands::graph(&diagram.diagram, &diagram.overrides(), &format)
        }
    };
    report(exit)
}

fn report(exit: Exit) -> ExitCode {
    if let Some(text) = &exit.stdout {
        let mut out = std::io::stdout().lock();
        let _ = out.write_all(text.as_bytes());
        if !text.ends_with('\n') {
            let _ = out.write_all(b"\n");
        }
    }
    if let Some(text) = &exit.stderr {
        eprintln!("{text}");
    }
    if let Some(error) = exit.diagnostic {
        eprintln!("{:?}", miette::Report::new(error));
    }
    ExitCode::from(exit.code)
}
