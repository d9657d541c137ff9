//! Primitive blocks: continuous-time dynamics, whose states the solver integrates.
//!
//! `state_space` and `transfer_fn` share one linear time-invariant system,
//! ẋ = A x + B u, y = C x + D u; a transfer function is realised in controllable canonical
//! form (MATLAB's `tf2ss`). A block whose output does not read its input (D = 0, an integrator)
//! declares no feedthrough, so it breaks algebraic loops.

use super::emit::{Emitter, Num};
use super::nonlinear::ordered_as;
use super::params::BuildError;
use super::params::typed::{Count, Matrix, Positive};
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Direction, EventAction, Family, Fault,
    Feedthrough, Inline, Outputs, PortSpec,
};

/// The continuous block types.
pub const TYPES: &[BlockType] = &[INTEGRATOR, STATE_SPACE, TRANSFER_FN, DERIVATIVE];

crate::param_choice! {
    /// Which crossings of a resettable integrator's input `reset` through zero reset it.
    pub(crate) enum Reset { None = "none", Rising = "rising", Falling = "falling", Either = "either" }
}

impl Reset {
    /// The crossing direction that resets (`None`: no reset input).
    pub(crate) fn direction(self) -> Option<Direction> {
        match self {
            Reset::None => None,
            Reset::Rising => Some(Direction::Rising),
            Reset::Falling => Some(Direction::Falling),
            Reset::Either => Some(Direction::Either),
        }
    }
}

crate::block_params! {
    /// The `reset` parameter of the blocks with a resettable integrator.
    pub(crate) struct ResetParams {
        reset: Reset = none, "", "which crossings of the input `reset` through zero reset the state";
    }
}

/// Two optional limits `(name, value)` (±∞ when absent), checked to be ordered.
pub(crate) fn ordered_limits(
    lower: (&str, Option<f64>),
    upper: (&str, Option<f64>),
) -> Result<(f64, f64), BuildError> {
    let limits = (
        lower.1.unwrap_or(f64::NEG_INFINITY),
        upper.1.unwrap_or(f64::INFINITY),
    );
    ordered_as((lower.0, limits.0), (upper.0, limits.1))?;
    Ok(limits)
}

crate::block_params! {
    /// The parameters of `integrator`.
    struct IntegratorParams {
        x0: Vec<f64> = 0.0, "-", "initial state (a list for a vector)";
        lower: Option<f64>, "-", "lower state limit (none when absent)";
        upper: Option<f64>, "-", "upper state limit (none when absent)";
        ..reset: ResetParams;
    }
}

/// `integrator`: x' = in, optionally limited.
pub const INTEGRATOR: BlockType = BlockType {
    name: "integrator",
    family: Family::Continuous,
    summary: "Integrates its input, optionally between limits",
    doc: "ẋ = in, out = x, x(0) = x0; the width is the length of x0. With `lower` and/or \
          `upper`, the derivative is zeroed while the state is at a limit and the input pushes \
          outward, and the output is clamped to the limits. With `reset` other than none, a \
          crossing of the input `reset` in that direction is an event (located in time under a \
          variable-step method or `zero_crossing: true`) at which the state takes the input \
          `x0` (the parameter `x0` when that input is unconnected, scalar integrators only); \
          the output `state` is the state without feedthrough (Simulink's state port), so \
          `x0` may depend on it without an algebraic loop.\n\
          Simulink: Integrator (Limit output, External reset, Show state port); bdsim: \
          Integrator(min, max).",
    params: IntegratorParams::SPECS,
    build: |p| {
        let q = IntegratorParams::read(p)?;
        let x0 = q.x0;
        if x0.is_empty() {
            return Err(BuildError::param(
                "x0",
                "`x0` is empty; give one initial value per state",
            ));
        }
        let (lower, upper) = ordered_limits(("lower", q.lower), ("upper", q.upper))?;
        if let Some((i, v)) = x0
            .iter()
            .enumerate()
            .find(|(_, v)| !(lower..=upper).contains(*v))
        {
            return Err(BuildError::param(
                "x0",
                format!("`x0[{i}]` = {v} lies outside the limits [{lower}, {upper}]"),
            ));
        }
        let reset = q.reset.reset.direction();
        Ok(Box::new(Integrator {
            x0,
            lower,
            upper,
            reset,
        }))
    },
};

/// The value an unconnected `x0` input of a resettable integrator holds: "take the parameter".
/// Finite, so the engine's checks of every signal pass; no model computes it.
const X0_UNCONNECTED: f64 = f64::MAX;

