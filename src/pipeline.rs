//! The pipeline from a diagram file to a runnable model, in one place for the CLI and the tests:
//! resolve → wire → schedule → compile.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use crate::accel::{Constants, SharedNumbers};
use crate::diagram::load::ParsedFiles;
use crate::diagram::resolve::{Built, Recipe, replay, resolve_cached, resolve_recording};
use crate::diagram::{DiagramInfo, FlatDiagram, Overrides, resolve};
use crate::error::Result;
use crate::graph::{Step, Wiring, dot::to_dot, schedule, wire};
use crate::model::{EmittedForms, Model};

/// A diagram that has been resolved, wired and scheduled, not yet compiled.
#[derive(Debug)]
pub struct Checked {
    /// The flat diagram.
    pub flat: FlatDiagram,
    /// Its ports and widths.
    pub wiring: Wiring,
    /// The evaluation order.
    pub schedule: Vec<Step>,
}

impl Checked {
    /// Resolves, wires and schedules the diagram at `path`.
    pub fn load(path: &Path, overrides: &Overrides) -> Result<Self> {
        Self::from_flat(resolve(path, overrides)?)
    }

    /// [`Checked::load`] with the files parsed through `files` (shared by a sweep's runs).
    pub fn load_cached(
        path: &Path,
        overrides: &Overrides,
        files: &Arc<ParsedFiles>,
    ) -> Result<Self> {
        Self::from_flat(resolve_cached(path, overrides, files)?)
    }

    /// Resolves, wires and schedules diagram text as if read from `path` (fuzzing, tests,
    /// editors): `path` names it in messages and anchors its `use:` paths.
    pub fn from_text(path: &Path, text: String, overrides: &Overrides) -> Result<Self> {
        let file = crate::diagram::load::parse_str(path, text)?;
        Self::from_flat(crate::diagram::resolve::resolve_loaded(
            std::sync::Arc::new(file),
            overrides,
        )?)
    }

    /// Wires and schedules an already resolved diagram.
    pub fn from_flat(flat: FlatDiagram) -> Result<Self> {
        let wiring = wire(&flat)?;
        let schedule = schedule(&flat, &wiring)?;
        Ok(Self {
            flat,
            wiring,
            schedule,
        })
    }

    /// The schedule as block paths, one line each (`check` prints it).
    pub fn schedule_lines(&self) -> Vec<String> {
        self.schedule
            .iter()
            .map(|s| {
                let b = &self.flat.blocks[s.block];
                let part = match s.wanted {
                    crate::blocks::Wanted::All => "",
                    crate::blocks::Wanted::StateOnly => " (state-only outputs)",
                    crate::blocks::Wanted::InputDependent => " (input-dependent outputs)",
                };
                format!("{} [{}]{part}", b.path, b.block_type.name)
            })
            .collect()
    }

    /// Graphviz DOT of the diagram.
    pub fn dot(&self) -> String {
        to_dot(&self.flat, &self.wiring)
    }

    /// Compiles into a model and the diagram's remaining information (with the widths of its
    /// interface's outputs, known now).
    pub fn compile(self) -> (Model, DiagramInfo) {
        compile(
            self.flat,
            &self.wiring,
            self.schedule,
            Constants::InCode,
            None,
        )
    }
}

/// Compiles a wired, scheduled diagram, with the widths of its interface's outputs filled in;
/// accelerated, when its solver asks, with its parameters' numbers where `constants` says
/// (and the forms an earlier case of its structure emitted, `earlier`).
fn compile(
    flat: FlatDiagram,
    wiring: &Wiring,
    schedule: Vec<Step>,
    constants: Constants,
    earlier: Option<&EmittedForms>,
) -> (Model, DiagramInfo) {
    let (mut model, mut info) = Model::compile(flat, wiring, schedule);
    if info.solver.accelerate {
        let rk4 = info.solver.method == crate::solver::Method::Rk4;
        let modes = holds_modes(&info.solver);
        info.acceleration = Some(model.accelerate(&constants, modes, rk4, earlier));
    }
    for port in &mut info.interface {
        if port.direction == crate::diagram::Direction::Output {
            port.width = model.columns(&port.signal).map_or(0, |c| c.len());
        }
    }
    (model, info)
}

/// Whether a run with these settings holds zero-crossing modes (what the accelerated mode
/// compiles differently, [`Model::accelerate`]).
fn holds_modes(solver: &crate::diagram::SolverSettings) -> bool {
    solver.method.is_variable_step() || solver.zero_crossing
}

