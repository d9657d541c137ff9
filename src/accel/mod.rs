//! The accelerated mode: a model's evaluations compiled to machine code.
//!
//! `solver: {accelerate: true}` or `--accelerate` asks for it. The model lowers each of its
//! evaluation plans into a straight-line `program::Program` (the sums, gains, routing,
//! constants, memories, plain integrators and the blocks that emit their arithmetic
//! ([`crate::blocks::emit`]) as operations; every other block called through the engine), and
//! Cranelift compiles the programs (`codegen`; a large formula that one evaluation computes
//! alike in several places as one function they call, `outline`) into one piece of
//! executable memory (`runtime::Code`). The compiled evaluation replaces the
//! interpreter's fast path inside [`crate::model::Model`], so every solver, the Jacobian's
//! finite differences and the event location run on it unchanged. When it fails (a block's
//! fault, a non-finite value), the model's reference evaluation runs as it does interpreted,
//! and names the block, signal and time.
//!
//! It computes the same operations in the same order as the interpreter, on the same library
//! functions, so its results are the same bits (`tests/accelerate.rs` runs every diagram both
//! ways). Compiled code is cached by the programs' structure (`cache`): in a sweep the numbers
//! from parameters that vary are a table read at run time, so a sweep compiles once, and the
//! next run of the same model compiles nothing.

pub(crate) mod cache;
pub(crate) mod codegen;
pub(crate) mod outline;
pub(crate) mod program;
pub(crate) mod runtime;

use std::sync::Arc;
use std::time::Instant;

pub use cache::Source;
use program::Program;
use runtime::{Code, Entry, Frame};

/// The code generator's own sources: their hash is part of every cache key, so that code
/// compiled by another version of the generator, of the frame it reads, of the helper tables
/// (their order is the expressions' operations', in `expr.rs`) or of the lowering is never
/// reused.
const GENERATOR_SOURCES: [&str; 6] = [
    include_str!("codegen.rs"),
    include_str!("outline.rs"),
    include_str!("runtime.rs"),
    include_str!("program.rs"),
    include_str!("../expr.rs"),
    include_str!("../model/accelerated.rs"),
];

/// What every cache key of this process starts with: blocksim's version, a hash of
/// [`GENERATOR_SOURCES`] and `isa`, the host's code generator ([`codegen::host_isa`], the only
/// one a process has: [`codegen::target_key`]); made once.
fn generator_context(isa: &cranelift_codegen::isa::OwnedTargetIsa) -> &'static str {
    static CONTEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CONTEXT.get_or_init(|| {
        format!(
            "blocksim {} code generator {:016x} for {}\n",
            env!("CARGO_PKG_VERSION"),
            cache::hash64(&GENERATOR_SOURCES, 0),
            codegen::target_key(isa)
        )
    })
}

/// Where compiled code reads the numbers that come from parameters.
#[derive(Debug, Clone)]
pub enum Constants {
    /// In the code itself (a single run: the fastest code; the numbers are part of the cache
    /// key).
    InCode,
    /// From a table given at run time (a sweep's cases: one compiled model serves every case
    /// of a structure, whatever its values), except the numbers every case of the structure
    /// shares, when they are known: those are in the code.
    Table(Option<Arc<SharedNumbers>>),
}

/// Which numbers of a structure's table its cases share: those equal (to the bit) in the
/// first case compiled and in a probe of the structure with every value `--set` gives moved
/// a little. A case whose table has all of them compiles them into its code; one that does
/// not (a value moved in a way the probe did not show) reads its whole table.
#[derive(Debug)]
pub struct SharedNumbers {
    probe: Vec<f64>,
    shared: std::sync::OnceLock<Vec<Option<f64>>>,
}

impl SharedNumbers {
    /// The numbers shared with `probe`, the table of the structure with its varied values
    /// moved.
    pub fn new(probe: Vec<f64>) -> Self {
        Self {
            probe,
            shared: std::sync::OnceLock::new(),
        }
    }

