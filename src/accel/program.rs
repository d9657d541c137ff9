//! The straight-line program one evaluation of a model runs, as the code generator reads it.
//!
//! The model lowers each of its evaluation plans ([`crate::model`]) into a [`Program`]: the
//! inline kernels, the plain integrators and the blocks that emit their arithmetic (`expr`,
//! the fuzzy controller) as operations on buffer indices, every other block as a call into
//! the engine. Numbers that come from parameters are not part of the program: they are slots
//! of a table the model supplies, which a single run writes into the code and a sweep reads at
//! run time, so that the cases of a sweep, which differ only in values, share one compiled
//! program.
//!
//! # Which values are checked
//!
//! The interpreter scans the whole signal buffer for a non-finite value after each evaluation.
//! The program checks fewer: a value is not checked when one of its readers carries a
//! non-finite value on into a value that is itself checked or carried on ([`Program::checked`]).
//! Adding, subtracting, multiplying, scaling and copying carry it (`inf · 0` and `inf − inf`
//! are NaN); a division carries its dividend, not its divisor (`1/inf = 0`); in an emitted
//! formula, so do the functions that are not finite where their argument is not (`sin`,
//! `sqrt`, `ln`, `floor`, … but not `exp`, `atan`, `tanh` or `sign`, and no choice or
//! comparison), from a signal it reads to an output or a derivative; `min`, `max` and the blocks
//! called are not trusted to (what a called block writes is checked after the call, like any
//! other value). The derivatives are all checked. So a non-finite value anywhere still makes the
//! evaluation fail, and the model's reference evaluation then names it.

use std::fmt::Write as _;

use crate::blocks::FoldOp;
use crate::blocks::emit::{Binary, Unary};

/// One step of a formula a block emitted ([`crate::blocks::emit`]): each makes a value,
/// numbered in order; the operands are earlier values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FormulaOp {
    /// A number of the table.
    Const(usize),
    /// A signal of the buffer.
    Signal(usize),
    /// A continuous state.
    State(usize),
    /// The stage time.
    Time,
    /// The start of the current solver step.
    StepTime,
    /// An operator or function of two values.
    Binary(Binary, usize, usize),
    /// A function of one value.
    Unary(Unary, usize),
    /// The second value where the first is not 0, else the third.
    Select(usize, usize, usize),
}

/// A discrete update that copies signals into discrete states (a `memory`'s):
/// `xd[to + k] = signals[from + k]` for `k < len`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Latch {
    /// The first signal.
    pub from: usize,
    /// The first discrete state.
    pub to: usize,
    /// How many.
    pub len: usize,
}

/// One instruction of a program. Indices are into the signal buffer unless named otherwise.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Instr {
    /// `signals[out] = fold(consts[init], terms)`.
    Fold {
        init: usize,
        terms: Vec<(FoldOp, usize)>,
        out: usize,
    },
    /// `signals[to + k] = consts[gain] · signals[from + k]`.
    Scale {
        gain: usize,
        from: usize,
        to: usize,
        len: usize,
    },
    /// `signals[to + k] = signals[from + k]`.
    Copy { from: usize, to: usize, len: usize },
    /// `signals[to + k] = consts[from + k]`.
    Values { from: usize, to: usize, len: usize },
    /// `signals[to + k] = xd[from + k]`.
    Discrete { from: usize, to: usize, len: usize },
    /// `signals[to + k] = x[from + k]`.
    State { from: usize, to: usize, len: usize },
    /// A block's emitted arithmetic: `signals[i] = value v` for each `(i, v)` of `outputs`,
    /// `dx[i] = value v` for each of `derivatives`; a non-finite derivative fails, and so does
    /// a non-finite output that is checked.
    Formula {
        ops: Vec<FormulaOp>,
        outputs: Vec<(usize, usize)>,
        derivatives: Vec<(usize, usize)>,
    },
    /// Task `task` of the plan, through the engine, which writes the ranges `(start, len)`.
    Call {
        task: usize,
        writes: Vec<(usize, usize)>,
    },
    /// Block `block`'s derivatives, through the engine (which checks them).
    CallDerivatives { block: usize },
}

