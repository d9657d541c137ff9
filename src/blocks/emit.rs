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
    /// The start of the current solver step (s): what piecewise sources choose their piece
    /// from (the left-limit rule, [`crate::blocks::Context::t_step`]).
    fn step_time(&mut self) -> Num;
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
    t_step: f64,
}

impl Evaluate {
    /// An evaluation at stage time `t` of the step that starts at `t_step`, with the given
    /// inputs; returns it and their handles.
    pub fn new(t: f64, t_step: f64, inputs: &[f64]) -> (Self, Vec<Num>) {
        let handles = (0..inputs.len()).map(Num).collect();
        (
            Self {
                values: inputs.to_vec(),
                t,
                t_step,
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

    fn step_time(&mut self) -> Num {
        self.push(self.t_step)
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

/// Shorthands for the arithmetic blocks emit, each exactly the Rust operation it names.
impl dyn Emitter + '_ {
    /// `a + b`.
    pub fn add(&mut self, a: Num, b: Num) -> Num {
        self.binary(Binary::Add, a, b)
    }

    /// `a − b`.
    pub fn sub(&mut self, a: Num, b: Num) -> Num {
        self.binary(Binary::Sub, a, b)
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Num, b: Num) -> Num {
        self.binary(Binary::Mul, a, b)
    }

    /// `a / b`.
    pub fn div(&mut self, a: Num, b: Num) -> Num {
        self.binary(Binary::Div, a, b)
    }

    /// `x.clamp(low, high)` (Rust's: below `low` it is `low`, then above `high` it is `high`;
    /// NaN stays NaN).
    pub fn clamp(&mut self, x: Num, low: f64, high: f64) -> Num {
        let low = self.constant(low);
        let below = self.binary(Binary::Lt, x, low);
        let x = self.select(below, low, x);
        let high = self.constant(high);
        let above = self.binary(Binary::Gt, x, high);
        self.select(above, high, x)
    }

    /// The polynomial `coeffs` (highest power first) at `x` by Horner's rule, from 0 as
    /// [`crate::expr::horner`].
    pub fn horner(&mut self, coeffs: &[f64], x: Num) -> Num {
        let zero = self.constant(0.0);
        coeffs.iter().fold(zero, |acc, &c| {
            let scaled = self.mul(acc, x);
            let c = self.constant(c);
            self.add(scaled, c)
        })
    }
}
