//! Primitive blocks: math, stateless arithmetic with direct feedthrough.
//!
//! Element-wise blocks have inherited port widths: every input takes the width of its signal,
//! width-1 inputs broadcast, and the output is as wide as the widest input. Two building blocks
//! carry most of the family: the kit's `ElementWise` applies a `ScalarFn` to every element of one
//! input (abs, sign, sqrt, trig, polynomial, lookup, scalar gain, and the nonlinear family's
//! saturation and dead zone), and `Fold` combines in1..inN element by element (sum, product,
//! divide, min, max). Domain errors (sqrt of a negative, division by zero, log of a value ≤ 0)
//! stop the run with a [`Fault`] naming the input element and its value.

use super::kit::{ElementWise, Extrapolation, ScalarFn, Table, element, numbered};
use super::params::typed::{Count, Formulas, Matrix, Names};
use super::params::{BuildError, Params};
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Family, Fault, Inline, Inputs, Outputs,
    PortSpec,
};
use crate::blocks::emit::{Emitter, Num};
use crate::expr::{Binding, Expr, horner, sign};

/// The math block types.
pub const TYPES: &[BlockType] = &[
    GAIN, SUM, PRODUCT, DIVIDE, ABS, SIGN, SQRT, TRIG, ATAN2, MIN, MAX, POLYNOMIAL, LOOKUP_1D,
    LOOKUP_2D, EXPR,
];

crate::block_params! {
    /// The parameters of `gain`.
    struct GainParams {
        k: Matrix = 1.0, "-", "gain: a number, or a matrix (list of rows) for out = k·in";
    }
}

/// `gain`: scalar or matrix gain.
pub const GAIN: BlockType = BlockType {
    name: "gain",
    family: Family::Math,
    summary: "Multiplies by a scalar (element-wise) or a matrix",
    doc: "A scalar k: out = k·in element-wise (inherited width). An n×m matrix k: out = k·in, \
          mapping an input of width m to an output of width n.\n\
          Simulink: Gain (Element-wise / Matrix(K*u)); bdsim: Gain.",
    params: GainParams::SPECS,
    build: |p| {
        let Matrix(k) = GainParams::read(p)?.k;
        if let [row] = k.as_slice()
            && let [k] = row.as_slice()
        {
            return ElementWise::boxed(Scale(*k), ("-", "signal to scale"), ("-", "k·in"));
        }
        Ok(Box::new(MatrixGain { k }))
    },
};

#[derive(Debug)]
struct Scale(f64);

impl ScalarFn for Scale {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(self.0 * u)
    }

    fn gain(&self) -> Option<f64> {
        Some(self.0)
    }
}

#[derive(Debug)]
struct MatrixGain {
    /// Rows of k, each as long as the input.
    k: Vec<Vec<f64>>,
}

impl Block for MatrixGain {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::inherit(
                "in",
                "-",
                "vector of the width of k's rows",
            )],
            vec![PortSpec::new(
                "out",
                self.k.len(),
                "-",
                "k·in, one element per row of k",
            )],
        )
    }

    fn check_widths(&self, input_widths: &[usize]) -> Result<(), String> {
        let (n, m) = (self.k.len(), self.k[0].len());
        match input_widths {
            [w] if *w != m => Err(format!("`in` has width {w}, `k` is {n}×{m}: needs {m}")),
            _ => Ok(()),
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = ctx.u.port(0);
        for (out, row) in y.port(0).iter_mut().zip(&self.k) {
            *out = row.iter().zip(u).map(|(k, u)| k * u).sum();
        }
        Ok(())
    }
}

/// How one input enters a fold (sum, product, divide, min, max).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FoldOp {
    /// `acc + u`.
    Add,
    /// `acc − u`.
    Sub,
    /// `acc · u`.
    Mul,
    /// `acc / u`; refuses u = 0.
    Div,
    /// `min(acc, u)`.
    Min,
    /// `max(acc, u)`.
    Max,
}

impl FoldOp {
    /// The accumulator after taking in `u`, or what the operation needs.
    #[inline]
    pub fn apply(self, acc: f64, u: f64) -> Result<f64, &'static str> {
        Ok(match self {
            FoldOp::Add => acc + u,
            FoldOp::Sub => acc - u,
            FoldOp::Mul => acc * u,
            FoldOp::Div if u == 0.0 => return Err("division by zero"),
            FoldOp::Div => acc / u,
            FoldOp::Min => acc.min(u),
            FoldOp::Max => acc.max(u),
        })
    }
}

/// `out[k] = init ∘₁ in1[k] ∘₂ in2[k] …`, with inherited widths and broadcast.
#[derive(Debug)]
struct Fold {
    init: f64,
    ops: Vec<FoldOp>,
    input_doc: &'static str,
    output_doc: &'static str,
}

impl Block for Fold {
    fn spec(&self) -> BlockSpec {
        let inputs = (0..self.ops.len())
            .map(|i| PortSpec::inherit(numbered("in", i), "-", self.input_doc))
            .collect();
        BlockSpec::function(inputs, vec![PortSpec::inherit("out", "-", self.output_doc)])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        if !ctx.modes.is_empty() {
            self.select(ctx, Some(y.port(0)), None);
            return Ok(());
        }
        for (k, out) in y.port(0).iter_mut().enumerate() {
            let mut acc = self.init;
            for (i, op) in self.ops.iter().enumerate() {
                let u = ctx.u.elem(i, k);
                acc = match op.apply(acc, u) {
                    Ok(acc) => acc,
                    Err(need) => return Err(fold_fault(&ctx.u, i, k, u, need)),
                };
            }
            *out = acc;
        }
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::Fold {
            init: self.init,
            ops: &self.ops,
        })
    }

    /// For `min` and `max`, per element, each input after the first against the choice so
    /// far (positive: the input is taken); its side is the held choice.
    fn zero_crossings(&self, input_widths: &[usize]) -> usize {
        match self.selection() {
            Some(_) => {
                let width = input_widths.iter().copied().max().unwrap_or(1);
                (self.ops.len() - 1) * width
            }
            None => 0,
        }
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        if self.selection().is_some() {
            self.select(ctx, None, Some(z));
        }
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("select")
    }
}

