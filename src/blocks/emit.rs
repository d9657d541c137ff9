//! Blocks that write their outputs as arithmetic: what an accelerated model compiles in place
//! of a call ([`crate::blocks::Block::emit`], the analogue of a Simulink block's TLC file).
//!
//! A block describes its outputs as operations on numbers through an [`Emitter`]: constants,
//! its inputs, the expressions' operators and functions, and a choice. The accelerated model's
//! emitter records them as a program to compile; [`Evaluate`] computes them at once, which is
//! how the registry's contract test checks, bit for bit, that a block emits what its
//! [`crate::blocks::Block::outputs`] computes.

pub use crate::expr::{Binary, Unary};

/// A number in an emitted computation (a handle the emitter gave out).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Num(pub usize);

/// What a block emits its arithmetic into.
pub trait Emitter {
    /// A constant (a parameter's number).
    fn constant(&mut self, value: f64) -> Num;
    /// The stage time (s).
    fn time(&mut self) -> Num;
    /// `op(a, b)`, exactly as [`Binary::apply`].
    fn binary(&mut self, op: Binary, a: Num, b: Num) -> Num;
    /// `f(a)`, exactly as [`Unary::apply`].
    fn unary(&mut self, f: Unary, a: Num) -> Num;
    /// `a` where `condition` is not 0 (NaN included), else `b`.
    fn select(&mut self, condition: Num, a: Num, b: Num) -> Num;
}

/// The emitter that computes: each number is its value.
#[derive(Debug, Clone, Default)]
pub struct Evaluate {
    values: Vec<f64>,
    t: f64,
}

impl Evaluate {
    /// An evaluation at time `t` with the given inputs; returns it and their handles.
    pub fn new(t: f64, inputs: &[f64]) -> (Self, Vec<Num>) {
        let handles = (0..inputs.len()).map(Num).collect();
        (
            Self {
                values: inputs.to_vec(),
                t,
            },
            handles,
        )
    }

    /// The value of `n`.
    pub fn value(&self, n: Num) -> f64 {
        self.values[n.0]
    }

    fn push(&mut self, v: f64) -> Num {
        self.values.push(v);
        Num(self.values.len() - 1)
    }
}

impl Emitter for Evaluate {
    fn constant(&mut self, value: f64) -> Num {
        self.push(value)
    }

    fn time(&mut self) -> Num {
        self.push(self.t)
    }

    fn binary(&mut self, op: Binary, a: Num, b: Num) -> Num {
        self.push(op.apply(self.value(a), self.value(b)))
    }

    fn unary(&mut self, f: Unary, a: Num) -> Num {
        self.push(f.apply(self.value(a)))
    }

    fn select(&mut self, condition: Num, a: Num, b: Num) -> Num {
        let v = if self.value(condition) != 0.0 {
            self.value(a)
        } else {
            self.value(b)
        };
        self.push(v)
    }
}
