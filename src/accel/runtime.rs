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
}

/// One `extern "C"` function per variant of `Unary`, calling the same Rust code the
/// interpreter runs.
macro_rules! unary_table {
    ($($variant:ident),+ $(,)?) => {
        [$({
            extern "C" fn helper(x: f64) -> f64 {
                Unary::$variant.apply(x)
            }
            helper as extern "C" fn(f64) -> f64
        }),+]
    };
}

/// One `extern "C"` function per variant of `Binary`.
macro_rules! binary_table {
    ($($variant:ident),+ $(,)?) => {
        [$({
            extern "C" fn helper(a: f64, b: f64) -> f64 {
                Binary::$variant.apply(a, b)
            }
            helper as extern "C" fn(f64, f64) -> f64
        }),+]
    };
}

/// The expressions' functions, in the order of `Unary::ALL`.
pub const UNARY: [extern "C" fn(f64) -> f64; Unary::ALL.len()] = unary_table!(
    Sin, Cos, Tan, Asin, Acos, Atan, Sinh, Cosh, Tanh, Exp, Ln, Log10, Sqrt, Abs, Sign, Floor,
    Ceil, Round, Deg, Rad, Neg
);

/// The expressions' operations, in the order of `Binary::ALL`.
pub const BINARY: [extern "C" fn(f64, f64) -> f64; Binary::ALL.len()] = binary_table!(
    Add, Sub, Mul, Div, Rem, Pow, Eq, Ne, Gt, Lt, Ge, Le, And, Or, Atan2, Hypot, Min, Max
);

/// A compiled evaluation's entry point.
pub type Entry = unsafe extern "C" fn(frame: *const Frame) -> u32;

/// Machine code mapped executable: the functions of one model, back to back.
#[derive(Debug)]
pub struct Code {
    map: memmap2::Mmap,
    starts: Vec<usize>,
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
        for x in [-2.5, -0.0, 0.3, 7.0] {
            for (f, &kind) in UNARY.iter().zip(&Unary::ALL) {
                assert_eq!(f(x).to_bits(), kind.apply(x).to_bits(), "{kind:?}({x})");
            }
            for (f, &kind) in BINARY.iter().zip(&Binary::ALL) {
                assert_eq!(
                    f(x, 1.5).to_bits(),
                    kind.apply(x, 1.5).to_bits(),
                    "{kind:?}"
                );
            }
        }
    }
}
