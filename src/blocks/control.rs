//! The PID controller, continuous (`pid`) and sampled (`pid_discrete`), in Simulink's parallel
//! form with setpoint weights, output limits and anti-windup:
//!
//! ```text
//!   v = kp·(b·r − y) + I + D,   I = ki ∫ e dt,   D = kd·N·s/(s + N) · (c·r − y),   e = r − y
//!   u = clamp(v, u_min, u_max)
//! ```
//!
//! Anti-windup (when the output is limited): `clamping` stops the integrator while the output
//! is saturated and the error would drive it further (Simulink's conditional integration);
//! `back_calculation` feeds `kb·(u − v)` back into the integrator's input. The derivative's
//! filter `N·s/(s + N)` is realised by a state `F` with `D = N·(kd·e_d − F)`, `Ḟ = D`.

use super::continuous::{ResetParams, ordered_limits};
use super::discrete_systems::{Integration, IntegrationRule};
use super::params::BuildError;
use super::params::typed::{NonNegative, Positive};
use super::sampled::{ClockParams, Discrete, Recurrence, SampleClock};
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Direction, EventAction, Family, Fault,
    Feedthrough, Inputs, Outputs, PortSpec,
};

/// The control block types.
pub const TYPES: &[BlockType] = &[PID, PID_DISCRETE];

crate::param_choice! {
    /// What keeps a PID controller's integrator from winding up while the output is limited.
    enum WindupRule { None = "none", Clamping = "clamping", BackCalculation = "back_calculation" }
}

crate::param_choice! {
    /// The inputs of a PID controller.
    enum PidInputs {
        /// The setpoint r and the measurement y.
        SetpointMeasurement = "ry",
        /// The error e alone.
        Error = "e",
    }
}

crate::block_params! {
    /// The law both PID controllers share (`pid`, `pid_discrete`).
    struct PidLawParams {
        kp: f64 = 1.0, "-", "proportional gain";
        ki: f64 = 0.0, "1/s", "integral gain";
        kd: f64 = 0.0, "s", "derivative gain";
        n: Positive = 100.0, "1/s", "derivative filter coefficient N (> 0): D = kd·N·s/(s + N)";
        b: f64 = 1.0, "1", "setpoint weight of the proportional term";
        c: f64 = 1.0, "1", "setpoint weight of the derivative term";
        u_min: Option<f64>, "-", "lower output limit (none when absent)";
        u_max: Option<f64>, "-", "upper output limit (none when absent)";
        anti_windup: WindupRule = clamping, "", "what keeps the integrator from winding up while the output is limited";
        kb: NonNegative = 1.0, "1/s", "back-calculation gain (with anti_windup: back_calculation)";
        inputs: PidInputs = ry, "", "ry: setpoint r and measurement y; e: the error alone";
    }
}

crate::block_params! {
    /// The parameters of `pid`.
    struct PidParams {
        ..law: PidLawParams;
        ..reset: ResetParams;
    }
}

/// `pid`: the continuous PID controller.
pub const PID: BlockType = BlockType {
    name: "pid",
    family: Family::Continuous,
    summary: "PID controller: parallel form, filtered derivative, setpoint weights, limits, anti-windup",
    doc: "v = kp·(b·r − y) + ki·∫(r − y) dt + kd·N·s/(s + N)·(c·r − y), u = v limited to \
          [u_min, u_max]. With inputs: e the single input is the error (b = c = 1). \
          Anti-windup while limited: clamping stops integrating while the output is saturated \
          and the error pushes further; back_calculation adds kb·(u − v) to the integrator's \
          input. With reset other than none, a crossing of the input `reset` sets the \
          integrator and the filter to zero (an event). The limits and the clamping condition \
          are zero crossings with modes (located under a variable-step method).\n\
          Simulink: PID Controller (Parallel, Filtered derivative, Setpoint weighting, Output \
          saturation, Anti-windup clamping / back-calculation, External reset); bdsim: PID.",
    params: PidParams::SPECS,
    build: |p| {
        let PidParams { law, reset } = PidParams::read(p)?;
        Ok(Box::new(Pid {
            law: PidLaw::new(law)?,
            reset: reset.reset.direction(),
        }))
    },
};

