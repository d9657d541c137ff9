//! The pipeline from a diagram file to a runnable model, in one place for the CLI and the tests:
//! resolve → wire → schedule → compile.

use std::path::Path;
use std::sync::Arc;

use crate::diagram::load::ParsedFiles;
use crate::diagram::resolve::resolve_cached;
use crate::diagram::{DiagramInfo, FlatDiagram, Overrides, resolve};
use crate::error::Result;
use crate::graph::{Step, Wiring, dot::to_dot, schedule, wire};
use crate::model::Model;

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
        let (model, mut info) = Model::compile(self.flat, &self.wiring, self.schedule);
        for port in &mut info.interface {
            if port.direction == crate::diagram::Direction::Output {
                port.width = model.columns(&port.signal).map_or(0, |c| c.len());
            }
        }
        (model, info)
    }
}

/// Loads, checks and compiles the diagram at `path`.
pub fn build(path: &Path, overrides: &Overrides) -> Result<(Model, DiagramInfo)> {
    Ok(Checked::load(path, overrides)?.compile())
}

/// [`build`] with the files parsed through `files` (shared by a sweep's runs).
pub fn build_cached(
    path: &Path,
    overrides: &Overrides,
    files: &Arc<ParsedFiles>,
) -> Result<(Model, DiagramInfo)> {
    Ok(Checked::load_cached(path, overrides, files)?.compile())
}
