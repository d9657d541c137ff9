//! Arithmetic expressions: parameter formulas (`"1/m"`, `"speed_kmh/3.6"`) and the `expr` block.
//!
//! Parsing is done by [`evalexpr`]; its operator tree is then compiled into a small postfix
//! program over `f64` that evaluates without allocating, so the same expressions can run inside
//! the step loop. Every literal is a float (`1/2` is 0.5, not integer division).
//!
//! Available: `+ - * / % ^`, comparisons and `&& || !` (true = 1, false = 0), the constants
//! `pi` and `e`, and the functions listed in [`FUNCTIONS`].

use std::fmt;

use crate::blocks::emit::{Emitter, Num};
use evalexpr::{DefaultNumericTypes, Node, Operator, Value};

/// The most operands an expression may hold on its evaluation stack at once.
const MAX_STACK: usize = 64;
/// The stack of the expressions that fit in it (nearly all).
const SMALL_STACK: usize = 8;

/// A problem with an expression, in words meant for the diagram's author.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ExprError {
    /// What is wrong and, where possible, what would be right.
    pub message: String,
}

impl ExprError {
    fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// A built-in function: its name, its number of arguments (`None` = two or more) and a summary.
pub const FUNCTIONS: &[(&str, Option<usize>, &str)] = &[
    ("sin", Some(1), "sine (rad)"),
    ("cos", Some(1), "cosine (rad)"),
    ("tan", Some(1), "tangent (rad)"),
    ("asin", Some(1), "arc sine (rad)"),
    ("acos", Some(1), "arc cosine (rad)"),
    ("atan", Some(1), "arc tangent (rad)"),
    (
        "atan2",
        Some(2),
        "atan2(y, x), four-quadrant arc tangent (rad)",
    ),
    ("sinh", Some(1), "hyperbolic sine"),
    ("cosh", Some(1), "hyperbolic cosine"),
    ("tanh", Some(1), "hyperbolic tangent"),
    ("exp", Some(1), "e^x"),
    ("ln", Some(1), "natural logarithm"),
    (
        "log",
        Some(1),
        "natural logarithm, as ln (as in C, Python and MATLAB)",
    ),
    ("log10", Some(1), "base-10 logarithm"),
    ("sqrt", Some(1), "square root"),
    ("abs", Some(1), "absolute value"),
    ("sign", Some(1), "-1, 0 or 1"),
    ("floor", Some(1), "largest integer not above x"),
    ("ceil", Some(1), "smallest integer not below x"),
    ("round", Some(1), "nearest integer, halves away from zero"),
    ("deg", Some(1), "radians to degrees"),
    ("rad", Some(1), "degrees to radians"),
    ("pow", Some(2), "pow(x, y) = x^y"),
    ("hypot", Some(2), "hypot(x, y) = sqrt(x² + y²)"),
    ("min", None, "smallest argument"),
    ("max", None, "largest argument"),
    ("if", Some(3), "if(c, a, b): a where c ≠ 0, else b"),
    ("clamp", Some(3), "clamp(x, lo, hi): x limited to [lo, hi]"),
    (
        "polyroot",
        None,
        "polyroot(y, lo, hi, c_n, …, c_0): the x in [lo, hi] where the polynomial \
         c_n xⁿ + … + c_0 equals y (bisection to machine precision; NaN when [lo, hi] holds no sign change)",
    ),
];

/// Named constants, looked up after the caller's own names.
const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

/// The expression language in a few lines: operators, constants and every function with its
/// summary (`blocksim blocks expr` prints it).
pub fn reference() -> String {
    let mut text = String::from(
        "operators: + - * / % (remainder, with the sign of the left side) ^ (power), \
         comparisons < <= == != >= > and && || ! (true = 1, false = 0); every literal is a \
         float\nconditional: if(c, a, b) (C's `c ? a : b` is not part of the language)\n\
         constants:\n",
    );
    for (name, value) in CONSTANTS {
        text.push_str(&format!("  {name:<10} {value}\n"));
    }
    text.push_str("functions:\n");
    for (name, _, summary) in FUNCTIONS {
        text.push_str(&format!("  {name:<10} {summary}\n"));
    }
    text
}

/// Whether `name` is one of the expressions' built-in constants (`pi`, `e`).
pub fn is_constant(name: &str) -> bool {
    CONSTANTS.iter().any(|(n, _)| *n == name)
}

/// A built-in function of one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unary {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Arc sine.
    Asin,
    /// Arc cosine.
    Acos,
    /// Arc tangent.
    Atan,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
    /// Hyperbolic tangent.
    Tanh,
    /// E^x.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Base-10 logarithm.
    Log10,
    /// Square root.
    Sqrt,
    /// Absolute value.
    Abs,
    /// −1, 0 or 1 ([`sign`]).
    Sign,
    /// Largest integer not above.
    Floor,
    /// Smallest integer not below.
    Ceil,
    /// Nearest integer, halves away from zero.
    Round,
    /// Radians to degrees.
    Deg,
    /// Degrees to radians.
    Rad,
    /// −x.
    Neg,
}