crate::block_params! {
    /// The integration rules of `pid_discrete` (after the law, before the clock).
    struct PidRulesParams {
        method: IntegrationRule = forward_euler, "", "integration rule: Ts/(z − 1), Ts·z/(z − 1) or Ts/2·(z + 1)/(z − 1)";
        filter_method: IntegrationRule = forward_euler, "", "rule of the derivative filter's integrator";
    }
}

crate::block_params! {
    /// The parameters of `pid_discrete`.
    struct PidDiscreteParams {
        ..law: PidLawParams;
        ..reset: ResetParams;
        ..rules: PidRulesParams;
        ..clock: ClockParams;
    }
}

/// `pid_discrete`: the PID controller at a sample time.
pub const PID_DISCRETE: BlockType = BlockType {
    name: "pid_discrete",
    family: Family::Discrete,
    summary: "Sampled PID controller: the parallel form of `pid` with discrete integrator and filter",
    doc: "The law of `pid` at the hits offset + k·Ts, with I = ki·α(z)·e and \
          D = kd·N/(1 + N·α_f(z))·(c·r − y), α the integrator's rule (method) and α_f the \
          filter's (filter_method): Ts/(z − 1) forward Euler, Ts·z/(z − 1) backward Euler, \
          Ts/2·(z + 1)/(z − 1) trapezoidal. Output limits with clamping (the integrator holds at \
          a hit whose output saturates and whose error pushes further) or back-calculation \
          (solved exactly at the hit); a reset crossing between hits zeroes the integrator and \
          the filter. The output is held between hits.\n\
          Simulink: Discrete PID Controller; bdsim: —.",
    params: PidDiscreteParams::SPECS,
    build: |p| {
        let PidDiscreteParams {
            law,
            reset,
            rules,
            clock,
        } = PidDiscreteParams::read(p)?;
        let clock = SampleClock::from(clock);
        let law = PidLaw::new(law)?;
        // the filter is stable for every Ts only under backward Euler and trapezoidal; forward
        // Euler needs N·Ts < 2
        let filter_rule = Integration::new(rules.filter_method, clock.ts);
        if filter_rule.g == 0.0 && law.kd != 0.0 && law.n * clock.ts >= 2.0 {
            return Err(BuildError::param(
                "n",
                format!(
                    "N·Ts = {} ≥ 2: the forward-Euler derivative filter is unstable; lower `n` below {} or use `filter_method: backward_euler`",
                    law.n * clock.ts,
                    2.0 / clock.ts
                ),
            ));
        }
        Discrete::boxed(
            clock,
            PidDiscrete {
                law,
                rule: Integration::new(rules.method, clock.ts),
                filter: filter_rule,
                reset: reset.reset.direction(),
            },
        )
    },
};

/// How the integrator is kept from winding up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum AntiWindup {
    None,
    Clamping,
    BackCalculation(f64),
}

/// The gains, weights and limits of a PID controller.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PidLaw {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub n: f64,
    pub b: f64,
    pub c: f64,
    pub u_min: f64,
    pub u_max: f64,
    pub anti_windup: AntiWindup,
    /// Whether the inputs are r and y (else the error e alone).
    pub setpoint: bool,
}

impl PidLaw {
    /// The law from the shared parameters, the limits checked to be ordered.
    fn new(q: PidLawParams) -> Result<Self, BuildError> {
        let (u_min, u_max) = ordered_limits(("u_min", q.u_min), ("u_max", q.u_max))?;
        let anti_windup = match q.anti_windup {
            WindupRule::None => AntiWindup::None,
            WindupRule::BackCalculation => AntiWindup::BackCalculation(q.kb.0),
            WindupRule::Clamping => AntiWindup::Clamping,
        };
        Ok(Self {
            kp: q.kp,
            ki: q.ki,
            kd: q.kd,
            n: q.n.0,
            b: q.b,
            c: q.c,
            u_min,
            u_max,
            anti_windup,
            setpoint: q.inputs == PidInputs::SetpointMeasurement,
        })
    }

