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

/// A built-in default (or example) token as a value, parsed once per thread: a sweep builds
/// every block once per case, and YAML parsing is most of filling in defaults.
fn parse_default(spec: &ParamSpec, text: &'static str) -> Result<ParamValue, BuildError> {
    thread_local! {
        static PARSED: std::cell::RefCell<std::collections::HashMap<&'static str, ParamValue>> =
            std::cell::RefCell::default();
    }
    if let Some(value) = PARSED.with(|p| p.borrow().get(text).cloned()) {
        return Ok(value);
    }
    let value = parse_literal(text).map_err(|e| {
        BuildError::param(
            spec.name,
            format!("the built-in default `{text}` does not parse: {e}"),
        )
    })?;
    PARSED.with(|p| p.borrow_mut().insert(text, value.clone()));
    Ok(value)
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
            super::fmu::TYPES,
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

    /// What `block` does against what it declares, over generated inputs: every state element
    /// set by `initial_state`, every output and derivative written, an output declared without
    /// feedthrough from an input unmoved by it, and an inline form equal to `outputs`. The
    /// violations found, as messages.
    fn contract_violations(block: &dyn crate::blocks::Block) -> Vec<String> {
        use crate::blocks::{Inline, Width};
        // deterministic inputs in a range every block's domain accepts (sqrt, log, acos, an
        // index that rounds to 1)
        let mut seed = 12345u64;
        let mut next = move |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let mut found = Vec::new();
        let spec = block.spec();
        let width = |w: Width| match w {
            Width::Fixed(n) => n,
            Width::Inherit => 2,
        };
        // the initial state does not depend on what the buffers held before
        let initial = |fill: f64| {
            let mut x = vec![fill; spec.n_states];
            let mut xd = vec![fill; spec.n_discrete];
            block.initial_state(&mut x, &mut xd);
            (x, xd)
        };
        let (x, xd) = initial(0.0);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (x_nan, xd_nan) = initial(f64::NAN);
        if bits(&x) != bits(&x_nan) || bits(&xd) != bits(&xd_nan) {
            found.push(format!(
                "initial_state leaves elements unset: {x:?} {xd:?} from zeros, {x_nan:?} {xd_nan:?} from NaN"
            ));
        }
        let inputs: Vec<Vec<f64>> = spec
            .inputs
            .iter()
            .map(|p| (0..width(p.width)).map(|_| next(0.6, 0.95)).collect())
            .collect();
        let Some((y, dx)) = evaluate(block, &inputs, &x, &xd) else {
            return vec!["refuses inputs in 0.6…0.95 (or computes no derivatives)".into()];
        };
        if dx.iter().any(|v| v.is_nan()) {
            found.push(format!("a derivative left unwritten: {dx:?}"));
        }
        if y.iter().any(|v| v.is_nan()) {
            found.push(format!("an output left unwritten: {y:?}"));
        }
        let widest = inputs.iter().map(Vec::len).max().unwrap_or(1);
        let out_len = |w: Width| match w {
            Width::Fixed(n) => n,
            Width::Inherit => widest,
        };
        for (i, port) in spec.inputs.iter().enumerate() {
            let mut moved = inputs.clone();
            for v in &mut moved[i] {
                *v = next(0.6, 0.95);
            }
            let Some((y2, _)) = evaluate(block, &moved, &x, &xd) else {
                continue;
            };
            let mut offset = 0;
            for (o, out) in spec.outputs.iter().enumerate() {
                let len = out_len(out.width);
                if !spec.feedthrough.depends(o, i)
                    && y[offset..offset + len] != y2[offset..offset + len]
                {
                    found.push(format!(
                        "output `{}` moved with input `{}`, declared without feedthrough",
                        out.name, port.name
                    ));
                }
                offset += len;
            }
        }
        // the inline form computes what `outputs` computes (element-wise, inputs broadcast)
        let expected: Option<Vec<f64>> = block.inline().map(|form| match form {
            Inline::Fold { init, ops } => (0..y.len())
                .map(|k| {
                    ops.iter().zip(&inputs).fold(init, |acc, (op, u)| {
                        op.apply(acc, u[k % u.len()]).unwrap_or(f64::NAN)
                    })
                })
                .collect(),
            Inline::Scale(gain) => inputs[0].iter().map(|u| gain * u).collect(),
            Inline::Concat => inputs.concat(),
            Inline::Values(values) => values.to_vec(),
            Inline::DiscreteState => xd.clone(),
            Inline::ContinuousState => x.clone(),
        });
        if let Some(expected) = expected
            && bits(&expected) != bits(&y)
        {
            found.push(format!(
                "the inline form gives {expected:?}, `outputs` gives {y:?}"
            ));
        }
        // the emitted arithmetic computes what `outputs` computes (at the context's 0.3 s)
        let (mut e, handles) =
            crate::blocks::emit::Evaluate::new(0.3, 0.3, &[x.clone(), inputs.concat()].concat());
        let (x_handles, u_handles) = handles.split_at(x.len());
        if let Some(emitted) = block.emit(&mut e, x_handles, u_handles) {
            let emitted: Vec<f64> = emitted.iter().map(|&n| e.value(n)).collect();
            if bits(&emitted) != bits(&y) {
                found.push(format!("it emits {emitted:?}, `outputs` gives {y:?}"));
            }
        }
        // the emitted derivatives compute what `derivatives` computes
        let (mut e, handles) =
            crate::blocks::emit::Evaluate::new(0.3, 0.3, &[x.clone(), inputs.concat()].concat());
        let (x_handles, u_handles) = handles.split_at(x.len());
        if let Some(emitted) = block.emit_derivatives(&mut e, x_handles, u_handles) {
            let emitted: Vec<f64> = emitted.iter().map(|&n| e.value(n)).collect();
            if bits(&emitted) != bits(&dx) {
                found.push(format!(
                    "it emits the derivatives {emitted:?}, `derivatives` gives {dx:?}"
                ));
            }
        }
        found
    }

    #[test]
    fn every_type_keeps_its_declared_contract() {
        for t in registry() {
            let block = t.example().unwrap_or_else(|e| panic!("{}: {e}", t.name));
            let found = contract_violations(&*block);
            assert!(found.is_empty(), "{}: {}", t.name, found.join("; "));
        }
    }

    /// A block that breaks each clause of the contract in turn.
    #[derive(Debug)]
    struct Broken(&'static str);

    impl crate::blocks::Block for Broken {
        fn spec(&self) -> crate::blocks::BlockSpec {
            use crate::blocks::{BlockSpec, Feedthrough, PortSpec};
            BlockSpec {
                inputs: vec![PortSpec::scalar("in", "-", "")],
                outputs: vec![PortSpec::scalar("out", "-", "")],
                n_states: usize::from(self.0 == "no derivatives"),
                n_discrete: usize::from(self.0 == "unset state"),
                feedthrough: if self.0 == "hidden feedthrough" {
                    Feedthrough::None
                } else {
                    Feedthrough::All
                },
            }
        }
        fn outputs(
            &self,
            ctx: &crate::blocks::Context,
            y: &mut crate::blocks::Outputs,
        ) -> Result<(), crate::blocks::Fault> {
            if self.0 != "unwritten output" {
                y.set(0, 2.0 * ctx.u.scalar(0));
            }
            Ok(())
        }
        fn inline(&self) -> Option<crate::blocks::Inline<'_>> {
            (self.0 == "wrong inline").then_some(crate::blocks::Inline::Scale(3.0))
        }
        fn initial_state(&self, x0: &mut [f64], xd0: &mut [f64]) {
            if self.0 != "unset state" {
                x0.fill(0.0);
                xd0.fill(0.0);
            }
        }
    }

    #[test]
    fn the_contract_check_catches_each_breach() {
        assert!(contract_violations(&Broken("none")).is_empty());
        for (breach, words) in [
            ("no derivatives", "computes no derivatives"),
            ("unset state", "initial_state leaves elements unset"),
            ("hidden feedthrough", "declared without feedthrough"),
            ("unwritten output", "an output left unwritten"),
            ("wrong inline", "the inline form gives"),
        ] {
            let found = contract_violations(&Broken(breach)).join("; ");
            assert!(found.contains(words), "{breach}: {found}");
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
            // the ports are listed from the block's own specs (`blocksim blocks TYPE`), never
            // by hand in the prose, where they could drift from what the block does
            assert!(
                !t.doc.contains("Ports:") && !t.doc.contains("Port:"),
                "{}: its doc lists ports by hand",
                t.name
            );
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
