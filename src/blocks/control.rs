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

use super::continuous::{RESET, optional_limits, reset_direction};
use super::params::{BuildError, ParamKind, ParamSpec, Params};
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Direction, EventAction, Family, Fault,
    Feedthrough, Outputs, PortSpec,
};

/// The control block types.
pub const TYPES: &[BlockType] = &[PID];

/// The parameters the PID blocks share.
const GAINS: [ParamSpec; 10] = [
    ParamSpec::number("kp", "-", "1.0", "proportional gain"),
    ParamSpec::number("ki", "1/s", "0.0", "integral gain"),
    ParamSpec::number("kd", "s", "0.0", "derivative gain"),
    ParamSpec::number(
        "n",
        "1/s",
        "100.0",
        "derivative filter coefficient N (> 0): D = kd·N·s/(s + N)",
    ),
    ParamSpec::number("b", "1", "1.0", "setpoint weight of the proportional term"),
    ParamSpec::number("c", "1", "1.0", "setpoint weight of the derivative term"),
    ParamSpec::optional(
        "u_min",
        ParamKind::Number,
        "-",
        "lower output limit (none when absent)",
    ),
    ParamSpec::optional(
        "u_max",
        ParamKind::Number,
        "-",
        "upper output limit (none when absent)",
    ),
    ParamSpec::with_default(
        "anti_windup",
        ParamKind::Choice(&["none", "clamping", "back_calculation"]),
        "",
        "clamping",
        "what keeps the integrator from winding up while the output is limited",
    ),
    ParamSpec::number(
        "kb",
        "1/s",
        "1.0",
        "back-calculation gain (with anti_windup: back_calculation)",
    ),
];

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
          Ports: r (-) setpoint, y (-) measurement (or e (-) the error); reset (-) trigger; \
          u (-) the limited output.\n\
          Simulink: PID Controller (Parallel, Filtered derivative, Setpoint weighting, Output \
          saturation, Anti-windup clamping / back-calculation, External reset); bdsim: PID.",
    params: &[
        GAINS[0],
        GAINS[1],
        GAINS[2],
        GAINS[3],
        GAINS[4],
        GAINS[5],
        GAINS[6],
        GAINS[7],
        GAINS[8],
        GAINS[9],
        ParamSpec::with_default(
            "inputs",
            ParamKind::Choice(&["ry", "e"]),
            "",
            "ry",
            "ry: setpoint r and measurement y; e: the error alone",
        ),
        RESET,
    ],
    build: |p| Ok(Box::new(Pid::from_params(p)?)),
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
    /// The law from the shared parameters.
    pub fn from_params(p: &Params) -> Result<Self, BuildError> {
        let (u_min, u_max) = optional_limits(p, "u_min", "u_max")?;
        let anti_windup = match p.text("anti_windup")? {
            "none" => AntiWindup::None,
            "back_calculation" => AntiWindup::BackCalculation(p.non_negative("kb")?),
            _ => AntiWindup::Clamping,
        };
        Ok(Self {
            kp: p.number("kp")?,
            ki: p.number("ki")?,
            kd: p.number("kd")?,
            n: p.positive("n")?,
            b: p.number("b")?,
            c: p.number("c")?,
            u_min,
            u_max,
            anti_windup,
            setpoint: p.text("inputs")? == "ry",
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

    /// The errors of the three terms: proportional `b·r − y`, integral `r − y`, derivative
    /// `c·r − y`.
    pub fn errors(&self, ctx: &Context) -> (f64, f64, f64) {
        if self.setpoint {
            let (r, y) = (ctx.u.scalar(0), ctx.u.scalar(1));
            (self.b * r - y, r - y, self.c * r - y)
        } else {
            let e = ctx.u.scalar(0);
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
    fn from_params(p: &Params) -> Result<Self, BuildError> {
        Ok(Self {
            law: PidLaw::from_params(p)?,
            reset: reset_direction(p)?,
        })
    }

    /// The first of the limits' zero-crossing functions (after the reset trigger).
    fn first_limit(&self) -> usize {
        usize::from(self.reset.is_some())
    }

    fn terms(&self, ctx: &Context) -> Terms {
        let law = &self.law;
        let (e_p, e, e_d) = law.errors(ctx);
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
        let t = self.terms(ctx);
        dx[0] = self.law.integrator_input(t.e, t.v, t.u, t.saturated);
        dx[1] = t.d;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{num, text};
    use crate::blocks::sources::testing::{build, derivatives, held_out, outputs_at, refuses};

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
        let u = outputs_at(&*b, &[&[r], &[y]], (0.0, 0.0), &x, &[]).unwrap();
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
            outputs_at(&*b, &input, (0.0, 0.0), &x, &[]).unwrap(),
            [vec![1.0]]
        );
        // clamping: the error (4 > 0) pushes further up: the integrator stops
        assert_eq!(derivatives(&*b, &input, 0.0, &x, &[]).unwrap()[0], 0.0);
        // an error back toward the range integrates again: v = 2·(0.5·(−4) + 3.5) = 3 > 1,
        // e = −0.5
        let back: [&[f64]; 2] = [&[-4.0], &[-3.5]];
        assert_eq!(
            outputs_at(&*b, &back, (0.0, 0.0), &x, &[]).unwrap(),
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
        assert_eq!(held_out(&*b, &input, &x, &[-1.0, 1.0]), [4.0]);
    }

    #[test]
    fn the_error_form_and_bad_parameters() {
        let b = build(&PID, vec![("inputs", text("e")), ("kp", num(2.0))]);
        assert_eq!(b.spec().inputs.len(), 1);
        assert_eq!(
            outputs_at(&*b, &[&[0.5]], (0.0, 0.0), &[0.0, 0.0], &[]).unwrap(),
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
}
