//! Primitive blocks: sources, signals computed from time alone (no inputs, no feedthrough).
//!
//! Piecewise sources (`step`, `ramp`, `pulse`, `from_table`) follow the left-limit rule of the
//! [module docs](super): the piece is chosen from the step start [`Context::t_step`] and
//! evaluated at the stage time [`Context::t`]. A breakpoint counts as reached when `t_step` is
//! within `TIME_TOL` (relative; the blocks' kit) of it, so a step grid that lands on a breakpoint up to rounding
//! (`7 × 0.1` is not exactly `0.7`) still switches at that step. Smooth sources (`sine`, `clock`)
//! are evaluated at `t`.

use std::f64::consts::TAU;

use super::emit::{Binary, Emitter, Num, Unary};
use super::kit::{Extrapolation, Rows, TIME_TOL, Table, ahead, reached};
use super::params::BuildError;
use super::params::typed::{NonNegative, Positive};
use super::{Block, BlockSpec, BlockType, Context, Family, Fault, Inline, Outputs, PortSpec};

/// The sources block types.
pub const TYPES: &[BlockType] = &[CONSTANT, INPORT, STEP, RAMP, SINE, PULSE, CLOCK, FROM_TABLE];

/// A scalar signal of time, turned into a source block by [`Source`].
pub(crate) trait Signal: std::fmt::Debug + Send + Sync + 'static {
    /// Unit of the output.
    const UNIT: &'static str;
    /// Doc of the output.
    const DOC: &'static str;
    /// The value at stage time `t` of the piece chosen at step start `t_step`.
    fn value(&self, t: f64, t_step: f64) -> f64;

    /// The first breakpoint not yet reached at `t` (see [`Block::next_breakpoint`]).
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }

    /// [`Signal::value`] as arithmetic (see [`Block::emit`]), when it can be written so.
    fn emit(&self, _e: &mut dyn Emitter) -> Option<Num> {
        None
    }
}

/// A block with one scalar output `out` = the signal's value.
#[derive(Debug)]
struct Source<S>(S);

impl<S: Signal> Block for Source<S> {
    fn spec(&self) -> BlockSpec {
        BlockSpec::source(vec![PortSpec::scalar("out", S::UNIT, S::DOC)])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.0.value(ctx.t, ctx.t_step));
        Ok(())
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.0.next_breakpoint(t)
    }

    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], _inputs: &[Num]) -> Option<Vec<Num>> {
        Some(vec![self.0.emit(e)?])
    }
}

pub(crate) fn source<S: Signal>(signal: S) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Source(signal)))
}

crate::block_params! {
    /// The parameters of `constant`.
    struct ConstantParams {
        value: Vec<f64> = 1.0, "-", "the value output at all times (a list for a vector signal)";
    }
}

/// `constant`: a fixed scalar or vector.
pub const CONSTANT: BlockType = BlockType {
    name: "constant",
    family: Family::Sources,
    summary: "A constant scalar or vector signal",
    doc: "out = value; the output width is the length of `value`.\n\
          Simulink: Constant; bdsim: Constant.",
    params: ConstantParams::SPECS,
    build: |p| {
        let ConstantParams { value } = ConstantParams::read(p)?;
        if value.is_empty() {
            return Err(BuildError::param(
                "value",
                "`value` is empty; give at least one number",
            ));
        }
        Ok(Box::new(Constant { value }))
    },
};

#[derive(Debug)]
struct Constant {
    value: Vec<f64>,
}

impl Block for Constant {
    fn spec(&self) -> BlockSpec {
        BlockSpec::source(vec![PortSpec::new(
            "out",
            self.value.len(),
            "-",
            "the constant value",
        )])
    }

    fn outputs(&self, _ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.port(0).copy_from_slice(&self.value);
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::Values(&self.value))
    }
}