#[derive(Debug)]
struct Integrator {
    x0: Vec<f64>,
    lower: f64,
    upper: f64,
    /// Which crossings of the `reset` input reset the state (`None`: no reset ports).
    reset: Option<Direction>,
}

impl Block for Integrator {
    fn spec(&self) -> BlockSpec {
        let n = self.x0.len();
        let mut inputs = vec![PortSpec::new("in", n, "-/s", "rate of change of the state")];
        let mut outputs = vec![PortSpec::new("out", n, "-", "the state, within the limits")];
        if self.reset.is_some() {
            inputs.push(PortSpec::new(
                "reset",
                1,
                "-",
                "trigger: a crossing of zero resets",
            ));
            let mut x0 = PortSpec::new("x0", n, "-", "the state taken at a reset");
            if n == 1 {
                x0.default = Some(X0_UNCONNECTED);
            }
            inputs.push(x0);
            outputs.push(PortSpec::new("state", n, "-", "the state (no feedthrough)"));
        }
        BlockSpec {
            inputs,
            outputs,
            n_states: n,
            n_discrete: 0,
            feedthrough: Feedthrough::None,
        }
    }

    /// The reset trigger, when resettable; then per element the upper limit, when finite,
    /// and the lower one: `x − limit` while free, and the input while held at the limit (its
    /// sign change releases the state), so each function's side is its mode.
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        let n = self.x0.len();
        usize::from(self.reset.is_some())
            + n * (usize::from(self.upper.is_finite()) + usize::from(self.lower.is_finite()))
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        if self.reset.is_some() {
            z[0] = ctx.u.port(1)[0];
        }
        for (i, (&x, &u)) in ctx.x.iter().zip(ctx.u.port(0)).enumerate() {
            if let Some(k) = self.upper_function(i) {
                z[k] = if ctx.held(k) == Some(true) {
                    u
                } else {
                    x - self.upper
                };
            }
            if let Some(k) = self.lower_function(i) {
                z[k] = if ctx.held(k) == Some(false) {
                    u
                } else {
                    x - self.lower
                };
            }
        }
    }

    fn zero_crossing(&self, k: usize) -> Crossing {
        match self.reset {
            Some(direction) if k == 0 => Crossing::acting("reset", direction),
            _ if Some(k) == self.upper_function(self.element_of(k)) => {
                Crossing::mode_change("upper")
            }
            _ => Crossing::mode_change("lower"),
        }
    }

    /// A reset; or a limit reached (its mode was not held there): the state is put exactly
    /// onto it, so that leaving it later starts from the limit itself.
    fn on_event(&self, k: usize, ctx: &Context, x: &mut [f64]) -> EventAction {
        if self.reset.is_none() || k > 0 {
            let i = self.element_of(k);
            if Some(k) == self.upper_function(i) && ctx.held(k) != Some(true) {
                x[i] = self.upper;
            } else if Some(k) == self.lower_function(i) && ctx.held(k) != Some(false) {
                x[i] = self.lower;
            }
            return EventAction::Continue;
        }
        for (i, (xi, &v)) in x.iter_mut().zip(ctx.u.port(2)).enumerate() {
            let v = if v == X0_UNCONNECTED { self.x0[i] } else { v };
            *xi = v.max(self.lower).min(self.upper);
        }
        EventAction::Continue
    }

    fn initial_state(&self, x0: &mut [f64], _xd0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        for (i, (out, &x)) in y.port(0).iter_mut().zip(ctx.x).enumerate() {
            *out = match self.held_limit(ctx, i) {
                Some(Some(limit)) => limit,
                Some(None) => x,
                None => x.max(self.lower).min(self.upper),
            };
        }
        if self.reset.is_some() {
            y.port(1).copy_from_slice(ctx.x);
        }
        Ok(())
    }

    /// Without limits or reset the output is the state itself.
    fn inline(&self) -> Option<Inline<'_>> {
        self.is_plain().then_some(Inline::ContinuousState)
    }

    /// Without limits or reset the derivative is the input itself.
    fn emit_derivatives(
        &self,
        _e: &mut dyn Emitter,
        x: &[Num],
        inputs: &[Num],
    ) -> Option<Vec<Num>> {
        self.is_plain().then(|| inputs[..x.len()].to_vec())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        for (i, ((d, &x), &u)) in dx.iter_mut().zip(ctx.x).zip(ctx.u.port(0)).enumerate() {
            let stopped = match self.held_limit(ctx, i) {
                Some(at) => at.is_some(),
                None => (x >= self.upper && u > 0.0) || (x <= self.lower && u < 0.0),
            };
            *d = if stopped { 0.0 } else { u };
        }
        Ok(())
    }
}

