//! Sampled linear systems and the discrete integrator: `discrete_tf` (num/den in z⁻¹),
//! `discrete_ss` (`x[k+1] = A x[k] + B u[k]`) and `discrete_integrator` (forward Euler,
//! backward Euler or trapezoidal, with limits and a reset), each a recurrence
//! (`sampled::Recurrence`) at the hits of its sample clock.

use super::continuous::{LtiMatrices, LtiOutputParams, ResetParams, ordered_limits};
use super::params::BuildError;
use super::params::typed::Matrix;
use super::sampled::{ClockParams, Discrete, Recurrence, SampleClock};
use super::{BlockType, Direction, Family, Feedthrough, Inputs, PortSpec};

/// The sampled-system block types.
pub const TYPES: &[BlockType] = &[DISCRETE_TF, DISCRETE_SS, DISCRETE_INTEGRATOR];

crate::param_choice! {
    /// The integration rule of a sampled block (`method`, `filter_method`).
    pub(crate) enum IntegrationRule {
        ForwardEuler = "forward_euler",
        BackwardEuler = "backward_euler",
        Trapezoidal = "trapezoidal",
    }
}

/// How a sampled block integrates `u`: `y[k] = s + g·u[k]`, then `s ← y[k] + h·u[k]`, with
/// (g, h) = (0, Ts) forward Euler, (Ts, 0) backward Euler, (Ts/2, Ts/2) trapezoidal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Integration {
    /// The weight of the current input in the output.
    pub g: f64,
    /// The weight of the current input in the next state.
    pub h: f64,
}

impl Integration {
    /// The weights of `rule` at the period `ts`.
    pub fn new(rule: IntegrationRule, ts: f64) -> Self {
        let (g, h) = match rule {
            IntegrationRule::BackwardEuler => (ts, 0.0),
            IntegrationRule::Trapezoidal => (ts / 2.0, ts / 2.0),
            IntegrationRule::ForwardEuler => (0.0, ts),
        };
        Self { g, h }
    }
}

crate::block_params! {
    /// The parameters of `discrete_tf`.
    struct DiscreteTfParams {
        num: Vec<f64>, example [0, 0.5], "-", "numerator coefficients of z⁰, z⁻¹, z⁻², …";
        den: Vec<f64>, example [1, -0.5], "-", "denominator coefficients of z⁰, z⁻¹, … (den[0] ≠ 0)";
        ..clock: ClockParams;
    }
}

/// `discrete_tf`: num(z⁻¹)/den(z⁻¹).
pub const DISCRETE_TF: BlockType = BlockType {
    name: "discrete_tf",
    family: Family::Discrete,
    summary: "A sampled transfer function num(z⁻¹)/den(z⁻¹)",
    doc: "Y(z)/U(z) = (b₀ + b₁z⁻¹ + … + bₘz⁻ᵐ)/(a₀ + a₁z⁻¹ + … + aₙz⁻ⁿ), a₀ ≠ 0: at each hit \
          y[k] = (Σ bᵢ u[k−i] − Σ_{i≥1} aᵢ y[k−i])/a₀ (direct form II transposed, zero initial \
          state), held between hits. Direct feedthrough only when b₀ ≠ 0.\n\
          Simulink: Discrete Filter (coefficients in ascending powers of z⁻¹); bdsim: —.",
    params: DiscreteTfParams::SPECS,
    build: |p| {
        let DiscreteTfParams { num, den, clock } = DiscreteTfParams::read(p)?;
        if num.is_empty() {
            return Err(BuildError::param(
                "num",
                "`num` is empty; give at least one coefficient",
            ));
        }
        let Some(&a0) = den.first().filter(|a| **a != 0.0) else {
            return Err(BuildError::param(
                "den",
                "`den` needs a nonzero first coefficient `den[0]` (coefficients of z⁰, z⁻¹, …)",
            ));
        };
        let n = num.len().max(den.len());
        let padded =
            |c: &[f64]| -> Vec<f64> { (0..n).map(|i| c.get(i).map_or(0.0, |v| v / a0)).collect() };
        Discrete::boxed(
            SampleClock::from(clock),
            DiscreteTf {
                b: padded(&num),
                a: padded(&den),
            },
        )
    },
};

/// A transfer function in z⁻¹, normalised (a₀ = 1), both coefficient lists of one length.
#[derive(Debug)]
struct DiscreteTf {
    b: Vec<f64>,
    a: Vec<f64>,
}

impl Recurrence for DiscreteTf {
    fn inputs(&self) -> Vec<PortSpec> {
        vec![PortSpec::scalar("in", "-", "input u")]
    }

    fn output(&self) -> PortSpec {
        PortSpec::scalar("out", "-", "output y, Y(z) = num(z⁻¹)/den(z⁻¹)·U(z)")
    }