impl Unary {
    /// Every function, in declaration order (`ALL[f as usize] == f`).
    pub(crate) const ALL: [Unary; 21] = [
        Unary::Sin,
        Unary::Cos,
        Unary::Tan,
        Unary::Asin,
        Unary::Acos,
        Unary::Atan,
        Unary::Sinh,
        Unary::Cosh,
        Unary::Tanh,
        Unary::Exp,
        Unary::Ln,
        Unary::Log10,
        Unary::Sqrt,
        Unary::Abs,
        Unary::Sign,
        Unary::Floor,
        Unary::Ceil,
        Unary::Round,
        Unary::Deg,
        Unary::Rad,
        Unary::Neg,
    ];

    /// The function's value at `x`.
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Unary::Sin => x.sin(),
            Unary::Cos => x.cos(),
            Unary::Tan => x.tan(),
            Unary::Asin => x.asin(),
            Unary::Acos => x.acos(),
            Unary::Atan => x.atan(),
            Unary::Sinh => x.sinh(),
            Unary::Cosh => x.cosh(),
            Unary::Tanh => x.tanh(),
            Unary::Exp => x.exp(),
            Unary::Ln => x.ln(),
            Unary::Log10 => x.log10(),
            Unary::Sqrt => x.sqrt(),
            Unary::Abs => x.abs(),
            Unary::Sign => sign(x),
            Unary::Floor => x.floor(),
            Unary::Ceil => x.ceil(),
            Unary::Round => x.round(),
            Unary::Deg => x.to_degrees(),
            Unary::Rad => x.to_radians(),
            Unary::Neg => -x,
        }
    }
}

/// An operator or built-in function of two numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Binary {
    /// `a + b`.
    Add,
    /// `a − b`.
    Sub,
    /// `a · b`.
    Mul,
    /// `a / b`.
    Div,
    /// Remainder, with the sign of a.
    Rem,
    /// a^b.
    Pow,
    /// a == b (1 or 0).
    Eq,
    /// a != b.
    Ne,
    /// a > b.
    Gt,
    /// a < b.
    Lt,
    /// a >= b.
    Ge,
    /// a <= b.
    Le,
    /// a ≠ 0 and b ≠ 0.
    And,
    /// a ≠ 0 or b ≠ 0.
    Or,
    /// atan2(a, b).
    Atan2,
    /// hypot(a, b).
    Hypot,
    /// Rust's `f64::min` (a NaN loses).
    Min,
    /// Rust's `f64::max` (a NaN loses).
    Max,
}

impl Binary {
    /// Every operation, in declaration order (`ALL[b as usize] == b`).
    pub(crate) const ALL: [Binary; 18] = [
        Binary::Add,
        Binary::Sub,
        Binary::Mul,
        Binary::Div,
        Binary::Rem,
        Binary::Pow,
        Binary::Eq,
        Binary::Ne,
        Binary::Gt,
        Binary::Lt,
        Binary::Ge,
        Binary::Le,
        Binary::And,
        Binary::Or,
        Binary::Atan2,
        Binary::Hypot,
        Binary::Min,
        Binary::Max,
    ];