impl Integrator {
    /// Whether it has neither limits nor a reset: `out = x`, `ẋ = in`.
    fn is_plain(&self) -> bool {
        self.reset.is_none() && self.lower == f64::NEG_INFINITY && self.upper == f64::INFINITY
    }

    /// The zero-crossing function of element `i`'s upper limit, when it has one.
    fn upper_function(&self, i: usize) -> Option<usize> {
        let first = usize::from(self.reset.is_some());
        self.upper.is_finite().then_some(first + i)
    }

    /// The zero-crossing function of element `i`'s lower limit, when it has one.
    fn lower_function(&self, i: usize) -> Option<usize> {
        let first =
            usize::from(self.reset.is_some()) + self.x0.len() * usize::from(self.upper.is_finite());
        self.lower.is_finite().then_some(first + i)
    }

    /// The element a limit function `k` belongs to.
    fn element_of(&self, k: usize) -> usize {
        (k - usize::from(self.reset.is_some())) % self.x0.len()
    }

    /// Element `i`'s mode when its limits' modes are held: `Some(Some(limit))` held at a
    /// limit, `Some(None)` free between them; `None` when not held (decided from the state and
    /// input at each evaluation, as a fixed step without `zero_crossing` does).
    fn held_limit(&self, ctx: &Context, i: usize) -> Option<Option<f64>> {
        let upper = self.upper_function(i).map(|k| ctx.held(k));
        let lower = self.lower_function(i).map(|k| ctx.held(k));
        match (upper, lower) {
            (Some(None), _) | (_, Some(None)) | (None, None) => None,
            (Some(Some(true)), _) => Some(Some(self.upper)),
            (_, Some(Some(false))) => Some(Some(self.lower)),
            _ => Some(None),
        }
    }
}

/// A linear time-invariant system ẋ = A x + B u, y = C x + D u, matrices as rows.
#[derive(Debug)]
struct Lti {
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    /// `None` when D is zero: then the output reads no input (no feedthrough).
    d: Option<Vec<Vec<f64>>>,
    x0: Vec<f64>,
    /// Input width (B may have no rows when there is no state).
    m: usize,
    /// What its input and output are, for the catalogue.
    port_docs: (&'static str, &'static str),
}

/// The port docs of a state-space system and of a transfer function.
const STATE_SPACE_PORTS: (&str, &str) = ("input vector u", "output vector y = C x + D u");
const TRANSFER_FN_PORTS: (&str, &str) = ("input u", "output y, Y(s) = num(s)/den(s)·U(s)");

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

impl Lti {
    /// The controllable canonical realisation of num(s)/den(s) (highest power first,
    /// `den[0] ≠ 0`, `num.len() ≤ den.len()`).
    fn controllable(num: &[f64], den: &[f64]) -> Self {
        let n = den.len() - 1;
        // a₁ … aₙ and b₀ … bₙ (num padded with leading zeros), both divided by a₀.
        let a_coef: Vec<f64> = den[1..].iter().map(|c| c / den[0]).collect();
        let mut b_coef = vec![0.0; n + 1];
        for (b, c) in b_coef[n + 1 - num.len()..].iter_mut().zip(num) {
            *b = c / den[0];
        }
        let d0 = b_coef[0];
        // Row 0 is −a₁ … −aₙ; row i shifts state i − 1 into state i.
        let row = |i: usize| -> Vec<f64> {
            match i {
                0 => a_coef.iter().map(|c| -c).collect(),
                _ => (0..n).map(|j| if j + 1 == i { 1.0 } else { 0.0 }).collect(),
            }
        };
        Lti {
            a: (0..n).map(row).collect(),
            b: (0..n)
                .map(|i| vec![if i == 0 { 1.0 } else { 0.0 }])
                .collect(),
            c: vec![(0..n).map(|i| b_coef[i + 1] - a_coef[i] * d0).collect()],
            d: (d0 != 0.0).then(|| vec![vec![d0]]),
            x0: vec![0.0; n],
            m: 1,
            port_docs: TRANSFER_FN_PORTS,
        }
    }
}