    fn width(&self) -> usize {
        1
    }

    fn feedthrough(&self) -> Feedthrough {
        if self.b[0] != 0.0 {
            Feedthrough::All
        } else {
            Feedthrough::None
        }
    }

    fn n_states(&self) -> usize {
        self.b.len() - 1
    }

    fn initial(&self, state: &mut [f64], held: &mut [f64]) {
        state.fill(0.0);
        held.fill(0.0);
    }

    fn at_hit(&self, state: &[f64], u: &Inputs, y: &mut [f64]) {
        let u = if self.b[0] != 0.0 { u.scalar(0) } else { 0.0 };
        y[0] = self.b[0] * u + state.first().copied().unwrap_or(0.0);
    }

    fn advance(&self, state: &mut [f64], u: &Inputs, y: &[f64]) {
        let (u, y) = (u.scalar(0), y[0]);
        let n = state.len();
        for i in 0..n {
            let next = if i + 1 < n { state[i + 1] } else { 0.0 };
            state[i] = next + self.b[i + 1] * u - self.a[i + 1] * y;
        }
    }
}

crate::block_params! {
    /// The parameters of `discrete_ss`.
    struct DiscreteSsParams {
        a ("A"): Matrix, example [[1, 0.1], [0, 1]], "-", "state matrix, n×n";
        b ("B"): Matrix, example [[0.005], [0.1]], "-", "input matrix, n×m";
        ..output: LtiOutputParams;
        ..clock: ClockParams;
    }
}

/// `discrete_ss`: `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`.
pub const DISCRETE_SS: BlockType = BlockType {
    name: "discrete_ss",
    family: Family::Discrete,
    summary: "A sampled state-space system x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]",
    doc: "n states, m inputs, p outputs: A is n×n, B n×m, C p×n, D p×m (zero when absent), \
          x[0] = x0 (zero when absent); the output of each hit is held until the next. Direct \
          feedthrough only when D has a nonzero entry.\n\
          Simulink: Discrete State-Space; bdsim: —.",
    params: DiscreteSsParams::SPECS,
    build: |p| {
        let DiscreteSsParams {
            a: Matrix(a),
            b: Matrix(b),
            output,
            clock,
        } = DiscreteSsParams::read(p)?;
        let lti = LtiMatrices::checked(a, b, output)?;
        Discrete::boxed(SampleClock::from(clock), DiscreteSs(lti))
    },
};

/// A sampled state-space system.
#[derive(Debug)]
struct DiscreteSs(LtiMatrices);

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

impl Recurrence for DiscreteSs {
    fn inputs(&self) -> Vec<PortSpec> {
        vec![PortSpec::new("in", self.0.m, "-", "input vector u")]
    }

    fn output(&self) -> PortSpec {
        PortSpec::new("out", self.0.c.len(), "-", "output vector y = C x + D u")
    }

    fn width(&self) -> usize {
        self.0.c.len()
    }

    fn feedthrough(&self) -> Feedthrough {
        if self.0.d.is_some() {
            Feedthrough::All
        } else {
            Feedthrough::None
        }
    }

    /// The state, then as many values of scratch for the update.
    fn n_states(&self) -> usize {
        2 * self.0.a.len()
    }

    fn initial(&self, state: &mut [f64], held: &mut [f64]) {
        let n = self.0.a.len();
        state[..n].copy_from_slice(&self.0.x0);
        state[n..].fill(0.0);
        for (y, c) in held.iter_mut().zip(&self.0.c) {
            *y = dot(c, &state[..n]);
        }
    }

    fn at_hit(&self, state: &[f64], u: &Inputs, y: &mut [f64]) {
        let (x, u) = (&state[..self.0.a.len()], u.port(0));
        for (i, (yi, c)) in y.iter_mut().zip(&self.0.c).enumerate() {
            *yi = dot(c, x) + self.0.d.as_ref().map_or(0.0, |d| dot(&d[i], u));
        }
    }

    fn advance(&self, state: &mut [f64], u: &Inputs, _y: &[f64]) {
        // x[k+1] = A x[k] + B u[k]: each row reads the old state, kept in the scratch half
        let u = u.port(0);
        let (x, old) = state.split_at_mut(self.0.a.len());
        old.copy_from_slice(x);
        for (i, s) in x.iter_mut().enumerate() {
            *s = dot(&self.0.a[i], old) + dot(&self.0.b[i], u);
        }
    }
}

crate::block_params! {
    /// The parameters of `discrete_integrator`.
    struct DiscreteIntegratorParams {
        gain: f64 = 1.0, "-", "gain K";
        method: IntegrationRule = forward_euler, "", "integration rule: Ts/(z − 1), Ts·z/(z − 1) or Ts/2·(z + 1)/(z − 1)";
        x0: Vec<f64> = 0.0, "-", "initial output (a list for a vector)";
        lower: Option<f64>, "-", "lower output limit (none when absent)";
        upper: Option<f64>, "-", "upper output limit (none when absent)";
        ..reset: ResetParams;
        ..clock: ClockParams;
    }
}

