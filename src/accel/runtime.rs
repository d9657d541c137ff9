//! What compiled code runs with: the frame it reads its buffers from, the helpers it calls, and
//! the executable memory it lives in.

use std::ffi::c_void;

use crate::expr::{Binary, Unary};

/// The arguments of one compiled evaluation (read by the code at fixed offsets).
#[repr(C)]
#[derive(Debug)]
pub struct Frame {
    /// The signal buffer.
    pub signals: *mut f64,
    /// The continuous states.
    pub x: *const f64,
    /// The discrete states.
    pub xd: *const f64,
    /// The derivatives (null when the evaluation computes none).
    pub dx: *mut f64,
    /// The model's table of numbers.
    pub consts: *const f64,
    /// The stage time (s).
    pub t: f64,
    /// The start of the current solver step (s).
    pub t_step: f64,
    /// What the engine's helpers need (the model, its buffers), passed back to them.
    pub env: *mut c_void,
    /// The functions the code calls.
    pub helpers: *const Helpers,
    /// The model's formulas that its code holds once ([`super::outline`]), which it calls.
    pub outlined: *const OutlinedEntry,
}

/// What compiled RK4 steps read besides their [`Frame`], whose `x` is the state at the first
/// step's start (and then at the end of each step), `dx` the derivatives there (and then at
/// each end, or after the next update) and `t` its time ([`super::codegen::compile_rk4_step`]).
/// The first step is of `h`, to `t_next`; each after it of `dt`, to the grid point `t0 +
/// k·dt` after the one before.
#[repr(C)]
#[derive(Debug)]
pub struct StepFrame {
    /// The first step (s).
    pub h: f64,
    /// The time at its end, where the outputs are evaluated (s).
    pub t_next: f64,
    /// The compiled solver stage the step calls, when it does not hold the stages inline.
    pub stage: Option<Entry>,
    /// A solver stage's states and derivatives, when the step calls it (twice the states).
    pub work: *mut f64,
    /// The most steps to take (at least one).
    pub steps: u64,
    /// The grid's start (s).
    pub t0: f64,
    /// The step after the first (s).
    pub dt: f64,
    /// The index `k` of the grid point the first step ends on (the second ends on `k + 1`).
    pub end_index: u64,
    /// Where the code counts the steps it completed (each fine, its row recorded).
    pub done: *mut u64,
    /// Set (non-zero) when the run is to stop: the code reads it every 256 steps and takes no
    /// step after.
    pub interrupt: *const u8,
    /// Where the time at the end of each step that went well goes: after the `i`-th step
    /// (from 0) of a call, `times[i]` is that time. It has room for a time per step the call
    /// may take.
    pub times: *mut f64,
    /// The recorders that take a row after each step that went well.
    pub sinks: *const Sink,
    /// How many.
    pub n_sinks: u64,
}

/// A recorder's free rows, which compiled steps fill: after the `i`-th step (from 0) of a
/// call, `data[i·columns + c]` is signal `indices[c]` at the step's end. Its buffer has room
/// for a row per step the call may take.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Sink {
    /// The first free row.
    pub data: *mut f64,
    /// The signals a row holds (indices into the signal buffer).
    pub indices: *const usize,
    /// How many.
    pub columns: u64,
}

/// A helper that evaluates item `index` (a task, a block's derivatives) through the engine:
/// 0 when it went well and what it wrote is finite, else 1.
pub type EngineCall = unsafe extern "C" fn(env: *mut c_void, index: u64) -> u32;

/// The functions compiled code calls, by pointer (so that the code holds no address).
#[repr(C)]
#[derive(Debug)]
pub struct Helpers {
    /// A task of the plan.
    pub task: EngineCall,
    /// A block's derivatives.
    pub derivatives: EngineCall,
    /// [`Unary::apply`] of each function, in the order of `Unary::ALL`.
    pub unary: [extern "C" fn(f64) -> f64; Unary::ALL.len()],
    /// [`Binary::apply`] of each operation, in the order of `Binary::ALL`.
    pub binary: [extern "C" fn(f64, f64) -> f64; Binary::ALL.len()],
    /// [`SIN_COS`]: both from one call, where a formula needs both of one value.
    pub sin_cos: SinCos,
}

/// Writes `x.sin()` to `sin` and `x.cos()` to `cos`.
pub type SinCos = unsafe extern "C" fn(x: f64, sin: *mut f64, cos: *mut f64);