    /// What a case with table `consts` has in its code: each shared number (`None`: read
    /// from the table).
    fn in_code(&self, consts: &[f64]) -> Vec<Option<f64>> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        let shared = self.shared.get_or_init(|| {
            if consts.len() != self.probe.len() {
                return vec![None; consts.len()];
            }
            consts
                .iter()
                .zip(&self.probe)
                .map(|(&c, &p)| same(c, p).then_some(c))
                .collect()
        });
        let has_them = shared.len() == consts.len()
            && shared
                .iter()
                .zip(consts)
                .all(|(s, &c)| s.is_none_or(|s| same(s, c)));
        if has_them {
            shared.clone()
        } else {
            vec![None; consts.len()]
        }
    }
}

/// What acceleration did for a model, as `summary.json`'s `accelerate` shows it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Where the code came from: compiled now, or found in this process's or the disk's cache.
    pub source: Source,
    /// Seconds spent lowering, compiling (or finding) and mapping the code.
    pub compile_s: f64,
    /// Compiled functions: the evaluations the model's runs ask for, and its RK4 step.
    pub functions: usize,
    /// Whether a fixed-step RK4 run takes its whole step compiled (every block compiled,
    /// [`crate::model::Model::rk4_steps`]).
    pub rk4_step: bool,
    /// Bytes of machine code.
    pub code_bytes: usize,
    /// Blocks evaluated as compiled arithmetic.
    pub inlined_blocks: usize,
    /// Blocks still called through the engine.
    pub called_blocks: usize,
    /// Why the code was not written to the disk cache, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cache_note: Option<String>,
}

/// A model's compiled evaluations and the numbers they read.
#[derive(Debug)]
pub(crate) struct Compiled {
    code: Arc<Code>,
    consts: Vec<f64>,
    /// The function of the RK4 step, when one was compiled.
    rk4_step: Option<usize>,
    /// The formulas the code holds once ([`outline`]), which it calls.
    outlined: Vec<runtime::OutlinedEntry>,
}

/// An RK4 step to compile with a model's programs ([`codegen::compile_rk4_step`]).
#[derive(Debug, Clone)]
pub(crate) struct Rk4Step {
    /// The program of the step's first stage, when the derivatives at its start are not
    /// given (after a discrete update).
    pub first: Option<usize>,
    /// The program of a solver stage.
    pub stage: usize,
    /// The program of the outputs at the step's end.
    pub outputs: usize,
    /// The program of the next step's first stage, with the latches of the discrete update
    /// before it ([`codegen::StepPrograms::next`]).
    pub next: Option<(usize, Vec<program::Latch>)>,
    /// The model's continuous states.
    pub n_states: usize,
    /// The model's discrete states.
    pub n_discrete: usize,
    /// Whether the step calls the stage ([`codegen::StepPrograms::call_stages`]).
    pub call_stages: bool,
}

impl Compiled {
    /// Compiles `programs`, and after them `rk4_step` when given and it compiles (or finds
    /// their code in a cache); `consts` is the table they read. `blocks` counts the blocks
    /// inlined and called, for the report.
    pub fn new(
        programs: &[Program],
        rk4_step: Option<&Rk4Step>,
        consts: Vec<f64>,
        constants: &Constants,
        blocks: (usize, usize),
    ) -> Result<(Compiled, Report), String> {
        let started = Instant::now();
        let isa = codegen::host_isa()?;
        let mut context = std::borrow::Cow::Borrowed(generator_context(isa));
        if let Some(step) = rk4_step {
            context.to_mut().push_str(&format!("{step:?}\n"));
        }
        let in_code: Vec<Option<f64>> = match constants {
            Constants::InCode => consts.iter().copied().map(Some).collect(),
            Constants::Table(None) => vec![None; consts.len()],
            Constants::Table(Some(shared)) => shared.in_code(&consts),
        };
        let (code, source, cache_note) =
            cache::find_or_compile(programs, &context, &in_code, || {
                let outlines = outline::Outlines::find(programs, &in_code, outline::MIN_OPS);
                let mut bodies: Vec<Vec<u8>> = programs
                    .iter()
                    .map(|p| codegen::compile(p, &in_code, &outlines, isa))
                    .collect::<Result<_, _>>()?;
                if let Some(step) = rk4_step {
                    let parts = codegen::StepPrograms {
                        first: step.first.map(|i| &programs[i]),
                        stage: &programs[step.stage],
                        outputs: &programs[step.outputs],
                        next: step
                            .next
                            .as_ref()
                            .map(|(i, latches)| (&programs[*i], &latches[..])),
                        n_states: step.n_states,
                        n_discrete: step.n_discrete,
                        call_stages: step.call_stages,
                    };
                    // a step that cannot be compiled leaves the evaluations, which every
                    // solver runs on: its place stays empty
                    bodies.push(
                        codegen::compile_rk4_step(parts, &in_code, &outlines, isa)
                            .unwrap_or_default(),
                    );
                }
                for k in 0..outlines.functions().len() {
                    bodies.push(codegen::compile_outlined(&outlines, k, &in_code, isa)?);
                }
                Ok(bodies)
            })?;
        // the programs', the RK4 step's place (when asked for), the outlined formulas'
        let step_place = rk4_step.map(|_| programs.len());
        let rk4_step = step_place.filter(|&i| !code.is_empty_function(i));
        let first_outlined = programs.len() + usize::from(step_place.is_some());
        // SAFETY: the functions after the step's place are the outlined formulas.
        let outlined = (first_outlined..code.functions())
            .map(|i| unsafe { code.outlined_entry(i) })
            .collect();
        let functions = (0..code.functions())
            .filter(|&i| !code.is_empty_function(i))
            .count();
        let report = Report {
            source,
            compile_s: started.elapsed().as_secs_f64(),
            functions,
            rk4_step: rk4_step.is_some(),
            code_bytes: code.len(),
            inlined_blocks: blocks.0,
            called_blocks: blocks.1,
            cache_note,
        };
        Ok((
            Compiled {
                code,
                consts,
                rk4_step,
                outlined,
            },
            report,
        ))
    }