/// What the runs of a sweep share: the parsed files, and for each structure (the diagram, its
/// variants, the names `--set` gives) the first run's resolution with its wiring and schedule,
/// into which the next runs re-bind their parameter values (compile once).
#[derive(Debug, Default)]
pub struct BuildCache {
    /// The parsed diagram files.
    pub files: Arc<ParsedFiles>,
    templates: Mutex<HashMap<String, Arc<Template>>>,
    /// How many builds re-bound into a template.
    replays: std::sync::atomic::AtomicUsize,
}

/// A structure's recorded resolution, its blocks, wiring and schedule, and the numbers its
/// accelerated cases share.
#[derive(Debug)]
struct Template {
    recipe: Recipe,
    built: Vec<Built>,
    wiring: Wiring,
    schedule: Vec<Step>,
    numbers: Option<Arc<SharedNumbers>>,
    /// The forms its blocks emitted when accelerated.
    forms: EmittedForms,
}

impl BuildCache {
    /// The key of the structure the run of `path` with `overrides` has: everything but the
    /// values `--set` gives.
    fn key(path: &Path, overrides: &Overrides) -> String {
        let names: Vec<&str> = overrides.sets.iter().map(|(k, _)| k.as_str()).collect();
        format!(
            "{}|{:?}|{names:?}|{:?}|{:?}",
            path.display(),
            overrides.variants,
            overrides.access,
            overrides.max_blocks
        )
    }

    fn template(&self, key: &str) -> Option<Arc<Template>> {
        self.templates.lock().ok()?.get(key).cloned()
    }

    /// How many builds so far re-bound their parameters into an earlier build's structure.
    pub fn replays(&self) -> usize {
        self.replays.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Loads, checks and compiles the diagram at `path`.
pub fn build(path: &Path, overrides: &Overrides) -> Result<(Model, DiagramInfo)> {
    Ok(Checked::load(path, overrides)?.compile())
}

/// [`build`] for one of a sweep's runs: its files parsed once, and a run whose structure an
/// earlier run had re-binds its parameter values into that run's resolution, wiring and
/// schedule (every block whose parameters come out different built again, the others shared
/// with that run; a block whose ports, widths or states come out different makes it a full
/// build).
pub fn build_cached(
    path: &Path,
    overrides: &Overrides,
    cache: &BuildCache,
) -> Result<(Model, DiagramInfo)> {
    let key = BuildCache::key(path, overrides);
    if let Some(template) = cache.template(&key)
        && let Some(flat) = replay(&template.recipe, &template.built, overrides, &cache.files)?
    {
        cache
            .replays
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        return Ok(compile(
            flat,
            &template.wiring,
            template.schedule.clone(),
            Constants::Table(template.numbers.clone()),
            Some(&template.forms),
        ));
    }
    let (flat, recipe) = resolve_recording(path, overrides, &cache.files)?;
    let checked = Checked::from_flat(flat)?;
    // probed once per structure: only for one whose later cases re-bind into this one
    let numbers = (recipe.is_some() && checked.flat.info.solver.accelerate)
        .then(|| probe_numbers(path, overrides, &cache.files))
        .flatten()
        .map(Arc::new);
    let template = match (recipe, cache.templates.lock()) {
        (Some(recipe), Ok(mut templates)) => Some(
            templates
                .entry(key)
                .or_insert_with(|| {
                    Arc::new(Template {
                        recipe,
                        built: Built::of(&checked.flat.blocks, &checked.wiring.specs),
                        wiring: checked.wiring.clone(),
                        schedule: checked.schedule.clone(),
                        numbers: numbers.clone(),
                        forms: EmittedForms::default(),
                    })
                })
                .clone(),
        ),
        _ => None,
    };
    Ok(compile(
        checked.flat,
        &checked.wiring,
        checked.schedule,
        Constants::Table(numbers),
        template.as_deref().map(|t| &t.forms),
    ))
}

/// The numbers a sweep's structure shares, found with a probe: the diagram built with every
/// value `--set` gives moved by a part in 10⁹ (and 10⁻⁹), whose compiled evaluations' table
/// is compared with each case's ([`SharedNumbers`]). `None` (every number read from the
/// table) when the probe cannot be built, as with a value that is not a number.
fn probe_numbers(
    path: &Path,
    overrides: &Overrides,
    files: &Arc<ParsedFiles>,
) -> Option<SharedNumbers> {
    let mut moved = overrides.clone();
    for (_, value) in &mut moved.sets {
        *value = format!("({value}) * 1.000000001 + 1e-9");
    }
    let (flat, _) = resolve_recording(path, &moved, files).ok()?;
    let probe = Checked::from_flat(flat).ok()?;
    let solver = probe.flat.info.solver.clone();
    let (model, _) = Model::compile(probe.flat, &probe.wiring, probe.schedule);
    let table = model.accelerated_numbers(holds_modes(&solver)).ok()?;
    Some(SharedNumbers::new(table))
}