    /// The operation's value on `a` and `b` (comparisons and logic give 1 or 0).
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Binary::Add => a + b,
            Binary::Sub => a - b,
            Binary::Mul => a * b,
            Binary::Div => a / b,
            Binary::Rem => a % b,
            Binary::Pow => a.powf(b),
            Binary::Eq => truth(a == b),
            Binary::Ne => truth(a != b),
            Binary::Gt => truth(a > b),
            Binary::Lt => truth(a < b),
            Binary::Ge => truth(a >= b),
            Binary::Le => truth(a <= b),
            Binary::And => truth(a != 0.0 && b != 0.0),
            Binary::Or => truth(a != 0.0 || b != 0.0),
            Binary::Atan2 => a.atan2(b),
            Binary::Hypot => a.hypot(b),
            Binary::Min => a.min(b),
            Binary::Max => a.max(b),
        }
    }
}

/// A call of a built-in function.
#[derive(Debug, Clone, Copy)]
enum Func {
    Unary(Unary),
    Binary(Binary),
    Min,
    Max,
    If,
    Clamp,
    PolyRoot,
}

/// One instruction of an expression's postfix program.
#[derive(Debug, Clone, Copy)]
enum Op {
    /// Push a number.
    Const(f64),
    /// Push variable `i` of the slice given to [`Expr::eval`].
    Var(usize),
    /// Negate the top.
    Neg,
    /// The top's logical negation (1 where it is 0, else 0).
    Not,
    /// Replace the top two (left below right) by the operation's value.
    Binary(Binary),
    /// Replace the top `n` (the first argument deepest) by the function's value.
    Call(Func, usize),
}

/// What a variable name of an expression stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Binding {
    /// The value at this index of the slice given to [`Expr::eval`] (an input, the time).
    Slot(usize),
    /// A value fixed when the expression is compiled (a diagram parameter).
    Value(f64),
}

