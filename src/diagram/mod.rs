//! Diagrams: the YAML format ([`schema`]), reading files ([`load`]), parsing wires
//! ([`endpoint`]) and resolving a diagram into a flat list of primitive blocks ([`resolve`](mod@resolve)):
//! parameters evaluated, `use:` subsystems and variants expanded, `--set`/`--variant` applied,
//! names flattened (`susp_fl.damper.force`).

pub mod endpoint;
pub mod json_schema;
pub mod load;
pub mod resolve;
pub mod schema;

use std::path::PathBuf;

use indexmap::IndexMap;

use crate::blocks::{Block, BlockType, ParamValue, Params};
use crate::error::Loc;

pub use resolve::{Access, Overrides, resolve};

pub use crate::solver::{Method, Tolerances};

/// Evaluated solver settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// Integration method.
    pub method: Method,
    /// Step (s).
    pub dt: f64,
    /// Start time (s).
    pub t0: f64,
    /// End time (s).
    pub t_end: f64,
    /// Error control of a variable-step method.
    pub tolerances: Tolerances,
    /// Whether a fixed-step method locates zero crossings too (`zero_crossing: true`).
    pub zero_crossing: bool,
    /// The most events per second of simulated time before the run is called chattering.
    pub max_events_per_s: f64,
    /// Log rows on this regular grid (s), read from each step's interpolant, instead of at the
    /// steps (`output_dt`, `--output-dt`).
    pub output_dt: Option<f64>,
    /// Whether the model's evaluations are compiled to machine code (`accelerate: true`,
    /// `--accelerate`; see [`crate::accel`]).
    pub accelerate: bool,
}

impl SolverSettings {
    /// The number of fixed steps from `t0` to `t_end`: `(t_end − t0)/dt` when that is a whole
    /// number (to 1e-9 relative), else one more, the last one shorter so that it ends exactly on `t_end`.
    pub fn steps(&self) -> u64 {
        let ratio = (self.t_end - self.t0) / self.dt;
        let nearest = ratio.round();
        if self.on_grid() {
            nearest as u64
        } else {
            ratio.ceil() as u64
        }
    }

    /// Whether `t_end − t0` is a whole number of steps (to 1e-9 relative).
    pub fn on_grid(&self) -> bool {
        is_multiple(self.t_end - self.t0, self.dt)
    }
}

/// Whether `span` is a whole number of `step`s, to 1e-9 relative (a fixed step's grid, a sample
/// period divided by the step).
pub fn is_multiple(span: f64, step: f64) -> bool {
    let ratio = span / step;
    let nearest = ratio.round();
    (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0)
}

/// A primitive block instance of the flattened diagram.
#[derive(Debug, Clone)]
pub struct FlatBlock {
    /// Flattened path (`corner_rr.tire`).
    pub path: String,
    /// Its type.
    pub block_type: &'static BlockType,
    /// Its evaluated parameters.
    pub params: Params,
    /// The built block (shared with the sweep's runs that build it alike).
    pub block: std::sync::Arc<dyn Block>,
    /// Where its entry is written.
    pub loc: Option<Loc>,
    /// The data files its parameters name (canonical paths).
    pub data_files: Vec<std::path::PathBuf>,
}

/// The driving end of a wire: an output port of a primitive block, maybe one element of it.
#[derive(Debug, Clone)]
pub struct OutRef {
    /// Index into [`FlatDiagram::blocks`].
    pub block: usize,
    /// Output port name (checked when the graph is built).
    pub port: String,
    /// The element picked by `[i]`, if any.
    pub index: Option<usize>,
}

/// The driven end of a wire: an input port of a primitive block.
#[derive(Debug, Clone)]
pub struct InRef {
    /// Index into [`FlatDiagram::blocks`].
    pub block: usize,
    /// Input port name (checked when the graph is built).
    pub port: String,
}

/// One wire between primitive blocks, after subsystem boundaries were looked through.
#[derive(Debug, Clone)]
pub struct FlatConnection {
    /// Source.
    pub from: OutRef,
    /// Destination.
    pub to: InRef,
    /// The connection as written (or the boundary entry that implied it).
    pub text: String,
    /// Where it is written.
    pub loc: Option<Loc>,
}