impl Block for Lti {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::new("in", self.m, "-", self.port_docs.0)],
            outputs: vec![PortSpec::new("out", self.c.len(), "-", self.port_docs.1)],
            n_states: self.a.len(),
            n_discrete: 0,
            feedthrough: if self.d.is_some() {
                Feedthrough::All
            } else {
                Feedthrough::None
            },
        }
    }

    fn initial_state(&self, x0: &mut [f64], _xd0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let y = y.port(0);
        for (yi, ci) in y.iter_mut().zip(&self.c) {
            *yi = dot(ci, ctx.x);
        }
        if let Some(d) = &self.d {
            let u = ctx.u.port(0);
            for (yi, di) in y.iter_mut().zip(d) {
                *yi += dot(di, u);
            }
        }
        Ok(())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        let u = ctx.u.port(0);
        for ((d, ai), bi) in dx.iter_mut().zip(&self.a).zip(&self.b) {
            *d = dot(ai, ctx.x) + dot(bi, u);
        }
        Ok(())
    }
}

/// `rows×cols` of a matrix.
fn size(m: &[Vec<f64>]) -> String {
    format!("{}×{}", m.len(), m.first().map_or(0, Vec::len))
}

crate::block_params! {
    /// The output side of the state-space blocks (`state_space`, `discrete_ss`), after their own
    /// `A` and `B`.
    pub(crate) struct LtiOutputParams {
        c ("C"): Matrix, example [[1, 0]], "-", "output matrix, p×n";
        d ("D"): Option<Matrix>, "-", "feedthrough matrix, p×m (zero when absent)";
        x0: Option<Vec<f64>>, "-", "initial state, n values (zero when absent)";
    }
}

crate::block_params! {
    /// The parameters of `state_space`.
    struct StateSpaceParams {
        a ("A"): Matrix, example [[0, 1], [-4, -0.4]], "-", "state matrix, n×n";
        b ("B"): Matrix, example [[0], [1]], "-", "input matrix, n×m";
        ..output: LtiOutputParams;
    }
}

/// `state_space`: ẋ = A x + B u, y = C x + D u.
pub const STATE_SPACE: BlockType = BlockType {
    name: "state_space",
    family: Family::Continuous,
    summary: "A linear state-space system ẋ = A x + B u, y = C x + D u",
    doc: "n states, m inputs, p outputs: A is n×n, B n×m, C p×n, D p×m (zero when absent), \
          x(0) = x0 (zero when absent). Direct feedthrough only when D has a nonzero entry.\n\
          Simulink: State-Space; bdsim: LTI_SS.",
    params: StateSpaceParams::SPECS,
    build: |p| {
        let q = StateSpaceParams::read(p)?;
        let LtiMatrices { a, b, c, d, x0, m } = LtiMatrices::checked(q.a.0, q.b.0, q.output)?;
        Ok(Box::new(Lti {
            a,
            b,
            c,
            d,
            x0,
            m,
            port_docs: STATE_SPACE_PORTS,
        }))
    },
};

/// The matrices of a state-space system from the parameters `A`, `B`, `C`, `D` and `x0`,
/// their shapes checked (each error names the parameter and the shape it needs).
#[derive(Debug)]
pub(crate) struct LtiMatrices {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    /// `None` when D is absent or zero.
    pub d: Option<Vec<Vec<f64>>>,
    pub x0: Vec<f64>,
    /// The input width (the columns of B).
    pub m: usize,
}

/// The checked matrices of `state_space` and `discrete_ss`.
impl LtiMatrices {
    /// The system of `a`, `b` and the output side, the shapes checked.
    pub(crate) fn checked(
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
        output: LtiOutputParams,
    ) -> Result<LtiMatrices, BuildError> {
        let n = a.len();
        if a[0].len() != n {
            return Err(BuildError::param(
                "A",
                format!(
                    "`A` is {}; it must be square (n×n, one row and column per state)",
                    size(&a)
                ),
            ));
        }
        if b.len() != n {
            return Err(BuildError::param(
                "B",
                format!(
                    "`B` is {}, but `A` is {n}×{n}: B needs {n} rows, one per state (a column is written [[b1], [b2]])",
                    size(&b)
                ),
            ));
        }
        let c = output.c.0;
        if c[0].len() != n {
            return Err(BuildError::param(
                "C",
                format!(
                    "`C` is {}, but `A` is {n}×{n}: C needs {n} columns, one per state",
                    size(&c)
                ),
            ));
        }
        let (m, rows) = (b[0].len(), c.len());
        let d = output.d.map(|d| d.0);
        if let Some(d) = &d
            && (d.len() != rows || d[0].len() != m)
        {
            return Err(BuildError::param(
                "D",
                format!(
                    "`D` is {}, but it must be {rows}×{m} (rows of C × columns of B)",
                    size(d)
                ),
            ));
        }
        let x0 = output.x0.unwrap_or_else(|| vec![0.0; n]);
        if x0.len() != n {
            return Err(BuildError::param(
                "x0",
                format!(
                    "`x0` has {} values, but `A` is {n}×{n}: give one per state",
                    x0.len()
                ),
            ));
        }
        Ok(LtiMatrices {
            a,
            b,
            c,
            d: d.filter(|d| d.iter().flatten().any(|v| *v != 0.0)),
            x0,
            m,
        })
    }
}