impl Fold {
    /// Whether the fold selects one of its inputs: `Some(true)` for the minimum,
    /// `Some(false)` for the maximum.
    fn selection(&self) -> Option<bool> {
        match self.ops.as_slice() {
            [FoldOp::Min, ..] if self.ops.iter().all(|&op| op == FoldOp::Min) => Some(true),
            [FoldOp::Max, ..] if self.ops.iter().all(|&op| op == FoldOp::Max) => Some(false),
            _ => None,
        }
    }

    /// The selection with held choices, into `out` (the output) and `z` (the choice
    /// functions): element `k` starts from in1; input `i` is taken where its function
    /// `(i − 1)·width + k` is held positive (free: where it beats the choice so far).
    fn select(&self, ctx: &Context, mut out: Option<&mut [f64]>, mut z: Option<&mut [f64]>) {
        let minimum = self.selection() == Some(true);
        let width = (0..self.ops.len())
            .map(|i| ctx.u.port(i).len())
            .max()
            .unwrap_or(1);
        for k in 0..width {
            let mut acc = ctx.u.elem(0, k);
            for i in 1..self.ops.len() {
                let u = ctx.u.elem(i, k);
                let beats = if minimum { acc - u } else { u - acc };
                let function = (i - 1) * width + k;
                if let Some(z) = z.as_deref_mut() {
                    z[function] = beats;
                }
                if ctx.held(function).unwrap_or(beats > 0.0) {
                    acc = u;
                }
            }
            if let Some(out) = out.as_deref_mut() {
                out[k] = acc;
            }
        }
    }
}

/// The fault of a fold whose input `i`, element `k`, is `u`, outside what the operation needs.
#[cold]
fn fold_fault(inputs: &Inputs, i: usize, k: usize, u: f64, need: &str) -> Fault {
    let name = element(&numbered("in", i), k, inputs.port(i).len());
    Fault::new(format!("input {name} is {u}: {need}"))
}

fn fold(
    init: f64,
    ops: Vec<FoldOp>,
    input_doc: &'static str,
    output_doc: &'static str,
) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Fold {
        init,
        ops,
        input_doc,
        output_doc,
    }))
}

crate::block_params! {
    /// The parameters of the n-ary folds (`product`, `min`, `max`).
    struct FoldParams {
        inputs: Count<2> = 2, "1", "number of inputs in1..inN (≥ 2)";
    }
}

/// A fold of `op` over the `inputs` inputs.
fn repeated(
    p: &Params,
    init: f64,
    op: FoldOp,
    input_doc: &'static str,
    output_doc: &'static str,
) -> Result<Box<dyn Block>, BuildError> {
    let Count(n) = FoldParams::read(p)?.inputs;
    fold(init, vec![op; n], input_doc, output_doc)
}

crate::block_params! {
    /// The parameters of `sum`.
    struct SumParams {
        signs: String = "++", "", "one `+` or `-` per input, in order (`|` ignored)";
    }
}

