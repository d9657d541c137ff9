//! Formulas the compiled code holds once. A large emitted formula that several blocks of a
//! model compute alike (the MR car's four fuzzy damper controllers, in every evaluation) is
//! compiled as one function that each place calls with its own inputs, so that the code an
//! evaluation runs fits the instruction cache: straight-line code run once per evaluation is
//! fetched from memory every time when it does not.
//!
//! Two formulas are alike when they have the same operations on the same numbers written into
//! the code and give the same results; what they read (signals, states, the times, the numbers
//! of the table) are the function's inputs, in the order the formula reads them. The function
//! computes the same operations in the same order as the formula inline, so the results are
//! the same bits.

use std::collections::HashMap;

use super::program::{FormulaOp, Instr, Program};
use crate::blocks::emit::{Binary, Unary};

/// The fewest operations of a formula that the code holds once rather than in each place (a
/// call saves and restores the values live across it: a small formula costs more called).
pub const MIN_OPS: usize = 200;

/// One operation of a formula, with what it reads made an input.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum ShapeOp {
    /// The next input.
    Input,
    /// A number written into the code (its bits).
    Number(u64),
    Binary(Binary, usize, usize),
    Unary(Unary, usize),
    Select(usize, usize, usize),
}

/// What makes two formulas alike: their operations and which values are their results (the
/// outputs, then the derivatives).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct Shape {
    ops: Vec<ShapeOp>,
    results: Vec<usize>,
}

/// Whether `op` is an input of the formula's function: what it reads, but for the numbers
/// written into the code (`in_code`).
pub fn is_input(op: &FormulaOp, in_code: &[Option<f64>]) -> bool {
    match *op {
        FormulaOp::Const(i) => in_code[i].is_none(),
        FormulaOp::Signal(_) | FormulaOp::State(_) | FormulaOp::Time | FormulaOp::StepTime => true,
        FormulaOp::Binary(..) | FormulaOp::Unary(..) | FormulaOp::Select(..) => false,
    }
}

/// The values a formula gives: those of its outputs, then of its derivatives.
pub fn results(outputs: &[(usize, usize)], derivatives: &[(usize, usize)]) -> Vec<usize> {
    outputs.iter().chain(derivatives).map(|&(_, v)| v).collect()
}

/// The shape of the formula `ops` giving `results`.
fn shape(ops: &[FormulaOp], results: Vec<usize>, in_code: &[Option<f64>]) -> Shape {
    let ops = ops
        .iter()
        .map(|op| match *op {
            _ if is_input(op, in_code) => ShapeOp::Input,
            FormulaOp::Binary(f, a, b) => ShapeOp::Binary(f, a, b),
            FormulaOp::Unary(f, a) => ShapeOp::Unary(f, a),
            FormulaOp::Select(c, a, b) => ShapeOp::Select(c, a, b),
            // what is not an input is a number in the code
            FormulaOp::Const(i) => ShapeOp::Number(in_code[i].map_or(0, f64::to_bits)),
            FormulaOp::Signal(_) | FormulaOp::State(_) | FormulaOp::Time | FormulaOp::StepTime => {
                unreachable!("what a formula reads is an input")
            }
        })
        .collect();
    Shape { ops, results }
}

/// A function of [`Outlines`]: the operations of its first formula, and the values it gives.
#[derive(Debug)]
pub struct Outlined<'a> {
    /// The first formula's operations (those of the others differ only in what they read).
    pub ops: &'a [FormulaOp],
    /// The values it gives ([`results`]).
    pub results: Vec<usize>,
}

/// The formulas of a model's programs that the code holds once: each of at least `min_ops`
/// operations that is computed alike in two places or more.
#[derive(Debug, Default)]
pub struct Outlines<'a> {
    functions: Vec<Outlined<'a>>,
    index: HashMap<Shape, usize>,
    min_ops: usize,
}