    /// The entry point of function `i`.
    ///
    /// # Safety
    /// Calling it needs what [`Compiled::run`] needs.
    pub unsafe fn entry(&self, i: usize) -> Entry {
        // SAFETY: as the caller promises.
        unsafe { self.code.entry(i) }
    }

    /// Whether it has an RK4 step ([`Compiled::run_rk4_step`]).
    pub fn has_rk4_step(&self) -> bool {
        self.rk4_step.is_some()
    }

    /// Runs the compiled RK4 step on `frame` and `step` (the frame's `consts` it sets): what
    /// it returned ([`codegen::compile_rk4_step`]), `None` when there is none.
    ///
    /// # Safety
    /// As [`Compiled::run`], and `step`'s buffers hold the model's states.
    pub unsafe fn run_rk4_step(&self, frame: &mut Frame, step: &runtime::StepFrame) -> Option<u32> {
        let i = self.rk4_step?;
        frame.consts = self.consts.as_ptr();
        frame.outlined = self.outlined.as_ptr();
        // SAFETY: function `i` is the step compiled from this model's programs (caller).
        let entry = unsafe { self.code.step_entry(i) };
        // SAFETY: as above; the frames are valid for the call.
        Some(unsafe { entry(frame, step) })
    }

    /// Runs compiled evaluation `i` on `frame` (whose `consts` it sets); whether it went well.
    ///
    /// # Safety
    /// The frame's buffers have the sizes of the model the programs were lowered from, and
    /// its `env` and `helpers` are what that model's helpers expect.
    pub unsafe fn run(&self, i: usize, frame: &mut Frame) -> bool {
        frame.consts = self.consts.as_ptr();
        frame.outlined = self.outlined.as_ptr();
        // SAFETY: the code was compiled from this model's programs (caller), for this machine.
        let entry: Entry = unsafe { self.code.entry(i) };
        // SAFETY: as above; the frame is valid for the call.
        unsafe { entry(frame) == 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_has_the_shared_numbers_in_its_code_only_when_its_table_has_them_all() {
        let shared = SharedNumbers::new(vec![1.0, 2.0, 3.0, -0.0]);
        // the first case fixes them: equal to the probe's, to the bit (−0 is not 0)
        let first = shared.in_code(&[1.0, 5.0, 3.0, 0.0]);
        assert_eq!(first, [Some(1.0), None, Some(3.0), None]);
        // a case with them all: the same numbers in its code, whatever its others
        assert_eq!(shared.in_code(&[1.0, 7.0, 3.0, 9.0]), first);
        // one that differs in a shared number, or in its size, reads its whole table
        assert_eq!(shared.in_code(&[1.0, 5.0, 4.0, 0.0]), [None; 4]);
        assert_eq!(shared.in_code(&[1.0, 5.0, 3.0]), [None; 3]);
    }
}
