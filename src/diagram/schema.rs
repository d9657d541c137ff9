//! The diagram format, version 1, as serde types. Every value that an error may have to point at
//! is a [`Spanned`], which keeps its line and column; unknown keys are refused (a typo in a key
//! is an error, not a silently ignored line).
//!
//! ```yaml
//! blocksim: 1
//! name: mass_spring_damper
//! solver: {method: rk4, dt: 0.01, t_end: 10.0}
//! parameters: {m: 1.0, k: 4.0}
//! blocks:
//!   inv_m: {type: gain, params: {k: "1/m"}}
//!   susp:  {use: blocks/suspension/passive.yaml, params: {c: 3200}}
//!   slot:  {variant: passive, choices: {passive: {use: a.yaml}, mr: {use: b.yaml}}}
//! connections: ["force.out -> sum.in1"]
//! ```

use indexmap::IndexMap;
use schemars::JsonSchema;
use serde::Deserialize;
pub use serde_saphyr::Spanned;

use crate::blocks::ParamValue;

/// The current (and only) version of the format.
pub const FORMAT_VERSION: u32 = 1;

/// One diagram file: a runnable model or a subsystem (which adds `inputs:`/`outputs:`).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DiagramFile {
    /// Format version; must be 1.
    #[schemars(with = "Option<u32>")]
    pub blocksim: Option<Spanned<u32>>,
    /// Short name; the default output folder is `out/<name>`.
    #[schemars(with = "Option<String>")]
    pub name: Option<Spanned<String>>,
    /// Free text.
    pub description: Option<String>,
    /// Fixed-step solver settings.
    #[schemars(with = "Option<SolverSection>")]
    pub solver: Option<Spanned<SolverSection>>,
    /// Named numbers (or expressions over the ones before them) that parameters may use.
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, ParamValue>")]
    pub parameters: IndexMap<String, Spanned<ParamValue>>,
    /// The blocks, by name.
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, BlockEntry>")]
    pub blocks: IndexMap<String, Spanned<BlockEntry>>,
    /// Wires, each `"block.port -> block.port"` (the source may pick an element: `a.out[2]`).
    #[serde(default)]
    #[schemars(with = "Vec<String>")]
    pub connections: Vec<Spanned<String>>,
    /// Signals to record; absent = every output of every block (and scopes add theirs).
    #[schemars(with = "Option<Vec<String>>")]
    pub log: Option<Vec<Spanned<String>>>,
    /// Variant slots that bind several variant blocks to one name (`--variant NAME=CHOICE`).
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, VariantBinding>")]
    pub variants: IndexMap<String, Spanned<VariantBinding>>,
    /// A subsystem's boundary inputs.
    #[serde(default)]
    #[schemars(with = "Vec<BoundaryInput>")]
    pub inputs: Vec<Spanned<BoundaryInput>>,
    /// A subsystem's boundary outputs.
    #[serde(default)]
    #[schemars(with = "Vec<BoundaryOutput>")]
    pub outputs: Vec<Spanned<BoundaryOutput>>,
    /// Scalar results computed from the run, written to `summary.json` (see [`crate::metrics`]).
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, ParamValue>")]
    pub metrics: IndexMap<String, Spanned<ParamValue>>,
    /// Standard figures of this diagram (see [`crate::output::plot`]).
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, ParamValue>")]
    pub plots: IndexMap<String, Spanned<ParamValue>>,
}