/// `sum`: signed sum of in1..inN.
pub const SUM: BlockType = BlockType {
    name: "sum",
    family: Family::Math,
    summary: "Adds and subtracts its inputs element-wise",
    doc: "out = ±in1 ± in2 … element-wise, one input per `+` or `-` of `signs` (`|` is \
          ignored, as spacing); width-1 inputs broadcast.\n\
          Simulink: Sum (List of signs); bdsim: Sum.",
    params: SumParams::SPECS,
    build: |p| {
        let SumParams { signs } = SumParams::read(p)?;
        let ops = signs
            .chars()
            .filter(|c| *c != '|')
            .map(|c| match c {
                '+' => Ok(FoldOp::Add),
                '-' => Ok(FoldOp::Sub),
                other => Err(BuildError::param(
                    "signs",
                    format!(
                        "`signs` may hold only `+`, `-` and `|`, found `{other}` in \"{signs}\""
                    ),
                )),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if ops.is_empty() {
            return Err(BuildError::param(
                "signs",
                "`signs` names no input; write one `+` or `-` per input, e.g. \"+-\"",
            ));
        }
        if ops.len() > super::params::MAX_COUNT {
            return Err(BuildError::param(
                "signs",
                super::params::too_many("signs", ops.len() as f64),
            ));
        }
        fold(
            0.0,
            ops,
            "term, added or subtracted per `signs`",
            "the signed sum",
        )
    },
};

/// `product`: element-wise product of in1..inN.
pub const PRODUCT: BlockType = BlockType {
    name: "product",
    family: Family::Math,
    summary: "Multiplies its inputs element-wise",
    doc: "out = in1·in2·…·inN element-wise; width-1 inputs broadcast.\n\
          Simulink: Product (Element-wise); bdsim: Prod.",
    params: FoldParams::SPECS,
    build: |p| repeated(p, 1.0, FoldOp::Mul, "factor", "the product"),
};

/// `divide`: in1 / in2.
pub const DIVIDE: BlockType = BlockType {
    name: "divide",
    family: Family::Math,
    summary: "Divides in1 by in2 element-wise",
    doc: "out = in1 / in2 element-wise; width-1 inputs broadcast. A zero divisor stops the run.\n\
          Simulink: Divide (Product with `*/`); bdsim: Prod('*/').",
    params: &[],
    build: |_| {
        fold(
            1.0,
            vec![FoldOp::Mul, FoldOp::Div],
            "in1 the dividend, in2 the divisor (≠ 0)",
            "in1 / in2",
        )
    },
};

/// `min`: element-wise minimum of in1..inN.
pub const MIN: BlockType = BlockType {
    name: "min",
    family: Family::Math,
    summary: "Element-wise minimum of its inputs",
    doc: "out = min(in1, …, inN) element-wise; width-1 inputs broadcast.\n\
          Simulink: MinMax (min); bdsim: —.",
    params: FoldParams::SPECS,
    build: |p| {
        repeated(
            p,
            f64::INFINITY,
            FoldOp::Min,
            "candidate",
            "the smallest input",
        )
    },
};

/// `max`: element-wise maximum of in1..inN.
pub const MAX: BlockType = BlockType {
    name: "max",
    family: Family::Math,
    summary: "Element-wise maximum of its inputs",
    doc: "out = max(in1, …, inN) element-wise; width-1 inputs broadcast.\n\
          Simulink: MinMax (max); bdsim: —.",
    params: FoldParams::SPECS,
    build: |p| {
        repeated(
            p,
            f64::NEG_INFINITY,
            FoldOp::Max,
            "candidate",
            "the largest input",
        )
    },
};

/// A library function with its domain.
#[derive(Debug, Clone, Copy)]
struct Unary {
    f: fn(f64) -> f64,
    valid: fn(f64) -> bool,
    /// What the function needs when `valid` fails.
    need: &'static str,
    /// Where it is not smooth.
    kinks: &'static [f64],
    /// The formula of each piece between the kinks, extended past them.
    pieces: &'static [fn(f64) -> f64],
}

impl ScalarFn for Unary {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        if (self.valid)(u) {
            Ok((self.f)(u))
        } else {
            Err(self.need)
        }
    }

    fn kinks(&self) -> &[f64] {
        self.kinks
    }

    fn on_piece(&self, piece: usize, u: f64) -> f64 {
        (self.pieces[piece])(u)
    }
}

fn anything(_: f64) -> bool {
    true
}

fn unit_interval(u: f64) -> bool {
    (-1.0..=1.0).contains(&u)
}

fn positive(u: f64) -> bool {
    u > 0.0
}

/// An element-wise function defined everywhere.
fn total(f: fn(f64) -> f64) -> Unary {
    Unary {
        f,
        valid: anything,
        need: "",
        kinks: &[],
        pieces: &[],
    }
}

/// `abs`: |in|.
pub const ABS: BlockType = BlockType {
    name: "abs",
    family: Family::Math,
    summary: "Absolute value, element-wise",
    doc: "out = |in| element-wise.\nSimulink: Abs; bdsim: Function(abs).",
    params: &[],
    build: |_| {
        let abs = Unary {
            kinks: &[0.0],
            pieces: &[|u| -u, |u| u],
            ..total(f64::abs)
        };
        ElementWise::boxed(abs, ("-", "signal"), ("-", "|in|"))
    },
};

/// `sign`: −1, 0 or 1.
pub const SIGN: BlockType = BlockType {
    name: "sign",
    family: Family::Math,
    summary: "Sign (−1, 0 or 1), element-wise",
    doc: "out = −1 where in < 0, 0 where in = 0, 1 where in > 0.\n\
          Simulink: Sign; bdsim: Function(sign).",
    params: &[],
    build: |_| {
        let sign = Unary {
            kinks: &[0.0],
            pieces: &[|_| -1.0, |_| 1.0],
            ..total(sign)
        };
        ElementWise::boxed(sign, ("-", "signal"), ("1", "−1, 0 or 1"))
    },
};

/// `sqrt`: √in, faulting below 0.
pub const SQRT: BlockType = BlockType {
    name: "sqrt",
    family: Family::Math,
    summary: "Square root, element-wise",
    doc: "out = √in element-wise; an input below 0 stops the run.\n\
          Simulink: Sqrt; bdsim: Function(sqrt).",
    params: &[],
    build: |_| {
        ElementWise::boxed(
            Unary {
                f: f64::sqrt,
                valid: |u| u >= 0.0,
                need: "sqrt needs a value ≥ 0",
                kinks: &[],
                pieces: &[],
            },
            ("-", "radicand (≥ 0)"),
            ("-", "√in"),
        )
    },
};

crate::param_choice! {
    /// The functions `trig` offers.
    enum TrigFn {
        Sin = "sin", Cos = "cos", Tan = "tan", Asin = "asin", Acos = "acos", Atan = "atan",
        Sinh = "sinh", Cosh = "cosh", Tanh = "tanh", Exp = "exp", Ln = "ln", Log10 = "log10",
    }
}

crate::block_params! {
    /// The parameters of `trig`.
    struct TrigParams {
        function ("fn"): TrigFn = sin, "", "the function applied to every element";
    }
}

/// `trig`: an elementary function chosen by name.
pub const TRIG: BlockType = BlockType {
    name: "trig",
    family: Family::Math,
    summary: "A trigonometric, hyperbolic, exponential or logarithmic function, element-wise",
    doc: "out = fn(in) element-wise, fn one of sin, cos, tan (in in rad), asin, acos, atan (out \
          in rad), sinh, cosh, tanh, exp, ln, log10. asin/acos outside [−1, 1] and ln/log10 of \
          a value ≤ 0 stop the run.\n\
          Simulink: Trigonometric Function / Math Function; bdsim: Function.",
    params: TrigParams::SPECS,
    build: |p| {
        let angle_in = ("rad", "angle");
        let angle_out = ("rad", "angle");
        let number_in = ("1", "argument");
        let number_out = ("1", "fn(in)");
        let arc = Unary {
            f: f64::asin,
            valid: unit_interval,
            need: "asin needs a value in [−1, 1]",
            kinks: &[],
            pieces: &[],
        };
        let log = Unary {
            f: f64::ln,
            valid: positive,
            need: "ln needs a value > 0",
            kinks: &[],
            pieces: &[],
        };
        let (f, input, output) = match TrigParams::read(p)?.function {
            TrigFn::Sin => (total(f64::sin), angle_in, number_out),
            TrigFn::Cos => (total(f64::cos), angle_in, number_out),
            TrigFn::Tan => (total(f64::tan), angle_in, number_out),
            TrigFn::Asin => (arc, number_in, angle_out),
            TrigFn::Acos => (
                Unary {
                    f: f64::acos,
                    need: "acos needs a value in [−1, 1]",
                    ..arc
                },
                number_in,
                angle_out,
            ),
            TrigFn::Atan => (total(f64::atan), number_in, angle_out),
            TrigFn::Sinh => (total(f64::sinh), number_in, number_out),
            TrigFn::Cosh => (total(f64::cosh), number_in, number_out),
            TrigFn::Tanh => (total(f64::tanh), number_in, number_out),
            TrigFn::Exp => (total(f64::exp), number_in, number_out),
            TrigFn::Ln => (log, number_in, number_out),
            TrigFn::Log10 => (
                Unary {
                    f: f64::log10,
                    need: "log10 needs a value > 0",
                    ..log
                },
                number_in,
                number_out,
            ),
        };
        ElementWise::boxed(f, input, output)
    },
};

/// `atan2`: four-quadrant arc tangent.
pub const ATAN2: BlockType = BlockType {
    name: "atan2",
    family: Family::Math,
    summary: "Four-quadrant arc tangent atan2(y, x), element-wise",
    doc: "out = atan2(y, x) ∈ (−π, π] element-wise; width-1 inputs broadcast. y = x = 0 stops \
          the run (the angle is undefined).\n\
          Simulink: Trigonometric Function (atan2); bdsim: Function(atan2).",
    params: &[],
    build: |_| Ok(Box::new(Atan2)),
};

#[derive(Debug)]
struct Atan2;

impl Block for Atan2 {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::inherit("y", "-", "ordinate (the sine side)"),
                PortSpec::inherit("x", "-", "abscissa (the cosine side), same unit as y"),
            ],
            vec![PortSpec::inherit(
                "out",
                "rad",
                "angle of (x, y) in (−π, π]",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        for (k, out) in y.port(0).iter_mut().enumerate() {
            let (yk, xk) = (ctx.u.elem(0, k), ctx.u.elem(1, k));
            if yk == 0.0 && xk == 0.0 {
                return Err(Fault::new(format!(
                    "inputs {} and {} are both 0: atan2(0, 0) is undefined",
                    element("y", k, ctx.u.port(0).len()),
                    element("x", k, ctx.u.port(1).len())
                )));
            }
            *out = yk.atan2(xk);
        }
        Ok(())
    }
}

crate::block_params! {
    /// The parameters of `polynomial`.
    struct PolynomialParams {
        coeffs: Vec<f64>, example [1, 0, 0], "-", "coefficients, highest power first";
    }
}

/// `polynomial`: p(in) by Horner's rule.
pub const POLYNOMIAL: BlockType = BlockType {
    name: "polynomial",
    family: Family::Math,
    summary: "A polynomial of the input, element-wise",
    doc: "out = c₀·inⁿ + c₁·inⁿ⁻¹ + … + cₙ element-wise (coefficients highest power first, \
          evaluated by Horner's rule).\n\
          Simulink: Polynomial; bdsim: Function(numpy.polyval).",
    params: PolynomialParams::SPECS,
    build: |p| {
        let PolynomialParams { coeffs } = PolynomialParams::read(p)?;
        if coeffs.is_empty() {
            return Err(BuildError::param(
                "coeffs",
                "`coeffs` is empty; give at least one coefficient",
            ));
        }
        ElementWise::boxed(Polynomial(coeffs), ("-", "argument"), ("-", "p(in)"))
    },
};

#[derive(Debug)]
struct Polynomial(Vec<f64>);

impl ScalarFn for Polynomial {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(horner(&self.0, u))
    }
}