/// Rust's `f64::sin_cos`, which is the C library's `sincos` where it has one (GNU's: called
/// directly), the same bits as `sin` and `cos` (the registry's contract test and this
/// module's test compare them).
#[cfg(target_env = "gnu")]
pub const SIN_COS: SinCos = c_math::sincos;

/// Rust's `f64::sin_cos`, as a C function.
#[cfg(not(target_env = "gnu"))]
pub const SIN_COS: SinCos = {
    /// # Safety
    /// `sin` and `cos` point to writable values.
    unsafe extern "C" fn sin_cos(x: f64, sin: *mut f64, cos: *mut f64) {
        let (s, c) = x.sin_cos();
        // SAFETY: as the caller promises.
        unsafe {
            *sin = s;
            *cos = c;
        }
    }
    sin_cos
};

/// The C library's functions that Rust's `f64` methods call (on every target blocksim
/// builds for, `f64::sin` is a call of the C `sin`, and so on): the code calls them directly.
mod c_math {
    unsafe extern "C" {
        pub safe fn sin(x: f64) -> f64;
        pub safe fn cos(x: f64) -> f64;
        pub safe fn tan(x: f64) -> f64;
        pub safe fn asin(x: f64) -> f64;
        pub safe fn acos(x: f64) -> f64;
        pub safe fn atan(x: f64) -> f64;
        pub safe fn sinh(x: f64) -> f64;
        pub safe fn cosh(x: f64) -> f64;
        pub safe fn tanh(x: f64) -> f64;
        pub safe fn exp(x: f64) -> f64;
        pub safe fn log(x: f64) -> f64;
        pub safe fn log10(x: f64) -> f64;
        pub safe fn fmod(a: f64, b: f64) -> f64;
        pub safe fn atan2(a: f64, b: f64) -> f64;
        pub safe fn hypot(a: f64, b: f64) -> f64;
        #[cfg(target_env = "gnu")]
        pub fn sincos(x: f64, sin: *mut f64, cos: *mut f64);
    }
}

/// An `extern "C"` function of `Unary::$variant`, calling the same Rust code the interpreter
/// runs.
macro_rules! unary {
    ($variant:ident) => {{
        extern "C" fn helper(x: f64) -> f64 {
            Unary::$variant.apply(x)
        }
        helper as extern "C" fn(f64) -> f64
    }};
}

/// An `extern "C"` function of `Binary::$variant`.
macro_rules! binary {
    ($variant:ident) => {{
        extern "C" fn helper(a: f64, b: f64) -> f64 {
            Binary::$variant.apply(a, b)
        }
        helper as extern "C" fn(f64, f64) -> f64
    }};
}

/// The expressions' functions, in the order of `Unary::ALL`.
pub const UNARY: [extern "C" fn(f64) -> f64; Unary::ALL.len()] = [
    c_math::sin,
    c_math::cos,
    c_math::tan,
    c_math::asin,
    c_math::acos,
    c_math::atan,
    c_math::sinh,
    c_math::cosh,
    c_math::tanh,
    c_math::exp,
    c_math::log,
    c_math::log10,
    unary!(Sqrt),
    unary!(Abs),
    unary!(Sign),
    unary!(Floor),
    unary!(Ceil),
    unary!(Round),
    unary!(Deg),
    unary!(Rad),
    unary!(Neg),
];

/// The expressions' operations, in the order of `Binary::ALL`.
pub const BINARY: [extern "C" fn(f64, f64) -> f64; Binary::ALL.len()] = [
    binary!(Add),
    binary!(Sub),
    binary!(Mul),
    binary!(Div),
    c_math::fmod,
    binary!(Pow),
    binary!(Eq),
    binary!(Ne),
    binary!(Gt),
    binary!(Lt),
    binary!(Ge),
    binary!(Le),
    binary!(And),
    binary!(Or),
    c_math::atan2,
    c_math::hypot,
    binary!(Min),
    binary!(Max),
];

/// A compiled evaluation's entry point.
pub type Entry = unsafe extern "C" fn(frame: *const Frame) -> u32;

/// Compiled RK4 steps: 0 when they went well, else the code of the step that failed
/// ([`super::codegen::compile_rk4_step`]).
pub type StepEntry = unsafe extern "C" fn(frame: *const Frame, step: *const StepFrame) -> u32;

/// The entry point of a formula the code holds once, whose signature is the formula's own
/// ([`super::codegen::compile_outlined`]): only compiled code calls it.
#[repr(transparent)]
#[derive(Debug, Clone, Copy)]
pub struct OutlinedEntry(*const u8);

// SAFETY: it points into a read-only executable mapping (`Code`), which whoever holds it keeps.
unsafe impl Send for OutlinedEntry {}
// SAFETY: as for Send.
unsafe impl Sync for OutlinedEntry {}