/// A compiled expression: evaluate it with [`Expr::eval`] against a slice of variable values.
#[derive(Debug, Clone)]
pub struct Expr {
    ops: Vec<Op>,
    /// The deepest the evaluation stack gets.
    depth: usize,
    source: String,
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

/// Every identifier that `source` reads as a variable (not functions), in order of appearance.
pub fn variables(source: &str) -> Result<Vec<String>, ExprError> {
    let tree = parse_tree(source)?;
    let mut names: Vec<String> = Vec::new();
    for name in tree.iter_variable_identifiers() {
        if !names.iter().any(|n| n == name) {
            names.push(name.to_string());
        }
    }
    Ok(names)
}

/// The longest expression accepted (bytes).
pub const MAX_EXPR_BYTES: usize = 4096;
/// The most operators one expression may hold: the parser recurses per operator, so a
/// 30 000-term sum would overflow the stack.
pub const MAX_EXPR_OPERATORS: usize = 1000;

/// The most parsed expressions a thread keeps (see [`parse_tree`]).
const PARSED_KEPT: usize = 4096;

thread_local! {
    /// Expressions this thread has parsed, by source: the runs of a sweep resolve the same
    /// diagram again and again, and parsing is most of what resolving an expression costs.
    static PARSED: std::cell::RefCell<std::collections::HashMap<String, Node<DefaultNumericTypes>>> =
        std::cell::RefCell::default();
}

/// The operator tree of `source`, parsed once per thread (an error is not kept).
fn parse_tree(source: &str) -> Result<Node<DefaultNumericTypes>, ExprError> {
    if let Some(tree) = PARSED.with(|parsed| parsed.borrow().get(source).cloned()) {
        return Ok(tree);
    }
    let tree = parse_fresh(source)?;
    PARSED.with(|parsed| {
        let mut parsed = parsed.borrow_mut();
        if parsed.len() >= PARSED_KEPT {
            parsed.clear();
        }
        parsed.insert(source.to_string(), tree.clone());
    });
    Ok(tree)
}

/// Parses `source` into its operator tree, within the size limits.
fn parse_fresh(source: &str) -> Result<Node<DefaultNumericTypes>, ExprError> {
    if source.trim().is_empty() {
        return Err(ExprError::new("empty expression"));
    }
    let shown = || {
        let cut: String = source.chars().take(40).collect();
        if cut.len() < source.len() {
            format!("{cut}…")
        } else {
            cut
        }
    };
    if source.len() > MAX_EXPR_BYTES {
        return Err(ExprError::new(format!(
            "expression `{}` has {} bytes, more than the limit of {MAX_EXPR_BYTES}; split it over several parameters or blocks",
            shown(),
            source.len()
        )));
    }
    let operators = source
        .chars()
        .filter(|c| "+-*/%^<>=!&|,".contains(*c))
        .count();
    if operators > MAX_EXPR_OPERATORS {
        return Err(ExprError::new(format!(
            "expression `{}` has {operators} operators, more than the limit of {MAX_EXPR_OPERATORS}; split it over several parameters or blocks",
            shown()
        )));
    }
    if source.contains('?') {
        return Err(ExprError::new(format!(
            "`{}`: `c ? a : b` (C's conditional) is not part of the expressions; write `if(c, a, b)`, e.g. `if(u > 0, 1, 0)`",
            shown()
        )));
    }
    evalexpr::build_operator_tree::<DefaultNumericTypes>(source)
        .map_err(|e| ExprError::new(format!("cannot parse expression `{source}`: {e}")))
}

impl Expr {
    /// Compiles `source`; `lookup` binds a variable name to a slot of the slice later given to
    /// [`Expr::eval`] or to a fixed value, or returns `None` when the name is unknown (then the
    /// constants are tried). `known` lists the names that exist, for the suggestion in an
    /// unknown-name error.
    pub fn compile(
        source: &str,
        lookup: &dyn Fn(&str) -> Option<Binding>,
        known: &[&str],
    ) -> Result<Expr, ExprError> {
        let tree = parse_tree(source)?;
        let mut ops = Vec::new();
        compile_node(&tree, lookup, known, &mut ops)?;
        if ops.is_empty() {
            return Err(ExprError::new(format!(
                "expression `{source}` computes no value"
            )));
        }
        let Some(depth) = max_depth(&ops) else {
            return Err(ExprError::new(format!(
                "expression `{source}` is malformed: an operator lacks an operand"
            )));
        };
        if depth > MAX_STACK {
            return Err(ExprError::new(format!(
                "expression `{source}` is nested too deeply ({depth} pending operands, at most {MAX_STACK})"
            )));
        }
        Ok(Expr {
            ops,
            depth,
            source: source.to_string(),
        })
    }

    /// Compiles and evaluates an expression that reads no variables but the given names.
    pub fn evaluate(source: &str, names: &[&str], values: &[f64]) -> Result<f64, ExprError> {
        let lookup = |n: &str| names.iter().position(|k| *k == n).map(Binding::Slot);
        let expr = Expr::compile(source, &lookup, names)?;
        Ok(expr.eval(values))
    }

