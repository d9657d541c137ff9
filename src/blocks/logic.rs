//! Logic and selection: `compare` (a relation against a constant or a second input),
//! `logic` (and, or, not, xor, nand, nor) and `multiport_switch` (one of N inputs by an
//! index). Truth values are 1 and 0; an input is true where it is non-zero. Element-wise,
//! width-1 inputs broadcast.

use super::kit::numbered;
use super::params::typed::Count;
use super::params::{BuildError, Params};
use super::{Block, BlockSpec, BlockType, Context, Crossing, Family, Fault, Outputs, PortSpec};

/// The logic block types.
pub const TYPES: &[BlockType] = &[COMPARE, LOGIC, MULTIPORT_SWITCH];

crate::param_choice! {
    /// A relation between two numbers.
    enum Relation { Lt = "lt", Le = "le", Eq = "eq", Ne = "ne", Ge = "ge", Gt = "gt" }
}

crate::block_params! {
    /// The parameters of `compare`.
    struct CompareParams {
        op: Relation = gt, "", "the relation: <, ≤, =, ≠, ≥, >";
        constant: Option<f64>, "-", "the right-hand side (absent: the input in2)";
    }
}

impl Relation {
    fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Relation::Lt => a < b,
            Relation::Le => a <= b,
            Relation::Eq => a == b,
            Relation::Ne => a != b,
            Relation::Ge => a >= b,
            Relation::Gt => a > b,
        }
    }

    /// Whether it holds on the held side of `a − b` (`true`: a above b); at the instant of
    /// equality the free evaluation decides.
    fn holds_on(self, above: bool) -> bool {
        match self {
            Relation::Lt | Relation::Le => !above,
            Relation::Eq => false,
            Relation::Ne => true,
            Relation::Ge | Relation::Gt => above,
        }
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// `compare`: 1 where the relation holds.
pub const COMPARE: BlockType = BlockType {
    name: "compare",
    family: Family::Nonlinear,
    summary: "1 where in1 (<, ≤, =, ≠, ≥, >) a constant or in2 holds, else 0, element-wise",
    doc: "out = 1 where `in1 op constant` (with `constant`) or `in1 op in2` (without) holds, \
          else 0; op is lt, le, eq, ne, ge or gt. The difference of the two sides is a zero \
          crossing with a mode, so a variable step ends where the result changes.\n\
          Simulink: Compare To Constant / Relational Operator; bdsim: —.",
    params: CompareParams::SPECS,
    build: |p| {
        let CompareParams {
            op: relation,
            constant,
        } = CompareParams::read(p)?;
        Ok(Box::new(Compare { relation, constant }))
    },
};

#[derive(Debug)]
struct Compare {
    relation: Relation,
    constant: Option<f64>,
}

impl Compare {
    /// The two sides at element `k`.
    fn sides(&self, ctx: &Context, k: usize) -> (f64, f64) {
        let a = ctx.u.elem(0, k);
        (a, self.constant.unwrap_or_else(|| ctx.u.elem(1, k)))
    }
}

impl Block for Compare {
    fn spec(&self) -> BlockSpec {
        let mut inputs = vec![PortSpec::inherit("in1", "-", "left-hand side")];
        if self.constant.is_none() {
            inputs.push(PortSpec::inherit("in2", "-", "right-hand side"));
        }
        BlockSpec::function(
            inputs,
            vec![PortSpec::inherit(
                "out",
                "1",
                "1 where the relation holds, else 0",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        for (k, out) in y.port(0).iter_mut().enumerate() {
            let (a, b) = self.sides(ctx, k);
            let holds = match ctx.held(k) {
                Some(above) => self.relation.holds_on(above),
                None => self.relation.holds(a, b),
            };
            *out = truth(holds);
        }
        Ok(())
    }

    /// One per element: in1 − (constant or in2).
    fn zero_crossings(&self, input_widths: &[usize]) -> usize {
        input_widths.iter().copied().max().unwrap_or(1)
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        for (k, zk) in z.iter_mut().enumerate() {
            let (a, b) = self.sides(ctx, k);
            *zk = a - b;
        }
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("difference")
    }
}

crate::param_choice! {
    /// A logical operator.
    enum Operator { And = "and", Or = "or", Xor = "xor", Nand = "nand", Nor = "nor", Not = "not" }
}

crate::block_params! {
    /// The parameters of `logic`.
    struct LogicParams {
        op: Operator = and, "", "the operator";
        inputs: Option<Count<1>>, "1", "number of inputs (≥ 2, 2 when absent; not: 1)";
    }
}

/// `logic`: and, or, xor, nand, nor of its inputs, or not of one.
pub const LOGIC: BlockType = BlockType {
    name: "logic",
    family: Family::Nonlinear,
    summary: "Logical and, or, xor, nand, nor of N inputs, or not of one (non-zero is true)",
    doc: "out = 1 where the operator of the inputs' truth values (non-zero is true) is true, \
          else 0; xor is true where an odd number of inputs is; not takes one input.\n\
          Simulink: Logical Operator; bdsim: —.",
    params: LogicParams::SPECS,
    build: build_logic,
};

fn build_logic(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let LogicParams { op, inputs } = LogicParams::read(p)?;
    let inputs = match (op, inputs) {
        (Operator::Not, None | Some(Count(1))) => 1,
        (Operator::Not, Some(_)) => {
            return Err(BuildError::param("inputs", "`not` takes exactly one input"));
        }
        (_, None) => 2,
        (_, Some(Count(n))) if n >= 2 => n,
        (_, Some(Count(n))) => {
            return Err(BuildError::param(
                "inputs",
                format!("`inputs` must be a whole number ≥ 2, found {n}"),
            ));
        }
    };
    Ok(Box::new(Logic { op, inputs }))
}

#[derive(Debug)]
struct Logic {
    op: Operator,
    inputs: usize,
}

impl Block for Logic {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            (0..self.inputs)
                .map(|i| PortSpec::inherit(numbered("in", i), "-", "truth value (non-zero: true)"))
                .collect(),
            vec![PortSpec::inherit(
                "out",
                "1",
                "1 where the operator is true, else 0",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        for (k, out) in y.port(0).iter_mut().enumerate() {
            let trues = (0..self.inputs)
                .filter(|&i| ctx.u.elem(i, k) != 0.0)
                .count();
            let n = self.inputs;
            *out = truth(match self.op {
                Operator::And => trues == n,
                Operator::Or => trues > 0,
                Operator::Xor => trues % 2 == 1,
                Operator::Nand => trues < n,
                Operator::Nor => trues == 0,
                Operator::Not => trues == 0,
            });
        }
        Ok(())
    }
}

crate::block_params! {
    /// The parameters of `multiport_switch`.
    struct MultiportSwitchParams {
        inputs: Count<2> = 2, "1", "number of data inputs N (≥ 2)";
    }
}

/// `multiport_switch`: one of N inputs, chosen by a 1-based index.
pub const MULTIPORT_SWITCH: BlockType = BlockType {
    name: "multiport_switch",
    family: Family::Routing,
    summary: "Passes data input number round(control) (1-based) of N, element-wise",
    doc: "out = in_j with j = round(control) (1 … N); an index outside 1 … N stops the run \
          naming the block. The half-integers between indices are zero crossings with modes, \
          so a variable step ends where the choice changes.\n\
          Simulink: Multiport Switch (one-based contiguous); bdsim: —.",
    params: MultiportSwitchParams::SPECS,
    build: |p| {
        let Count(inputs) = MultiportSwitchParams::read(p)?.inputs;
        Ok(Box::new(MultiportSwitch { inputs }))
    },
};

#[derive(Debug)]
struct MultiportSwitch {
    inputs: usize,
}

impl Block for MultiportSwitch {
    fn spec(&self) -> BlockSpec {
        let mut inputs = vec![PortSpec::scalar(
            "control",
            "1",
            "index of the input passed, 1 … N",
        )];
        inputs.extend(
            (0..self.inputs).map(|i| PortSpec::inherit(numbered("in", i), "-", "data input")),
        );
        BlockSpec::function(
            inputs,
            vec![PortSpec::inherit("out", "-", "the chosen input")],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let control = ctx.u.scalar(0);
        // held: one above each threshold j + 1/2 the held side is above
        let held = (0..self.inputs - 1).try_fold(1, |j, k| Some(j + usize::from(ctx.held(k)?)));
        let index = match held {
            Some(j) => j,
            None => {
                let j = control.round();
                if !(j >= 1.0 && j <= self.inputs as f64) {
                    return Err(Fault::new(format!(
                        "input `control` is {control}: the index must round to 1 … {}",
                        self.inputs
                    )));
                }
                j as usize
            }
        };
        for (k, out) in y.port(0).iter_mut().enumerate() {
            *out = ctx.u.elem(index, k);
        }
        Ok(())
    }

    /// The thresholds between indices, 1.5 … N − 0.5.
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        self.inputs - 1
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let control = ctx.u.scalar(0);
        for (j, zj) in z.iter_mut().enumerate() {
            *zj = control - (j as f64 + 1.5);
        }
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("index")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{num, text};
    use crate::blocks::testing::{build, crossing_values, fault, held_outputs, outputs, refuses};

    #[test]
    fn compare_against_a_constant_and_an_input() {
        let ge = build(&COMPARE, vec![("op", text("ge")), ("constant", num(1.0))]);
        assert_eq!(
            outputs(&*ge, &[&[0.5, 1.0, 2.0]], (0.0, 0.0))[0],
            [0.0, 1.0, 1.0]
        );
        // held below within a step: 0 though a stage is above
        assert_eq!(held_outputs(&*ge, &[&[2.0]], &[], &[-1.0])[0], [0.0]);
        let lt = build(&COMPARE, vec![("op", text("lt"))]);
        assert_eq!(
            outputs(&*lt, &[&[1.0, 3.0], &[2.0]], (0.0, 0.0))[0],
            [1.0, 0.0]
        );
        assert_eq!(
            crossing_values(&*lt, &[&[1.0, 3.0], &[2.0]], &[], &[]),
            [-1.0, 1.0]
        );
        let eq = build(&COMPARE, vec![("op", text("eq")), ("constant", num(0.0))]);
        assert_eq!(outputs(&*eq, &[&[0.0, 1e-300]], (0.0, 0.0))[0], [1.0, 0.0]);
    }

    #[test]
    fn logic_truth_tables() {
        let table = |op: &str| {
            let b = build(&LOGIC, vec![("op", text(op))]);
            outputs(
                &*b,
                &[&[0.0, 0.0, 1.0, 1.0], &[0.0, -2.0, 0.0, 3.0]],
                (0.0, 0.0),
            )[0]
            .clone()
        };
        assert_eq!(table("and"), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(table("or"), [0.0, 1.0, 1.0, 1.0]);
        assert_eq!(table("xor"), [0.0, 1.0, 1.0, 0.0]);
        assert_eq!(table("nand"), [1.0, 1.0, 1.0, 0.0]);
        assert_eq!(table("nor"), [1.0, 0.0, 0.0, 0.0]);
        let not = build(&LOGIC, vec![("op", text("not"))]);
        assert_eq!(outputs(&*not, &[&[0.0, 0.5]], (0.0, 0.0))[0], [1.0, 0.0]);
        refuses(
            &LOGIC,
            vec![("op", text("not")), ("inputs", num(2.0))],
            "inputs",
            "exactly one",
        );
    }

    #[test]
    fn multiport_switch_picks_by_index() {
        let b = build(&MULTIPORT_SWITCH, vec![("inputs", num(3.0))]);
        let u = |c: f64| -> Vec<f64> {
            outputs(
                &*b,
                &[&[c], &[10.0, 11.0], &[20.0, 21.0], &[30.0]],
                (0.0, 0.0),
            )[0]
            .clone()
        };
        assert_eq!(u(1.0), [10.0, 11.0]);
        assert_eq!(u(2.4), [20.0, 21.0]);
        assert_eq!(u(2.6), [30.0, 30.0]);
        // held on input 2 (above 1.5, below 2.5) while a stage's control reads 3
        let data: [&[f64]; 4] = [&[3.0], &[10.0], &[20.0], &[30.0]];
        assert_eq!(held_outputs(&*b, &data, &[], &[1.0, -1.0])[0], [20.0]);
        assert_eq!(crossing_values(&*b, &data, &[], &[]), [1.5, 0.5]);
        let message = fault(&*b, &[&[4.0], &[1.0], &[2.0], &[3.0]]);
        assert!(message.contains("round to 1 … 3"), "{message}");
    }
}