impl<'a> Outlines<'a> {
    /// Those of `programs`, with the numbers `in_code` written into their code: the formulas
    /// of at least `min_ops` operations that one program computes alike in two places or more,
    /// called wherever they are computed. A formula each evaluation computes once stays inline
    /// (a call costs the values live across it), even when several evaluations compute it.
    /// In the order of their first places.
    pub fn find(programs: &'a [Program], in_code: &[Option<f64>], min_ops: usize) -> Self {
        let mut outlines = Self {
            min_ops,
            ..Self::default()
        };
        for program in programs {
            let mut seen: HashMap<Shape, (usize, &'a [FormulaOp])> = HashMap::new();
            let mut order = Vec::new();
            for instr in &program.instrs {
                if let Instr::Formula {
                    ops,
                    outputs,
                    derivatives,
                } = instr
                    && ops.len() >= min_ops
                {
                    let key = shape(ops, results(outputs, derivatives), in_code);
                    if outlines.index.contains_key(&key) {
                        continue;
                    }
                    let entry = seen.entry(key.clone()).or_insert_with(|| {
                        order.push(key);
                        (0, ops)
                    });
                    entry.0 += 1;
                }
            }
            for key in order {
                let (count, ops) = seen[&key];
                if count >= 2 {
                    outlines.index.insert(key.clone(), outlines.functions.len());
                    outlines.functions.push(Outlined {
                        ops,
                        results: key.results,
                    });
                }
            }
        }
        outlines
    }

    /// The function that computes the formula `ops` giving `results`, when it is outlined.
    pub fn function_of(
        &self,
        ops: &[FormulaOp],
        results: Vec<usize>,
        in_code: &[Option<f64>],
    ) -> Option<usize> {
        if self.functions.is_empty() || ops.len() < self.min_ops {
            return None;
        }
        self.index.get(&shape(ops, results, in_code)).copied()
    }

    /// The functions, in order.
    pub fn functions(&self) -> &[Outlined<'a>] {
        &self.functions
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn formula(ops: Vec<FormulaOp>, out: usize) -> Instr {
        let v = ops.len() - 1;
        Instr::Formula {
            ops,
            outputs: vec![(out, v)],
            derivatives: Vec::new(),
        }
    }

    #[test]
    fn formulas_alike_but_for_what_they_read_share_one_function() {
        use FormulaOp::{Binary as B, Const, Signal, State};
        // first · signal + state, into signal `out`
        let scaled = |first, signal, state, out| {
            let ops = vec![
                first,
                Signal(signal),
                B(Binary::Mul, 0, 1),
                State(state),
                B(Binary::Add, 2, 3),
            ];
            formula(ops, out)
        };
        let program = Program::new(
            vec![
                // a·s0 + x0 and a·s1 + x1: alike (number 0 is in the code)
                scaled(Const(0), 0, 0, 4),
                scaled(Const(0), 1, 1, 5),
                // another number in the code: not alike
                scaled(Const(1), 1, 1, 6),
                // the same with a table's number (an input) and a signal: alike each other
                scaled(Const(2), 1, 1, 7),
                scaled(Signal(3), 1, 1, 8),
            ],
            9,
        );
        let in_code = [Some(2.0), Some(3.0), None];
        let programs = [program];
        let outlines = Outlines::find(&programs, &in_code, 5);
        assert_eq!(outlines.functions().len(), 2);
        let of = |i: usize| match &programs[0].instrs[i] {
            Instr::Formula {
                ops,
                outputs,
                derivatives,
            } => outlines.function_of(ops, results(outputs, derivatives), &in_code),
            _ => unreachable!(),
        };
        assert_eq!(
            [of(0), of(1), of(2), of(3), of(4)],
            [Some(0), Some(0), None, Some(1), Some(1)]
        );
        // shorter than the fewest operations: none
        assert!(
            Outlines::find(&programs, &in_code, 6)
                .functions()
                .is_empty()
        );
    }
}
