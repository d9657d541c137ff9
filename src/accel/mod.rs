//! The accelerated mode: a model's evaluations compiled to machine code.
//!
//! `solver: {accelerate: true}` or `--accelerate` asks for it. The model lowers each of its
//! evaluation plans into a straight-line `program::Program` (the sums, gains, routing,
//! constants, memories, plain integrators and the blocks that emit their arithmetic
//! ([`crate::blocks::emit`]) as operations; every other block called through the engine), and
//! Cranelift compiles the programs (`codegen`) into one
//! piece of executable memory (`runtime::Code`). The compiled evaluation replaces the
//! interpreter's fast path inside [`crate::model::Model`], so every solver, the Jacobian's
//! finite differences and the event location run on it unchanged. When it fails (a block's
//! fault, a non-finite value), the model's reference evaluation runs as it does interpreted,
//! and names the block, signal and time.
//!
//! It computes the same operations in the same order as the interpreter, on the same library
//! functions, so its results are the same bits (`tests/accelerate.rs` runs every diagram both
//! ways). Compiled code is cached by the programs' structure (`cache`): the numbers from
//! parameters are a table read at run time, so a sweep compiles once, and the next run of the
//! same model compiles nothing.

pub(crate) mod cache;
pub(crate) mod codegen;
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
const GENERATOR_SOURCES: [&str; 5] = [
    include_str!("codegen.rs"),
    include_str!("runtime.rs"),
    include_str!("program.rs"),
    include_str!("../expr.rs"),
    include_str!("../model/accelerated.rs"),
];

/// A hash of [`GENERATOR_SOURCES`].
fn generator_hash() -> u64 {
    cache::hash64(&GENERATOR_SOURCES, 0)
}

/// Where compiled code reads the numbers that come from parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constants {
    /// In the code itself (a single run: the fastest code; the numbers are part of the cache
    /// key).
    InCode,
    /// From a table given at run time (a sweep's cases: one compiled model serves every case
    /// of a structure, whatever its values).
    Table,
}

/// What acceleration did for a model, as `summary.json`'s `accelerate` shows it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Where the code came from: compiled now, or found in this process's or the disk's cache.
    pub source: Source,
    /// Seconds spent lowering, compiling (or finding) and mapping the code.
    pub compile_s: f64,
    /// Compiled evaluations (one per plan, with and without derivatives).
    pub functions: usize,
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
}

impl Compiled {
    /// Compiles `programs` (or finds their code in a cache); `consts` is the table they read.
    /// `blocks` counts the blocks inlined and called, for the report.
    pub fn new(
        programs: &[Program],
        consts: Vec<f64>,
        constants: Constants,
        blocks: (usize, usize),
    ) -> Result<(Compiled, Report), String> {
        let started = Instant::now();
        let isa = codegen::host_isa()?;
        let mut context = format!(
            "blocksim {} code generator {:016x} for {}\n",
            env!("CARGO_PKG_VERSION"),
            generator_hash(),
            codegen::target_key(isa)
        );
        let in_code = (constants == Constants::InCode).then_some(&consts[..]);
        if let Some(values) = in_code {
            let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
            context.push_str(&format!("constants in code {bits:x?}\n"));
        }
        let (code, source, cache_note) = cache::find_or_compile(programs, &context, || {
            programs
                .iter()
                .map(|p| codegen::compile(p, in_code, isa))
                .collect()
        })?;
        let report = Report {
            source,
            compile_s: started.elapsed().as_secs_f64(),
            functions: programs.len(),
            code_bytes: code.len(),
            inlined_blocks: blocks.0,
            called_blocks: blocks.1,
            cache_note,
        };
        Ok((Compiled { code, consts }, report))
    }

    /// Runs compiled evaluation `i` on `frame` (whose `consts` it sets); whether it went well.
    ///
    /// # Safety
    /// The frame's buffers have the sizes of the model the programs were lowered from, and
    /// its `env` and `helpers` are what that model's helpers expect.
    pub unsafe fn run(&self, i: usize, frame: &mut Frame) -> bool {
        frame.consts = self.consts.as_ptr();
        // SAFETY: the code was compiled from this model's programs (caller), for this machine.
        let entry: Entry = unsafe { self.code.entry(i) };
        // SAFETY: as above; the frame is valid for the call.
        unsafe { entry(frame) == 0 }
    }
}