crate::block_params! {
    /// The parameters of `transfer_fn`.
    struct TransferFnParams {
        num: Vec<f64>, example [4], "-", "numerator coefficients, highest power first";
        den: Vec<f64>, example [1, 0.4, 4], "-", "denominator coefficients, highest power first (den[0] ≠ 0)";
    }
}

/// `transfer_fn`: num(s)/den(s).
pub const TRANSFER_FN: BlockType = BlockType {
    name: "transfer_fn",
    family: Family::Continuous,
    summary: "A single-input single-output transfer function num(s)/den(s)",
    doc: "Y(s)/U(s) = (b₀sᵐ + … + bₘ)/(a₀sⁿ + … + aₙ), coefficients highest power first, \
          a₀ ≠ 0, m ≤ n; realised in controllable canonical form with n zero initial states. \
          Direct feedthrough only when m = n (then y has the term b₀/a₀·u).\n\
          Simulink: Transfer Fcn; bdsim: LTI_SISO.",
    params: TransferFnParams::SPECS,
    build: |p| {
        let TransferFnParams { num, den } = TransferFnParams::read(p)?;
        if den.first().is_none_or(|c| *c == 0.0) {
            return Err(BuildError::param(
                "den",
                "`den` needs a nonzero leading coefficient `den[0]` (coefficients are highest power first)",
            ));
        }
        if num.is_empty() {
            return Err(BuildError::param(
                "num",
                "`num` is empty; give at least one coefficient",
            ));
        }
        let lead = num.iter().position(|c| *c != 0.0).unwrap_or(num.len() - 1);
        let num = &num[lead..];
        if num.len() > den.len() {
            return Err(BuildError::param(
                "num",
                format!(
                    "`num` has degree {} but `den` has degree {}: the transfer function must be proper (deg num ≤ deg den)",
                    num.len() - 1,
                    den.len() - 1
                ),
            ));
        }
        Ok(Box::new(Lti::controllable(num, &den)))
    },
};

crate::block_params! {
    /// The parameters of `derivative`.
    struct DerivativeParams {
        tau: Positive = 0.01, "s", "filter time constant τ (> 0)";
        width: Count<1> = 1, "1", "number of elements";
    }
}

/// `derivative`: filtered derivative s/(τs + 1).
pub const DERIVATIVE: BlockType = BlockType {
    name: "derivative",
    family: Family::Continuous,
    summary: "A filtered derivative s/(τ s + 1) of its input",
    doc: "ẋ = (in − x)/τ, out = (in − x)/τ with x(0) = 0: the derivative of the input seen \
          through a first-order low-pass of time constant τ (exact for τ → 0). An input that is \
          nonzero at t = 0 gives an initial spike of in(0)/τ.\n\
          Simulink: Derivative (with its filter coefficient 1/τ) or Transfer Fcn s/(τs+1); \
          bdsim: —.",
    params: DerivativeParams::SPECS,
    build: |p| {
        let DerivativeParams {
            tau: Positive(tau),
            width: Count(width),
        } = DerivativeParams::read(p)?;
        Ok(Box::new(Derivative { tau, width }))
    },
};

#[derive(Debug)]
struct Derivative {
    tau: f64,
    width: usize,
}

impl Derivative {
    /// (in − x)/τ, both the output and the state derivative.
    fn rate(&self, ctx: &Context, out: &mut [f64]) {
        for ((o, &x), &u) in out.iter_mut().zip(ctx.x).zip(ctx.u.port(0)) {
            *o = (u - x) / self.tau;
        }
    }
}