crate::block_params! {
    /// The parameters of `inport`.
    struct InportParams {
        value: Vec<f64> = 0.0, "-", "the value until an importer sets it: the input's `default` (a list for a vector signal)";
    }
}

/// `inport`: a top-level input of the diagram.
pub const INPORT: BlockType = BlockType {
    name: "inport",
    family: Family::Sources,
    summary: "A top-level input of the diagram: its default, or what an FMU's importer sets",
    doc: "out = the input's value, held as a discrete state: `value` (the `default` of the \
          diagram's `inputs:` entry) from the start, replaced only between steps by whoever runs \
          the diagram as an FMU (fmi2SetReal, fmi3SetFloat64). The resolver makes one for each \
          entry of a top-level diagram's `inputs:`, named like it.\n\
          Simulink: Inport (root level); bdsim: —.",
    params: InportParams::SPECS,
    build: |p| {
        let InportParams { value } = InportParams::read(p)?;
        if value.is_empty() {
            return Err(BuildError::param(
                "value",
                "`value` is empty; give one number per element",
            ));
        }
        Ok(Box::new(Inport { value }))
    },
};

#[derive(Debug)]
struct Inport {
    value: Vec<f64>,
}

impl Block for Inport {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            n_discrete: self.value.len(),
            ..BlockSpec::source(vec![PortSpec::new(
                "out",
                self.value.len(),
                "-",
                "the input's value",
            )])
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        xd0.copy_from_slice(&self.value);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.port(0).copy_from_slice(ctx.xd);
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::DiscreteState)
    }
}

crate::block_params! {
    /// The parameters of `step`.
    struct StepParams {
        time: f64 = 1.0, "s", "time of the step";
        before: f64 = 0.0, "-", "value before the step";
        after: f64 = 1.0, "-", "value from the step on";
    }
}

/// `step`: jumps from `before` to `after` at `time`.
pub const STEP: BlockType = BlockType {
    name: "step",
    family: Family::Sources,
    summary: "A step from `before` to `after` at `time`",
    doc: "out = before while t_step < time, after from the step that starts at or after `time` \
          (left-limit rule: the value is held through a solver step).\n\
          Simulink: Step (Step time, Initial value, Final value); bdsim: Step.",
    params: StepParams::SPECS,
    build: |p| {
        let StepParams {
            time,
            before,
            after,
        } = StepParams::read(p)?;
        source(Step {
            time,
            before,
            after,
        })
    },
};

#[derive(Debug)]
struct Step {
    time: f64,
    before: f64,
    after: f64,
}

impl Signal for Step {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "`before`, then `after` from `time` on";

    fn value(&self, _t: f64, t_step: f64) -> f64 {
        if reached(t_step, self.time) {
            self.after
        } else {
            self.before
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        ahead(t, self.time)
    }

    fn emit(&self, e: &mut dyn Emitter) -> Option<Num> {
        let t_step = e.step_time();
        // `reached(t_step, time)` with its threshold computed here, as `reached` computes it
        let threshold = e.constant(self.time - TIME_TOL * self.time.abs().max(1.0));
        let reached = e.binary(Binary::Ge, t_step, threshold);
        let (after, before) = (e.constant(self.after), e.constant(self.before));
        Some(e.select(reached, after, before))
    }
}

crate::block_params! {
    /// The parameters of `ramp`.
    struct RampParams {
        slope: f64 = 1.0, "-/s", "rate of rise after `start`";
        start: f64 = 0.0, "s", "time the ramp begins";
        initial: f64 = 0.0, "-", "value before and at `start`";
    }
}

/// `ramp`: constant, then rising with `slope` from `start`.
pub const RAMP: BlockType = BlockType {
    name: "ramp",
    family: Family::Sources,
    summary: "A ramp of `slope` starting at `start` from `initial`",
    doc: "out = initial + slope·max(0, t − start); the piece (flat or rising) is chosen from \
          t_step and evaluated at t, so a step that begins before `start` stays flat.\n\
          Simulink: Ramp (Slope, Start time, Initial output); bdsim: Ramp.",
    params: RampParams::SPECS,
    build: |p| {
        let RampParams {
            slope,
            start,
            initial,
        } = RampParams::read(p)?;
        source(Ramp {
            slope,
            start,
            initial,
        })
    },
};

#[derive(Debug)]
struct Ramp {
    slope: f64,
    start: f64,
    initial: f64,
}

impl Signal for Ramp {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "`initial`, then rising with `slope` from `start`";