    /// The input ports: r and y, or e.
    pub fn input_ports(&self) -> Vec<PortSpec> {
        if self.setpoint {
            vec![
                PortSpec::scalar("r", "-", "setpoint"),
                PortSpec::scalar("y", "-", "measurement"),
            ]
        } else {
            vec![PortSpec::scalar("e", "-", "error (setpoint − measurement)")]
        }
    }

    /// The errors of the three terms from the inputs `u`: proportional `b·r − y`, integral
    /// `r − y`, derivative `c·r − y`.
    pub fn errors(&self, u: &Inputs) -> (f64, f64, f64) {
        if self.setpoint {
            let (r, y) = (u.scalar(0), u.scalar(1));
            (self.b * r - y, r - y, self.c * r - y)
        } else {
            let e = u.scalar(0);
            (e, e, e)
        }
    }

    /// Whether the output is limited at all.
    pub fn limited(&self) -> bool {
        self.u_min.is_finite() || self.u_max.is_finite()
    }

    /// The integrator's input given the error `e`, the unlimited output `v` and the limited
    /// `u`, with the output's saturation side (`Some(true)` at the upper limit) and the error's
    /// sign as held modes or decided here.
    pub fn integrator_input(&self, e: f64, v: f64, u: f64, saturated: Option<bool>) -> f64 {
        match self.anti_windup {
            AntiWindup::None => self.ki * e,
            AntiWindup::BackCalculation(kb) => self.ki * e + kb * (u - v),
            // stop while saturated and integrating would push further out
            AntiWindup::Clamping => match saturated {
                Some(upper) if (self.ki * e > 0.0) == upper && self.ki * e != 0.0 => 0.0,
                _ => self.ki * e,
            },
        }
    }
}

/// The continuous PID controller. States: the integral I and the derivative filter F.
#[derive(Debug)]
struct Pid {
    law: PidLaw,
    reset: Option<Direction>,
}

/// What one evaluation of the controller computes.
struct Terms {
    /// The unlimited and the limited output.
    v: f64,
    u: f64,
    /// The saturation side (`Some(true)`: upper), from the held modes or the output itself.
    saturated: Option<bool>,
    /// The integral's error and the derivative term D.
    e: f64,
    d: f64,
}

impl Pid {
    /// The first of the limits' zero-crossing functions (after the reset trigger).
    fn first_limit(&self) -> usize {
        usize::from(self.reset.is_some())
    }

    /// The integrator's and the filter's derivatives.
    fn derivatives_of(&self, t: &Terms, dx: &mut [f64]) {
        dx[0] = self.law.integrator_input(t.e, t.v, t.u, t.saturated);
        dx[1] = t.d;
    }

    fn terms(&self, ctx: &Context) -> Terms {
        let law = &self.law;
        let (e_p, e, e_d) = law.errors(&ctx.u);
        let d = law.n * (law.kd * e_d - ctx.x[1]);
        let v = law.kp * e_p + ctx.x[0] + d;
        // functions: v − u_max, v − u_min (their held sides select the output's piece)
        let k = self.first_limit();
        let above = ctx.held(k).unwrap_or(v > law.u_max);
        let below = !ctx.held(k + 1).unwrap_or(v >= law.u_min);
        let (u, saturated) = if law.limited() && above {
            (law.u_max, Some(true))
        } else if law.limited() && below {
            (law.u_min, Some(false))
        } else {
            (v, None)
        };
        Terms {
            v,
            u,
            saturated,
            e,
            d,
        }
    }
}

impl Block for Pid {
    fn spec(&self) -> BlockSpec {
        let mut inputs = self.law.input_ports();
        if self.reset.is_some() {
            inputs.push(PortSpec::scalar(
                "reset",
                "-",
                "trigger: a crossing of zero resets the integrator and the filter",
            ));
        }
        BlockSpec {
            inputs,
            outputs: vec![PortSpec::scalar(
                "u",
                "-",
                "control output, within the limits",
            )],
            n_states: 2,
            n_discrete: 0,
            feedthrough: Feedthrough::All,
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.terms(ctx).u);
        Ok(())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        self.derivatives_of(&self.terms(ctx), dx);
        Ok(())
    }