    /// The expression as arithmetic ([`crate::blocks::emit`]), `vars[i]` standing for the
    /// variable that `lookup` mapped to `i`; `None` when it calls `polyroot` (a bisection, not
    /// straight-line arithmetic).
    pub fn emit(&self, e: &mut dyn Emitter, vars: &[Num]) -> Option<Num> {
        let mut stack: Vec<Num> = Vec::with_capacity(self.depth);
        for op in &self.ops {
            let v = match *op {
                Op::Const(c) => e.constant(c),
                Op::Var(i) => match vars.get(i) {
                    Some(&v) => v,
                    None => e.constant(f64::NAN),
                },
                Op::Neg => {
                    let a = stack.pop()?;
                    e.unary(Unary::Neg, a)
                }
                Op::Not => {
                    let (a, zero) = (stack.pop()?, e.constant(0.0));
                    e.binary(Binary::Eq, a, zero)
                }
                Op::Binary(b) => {
                    let r = stack.pop()?;
                    let l = stack.pop()?;
                    e.binary(b, l, r)
                }
                Op::Call(func, n) => {
                    let args = stack.split_off(stack.len().checked_sub(n)?);
                    match func {
                        Func::Unary(f) => e.unary(f, args[0]),
                        Func::Binary(f) => e.binary(f, args[0], args[1]),
                        Func::Min | Func::Max => {
                            let (start, op) = match func {
                                Func::Min => (f64::INFINITY, Binary::Min),
                                _ => (f64::NEG_INFINITY, Binary::Max),
                            };
                            let start = e.constant(start);
                            args.iter().fold(start, |acc, &a| e.binary(op, acc, a))
                        }
                        Func::If => e.select(args[0], args[1], args[2]),
                        Func::Clamp => {
                            let low = e.binary(Binary::Max, args[0], args[1]);
                            e.binary(Binary::Min, low, args[2])
                        }
                        Func::PolyRoot => return None,
                    }
                }
            };
            stack.push(v);
        }
        stack.pop()
    }

    /// The text the expression was compiled from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The expression's value, `vars[i]` standing for the variable that `lookup` mapped to `i`.
    /// Allocation-free. An index outside `vars` reads as NaN (the caller sized `vars` wrongly).
    pub fn eval(&self, vars: &[f64]) -> f64 {
        // Most expressions need a few stack slots: zeroing those only is much cheaper.
        if self.depth <= SMALL_STACK {
            self.eval_in::<SMALL_STACK>(vars)
        } else {
            self.eval_in::<MAX_STACK>(vars)
        }
    }

