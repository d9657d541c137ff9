//! Primitive blocks: discrete, whose states (in the engine's `xd`) change only in
//! [`Block::update`], which the engine calls once per major step after logging the outputs at
//! that step.
//!
//! Sampled blocks (`zoh`, `unit_delay`) hit at t = k·Ts; a major time counts as a hit when it
//! is at or past the next hit time (kept as a discrete state) less 1e-9·Ts, so a hit off the
//! step grid acts at the first major time after it. The update then moves the next hit to the
//! first k·Ts beyond that time (computed by multiplication, so hits do not drift).

use super::params::{BuildError, Params};
use super::sampled::{ClockParams, SampleClock};
use super::{
    Block, BlockSpec, BlockType, Context, Family, Fault, Feedthrough, Inline, Outputs, PortSpec,
};

/// The discrete block types.
pub const TYPES: &[BlockType] = &[MEMORY, ZOH, UNIT_DELAY];

crate::block_params! {
    /// The `x0` parameter of the discrete blocks.
    struct InitialOutput {
        x0: Vec<f64> = 0.0, "-", "initial output (a list for a vector)";
    }
}

crate::block_params! {
    /// The parameters of `zoh` and `unit_delay`.
    struct SampledParams {
        ..clock: ClockParams;
        ..initial: InitialOutput;
    }
}

/// The `x0` parameter, non-empty.
fn initial_output(initial: InitialOutput) -> Result<Vec<f64>, BuildError> {
    let x0 = initial.x0;
    if x0.is_empty() {
        return Err(BuildError::param(
            "x0",
            "`x0` is empty; give one initial value per element",
        ));
    }
    Ok(x0)
}

/// `memory`: the input of the previous major step.
pub const MEMORY: BlockType = BlockType {
    name: "memory",
    family: Family::Discrete,
    summary: "Outputs its input of the previous major step",
    doc: "out(t_n) = in(t_{n−1}), out(t_0) = x0; during the solver stages of the step from t_n \
          it reads in(t_n). No direct feedthrough: it breaks algebraic loops.\n\
          Simulink: Memory; bdsim: —.",
    params: InitialOutput::SPECS,
    build: |p| {
        Ok(Box::new(Memory {
            x0: initial_output(InitialOutput::read(p)?)?,
        }))
    },
};

#[derive(Debug)]
struct Memory {
    x0: Vec<f64>,
}

impl Block for Memory {
    fn spec(&self) -> BlockSpec {
        let n = self.x0.len();
        BlockSpec {
            inputs: vec![PortSpec::new("in", n, "-", "signal to remember")],
            outputs: vec![PortSpec::new(
                "out",
                n,
                "-",
                "the input at the previous major step",
            )],
            n_states: 0,
            n_discrete: n,
            feedthrough: Feedthrough::None,
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        xd0.copy_from_slice(&self.x0);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.port(0).copy_from_slice(ctx.xd);
        Ok(())
    }

    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::DiscreteState)
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        xd.copy_from_slice(ctx.u.port(0));
    }

    fn latches_its_input(&self) -> bool {
        true
    }
}

/// `zoh`: samples every Ts and holds.
pub const ZOH: BlockType = BlockType {
    name: "zoh",
    family: Family::Discrete,
    summary: "Zero-order hold: samples its input every `sample_time` and holds it",
    doc: "out = in(k·Ts) from the sample at k·Ts until the next one (hits at offset + k·Ts; a \
          variable-step method ends a step on every hit, a fixed dt must divide Ts and the \
          offset); at a sample instant the \
          output is the new sample (direct feedthrough). The first sample is at t = offset; x0 \
          is the held value before it.\n\
          Simulink: Zero-Order Hold; bdsim: ZOH.",
    params: SampledParams::SPECS,
    build: |p| sampled(p, false),
};