    fn value(&self, t: f64, t_step: f64) -> f64 {
        if reached(t_step, self.start) {
            self.initial + self.slope * (t - self.start)
        } else {
            self.initial
        }
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        ahead(t, self.start)
    }
}

crate::block_params! {
    /// The parameters of `sine`.
    struct SineParams {
        amplitude: f64 = 1.0, "-", "peak deviation from `bias`";
        frequency: f64 = 1.0, "Hz", "frequency f";
        phase: f64 = 0.0, "rad", "phase at t = 0";
        bias: f64 = 0.0, "-", "offset added to the sinusoid";
    }
}

/// `sine`: a sinusoid.
pub const SINE: BlockType = BlockType {
    name: "sine",
    family: Family::Sources,
    summary: "A sine wave: bias + amplitude·sin(2π·frequency·t + phase)",
    doc: "out = bias + amplitude·sin(2π f t + phase), evaluated at the stage time (smooth).\n\
          Simulink: Sine Wave (time based); bdsim: WaveForm(wave='sine').",
    params: SineParams::SPECS,
    build: |p| {
        let SineParams {
            amplitude,
            frequency,
            phase,
            bias,
        } = SineParams::read(p)?;
        source(Sine {
            amplitude,
            omega: TAU * frequency,
            phase,
            bias,
        })
    },
};

#[derive(Debug)]
struct Sine {
    amplitude: f64,
    /// Angular frequency (rad/s).
    omega: f64,
    phase: f64,
    bias: f64,
}

impl Signal for Sine {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "bias + amplitude·sin(2π f t + phase)";

    fn value(&self, t: f64, _t_step: f64) -> f64 {
        self.bias + self.amplitude * (self.omega * t + self.phase).sin()
    }

    fn emit(&self, e: &mut dyn Emitter) -> Option<Num> {
        let t = e.time();
        let omega = e.constant(self.omega);
        let angle = e.mul(omega, t);
        let phase = e.constant(self.phase);
        let angle = e.add(angle, phase);
        let s = e.unary(Unary::Sin, angle);
        let amplitude = e.constant(self.amplitude);
        let wave = e.mul(amplitude, s);
        let bias = e.constant(self.bias);
        Some(e.add(bias, wave))
    }
}

crate::block_params! {
    /// The parameters of `pulse`.
    struct PulseParams {
        amplitude: f64 = 1.0, "-", "value while high";
        period: Positive = 1.0, "s", "length of one cycle (> 0)";
        duty: f64 = 0.5, "1", "fraction of the period that is high (0 < duty < 1)";
        delay: NonNegative = 0.0, "s", "time of the first rising edge (≥ 0)";
    }
}

/// `pulse`: a rectangular pulse train.
pub const PULSE: BlockType = BlockType {
    name: "pulse",
    family: Family::Sources,
    summary: "A rectangular pulse train of `amplitude`, `period` and `duty`",
    doc: "out = amplitude during the first duty·period of every period after `delay`, 0 \
          otherwise (and 0 before `delay`); the level is chosen from t_step and held through a \
          solver step.\n\
          Simulink: Pulse Generator (time based; Amplitude, Period, Pulse width in %, Phase \
          delay); bdsim: WaveForm(wave='square').",
    params: PulseParams::SPECS,
    build: |p| {
        let PulseParams {
            amplitude,
            period: Positive(period),
            duty,
            delay: NonNegative(delay),
        } = PulseParams::read(p)?;
        if !(duty > 0.0 && duty < 1.0) {
            return Err(BuildError::param(
                "duty",
                format!(
                    "`duty` must lie strictly between 0 and 1 (a fraction of the period), found {duty}"
                ),
            ));
        }
        source(Pulse {
            amplitude,
            period,
            duty,
            delay,
        })
    },
};

#[derive(Debug)]
struct Pulse {
    amplitude: f64,
    period: f64,
    duty: f64,
    delay: f64,
}

impl Signal for Pulse {
    const UNIT: &'static str = "-";
    const DOC: &'static str = "`amplitude` while high, 0 while low";