crate::block_params! {
    /// The parameters of `lookup_1d`.
    struct Lookup1dParams {
        x: Vec<f64>, example [0, 1, 2], "-", "breakpoints, strictly increasing (at least two)";
        y: Vec<f64>, example [0, 1, 4], "-", "value at each breakpoint";
        extrapolation: Extrapolation = hold, "", "beyond the ends: hold the end values, or extend the end segments";
    }
}

/// `lookup_1d`: a piecewise-linear function of the input.
pub const LOOKUP_1D: BlockType = BlockType {
    name: "lookup_1d",
    family: Family::Math,
    summary: "A piecewise-linear table of the input, element-wise",
    doc: "out = linear interpolation of `y` over the breakpoints `x`, at each element of in; \
          beyond the ends the end value is held or, with `extrapolation: linear`, the end \
          segment is extended.\n\
          Simulink: 1-D Lookup Table (linear interpolation); bdsim: Interpolate.",
    params: Lookup1dParams::SPECS,
    build: |p| {
        let Lookup1dParams {
            x,
            y,
            extrapolation,
        } = Lookup1dParams::read(p)?;
        let rows = y.into_iter().map(|v| vec![v]).collect();
        let table = Table::checked(x, "x", "y", rows, extrapolation)?;
        ElementWise::boxed(Lookup(table), ("-", "table argument"), ("-", "table value"))
    },
};

#[derive(Debug)]
struct Lookup(Table);

impl ScalarFn for Lookup {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(self.0.value(u, u, 0))
    }
}

crate::block_params! {
    /// The parameters of `lookup_2d`.
    struct Lookup2dParams {
        row: Vec<f64>, example [0, 1], "-", "breakpoints of in1, strictly increasing (at least two)";
        col: Vec<f64>, example [0, 1, 2], "-", "breakpoints of in2, strictly increasing (at least two)";
        table: Matrix, example [[0, 1, 2], [10, 11, 12]], "-", "values: one row per `row` breakpoint, one column per `col` breakpoint";
        extrapolation: Extrapolation = hold, "", "beyond the ends: hold the end values, or extend the end segments";
    }
}

/// `lookup_2d`: a bilinear table of two inputs.
pub const LOOKUP_2D: BlockType = BlockType {
    name: "lookup_2d",
    family: Family::Math,
    summary: "A bilinear table of two inputs on a grid, element-wise",
    doc: "out = bilinear interpolation of `table` (one row per `row` breakpoint, one column per \
          `col` breakpoint) at (in1, in2), element by element (width-1 inputs broadcast); beyond \
          the grid's edges the edge values are held or, with `extrapolation: linear`, the edge \
          cells extended.\n\
          Simulink: 2-D Lookup Table (linear interpolation); bdsim: —.",
    params: Lookup2dParams::SPECS,
    build: |p| {
        let Lookup2dParams {
            row,
            col,
            table: Matrix(table),
            extrapolation,
        } = Lookup2dParams::read(p)?;
        let axis = |name: &str, x: Vec<f64>| -> Result<Vec<f64>, BuildError> {
            let increasing = x.windows(2).all(|w| w[0] < w[1]);
            if x.len() < 2 || !increasing {
                return Err(BuildError::param(
                    name,
                    format!("`{name}` must hold at least two strictly increasing breakpoints"),
                ));
            }
            Ok(x)
        };
        let (row, col) = (axis("row", row)?, axis("col", col)?);
        if table.len() != row.len() || table[0].len() != col.len() {
            return Err(BuildError::param(
                "table",
                format!(
                    "`table` is {}×{}, but `row` has {} and `col` {} breakpoints: it must be {}×{}",
                    table.len(),
                    table[0].len(),
                    row.len(),
                    col.len(),
                    row.len(),
                    col.len()
                ),
            ));
        }
        Ok(Box::new(Lookup2d {
            row,
            col,
            table,
            linear: extrapolation == Extrapolation::Linear,
        }))
    },
};

