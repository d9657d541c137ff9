//! Time delays: `transport_delay` (a fixed delay) and `variable_delay` (the delay an input),
//! from a history of the input at the major steps, kept in a ring buffer among the block's
//! discrete states and interpolated by the cubic through the four nearest samples (fourth
//! order, as RK4; exact at the major steps when the delay is a whole number of fixed steps).

use super::params::typed::{Count, Positive};
use super::{Block, BlockSpec, BlockType, Context, Family, Fault, Feedthrough, Outputs, PortSpec};

/// The delay block types.
pub const TYPES: &[BlockType] = &[TRANSPORT_DELAY, VARIABLE_DELAY];

crate::block_params! {
    /// The parameters both delays share (`..history: HistoryParams;`).
    struct HistoryParams {
        initial: f64 = 0.0, "-", "output until the delayed time reaches the start of the run";
        buffer_size: Count<4> = 4096, "1", "major steps the history holds (≥ 4); a delay spanning more stops the run, naming this";
    }
}

crate::block_params! {
    /// The parameters of `transport_delay`.
    struct TransportDelayParams {
        delay: Positive, example 0.5, "s", "the delay (> 0)";
        ..history: HistoryParams;
    }
}

/// `transport_delay`: out(t) = in(t − delay).
pub const TRANSPORT_DELAY: BlockType = BlockType {
    name: "transport_delay",
    family: Family::Continuous,
    summary: "A fixed time delay: out(t) = in(t − delay)",
    doc: "out(t) = in(t − delay), `initial` while t − delay precedes the run's start. The input is \
          recorded at every major step (a history of `buffer_size` steps) and read by the cubic \
          through the four nearest samples: exact at the major steps when the delay is a whole \
          number of fixed steps, fourth-order between. No direct feedthrough (it breaks \
          algebraic loops); a delay shorter than a step reads the cubic past the last sample.\n\
          Simulink: Transport Delay; bdsim: —.",
    params: TransportDelayParams::SPECS,
    build: |p| {
        let TransportDelayParams {
            delay: Positive(delay),
            history,
        } = TransportDelayParams::read(p)?;
        Ok(Box::new(Delay {
            fixed: Some(delay),
            max_delay: delay,
            history: History::from(history),
        }))
    },
};

crate::block_params! {
    /// The parameters of `variable_delay`.
    struct VariableDelayParams {
        max_delay: Positive, example 1.0, "s", "the longest delay (> 0)";
        ..history: HistoryParams;
    }
}

/// `variable_delay`: out(t) = in(t − delay(t)).
pub const VARIABLE_DELAY: BlockType = BlockType {
    name: "variable_delay",
    family: Family::Continuous,
    summary: "A time delay given by an input: out(t) = in(t − delay(t)), 0 ≤ delay ≤ max_delay",
    doc: "out(t) = in(t − d), d the input `delay` limited to [0, max_delay], from the history of \
          `in` as for `transport_delay`; `initial` while t − d precedes the run's start. The \
          output reads `delay` directly (feedthrough), `in` not.\n\
          Simulink: Variable Transport Delay; bdsim: —.",
    params: VariableDelayParams::SPECS,
    build: |p| {
        let VariableDelayParams {
            max_delay: Positive(max_delay),
            history,
        } = VariableDelayParams::read(p)?;
        Ok(Box::new(Delay {
            fixed: None,
            max_delay,
            history: History::from(history),
        }))
    },
};

/// The history layout in the discrete states: the number of samples recorded so far, then
/// `size` times and `size` values in a ring.
#[derive(Debug, Clone, Copy)]
struct History {
    size: usize,
    initial: f64,
}

impl From<HistoryParams> for History {
    fn from(q: HistoryParams) -> Self {
        Self {
            size: q.buffer_size.0,
            initial: q.initial,
        }
    }
}

impl History {
    /// Sample `k` (0 = the oldest still held) of the `held` ones as (t, u).
    fn sample(&self, xd: &[f64], recorded: usize, k: usize) -> (f64, f64) {
        let held = recorded.min(self.size);
        let slot = (recorded - held + k) % self.size;
        (xd[1 + slot], xd[1 + self.size + slot])
    }

