//! Sampled blocks: discrete-time systems stepped at the hits `offset + k·Ts` of a sample clock
//! (`discrete_tf`, `discrete_ss`, `discrete_integrator`, `pid_discrete`).
//!
//! A [`Recurrence`] says what the system computes at a hit: the output `y[k]` from its state
//! and the inputs there, then the state for the next hit. [`Discrete`] makes it a block: at a
//! hit the output is computed from the inputs (direct feedthrough where the recurrence has it)
//! and held until the next hit; a major time counts as a hit when it is at or past the next hit
//! time less 1e-9·Ts, as for `zoh`. Discrete states: the recurrence's, the held outputs, the
//! next hit time.

use std::fmt;

use super::params::BuildError;
use super::params::typed::{NonNegative, Positive};
use super::{Block, BlockSpec, Context, Fault, Feedthrough, Inputs, Outputs, PortSpec};

crate::block_params! {
    /// The sample clock's parameters, embedded by every sampled block (`..clock: ClockParams;`).
    pub(crate) struct ClockParams {
        sample_time: Positive, example 0.1, "s", "sample period Ts (> 0)";
        offset: NonNegative = 0.0, "s", "time of the first sample hit (≥ 0); hits at offset + k·Ts";
    }
}

/// The sample hits `offset + k·Ts` of a discrete block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SampleClock {
    /// The period Ts (s).
    pub ts: f64,
    /// The first hit (s).
    pub offset: f64,
}

impl From<ClockParams> for SampleClock {
    fn from(p: ClockParams) -> Self {
        Self {
            ts: p.sample_time.0,
            offset: p.offset.0,
        }
    }
}

impl SampleClock {
    /// Whether time `t` is at or past the hit `next`.
    pub fn is_hit(&self, t: f64, next: f64) -> bool {
        t >= next - 1e-9 * self.ts
    }

    /// The first hit beyond `t` (computed by multiplication, so hits do not drift).
    pub fn hit_after(&self, t: f64) -> f64 {
        if t + 1e-9 * self.ts < self.offset {
            return self.offset;
        }
        let k = ((t - self.offset + 1e-9 * self.ts) / self.ts).floor() + 1.0;
        self.offset + k * self.ts
    }
}

/// A discrete-time system with one output port: what happens at each sample hit.
pub(crate) trait Recurrence: fmt::Debug + Send + Sync + 'static {
    /// Its input ports.
    fn inputs(&self) -> Vec<PortSpec>;
    /// Its output port, `out`, of [`Recurrence::width`] elements.
    fn output(&self) -> PortSpec;
    /// The width of its output.
    fn width(&self) -> usize;
    /// Whether `y[k]` reads the inputs at hit k.
    fn feedthrough(&self) -> Feedthrough;
    /// The number of state values.
    fn n_states(&self) -> usize;
    /// The initial state, and the output held before the first hit.
    fn initial(&self, state: &mut [f64], held: &mut [f64]);
    /// `y[k]` from the state and the inputs at hit k.
    fn at_hit(&self, state: &[f64], u: &Inputs, y: &mut [f64]);
    /// The state for hit k + 1, from the state, the inputs and `y[k]`.
    fn advance(&self, state: &mut [f64], u: &Inputs, y: &[f64]);
}

/// A [`Recurrence`] stepped by a [`SampleClock`], as a block.
#[derive(Debug)]
pub(crate) struct Discrete<R> {
    clock: SampleClock,
    law: R,
}

impl<R: Recurrence> Discrete<R> {
    /// The block of `law` at the hits of `clock`.
    pub fn boxed(clock: SampleClock, law: R) -> Result<Box<dyn Block>, BuildError> {
        Ok(Box::new(Self { clock, law }))
    }

    /// The state, the held output and the next hit, in the discrete states.
    fn split<'a>(&self, xd: &'a [f64]) -> (&'a [f64], &'a [f64], f64) {
        let (state, rest) = xd.split_at(self.law.n_states());
        let (held, next) = rest.split_at(self.law.width());
        (state, held, next[0])
    }
}

impl<R: Recurrence> Block for Discrete<R> {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: self.law.inputs(),
            outputs: vec![self.law.output()],
            n_states: 0,
            n_discrete: self.law.n_states() + self.law.width() + 1,
            feedthrough: self.law.feedthrough(),
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        let (state, rest) = xd0.split_at_mut(self.law.n_states());
        let (held, next) = rest.split_at_mut(self.law.width());
        self.law.initial(state, held);
        next[0] = self.clock.offset;
    }

    fn sample_time(&self) -> Option<(f64, f64)> {
        Some((self.clock.ts, self.clock.offset))
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Some(self.clock.hit_after(t))
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let (state, held, next) = self.split(ctx.xd);
        let out = y.port(0);
        if ctx.t == ctx.t_step && self.clock.is_hit(ctx.t, next) {
            self.law.at_hit(state, &ctx.u, out);
        } else {
            out.copy_from_slice(held);
        }
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        let (state, rest) = xd.split_at_mut(self.law.n_states());
        let (held, next) = rest.split_at_mut(self.law.width());
        if !self.clock.is_hit(ctx.t, next[0]) {
            return;
        }
        self.law.at_hit(state, &ctx.u, held);
        self.law.advance(state, &ctx.u, held);
        next[0] = self.clock.hit_after(ctx.t);
    }
}