impl FormulaOp {
    /// The values it reads whose non-finite value makes its own non-finite (see the module
    /// docs).
    fn carried(&self) -> impl Iterator<Item = usize> {
        let (list, n) = match *self {
            FormulaOp::Binary(Binary::Add | Binary::Sub | Binary::Mul | Binary::Hypot, a, b) => {
                ([a, b], 2)
            }
            FormulaOp::Binary(Binary::Div | Binary::Rem, a, _) => ([a, 0], 1),
            FormulaOp::Unary(f, a) if unary_carries(f) => ([a, 0], 1),
            _ => ([0; 2], 0),
        };
        list.into_iter().take(n)
    }

    /// The values it reads.
    fn operands(&self) -> impl Iterator<Item = usize> {
        let (list, n) = match *self {
            FormulaOp::Binary(_, a, b) => ([a, b, 0], 2),
            FormulaOp::Unary(_, a) => ([a, 0, 0], 1),
            FormulaOp::Select(c, a, b) => ([c, a, b], 3),
            _ => ([0; 3], 0),
        };
        list.into_iter().take(n)
    }

    /// The same operation on the values `new[i]` in place of `i`.
    fn renumbered(self, new: &[usize]) -> Self {
        match self {
            FormulaOp::Binary(op, a, b) => FormulaOp::Binary(op, new[a], new[b]),
            FormulaOp::Unary(f, a) => FormulaOp::Unary(f, new[a]),
            FormulaOp::Select(c, a, b) => FormulaOp::Select(new[c], new[a], new[b]),
            other => other,
        }
    }
}

impl Instr {
    /// The same instruction reading the numbers it read from place `from` of the table on
    /// from place `to` on (a block's forms kept from one case of a sweep for another).
    pub fn with_numbers_at(&self, from: usize, to: usize) -> Instr {
        let at = |i: usize| i - from + to;
        match self {
            Instr::Fold { init, terms, out } => Instr::Fold {
                init: at(*init),
                terms: terms.clone(),
                out: *out,
            },
            Instr::Scale {
                gain,
                from: f,
                to: t,
                len,
            } => Instr::Scale {
                gain: at(*gain),
                from: *f,
                to: *t,
                len: *len,
            },
            Instr::Values {
                from: f,
                to: t,
                len,
            } => Instr::Values {
                from: at(*f),
                to: *t,
                len: *len,
            },
            Instr::Formula {
                ops,
                outputs,
                derivatives,
            } => Instr::Formula {
                ops: ops
                    .iter()
                    .map(|op| match *op {
                        FormulaOp::Const(i) => FormulaOp::Const(at(i)),
                        other => other,
                    })
                    .collect(),
                outputs: outputs.clone(),
                derivatives: derivatives.clone(),
            },
            other => other.clone(),
        }
    }

    /// The formula of `ops` that sets the signals and derivatives `(index, value)` of
    /// `outputs` and `derivatives`, without the operations none of them needs (a block emits
    /// all its outputs; a task keeps those it writes).
    pub fn formula(
        ops: Vec<FormulaOp>,
        mut outputs: Vec<(usize, usize)>,
        mut derivatives: Vec<(usize, usize)>,
    ) -> Self {
        let mut needed = vec![false; ops.len()];
        for &(_, v) in outputs.iter().chain(&derivatives) {
            needed[v] = true;
        }
        for k in (0..ops.len()).rev() {
            if needed[k] {
                for operand in ops[k].operands() {
                    needed[operand] = true;
                }
            }
        }
        let mut new = vec![usize::MAX; ops.len()];
        let mut kept = Vec::with_capacity(ops.len());
        for (k, op) in ops.into_iter().enumerate() {
            if needed[k] {
                new[k] = kept.len();
                kept.push(op.renumbered(&new));
            }
        }
        for (_, v) in outputs.iter_mut().chain(&mut derivatives) {
            *v = new[*v];
        }
        Instr::Formula {
            ops: kept,
            outputs,
            derivatives,
        }
    }
}

