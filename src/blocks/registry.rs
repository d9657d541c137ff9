//! The catalogue of primitive block types: what `type:` in a diagram may name.

use std::fmt;
use std::sync::OnceLock;

use indexmap::IndexMap;

use super::Block;
use super::params::{
    BuildError, ParamDefault, ParamKind, ParamSpec, ParamValue, Params, coerce, parse_literal,
};

/// The role of a block type, for the catalogue and the diagram picture's colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Signals from time alone (step, sine, tables).
    Sources,
    /// Stateless arithmetic.
    Math,
    /// Piecewise and saturating functions.
    Nonlinear,
    /// Vector plumbing (mux, demux, selector).
    Routing,
    /// Continuous-time dynamics (integrators, transfer functions).
    Continuous,
    /// Major-step dynamics (memory, zero-order hold).
    Discrete,
    /// Signal ends (scopes, terminators, checks).
    Sinks,
    /// Vehicle-dynamics components (tires, springs, dampers, chassis).
    Vehicle,
    /// Fuzzy inference.
    Fuzzy,
}

impl Family {
    /// Lower-case name, as printed by `blocksim blocks`.
    pub fn name(self) -> &'static str {
        match self {
            Family::Sources => "sources",
            Family::Math => "math",
            Family::Nonlinear => "nonlinear",
            Family::Routing => "routing",
            Family::Continuous => "continuous",
            Family::Discrete => "discrete",
            Family::Sinks => "sinks",
            Family::Vehicle => "vehicle",
            Family::Fuzzy => "fuzzy",
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Builds a block from its evaluated parameters, or says why the parameters don't make one.
pub type BuildFn = fn(&Params) -> Result<Box<dyn Block>, BuildError>;

/// One primitive block type.
#[derive(Clone, Copy)]
pub struct BlockType {
    /// The name written after `type:`.
    pub name: &'static str,
    /// Its role.
    pub family: Family,
    /// One line: what it computes.
    pub summary: &'static str,
    /// The rest of its documentation: equations, port meanings, sources. May be empty.
    pub doc: &'static str,
    /// The parameters it takes.
    pub params: &'static [ParamSpec],
    /// Its constructor.
    pub build: BuildFn,
}

impl fmt::Debug for BlockType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BlockType")
            .field("name", &self.name)
            .finish()
    }
}

impl BlockType {
    /// The declaration of parameter `name`, if the type has one.
    pub fn param(&self, name: &str) -> Option<&'static ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The full parameter set when only `given` is written: every declared default filled in,
    /// and, where `use_examples`, the example of each required parameter not given. Numbers
    /// given as text are evaluated as constant expressions.
    pub fn params_with(
        &self,
        given: Vec<(&str, ParamValue)>,
        use_examples: bool,
    ) -> Result<Params, BuildError> {
        let mut given: IndexMap<&str, ParamValue> = given.into_iter().collect();
        let constant = |src: &str| crate::expr::Expr::evaluate(src, &[], &[]);
        let mut values = IndexMap::new();
        for spec in self.params {
            let raw = match (given.shift_remove(spec.name), spec.default) {
                (Some(v), _) => v,
                (None, ParamDefault::Value(text)) => parse_default(spec, text)?,
                // an example data file is one shipped with blocksim's sources
                (None, ParamDefault::Required { example })
                    if use_examples && spec.kind == ParamKind::File =>
                {
                    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(example);
                    ParamValue::Text(shipped.to_string_lossy().into_owned())
                }
                (None, ParamDefault::Required { example }) if use_examples => {
                    parse_default(spec, example)?
                }
                (None, ParamDefault::Required { .. }) => {
                    return Err(BuildError::param(
                        spec.name,
                        format!("`{}` needs parameter `{}`", self.name, spec.name),
                    ));
                }
                (None, ParamDefault::Absent) => continue,
            };
            values.insert(
                spec.name.to_string(),
                coerce(spec.name, spec.kind, raw, &constant)?,
            );
        }
        if let Some(unknown) = given.keys().next() {
            return Err(BuildError::param(
                unknown,
                format!("`{}` has no parameter `{unknown}`", self.name),
            ));
        }
        Ok(Params::new(values))
    }

    /// A block of this type with the `given` parameters and defaults for the rest.
    pub fn instantiate(
        &self,
        given: Vec<(&str, ParamValue)>,
    ) -> Result<Box<dyn Block>, BuildError> {
        (self.build)(&self.params_with(given, false)?)
    }

    /// A block built from the defaults and examples alone, as the catalogue shows it.
    pub fn example(&self) -> Result<Box<dyn Block>, BuildError> {
        (self.build)(&self.params_with(Vec::new(), true)?)
    }
}

fn parse_default(spec: &ParamSpec, text: &str) -> Result<ParamValue, BuildError> {
    parse_literal(text).map_err(|e| {
        BuildError::param(
            spec.name,
            format!("the built-in default `{text}` does not parse: {e}"),
        )
    })
}

/// Every block type, grouped by family and sorted by name within it.
pub fn registry() -> &'static [BlockType] {
    static ALL: OnceLock<Vec<BlockType>> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Vec<BlockType> = [
            super::sources::TYPES,
            super::generators::TYPES,
            super::data::TYPES,
            super::math::TYPES,
            super::nonlinear::TYPES,
            super::routing::TYPES,
            super::logic::TYPES,
            super::continuous::TYPES,
            super::control::TYPES,
            super::delay::TYPES,
            super::discrete::TYPES,
            super::discrete_systems::TYPES,
            super::sinks::TYPES,
            super::vehicle::TYPES,
            super::fuzzy::TYPES,
        ]
        .concat();
        all.sort_by(|a, b| (a.family, a.name).cmp(&(b.family, b.name)));
        all
    })
}