#[derive(Debug)]
struct Lookup2d {
    row: Vec<f64>,
    col: Vec<f64>,
    table: Vec<Vec<f64>>,
    linear: bool,
}

impl Lookup2d {
    /// The cell along `axis` that holds `u`, and the fraction across it (clamped to the cell
    /// unless extrapolating linearly).
    fn cell(&self, axis: &[f64], u: f64) -> (usize, f64) {
        let i = axis
            .partition_point(|&b| b <= u)
            .saturating_sub(1)
            .min(axis.len() - 2);
        let s = (u - axis[i]) / (axis[i + 1] - axis[i]);
        (i, if self.linear { s } else { s.clamp(0.0, 1.0) })
    }

    fn value(&self, u1: f64, u2: f64) -> f64 {
        let ((i, s), (j, r)) = (self.cell(&self.row, u1), self.cell(&self.col, u2));
        let t = &self.table;
        let low = t[i][j] + r * (t[i][j + 1] - t[i][j]);
        let high = t[i + 1][j] + r * (t[i + 1][j + 1] - t[i + 1][j]);
        low + s * (high - low)
    }
}

impl Block for Lookup2d {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::inherit("in1", "-", "argument along the rows"),
                PortSpec::inherit("in2", "-", "argument along the columns"),
            ],
            vec![PortSpec::inherit("out", "-", "the table's value")],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        for (k, out) in y.port(0).iter_mut().enumerate() {
            *out = self.value(ctx.u.elem(0, k), ctx.u.elem(1, k));
        }
        Ok(())
    }
}

/// Most inputs an `expr` block may have (its variables, with `t`, live on the stack).
const MAX_EXPR_INPUTS: usize = 63;

crate::block_params! {
    /// The parameters of `expr`.
    struct ExprParams {
        inputs: Names = [u], "", "names of the scalar inputs (identifiers, not `t`, `e` or `pi`)";
        expr: Formulas, example "2*u + 1", "", "an expression, or a list of them (one output element each)";
    }
}

/// `expr`: formulas over named scalar inputs and t.
pub const EXPR: BlockType = BlockType {
    name: "expr",
    family: Family::Math,
    summary: "Formulas of named scalar inputs and time",
    doc: "out[i] = expr[i](inputs…, t): each name of `inputs` is a scalar input port, and the \
          expressions may read those names and the time t. Operators + − * / % ^, comparisons, \
          && || ! and the functions and constants listed under `expressions` below (sin, \
          atan2, min, if, clamp, …). A result that is not finite (NaN, ±∞) stops the run.\n\
          Simulink: MATLAB Fcn / Fcn; bdsim: Function.",
    params: ExprParams::SPECS,
    build: |p| {
        let ExprParams {
            inputs: Names(inputs),
            expr: Formulas(formulas),
        } = ExprParams::read(p)?;
        let names = expr_inputs(inputs)?;
        // inputs and t are read at run time; the diagram's parameters are bound as values
        let lookup = |n: &str| {
            if n == "t" {
                Some(Binding::Slot(names.len()))
            } else if let Some(i) = names.iter().position(|k| k == n) {
                Some(Binding::Slot(i))
            } else {
                p.scope().get(n).copied().map(Binding::Value)
            }
        };
        let known: Vec<&str> = names
            .iter()
            .map(String::as_str)
            .chain(["t"])
            .chain(p.scope().keys().map(String::as_str))
            .collect();
        let exprs = formulas
            .iter()
            .map(|src| {
                Expr::compile(src, &lookup, &known)
                    .map_err(|e| BuildError::param("expr", format!("in `expr`: {e}")))
            })
            .collect::<Result<_, _>>()?;
        Ok(Box::new(ExprBlock { names, exprs }))
    },
};

/// The input names of an `expr` block, checked to be identifiers, not `t` or a constant, and
/// distinct.
fn expr_inputs(given: Vec<String>) -> Result<Vec<String>, BuildError> {
    let bad = |msg: String| BuildError::param("inputs", msg);
    let mut names: Vec<String> = Vec::with_capacity(given.len());
    for name in &given {
        let name = name.as_str();
        let mut chars = name.chars();
        let identifier = chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !identifier {
            return Err(bad(format!(
                "input name `{name}` is not an identifier (a letter or `_`, then letters, digits, `_`)"
            )));
        }
        if name == "t" {
            return Err(bad("`t` is the time; give the input another name".into()));
        }
        if crate::expr::is_constant(name) {
            return Err(bad(format!(
                "input name `{name}` is a built-in constant of the expressions; give the input another name"
            )));
        }
        if names.iter().any(|n| n == name) {
            return Err(bad(format!("input name `{name}` is listed twice")));
        }
        names.push(name.to_string());
    }
    if names.len() > MAX_EXPR_INPUTS {
        return Err(bad(format!(
            "`inputs` lists {} names; at most {MAX_EXPR_INPUTS} are supported",
            names.len()
        )));
    }
    Ok(names)
}

#[derive(Debug)]
struct ExprBlock {
    names: Vec<String>,
    exprs: Vec<Expr>,
}