/// Whether `f` of a non-finite value is non-finite (`exp(−∞) = 0`, `atan(∞) = π/2`,
/// `tanh(∞) = 1` and `sign(∞) = 1` are not).
fn unary_carries(f: Unary) -> bool {
    !matches!(f, Unary::Exp | Unary::Atan | Unary::Tanh | Unary::Sign)
}

/// One evaluation as straight-line code: its instructions and which signals it checks.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Program {
    /// In evaluation order.
    pub instrs: Vec<Instr>,
    /// Per signal: whether the program checks it where it writes it.
    pub checked: Vec<bool>,
    /// Whether the signals it computes are written to the buffer (else they stay in
    /// registers: [`Program::without_signal_writes`]).
    pub writes_signals: bool,
}

impl Program {
    /// The program of `instrs` over a buffer of `n_signals`, with the checks it needs; it
    /// writes every signal it computes.
    pub fn new(instrs: Vec<Instr>, n_signals: usize) -> Self {
        let checked = checks(&instrs, n_signals);
        Self {
            instrs,
            checked,
            writes_signals: true,
        }
    }

    /// The same program for an evaluation whose signals nobody reads afterwards (a solver
    /// stage's, which only its derivatives leave): it computes and checks them as before but
    /// writes none to the buffer, unless it calls the engine, which reads its inputs there.
    pub fn without_signal_writes(mut self) -> Self {
        self.writes_signals = self.calls_the_engine();
        self
    }

    /// Whether its formulas set the derivative of each of `n` states.
    pub fn sets_every_derivative(&self, n: usize) -> bool {
        let mut set = vec![false; n];
        for instr in &self.instrs {
            if let Instr::Formula { derivatives, .. } = instr {
                for &(i, _) in derivatives {
                    if let Some(s) = set.get_mut(i) {
                        *s = true;
                    }
                }
            }
        }
        set.into_iter().all(|s| s)
    }

    /// Whether it calls a block through the engine.
    pub fn calls_the_engine(&self) -> bool {
        self.instrs
            .iter()
            .any(|i| matches!(i, Instr::Call { .. } | Instr::CallDerivatives { .. }))
    }

    /// How many scalar operations the program's code holds (a call counts as one).
    pub fn scalar_ops(&self) -> usize {
        self.instrs
            .iter()
            .map(|instr| match instr {
                Instr::Fold { terms, .. } => terms.len(),
                Instr::Scale { len, .. }
                | Instr::Copy { len, .. }
                | Instr::Values { len, .. }
                | Instr::Discrete { len, .. }
                | Instr::State { len, .. } => *len,
                Instr::Formula { ops, .. } => ops.len(),
                Instr::Call { writes, .. } => 1 + writes.iter().map(|w| w.1).sum::<usize>(),
                Instr::CallDerivatives { .. } => 1,
            })
            .sum()
    }

    /// The program written out: what the cache of compiled code is keyed by.
    /// (The checks are derived from the instructions, so they are not written.)
    pub fn key(&self) -> String {
        let mut key = format!("writes signals: {}\n", self.writes_signals);
        for instr in &self.instrs {
            let _ = writeln!(key, "{instr:?}");
        }
        key
    }
}