/// `solver:` — method and step; numbers may be expressions over the diagram's parameters.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// `rk4` (default), `euler` or `rk45`.
    #[schemars(with = "Option<String>")]
    pub method: Option<Spanned<String>>,
    /// Fixed step (s); default 0.01.
    #[schemars(with = "Option<ParamValue>")]
    pub dt: Option<Spanned<ParamValue>>,
    /// End time (s); default 10.
    #[schemars(with = "Option<ParamValue>")]
    pub t_end: Option<Spanned<ParamValue>>,
    /// Start time (s); default 0.
    #[schemars(with = "Option<ParamValue>")]
    pub t0: Option<Spanned<ParamValue>>,
    /// Relative tolerance of a variable-step method (rk45); default 1e-3.
    #[schemars(with = "Option<ParamValue>")]
    pub rtol: Option<Spanned<ParamValue>>,
    /// Absolute tolerance of a variable-step method; default 1e-6.
    #[schemars(with = "Option<ParamValue>")]
    pub atol: Option<Spanned<ParamValue>>,
    /// The longest step of a variable-step method (s); default unbounded.
    #[schemars(with = "Option<ParamValue>")]
    pub max_step: Option<Spanned<ParamValue>>,
    /// The first step of a variable-step method (s); default chosen from the derivatives.
    #[schemars(with = "Option<ParamValue>")]
    pub initial_step: Option<Spanned<ParamValue>>,
    /// A fixed-step method locates zero crossings too; default false (variable-step methods
    /// always do).
    #[schemars(with = "Option<bool>")]
    pub zero_crossing: Option<Spanned<bool>>,
    /// Log rows on this regular grid (s), from each step's interpolant, instead of at the steps.
    #[schemars(with = "Option<ParamValue>")]
    pub output_dt: Option<Spanned<ParamValue>>,
    /// The most events in one second of simulated time before the run stops as chattering;
    /// default 1e4.
    #[schemars(with = "Option<ParamValue>")]
    pub max_events_per_s: Option<Spanned<ParamValue>>,
    /// Compile the model's evaluations to machine code (the accelerated mode, as
    /// `--accelerate`); default false.
    #[schemars(with = "Option<bool>")]
    pub accelerate: Option<Spanned<bool>>,
}

/// One entry under `blocks:`: exactly one of `type:` (a primitive), `use:` (a subsystem file)
/// or `variant:` with `choices:`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BlockEntry {
    /// A primitive block type (`gain`, `pacejka89`, …).
    #[serde(rename = "type")]
    #[schemars(with = "Option<String>")]
    pub kind: Option<Spanned<String>>,
    /// A subsystem file, relative to the referring file, then to the project's folders.
    #[serde(rename = "use")]
    #[schemars(with = "Option<String>")]
    pub use_file: Option<Spanned<String>>,
    /// The default choice of a variant block.
    #[schemars(with = "Option<String>")]
    pub variant: Option<Spanned<String>>,
    /// A variant block's alternatives, each itself a `type:` or `use:` entry.
    #[schemars(with = "Option<std::collections::BTreeMap<String, BlockEntry>>")]
    pub choices: Option<IndexMap<String, Spanned<BlockEntry>>>,
    /// Parameters: of the primitive, or overrides of the subsystem's `parameters:`.
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, ParamValue>")]
    pub params: IndexMap<String, Spanned<ParamValue>>,
    /// Free text.
    pub doc: Option<String>,
}

/// An entry of the diagram-level `variants:` map.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VariantBinding {
    /// The choice when the command line names none; absent = each block's own `variant:`.
    #[schemars(with = "Option<String>")]
    pub default: Option<Spanned<String>>,
    /// Flattened paths of the variant blocks this name switches together.
    #[schemars(with = "Vec<String>")]
    pub blocks: Vec<Spanned<String>>,
    /// Free text.
    pub doc: Option<String>,
}

/// A subsystem's boundary input: the inner ports it feeds.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundaryInput {
    /// Port name as seen from outside.
    #[schemars(with = "String")]
    pub name: Spanned<String>,
    /// Inner input port(s) it drives: `"spring.x"` or a list.
    #[schemars(with = "ParamValue")]
    pub to: Spanned<ParamValue>,
    /// SI unit, for documentation.
    pub unit: Option<String>,
    /// Free text.
    pub doc: Option<String>,
    /// A top-level diagram's input: its width; default the length of `default`, else 1.
    #[schemars(with = "Option<usize>")]
    pub width: Option<Spanned<usize>>,
    /// A top-level diagram's input: its value until an importer sets it (a number, an
    /// expression over the parameters or a list); default 0.
    #[schemars(with = "Option<ParamValue>")]
    pub default: Option<Spanned<ParamValue>>,
}

/// A subsystem's boundary output: the inner output that drives it.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundaryOutput {
    /// Port name as seen from outside.
    #[schemars(with = "String")]
    pub name: Spanned<String>,
    /// Inner output (`"sum.out"`, `"mux.out[1]"`).
    #[schemars(with = "String")]
    pub from: Spanned<String>,
    /// SI unit, for documentation.
    pub unit: Option<String>,
    /// Free text.
    pub doc: Option<String>,
}