/// `discrete_integrator`: K·Ts-weighted accumulation of its input.
pub const DISCRETE_INTEGRATOR: BlockType = BlockType {
    name: "discrete_integrator",
    family: Family::Discrete,
    summary: "Discrete-time integrator: forward Euler, backward Euler or trapezoidal, with limits and reset",
    doc: "y = K·α(z)·u with α = Ts/(z − 1) (forward_euler), Ts·z/(z − 1) (backward_euler) or \
          Ts/2·(z + 1)/(z − 1) (trapezoidal), as Simulink: y[k] = x[k] + g·K·u[k], \
          x[k+1] = y[k] + h·K·u[k] with (g, h) = (0, Ts), (Ts, 0), (Ts/2, Ts/2) and x[0] = x0 \
          (so y[0] = x0 under forward Euler). With lower/upper the output (and the state \
          carried to the next hit) stays within the limits. With reset other than none, a \
          crossing of the input `reset` between two hits in that direction makes the output of \
          that hit x0. Direct feedthrough from `in` except under forward Euler.\n\
          Simulink: Discrete-Time Integrator (Integrator method, Limit output, External reset); \
          bdsim: —.",
    params: DiscreteIntegratorParams::SPECS,
    build: |p| {
        let DiscreteIntegratorParams {
            gain,
            method,
            x0,
            lower,
            upper,
            reset,
            clock,
        } = DiscreteIntegratorParams::read(p)?;
        let clock = SampleClock::from(clock);
        if x0.is_empty() {
            return Err(BuildError::param(
                "x0",
                "`x0` is empty; give one initial state per element",
            ));
        }
        let (lower, upper) = ordered_limits(("lower", lower), ("upper", upper))?;
        Discrete::boxed(
            clock,
            DiscreteIntegrator {
                gain,
                rule: Integration::new(method, clock.ts),
                x0,
                lower,
                upper,
                reset: reset.reset.direction(),
            },
        )
    },
};

/// The discrete integrator. State: the accumulator per element, then (with a reset) the
/// trigger's value at the last hit.
#[derive(Debug)]
struct DiscreteIntegrator {
    gain: f64,
    rule: Integration,
    x0: Vec<f64>,
    lower: f64,
    upper: f64,
    reset: Option<Direction>,
}

impl DiscreteIntegrator {
    /// Whether the trigger crossed since the last hit.
    fn resets(&self, state: &[f64], u: &Inputs) -> bool {
        match self.reset {
            Some(direction) => direction.crossed(state[self.x0.len()], u.scalar(1)),
            None => false,
        }
    }
}

impl Recurrence for DiscreteIntegrator {
    fn inputs(&self) -> Vec<PortSpec> {
        let n = self.x0.len();
        let mut inputs = vec![PortSpec::new("in", n, "-/s", "rate of change")];
        if self.reset.is_some() {
            inputs.push(PortSpec::scalar(
                "reset",
                "-",
                "trigger: a crossing of zero between hits resets the output to x0",
            ));
        }
        inputs
    }

    fn output(&self) -> PortSpec {
        PortSpec::new("out", self.x0.len(), "-", "the integral, within the limits")
    }

    fn width(&self) -> usize {
        self.x0.len()
    }

    fn feedthrough(&self) -> Feedthrough {
        let mut reads = Vec::new();
        if self.rule.g != 0.0 {
            reads.push(0);
        }
        if self.reset.is_some() {
            reads.push(1);
        }
        Feedthrough::PerOutput(vec![reads])
    }

    fn n_states(&self) -> usize {
        self.x0.len() + usize::from(self.reset.is_some())
    }

    fn initial(&self, state: &mut [f64], held: &mut [f64]) {
        let n = self.x0.len();
        state[..n].copy_from_slice(&self.x0);
        state[n..].fill(0.0);
        held.copy_from_slice(&self.x0);
    }

    fn at_hit(&self, state: &[f64], u: &Inputs, y: &mut [f64]) {
        let reset = self.resets(state, u);
        for (i, yi) in y.iter_mut().enumerate() {
            let v = if reset {
                self.x0[i]
            } else {
                state[i] + self.rule.g * self.gain * u.elem(0, i)
            };
            *yi = v.clamp(self.lower, self.upper);
        }
    }