/// Machine code mapped executable: the functions of one model, back to back.
#[derive(Debug)]
pub struct Code {
    map: memmap2::Mmap,
    starts: Vec<usize>,
    lens: Vec<usize>,
}

// SAFETY: the mapping is read-only and executable once made; nothing writes it.
unsafe impl Send for Code {}
// SAFETY: as for Send.
unsafe impl Sync for Code {}

impl Code {
    /// Maps the functions `bodies` executable, each at a 16-byte boundary.
    pub fn map(bodies: &[Vec<u8>]) -> std::io::Result<Code> {
        let mut starts = Vec::with_capacity(bodies.len());
        let mut len = 0;
        for body in bodies {
            starts.push(len);
            len = (len + body.len()).next_multiple_of(16);
        }
        let mut map = memmap2::MmapMut::map_anon(len.max(16))?;
        for (body, &start) in bodies.iter().zip(&starts) {
            map[start..start + body.len()].copy_from_slice(body);
        }
        Ok(Code {
            map: map.make_exec()?,
            starts,
            lens: bodies.iter().map(Vec::len).collect(),
        })
    }

    /// The entry point of function `i`.
    ///
    /// # Safety
    /// The bytes mapped are functions Cranelift compiled from a [`super::program::Program`]
    /// for this machine ([`super::codegen::compile`]).
    pub unsafe fn entry(&self, i: usize) -> Entry {
        // SAFETY: the start lies in the mapping, which holds the function's machine code.
        unsafe { std::mem::transmute::<*const u8, Entry>(self.map.as_ptr().add(self.starts[i])) }
    }

    /// The entry point of function `i`, a compiled RK4 step.
    ///
    /// # Safety
    /// As [`Code::entry`], and function `i` is the one
    /// [`super::codegen::compile_rk4_step`] compiled.
    pub unsafe fn step_entry(&self, i: usize) -> StepEntry {
        // SAFETY: as in `entry`.
        unsafe {
            std::mem::transmute::<*const u8, StepEntry>(self.map.as_ptr().add(self.starts[i]))
        }
    }

    /// The entry point of function `i`, a formula held once.
    ///
    /// # Safety
    /// As [`Code::entry`], and function `i` is the one
    /// [`super::codegen::compile_outlined`] compiled.
    pub unsafe fn outlined_entry(&self, i: usize) -> OutlinedEntry {
        // SAFETY: the start lies in the mapping, which holds the function's machine code.
        OutlinedEntry(unsafe { self.map.as_ptr().add(self.starts[i]) })
    }

    /// How many functions it holds (with those of no bytes, [`Code::is_empty_function`]).
    pub fn functions(&self) -> usize {
        self.starts.len()
    }

    /// Whether function `i` has no bytes (a place kept for a function that did not compile).
    pub fn is_empty_function(&self, i: usize) -> bool {
        self.lens[i] == 0
    }

    /// Bytes of machine code.
    pub fn len(&self) -> usize {
        self.map.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_helper_is_its_variant() {
        let mut x = 0.7318_f64;
        let samples = (0..2000).map(|_| {
            // a spread of magnitudes and signs, and every special value
            x = (x * 3.9 * (1.0 - x)).abs().fract();
            (x - 0.5) * 10f64.powf(6.0 * x - 3.0)
        });
        let special = [
            -2.5,
            -0.0,
            0.0,
            0.3,
            7.0,
            1e300,
            -1e-310,
            f64::INFINITY,
            f64::NAN,
        ];
        for x in samples.chain(special) {
            for (f, &kind) in UNARY.iter().zip(&Unary::ALL) {
                assert_eq!(f(x).to_bits(), kind.apply(x).to_bits(), "{kind:?}({x})");
            }
            let mut both = [0.0; 2];
            // SAFETY: two values to write.
            unsafe { SIN_COS(x, both.as_mut_ptr(), both.as_mut_ptr().add(1)) };
            let apart = [Unary::Sin.apply(x), Unary::Cos.apply(x)];
            assert_eq!(
                both.map(f64::to_bits),
                apart.map(f64::to_bits),
                "sin_cos({x})"
            );
            for (f, &kind) in BINARY.iter().zip(&Binary::ALL) {
                for (a, b) in [(x, 1.5), (-1.5, x)] {
                    let (got, want) = (f(a, b), kind.apply(a, b));
                    assert_eq!(got.to_bits(), want.to_bits(), "{kind:?}({a}, {b})");
                }
            }
        }
    }
}