    /// [`Expr::eval`] on a stack of `N ≥ depth` slots.
    #[inline]
    fn eval_in<const N: usize>(&self, vars: &[f64]) -> f64 {
        let mut stack = [0.0_f64; N];
        let mut top = 0usize;
        for op in &self.ops {
            match *op {
                Op::Const(c) => {
                    stack[top] = c;
                    top += 1;
                }
                Op::Var(i) => {
                    stack[top] = vars.get(i).copied().unwrap_or(f64::NAN);
                    top += 1;
                }
                Op::Neg => stack[top - 1] = -stack[top - 1],
                Op::Not => stack[top - 1] = truth(stack[top - 1] == 0.0),
                Op::Binary(b) => {
                    top -= 1;
                    stack[top - 1] = b.apply(stack[top - 1], stack[top]);
                }
                Op::Call(func, n) => {
                    let args = &stack[top - n..top];
                    let value = call(func, args);
                    top -= n;
                    stack[top] = value;
                    top += 1;
                }
            }
        }
        stack[0]
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

fn call(func: Func, args: &[f64]) -> f64 {
    match func {
        Func::Unary(f) => f.apply(args[0]),
        Func::Binary(f) => f.apply(args[0], args[1]),
        Func::Min => args
            .iter()
            .fold(f64::INFINITY, |acc, &a| Binary::Min.apply(acc, a)),
        Func::Max => args
            .iter()
            .fold(f64::NEG_INFINITY, |acc, &a| Binary::Max.apply(acc, a)),
        Func::If => {
            if args[0] != 0.0 {
                args[1]
            } else {
                args[2]
            }
        }
        Func::Clamp => args[0].max(args[1]).min(args[2]),
        Func::PolyRoot => polyroot(args[0], args[1], args[2], &args[3..]),
    }
}

/// The x in `[lo, hi]` where the polynomial `coeffs` (highest power first) equals `y`;
/// NaN when the bracket holds no sign change of `p(x) − y`.
pub fn polyroot(y: f64, lo: f64, hi: f64, coeffs: &[f64]) -> f64 {
    let f = |x: f64| horner(coeffs, x) - y;
    let (mut a, mut b) = (lo, hi);
    let (mut fa, fb) = (f(a), f(b));
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return f64::NAN;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 || (b - a).abs() <= 4.0 * f64::EPSILON * m.abs().max(1e-300) {
            return m;
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The polynomial `coeffs` (highest power first) at `x`, by Horner's rule.
pub fn horner(coeffs: &[f64], x: f64) -> f64 {
    coeffs.iter().fold(0.0, |acc, c| acc * x + c)
}

/// The deepest the evaluation stack gets, or `None` when an operator would find too few
/// operands or the program does not leave exactly one value (so [`Expr::eval`] cannot underflow).
fn max_depth(ops: &[Op]) -> Option<usize> {
    let (mut depth, mut max) = (0usize, 0usize);
    for op in ops {
        let (pops, pushes) = match op {
            Op::Const(_) | Op::Var(_) => (0, 1),
            Op::Neg | Op::Not => (1, 1),
            Op::Binary(_) => (2, 1),
            Op::Call(_, n) => (*n, 1),
        };
        depth = depth.checked_sub(pops)? + pushes;
        max = max.max(depth);
    }
    (depth == 1).then_some(max)
}

fn compile_node(
    node: &Node<DefaultNumericTypes>,
    lookup: &dyn Fn(&str) -> Option<Binding>,
    known: &[&str],
    ops: &mut Vec<Op>,
) -> Result<(), ExprError> {
    let children = node.children();
    let binary = |b: Binary| Some(Op::Binary(b));
    let op = match node.operator() {
        Operator::RootNode => {
            return match children {
                [] => Ok(()),
                [only] => compile_node(only, lookup, known, ops),
                _ => Err(ExprError::new("unexpected list of values")),
            };
        }
        Operator::Const { value } => {
            ops.push(Op::Const(constant(value)?));
            return Ok(());
        }
        Operator::VariableIdentifierRead { identifier } => {
            ops.push(variable(identifier, lookup, known)?);
            return Ok(());
        }
        Operator::FunctionIdentifier { identifier } => {
            return compile_call(identifier, children, lookup, known, ops);
        }
        Operator::Neg => Some(Op::Neg),
        Operator::Not => Some(Op::Not),
        Operator::Add => binary(Binary::Add),
        Operator::Sub => binary(Binary::Sub),
        Operator::Mul => binary(Binary::Mul),
        Operator::Div => binary(Binary::Div),
        Operator::Mod => binary(Binary::Rem),
        Operator::Exp => binary(Binary::Pow),
        Operator::Eq => binary(Binary::Eq),
        Operator::Neq => binary(Binary::Ne),
        Operator::Gt => binary(Binary::Gt),
        Operator::Lt => binary(Binary::Lt),
        Operator::Geq => binary(Binary::Ge),
        Operator::Leq => binary(Binary::Le),
        Operator::And => binary(Binary::And),
        Operator::Or => binary(Binary::Or),
        other => {
            return Err(ExprError::new(format!(
                "`{other}` is not allowed here: an expression computes one number \
                 (arithmetic, comparisons, functions)"
            )));
        }
    };
    for child in children {
        compile_node(child, lookup, known, ops)?;
    }
    ops.extend(op);
    Ok(())
}

fn constant(value: &Value<DefaultNumericTypes>) -> Result<f64, ExprError> {
    match value {
        Value::Float(f) => Ok(*f),
        Value::Int(i) => Ok(*i as f64),
        Value::Boolean(b) => Ok(truth(*b)),
        other => Err(ExprError::new(format!(
            "`{other}` is not a number; expressions compute numbers only"
        ))),
    }
}

fn variable(
    name: &str,
    lookup: &dyn Fn(&str) -> Option<Binding>,
    known: &[&str],
) -> Result<Op, ExprError> {
    match lookup(name) {
        Some(Binding::Slot(i)) => return Ok(Op::Var(i)),
        Some(Binding::Value(x)) => return Ok(Op::Const(x)),
        None => {}
    }
    if let Some((_, c)) = CONSTANTS.iter().find(|(n, _)| *n == name) {
        return Ok(Op::Const(*c));
    }
    let mut candidates: Vec<&str> = known.to_vec();
    candidates.extend(CONSTANTS.iter().map(|(n, _)| *n));
    Err(ExprError::new(format!(
        "unknown name `{name}`{}",
        crate::suggest::did_you_mean(name, candidates.iter().copied())
    )))
}

fn flatten_args(node: &Node<DefaultNumericTypes>) -> Vec<&Node<DefaultNumericTypes>> {
    match (node.operator(), node.children()) {
        (Operator::RootNode, [only]) => flatten_args(only),
        (Operator::Tuple, items) => items.iter().collect(),
        _ => vec![node],
    }
}

fn compile_call(
    name: &str,
    children: &[Node<DefaultNumericTypes>],
    lookup: &dyn Fn(&str) -> Option<Binding>,
    known: &[&str],
    ops: &mut Vec<Op>,
) -> Result<(), ExprError> {
    let Some(&(_, arity, _)) = FUNCTIONS.iter().find(|(n, _, _)| *n == name) else {
        let hint = match name {
            "mod" | "rem" | "fmod" => {
                "; the remainder is the operator `%` (`x % y`, with the sign of x)".to_string()
            }
            _ => crate::suggest::did_you_mean(name, FUNCTIONS.iter().map(|f| f.0)),
        };
        return Err(ExprError::new(format!("unknown function `{name}`{hint}")));
    };
    let args: Vec<_> = children.iter().flat_map(flatten_args).collect();
    let n = args.len();
    let arity_ok = match arity {
        Some(k) => n == k,
        None if name == "polyroot" => n >= 4,
        None => n >= 2,
    };
    if !arity_ok {
        let wanted = match arity {
            Some(k) => format!("{k}"),
            None if name == "polyroot" => "at least 4".to_string(),
            None => "at least 2".to_string(),
        };
        return Err(ExprError::new(format!(
            "function `{name}` takes {wanted} argument(s), got {n}"
        )));
    }
    for arg in &args {
        compile_node(arg, lookup, known, ops)?;
    }
    let func = match name {
        "sin" => Func::Unary(Unary::Sin),
        "cos" => Func::Unary(Unary::Cos),
        "tan" => Func::Unary(Unary::Tan),
        "asin" => Func::Unary(Unary::Asin),
        "acos" => Func::Unary(Unary::Acos),
        "atan" => Func::Unary(Unary::Atan),
        "sinh" => Func::Unary(Unary::Sinh),
        "cosh" => Func::Unary(Unary::Cosh),
        "tanh" => Func::Unary(Unary::Tanh),
        "exp" => Func::Unary(Unary::Exp),
        "ln" | "log" => Func::Unary(Unary::Ln),
        "log10" => Func::Unary(Unary::Log10),
        "sqrt" => Func::Unary(Unary::Sqrt),
        "abs" => Func::Unary(Unary::Abs),
        "sign" => Func::Unary(Unary::Sign),
        "floor" => Func::Unary(Unary::Floor),
        "ceil" => Func::Unary(Unary::Ceil),
        "round" => Func::Unary(Unary::Round),
        "deg" => Func::Unary(Unary::Deg),
        "rad" => Func::Unary(Unary::Rad),
        "atan2" => Func::Binary(Binary::Atan2),
        "pow" => Func::Binary(Binary::Pow),
        "hypot" => Func::Binary(Binary::Hypot),
        "min" => Func::Min,
        "max" => Func::Max,
        "if" => Func::If,
        "clamp" => Func::Clamp,
        _ => Func::PolyRoot,
    };
    ops.push(Op::Call(func, n));
    Ok(())
}

/// −1, 0 or 1 by the sign of `x` (0 at ±0, NaN stays NaN), as Simulink's Sign block.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(src: &str, names: &[&str], values: &[f64]) -> f64 {
        Expr::evaluate(src, names, values).unwrap()
    }

    #[test]
    fn the_operation_tables_list_each_variant_at_its_index() {
        assert!(Unary::ALL.iter().enumerate().all(|(i, &f)| f as usize == i));
        assert!(
            Binary::ALL
                .iter()
                .enumerate()
                .all(|(i, &b)| b as usize == i)
        );
    }

    #[test]
    fn literals_are_floats() {
        assert_eq!(eval("1/2", &[], &[]), 0.5);
        assert_eq!(eval("36e5", &[], &[]), 3.6e6);
    }

    #[test]
    fn precedence_and_functions() {
        assert_eq!(eval("-x^2", &["x"], &[3.0]), -9.0);
        assert_eq!(eval("2 + 3 * 4", &[], &[]), 14.0);
        assert_eq!(eval("atan2(1, 1) * 4", &[], &[]), std::f64::consts::PI);
        assert_eq!(eval("max(1, 5, 3) - min(4, 2)", &[], &[]), 3.0);
        assert_eq!(eval("if(x > 1, 10, 20)", &["x"], &[2.0]), 10.0);
        assert_eq!(eval("clamp(5, 0, 1)", &[], &[]), 1.0);
        assert!((eval("deg(pi)", &[], &[]) - 180.0).abs() < 1e-12);
    }

    #[test]
    fn polyroot_solves_a_cubic() {
        // x³ − 2 = 0 on [0, 2]
        let x = eval("polyroot(2, 0, 2, 1, 0, 0, 0)", &[], &[]);
        assert!((x - 2f64.cbrt()).abs() < 1e-14);
        assert!(eval("polyroot(100, 0, 1, 1, 0)", &[], &[]).is_nan());
    }

    #[test]
    fn unknown_names_are_suggested() {
        let err = Expr::evaluate("spead * 2", &["speed"], &[1.0]).unwrap_err();
        assert!(
            err.message.contains("unknown name `spead`"),
            "{}",
            err.message
        );
        assert!(err.message.contains("speed"), "{}", err.message);
        let err = Expr::evaluate("sinn(1)", &[], &[]).unwrap_err();
        assert!(
            err.message.contains("did you mean `sin`"),
            "{}",
            err.message
        );
    }

    #[test]
    fn wrong_arity_and_assignment_are_refused() {
        assert!(Expr::evaluate("atan2(1)", &[], &[]).is_err());
        assert!(Expr::evaluate("a = 1", &["a"], &[0.0]).is_err());
        assert!(Expr::evaluate("", &[], &[]).is_err());
        assert!(Expr::evaluate("(1 +", &[], &[]).is_err());
    }

    #[test]
    fn operators_without_operands_are_refused_not_evaluated() {
        // found by fuzzing: evalexpr parses "/3" as a division with one operand
        for src in ["/3", "*x", "3 /", "-"] {
            assert!(
                Expr::evaluate(src, &["x"], &[1.0]).is_err(),
                "`{src}` was accepted"
            );
        }
    }

    #[test]
    fn the_traps_a_new_user_met_are_named() {
        // log is the natural logarithm, as in C, Python and MATLAB
        assert_eq!(eval("log(e)", &[], &[]), 1.0);
        let err = |src: &str, names: &[&str]| {
            let lookup = |n: &str| names.iter().position(|k| *k == n).map(Binding::Slot);
            Expr::compile(src, &lookup, names).unwrap_err().message
        };
        let ternary = err("u > 0 ? 1 : 0", &["u"]);
        assert!(ternary.contains("if(c, a, b)"), "{ternary}");
        let modulo = err("mod(u, 2)", &["u"]);
        assert!(modulo.contains("`%`"), "{modulo}");
        assert!(is_constant("e") && is_constant("pi") && !is_constant("u"));
    }

    #[test]
    fn variables_are_listed_once() {
        assert_eq!(variables("a + b * a + sin(c)").unwrap(), ["a", "b", "c"]);
    }
}