    fn advance(&self, state: &mut [f64], u: &Inputs, y: &[f64]) {
        let n = self.x0.len();
        for i in 0..n {
            state[i] =
                (y[i] + self.rule.h * self.gain * u.elem(0, i)).clamp(self.lower, self.upper);
        }
        if self.reset.is_some() {
            state[n] = u.scalar(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{list, num, text};
    use crate::blocks::testing::{build, drive, refuses, rows};

    fn scalars(y: Vec<Vec<f64>>) -> Vec<f64> {
        y.into_iter().map(|v| v[0]).collect()
    }

    #[test]
    fn discrete_tf_follows_its_difference_equation() {
        // y[k] = 0.5·y[k−1] + 0.5·u[k−1], a unit step: 0, 0.5, 0.75, 0.875, …
        let b = build(
            &DISCRETE_TF,
            vec![
                ("num", list(&[0.0, 0.5])),
                ("den", list(&[1.0, -0.5])),
                ("sample_time", num(0.1)),
            ],
        );
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        let y = scalars(drive(&*b, 0.1, 5, |_| vec![vec![1.0]]));
        assert_eq!(y, [0.0, 0.5, 0.75, 0.875, 0.9375]);
        // a moving sum y[k] = u[k] + u[k−1] (den a₀ = 2 halves it), sampled every 0.2 s under
        // a 0.1 s step: held between hits
        let fir = build(
            &DISCRETE_TF,
            vec![
                ("num", list(&[1.0, 1.0])),
                ("den", list(&[2.0])),
                ("sample_time", num(0.2)),
            ],
        );
        assert_eq!(fir.spec().feedthrough, Feedthrough::All);
        let y = scalars(drive(&*fir, 0.1, 6, |t| vec![vec![(t / 0.1).round()]]));
        assert_eq!(y, [0.0, 0.0, 1.0, 1.0, 3.0, 3.0]);
        refuses(
            &DISCRETE_TF,
            vec![
                ("num", list(&[1.0])),
                ("den", list(&[0.0, 1.0])),
                ("sample_time", num(0.1)),
            ],
            "den",
            "nonzero first",
        );
    }

    #[test]
    fn discrete_ss_is_a_sampled_double_integrator() {
        // exact discretisation of ẍ = 1 at Ts = 0.1: x[k] = 0.005·k²
        let b = build(
            &DISCRETE_SS,
            vec![
                ("A", rows(&[&[1.0, 0.1], &[0.0, 1.0]])),
                ("B", rows(&[&[0.005], &[0.1]])),
                ("C", rows(&[&[1.0, 0.0]])),
                ("sample_time", num(0.1)),
            ],
        );
        let y = scalars(drive(&*b, 0.1, 6, |_| vec![vec![1.0]]));
        for (k, yk) in y.iter().enumerate() {
            assert!((yk - 0.005 * (k * k) as f64).abs() < 1e-15, "{k}: {yk}");
        }
        refuses(
            &DISCRETE_SS,
            vec![
                ("A", rows(&[&[1.0, 0.0]])),
                ("B", rows(&[&[1.0]])),
                ("C", rows(&[&[1.0]])),
                ("sample_time", num(0.1)),
            ],
            "A",
            "square",
        );
    }

    #[test]
    fn discrete_integrator_rules_limits_and_reset() {
        let integrator =
            |method: &str, extra: Vec<(&'static str, crate::blocks::params::ParamValue)>| {
                let mut given = vec![
                    ("method", text(method)),
                    ("sample_time", num(0.5)),
                    ("gain", num(2.0)),
                ];
                given.extend(extra);
                build(&DISCRETE_INTEGRATOR, given)
            };
        // u[k] = k + 1 at Ts = 0.5, K = 2: K·Ts = 1
        let u = |t: f64| vec![vec![t / 0.5 + 1.0]];
        let fe = scalars(drive(&*integrator("forward_euler", vec![]), 0.5, 4, u));
        assert_eq!(fe, [0.0, 1.0, 3.0, 6.0]);
        let be = scalars(drive(&*integrator("backward_euler", vec![]), 0.5, 4, u));
        assert_eq!(be, [1.0, 3.0, 6.0, 10.0]);
        let tr = scalars(drive(&*integrator("trapezoidal", vec![]), 0.5, 4, u));
        assert_eq!(tr, [0.5, 2.0, 4.5, 8.0]);
        let limited = scalars(drive(
            &*integrator("forward_euler", vec![("upper", num(2.5))]),
            0.5,
            4,
            u,
        ));
        assert_eq!(limited, [0.0, 1.0, 2.5, 2.5]);
        // a rising reset between hits 1 and 2 (trigger −1, −1, 1, 1): the output of hit 2 is x0
        let resettable = integrator(
            "forward_euler",
            vec![("reset", text("rising")), ("x0", num(10.0))],
        );
        let y = scalars(drive(&*resettable, 0.5, 4, |t| {
            vec![vec![1.0], vec![if t < 0.75 { -1.0 } else { 1.0 }]]
        }));
        assert_eq!(y, [10.0, 11.0, 10.0, 11.0]);
    }
}