/// The block type called `name`.
pub fn find_block_type(name: &str) -> Option<&'static BlockType> {
    registry().iter().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every registered type's example, evaluated as the engine would over generated inputs
    /// and states: `Some((outputs, derivatives))`, or `None` when the block refuses them (a
    /// domain fault).
    fn evaluate(
        block: &dyn crate::blocks::Block,
        inputs: &[Vec<f64>],
        x: &[f64],
        xd: &[f64],
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        use crate::blocks::{Context, Inputs, Outputs, Slot, Wanted, Width};
        let spec = block.spec();
        let signals: Vec<f64> = inputs.concat();
        let mut start = 0;
        let in_slots: Vec<Slot> = inputs
            .iter()
            .map(|u| {
                let slot = Slot {
                    start,
                    len: u.len(),
                };
                start += u.len();
                slot
            })
            .collect();
        let widest = inputs.iter().map(Vec::len).max().unwrap_or(1);
        let mut start = 0;
        let out_slots: Vec<Slot> = spec
            .outputs
            .iter()
            .map(|p| {
                let len = match p.width {
                    Width::Fixed(n) => n,
                    Width::Inherit => widest,
                };
                let slot = Slot { start, len };
                start += len;
                slot
            })
            .collect();
        let mut y = vec![f64::NAN; start];
        let mut dx = vec![f64::NAN; spec.n_states];
        let ctx = Context {
            t: 0.3,
            t_step: 0.3,
            x,
            xd,
            u: Inputs::new(&signals, &in_slots),
            modes: &[],
        };
        block
            .outputs(&ctx, &mut Outputs::new(&mut y, &out_slots, Wanted::All))
            .ok()?;
        block.derivatives(&ctx, &mut dx).ok()?;
        Some((y, dx))
    }

    #[test]
    fn every_type_keeps_its_declared_contract() {
        use crate::blocks::Width;
        // deterministic inputs in a range every block's domain accepts (sqrt, log, acos, an
        // index that rounds to 1)
        let mut seed = 12345u64;
        let mut next = move |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        for t in registry() {
            let block = t.example().unwrap_or_else(|e| panic!("{}: {e}", t.name));
            let spec = block.spec();
            let width = |w: Width| match w {
                Width::Fixed(n) => n,
                Width::Inherit => 2,
            };
            let mut x = vec![0.0; spec.n_states];
            let mut xd = vec![0.0; spec.n_discrete];
            block.initial_state(&mut x, &mut xd);
            let inputs: Vec<Vec<f64>> = spec
                .inputs
                .iter()
                .map(|p| (0..width(p.width)).map(|_| next(0.6, 0.95)).collect())
                .collect();
            let Some((y, dx)) = evaluate(&*block, &inputs, &x, &xd) else {
                panic!("{}: refuses inputs in 0.6…0.95", t.name);
            };
            // every derivative is written, every output too
            assert!(
                dx.iter().all(|v| !v.is_nan()),
                "{}: a derivative left unwritten: {dx:?}",
                t.name
            );
            assert!(
                y.iter().all(|v| !v.is_nan()),
                "{}: an output left unwritten: {y:?}",
                t.name
            );
            // an output declared without feedthrough from an input does not move with it
            for (i, port) in spec.inputs.iter().enumerate() {
                let mut moved = inputs.clone();
                for v in &mut moved[i] {
                    *v = next(0.6, 0.95);
                }
                let Some((y2, _)) = evaluate(&*block, &moved, &x, &xd) else {
                    continue;
                };
                let mut offset = 0;
                for (o, out) in spec.outputs.iter().enumerate() {
                    let len = match out.width {
                        Width::Fixed(n) => n,
                        Width::Inherit => inputs.iter().map(Vec::len).max().unwrap_or(1),
                    };
                    if !spec.feedthrough.depends(o, i) {
                        assert_eq!(
                            y[offset..offset + len],
                            y2[offset..offset + len],
                            "{}: output `{}` moved with input `{}`, declared without feedthrough",
                            t.name,
                            out.name,
                            port.name
                        );
                    }
                    offset += len;
                }
            }
        }
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<&str> = registry().iter().map(|t| t.name).collect();
        names.sort_unstable();
        let before = names.len();
        names.dedup();
        assert_eq!(before, names.len(), "a block type name is used twice");
    }

    #[test]
    fn every_type_documents_every_parameter() {
        for t in registry() {
            assert!(!t.summary.is_empty(), "{} has no summary", t.name);
            for p in t.params {
                assert!(
                    !p.doc.is_empty(),
                    "{}.{} has no description",
                    t.name,
                    p.name
                );
            }
        }
    }

    #[test]
    fn every_type_builds_from_its_defaults_and_examples() {
        for t in registry() {
            let block = t.example().unwrap_or_else(|e| panic!("{}: {e}", t.name));
            let spec = block.spec();
            for port in spec.inputs.iter().chain(&spec.outputs) {
                assert!(
                    !port.doc.is_empty(),
                    "{}.{} has no description",
                    t.name,
                    port.name
                );
            }
            let mut names: Vec<&str> = spec.inputs.iter().map(|p| p.name.as_str()).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(
                names.len(),
                spec.inputs.len(),
                "{} repeats an input name",
                t.name
            );
        }
    }
}