impl Block for ExprBlock {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            self.names
                .iter()
                .map(|n| PortSpec::scalar(n.clone(), "-", "named variable of the expressions"))
                .collect(),
            vec![PortSpec::new(
                "out",
                self.exprs.len(),
                "-",
                "the expressions' values, in order",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        // The variables (inputs, then t) on the stack; the usual few in a small array.
        if self.names.len() < SMALL_VARS {
            self.evaluate::<SMALL_VARS>(ctx, y)
        } else {
            self.evaluate::<{ MAX_EXPR_INPUTS + 1 }>(ctx, y)
        }
    }

    /// Each expression, its variables the inputs then the time.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], inputs: &[Num]) -> Option<Vec<Num>> {
        let mut vars = inputs.to_vec();
        vars.push(e.time());
        self.exprs.iter().map(|x| x.emit(e, &vars)).collect()
    }
}

/// The variables of the `expr` blocks with fewer inputs than this live in a small array.
const SMALL_VARS: usize = 8;

impl ExprBlock {
    /// Every expression's value, the variables in an array of `N > inputs` slots.
    #[inline]
    fn evaluate<const N: usize>(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let n = self.names.len();
        let mut vars = [0.0; N];
        for (i, v) in vars[..n].iter_mut().enumerate() {
            *v = ctx.u.scalar(i);
        }
        vars[n] = ctx.t;
        for (out, expr) in y.port(0).iter_mut().zip(&self.exprs) {
            let v = expr.eval(&vars[..=n]);
            if !v.is_finite() {
                return Err(Fault::new(format!(
                    "`{expr}` evaluates to {v} (a value outside a function's domain, or a division by zero?)"
                )));
            }
            *out = v;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::{ParamValue, list, num, text};
    use crate::blocks::testing::{build, fault, outputs, outputs_at, refuses, rows};

    #[test]
    fn lookup_2d_is_bilinear_and_extrapolates_like_lookup_1d() {
        let table = |extrapolation: &str| {
            build(
                &LOOKUP_2D,
                vec![
                    ("row", list(&[0.0, 1.0])),
                    ("col", list(&[0.0, 1.0, 3.0])),
                    ("table", rows(&[&[0.0, 1.0, 5.0], &[10.0, 11.0, 15.0]])),
                    ("extrapolation", text(extrapolation)),
                ],
            )
        };
        let held = table("hold");
        // the table is 10·r + c on the grid (c ↦ 1 at 1, 5 at 3): bilinear inside
        assert_eq!(
            outputs(&*held, &[&[0.5, 0.25], &[2.0, 0.5]], (0.0, 0.0))[0],
            [8.0, 3.0]
        );
        // beyond the edges: the edge values held, or the edge cells extended
        assert_eq!(outputs(&*held, &[&[2.0], &[-1.0]], (0.0, 0.0))[0], [10.0]);
        assert_eq!(
            outputs(&*table("linear"), &[&[2.0], &[-1.0]], (0.0, 0.0))[0],
            [19.0]
        );
        refuses(
            &LOOKUP_2D,
            vec![
                ("row", list(&[0.0, 1.0])),
                ("col", list(&[0.0, 1.0])),
                ("table", rows(&[&[1.0, 2.0]])),
            ],
            "table",
            "must be 2×2",
        );
    }

    #[test]
    fn held_modes_of_abs_sign_min_and_max() {
        use crate::blocks::testing::{crossing_values, held_outputs};
        let abs = build(&ABS, vec![]);
        assert_eq!(
            held_outputs(&*abs, &[&[0.3, -0.2]], &[], &[-1.0, 1.0])[0],
            [-0.3, -0.2]
        );
        let sign = build(&SIGN, vec![]);
        assert_eq!(
            held_outputs(&*sign, &[&[-0.2, 0.0]], &[], &[1.0, -1.0])[0],
            [1.0, -1.0]
        );
        // max of three: functions in2 − choice, in3 − choice (positive: taken)
        let max = build(&MAX, vec![("inputs", num(3.0))]);
        let u: [&[f64]; 3] = [&[1.0], &[3.0], &[2.0]];
        assert_eq!(crossing_values(&*max, &u, &[], &[]), [2.0, -1.0]);
        assert_eq!(held_outputs(&*max, &u, &[], &[1.0, -1.0])[0], [3.0]);
        // held at the step's start: in1 kept over in2, then in3 taken
        assert_eq!(held_outputs(&*max, &u, &[], &[-1.0, 1.0])[0], [2.0]);
        assert_eq!(crossing_values(&*max, &u, &[], &[-1.0, 1.0]), [2.0, 1.0]);
        let min = build(&MIN, vec![("inputs", num(2.0))]);
        let u: [&[f64]; 2] = [&[1.0, 5.0], &[3.0]];
        assert_eq!(crossing_values(&*min, &u, &[], &[]), [-2.0, 2.0]);
        assert_eq!(held_outputs(&*min, &u, &[], &[1.0, -1.0])[0], [3.0, 5.0]);
        // sums and products have no modes
        assert!(crossing_values(&*build(&SUM, vec![]), &[&[1.0], &[2.0]], &[], &[]).is_empty());
    }

    #[test]
    fn scalar_gain_is_element_wise() {
        let b = build(&GAIN, vec![("k", num(2.5))]);
        assert_eq!(
            outputs(&*b, &[&[1.0, -2.0, 4.0]], (0.0, 0.0))[0],
            [2.5, -5.0, 10.0]
        );
        assert_eq!(
            outputs(&*build(&GAIN, vec![]), &[&[3.0]], (0.0, 0.0))[0],
            [3.0]
        );
    }

    #[test]
    fn matrix_gain_maps_widths_and_checks_them() {
        let b = build(
            &GAIN,
            vec![("k", rows(&[&[1.0, 2.0, 3.0], &[0.0, -1.0, 0.5]]))],
        );
        assert_eq!(outputs(&*b, &[&[1.0, 1.0, 2.0]], (0.0, 0.0))[0], [9.0, 0.0]);
        assert!(b.check_widths(&[3]).is_ok());
        let err = b.check_widths(&[4]).unwrap_err();
        assert!(
            err.contains("`in` has width 4") && err.contains("2×3") && err.contains("needs 3"),
            "{err}"
        );
        // A flat list is one row: a dot product.
        let row = build(&GAIN, vec![("k", list(&[1.0, 2.0]))]);
        assert_eq!(outputs(&*row, &[&[3.0, 4.0]], (0.0, 0.0))[0], [11.0]);
    }

    #[test]
    fn sum_follows_signs_with_broadcast() {
        let b = build(&SUM, vec![("signs", text("+-|+"))]);
        assert_eq!(b.spec().inputs.len(), 3);
        assert_eq!(b.spec().inputs[2].name, "in3");
        assert_eq!(
            outputs(&*b, &[&[1.0, 2.0], &[0.5], &[10.0, 20.0]], (0.0, 0.0))[0],
            [10.5, 21.5]
        );
        let neg = build(&SUM, vec![("signs", text("-"))]);
        assert_eq!(outputs(&*neg, &[&[2.0]], (0.0, 0.0))[0], [-2.0]);
        assert_eq!(
            outputs(&*build(&SUM, vec![]), &[&[1.0], &[2.0]], (0.0, 0.0))[0],
            [3.0]
        );
    }

    #[test]
    fn sum_refuses_bad_signs() {
        refuses(&SUM, vec![("signs", text("+*"))], "signs", "found `*`");
        refuses(&SUM, vec![("signs", text(""))], "signs", "names no input");
        refuses(&SUM, vec![("signs", text("||"))], "signs", "names no input");
    }

    #[test]
    fn product_min_max_fold_their_inputs() {
        let u: [&[f64]; 3] = [&[2.0, -1.0], &[3.0], &[0.5, 4.0]];
        let b = build(&PRODUCT, vec![("inputs", num(3.0))]);
        assert_eq!(outputs(&*b, &u, (0.0, 0.0))[0], [3.0, -12.0]);
        assert_eq!(
            outputs(&*build(&MIN, vec![("inputs", num(3.0))]), &u, (0.0, 0.0))[0],
            [0.5, -1.0]
        );
        assert_eq!(
            outputs(&*build(&MAX, vec![("inputs", num(3.0))]), &u, (0.0, 0.0))[0],
            [3.0, 4.0]
        );
        assert_eq!(
            outputs(&*build(&MAX, vec![]), &[&[1.0], &[-1.0]], (0.0, 0.0))[0],
            [1.0]
        );
        refuses(&PRODUCT, vec![("inputs", num(1.0))], "inputs", "≥ 2");
        refuses(&MIN, vec![("inputs", num(0.0))], "inputs", "≥ 2");
    }

    #[test]
    fn divide_faults_on_a_zero_divisor() {
        let b = build(&DIVIDE, vec![]);
        assert_eq!(
            outputs(&*b, &[&[3.0, 1.0], &[2.0]], (0.0, 0.0))[0],
            [1.5, 0.5]
        );
        assert_eq!(
            fault(&*b, &[&[1.0], &[0.0]]),
            "input `in2` is 0: division by zero"
        );
        assert_eq!(
            fault(&*b, &[&[1.0], &[1.0, 0.0]]),
            "input `in2[1]` is 0: division by zero"
        );
    }

    #[test]
    fn abs_sign_sqrt_are_element_wise() {
        let u: [&[f64]; 1] = [&[-2.0, 0.0, 9.0]];
        assert_eq!(
            outputs(&*build(&ABS, vec![]), &u, (0.0, 0.0))[0],
            [2.0, 0.0, 9.0]
        );
        assert_eq!(
            outputs(&*build(&SIGN, vec![]), &u, (0.0, 0.0))[0],
            [-1.0, 0.0, 1.0]
        );
        let sqrt = build(&SQRT, vec![]);
        assert_eq!(
            outputs(&*sqrt, &[&[0.0, 9.0, 2.25]], (0.0, 0.0))[0],
            [0.0, 3.0, 1.5]
        );
        assert_eq!(
            fault(&*sqrt, &[&[4.0, -0.5]]),
            "input `in[1]` is -0.5: sqrt needs a value ≥ 0"
        );
        assert_eq!(
            fault(&*sqrt, &[&[-1.0]]),
            "input `in` is -1: sqrt needs a value ≥ 0"
        );
    }

    #[test]
    fn trig_evaluates_every_function() {
        let cases: &[(&str, f64, f64)] = &[
            ("sin", std::f64::consts::FRAC_PI_2, 1.0),
            ("cos", std::f64::consts::PI, -1.0),
            ("tan", std::f64::consts::FRAC_PI_4, 1.0),
            ("asin", 1.0, std::f64::consts::FRAC_PI_2),
            ("acos", -1.0, std::f64::consts::PI),
            ("atan", 1.0, std::f64::consts::FRAC_PI_4),
            (
                "sinh",
                1.0,
                (std::f64::consts::E - 1.0 / std::f64::consts::E) / 2.0,
            ),
            (
                "cosh",
                1.0,
                (std::f64::consts::E + 1.0 / std::f64::consts::E) / 2.0,
            ),
            ("tanh", 0.0, 0.0),
            ("exp", 2.0, std::f64::consts::E * std::f64::consts::E),
            ("ln", std::f64::consts::E, 1.0),
            ("log10", 1000.0, 3.0),
        ];
        for &(name, u, expected) in cases {
            let b = build(&TRIG, vec![("fn", text(name))]);
            let y = outputs(&*b, &[&[u]], (0.0, 0.0))[0][0];
            assert!(
                (y - expected).abs() < 1e-12,
                "{name}({u}) = {y}, expected {expected}"
            );
        }
        assert_eq!(
            outputs(&*build(&TRIG, vec![]), &[&[0.0, 0.0]], (0.0, 0.0))[0],
            [0.0, 0.0]
        );
        refuses(&TRIG, vec![("fn", text("sine"))], "fn", "sin");
    }

    #[test]
    fn trig_faults_outside_the_domain() {
        let f = |name: &str, u: f64| fault(&*build(&TRIG, vec![("fn", text(name))]), &[&[u]]);
        assert_eq!(
            f("asin", 1.5),
            "input `in` is 1.5: asin needs a value in [−1, 1]"
        );
        assert_eq!(
            f("acos", -2.0),
            "input `in` is -2: acos needs a value in [−1, 1]"
        );
        assert_eq!(f("ln", 0.0), "input `in` is 0: ln needs a value > 0");
        assert_eq!(
            f("log10", -1.0),
            "input `in` is -1: log10 needs a value > 0"
        );
    }

    #[test]
    fn atan2_covers_the_quadrants_and_faults_at_the_origin() {
        let b = build(&ATAN2, vec![]);
        let y = outputs(&*b, &[&[1.0, 1.0, -1.0], &[1.0, -1.0, 0.0]], (0.0, 0.0))[0].clone();
        let pi = std::f64::consts::PI;
        crate::blocks::testing::assert_near(&y, &[pi / 4.0, 3.0 * pi / 4.0, -pi / 2.0]);
        assert_eq!(
            fault(&*b, &[&[0.0], &[0.0]]),
            "inputs `y` and `x` are both 0: atan2(0, 0) is undefined"
        );
        assert_eq!(
            fault(&*b, &[&[0.0], &[1.0, 0.0]]),
            "inputs `y` and `x[1]` are both 0: atan2(0, 0) is undefined"
        );
    }

    #[test]
    fn polynomial_uses_highest_power_first() {
        let b = build(&POLYNOMIAL, vec![("coeffs", list(&[2.0, -3.0, 1.0]))]);
        // 2u² − 3u + 1
        assert_eq!(
            outputs(&*b, &[&[0.0, 1.0, 2.0, -1.0]], (0.0, 0.0))[0],
            [1.0, 0.0, 3.0, 6.0]
        );
        refuses(&POLYNOMIAL, vec![("coeffs", list(&[]))], "coeffs", "empty");
    }

    #[test]
    fn lookup_interpolates_holds_and_extrapolates() {
        let params = |extra: &str| {
            vec![
                ("x", list(&[0.0, 1.0, 3.0])),
                ("y", list(&[0.0, 2.0, 3.0])),
                ("extrapolation", text(extra)),
            ]
        };
        let u: [&[f64]; 1] = [&[0.5, 1.0, 2.0, 5.0, -1.0]];
        assert_eq!(
            outputs(&*build(&LOOKUP_1D, params("hold")), &u, (0.0, 0.0))[0],
            [1.0, 2.0, 2.5, 3.0, 0.0]
        );
        assert_eq!(
            outputs(&*build(&LOOKUP_1D, params("linear")), &u, (0.0, 0.0))[0],
            [1.0, 2.0, 2.5, 4.0, -2.0]
        );
    }

    #[test]
    fn lookup_refuses_bad_tables() {
        let bad = |x: &[f64], y: &[f64], param: &str, words: &str| {
            refuses(
                &LOOKUP_1D,
                vec![("x", list(x)), ("y", list(y))],
                param,
                words,
            );
        };
        bad(
            &[0.0, 2.0, 1.0],
            &[0.0, 1.0, 2.0],
            "x",
            "`x[2]` = 1 follows 2",
        );
        bad(&[0.0, 1.0], &[0.0], "y", "`y` has 1 entries");
        bad(&[1.0], &[1.0], "x", "at least two");
    }

    #[test]
    fn expr_reads_named_inputs_and_time() {
        let b = build(
            &EXPR,
            vec![
                ("inputs", ParamValue::List(vec![text("a"), text("b")])),
                (
                    "expr",
                    ParamValue::List(vec![text("a*b + t"), text("max(a, b)"), num(4.0)]),
                ),
            ],
        );
        let names: Vec<String> = b.spec().inputs.into_iter().map(|p| p.name).collect();
        assert_eq!(names, ["a", "b"]);
        let y = outputs_at(&*b, &[&[2.0], &[3.0]], (0.5, 0.25), &[], &[], Wanted::All).unwrap();
        assert_eq!(y, [vec![6.5, 3.0, 4.0]]);
        let default = build(&EXPR, vec![("expr", text("2*u + 1"))]);
        assert_eq!(outputs(&*default, &[&[1.5]], (0.0, 0.0))[0], [4.0]);
    }

    #[test]
    fn expr_binds_the_diagram_parameters_as_values_and_keeps_its_text() {
        let scoped = |formula: &str| {
            let p = EXPR
                .params_with(vec![("expr", text(formula))], false)
                .unwrap()
                .with_scope(indexmap::IndexMap::from([
                    ("g".to_string(), 2.0),
                    ("g0".to_string(), 0.0),
                ]));
            (EXPR.build)(&p).unwrap()
        };
        assert_eq!(
            outputs(&*scoped("g*u + max(u, g)"), &[&[3.0]], (0.0, 0.0))[0],
            [9.0]
        );
        // the formula is compiled as written: a fault quotes it, not a rewritten text
        let msg = fault(&*scoped("u/g0"), &[&[1.0]]);
        assert!(msg.contains("`u/g0` evaluates to inf"), "{msg}");
    }

    #[test]
    fn expr_faults_on_a_non_finite_value() {
        let b = build(&EXPR, vec![("expr", text("1/u"))]);
        let msg = fault(&*b, &[&[0.0]]);
        assert!(msg.contains("`1/u` evaluates to inf"), "{msg}");
    }

    #[test]
    fn expr_refuses_bad_names_and_expressions() {
        let with_inputs = |names: ParamValue| vec![("inputs", names), ("expr", text("1"))];
        let names = |ns: &[&str]| ParamValue::List(ns.iter().map(|n| text(n)).collect());
        refuses(
            &EXPR,
            with_inputs(names(&["t"])),
            "inputs",
            "`t` is the time",
        );
        refuses(
            &EXPR,
            with_inputs(names(&["2x"])),
            "inputs",
            "not an identifier",
        );
        refuses(&EXPR, with_inputs(names(&["a", "a"])), "inputs", "twice");
        refuses(
            &EXPR,
            with_inputs(ParamValue::List(vec![num(1.0)])),
            "inputs",
            "must list names",
        );
        refuses(
            &EXPR,
            vec![("expr", text("2*v"))],
            "expr",
            "unknown name `v`",
        );
        refuses(&EXPR, vec![("expr", text("(u +"))], "expr", "cannot parse");
        refuses(
            &EXPR,
            vec![("expr", ParamValue::List(vec![]))],
            "expr",
            "empty list",
        );
        refuses(&EXPR, vec![], "expr", "needs parameter `expr`");
    }
}
