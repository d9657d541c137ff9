//! Resolution: from a top-level [`LoadedFile`] to a [`FlatDiagram`] of primitive blocks.
//!
//! - Parameters are evaluated in dependency order within each file (a cycle is an error);
//!   a subsystem sees only its own `parameters:`, overridden by the `params:` of its `use:`
//!   entry (evaluated in the parent's scope) and by `--set path.name=value`.
//! - `use:` paths are tried relative to the referring file, then relative to each folder above
//!   it and to each `blocks/` folder above it; a file that includes itself (directly or not) is
//!   an error.
//! - A variant block takes the choice named by `--variant PATH=CHOICE`, else by the diagram-level
//!   binding that lists it (`--variant NAME=CHOICE` or the binding's `default`), else its own
//!   `variant:`. All choices of a variant must expose the same ports. The variant entry's own
//!   `params:` apply to whichever choice is taken (the choice's `params:` win).
//! - Wires into and out of subsystems are looked through, so every [`FlatConnection`] joins
//!   two primitive blocks; subsystem outputs stay reachable as signal aliases.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use indexmap::IndexMap;

use super::endpoint::{Endpoint, is_identifier, parse_connection, parse_local};
use super::load::{LoadedFile, ParameterFormula, ParsedFiles};
use super::schema::{BlockEntry, DiagramFile, Spanned};
use super::{
    DiagramInfo, Direction, FlatBlock, FlatConnection, FlatDiagram, InRef, InterfacePort, Method,
    OutRef, ParameterNote, RawEntry, SolverSettings, SubsystemInfo,
};
use crate::blocks::params::{BuildError, coerce, parse_literal};
use crate::blocks::{
    Block, BlockSpec, BlockType, ParamDefault, ParamKind, ParamValue, Params, find_block_type,
    registry,
};
use crate::error::{DiagramError, Loc, Result};
use crate::expr::{self, Expr, variables};
use crate::suggest::did_you_mean;

/// The most steps a run may take; more is refused before the run starts.
pub const MAX_STEPS: u64 = 100_000_000;

/// How deeply subsystems may nest.
const MAX_DEPTH: usize = 32;

/// The default limit on primitive blocks in the flattened diagram (`--max-blocks` raises it):
/// subsystems that fan out multiply, so a few small files can describe billions of blocks.
pub const DEFAULT_MAX_BLOCKS: usize = 200_000;

/// Where `use:` files may be read from: the top-level diagram's project (its folder and the
/// folders above it up to the nearest one holding `blocks/` or a `blocksim.toml`), plus
/// `--lib` folders; anything else only with `--allow-outside`.
#[derive(Debug, Clone, Default)]
pub struct Access {
    /// `--lib DIR` folders.
    pub libs: Vec<PathBuf>,
    /// `--allow-outside`: read `use:` files from anywhere.
    pub allow_outside: bool,
}

/// What the command line changes in a diagram.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--set NAME=VALUE` pairs: a top-level parameter (`speed_kmh`), a subsystem instance's
    /// parameter (`susp_fl.c`) or a primitive block's parameter (`cv.k`).
    pub sets: Vec<(String, String)>,
    /// `--variant SLOT=CHOICE` pairs: a diagram-level variant name or a variant block's path.
    pub variants: Vec<(String, String)>,
    /// `--t-end`.
    pub t_end: Option<f64>,
    /// `--dt`.
    pub dt: Option<f64>,
    /// `--solver`.
    pub method: Option<String>,
    /// `--rtol`.
    pub rtol: Option<f64>,
    /// `--atol`.
    pub atol: Option<f64>,
    /// `--max-step`.
    pub max_step: Option<f64>,
    /// `--output-dt`.
    pub output_dt: Option<f64>,
    /// Where `use:` files may come from.
    pub access: Access,
    /// `--max-blocks` (default [`DEFAULT_MAX_BLOCKS`]).
    pub max_blocks: Option<usize>,
    /// `--accelerate`.
    pub accelerate: bool,
}