impl Block for Derivative {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::new(
                "in",
                self.width,
                "-",
                "signal to differentiate",
            )],
            outputs: vec![PortSpec::new(
                "out",
                self.width,
                "-/s",
                "filtered rate of change",
            )],
            n_states: self.width,
            n_discrete: 0,
            feedthrough: Feedthrough::All,
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        self.rate(ctx, y.port(0));
        Ok(())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        self.rate(ctx, dx);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::Width;
    use crate::blocks::params::{ParamValue, list, num};
    use crate::blocks::testing::{
        assert_near, build, derivatives, initial, outputs_at, refuses, rows,
    };

    #[test]
    fn a_limited_integrator_holds_its_limit_mode_for_the_step() {
        use crate::blocks::testing::{crossing_values, held_derivatives, held_outputs};
        let b = build(&INTEGRATOR, vec![("lower", num(-1.0)), ("upper", num(1.0))]);
        // functions: upper (x − 1 while free, the input while held there), lower (x + 1, …)
        assert_eq!(crossing_values(&*b, &[&[2.0]], &[0.5], &[]), [-0.5, 1.5]);
        // held at the upper limit: stopped even when the input turns back, the function is
        // the input (its falling crossing releases the state), the output is the limit
        let at_upper = [1.0, 1.0];
        assert_eq!(
            held_derivatives(&*b, &[&[-0.5]], &[0.999_999], &at_upper),
            [0.0]
        );
        assert_near(
            &crossing_values(&*b, &[&[-0.5]], &[0.999_999], &at_upper),
            &[-0.5, 1.999_999],
        );
        assert_eq!(
            held_outputs(&*b, &[&[-0.5]], &[0.999_999], &at_upper)[0],
            [1.0]
        );
        // held free: a stage past the limit keeps integrating, unclamped
        let free = [-1.0, 1.0];
        assert_eq!(held_derivatives(&*b, &[&[2.0]], &[1.01], &free), [2.0]);
        assert_eq!(held_outputs(&*b, &[&[2.0]], &[1.01], &free)[0], [1.01]);
        // held at the lower limit
        assert_eq!(
            held_derivatives(&*b, &[&[-3.0]], &[-1.0], &[-1.0, -1.0]),
            [0.0]
        );
        assert_eq!(
            held_outputs(&*b, &[&[-3.0]], &[-1.0], &[-1.0, -1.0])[0],
            [-1.0]
        );
    }

    #[test]
    fn integrator_starts_at_x0_and_integrates_its_input() {
        let b = build(&INTEGRATOR, vec![("x0", list(&[1.0, -2.0]))]);
        let (x, xd) = initial(&*b);
        assert_eq!(x, [1.0, -2.0]);
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        let y = outputs_at(
            &*b,
            &[&[0.0, 0.0]],
            (0.0, 0.0),
            &[3.0, 4.0],
            &xd,
            Wanted::All,
        )
        .unwrap();
        assert_eq!(y, [vec![3.0, 4.0]]);
        assert_eq!(
            derivatives(&*b, &[&[0.5, -7.0]], 0.0, &x, &xd).unwrap(),
            [0.5, -7.0]
        );
    }

    #[test]
    fn integrator_holds_at_its_limits() {
        let b = build(&INTEGRATOR, vec![("lower", num(0.0)), ("upper", num(1.0))]);
        let dx = |x: f64, u: f64| derivatives(&*b, &[&[u]], 0.0, &[x], &[]).unwrap()[0];
        assert_eq!(dx(0.5, 2.0), 2.0);
        assert_eq!(dx(1.0, 2.0), 0.0);
        assert_eq!(dx(1.0, -2.0), -2.0);
        assert_eq!(dx(0.0, -2.0), 0.0);
        assert_eq!(dx(0.0, 2.0), 2.0);
        // A solver stage may overshoot the limit: held, and the output is clamped.
        assert_eq!(dx(1.01, 2.0), 0.0);
        let y =
            |x: f64| outputs_at(&*b, &[&[0.0]], (0.0, 0.0), &[x], &[], Wanted::All).unwrap()[0][0];
        assert_eq!((y(1.01), y(-0.2), y(0.3)), (1.0, 0.0, 0.3));
        // One limit alone.
        let upper_only = build(&INTEGRATOR, vec![("upper", num(1.0))]);
        assert_eq!(
            derivatives(&*upper_only, &[&[-5.0]], 0.0, &[-100.0], &[]).unwrap(),
            [-5.0]
        );
    }

    #[test]
    fn integrator_refuses_bad_limits() {
        refuses(
            &INTEGRATOR,
            vec![("lower", num(1.0)), ("upper", num(0.0))],
            "lower",
            "must not exceed",
        );
        refuses(
            &INTEGRATOR,
            vec![("x0", num(2.0)), ("upper", num(1.0))],
            "x0",
            "outside the limits",
        );
        refuses(&INTEGRATOR, vec![("x0", list(&[]))], "x0", "empty");
    }

    fn oscillator(d: Option<ParamValue>) -> Box<dyn Block> {
        let mut params = vec![
            ("A", rows(&[&[0.0, 1.0], &[-2.0, -3.0]])),
            ("B", rows(&[&[0.0], &[1.0]])),
            ("C", rows(&[&[1.0, 0.0]])),
            ("x0", list(&[0.5, 0.25])),
        ];
        params.extend(d.map(|d| ("D", d)));
        build(&STATE_SPACE, params)
    }

    #[test]
    fn state_space_computes_outputs_and_derivatives() {
        let b = oscillator(None);
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        assert_eq!(initial(&*b).0, [0.5, 0.25]);
        let y = outputs_at(&*b, &[&[3.0]], (0.0, 0.0), &[1.0, 2.0], &[], Wanted::All).unwrap();
        assert_eq!(y, [vec![1.0]]);
        assert_eq!(
            derivatives(&*b, &[&[3.0]], 0.0, &[1.0, 2.0], &[]).unwrap(),
            [2.0, -5.0]
        );

        let with_d = oscillator(Some(num(0.5)));
        assert_eq!(with_d.spec().feedthrough, Feedthrough::All);
        let y = outputs_at(
            &*with_d,
            &[&[3.0]],
            (0.0, 0.0),
            &[1.0, 2.0],
            &[],
            Wanted::All,
        )
        .unwrap();
        assert_eq!(y, [vec![2.5]]);
        assert_eq!(
            oscillator(Some(num(0.0))).spec().feedthrough,
            Feedthrough::None
        );
    }

    #[test]
    fn state_space_handles_several_inputs_and_outputs() {
        let b = build(
            &STATE_SPACE,
            vec![
                ("A", num(-1.0)),
                ("B", rows(&[&[1.0, 2.0]])),
                ("C", rows(&[&[3.0], &[4.0]])),
                ("D", rows(&[&[0.0, 1.0], &[1.0, 0.0]])),
            ],
        );
        let spec = b.spec();
        assert_eq!(
            (spec.inputs[0].width, spec.outputs[0].width),
            (Width::Fixed(2), Width::Fixed(2))
        );
        let u: [&[f64]; 1] = [&[10.0, 20.0]];
        assert_eq!(
            outputs_at(&*b, &u, (0.0, 0.0), &[2.0], &[], Wanted::All).unwrap(),
            [vec![26.0, 18.0]]
        );
        assert_eq!(derivatives(&*b, &u, 0.0, &[2.0], &[]).unwrap(), [48.0]);
    }

    #[test]
    fn state_space_refuses_mismatched_sizes() {
        let a = rows(&[&[0.0, 1.0], &[-2.0, -3.0]]);
        let b = rows(&[&[0.0], &[1.0]]);
        let c = rows(&[&[1.0, 0.0]]);
        let with = |name: &'static str, value: ParamValue| {
            let mut params = vec![("A", a.clone()), ("B", b.clone()), ("C", c.clone())];
            params.retain(|(n, _)| *n != name);
            params.push((name, value));
            params
        };
        refuses(
            &STATE_SPACE,
            with("A", rows(&[&[0.0, 1.0]])),
            "A",
            "`A` is 1×2; it must be square",
        );
        refuses(
            &STATE_SPACE,
            with("B", list(&[0.0, 1.0])),
            "B",
            "`B` is 1×2, but `A` is 2×2: B needs 2 rows",
        );
        refuses(
            &STATE_SPACE,
            with("C", num(1.0)),
            "C",
            "`C` is 1×1, but `A` is 2×2: C needs 2 columns",
        );
        refuses(
            &STATE_SPACE,
            with("D", list(&[1.0, 0.0])),
            "D",
            "`D` is 1×2, but it must be 1×1",
        );
        refuses(
            &STATE_SPACE,
            with("x0", num(1.0)),
            "x0",
            "`x0` has 1 values",
        );
    }

    /// Deterministic pseudo-random numbers in [−1, 1).
    fn noise(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn transfer_fn_equals_its_controllable_state_space() {
        // (2s² + 3s + 4)/(2s² + 4s + 10) = (s² + 1.5s + 2)/(s² + 2s + 5):
        // A = [[-2, -5], [1, 0]], B = [1, 0]ᵀ, C = [1.5 − 2·1, 2 − 5·1], D = 1.
        let tf = build(
            &TRANSFER_FN,
            vec![
                ("num", list(&[2.0, 3.0, 4.0])),
                ("den", list(&[2.0, 4.0, 10.0])),
            ],
        );
        let ss = build(
            &STATE_SPACE,
            vec![
                ("A", rows(&[&[-2.0, -5.0], &[1.0, 0.0]])),
                ("B", rows(&[&[1.0], &[0.0]])),
                ("C", rows(&[&[-0.5, -3.0]])),
                ("D", num(1.0)),
            ],
        );
        // the same structure (only the ports' docs differ)
        let shape = |s: BlockSpec| {
            let widths = |ports: &[PortSpec]| ports.iter().map(|p| p.width).collect::<Vec<_>>();
            (
                widths(&s.inputs),
                widths(&s.outputs),
                s.n_states,
                s.feedthrough,
            )
        };
        assert_eq!(shape(tf.spec()), shape(ss.spec()));
        let mut seed = 7;
        for _ in 0..20 {
            let x = [noise(&mut seed), noise(&mut seed)];
            let u = [noise(&mut seed)];
            let y_tf = outputs_at(&*tf, &[&u], (0.0, 0.0), &x, &[], Wanted::All).unwrap();
            let y_ss = outputs_at(&*ss, &[&u], (0.0, 0.0), &x, &[], Wanted::All).unwrap();
            assert_near(&y_tf[0], &y_ss[0]);
            let dx_tf = derivatives(&*tf, &[&u], 0.0, &x, &[]).unwrap();
            assert_near(&dx_tf, &derivatives(&*ss, &[&u], 0.0, &x, &[]).unwrap());
        }
    }

    #[test]
    fn strictly_proper_transfer_fn_has_no_feedthrough_and_the_right_dc_gain() {
        // (s + 3)/(s² + 2s + 5): H(0) = 0.6. At the steady state of a constant input the
        // derivatives vanish and the output is H(0)·u.
        let b = build(
            &TRANSFER_FN,
            vec![
                ("num", list(&[0.0, 1.0, 3.0])),
                ("den", list(&[1.0, 2.0, 5.0])),
            ],
        );
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        assert_eq!(initial(&*b).0, [0.0, 0.0]);
        let x_ss = [0.0, 2.0 / 5.0];
        assert_near(
            &derivatives(&*b, &[&[2.0]], 0.0, &x_ss, &[]).unwrap(),
            &[0.0, 0.0],
        );
        assert_near(
            &outputs_at(&*b, &[&[2.0]], (0.0, 0.0), &x_ss, &[], Wanted::All).unwrap()[0],
            &[1.2],
        );
        // A pure gain has no state.
        let gain = build(
            &TRANSFER_FN,
            vec![("num", list(&[3.0])), ("den", list(&[2.0]))],
        );
        assert_eq!(
            (gain.spec().n_states, gain.spec().feedthrough),
            (0, Feedthrough::All)
        );
        assert_eq!(
            outputs_at(&*gain, &[&[4.0]], (0.0, 0.0), &[], &[], Wanted::All).unwrap(),
            [vec![6.0]]
        );
    }

    #[test]
    fn transfer_fn_refuses_improper_or_degenerate_polynomials() {
        let tf = |n: &[f64], d: &[f64]| vec![("num", list(n)), ("den", list(d))];
        refuses(
            &TRANSFER_FN,
            tf(&[1.0, 0.0, 0.0], &[1.0, 1.0]),
            "num",
            "must be proper",
        );
        refuses(
            &TRANSFER_FN,
            tf(&[1.0], &[0.0, 1.0]),
            "den",
            "nonzero leading coefficient",
        );
        refuses(
            &TRANSFER_FN,
            tf(&[1.0], &[]),
            "den",
            "nonzero leading coefficient",
        );
        refuses(&TRANSFER_FN, tf(&[], &[1.0]), "num", "empty");
    }

    #[test]
    fn derivative_filters_the_rate() {
        let b = build(&DERIVATIVE, vec![("tau", num(0.5)), ("width", num(2.0))]);
        assert_eq!(b.spec().feedthrough, Feedthrough::All);
        let u: [&[f64]; 1] = [&[3.0, -1.0]];
        let x = [1.0, 1.0];
        assert_eq!(
            outputs_at(&*b, &u, (0.0, 0.0), &x, &[], Wanted::All).unwrap(),
            [vec![4.0, -4.0]]
        );
        assert_eq!(derivatives(&*b, &u, 0.0, &x, &[]).unwrap(), [4.0, -4.0]);
        refuses(&DERIVATIVE, vec![("tau", num(0.0))], "tau", "positive");
        refuses(&DERIVATIVE, vec![("width", num(0.0))], "width", "≥ 1");
    }
}
