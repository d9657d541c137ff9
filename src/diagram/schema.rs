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
use serde::Deserialize;
pub use serde_saphyr::Spanned;

use crate::blocks::ParamValue;

/// The current (and only) version of the format.
pub const FORMAT_VERSION: u32 = 1;

/// One diagram file: a runnable model or a subsystem (which adds `inputs:`/`outputs:`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramFile {
    /// Format version; must be 1.
    pub blocksim: Option<Spanned<u32>>,
    /// Short name; the default output folder is `out/<name>`.
    pub name: Option<Spanned<String>>,
    /// Free text.
    pub description: Option<String>,
    /// Fixed-step solver settings.
    pub solver: Option<Spanned<SolverSection>>,
    /// Named numbers (or expressions over the ones before them) that parameters may use.
    #[serde(default)]
    pub parameters: IndexMap<String, Spanned<ParamValue>>,
    /// The blocks, by name.
    #[serde(default)]
    pub blocks: IndexMap<String, Spanned<BlockEntry>>,
    /// Wires, each `"block.port -> block.port"` (the source may pick an element: `a.out[2]`).
    #[serde(default)]
    pub connections: Vec<Spanned<String>>,
    /// Signals to record; absent = every output of every block (and scopes add theirs).
    pub log: Option<Vec<Spanned<String>>>,
    /// Variant slots that bind several variant blocks to one name (`--variant NAME=CHOICE`).
    #[serde(default)]
    pub variants: IndexMap<String, Spanned<VariantBinding>>,
    /// A subsystem's boundary inputs.
    #[serde(default)]
    pub inputs: Vec<Spanned<BoundaryInput>>,
    /// A subsystem's boundary outputs.
    #[serde(default)]
    pub outputs: Vec<Spanned<BoundaryOutput>>,
    /// Scalar results computed from the run, written to `summary.json` (see [`crate::metrics`]).
    #[serde(default)]
    pub metrics: IndexMap<String, Spanned<ParamValue>>,
    /// Standard figures of this diagram (see [`crate::output::plot`]).
    #[serde(default)]
    pub plots: IndexMap<String, Spanned<ParamValue>>,
}

/// `solver:` — method and step; numbers may be expressions over the diagram's parameters.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// `rk4` (default) or `euler`.
    pub method: Option<Spanned<String>>,
    /// Fixed step (s); default 0.01.
    pub dt: Option<Spanned<ParamValue>>,
    /// End time (s); default 10.
    pub t_end: Option<Spanned<ParamValue>>,
    /// Start time (s); default 0.
    pub t0: Option<Spanned<ParamValue>>,
}

/// One entry under `blocks:`: exactly one of `type:` (a primitive), `use:` (a subsystem file)
/// or `variant:` with `choices:`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockEntry {
    /// A primitive block type (`gain`, `pacejka89`, …).
    #[serde(rename = "type")]
    pub kind: Option<Spanned<String>>,
    /// A subsystem file, relative to the referring file, then to the project's folders.
    #[serde(rename = "use")]
    pub use_file: Option<Spanned<String>>,
    /// The default choice of a variant block.
    pub variant: Option<Spanned<String>>,
    /// A variant block's alternatives, each itself a `type:` or `use:` entry.
    pub choices: Option<IndexMap<String, Spanned<BlockEntry>>>,
    /// Parameters: of the primitive, or overrides of the subsystem's `parameters:`.
    #[serde(default)]
    pub params: IndexMap<String, Spanned<ParamValue>>,
    /// Free text.
    pub doc: Option<String>,
}

/// An entry of the diagram-level `variants:` map.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantBinding {
    /// The choice when the command line names none; absent = each block's own `variant:`.
    pub default: Option<Spanned<String>>,
    /// Flattened paths of the variant blocks this name switches together.
    pub blocks: Vec<Spanned<String>>,
    /// Free text.
    pub doc: Option<String>,
}

/// A subsystem's boundary input: the inner ports it feeds.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryInput {
    /// Port name as seen from outside.
    pub name: Spanned<String>,
    /// Inner input port(s) it drives: `"spring.x"` or a list.
    pub to: Spanned<ParamValue>,
    /// SI unit, for documentation.
    pub unit: Option<String>,
    /// Free text.
    pub doc: Option<String>,
}

/// A subsystem's boundary output: the inner output that drives it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryOutput {
    /// Port name as seen from outside.
    pub name: Spanned<String>,
    /// Inner output (`"sum.out"`, `"mux.out[1]"`).
    pub from: Spanned<String>,
    /// SI unit, for documentation.
    pub unit: Option<String>,
    /// Free text.
    pub doc: Option<String>,
}