impl Overrides {
    /// Parses `NAME=VALUE` pairs, as given to `--set` and `--variant`.
    pub fn parse_pair(text: &str) -> std::result::Result<(String, String), String> {
        let (k, v) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}` is not NAME=VALUE"))?;
        let (k, v) = (k.trim(), v.trim());
        if k.is_empty() || v.is_empty() {
            return Err(format!("`{text}` is not NAME=VALUE"));
        }
        Ok((k.to_string(), v.to_string()))
    }
}

/// Resolves the diagram at `path` with the given overrides.
pub fn resolve(path: &Path, overrides: &Overrides) -> Result<FlatDiagram> {
    resolve_cached(path, overrides, &Arc::default())
}

/// [`resolve`] with the diagram files parsed through `files`, which the runs of a sweep share
/// (each file is parsed once).
pub fn resolve_cached(
    path: &Path,
    overrides: &Overrides,
    files: &Arc<ParsedFiles>,
) -> Result<FlatDiagram> {
    resolve_in(files.load(path)?, overrides, files.clone(), false).map(|(flat, _)| flat)
}

/// [`resolve_cached`], also returning how the resolution went ([`Recipe`]) when it can be
/// replayed with other parameter values (a diagram with top-level inputs cannot).
pub fn resolve_recording(
    path: &Path,
    overrides: &Overrides,
    files: &Arc<ParsedFiles>,
) -> Result<(FlatDiagram, Option<Recipe>)> {
    resolve_in(files.load(path)?, overrides, files.clone(), true)
}

/// Resolves an already loaded top-level file.
pub fn resolve_loaded(top: Arc<LoadedFile>, overrides: &Overrides) -> Result<FlatDiagram> {
    resolve_in(top, overrides, Arc::default(), false).map(|(flat, _)| flat)
}

/// Resolves the loaded top-level file `top`, its subsystem files parsed through `files`, and
/// keeps its [`Recipe`] when `record`.
fn resolve_in(
    top: Arc<LoadedFile>,
    overrides: &Overrides,
    files: Arc<ParsedFiles>,
    record: bool,
) -> Result<(FlatDiagram, Option<Recipe>)> {
    if top.diagram.blocks.is_empty() {
        return Err(DiagramError::at(
            Some(&Loc::line_start(&top.source, 1)),
            "the diagram has no blocks",
        )
        .with_help("add a `blocks:` section, e.g. `blocks: {x: {type: integrator}}`"));
    }
    check_file_names(&top)?;
    let mut r = Resolver::new(&top, overrides, files)?;
    if record {
        r.recipe = Some(Recipe {
            top: Some(top.clone()),
            ..Recipe::default()
        });
    }
    let canonical = canonical(&top.source.path);
    r.cache.insert(canonical.clone(), top.clone());
    r.stack.push(canonical);
    let scope = r.expand_file(&top, "", IndexMap::new(), None, 0)?;
    let interface = r.top_level_interface(&top, &scope)?;
    r.finish_checks()?;
    let mut files: Vec<(PathBuf, String)> = r
        .cache
        .iter()
        .map(|(path, file)| {
            (
                path.clone(),
                crate::files::content_hash(file.source.text().as_bytes()),
            )
        })
        .collect();
    for path in &r.data_files {
        let bytes = crate::files::read_limited(path, crate::files::MAX_DATA_BYTES, "data file")
            .map_err(DiagramError::general)?;
        files.push((path.clone(), crate::files::content_hash(&bytes)));
    }
    files.sort();
    files.dedup();
    let solver = solver_settings(&top, &scope.params, overrides)?;
    check_sample_times(&r.blocks, &solver)?;
    let d = &top.diagram;
    let log = d.log.as_ref().map(|entries| {
        entries
            .iter()
            .map(|e| (e.value.clone(), top.loc(e)))
            .collect()
    });
    let raw = |section: &IndexMap<String, Spanned<ParamValue>>| {
        section
            .iter()
            .map(|(k, v)| {
                (
                    k.clone(),
                    RawEntry {
                        value: v.value.clone(),
                        loc: top.loc(v),
                    },
                )
            })
            .collect()
    };
    let info = DiagramInfo {
        // without `name:`, the file's stem when it is a plain name
        name: d.name.as_ref().map_or_else(
            || {
                top.source
                    .path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .filter(|s| is_identifier(s) && s.len() <= MAX_NAME_BYTES)
                    .unwrap_or_else(|| "diagram".into())
            },
            |n| n.value.clone(),
        ),
        description: d.description.clone().unwrap_or_default(),
        path: top.source.path.clone(),
        solver,
        parameters: Arc::unwrap_or_clone(scope.params),
        log,
        subsystems: r.subsystems,
        variants: r.variants_chosen,
        metrics: raw(&d.metrics),
        plots: raw(&d.plots),
        files,
        interface,
        parameter_notes: d
            .parameters
            .iter()
            .filter_map(|(name, v)| Some((name.clone(), declared_value(&v.value).ok()?.1)))
            .collect(),
        acceleration: None,
    };
    let recipe = r.recipe.take().filter(|_| top.diagram.inputs.is_empty());
    let recipe = recipe.map(|mut recipe| {
        recipe.data_files = r.data_files.clone();
        recipe.info = Some(info.clone());
        recipe.connections = r.connections.clone();
        recipe.aliases = r.aliases.clone();
        recipe
    });
    let flat = FlatDiagram {
        info,
        blocks: r.blocks,
        connections: r.connections,
        aliases: r.aliases,
    };
    Ok((flat, recipe))
}

/// A fixed step must divide every sample period and offset (to 1e-9 relative), else samples
/// would be taken late without a word; the message names the block and the nearest valid dt.
fn check_sample_times(blocks: &[FlatBlock], solver: &SolverSettings) -> Result<()> {
    if solver.method.is_variable_step() {
        return Ok(());
    }
    let dt = solver.dt;
    for b in blocks {
        let Some((ts, offset)) = b.block.sample_time() else {
            continue;
        };
        if super::is_multiple(ts, dt) && super::is_multiple(offset, dt) {
            continue;
        }
        // the largest step not above dt that divides the period (and the offset, by search)
        let mut k = (ts / dt).ceil().max(1.0);
        while !super::is_multiple(offset, ts / k) && k < 1e6 {
            k += 1.0;
        }
        return Err(DiagramError::at(
            b.loc.as_ref(),
            format!(
                "block `{}` samples every {ts} s from {offset} s, which the fixed step dt = {dt} s does not divide: its samples would be taken late",
                b.path
            ),
        )
        .with_help(format!(
            "use dt = {} s (or another divisor of the sample time), or a variable-step method (`method: rk45`) that lands on every sample hit",
            ts / k
        )));
    }
    Ok(())
}

/// The most bytes a name that becomes a file or folder name may have.
const MAX_NAME_BYTES: usize = 64;

/// Names that become file or folder names — the diagram's `name:` (the default `out/<name>`),
/// its plots (`<plot>.svg`) and metrics (columns and keys) — must be plain identifiers, so
/// that none can reach outside the output folder (`../x`, `/tmp/x`, ``).
fn check_file_names(top: &LoadedFile) -> Result<()> {
    let plain = |name: &str| is_identifier(name) && name.len() <= MAX_NAME_BYTES;
    let help = format!(
        "use letters, digits and `_`, not starting with a digit, at most {MAX_NAME_BYTES} bytes (e.g. `lane_change_60`)"
    );
    let d = &top.diagram;
    if let Some(name) = &d.name
        && !plain(&name.value)
    {
        return Err(DiagramError::at(
            top.loc(name).as_ref(),
            format!(
                "the diagram name `{}` is not a plain name; it becomes the output folder `out/<name>`",
                name.value
            ),
        )
        .with_help(help));
    }
    for (section, entries) in [("plot", &d.plots), ("metric", &d.metrics)] {
        if let Some((name, value)) = entries.iter().find(|(k, _)| !plain(k)) {
            return Err(DiagramError::at(
                top.loc(value).as_ref(),
                format!(
                    "the {section} name `{name}` is not a plain name; it becomes a file or column name"
                ),
            )
            .with_help(help));
        }
    }
    Ok(())
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// A `--set` or `--variant` pair, remembering whether anything used it.
#[derive(Debug)]
struct CliPair {
    key: String,
    value: String,
    used: bool,
}

/// A diagram-level variant binding of the top-level file.
#[derive(Debug)]
struct Binding {
    name: String,
    default: Option<(String, Option<Loc>)>,
    blocks: Vec<(String, Option<Loc>, bool)>,
}

/// What a name in a file's scope stands for.
#[derive(Debug, Clone)]
enum Member {
    Primitive(usize),
    Subsystem(Interface),
}

/// A subsystem instance as seen from outside: its boundary ports.
#[derive(Debug, Clone, Default)]
struct Interface {
    file: PathBuf,
    inputs: IndexMap<String, Vec<InRef>>,
    outputs: IndexMap<String, OutRef>,
}

/// The diagram parameters of one file instance by name, shared by its blocks.
type ParamScope = Arc<IndexMap<String, f64>>;

/// The evaluated scope of one file instance.
#[derive(Debug)]
struct Scope {
    params: ParamScope,
    interface: Interface,
}

struct Resolver {
    blocks: Vec<FlatBlock>,
    connections: Vec<FlatConnection>,
    aliases: Vec<(String, OutRef)>,
    subsystems: Vec<SubsystemInfo>,
    variants_chosen: Vec<(String, String)>,
    sets: Vec<CliPair>,
    cli_variants: Vec<CliPair>,
    bindings: Vec<Binding>,
    variant_paths: Vec<String>,
    top_parameters: Vec<String>,
    stack: Vec<PathBuf>,
    /// The files of this diagram, by canonical path.
    cache: HashMap<PathBuf, Arc<LoadedFile>>,
    /// Where files are parsed (shared by the runs of a sweep).
    files: Arc<ParsedFiles>,
    /// Folders `use:` files and data files may come from (canonical), the project first;
    /// empty = anywhere.
    roots: Vec<PathBuf>,
    /// The data files the blocks read (canonical paths, `from_csv`).
    data_files: Vec<PathBuf>,
    max_blocks: usize,
    /// What the resolution does, kept for replaying it (when asked).
    recipe: Option<Recipe>,
    /// The file instances being expanded (indices into the recipe's), innermost last.
    instances: Vec<usize>,
}

/// How a resolution went, to replay it with other parameter values ([`replay`]): every
/// file instance with the `use:` entry that made it, and every primitive block with the entry
/// it was built from, in the order the resolution met them.
#[derive(Debug, Clone, Default)]
pub struct Recipe {
    /// The top-level file.
    pub(super) top: Option<Arc<LoadedFile>>,
    /// The file instances, the top-level file first; a parent before its children.
    pub(super) instances: Vec<InstanceRecipe>,
    /// The primitive blocks, in [`FlatDiagram::blocks`] order.
    pub(super) primitives: Vec<PrimitiveRecipe>,
    /// The data files the blocks read.
    pub(super) data_files: Vec<PathBuf>,
    /// What the resolution found besides the blocks.
    pub(super) info: Option<DiagramInfo>,
    pub(super) connections: Vec<FlatConnection>,
    pub(super) aliases: Vec<(String, OutRef)>,
}

/// The diagram `recipe` describes, resolved again with `overrides` (the variants of the
/// recipe's resolution, other parameter values): every file instance's parameters evaluated
/// and every block built again in the recorded order (or taken over from `built`, the
/// recorded resolution's blocks, where its parameters come out alike), the connections,
/// aliases and variant choices taken from the recipe. `None` when a block comes out with
/// another spec than in `built`: its ports, widths or states changed, and the caller
/// resolves afresh. The unchosen choices of a variant are not checked again.
pub fn replay(
    recipe: &Recipe,
    built: &[Built],
    overrides: &Overrides,
    files: &Arc<ParsedFiles>,
) -> Result<Option<FlatDiagram>> {
    let (Some(top), Some(info)) = (&recipe.top, &recipe.info) else {
        return Ok(None);
    };
    if built.len() != recipe.primitives.len() {
        return Ok(None);
    }
    let mut r = Resolver::new(top, overrides, files.clone())?;
    r.accept_variants();
    let mut scopes: Vec<ParamScope> = Vec::with_capacity(recipe.instances.len());
    for instance in &recipe.instances {
        let inherited = match &instance.origin {
            None => IndexMap::new(),
            Some(o) => subsystem_overrides(
                &o.referring,
                &o.use_file,
                &o.given,
                &scopes[o.parent],
                &instance.prefix,
                &instance.file,
            )?,
        };
        let scope = r.eval_parameters(&instance.file, &instance.prefix, inherited)?;
        scopes.push(Arc::new(scope));
    }
    for (primitive, earlier) in recipe.primitives.iter().zip(built) {
        let block = r.build_primitive(PrimitiveSite {
            file: &recipe.instances[primitive.instance].file,
            params: &scopes[primitive.instance],
            path: &primitive.path,
            kind: &primitive.kind,
            given: &primitive.given,
            loc: primitive.loc.clone(),
            reuse: Some(earlier),
        })?;
        if !Arc::ptr_eq(&block.block, &earlier.flat.block) && block.block.spec() != earlier.spec {
            return Ok(None);
        }
        r.blocks.push(block);
    }
    r.finish_checks()?;
    if r.data_files != recipe.data_files {
        return Ok(None);
    }
    let top_scope = scopes.first().map(|s| (**s).clone()).unwrap_or_default();
    let solver = solver_settings(top, &top_scope, overrides)?;
    check_sample_times(&r.blocks, &solver)?;
    let info = DiagramInfo {
        solver,
        parameters: top_scope,
        ..info.clone()
    };
    Ok(Some(FlatDiagram {
        info,
        blocks: r.blocks,
        connections: recipe.connections.clone(),
        aliases: recipe.aliases.clone(),
    }))
}

/// A block as the recorded resolution built it: a replay takes it over when the block's
/// parameters come out alike ([`Params::builds_alike`]) and it keeps nothing of a run
/// ([`Block::holds_run_state`]), and builds it again otherwise.
#[derive(Debug, Clone)]
pub struct Built {
    flat: FlatBlock,
    spec: BlockSpec,
}

impl Built {
    /// The blocks of a resolved diagram, with their specs (`specs[i]` is `blocks[i]`'s).
    pub fn of(blocks: &[FlatBlock], specs: &[BlockSpec]) -> Vec<Built> {
        blocks
            .iter()
            .zip(specs)
            .map(|(flat, spec)| Built {
                flat: flat.clone(),
                spec: spec.clone(),
            })
            .collect()
    }

    /// Whether its block may serve another run.
    fn shareable(&self) -> bool {
        !self.flat.block.holds_run_state()
    }

    /// The block whole, when its entry is read in the same scope (to the bit) and no `--set`
    /// names it: its parameters come out the same.
    fn in_scope(&self, scope: &IndexMap<String, f64>) -> Option<FlatBlock> {
        (self.shareable() && self.flat.params.scope_is(scope)).then(|| self.flat.clone())
    }

    /// Its block, when a block of `block_type` with `params` would be built the same.
    fn alike(&self, block_type: &BlockType, params: &Params) -> Option<Arc<dyn Block>> {
        (std::ptr::eq(self.flat.block_type, block_type)
            && self.shareable()
            && self.flat.params.builds_alike(params, block_type.params))
        .then(|| self.flat.block.clone())
    }
}

/// One file instance of a [`Recipe`].
#[derive(Debug, Clone)]
pub(super) struct InstanceRecipe {
    pub(super) file: Arc<LoadedFile>,
    /// Its path (empty at the top level).
    pub(super) prefix: String,
    /// The `use:` entry that made it (none for the top-level file).
    pub(super) origin: Option<Origin>,
}

/// The `use:` entry of a subsystem instance: where it is written and the parameters it gives.
#[derive(Debug, Clone)]
pub(super) struct Origin {
    /// The file holding the entry.
    pub(super) referring: Arc<LoadedFile>,
    /// The instance of that file (index in the recipe).
    pub(super) parent: usize,
    pub(super) use_file: Spanned<String>,
    /// Its `params:`, merged with a variant's shared ones.
    pub(super) given: IndexMap<String, Spanned<ParamValue>>,
}

/// One primitive block of a [`Recipe`].
#[derive(Debug, Clone)]
pub(super) struct PrimitiveRecipe {
    /// Its file instance (index in the recipe).
    pub(super) instance: usize,
    pub(super) path: String,
    pub(super) kind: Spanned<String>,
    /// Its `params:`, merged with a variant's shared ones.
    pub(super) given: IndexMap<String, Spanned<ParamValue>>,
    pub(super) loc: Option<Loc>,
}

/// The values the `use:` entry (`use_file` with `given` in `referring`) gives its subsystem
/// `sub`'s parameters, evaluated in the referring instance's `params`; an unknown name is an
/// error at the entry.
pub(super) fn subsystem_overrides(
    referring: &LoadedFile,
    use_file: &Spanned<String>,
    given: &IndexMap<String, Spanned<ParamValue>>,
    params: &IndexMap<String, f64>,
    path: &str,
    sub: &LoadedFile,
) -> Result<IndexMap<String, (f64, Option<Loc>)>> {
    let declared: Vec<&str> = sub.diagram.parameters.keys().map(String::as_str).collect();
    let mut overrides = IndexMap::new();
    for (name, value) in given {
        let vloc = referring.loc(value);
        if !sub.diagram.parameters.contains_key(name) {
            return Err(DiagramError::at(
                vloc.as_ref(),
                format!(
                    "subsystem `{path}` ({}) has no parameter `{name}`{}",
                    use_file.value,
                    did_you_mean(name, declared.iter().copied())
                ),
            )
            .with_help(format!("its parameters: {}", declared.join(", "))));
        }
        let x = eval_number(name, &value.value, params).map_err(|e| {
            DiagramError::at(vloc.as_ref(), format!("block `{path}`: {}", e.message))
        })?;
        overrides.insert(name.clone(), (x, vloc));
    }
    Ok(overrides)
}

/// The project of a diagram in the canonical folder `dir`: the nearest folder at or above it
/// that holds `blocks/` or a `blocksim.toml`, else `dir` itself.
pub fn project_root(dir: &Path) -> PathBuf {
    dir.ancestors()
        .find(|a| a.join("blocks").is_dir() || a.join("blocksim.toml").is_file())
        .unwrap_or(dir)
        .to_path_buf()
}

fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

impl Resolver {
    fn new(top: &LoadedFile, overrides: &Overrides, files: Arc<ParsedFiles>) -> Result<Self> {
        for (flag, list) in [
            ("--set", &overrides.sets),
            ("--variant", &overrides.variants),
        ] {
            for (i, (key, _)) in list.iter().enumerate() {
                if list[..i].iter().any(|(k, _)| k == key) {
                    return Err(DiagramError::general(format!(
                        "`{flag} {key}` is given twice; give each name once"
                    )));
                }
            }
        }
        let pairs = |list: &[(String, String)]| {
            list.iter()
                .map(|(k, v)| CliPair {
                    key: k.clone(),
                    value: v.clone(),
                    used: false,
                })
                .collect()
        };
        let bindings = top
            .diagram
            .variants
            .iter()
            .map(|(name, b)| Binding {
                name: name.clone(),
                default: b
                    .value
                    .default
                    .as_ref()
                    .map(|d| (d.value.clone(), top.loc(d))),
                blocks: b
                    .value
                    .blocks
                    .iter()
                    .map(|p| (p.value.clone(), top.loc(p), false))
                    .collect(),
            })
            .collect();
        Ok(Self {
            blocks: Vec::new(),
            connections: Vec::new(),
            aliases: Vec::new(),
            subsystems: Vec::new(),
            variants_chosen: Vec::new(),
            sets: pairs(&overrides.sets),
            cli_variants: pairs(&overrides.variants),
            bindings,
            variant_paths: Vec::new(),
            top_parameters: top.diagram.parameters.keys().cloned().collect(),
            stack: Vec::new(),
            cache: HashMap::new(),
            files,
            roots: if overrides.access.allow_outside {
                Vec::new()
            } else {
                std::iter::once(project_root(&top.dir))
                    .chain(overrides.access.libs.iter().map(|l| canonical(l)))
                    .collect()
            },
            max_blocks: overrides.max_blocks.unwrap_or(DEFAULT_MAX_BLOCKS),
            data_files: Vec::new(),
            recipe: None,
            instances: Vec::new(),
        })
    }

    /// Expands one file instance at `prefix`, with parameter overrides already evaluated;
    /// `origin` is the `use:` entry that made it (for the recipe, when one is recorded).
    fn expand_file(
        &mut self,
        file: &Arc<LoadedFile>,
        prefix: &str,
        overrides: IndexMap<String, (f64, Option<Loc>)>,
        origin: Option<Origin>,
        depth: usize,
    ) -> Result<Scope> {
        if let Some(recipe) = &mut self.recipe {
            self.instances.push(recipe.instances.len());
            recipe.instances.push(InstanceRecipe {
                file: file.clone(),
                prefix: prefix.to_string(),
                origin,
            });
        }
        let scope = self.expand_file_contents(file, prefix, overrides, depth);
        if self.recipe.is_some() {
            self.instances.pop();
        }
        scope
    }

    /// [`Resolver::expand_file`] once the instance is recorded.
    fn expand_file_contents(
        &mut self,
        file: &Arc<LoadedFile>,
        prefix: &str,
        overrides: IndexMap<String, (f64, Option<Loc>)>,
        depth: usize,
    ) -> Result<Scope> {
        let params = Arc::new(self.eval_parameters(file, prefix, overrides)?);
        let d = &file.diagram;
        let mut members: IndexMap<String, Member> = IndexMap::new();
        for (name, entry) in &d.blocks {
            let loc = file.loc(entry);
            if !is_identifier(name) {
                return Err(DiagramError::at(
                    loc.as_ref(),
                    format!(
                        "`{name}` is not a valid block name: use letters, digits and `_`, not starting with a digit"
                    ),
                ));
            }
            let path = join(prefix, name);
            let member = self.expand_entry(file, &params, &path, entry, None, depth)?;
            members.insert(name.clone(), member);
        }
        for conn in &d.connections {
            let loc = file.loc(conn);
            let (from, to) = parse_connection(&conn.value)
                .map_err(|m| DiagramError::at(loc.as_ref(), format!("bad connection: {m}")))?;
            let source = source_of(&members, &from, loc.as_ref())?;
            for dest in destinations_of(&members, &to, loc.as_ref())? {
                self.connections.push(FlatConnection {
                    from: source.clone(),
                    to: dest,
                    text: conn.value.clone(),
                    loc: loc.clone(),
                });
            }
        }
        let mut interface = Interface {
            file: file.source.path.clone(),
            ..Default::default()
        };
        for input in &d.inputs {
            let loc = file.loc(&input.value.name);
            let name = &input.value.name.value;
            let targets = text_list(&input.value.to.value).ok_or_else(|| {
                DiagramError::at(
                    file.loc(&input.value.to).as_ref(),
                    format!("input `{name}`: `to` must be a port `block.port` or a list of them"),
                )
            })?;
            let mut dests = Vec::new();
            for target in targets {
                let to_loc = file.loc(&input.value.to);
                let endpoint = parse_local(&target).map_err(|m| {
                    DiagramError::at(to_loc.as_ref(), format!("input `{name}`: {m}"))
                })?;
                dests.extend(destinations_of(&members, &endpoint, to_loc.as_ref())?);
            }
            if interface.inputs.insert(name.clone(), dests).is_some() {
                return Err(DiagramError::at(
                    loc.as_ref(),
                    format!("input `{name}` is declared twice"),
                ));
            }
        }
        for output in &d.outputs {
            let loc = file.loc(&output.value.from);
            let name = &output.value.name.value;
            let endpoint = parse_local(&output.value.from.value)
                .map_err(|m| DiagramError::at(loc.as_ref(), format!("output `{name}`: {m}")))?;
            let source = source_of(&members, &endpoint, loc.as_ref())?;
            if !prefix.is_empty() {
                self.aliases.push((join(prefix, name), source.clone()));
            }
            if interface.outputs.insert(name.clone(), source).is_some() {
                return Err(DiagramError::at(
                    file.loc(&output.value.name).as_ref(),
                    format!("output `{name}` is declared twice"),
                ));
            }
        }
        Ok(Scope { params, interface })
    }

    /// Evaluates a file's `parameters:` in dependency order, applying overrides and `--set`.
    fn eval_parameters(
        &mut self,
        file: &LoadedFile,
        prefix: &str,
        mut overrides: IndexMap<String, (f64, Option<Loc>)>,
    ) -> Result<IndexMap<String, f64>> {
        let declared = &file.diagram.parameters;
        let names: Vec<&str> = declared.keys().map(String::as_str).collect();
        // --set on this scope's parameters (top level: `NAME`, instance: `prefix.NAME`)
        let mut cli: IndexMap<String, String> = IndexMap::new();
        for pair in &mut self.sets {
            let name = if prefix.is_empty() {
                (!pair.key.contains('.')).then_some(pair.key.as_str())
            } else {
                pair.key
                    .strip_prefix(prefix)
                    .and_then(|r| r.strip_prefix('.'))
                    .filter(|r| !r.contains('.'))
            };
            if let Some(name) = name.filter(|n| declared.contains_key(*n)) {
                pair.used = true;
                cli.insert(name.to_string(), pair.value.clone());
                overrides.shift_remove(name);
            }
        }
        for (name, value) in declared {
            if !is_identifier(name) {
                return Err(DiagramError::at(
                    file.loc(value).as_ref(),
                    format!("`{name}` is not a valid parameter name: use letters, digits and `_`"),
                ));
            }
            if crate::expr::is_constant(name) || name == "t" {
                return Err(DiagramError::at(
                    file.loc(value).as_ref(),
                    format!(
                        "parameter `{name}` would shadow {} in every expression; give it another name",
                        if name == "t" {
                            "the time `t` of `expr` blocks".to_string()
                        } else {
                            format!("the built-in constant `{name}`")
                        }
                    ),
                ));
            }
        }
        let mut evaluation = ParameterEvaluation {
            file,
            prefix,
            names: &names,
            overrides: &overrides,
            cli: &cli,
            done: IndexMap::new(),
            visiting: Vec::new(),
        };
        for name in &names {
            evaluation.value(name)?;
        }
        let done = evaluation.done;
        Ok(names.iter().map(|n| (n.to_string(), done[*n])).collect())
    }

    /// Expands one `blocks:` entry at `path`.
    fn expand_entry(
        &mut self,
        file: &Arc<LoadedFile>,
        params: &ParamScope,
        path: &str,
        entry: &Spanned<BlockEntry>,
        shared: Option<&IndexMap<String, Spanned<ParamValue>>>,
        depth: usize,
    ) -> Result<Member> {
        let loc = file.loc(entry);
        let e = &entry.value;
        let kinds = [e.kind.is_some(), e.use_file.is_some(), e.variant.is_some()];
        if kinds.iter().filter(|k| **k).count() != 1 {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("block `{path}` needs exactly one of `type:`, `use:` or `variant:`"),
            )
            .with_help(
                "e.g. `{type: gain, params: {k: 2}}` or `{use: blocks/suspension/passive.yaml}`",
            ));
        }
        if e.choices.is_some() && e.variant.is_none() {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!(
                    "block `{path}` has `choices:` but no `variant:` naming the default choice"
                ),
            ));
        }
        let merged = merge_params(shared, &e.params);
        if let Some(kind) = &e.kind {
            if self.blocks.len() >= self.max_blocks {
                return Err(DiagramError::at(
                    loc.as_ref(),
                    format!(
                        "the flattened diagram has more than {} primitive blocks (the limit) at `{path}`; subsystems that use others several times multiply",
                        self.max_blocks
                    ),
                )
                .with_help("check the `use:` fan-out, or raise the limit with `--max-blocks N`"));
            }
            if let (Some(recipe), Some(&instance)) = (&mut self.recipe, self.instances.last()) {
                recipe.primitives.push(PrimitiveRecipe {
                    instance,
                    path: path.to_string(),
                    kind: kind.clone(),
                    given: merged.clone(),
                    loc: loc.clone(),
                });
            }
            let block = self.build_primitive(PrimitiveSite {
                file,
                params,
                path,
                kind,
                given: &merged,
                loc,
                reuse: None,
            })?;
            self.blocks.push(block);
            return Ok(Member::Primitive(self.blocks.len() - 1));
        }
        if let Some(use_file) = &e.use_file {
            let site = UseSite {
                file,
                params,
                path,
                use_file,
                given: &merged,
                variant: None,
            };
            let iface = self.expand_use(site, depth)?;
            return Ok(Member::Subsystem(iface));
        }
        self.expand_variant(file, params, path, entry, &merged, depth)
    }

    fn expand_variant(
        &mut self,
        file: &Arc<LoadedFile>,
        params: &ParamScope,
        path: &str,
        entry: &Spanned<BlockEntry>,
        merged: &IndexMap<String, Spanned<ParamValue>>,
        depth: usize,
    ) -> Result<Member> {
        let e = &entry.value;
        let loc = file.loc(entry);
        let default = e.variant.as_ref().expect("checked by the caller");
        let Some(choices) = &e.choices else {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("variant block `{path}` has no `choices:`"),
            ));
        };
        if choices.is_empty() {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("variant block `{path}` has no choices"),
            ));
        }
        self.variant_paths.push(path.to_string());
        let (choice, choice_loc, from_cli) = self.choose(path, &default.value, file.loc(default));
        let names: Vec<&str> = choices.keys().map(String::as_str).collect();
        let Some(chosen) = choices.get(&choice) else {
            let message = format!(
                "variant `{path}` has no choice `{choice}`; its choices are {}{}",
                names.join(", "),
                did_you_mean(&choice, names.iter().copied())
            );
            return Err(if from_cli {
                DiagramError::general(format!("--variant: {message}"))
            } else {
                DiagramError::at(choice_loc.as_ref(), message)
            });
        };
        self.check_choice_ports(file, params, path, choices)?;
        self.variants_chosen
            .push((path.to_string(), choice.clone()));
        let c = &chosen.value;
        if c.variant.is_some() {
            return Err(DiagramError::at(
                file.loc(chosen).as_ref(),
                format!(
                    "choice `{choice}` of `{path}` is itself a variant; nest variants through a `use:` file"
                ),
            ));
        }
        if let Some(use_file) = &c.use_file {
            let inner = merge_params(Some(merged), &c.params);
            let site = UseSite {
                file,
                params,
                path,
                use_file,
                given: &inner,
                variant: Some(&choice),
            };
            let iface = self.expand_use(site, depth)?;
            return Ok(Member::Subsystem(iface));
        }
        self.expand_entry(file, params, path, chosen, Some(merged), depth)
    }

    /// The choice for variant block `path`: (choice, where it was named, named on the command line).
    fn choose(
        &mut self,
        path: &str,
        default: &str,
        default_loc: Option<Loc>,
    ) -> (String, Option<Loc>, bool) {
        if let Some(pair) = self.cli_variants.iter_mut().find(|p| p.key == path) {
            pair.used = true;
            return (pair.value.clone(), None, true);
        }
        for binding in &mut self.bindings {
            let Some(member) = binding.blocks.iter_mut().find(|(p, _, _)| p == path) else {
                continue;
            };
            member.2 = true;
            if let Some(pair) = self.cli_variants.iter_mut().find(|p| p.key == binding.name) {
                pair.used = true;
                return (pair.value.clone(), None, true);
            }
            if let Some((d, loc)) = &binding.default {
                return (d.clone(), loc.clone(), false);
            }
        }
        (default.to_string(), default_loc, false)
    }

    /// Refuses variant choices that expose different ports.
    fn check_choice_ports(
        &self,
        file: &Arc<LoadedFile>,
        params: &ParamScope,
        path: &str,
        choices: &IndexMap<String, Spanned<BlockEntry>>,
    ) -> Result<()> {
        let mut first: Option<(&str, Vec<String>, Vec<String>)> = None;
        for (name, choice) in choices {
            let (ins, outs) = self.choice_ports(file, params, path, choice)?;
            match &first {
                None => first = Some((name, ins, outs)),
                Some((first_name, fi, fo)) => {
                    if *fi != ins || *fo != outs {
                        return Err(DiagramError::at(
                            file.loc(choice).as_ref(),
                            format!(
                                "the choices of variant `{path}` expose different ports: `{first_name}` has inputs [{}] and outputs [{}], `{name}` has inputs [{}] and outputs [{}]",
                                fi.join(", "), fo.join(", "), ins.join(", "), outs.join(", ")
                            ),
                        )
                        .with_help("every choice must expose the same input and output names (an unused input may feed nothing: `to: []`)"));
                    }
                }
            }
        }
        Ok(())
    }

    /// The input and output names (sorted) a variant choice exposes.
    fn choice_ports(
        &self,
        file: &Arc<LoadedFile>,
        params: &ParamScope,
        path: &str,
        choice: &Spanned<BlockEntry>,
    ) -> Result<(Vec<String>, Vec<String>)> {
        let c = &choice.value;
        let loc = file.loc(choice);
        let mut ports = if let Some(use_file) = &c.use_file {
            let (_, sub) = self.locate_and_load(file, use_file)?;
            let d: &DiagramFile = &sub.diagram;
            (
                d.inputs
                    .iter()
                    .map(|i| i.value.name.value.clone())
                    .collect::<Vec<_>>(),
                d.outputs
                    .iter()
                    .map(|o| o.value.name.value.clone())
                    .collect::<Vec<_>>(),
            )
        } else if let Some(kind) = &c.kind {
            let block = self.dry_build(PrimitiveSite {
                file,
                params,
                path,
                kind,
                given: &c.params,
                loc,
                reuse: None,
            })?;
            let spec = block.block.spec();
            (
                spec.inputs.into_iter().map(|p| p.name).collect(),
                spec.outputs.into_iter().map(|p| p.name).collect(),
            )
        } else {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("a choice of `{path}` needs `type:` or `use:`"),
            ));
        };
        ports.0.sort();
        ports.1.sort();
        Ok(ports)
    }

    /// Finds and loads (once) the file a `use:` names: relative to the referring file, then
    /// to each folder above it and each `blocks/` folder above it (up to the project root that
    /// holds it), then to each `--lib` folder. A file outside the allowed folders is refused.
    fn locate_and_load(
        &self,
        file: &LoadedFile,
        use_file: &Spanned<String>,
    ) -> Result<(PathBuf, Arc<LoadedFile>)> {
        let loc = file.loc(use_file);
        let wanted = Path::new(&use_file.value);
        let within = self.roots.iter().find(|r| file.dir.starts_with(r));
        let ancestors: Vec<&Path> = file
            .dir
            .ancestors()
            .take_while(|a| within.is_none_or(|r| a.starts_with(r)))
            .collect();
        let mut candidates: Vec<PathBuf> = ancestors.iter().map(|a| a.join(wanted)).collect();
        candidates.extend(ancestors.iter().map(|a| a.join("blocks").join(wanted)));
        candidates.extend(self.roots.iter().skip(1).map(|lib| lib.join(wanted)));
        let mut tried = Vec::new();
        for candidate in candidates {
            if candidate.is_file() {
                let key = canonical(&candidate);
                if !self.roots.is_empty() && !self.roots.iter().any(|r| key.starts_with(r)) {
                    return Err(DiagramError::at(
                        loc.as_ref(),
                        format!(
                            "`use: {}` names `{}`, outside the project `{}`",
                            use_file.value,
                            key.display(),
                            self.roots[0].display()
                        ),
                    )
                    .with_help(
                        "subsystem files are read only from the diagram's project (up to the folder holding `blocks/` or a `blocksim.toml`) and from `--lib DIR` folders; move the file there, name its folder with `--lib`, or pass `--allow-outside`",
                    ));
                }
                if let Some(hit) = self.cache.get(&key) {
                    return Ok((key, hit.clone()));
                }
                let loaded = self.files.load(&candidate).map_err(|e| {
                    if e.loc.is_some() {
                        e
                    } else {
                        DiagramError::at(loc.as_ref(), e.message)
                    }
                })?;
                return Ok((key, loaded));
            }
            tried.push(candidate.display().to_string());
        }
        Err(DiagramError::at(
            loc.as_ref(),
            format!("subsystem file `{}` not found", use_file.value),
        )
        .with_help(format!("tried: {}", tried.join(", "))))
    }

    fn expand_use(&mut self, site: UseSite, depth: usize) -> Result<Interface> {
        let UseSite {
            file,
            params,
            path,
            use_file,
            given,
            variant,
        } = site;
        let loc = file.loc(use_file);
        if depth >= MAX_DEPTH {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("subsystems nest more than {MAX_DEPTH} deep at `{path}`"),
            ));
        }
        let (key, sub) = self.locate_and_load(file, use_file)?;
        if let Some(pos) = self.stack.iter().position(|p| *p == key) {
            let chain: Vec<String> = self.stack[pos..]
                .iter()
                .chain(std::iter::once(&key))
                .map(|p| {
                    p.file_name().map_or_else(
                        || p.display().to_string(),
                        |f| f.to_string_lossy().into_owned(),
                    )
                })
                .collect();
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("subsystem include cycle: {}", chain.join(" → ")),
            ));
        }
        self.cache.insert(key.clone(), sub.clone());
        let overrides = subsystem_overrides(file, use_file, given, params, path, &sub)?;
        let origin = self.recipe.is_some().then(|| Origin {
            referring: file.clone(),
            parent: self.instances.last().copied().unwrap_or(0),
            use_file: use_file.clone(),
            given: given.clone(),
        });
        self.stack.push(key);
        let scope = self.expand_file(&sub, path, overrides, origin, depth + 1)?;
        self.stack.pop();
        self.subsystems.push(SubsystemInfo {
            path: path.to_string(),
            file: sub.source.path.clone(),
            variant: variant.map(str::to_string),
        });
        Ok(scope.interface)
    }

    /// The top-level file's `inputs:` become `inport` blocks of their names, wired to what
    /// they feed; its `outputs:` name the signals they come from.
    fn top_level_interface(
        &mut self,
        top: &LoadedFile,
        scope: &Scope,
    ) -> Result<Vec<InterfacePort>> {
        let mut ports = Vec::new();
        for input in &top.diagram.inputs {
            let decl = &input.value;
            let name = &decl.name.value;
            let loc = top.loc(&decl.name);
            self.refuse_block_named(name, loc.as_ref())?;
            // `--set NAME.value=…` replaces the default, as for any block's parameter
            let key = format!("{name}.value");
            let cli = self.sets.iter_mut().find(|p| p.key == key).map(|p| {
                p.used = true;
                p.value.clone()
            });
            let cli = cli
                .map(|text| {
                    parse_literal(&text)
                        .map_err(|m| DiagramError::general(format!("--set {key}={text}: {m}")))
                })
                .transpose()?;
            let default = self.input_default(top, scope, decl, cli)?;
            let block_type = &crate::blocks::sources::INPORT;
            let value = ParamValue::List(default.iter().map(|v| ParamValue::Number(*v)).collect());
            let built = block_type
                .params_with(vec![("value", value)], false)
                .and_then(|params| Ok((Arc::from((block_type.build)(&params)?), params)));
            let (block, params) = built.map_err(|e| {
                DiagramError::at(loc.as_ref(), format!("input `{name}`: {}", e.message))
            })?;
            let index = self.blocks.len();
            self.blocks.push(FlatBlock {
                path: name.clone(),
                block_type,
                params,
                block,
                loc: loc.clone(),
                data_files: Vec::new(),
            });
            for dest in scope.interface.inputs.get(name).into_iter().flatten() {
                self.connections.push(FlatConnection {
                    from: OutRef {
                        block: index,
                        port: "out".into(),
                        index: None,
                    },
                    to: dest.clone(),
                    text: format!("input {name}"),
                    loc: loc.clone(),
                });
            }
            ports.push(InterfacePort {
                name: name.clone(),
                direction: Direction::Input,
                width: default.len(),
                unit: decl.unit.clone().unwrap_or_else(|| "-".into()),
                doc: decl.doc.clone().unwrap_or_default(),
                default,
                signal: format!("{name}.out"),
            });
        }
        for output in &top.diagram.outputs {
            let decl = &output.value;
            let name = &decl.name.value;
            ports.push(InterfacePort {
                name: name.clone(),
                direction: Direction::Output,
                // known once the diagram is wired (`Checked::compile`)
                width: 0,
                unit: decl.unit.clone().unwrap_or_else(|| "-".into()),
                doc: decl.doc.clone().unwrap_or_default(),
                default: Vec::new(),
                signal: decl.from.value.clone(),
            });
        }
        Ok(ports)
    }

    /// Refuses a top-level input named like a block: it becomes a block of its name.
    fn refuse_block_named(&self, name: &str, loc: Option<&Loc>) -> Result<()> {
        let nested = format!("{name}.");
        match self
            .blocks
            .iter()
            .find(|b| b.path == name || b.path.starts_with(&nested))
        {
            Some(b) => Err(DiagramError::at(
                loc,
                format!(
                    "input `{name}` is named like block `{}`: a top-level input becomes a block of its name",
                    b.path
                ),
            )
            .with_help("rename the input or the block")),
            None => Ok(()),
        }
    }

    /// A top-level input's values until an importer sets them: `cli` (`--set NAME.value=…`)
    /// or `default` (a number, an expression over the parameters or a list), spread to
    /// `width`; 0 when neither is given.
    fn input_default(
        &self,
        top: &LoadedFile,
        scope: &Scope,
        decl: &crate::diagram::schema::BoundaryInput,
        cli: Option<ParamValue>,
    ) -> Result<Vec<f64>> {
        let name = &decl.name.value;
        let given = match (cli, &decl.default) {
            (Some(value), _) => Some((value, None)),
            (None, Some(d)) => Some((d.value.clone(), top.loc(d))),
            (None, None) => None,
        };
        let (values, loc) = match given {
            None => (vec![0.0], None),
            Some((value, loc)) => {
                let items = match value {
                    ParamValue::List(items) => items.clone(),
                    single => vec![single.clone()],
                };
                let values = items
                    .iter()
                    .map(|v| eval_number("default", v, &scope.params))
                    .collect::<std::result::Result<Vec<f64>, BuildError>>()
                    .map_err(|e| {
                        DiagramError::at(
                            loc.as_ref(),
                            format!("input `{name}`: `default`: {}", e.message),
                        )
                    })?;
                (values, loc)
            }
        };
        let width = decl.width.as_ref().map(|w| (w.value, top.loc(w)));
        match width {
            Some((0, wloc)) => Err(DiagramError::at(
                wloc.as_ref(),
                format!("input `{name}` has width 0: give 1 or more"),
            )),
            None if values.is_empty() => Err(DiagramError::at(
                loc.as_ref(),
                format!("input `{name}`: `default` is an empty list; give one number per element"),
            )),
            None => Ok(values),
            Some((w, _)) if values.len() == 1 => Ok(vec![values[0]; w]),
            Some((w, _)) if values.len() == w => Ok(values),
            Some((w, wloc)) => Err(DiagramError::at(
                wloc.as_ref(),
                format!(
                    "input `{name}` has width {w} but {} default values: give one value, or {w}",
                    values.len()
                ),
            )),
        }
    }

    /// Builds a primitive block and consumes the `--set` pairs aimed at it.
    fn build_primitive(&mut self, site: PrimitiveSite) -> Result<FlatBlock> {
        let path = site.path;
        let mut cli = Vec::new();
        for pair in &mut self.sets {
            if let Some(name) = pair
                .key
                .strip_prefix(path)
                .and_then(|r| r.strip_prefix('.'))
                && !name.contains('.')
            {
                pair.used = true;
                cli.push((name.to_string(), pair.value.clone()));
            }
        }
        let unchanged = site.reuse.filter(|_| cli.is_empty());
        let block = match unchanged.and_then(|b| b.in_scope(site.params)) {
            Some(block) => block,
            None => build_block(site, &cli, &self.roots)?,
        };
        self.data_files.extend(block.data_files.iter().cloned());
        Ok(block)
    }

    /// Builds a primitive without registering it or consuming `--set` (variant port checks).
    fn dry_build(&self, site: PrimitiveSite) -> Result<FlatBlock> {
        build_block(site, &[], &self.roots)
    }

    /// Takes the command line's variants as chosen: a replay uses the recorded resolution's
    /// choices, which were checked then.
    fn accept_variants(&mut self) {
        for pair in &mut self.cli_variants {
            pair.used = true;
        }
        for binding in &mut self.bindings {
            for block in &mut binding.blocks {
                block.2 = true;
            }
        }
    }

    /// Refuses command-line names that matched nothing, and bindings naming no variant block.
    fn finish_checks(&self) -> Result<()> {
        if let Some(pair) = self.sets.iter().find(|p| !p.used) {
            let mut known: Vec<String> = self.top_parameters.clone();
            for b in &self.blocks {
                for (name, _) in b.params.iter() {
                    known.push(format!("{}.{name}", b.path));
                }
            }
            let message = format!(
                "--set {}={}: `{}` is neither a diagram parameter nor a block or subsystem parameter{}",
                pair.key,
                pair.value,
                pair.key,
                did_you_mean(&pair.key, known.iter().map(String::as_str))
            );
            return Err(DiagramError::general(message).with_help(
                "write NAME=VALUE for a parameter of the diagram, PATH.NAME=VALUE for one of a block (see `blocksim signals` for block paths)",
            ));
        }
        if let Some(pair) = self.cli_variants.iter().find(|p| !p.used) {
            let mut slots: Vec<&str> = self.bindings.iter().map(|b| b.name.as_str()).collect();
            slots.extend(self.variant_paths.iter().map(String::as_str));
            return Err(DiagramError::general(format!(
                "--variant {}={}: there is no variant slot `{}`{}; slots: {}",
                pair.key,
                pair.value,
                pair.key,
                did_you_mean(&pair.key, slots.iter().copied()),
                if slots.is_empty() {
                    "none".to_string()
                } else {
                    slots.join(", ")
                }
            )));
        }
        for binding in &self.bindings {
            if let Some((path, loc, _)) = binding.blocks.iter().find(|(_, _, seen)| !seen) {
                return Err(DiagramError::at(
                    loc.as_ref(),
                    format!(
                        "variant binding `{}` lists `{path}`, which is not a variant block{}",
                        binding.name,
                        did_you_mean(path, self.variant_paths.iter().map(String::as_str))
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The evaluation of one file's parameters, each once, in dependency order: a `--set` value
/// or an override replaces the file's, an expression reads the parameters it names.
struct ParameterEvaluation<'a> {
    file: &'a LoadedFile,
    /// The file's path in the flattened diagram, for `--set` messages.
    prefix: &'a str,
    /// The file's parameter names.
    names: &'a [&'a str],
    /// Values given by the including file.
    overrides: &'a IndexMap<String, (f64, Option<Loc>)>,
    /// Values given on the command line, as text.
    cli: &'a IndexMap<String, String>,
    /// The values found so far.
    done: IndexMap<String, f64>,
    /// The parameters being evaluated, outermost first (a cycle's path).
    visiting: Vec<String>,
}

impl ParameterEvaluation<'_> {
    /// The value of parameter `name`, evaluating what it depends on first.
    fn value(&mut self, name: &str) -> Result<f64> {
        let (file, prefix, names, overrides, cli) =
            (self.file, self.prefix, self.names, self.overrides, self.cli);
        if let Some(v) = self.done.get(name) {
            return Ok(*v);
        }
        if let Some((v, _)) = overrides.get(name) {
            self.done.insert(name.to_string(), *v);
            return Ok(*v);
        }
        let spanned = &file.diagram.parameters[name];
        let loc = file.loc(spanned);
        let (source, from_cli) = match cli.get(name) {
            Some(text) => (
                parse_literal(text).unwrap_or_else(|_| ParamValue::Text(text.clone())),
                true,
            ),
            None => (
                declared_value(&spanned.value)
                    .map_err(|m| {
                        DiagramError::at(loc.as_ref(), format!("parameter `{name}`: {m}"))
                    })?
                    .0
                    .clone(),
                false,
            ),
        };
        let where_ = || {
            if from_cli {
                format!("--set {}={}", join(prefix, name), cli[name])
            } else {
                format!("parameter `{name}`")
            }
        };
        let located = |message: String| {
            if from_cli {
                DiagramError::general(message)
            } else {
                DiagramError::at(loc.as_ref(), message)
            }
        };
        let value = match source {
            ParamValue::Number(x) => x,
            ParamValue::Text(src) => {
                if let Some(pos) = self.visiting.iter().position(|v| v == name) {
                    let mut cycle: Vec<String> = self.visiting[pos..].to_vec();
                    cycle.push(name.to_string());
                    return Err(located(format!(
                        "parameters depend on each other in a cycle: {}",
                        cycle.join(" → ")
                    )));
                }
                // the file's own expression, compiled by an earlier resolution
                let kept = (!from_cli).then(|| file.parameter_formula(name)).flatten();
                if let Some(formula) = kept {
                    let values = self.values_read(name, &formula.reads)?;
                    formula.expr.eval(&values)
                } else {
                    let deps =
                        variables(&src).map_err(|e| located(format!("{}: {e}", where_())))?;
                    let values = self.values_read(name, &deps)?;
                    let dep_names: Vec<&str> = deps.iter().map(String::as_str).collect();
                    let lookup = |n: &str| {
                        dep_names
                            .iter()
                            .position(|d| *d == n)
                            .filter(|_| names.contains(&n))
                            .map(expr::Binding::Slot)
                    };
                    let expr = Expr::compile(&src, &lookup, names).map_err(|e| {
                    located(if from_cli {
                        format!(
                            "{}: `{src}` is not a number or an expression over the diagram's parameters: {e}",
                            where_()
                        )
                    } else {
                        format!("{}: {e}", where_())
                    })
                })?;
                    let value = expr.eval(&values);
                    if !from_cli {
                        file.keep_parameter_formula(name, ParameterFormula { reads: deps, expr });
                    }
                    value
                }
            }
            other => {
                return Err(located(format!(
                    "{} must be a number or an expression, found {}",
                    where_(),
                    other.shape()
                )));
            }
        };
        if !value.is_finite() {
            return Err(located(format!(
                "{} evaluates to {value} (division by zero, or a value outside a function's domain?)",
                where_()
            )));
        }
        self.done.insert(name.to_string(), value);
        Ok(value)
    }
}

impl ParameterEvaluation<'_> {
    /// The values of the names `name`'s expression reads (NaN for a name that is not one of
    /// the file's parameters: the expression's compilation reports it).
    fn values_read(&mut self, name: &str, reads: &[String]) -> Result<Vec<f64>> {
        self.visiting.push(name.to_string());
        let mut values = Vec::with_capacity(reads.len());
        for dep in reads {
            if self.names.contains(&dep.as_str()) {
                values.push(self.value(dep)?);
            } else {
                values.push(f64::NAN);
            }
        }
        self.visiting.pop();
        Ok(values)
    }
}

fn merge_params(
    shared: Option<&IndexMap<String, Spanned<ParamValue>>>,
    own: &IndexMap<String, Spanned<ParamValue>>,
) -> IndexMap<String, Spanned<ParamValue>> {
    let mut merged: IndexMap<String, Spanned<ParamValue>> = IndexMap::new();
    for (k, v) in shared.into_iter().flatten().chain(own) {
        merged.insert(
            k.clone(),
            Spanned::new(v.value.clone(), v.referenced, v.defined),
        );
    }
    merged
}

/// Evaluates a value that must be a number (or an expression) in the scope `params`.
/// A declared parameter's value and what it says of itself: the value itself (a number or an
/// expression), or a map `{value: …, unit: …, doc: …}`.
pub fn declared_value(
    declared: &ParamValue,
) -> std::result::Result<(&ParamValue, ParameterNote), String> {
    let ParamValue::Map(map) = declared else {
        return Ok((declared, ParameterNote::default()));
    };
    if let Some(key) = map
        .keys()
        .find(|k| !matches!(k.as_str(), "value" | "unit" | "doc"))
    {
        return Err(format!(
            "a parameter written as a map takes `value`, `unit` and `doc`, not `{key}`"
        ));
    }
    let value = map
        .get("value")
        .ok_or("a parameter written as a map needs `value:` (and may have `unit:` and `doc:`)")?;
    let text = |key: &str| match map.get(key) {
        None => Ok(None),
        Some(ParamValue::Text(u)) => Ok(Some(u.clone())),
        Some(other) => Err(format!("`{key}` is text, not {}", other.shape())),
    };
    Ok((
        value,
        ParameterNote {
            unit: text("unit")?,
            doc: text("doc")?,
        },
    ))
}

fn eval_number(
    name: &str,
    value: &ParamValue,
    params: &IndexMap<String, f64>,
) -> std::result::Result<f64, BuildError> {
    let evaluated = coerce(name, ParamKind::Number, value.clone(), &scope_eval(params))?;
    Ok(evaluated.as_number().unwrap_or(f64::NAN))
}

/// An expression evaluator over a scope's parameters.
fn scope_eval(
    params: &IndexMap<String, f64>,
) -> impl Fn(&str) -> std::result::Result<f64, crate::expr::ExprError> + '_ {
    move |src: &str| {
        let names: Vec<&str> = params.keys().map(String::as_str).collect();
        let values: Vec<f64> = params.values().copied().collect();
        Expr::evaluate(src, &names, &values)
    }
}

fn text_list(value: &ParamValue) -> Option<Vec<String>> {
    match value {
        ParamValue::Text(s) => Some(vec![s.clone()]),
        ParamValue::List(items) => items
            .iter()
            .map(|v| v.as_text().map(str::to_string))
            .collect(),
        _ => None,
    }
}

/// The canonical path of a data file named (relative to the diagram's folder) by `value`, which
/// must exist as a regular file within the project or a `--lib` folder (unless
/// `--allow-outside`).
fn data_file(
    file: &LoadedFile,
    roots: &[PathBuf],
    value: &ParamValue,
    loc: Option<&Loc>,
) -> Result<PathBuf> {
    let Some(text) = value.as_text() else {
        return Err(DiagramError::at(loc, "a file path must be text"));
    };
    let joined = file.dir.join(text);
    let found = std::fs::canonicalize(&joined).map_err(|e| {
        DiagramError::at(
            loc,
            format!("data file `{text}` (`{}`): {e}", joined.display()),
        )
    })?;
    if !found.is_file() {
        return Err(DiagramError::at(
            loc,
            format!(
                "data file `{text}` (`{}`) is not a regular file",
                found.display()
            ),
        ));
    }
    if !roots.is_empty() && !roots.iter().any(|r| found.starts_with(r)) {
        return Err(DiagramError::at(
            loc,
            format!(
                "data file `{text}` is `{}`, outside the project `{}`",
                found.display(),
                roots[0].display()
            ),
        )
        .with_help("data files are read only from the diagram's project and `--lib` folders; move the file there or pass `--allow-outside`"));
    }
    Ok(found)
}

/// Refuses a name that a block's formulas would read two ways: one of its names (an `expr`
/// block's `inputs`) that is also a diagram parameter, whose value would otherwise replace the
/// input inside the formula, or a built-in constant (`e`, `pi`).
fn check_name_clashes(
    file: &LoadedFile,
    params: &IndexMap<String, f64>,
    path: &str,
    block_type: &BlockType,
    given: &IndexMap<String, Spanned<ParamValue>>,
    block_loc: Option<&Loc>,
) -> Result<()> {
    for spec in block_type
        .params
        .iter()
        .filter(|p| p.kind == ParamKind::Names)
    {
        // the given names, or the default's (`inputs: [u]`)
        let (names, at) = match (given.get(spec.name), spec.default) {
            (Some(value), _) => (text_list(&value.value), file.loc(value)),
            (None, ParamDefault::Value(text)) => {
                (parse_literal(text).ok().as_ref().and_then(text_list), None)
            }
            (None, _) => (None, None),
        };
        for name in names.unwrap_or_default() {
            let clash = if crate::expr::is_constant(&name) {
                format!("`{name}` is a built-in constant of the expressions")
            } else if params.contains_key(&name) {
                format!(
                    "`{name}` is also a diagram parameter, whose value would replace the input in the formula"
                )
            } else {
                continue;
            };
            return Err(DiagramError::at(
                at.as_ref().or(block_loc),
                format!(
                    "block `{path}` (type `{}`): `{}` names `{name}`, but {clash}",
                    block_type.name, spec.name
                ),
            )
            .with_help(format!("give the input another name, e.g. `{name}_in`")));
        }
    }
    Ok(())
}

/// A subsystem entry (`use:`) at its place in a file: what [`Resolver::expand_use`] expands.
struct UseSite<'a> {
    file: &'a Arc<LoadedFile>,
    /// The diagram parameters in the file's scope.
    params: &'a ParamScope,
    /// The subsystem's path in the flattened diagram.
    path: &'a str,
    /// The subsystem file as written.
    use_file: &'a Spanned<String>,
    /// Its `params:`, merged with a variant's.
    given: &'a IndexMap<String, Spanned<ParamValue>>,
    /// The variant chosen, when the entry is a variant's.
    variant: Option<&'a str>,
}

/// A primitive block as declared at its place in a file: what [`build_block`] builds.
struct PrimitiveSite<'a> {
    file: &'a LoadedFile,
    /// The diagram parameters in the file's scope.
    params: &'a ParamScope,
    /// The block's path in the flattened diagram.
    path: &'a str,
    /// Its `type:`.
    kind: &'a Spanned<String>,
    /// Its `params:`.
    given: &'a IndexMap<String, Spanned<ParamValue>>,
    /// Where it is declared.
    loc: Option<Loc>,
    /// The same block as an earlier resolution built it (a replay's), taken over when its
    /// parameters come out alike.
    reuse: Option<&'a Built>,
}

/// Builds a primitive block: checks every given parameter against the type, evaluates it in
/// the scope, applies the command line's values, fills defaults and calls the constructor.
fn build_block(
    site: PrimitiveSite,
    cli: &[(String, String)],
    roots: &[PathBuf],
) -> Result<FlatBlock> {
    let PrimitiveSite {
        file,
        params,
        path,
        kind,
        given,
        loc,
        reuse,
    } = site;
    let mut data_files = Vec::new();
    let type_loc = file.loc(kind);
    let block_type: &'static BlockType = find_block_type(&kind.value).ok_or_else(|| {
        DiagramError::at(
            type_loc.as_ref(),
            format!(
                "unknown block type `{}`{}",
                kind.value,
                did_you_mean(&kind.value, registry().iter().map(|t| t.name))
            ),
        )
        .with_help("`blocksim blocks` lists every block type")
    })?;
    let known: Vec<&str> = block_type.params.iter().map(|p| p.name).collect();
    let eval = scope_eval(params);
    let mut values: Vec<(&str, ParamValue)> = Vec::new();
    let mut locs: HashMap<&str, Option<Loc>> = HashMap::new();
    check_name_clashes(file, params, path, block_type, given, loc.as_ref())?;
    for (name, value) in given {
        let vloc = file.loc(value);
        let Some(spec) = block_type.param(name) else {
            return Err(DiagramError::at(
                vloc.as_ref(),
                format!(
                    "block `{path}` (type `{}`) has no parameter `{name}`{}",
                    block_type.name,
                    did_you_mean(name, known.iter().copied())
                ),
            )
            .with_help(if known.is_empty() {
                format!("`{}` takes no parameters", block_type.name)
            } else {
                format!("its parameters: {}", known.join(", "))
            }));
        };
        let raw = match spec.kind {
            ParamKind::File => {
                let found = data_file(file, roots, &value.value, vloc.as_ref())?;
                data_files.push(found.clone());
                ParamValue::Text(found.to_string_lossy().into_owned())
            }
            _ => value.value.clone(),
        };
        let v = coerce(spec.name, spec.kind, raw, &eval).map_err(|e| {
            DiagramError::at(vloc.as_ref(), format!("block `{path}`: {}", e.message))
        })?;
        values.retain(|(n, _)| *n != spec.name);
        values.push((spec.name, v));
        locs.insert(spec.name, vloc);
    }
    for (name, text) in cli {
        let Some(spec) = block_type.param(name) else {
            return Err(DiagramError::general(format!(
                "--set {path}.{name}={text}: block `{path}` (type `{}`) has no parameter `{name}`{}",
                block_type.name,
                did_you_mean(name, known.iter().copied())
            )));
        };
        let raw = parse_literal(text).unwrap_or_else(|_| ParamValue::Text(text.clone()));
        let v = coerce(spec.name, spec.kind, raw, &eval).map_err(|e| {
            DiagramError::general(format!("--set {path}.{name}={text}: {}", e.message))
        })?;
        values.retain(|(n, _)| *n != spec.name);
        values.push((spec.name, v));
        locs.insert(spec.name, None);
    }
    if let Some(missing) = block_type.params.iter().find(|p| {
        matches!(p.default, ParamDefault::Required { .. })
            && !values.iter().any(|(n, _)| *n == p.name)
    }) {
        let ParamDefault::Required { example } = missing.default else {
            unreachable!("filtered on Required")
        };
        return Err(DiagramError::at(
            loc.as_ref(),
            format!(
                "block `{path}` (type `{}`) needs parameter `{}` ({}{})",
                block_type.name,
                missing.name,
                missing.kind.describe(),
                if matches!(missing.unit, "" | "1" | "-") {
                    String::new()
                } else {
                    format!(", {}", missing.unit)
                }
            ),
        )
        .with_help(format!("e.g. `params: {{{}: {example}}}`", missing.name)));
    }
    let blame = |e: BuildError| {
        let at = e
            .param
            .as_deref()
            .and_then(|p| locs.get(p).cloned())
            .unwrap_or_else(|| loc.clone());
        DiagramError::at(
            at.as_ref(),
            format!("block `{path}` (type `{}`): {}", block_type.name, e.message),
        )
    };
    let full = block_type
        .params_with(values, false)
        .map_err(blame)?
        .with_scope(params.clone());
    let block = match reuse.and_then(|b| b.alike(block_type, &full)) {
        Some(block) => block,
        None => Arc::from((block_type.build)(&full).map_err(blame)?),
    };
    Ok(FlatBlock {
        path: path.to_string(),
        block_type,
        params: full,
        block,
        loc,
        data_files,
    })
}

/// The primitive output behind `endpoint` in a file's scope.
fn source_of(
    members: &IndexMap<String, Member>,
    endpoint: &Endpoint,
    loc: Option<&Loc>,
) -> Result<OutRef> {
    match member(members, &endpoint.block, loc)? {
        Member::Primitive(block) => Ok(OutRef {
            block: *block,
            port: endpoint.port.clone(),
            index: endpoint.index,
        }),
        Member::Subsystem(iface) => {
            let Some(inner) = iface.outputs.get(&endpoint.port) else {
                return Err(not_exposed(
                    iface,
                    &endpoint.block,
                    &endpoint.port,
                    "output",
                    loc,
                ));
            };
            let index = match (inner.index, endpoint.index) {
                (i, None) => i,
                (None, i) => i,
                (Some(i), Some(0)) => Some(i),
                (Some(_), Some(j)) => {
                    return Err(DiagramError::at(
                        loc,
                        format!(
                            "`{endpoint}`: output `{}` of `{}` is a single element; index [{j}] is out of range",
                            endpoint.port, endpoint.block
                        ),
                    ));
                }
            };
            Ok(OutRef {
                block: inner.block,
                port: inner.port.clone(),
                index,
            })
        }
    }
}

/// The primitive inputs behind `endpoint` in a file's scope (a subsystem input may feed many).
fn destinations_of(
    members: &IndexMap<String, Member>,
    endpoint: &Endpoint,
    loc: Option<&Loc>,
) -> Result<Vec<InRef>> {
    match member(members, &endpoint.block, loc)? {
        Member::Primitive(block) => Ok(vec![InRef {
            block: *block,
            port: endpoint.port.clone(),
        }]),
        Member::Subsystem(iface) => iface
            .inputs
            .get(&endpoint.port)
            .cloned()
            .ok_or_else(|| not_exposed(iface, &endpoint.block, &endpoint.port, "input", loc)),
    }
}

fn member<'a>(
    members: &'a IndexMap<String, Member>,
    name: &str,
    loc: Option<&Loc>,
) -> Result<&'a Member> {
    members.get(name).ok_or_else(|| {
        DiagramError::at(
            loc,
            format!(
                "unknown block `{name}`{}",
                did_you_mean(name, members.keys().map(String::as_str))
            ),
        )
    })
}

fn not_exposed(
    iface: &Interface,
    block: &str,
    port: &str,
    what: &str,
    loc: Option<&Loc>,
) -> DiagramError {
    let names: Vec<&str> = if what == "input" {
        iface.inputs.keys().map(String::as_str).collect()
    } else {
        iface.outputs.keys().map(String::as_str).collect()
    };
    DiagramError::at(
        loc,
        format!(
            "subsystem `{block}` ({}) exposes no {what} `{port}`{}",
            iface.file.display(),
            did_you_mean(port, names.iter().copied())
        ),
    )
    .with_help(format!(
        "its {what}s: {}",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    ))
}

/// The solver settings of the top-level file after command-line overrides.
/// Evaluates an optional number field of the `solver:` section (name, default), with its place.
type NumberField<'a> =
    dyn Fn(Option<&Spanned<ParamValue>>, &str, f64) -> Result<(f64, Option<Loc>)> + 'a;

/// The error control of a variable-step method from the `solver:` section and the command
/// line: `rtol` > 0, `atol` ≥ 0, `max_step` > 0 (default a fiftieth of `t_end − t0`),
/// `initial_step` > 0, and none of them for a fixed-step method (a located error that names
/// the method they belong to).
fn tolerances(
    section: Option<&super::schema::SolverSection>,
    method: Method,
    number: &NumberField,
    overrides: &Overrides,
    span: f64,
) -> Result<crate::solver::Tolerances> {
    // Simulink's `auto` longest step: a fiftieth of the run, so no input is stepped over
    let defaults = crate::solver::Tolerances {
        max_step: if span > 0.0 {
            span / 50.0
        } else {
            f64::INFINITY
        },
        ..crate::solver::Tolerances::default()
    };
    let fields = [
        (
            "rtol",
            section.and_then(|s| s.rtol.as_ref()),
            overrides.rtol,
            defaults.rtol,
        ),
        (
            "atol",
            section.and_then(|s| s.atol.as_ref()),
            overrides.atol,
            defaults.atol,
        ),
        (
            "max_step",
            section.and_then(|s| s.max_step.as_ref()),
            overrides.max_step,
            defaults.max_step,
        ),
        (
            "initial_step",
            section.and_then(|s| s.initial_step.as_ref()),
            None,
            f64::NAN,
        ),
    ];
    let mut values = [0.0; 4];
    for (i, (name, field, cli, default)) in fields.into_iter().enumerate() {
        let (mut x, loc) = number(field, name, default)?;
        let given = field.is_some() || cli.is_some();
        if let Some(v) = cli {
            x = v;
        }
        if given && !method.is_variable_step() {
            return Err(DiagramError::at(
                loc.as_ref(),
                format!(
                    "`{name}` belongs to the variable-step methods (rk45, tr_bdf2, radau5); `{}` takes a fixed step `dt`",
                    method.name()
                ),
            )
            .with_help("choose `method: rk45` or `method: stiff`, or remove the option"));
        }
        let ok = match name {
            "atol" => x >= 0.0 && x.is_finite(),
            "max_step" => x > 0.0,
            _ => x > 0.0 && x.is_finite(),
        };
        if given && !ok {
            let want = if name == "atol" {
                "zero or positive"
            } else {
                "positive"
            };
            return Err(DiagramError::at(
                loc.as_ref(),
                format!("solver `{name}` = {x}; it must be {want}"),
            ));
        }
        values[i] = x;
    }
    Ok(crate::solver::Tolerances {
        rtol: values[0],
        atol: values[1],
        max_step: values[2],
        initial_step: (!values[3].is_nan()).then_some(values[3]),
    })
}

fn solver_settings(
    top: &LoadedFile,
    params: &IndexMap<String, f64>,
    overrides: &Overrides,
) -> Result<SolverSettings> {
    let section = top.diagram.solver.as_ref().map(|s| &s.value);
    let number = |field: Option<&Spanned<ParamValue>>,
                  name: &str,
                  default: f64|
     -> Result<(f64, Option<Loc>)> {
        match field {
            None => Ok((default, None)),
            Some(v) => {
                let loc = top.loc(v);
                let x = eval_number(name, &v.value, params).map_err(|e| {
                    DiagramError::at(loc.as_ref(), format!("solver: {}", e.message))
                })?;
                Ok((x, loc))
            }
        }
    };
    let (mut dt, mut dt_loc) = number(section.and_then(|s| s.dt.as_ref()), "dt", 0.01)?;
    let (mut t_end, mut t_end_loc) = number(section.and_then(|s| s.t_end.as_ref()), "t_end", 10.0)?;
    let (t0, _) = number(section.and_then(|s| s.t0.as_ref()), "t0", 0.0)?;
    if let Some(v) = overrides.dt {
        (dt, dt_loc) = (v, None);
    }
    if let Some(v) = overrides.t_end {
        (t_end, t_end_loc) = (v, None);
    }
    let (method_name, method_loc) =
        match (&overrides.method, section.and_then(|s| s.method.as_ref())) {
            (Some(m), _) => (m.clone(), None),
            (None, Some(m)) => (m.value.clone(), top.loc(m)),
            (None, None) => ("rk4".to_string(), None),
        };
    let method = Method::from_name(&method_name).ok_or_else(|| {
        DiagramError::at(
            method_loc.as_ref(),
            format!(
                "unknown solver method `{method_name}`; choose one of {}{}",
                Method::NAMES.join(", "),
                did_you_mean(&method_name, Method::NAMES.iter().copied())
            ),
        )
    })?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(DiagramError::at(
            dt_loc.as_ref(),
            format!("solver step dt = {dt} s; it must be a positive number of seconds"),
        ));
    }
    if !t0.is_finite() {
        return Err(DiagramError::general(format!(
            "start time t0 = {t0} s; it must be a finite number of seconds"
        )));
    }
    if !t_end.is_finite() {
        return Err(DiagramError::at(
            t_end_loc.as_ref(),
            format!("end time t_end = {t_end} s; it must be a finite number of seconds"),
        ));
    }
    if t_end < t0 {
        return Err(DiagramError::at(
            t_end_loc.as_ref(),
            format!("end time t_end = {t_end} s is before the start time t0 = {t0} s"),
        ));
    }
    let tolerances = tolerances(section, method, &number, overrides, t_end - t0)?;
    let (max_events_per_s, events_loc) = number(
        section.and_then(|s| s.max_events_per_s.as_ref()),
        "max_events_per_s",
        crate::events::DEFAULT_MAX_EVENTS_PER_S,
    )?;
    if max_events_per_s.is_nan() || max_events_per_s <= 0.0 {
        return Err(DiagramError::at(
            events_loc.as_ref(),
            format!("solver `max_events_per_s` = {max_events_per_s}; it must be positive"),
        ));
    }
    let (output_dt, output_loc) = number(
        section.and_then(|s| s.output_dt.as_ref()),
        "output_dt",
        f64::NAN,
    )?;
    let output_dt = overrides
        .output_dt
        .or((!output_dt.is_nan()).then_some(output_dt));
    if let Some(x) = output_dt
        && !(x.is_finite() && x > 0.0)
    {
        return Err(DiagramError::at(
            output_loc.as_ref(),
            format!("solver `output_dt` = {x} s; it must be a positive number of seconds"),
        ));
    }
    let settings = SolverSettings {
        method,
        dt,
        t0,
        t_end,
        tolerances,
        output_dt,
        zero_crossing: section
            .and_then(|s| s.zero_crossing.as_ref())
            .is_some_and(|z| z.value),
        max_events_per_s,
        accelerate: overrides.accelerate
            || section
                .and_then(|s| s.accelerate.as_ref())
                .is_some_and(|a| a.value),
    };
    let ratio = (t_end - t0) / dt;
    if !method.is_variable_step() && ratio > MAX_STEPS as f64 {
        return Err(DiagramError::at(
            dt_loc.as_ref().or(t_end_loc.as_ref()),
            format!(
                "the run would take {ratio:.3e} steps (t_end − t0 = {} s at dt = {dt} s); at most {MAX_STEPS} are allowed",
                t_end - t0
            ),
        )
        .with_help("raise dt or lower t_end"));
    }
    Ok(settings)
}