/// `unit_delay`: one sample of delay.
pub const UNIT_DELAY: BlockType = BlockType {
    name: "unit_delay",
    family: Family::Discrete,
    summary: "Delays its sampled input by one sample period",
    doc: "y(k) = u(k−1) at the sample hits t = offset + k·Ts, y(0) = x0, held between hits \
          (sample hits as for `zoh`). No direct feedthrough: it breaks algebraic loops.\n\
          Simulink: Unit Delay; bdsim: —.",
    params: SampledParams::SPECS,
    build: |p| sampled(p, true),
};

fn sampled(p: &Params, delay: bool) -> Result<Box<dyn Block>, BuildError> {
    let q = SampledParams::read(p)?;
    Ok(Box::new(Sampled {
        clock: SampleClock::from(q.clock),
        x0: initial_output(q.initial)?,
        delay,
    }))
}

/// A zero-order hold, or with `delay` a unit delay. Discrete states: the held output, then
/// (with `delay`) the input latched at the last hit, then the next hit time.
#[derive(Debug)]
struct Sampled {
    clock: SampleClock,
    x0: Vec<f64>,
    delay: bool,
}

impl Block for Sampled {
    fn spec(&self) -> BlockSpec {
        let n = self.x0.len();
        BlockSpec {
            inputs: vec![PortSpec::new("in", n, "-", "signal to sample")],
            outputs: vec![PortSpec::new(
                "out",
                n,
                "-",
                if self.delay {
                    "the sample of one period before"
                } else {
                    "the last sample"
                },
            )],
            n_states: 0,
            n_discrete: if self.delay { 2 * n + 1 } else { n + 1 },
            feedthrough: if self.delay {
                Feedthrough::None
            } else {
                Feedthrough::All
            },
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        let n = self.x0.len();
        xd0[..n].copy_from_slice(&self.x0);
        if self.delay {
            xd0[n..2 * n].copy_from_slice(&self.x0);
        }
        xd0[xd0.len() - 1] = self.clock.offset;
    }

    fn sample_time(&self) -> Option<(f64, f64)> {
        Some((self.clock.ts, self.clock.offset))
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Some(self.clock.hit_after(t))
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let n = self.x0.len();
        let (held, rest) = ctx.xd.split_at(n);
        let Some((&next, latched)) = rest.split_last() else {
            return Ok(());
        };
        let value = if ctx.t == ctx.t_step && self.clock.is_hit(ctx.t, next) {
            if self.delay { latched } else { ctx.u.port(0) }
        } else {
            held
        };
        y.port(0).copy_from_slice(value);
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        let n = self.x0.len();
        let (held, rest) = xd.split_at_mut(n);
        let Some((next, latched)) = rest.split_last_mut() else {
            return;
        };
        if !self.clock.is_hit(ctx.t, *next) {
            return;
        }
        if self.delay {
            held.copy_from_slice(latched);
            latched.copy_from_slice(ctx.u.port(0));
        } else {
            held.copy_from_slice(ctx.u.port(0));
        }
        *next = self.clock.hit_after(ctx.t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::{list, num};
    use crate::blocks::testing::{build, initial, outputs_at, refuses, update};

    /// Drives a block as the engine does over major times `t`, with input `u(t)`: the outputs
    /// at each major time (logged), then one solver stage inside the step, then the update.
    /// Returns (logged, mid-step) outputs.
    fn run(block: &dyn Block, dt: f64, steps: usize, u: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        let (x, mut xd) = initial(block);
        (0..steps)
            .map(|n| {
                let t = n as f64 * dt;
                let input = [u(t)];
                let logged =
                    outputs_at(block, &[&input], (t, t), &x, &xd, Wanted::All).unwrap()[0][0];
                xd = update(block, &[&input], t, &x, &xd);
                let stage = outputs_at(
                    block,
                    &[&[f64::NAN]],
                    (t + dt / 2.0, t),
                    &x,
                    &xd,
                    Wanted::All,
                );
                (logged, stage.unwrap()[0][0])
            })
            .collect()
    }

    #[test]
    fn memory_outputs_the_previous_major_input() {
        let b = build(&MEMORY, vec![("x0", list(&[1.0, 2.0]))]);
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        let (x, xd) = initial(&*b);
        assert_eq!(xd, [1.0, 2.0]);
        let at = |t: f64, t_step: f64, xd: &[f64]| {
            outputs_at(
                &*b,
                &[&[f64::NAN, f64::NAN]],
                (t, t_step),
                &x,
                xd,
                Wanted::All,
            )
            .unwrap()
            .swap_remove(0)
        };
        assert_eq!(at(0.0, 0.0, &xd), [1.0, 2.0]);
        let xd = update(&*b, &[&[5.0, 6.0]], 0.0, &x, &xd);
        assert_eq!(at(0.05, 0.0, &xd), [5.0, 6.0]);
        assert_eq!(at(0.1, 0.1, &xd), [5.0, 6.0]);
        let xd = update(&*b, &[&[7.0, 8.0]], 0.1, &x, &xd);
        assert_eq!(at(0.1, 0.1, &xd), [7.0, 8.0]);
    }

    #[test]
    fn zoh_samples_at_hits_and_holds_between() {
        let b = build(&ZOH, vec![("sample_time", num(0.2)), ("x0", num(9.0))]);
        assert_eq!(b.spec().feedthrough, Feedthrough::All);
        assert_eq!(initial(&*b).1, [9.0, 0.0]);
        // u = 1, 2, 3, … at t = 0, 0.1, 0.2, …; hits at 0, 0.2, 0.4.
        let y = run(&*b, 0.1, 6, |t| 1.0 + (t / 0.1).round());
        assert_eq!(
            y,
            [
                (1.0, 1.0),
                (1.0, 1.0),
                (3.0, 3.0),
                (3.0, 3.0),
                (5.0, 5.0),
                (5.0, 5.0)
            ]
        );
    }

    #[test]
    fn zoh_off_the_grid_samples_at_the_first_major_time_past_a_hit() {
        let b = build(&ZOH, vec![("sample_time", num(0.15))]);
        // Hits at 0, 0.15, 0.3, 0.45: taken at t = 0, 0.2, 0.3, 0.5.
        let y = run(&*b, 0.1, 6, |t| 1.0 + (t / 0.1).round());
        let logged: Vec<f64> = y.iter().map(|p| p.0).collect();
        assert_eq!(logged, [1.0, 1.0, 3.0, 4.0, 4.0, 6.0]);
        // A major time a rounding error short of a hit is that hit.
        let (x, xd) = initial(&*b);
        let xd = update(&*b, &[&[1.0]], 0.0, &x, &xd);
        let y = outputs_at(
            &*b,
            &[&[2.0]],
            (0.15 - 1e-15, 0.15 - 1e-15),
            &x,
            &xd,
            Wanted::All,
        )
        .unwrap();
        assert_eq!(y, [vec![2.0]]);
    }

    #[test]
    fn unit_delay_outputs_the_previous_sample() {
        let b = build(
            &UNIT_DELAY,
            vec![("sample_time", num(0.2)), ("x0", num(9.0))],
        );
        assert_eq!(b.spec().feedthrough, Feedthrough::None);
        assert_eq!(initial(&*b).1, [9.0, 9.0, 0.0]);
        // Samples u(0) = 1, u(0.2) = 3, u(0.4) = 5: y = 9, 1, 3 from the hits on.
        let y = run(&*b, 0.1, 6, |t| 1.0 + (t / 0.1).round());
        assert_eq!(
            y,
            [
                (9.0, 9.0),
                (9.0, 9.0),
                (1.0, 1.0),
                (1.0, 1.0),
                (3.0, 3.0),
                (3.0, 3.0)
            ]
        );
    }

    #[test]
    fn sampled_blocks_refuse_bad_parameters() {
        refuses(
            &ZOH,
            vec![("sample_time", num(0.0))],
            "sample_time",
            "positive",
        );
        refuses(
            &UNIT_DELAY,
            vec![("sample_time", num(-0.1))],
            "sample_time",
            "positive",
        );
        refuses(&UNIT_DELAY, vec![], "sample_time", "needs parameter");
        refuses(&MEMORY, vec![("x0", list(&[]))], "x0", "empty");
    }
}