/// A subsystem instance of the flattened diagram, for pictures and alias names.
#[derive(Debug, Clone)]
pub struct SubsystemInfo {
    /// Flattened path of the instance.
    pub path: String,
    /// The file it was expanded from.
    pub file: PathBuf,
    /// The variant choice it stands for, when it is one.
    pub variant: Option<String>,
}

/// A raw section (metrics, plots) of the top-level file, kept for its own module to interpret.
#[derive(Debug, Clone)]
pub struct RawEntry {
    /// The entry's value.
    pub value: ParamValue,
    /// Where it is written.
    pub loc: Option<Loc>,
}

/// Everything about a resolved diagram except its blocks and wires: what the run, the outputs
/// and the reports need after the model is compiled.
#[derive(Debug, Clone)]
pub struct DiagramInfo {
    /// The diagram's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The top-level file.
    pub path: PathBuf,
    /// Solver settings after command-line overrides.
    pub solver: SolverSettings,
    /// The top-level parameters, evaluated.
    pub parameters: IndexMap<String, f64>,
    /// `log:` entries of the top-level file, if it has the section.
    pub log: Option<Vec<(String, Option<Loc>)>>,
    /// Subsystem instances.
    pub subsystems: Vec<SubsystemInfo>,
    /// Variant choices made: (variant block path, choice).
    pub variants: Vec<(String, String)>,
    /// The `metrics:` section.
    pub metrics: IndexMap<String, RawEntry>,
    /// The `plots:` section.
    pub plots: IndexMap<String, RawEntry>,
    /// Every file the diagram read (canonical path, content hash), sorted: an output folder
    /// holding one is never replaced, and sweep shards compare them.
    pub files: Vec<(PathBuf, String)>,
    /// The top-level file's `inputs:` and `outputs:`: what the diagram exposes as an FMU.
    pub interface: Vec<InterfacePort>,
    /// What the top-level parameters say of themselves (`{value: 3200, unit: N.s/m, doc: …}`).
    pub parameter_notes: IndexMap<String, ParameterNote>,
    /// What acceleration did, when the solver asked for it: the compiled code's report, or
    /// why the model runs interpreted.
    pub acceleration: Option<Result<crate::accel::Report, String>>,
}

/// A parameter's unit and description, when it is written as `{value: …, unit: …, doc: …}`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParameterNote {
    /// Its unit.
    pub unit: Option<String>,
    /// Free text.
    pub doc: Option<String>,
}

/// One entry of a top-level diagram's `inputs:` or `outputs:`. An input is an `inport` block
/// of its name (its signal `NAME.out`); an output names the signal it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfacePort {
    /// Its name.
    pub name: String,
    /// Input or output.
    pub direction: Direction,
    /// Its width.
    pub width: usize,
    /// SI unit (`-` when not given).
    pub unit: String,
    /// Free text.
    pub doc: String,
    /// An input's value until an importer sets it; an output's start values are not known
    /// before the model is evaluated (empty).
    pub default: Vec<f64>,
    /// The signal behind it: the inport's `NAME.out`, or the output's `from`.
    pub signal: String,
}

/// Which way an interface port points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Set from outside.
    Input,
    /// Read from outside.
    Output,
}

impl DiagramInfo {
    /// The canonical paths of every file the diagram read (an output folder must hold none).
    pub fn read_paths(&self) -> Vec<PathBuf> {
        self.files.iter().map(|(path, _)| path.clone()).collect()
    }
}

/// A diagram resolved into primitive blocks and wires between them.
#[derive(Debug)]
pub struct FlatDiagram {
    /// Name, solver, parameters and the sections read after the run.
    pub info: DiagramInfo,
    /// Primitive blocks, in file order (depth first through subsystems).
    pub blocks: Vec<FlatBlock>,
    /// Wires.
    pub connections: Vec<FlatConnection>,
    /// Subsystem boundary outputs as signal names (`susp_fl.f`) and the output behind each.
    pub aliases: Vec<(String, OutRef)>,
}