    /// The input at time `at`: `initial` before the first sample, the cubic through the four
    /// samples around `at` otherwise (fewer at the start); `Err` when `at` is older than the
    /// oldest sample still held.
    fn at(&self, xd: &[f64], at: f64) -> Result<f64, f64> {
        let recorded = xd[0] as usize;
        if recorded == 0 {
            return Ok(self.initial);
        }
        let oldest = self.sample(xd, recorded, 0).0;
        if at < oldest {
            // before the run's first sample, or before the history still held
            return if recorded <= self.size {
                Ok(self.initial)
            } else {
                Err(oldest)
            };
        }
        let held = recorded.min(self.size);
        // the first sample at or after `at` (bisection over the held samples, by time)
        let (mut lo, mut hi) = (0, held);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.sample(xd, recorded, mid).0 < at {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        if lo < held && self.sample(xd, recorded, lo).0 == at {
            return Ok(self.sample(xd, recorded, lo).1);
        }
        // four points around `at`: two before, two after where they exist
        let n = held.min(4);
        let first = lo.saturating_sub(2).min(held - n);
        let points: [(f64, f64); 4] =
            std::array::from_fn(|i| self.sample(xd, recorded, first + i.min(n - 1)));
        Ok(lagrange(&points[..n], at))
    }
}

/// The polynomial through `points` (distinct times) at `t`.
fn lagrange(points: &[(f64, f64)], t: f64) -> f64 {
    let mut sum = 0.0;
    for (i, &(ti, yi)) in points.iter().enumerate() {
        let mut weight = 1.0;
        for (j, &(tj, _)) in points.iter().enumerate() {
            if i != j {
                weight *= (t - tj) / (ti - tj);
            }
        }
        sum += weight * yi;
    }
    sum
}

/// A delay: fixed, or read from the input `delay` (limited to `max_delay`).
#[derive(Debug)]
struct Delay {
    fixed: Option<f64>,
    max_delay: f64,
    history: History,
}

impl Block for Delay {
    fn spec(&self) -> BlockSpec {
        let mut inputs = vec![PortSpec::scalar("in", "-", "the signal to delay")];
        let feedthrough = match self.fixed {
            Some(_) => Feedthrough::None,
            None => {
                inputs.push(PortSpec::scalar(
                    "delay",
                    "s",
                    "the delay, limited to [0, max_delay]",
                ));
                Feedthrough::PerOutput(vec![vec![1]])
            }
        };
        BlockSpec {
            inputs,
            outputs: vec![PortSpec::scalar(
                "out",
                "-",
                "the input as it was a delay ago",
            )],
            n_states: 0,
            n_discrete: 1 + 2 * self.history.size,
            feedthrough,
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let delay = self
            .fixed
            .unwrap_or_else(|| ctx.u.scalar(1).clamp(0.0, self.max_delay));
        let value = self.history.at(ctx.xd, ctx.t - delay).map_err(|oldest| {
            Fault::new(format!(
                "the delayed time {} is older than the oldest of the {} major steps held ({oldest} s); raise `buffer_size`",
                ctx.t - delay,
                self.history.size
            ))
        })?;
        y.set(0, value);
        Ok(())
    }

    /// Records the input at this major time (a time already recorded, as after an event,
    /// replaces its sample).
    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        let size = self.history.size;
        let recorded = xd[0] as usize;
        let slot = if recorded > 0 && xd[1 + (recorded - 1) % size] >= ctx.t {
            (recorded - 1) % size
        } else {
            xd[0] += 1.0;
            recorded % size
        };
        xd[1 + slot] = ctx.t;
        xd[1 + size + slot] = ctx.u.scalar(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::num;
    use crate::blocks::testing::{build, initial, outputs_at, refuses, update};

    #[test]
    fn a_delay_of_whole_steps_is_exact_at_the_steps_and_cubic_between() {
        let b = build(
            &TRANSPORT_DELAY,
            vec![("delay", num(0.3)), ("initial", num(-1.0))],
        );
        let (x, mut xd) = initial(&*b);
        let u = |t: f64| t * t * t - t;
        let mut logged = Vec::new();
        for k in 0..20 {
            let t = k as f64 * 0.1;
            logged
                .push(outputs_at(&*b, &[&[f64::NAN]], (t, t), &x, &xd, Wanted::All).unwrap()[0][0]);
            xd = update(&*b, &[&[u(t)]], t, &x, &xd);
        }
        for (k, y) in logged.iter().enumerate() {
            let t = k as f64 * 0.1;
            let want = if k < 3 { -1.0 } else { u(t - 0.3) };
            assert!((y - want).abs() < 1e-12, "t = {t}: {y} vs {want}");
        }
        // between samples a cubic input is read exactly (the cubic through four samples)
        let mid = outputs_at(&*b, &[&[f64::NAN]], (1.55, 1.5), &x, &xd, Wanted::All).unwrap()[0][0];
        assert!((mid - u(1.25)).abs() < 1e-12, "{mid}");
    }

    #[test]
    fn a_history_too_short_for_the_delay_stops_the_run_and_says_why() {
        let b = build(
            &TRANSPORT_DELAY,
            vec![("delay", num(1.0)), ("buffer_size", num(4.0))],
        );
        let (x, mut xd) = initial(&*b);
        for k in 0..8 {
            xd = update(&*b, &[&[k as f64]], k as f64 * 0.1, &x, &xd);
        }
        let err = outputs_at(&*b, &[&[0.0]], (0.8, 0.8), &x, &xd, Wanted::All).unwrap_err();
        assert!(
            err.message.contains("raise `buffer_size`"),
            "{}",
            err.message
        );
        refuses(
            &TRANSPORT_DELAY,
            vec![("delay", num(0.0))],
            "delay",
            "positive",
        );
    }

    #[test]
    fn the_variable_delay_reads_its_delay_input() {
        let b = build(&VARIABLE_DELAY, vec![("max_delay", num(0.5))]);
        let (x, mut xd) = initial(&*b);
        for k in 0..10 {
            let t = k as f64 * 0.1;
            xd = update(&*b, &[&[2.0 * t], &[0.0]], t, &x, &xd);
        }
        let at = |d: f64| {
            outputs_at(&*b, &[&[f64::NAN], &[d]], (0.9, 0.9), &x, &xd, Wanted::All).unwrap()[0][0]
        };
        assert!((at(0.2) - 1.4).abs() < 1e-12);
        // limited to max_delay
        assert!((at(2.0) - 0.8).abs() < 1e-12);
        assert!((at(-1.0) - 1.8).abs() < 1e-12);
    }
}