/// Which signals a program must check where it writes them: those that no later instruction
/// carries on into a checked or carried value (see the module docs).
fn checks(instrs: &[Instr], n_signals: usize) -> Vec<bool> {
    let mut carried = vec![false; n_signals];
    let mut checked = vec![false; n_signals];
    for instr in instrs.iter().rev() {
        // what this instruction writes: checked unless carried on by a later reader
        let mut decide = |range: std::ops::Range<usize>| {
            for i in range {
                checked[i] = !carried[i];
            }
        };
        match *instr {
            Instr::Fold { out, .. } => decide(out..out + 1),
            Instr::Scale { to, len, .. }
            | Instr::Copy { to, len, .. }
            | Instr::Values { to, len, .. }
            | Instr::Discrete { to, len, .. }
            | Instr::State { to, len, .. } => decide(to..to + len),
            Instr::Call { ref writes, .. } => {
                for &(start, len) in writes {
                    decide(start..start + len);
                }
            }
            Instr::Formula { ref outputs, .. } => {
                for &(i, _) in outputs {
                    decide(i..i + 1);
                }
            }
            // checked by the engine
            Instr::CallDerivatives { .. } => {}
        }
        // what this instruction carries on: every output it writes is checked or carried on
        match *instr {
            Instr::Fold { ref terms, .. } => {
                // a term's input is carried when it enters by + − · and no min or max after it
                // can hide it (a divisor is hidden, a dividend is not)
                let mut hidden_after = false;
                for &(op, i) in terms.iter().rev() {
                    if !hidden_after && matches!(op, FoldOp::Add | FoldOp::Sub | FoldOp::Mul) {
                        carried[i] = true;
                    }
                    hidden_after |= matches!(op, FoldOp::Min | FoldOp::Max);
                }
            }
            Instr::Scale { from, len, .. } | Instr::Copy { from, len, .. } => {
                carried[from..from + len].fill(true);
            }
            // every output is checked or carried on, every derivative checked: a signal that
            // reaches one by carrying operations is carried
            Instr::Formula {
                ref ops,
                ref outputs,
                ref derivatives,
            } => {
                let mut reaches = vec![false; ops.len()];
                for &(_, v) in outputs.iter().chain(derivatives) {
                    reaches[v] = true;
                }
                for k in (0..ops.len()).rev() {
                    if reaches[k] {
                        for operand in ops[k].carried() {
                            reaches[operand] = true;
                        }
                    }
                }
                for (op, _) in ops.iter().zip(&reaches).filter(|(_, r)| **r) {
                    if let FormulaOp::Signal(i) = *op {
                        carried[i] = true;
                    }
                }
            }
            _ => {}
        }
    }
    checked
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_formula_keeps_only_what_its_targets_need() {
        use crate::blocks::emit::{Binary as B, Unary as U};
        use FormulaOp::{Signal, State};
        // 0: x0, 1: u5, 2: 2·x0 (an output), 3: u5 + x0 (unused), 4: sin(2·x0) (a derivative)
        let ops = vec![
            State(0),
            Signal(5),
            FormulaOp::Binary(B::Mul, 0, 0),
            FormulaOp::Binary(B::Add, 1, 0),
            FormulaOp::Unary(U::Sin, 2),
        ];
        let formula = Instr::formula(ops, vec![(7, 2)], vec![(3, 4)]);
        assert_eq!(
            formula,
            Instr::Formula {
                ops: vec![
                    State(0),
                    FormulaOp::Binary(B::Mul, 0, 0),
                    FormulaOp::Unary(U::Sin, 1)
                ],
                outputs: vec![(7, 1)],
                derivatives: vec![(3, 2)],
            }
        );
    }

    #[test]
    fn a_chain_of_gains_is_checked_only_where_it_leaves_the_arithmetic() {
        // x (state) → g1 → g2 → derivative; g2 also feeds a called block
        let instrs = vec![
            Instr::State {
                from: 0,
                to: 0,
                len: 1,
            },
            Instr::Scale {
                gain: 0,
                from: 0,
                to: 1,
                len: 1,
            },
            Instr::Scale {
                gain: 1,
                from: 1,
                to: 2,
                len: 1,
            },
            Instr::Formula {
                ops: vec![FormulaOp::Signal(2)],
                outputs: Vec::new(),
                derivatives: vec![(0, 0)],
            },
        ];
        assert_eq!(Program::new(instrs, 3).checked, [false, false, false]);
    }

    #[test]
    fn what_min_max_or_a_divisor_can_hide_is_checked() {
        let fold = |ops: &[FoldOp]| Instr::Fold {
            init: 0,
            terms: ops.iter().enumerate().map(|(i, &op)| (op, i)).collect(),
            out: 3,
        };
        let values = Instr::Values {
            from: 0,
            to: 0,
            len: 3,
        };
        let checked = |ops: &[FoldOp]| Program::new(vec![values.clone(), fold(ops)], 4).checked;
        use FoldOp::*;
        // the sum's output is read by nothing: checked; its inputs carried
        assert_eq!(checked(&[Add, Sub, Mul]), [false, false, false, true]);
        // a divisor hides; the dividend before it is carried
        assert_eq!(checked(&[Add, Div, Add]), [false, true, false, true]);
        // a min hides what came before it, and its own input
        assert_eq!(checked(&[Add, Min, Add]), [true, true, false, true]);
    }

    #[test]
    fn a_value_read_only_by_a_call_or_through_a_hiding_function_is_checked() {
        use crate::blocks::emit::Unary as U;
        // signals 0, 1: states; 2: a call's; 3 = 2·s1 and 4 = atan(s0) + s1, a formula's
        let formula = Instr::Formula {
            ops: vec![
                FormulaOp::Signal(0),
                FormulaOp::Signal(1),
                FormulaOp::Binary(Binary::Mul, 1, 1),
                FormulaOp::Unary(U::Atan, 0),
                FormulaOp::Binary(Binary::Add, 3, 1),
            ],
            outputs: vec![(3, 2), (4, 4)],
            derivatives: Vec::new(),
        };
        let instrs = vec![
            Instr::State {
                from: 0,
                to: 0,
                len: 2,
            },
            Instr::Call {
                task: 0,
                writes: vec![(2, 1)],
            },
            formula,
        ];
        // s0 is hidden by the arc tangent, s1 carried by the product and the sum; the call's
        // output and the formula's (read by nothing) are checked
        assert_eq!(
            Program::new(instrs, 5).checked,
            [true, false, true, true, true]
        );
    }

    #[test]
    fn a_formula_carries_through_the_functions_that_keep_a_non_finite_value() {
        use crate::blocks::emit::Unary as U;
        let checked = |f: U| {
            let instrs = vec![
                Instr::State {
                    from: 0,
                    to: 0,
                    len: 1,
                },
                Instr::Formula {
                    ops: vec![FormulaOp::Signal(0), FormulaOp::Unary(f, 0)],
                    outputs: Vec::new(),
                    derivatives: vec![(0, 1)],
                },
            ];
            Program::new(instrs, 1).checked[0]
        };
        for f in U::ALL {
            let stays_non_finite = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN]
                .iter()
                .all(|&x| !f.apply(x).is_finite());
            assert_eq!(checked(f), !stays_non_finite, "{f:?}");
        }
        // each operand of each operation: carried exactly when a non-finite one makes the
        // result non-finite whatever the other is
        let others = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1e308,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let non_finite = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        for op in Binary::ALL {
            for position in [0, 1] {
                let carried: Vec<usize> = FormulaOp::Binary(op, 1, 2).carried().collect();
                let stays_non_finite = non_finite.iter().all(|&x| {
                    others.iter().all(|&y| {
                        let (a, b) = if position == 0 { (x, y) } else { (y, x) };
                        !op.apply(a, b).is_finite()
                    })
                });
                assert_eq!(
                    carried.contains(&(1 + position)),
                    stays_non_finite,
                    "{op:?}, operand {position}"
                );
            }
        }
    }
}