    fn value(&self, _t: f64, t_step: f64) -> f64 {
        if !reached(t_step, self.delay) {
            return 0.0;
        }
        let cycles = (t_step - self.delay) / self.period;
        let phase = cycles - (cycles + TIME_TOL).floor();
        if phase + TIME_TOL < self.duty {
            self.amplitude
        } else {
            0.0
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        if !reached(t, self.delay) {
            return Some(self.delay);
        }
        // the rise and fall of the current cycle and the next rise
        let k = ((t - self.delay) / self.period).floor();
        let start = self.delay + k * self.period;
        [
            start + self.duty * self.period,
            start + self.period,
            start + (1.0 + self.duty) * self.period,
        ]
        .into_iter()
        .find(|&b| !reached(t, b))
    }
}

/// `clock`: the simulation time.
pub const CLOCK: BlockType = BlockType {
    name: "clock",
    family: Family::Sources,
    summary: "The simulation time t",
    doc: "out = t (the stage time).\n\
          Simulink: Clock; bdsim: Time.",
    params: &[],
    build: |_| source(Clock),
};

#[derive(Debug)]
struct Clock;

impl Signal for Clock {
    const UNIT: &'static str = "s";
    const DOC: &'static str = "the simulation time";

    fn value(&self, t: f64, _t_step: f64) -> f64 {
        t
    }
}

crate::block_params! {
    /// The parameters of `from_table`.
    struct FromTableParams {
        time: Vec<f64>, example [0, 1, 2], "s", "time points, strictly increasing (at least two)";
        values: Rows, example [0, 1, 0], "-", "value at each time point: a list, or one row per time point for a vector output";
        extrapolation: Extrapolation = hold, "", "beyond the ends: hold the end values, or extend the end segments";
    }
}

/// `from_table`: a piecewise-linear signal through (time, value) points.
pub const FROM_TABLE: BlockType = BlockType {
    name: "from_table",
    family: Family::Sources,
    summary: "A piecewise-linear signal through (time, value) points",
    doc: "out = linear interpolation of `values` over `time`. The segment is chosen from \
          t_step and evaluated at t, so inside a solver step the segment containing the step's \
          start is extended (left-limit rule). Before the first and after the last point the \
          end value is held, or with `extrapolation: linear` the end segment is extended.\n\
          `values` is a list (scalar output, one value per time point) or a list of rows, one \
          row per time point (vector output of the row length).\n\
          Simulink: From Workspace / 1-D Lookup Table of time; bdsim: Piecewise.",
    params: FromTableParams::SPECS,
    build: |p| {
        let FromTableParams {
            time,
            values: Rows(rows),
            extrapolation,
        } = FromTableParams::read(p)?;
        let table = Table::checked(time, "time", "values", rows, extrapolation)?;
        Ok(Box::new(FromTable { table }))
    },
};

#[derive(Debug)]
struct FromTable {
    table: Table,
}

impl Block for FromTable {
    fn spec(&self) -> BlockSpec {
        BlockSpec::source(vec![PortSpec::new(
            "out",
            self.table.width(),
            "-",
            "the table interpolated at t",
        )])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        self.table.row_into(ctx.t_step, ctx.t, y.port(0));
        Ok(())
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.table.next_breakpoint(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{ParamValue, list, num, text};
    use crate::blocks::testing::{build, outputs, refuses, rows};

    #[test]
    fn constant_outputs_its_value_and_width() {
        let b = build(&CONSTANT, vec![("value", list(&[1.5, -2.0, 3.0]))]);
        assert_eq!(outputs(&*b, &[], (7.0, 7.0))[0], [1.5, -2.0, 3.0]);
        assert_eq!(
            outputs(&*build(&CONSTANT, vec![]), &[], (0.0, 0.0))[0],
            [1.0]
        );
        refuses(&CONSTANT, vec![("value", list(&[]))], "value", "empty");
    }

    #[test]
    fn step_switches_by_the_step_start() {
        let b = build(
            &STEP,
            vec![
                ("time", num(1.0)),
                ("before", num(2.0)),
                ("after", num(5.0)),
            ],
        );
        assert_eq!(outputs(&*b, &[], (0.5, 0.5))[0], [2.0]);
        // A stage past the breakpoint in a step that began before it: the earlier piece.
        assert_eq!(outputs(&*b, &[], (1.005, 0.99))[0], [2.0]);
        // The step that starts at the breakpoint, or after it: the new piece.
        assert_eq!(outputs(&*b, &[], (1.0, 1.0))[0], [5.0]);
        assert_eq!(outputs(&*b, &[], (1.01, 1.0))[0], [5.0]);
        // A grid that lands on the breakpoint up to rounding still switches there.
        assert_eq!(outputs(&*b, &[], (1.0, 1.0 - 1e-14))[0], [5.0]);
    }

    #[test]
    fn ramp_chooses_its_piece_from_the_step_start() {
        let b = build(
            &RAMP,
            vec![
                ("slope", num(2.0)),
                ("start", num(1.0)),
                ("initial", num(3.0)),
            ],
        );
        assert_eq!(outputs(&*b, &[], (0.5, 0.5))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (1.05, 0.95))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (1.0, 1.0))[0], [3.0]);
        let y = outputs(&*b, &[], (1.25, 1.0))[0][0];
        assert!((y - 3.5).abs() < 1e-12, "{y}");
        let y = outputs(&*b, &[], (2.5, 2.5))[0][0];
        assert!((y - 6.0).abs() < 1e-12, "{y}");
    }