    /// Both from one evaluation of the terms.
    fn outputs_and_derivatives(
        &self,
        ctx: &Context,
        y: &mut Outputs,
        dx: &mut [f64],
    ) -> Result<(), Fault> {
        let terms = self.terms(ctx);
        y.set(0, terms.u);
        self.derivatives_of(&terms, dx);
        Ok(())
    }

    /// The reset trigger; with limits, the unlimited output against each (kinks with modes).
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        self.first_limit() + if self.law.limited() { 2 } else { 0 }
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        if self.reset.is_some() {
            z[0] = ctx.u.scalar(ctx.u.len() - 1);
        }
        if self.law.limited() {
            let k = self.first_limit();
            let v = self.terms(ctx).v;
            z[k] = v - self.law.u_max;
            z[k + 1] = v - self.law.u_min;
        }
    }

    fn zero_crossing(&self, k: usize) -> Crossing {
        match self.reset {
            Some(direction) if k == 0 => Crossing::acting("reset", direction),
            _ if k == self.first_limit() => Crossing::kink("u_max"),
            _ => Crossing::kink("u_min"),
        }
    }

    fn on_event(&self, k: usize, _ctx: &Context, x: &mut [f64]) -> EventAction {
        if self.reset.is_some() && k == 0 {
            x.fill(0.0);
        }
        EventAction::Continue
    }
}

/// The sampled PID controller. State: the integrator's and the filter's accumulators, then
/// (with a reset) the trigger at the last hit.
#[derive(Debug)]
struct PidDiscrete {
    law: PidLaw,
    rule: Integration,
    filter: Integration,
    reset: Option<Direction>,
}

/// One hit of the sampled PID: the output and what the states need.
struct Hit {
    u: f64,
    /// The integrator's and the filter's inputs, and their outputs at this hit.
    w: f64,
    d: f64,
    i: f64,
    f: f64,
}

impl PidDiscrete {
    fn hit(&self, state: &[f64], inputs: &Inputs) -> Hit {
        let law = &self.law;
        let (e_p, e, e_d) = law.errors(inputs);
        let reset = self
            .reset
            .is_some_and(|direction| direction.crossed(state[2], inputs.scalar(inputs.len() - 1)));
        let (s_i, s_f) = if reset {
            (0.0, 0.0)
        } else {
            (state[0], state[1])
        };
        // D = N·(kd·e_d − F), F = s_f + g_f·D
        let d = law.n * (law.kd * e_d - s_f) / (1.0 + law.n * self.filter.g);
        let f = s_f + self.filter.g * d;
        let v0 = law.kp * e_p + s_i + d;
        let g = self.rule.g;
        let trial = v0 + g * law.ki * e;
        let limit = if trial > law.u_max {
            Some(law.u_max)
        } else if trial < law.u_min {
            Some(law.u_min)
        } else {
            None
        };
        let w = match (limit, law.anti_windup) {
            (None, _) | (Some(_), AntiWindup::None) => law.ki * e,
            // the implicit back-calculation w = ki·e + kb·(U − v0 − g·w), solved
            (Some(limit), AntiWindup::BackCalculation(kb)) => {
                (law.ki * e + kb * (limit - v0)) / (1.0 + kb * g)
            }
            (Some(limit), AntiWindup::Clamping) => {
                law.integrator_input(e, trial, limit, Some(limit == law.u_max))
            }
        };
        let i = s_i + g * w;
        let v = law.kp * e_p + i + d;
        Hit {
            u: v.clamp(law.u_min, law.u_max),
            w,
            d,
            i,
            f,
        }
    }
}

impl Recurrence for PidDiscrete {
    fn inputs(&self) -> Vec<PortSpec> {
        let mut inputs = self.law.input_ports();
        if self.reset.is_some() {
            inputs.push(PortSpec::scalar(
                "reset",
                "-",
                "trigger: a crossing of zero between hits resets the integrator and the filter",
            ));
        }
        inputs
    }

    fn output(&self) -> PortSpec {
        PortSpec::scalar("u", "-", "control output, within the limits")
    }