    #[test]
    fn sine_is_evaluated_at_the_stage_time() {
        let b = build(
            &SINE,
            vec![
                ("amplitude", num(2.0)),
                ("frequency", num(0.5)),
                ("phase", num(0.25)),
                ("bias", num(1.0)),
            ],
        );
        // 1 + 2 sin(π·0.3 + 0.25), whatever t_step is.
        let expected = 1.0 + 2.0 * (std::f64::consts::PI * 0.3 + 0.25).sin();
        assert!((outputs(&*b, &[], (0.3, 0.2))[0][0] - expected).abs() < 1e-12);
        assert!((outputs(&*b, &[], (0.0, 0.0))[0][0] - (1.0 + 2.0 * 0.25f64.sin())).abs() < 1e-12);
    }

    #[test]
    fn pulse_is_held_by_the_step_start() {
        let b = build(
            &PULSE,
            vec![
                ("amplitude", num(3.0)),
                ("period", num(2.0)),
                ("duty", num(0.25)),
                ("delay", num(1.0)),
            ],
        );
        // High on [1, 1.5), [3, 3.5), …; 0 before the delay.
        assert_eq!(outputs(&*b, &[], (0.5, 0.5))[0], [0.0]);
        assert_eq!(outputs(&*b, &[], (1.02, 0.98))[0], [0.0]);
        assert_eq!(outputs(&*b, &[], (1.0, 1.0))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (1.3, 1.2))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (1.55, 1.45))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (1.5, 1.5))[0], [0.0]);
        assert_eq!(outputs(&*b, &[], (2.9, 2.9))[0], [0.0]);
        assert_eq!(outputs(&*b, &[], (3.05, 2.95))[0], [0.0]);
        assert_eq!(outputs(&*b, &[], (3.0, 3.0))[0], [3.0]);
        assert_eq!(outputs(&*b, &[], (3.5, 3.5 - 1e-13))[0], [0.0]);
    }

    #[test]
    fn pulse_refuses_bad_duty_period_and_delay() {
        refuses(&PULSE, vec![("duty", num(1.0))], "duty", "between 0 and 1");
        refuses(&PULSE, vec![("duty", num(0.0))], "duty", "between 0 and 1");
        refuses(&PULSE, vec![("period", num(0.0))], "period", "positive");
        refuses(
            &PULSE,
            vec![("delay", num(-1.0))],
            "delay",
            "zero or positive",
        );
    }

    #[test]
    fn clock_is_the_stage_time() {
        assert_eq!(
            outputs(&*build(&CLOCK, vec![]), &[], (0.375, 0.25))[0],
            [0.375]
        );
    }

    #[test]
    fn from_table_extends_the_segment_of_the_step_start() {
        let b = build(
            &FROM_TABLE,
            vec![
                ("time", list(&[0.0, 1.0, 3.0])),
                ("values", list(&[0.0, 2.0, 1.0])),
            ],
        );
        assert_eq!(outputs(&*b, &[], (0.5, 0.5))[0], [1.0]);
        // Past the breakpoint at 1 in a step that began before it: segment 0 extended.
        assert!((outputs(&*b, &[], (1.1, 0.9))[0][0] - 2.2).abs() < 1e-12);
        // From the breakpoint on: segment 1.
        assert!((outputs(&*b, &[], (1.1, 1.0))[0][0] - 1.95).abs() < 1e-12);
        assert_eq!(outputs(&*b, &[], (2.0, 2.0))[0], [1.5]);
        // Held beyond the ends.
        assert_eq!(outputs(&*b, &[], (5.0, 5.0))[0], [1.0]);
        assert_eq!(outputs(&*b, &[], (-1.0, -1.0))[0], [0.0]);
        // The last segment, extended past the end within its step.
        assert!((outputs(&*b, &[], (3.2, 2.9))[0][0] - 0.9).abs() < 1e-12);
    }

    #[test]
    fn from_table_extrapolates_linearly_and_outputs_rows() {
        let b = build(
            &FROM_TABLE,
            vec![
                ("time", list(&[0.0, 2.0])),
                ("values", rows(&[&[0.0, 10.0], &[4.0, 6.0]])),
                ("extrapolation", text("linear")),
            ],
        );
        assert_eq!(outputs(&*b, &[], (1.0, 1.0))[0], [2.0, 8.0]);
        assert_eq!(outputs(&*b, &[], (3.0, 3.0))[0], [6.0, 4.0]);
        assert_eq!(outputs(&*b, &[], (-1.0, -1.0))[0], [-2.0, 12.0]);
    }

    #[test]
    fn from_table_refuses_bad_tables() {
        let bad = |time: &[f64], values: ParamValue, param: &str, words: &str| {
            refuses(
                &FROM_TABLE,
                vec![("time", list(time)), ("values", values)],
                param,
                words,
            );
        };
        bad(
            &[0.0, 1.0, 1.0],
            list(&[0.0, 1.0, 2.0]),
            "time",
            "strictly increasing",
        );
        bad(&[0.0, 1.0], list(&[0.0, 1.0, 2.0]), "values", "3 ");
        bad(&[0.0], list(&[0.0]), "time", "at least two");
        refuses(
            &FROM_TABLE,
            vec![
                ("time", list(&[0.0, 1.0])),
                ("values", list(&[0.0, 1.0])),
                ("extrapolation", text("hld")),
            ],
            "extrapolation",
            "hold",
        );
    }
}