    fn width(&self) -> usize {
        1
    }

    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::All
    }

    fn n_states(&self) -> usize {
        2 + usize::from(self.reset.is_some())
    }

    fn initial(&self, state: &mut [f64], held: &mut [f64]) {
        state.fill(0.0);
        held.fill(0.0);
    }

    fn at_hit(&self, state: &[f64], u: &Inputs, y: &mut [f64]) {
        y[0] = self.hit(state, u).u;
    }

    fn advance(&self, state: &mut [f64], u: &Inputs, _y: &[f64]) {
        let h = self.hit(state, u);
        state[0] = h.i + self.rule.h * h.w;
        state[1] = h.f + self.filter.h * h.d;
        if self.reset.is_some() {
            state[2] = u.scalar(u.len() - 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::{num, text};
    use crate::blocks::testing::{build, derivatives, held_outputs, outputs_at, refuses};

    fn pid(extra: Vec<(&'static str, crate::blocks::params::ParamValue)>) -> Box<dyn Block> {
        let mut given = vec![
            ("kp", num(2.0)),
            ("ki", num(3.0)),
            ("kd", num(0.5)),
            ("n", num(10.0)),
            ("b", num(0.5)),
            ("c", num(0.0)),
        ];
        given.extend(extra);
        build(&PID, given)
    }

    #[test]
    fn the_parallel_form_by_hand() {
        let b = pid(vec![]);
        // r = 1, y = 0.25, I = 0.1, F = 0.2
        let (r, y, i, f) = (1.0, 0.25, 0.1, 0.2);
        let x = [i, f];
        let d = 10.0 * (0.5 * (0.0 * r - y) - f);
        let v = 2.0 * (0.5 * r - y) + i + d;
        let u = outputs_at(&*b, &[&[r], &[y]], (0.0, 0.0), &x, &[], Wanted::All).unwrap();
        assert_eq!(u, [vec![v]]);
        let dx = derivatives(&*b, &[&[r], &[y]], 0.0, &x, &[]).unwrap();
        assert_eq!(dx, [3.0 * (r - y), d]);
    }

    #[test]
    fn limits_and_anti_windup() {
        let limits = || vec![("u_min", num(-1.0)), ("u_max", num(1.0))];
        // v = 2·(0.5·4 − 0) + 0 + 0 = 4: saturated at 1
        let x = [0.0, 0.0];
        let input: [&[f64]; 2] = [&[4.0], &[0.0]];
        let mut clamped = limits();
        clamped.push(("kd", num(0.0)));
        let b = pid(clamped);
        assert_eq!(
            outputs_at(&*b, &input, (0.0, 0.0), &x, &[], Wanted::All).unwrap(),
            [vec![1.0]]
        );
        // clamping: the error (4 > 0) pushes further up: the integrator stops
        assert_eq!(derivatives(&*b, &input, 0.0, &x, &[]).unwrap()[0], 0.0);
        // an error back toward the range integrates again: v = 2·(0.5·(−4) + 3.5) = 3 > 1,
        // e = −0.5
        let back: [&[f64]; 2] = [&[-4.0], &[-3.5]];
        assert_eq!(
            outputs_at(&*b, &back, (0.0, 0.0), &x, &[], Wanted::All).unwrap(),
            [vec![1.0]]
        );
        assert_eq!(
            derivatives(&*b, &back, 0.0, &x, &[]).unwrap()[0],
            3.0 * -0.5
        );
        // without anti-windup it winds up
        let mut none = limits();
        none.extend([("kd", num(0.0)), ("anti_windup", text("none"))]);
        let b = pid(none);
        assert_eq!(derivatives(&*b, &input, 0.0, &x, &[]).unwrap()[0], 12.0);
        // back-calculation: ki·e + kb·(u − v) = 12 + 2·(1 − 4)
        let mut bc = limits();
        bc.extend([
            ("kd", num(0.0)),
            ("anti_windup", text("back_calculation")),
            ("kb", num(2.0)),
        ]);
        let b = pid(bc);
        assert_eq!(derivatives(&*b, &input, 0.0, &x, &[]).unwrap()[0], 6.0);
        // a mode held in the linear piece passes the unlimited output within the step
        assert_eq!(held_outputs(&*b, &input, &x, &[-1.0, 1.0])[0], [4.0]);
    }

    #[test]
    fn the_error_form_and_bad_parameters() {
        let b = build(&PID, vec![("inputs", text("e")), ("kp", num(2.0))]);
        assert_eq!(b.spec().inputs.len(), 1);
        assert_eq!(
            outputs_at(&*b, &[&[0.5]], (0.0, 0.0), &[0.0, 0.0], &[], Wanted::All).unwrap(),
            [vec![1.0]]
        );
        refuses(&PID, vec![("n", num(0.0))], "n", "positive");
        refuses(
            &PID,
            vec![("u_min", num(2.0)), ("u_max", num(1.0))],
            "u_min",
            "must not exceed",
        );
    }

    #[test]
    fn the_sampled_pid_by_hand() {
        use crate::blocks::testing::drive;
        let sampled = |extra: Vec<(&'static str, crate::blocks::params::ParamValue)>| {
            let mut given = vec![
                ("kp", num(2.0)),
                ("ki", num(3.0)),
                ("sample_time", num(0.1)),
            ];
            given.extend(extra);
            build(&PID_DISCRETE, given)
        };
        let unit_error = |_: f64| vec![vec![1.0], vec![0.0]];
        let u = |b: &dyn Block, n: usize| -> Vec<f64> {
            drive(b, 0.1, n, unit_error)
                .into_iter()
                .map(|v| v[0])
                .collect()
        };
        // PI, forward Euler: I[k] = 0.3·k; backward Euler: 0.3·(k + 1)
        let fe = u(&*sampled(vec![]), 4);
        let be = u(&*sampled(vec![("method", text("backward_euler"))]), 4);
        for k in 0..4 {
            assert!((fe[k] - (2.0 + 0.3 * k as f64)).abs() < 1e-12, "{fe:?}");
            assert!(
                (be[k] - (2.0 + 0.3 * (k + 1) as f64)).abs() < 1e-12,
                "{be:?}"
            );
        }
        // the derivative filter under backward Euler: D[k] = N·(kd − F[k−1])/(1 + N·Ts)
        let pd = u(
            &*sampled(vec![
                ("ki", num(0.0)),
                ("kd", num(0.5)),
                ("n", num(20.0)),
                ("filter_method", text("backward_euler")),
            ]),
            3,
        );
        let mut f = 0.0;
        for (k, uk) in pd.iter().enumerate() {
            let d = 20.0 * (0.5 - f) / (1.0 + 20.0 * 0.1);
            f += 0.1 * d;
            assert!((uk - (2.0 + d)).abs() < 1e-12, "{k}: {uk} vs {}", 2.0 + d);
        }
        // limited at 2.5: back-calculation feeds kb·(u − v) back; clamping holds the integral
        let limited = |anti: &str| {
            u(
                &*sampled(vec![
                    ("u_max", num(2.5)),
                    ("anti_windup", text(anti)),
                    ("kb", num(1.0)),
                    // an integral state shows in the output only from the next hit on
                ]),
                5,
            )
        };
        assert_eq!(limited("back_calculation")[..3], [2.0, 2.3, 2.5]);
        assert_eq!(limited("clamping"), [2.0, 2.3, 2.5, 2.5, 2.5]);
        // wound up without anti-windup: the integral keeps growing past the limit, hidden by
        // the saturation; back-calculation's integral after hit 3 is 0.6 + 0.29 + 0.261
        let bc = sampled(vec![
            ("u_max", num(2.5)),
            ("anti_windup", text("back_calculation")),
            ("kb", num(1.0)),
        ]);
        let (x, mut xd) = crate::blocks::testing::initial(&*bc);
        for k in 0..4 {
            let t = k as f64 * 0.1;
            xd = crate::blocks::testing::update(&*bc, &[&[1.0], &[0.0]], t, &x, &xd);
        }
        assert!((xd[0] - (0.6 + 0.29 + 0.261)).abs() < 1e-12, "{}", xd[0]);
        refuses(
            &PID_DISCRETE,
            vec![
                ("kd", num(1.0)),
                ("n", num(100.0)),
                ("sample_time", num(0.1)),
            ],
            "n",
            "unstable",
        );
    }
}
