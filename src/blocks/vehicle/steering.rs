//! Steering: the Ackermann linkage and the paper's double-lane-change driver.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::blocks::emit::{Binary, Emitter, Num, Unary};
use crate::blocks::kit::{reached, reached_from};
use crate::blocks::params::typed::{NonNegative, Positive};
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Fault, Outputs, PortSpec};

use super::Finite;

crate::block_params! {
    /// The parameters of `ackermann`.
    struct AckermannParams {
        track: Positive = 1.4, "m", "distance between the left and right steered wheels [P]";
        wheelbase: Positive = 3.537, "m", "distance between the axles, a1 + a2 [P]";
    }
}

/// `ackermann`: left and right road-wheel angles from the average steer angle.
pub const ACKERMANN: BlockType = BlockType {
    name: "ackermann",
    family: Family::Vehicle,
    summary: "Ackermann steering: left and right road-wheel angles (rad) from the average steer angle",
    doc: "Paper Eqs. 17–18 (the paper swaps inner and outer and the sign of Eq. 18). With \
k = track/(2 wheelbase):\n\
  cot δ_left  = cot δ − k     (the inner wheel of a left turn, δ > 0)\n\
  cot δ_right = cot δ + k\n\
so cot δ_right − cot δ_left = track/wheelbase and cot δ = (cot δ_left + cot δ_right)/2; the \
same formulas hold for δ < 0 (the right wheel is then the inner one). Computed through \
t = tan δ, so δ = 0 gives exactly 0:\n\
  δ_left = atan(t/(1 − k t)),  δ_right = atan(t/(1 + k t))\n\
The block faults when |δ| ≥ 90° or the inner wheel would pass 90° (1 ∓ k t ≤ 0).",
    params: AckermannParams::SPECS,
    build: build_ackermann,
};

/// Ackermann linkage with `k = track/(2 wheelbase)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ackermann {
    k: f64,
}

impl Ackermann {
    /// The (left, right) road-wheel angles (rad) for the average steer angle `delta` (rad).
    pub fn wheel_angles(&self, delta: f64) -> Result<(f64, f64), Fault> {
        if delta.is_nan() || delta.abs() >= FRAC_PI_2 {
            return Err(Fault::new(format!(
                "steer angle {delta} rad is not within ±90°: the Ackermann linkage has no solution"
            )));
        }
        let t = delta.tan();
        let (left, right) = (1.0 - self.k * t, 1.0 + self.k * t);
        if left <= 0.0 || right <= 0.0 {
            return Err(Fault::new(format!(
                "steer angle {delta} rad turns the inner wheel past 90° (cot δ = {} ≤ track/(2·wheelbase) = {})",
                1.0 / t.abs(),
                self.k
            )));
        }
        Ok(((t / left).atan(), (t / right).atan()))
    }
}

impl Block for Ackermann {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::scalar(
                "delta",
                "rad",
                "average road-wheel steer angle, positive = left",
            )],
            vec![
                PortSpec::scalar("delta_left", "rad", "left front road-wheel angle"),
                PortSpec::scalar("delta_right", "rad", "right front road-wheel angle"),
            ],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let (left, right) = self.wheel_angles(ctx.u.scalar(0))?;
        y.set(0, left);
        y.set(1, right);
        Ok(())
    }

    /// [`Ackermann::wheel_angles`]; NaN where the linkage has no solution, so that the run
    /// stops and the block's fault is told.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let delta = u[0];
        let size = e.unary(Unary::Abs, delta);
        let quarter_turn = e.constant(FRAC_PI_2);
        let beyond = e.binary(Binary::Ge, size, quarter_turn);
        let t = e.unary(Unary::Tan, delta);
        let (one, k, zero) = (e.constant(1.0), e.constant(self.k), e.constant(0.0));
        let kt = e.mul(k, t);
        let left = e.sub(one, kt);
        let right = e.add(one, kt);
        let left_past = e.binary(Binary::Le, left, zero);
        let right_past = e.binary(Binary::Le, right, zero);
        let past = e.binary(Binary::Or, left_past, right_past);
        let bad = e.binary(Binary::Or, beyond, past);
        let nan = e.constant(f64::NAN);
        let angle = |e: &mut dyn Emitter, side: Num| {
            let ratio = e.div(t, side);
            let a = e.unary(Unary::Atan, ratio);
            e.select(bad, nan, a)
        };
        Some(vec![angle(e, left), angle(e, right)])
    }
}

fn build_ackermann(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let AckermannParams {
        track: Positive(track),
        wheelbase: Positive(wheelbase),
    } = AckermannParams::read(p)?;
    Ok(Box::new(Ackermann {
        k: track / (2.0 * wheelbase),
    }))
}

crate::block_params! {
    /// The parameters of `steer_lane_change`.
    pub struct LaneChangeParams {
        t0: Finite = 6, "s", "start of the first lobe [P]";
        amplitude: Finite = 0.0874409955249159, "rad", "peak road-wheel angle A of the first lane change (5.01°) [A, fitted at 40 km/h]";
        period: Positive = 1.543, "s", "duration Δt of each lobe of the first lane change [A, fitted at 40 km/h]";
        dwell: NonNegative = 1.668, "s", "straight-ahead time T_dwell between the two lane changes [A, fitted at 40 km/h]";
        amplitude2: Option<Finite>, "rad", "peak A2 of the second lane change; absent = amplitude [A]";
        period2: Option<Positive>, "s", "lobe duration Δt2 of the second lane change; absent = period [A]";
    }
}

/// `steer_lane_change`: the paper's open-loop double-lane-change steering input.
pub const STEER_LANE_CHANGE: BlockType = BlockType {
    name: "steer_lane_change",
    family: Family::Vehicle,
    summary: "double-lane-change steer angle delta (rad): four raised-cosine lobes",
    doc: "Paper Eqs. 32–38, reconstructed (the printed −π/2 belongs inside the sine; the \
intervals are mistyped). One lobe L(t; s, Δ) = ½ [1 − cos(2π (t − s)/Δ)] for s ≤ t < s + Δ, \
else 0:\n\
  δ(t) = A [L(t; t0, Δt) − L(t; t1, Δt)] − A2 [L(t; t3, Δt2) − L(t; t4, Δt2)]\n\
  t1 = t0 + Δt, t2 = t1 + Δt, t3 = t2 + dwell, t4 = t3 + Δt2\n\
with A = amplitude, Δt = period, A2 = amplitude2, Δt2 = period2. The steering ends at \
t_end = t4 + Δt2 = t0 + 2 period + dwell + 2 period2. δ and its slope are continuous. \
Left-limit rule: the piece is chosen from the start of the solver step and evaluated at the \
stage time, so each RK4 step sees one smooth function.",
    params: LaneChangeParams::SPECS,
    build: build_steer_lane_change,
};

/// The double-lane-change steering schedule (see [`STEER_LANE_CHANGE`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LaneChange {
    t0: f64,
    amplitude: f64,
    period: f64,
    dwell: f64,
    amplitude2: f64,
    period2: f64,
}

/// One raised-cosine lobe starting at `start` of length `period`, evaluated at `t` without
/// looking at whether `t` lies inside it (the left-limit rule extends a piece past its end).
fn lobe(t: f64, start: f64, period: f64) -> f64 {
    0.5 * (1.0 - (2.0 * PI * (t - start) / period).cos())
}

impl From<LaneChangeParams> for LaneChange {
    /// The schedule from the block's parameters (the same ones `steer_lane_change` takes), so
    /// metrics can ask for [`LaneChange::end_time`] of the steering a diagram uses.
    fn from(q: LaneChangeParams) -> Self {
        let LaneChangeParams {
            t0: Finite(t0),
            amplitude: Finite(amplitude),
            period: Positive(period),
            dwell: NonNegative(dwell),
            amplitude2,
            period2,
        } = q;
        Self {
            t0,
            amplitude,
            period,
            dwell,
            amplitude2: amplitude2.map_or(amplitude, |Finite(a)| a),
            period2: period2.map_or(period, |Positive(t)| t),
        }
    }
}

impl LaneChange {
    /// The breakpoints t0, t1, t2, t3, t4 and t_end (s), in increasing order.
    pub fn breakpoints(&self) -> [f64; 6] {
        let t1 = self.t0 + self.period;
        let t2 = t1 + self.period;
        let t3 = t2 + self.dwell;
        let t4 = t3 + self.period2;
        [self.t0, t1, t2, t3, t4, t4 + self.period2]
    }

    /// The time (s) of the last steering input, t_end = t4 + Δt2: δ is zero from then on.
    pub fn end_time(&self) -> f64 {
        self.breakpoints()[5]
    }

    /// δ (rad) at time `t` on the piece that holds `t_piece` (right-continuous: a breakpoint
    /// belongs to the piece that starts there, and one within 1e-9 relative of `t_piece` counts
    /// as reached, so a breakpoint on the step grid by arithmetic acts on that grid point
    /// however it rounds). With `t_piece = t` this is δ(t) itself.
    pub fn steer(&self, t_piece: f64, t: f64) -> f64 {
        let breakpoints = self.breakpoints();
        let piece = breakpoints.iter().filter(|&&b| reached(t_piece, b)).count();
        let [t0, t1, _, t3, t4, _] = breakpoints;
        match piece {
            1 => self.amplitude * lobe(t, t0, self.period),
            2 => -self.amplitude * lobe(t, t1, self.period),
            4 => -self.amplitude2 * lobe(t, t3, self.period2),
            5 => self.amplitude2 * lobe(t, t4, self.period2),
            _ => 0.0,
        }
    }
}

impl Block for LaneChange {
    fn spec(&self) -> BlockSpec {
        BlockSpec::source(vec![PortSpec::scalar(
            "delta",
            "rad",
            "average road-wheel steer angle, positive = left",
        )])
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.steer(ctx.t_step, ctx.t));
        Ok(())
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.breakpoints().into_iter().find(|&b| !reached(t, b))
    }

    /// [`LaneChange::steer`] with the piece's lobe chosen before it is computed (one cosine,
    /// not four): its amplitude (0 off the lobes), start and period by the piece's number.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], _u: &[Num]) -> Option<Vec<Num>> {
        let t_piece = e.step_time();
        let zero = e.constant(0.0);
        let piece = self.breakpoints().iter().fold(zero, |count, &b| {
            let from = e.constant(reached_from(b));
            let reached = e.binary(Binary::Ge, t_piece, from);
            e.add(count, reached)
        });
        let [t0, t1, _, t3, t4, _] = self.breakpoints();
        // (piece, amplitude, start, period) of each lobe; any other piece is 0
        let lobes = [
            (1.0, self.amplitude, t0, self.period),
            (2.0, -self.amplitude, t1, self.period),
            (4.0, -self.amplitude2, t3, self.period2),
            (5.0, self.amplitude2, t4, self.period2),
        ];
        let (mut amplitude, mut start, mut period) = (zero, zero, e.constant(1.0));
        for (number, a, t_start, length) in lobes {
            let number = e.constant(number);
            let on = e.binary(Binary::Eq, piece, number);
            let (a, t_start, length) = (e.constant(a), e.constant(t_start), e.constant(length));
            amplitude = e.select(on, a, amplitude);
            start = e.select(on, t_start, start);
            period = e.select(on, length, period);
        }
        // lobe(t, start, period) = 0.5 (1 − cos(2π (t − start) / period)), never negative,
        // so a zero amplitude gives +0 as `steer` does
        let t = e.time();
        let since = e.sub(t, start);
        let two_pi = e.constant(2.0 * PI);
        let phase = e.mul(two_pi, since);
        let phase = e.div(phase, period);
        let cos = e.unary(Unary::Cos, phase);
        let one = e.constant(1.0);
        let rise = e.sub(one, cos);
        let half = e.constant(0.5);
        let lobe = e.mul(half, rise);
        Some(vec![e.mul(amplitude, lobe)])
    }
}

fn build_steer_lane_change(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(LaneChange::from(LaneChangeParams::read(p)?)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::num;
    use crate::blocks::testing::{build, build_error, outputs, outputs_at};

    fn angles(block: &dyn Block, delta: f64) -> (f64, f64) {
        let y = outputs(block, &[&[delta]], (0.0, 0.0));
        (y[0][0], y[1][0])
    }

    fn cot(x: f64) -> f64 {
        1.0 / x.tan()
    }

    #[test]
    fn ackermann_satisfies_the_cotangent_relations() {
        let block = build(&ACKERMANN, vec![]);
        let w_over_l = 1.4 / 3.537;
        for n in 1..=100 {
            for sign in [1.0, -1.0] {
                let delta = sign * 0.01 * n as f64;
                let (left, right) = angles(&*block, delta);
                assert!(
                    (cot(right) - cot(left) - w_over_l).abs() < 1e-12,
                    "δ = {delta}"
                );
                assert!(
                    ((cot(left) + cot(right)) / 2.0 - cot(delta)).abs() < 1e-12,
                    "δ = {delta}"
                );
                // The inner wheel (left for δ > 0) turns more, the outer's |cot| is larger by w/l.
                let (inner, outer) = if delta > 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                assert!(
                    inner.abs() > delta.abs() && outer.abs() < delta.abs(),
                    "δ = {delta}"
                );
                assert!((cot(outer).abs() - cot(inner).abs() - w_over_l).abs() < 1e-12);
                assert_eq!(angles(&*block, -delta), (-right, -left));
            }
        }
        assert_eq!(angles(&*block, 0.0), (0.0, 0.0));
    }

    #[test]
    fn ackermann_faults_past_the_linkage_limit() {
        let block = build(&ACKERMANN, vec![]);
        let at = |delta: f64| outputs_at(&*block, &[&[delta]], (0.0, 0.0), &[], &[], Wanted::All);
        // cot δ = k = 1.4/7.074 at δ ≈ 78.8°: the inner wheel reaches 90°.
        assert!(at(80f64.to_radians()).is_err());
        assert!(at(-80f64.to_radians()).is_err());
        assert!(at(2.0).is_err());
        assert!(at(f64::NAN).is_err());
        assert!(at(75f64.to_radians()).is_ok());
        assert_eq!(
            build_error(&ACKERMANN, vec![("track", num(0.0))])
                .param
                .as_deref(),
            Some("track")
        );
    }

    fn driver(given: Vec<(&str, crate::blocks::ParamValue)>) -> LaneChange {
        let params = STEER_LANE_CHANGE.params_with(given, false).unwrap();
        LaneChange::from(LaneChangeParams::read(&params).unwrap())
    }

    #[test]
    fn lane_change_is_smooth_across_every_breakpoint() {
        for lc in [
            driver(vec![]),
            driver(vec![("amplitude2", num(0.1)), ("period2", num(0.9))]),
        ] {
            let h = 1e-4;
            for b in lc.breakpoints() {
                let before = b - 0.5 * h;
                let (left, right) = (|t: f64| lc.steer(before, t), |t: f64| lc.steer(b, t));
                assert!(
                    left(b).abs() < 1e-15 && right(b).abs() < 1e-15,
                    "value at {b}"
                );
                // Slopes of the two pieces at b (each piece extends smoothly past b).
                let slope_left = (left(b + h) - left(b - h)) / (2.0 * h);
                let slope_right = (right(b + h) - right(b - h)) / (2.0 * h);
                assert!(
                    (slope_left - slope_right).abs() < 1e-6,
                    "slope at {b}: {slope_left} vs {slope_right}"
                );
                // And the sampled function is continuous: tiny steps across b change it tinily.
                assert!((lc.steer(b + 1e-9, b + 1e-9) - lc.steer(b - 1e-9, b - 1e-9)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_breakpoint_a_few_ulps_past_a_grid_point_acts_on_it() {
        let lc = driver(vec![]);
        let [t0, t1, ..] = lc.breakpoints();
        // a grid point a few ulps before the second lobe's start, as arithmetic may round it
        let grid = f64::from_bits(t1.to_bits() - 2);
        let mid = t1 + 0.25 * (t1 - t0);
        assert_eq!(
            lc.steer(grid, mid),
            lc.steer(t1, mid),
            "on the new piece already"
        );
        assert_eq!(lc.next_breakpoint(grid).map(|b| b > t1), Some(true));
    }

    #[test]
    fn lane_change_shape_integral_and_end() {
        let lc = driver(vec![]);
        let a = 0.0874409955249159;
        let [t0, t1, t2, t3, t4, end] = lc.breakpoints();
        assert!((end - (6.0 + 2.0 * 1.543 + 1.668 + 2.0 * 1.543)).abs() < 1e-12);
        assert_eq!(lc.end_time(), end);
        let at = |t: f64| lc.steer(t, t);
        assert!((at(t0 + 0.5 * 1.543) - a).abs() < 1e-15 * a);
        assert!((at(t1 + 0.5 * 1.543) + a).abs() < 1e-15 * a);
        assert!((at(t3 + 0.5 * 1.543) + a).abs() < 1e-15 * a);
        assert!((at(t4 + 0.5 * 1.543) - a).abs() < 1e-15 * a);
        // Simpson's rule on each piece (exact to rounding for a raised cosine on 2000 panels).
        let mut integral = 0.0;
        let mut peak: f64 = 0.0;
        for (s, e) in [(t0, t1), (t1, t2), (t2, t3), (t3, t4), (t4, end)] {
            let n = 2000;
            let dt = (e - s) / n as f64;
            for k in 0..=n {
                let t = s + k as f64 * dt;
                let v = lc.steer(s, t);
                peak = peak.max(v.abs());
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                integral += w * v * dt / 3.0;
            }
        }
        assert!(integral.abs() < 1e-14, "∫δ dt = {integral}");
        assert!(
            peak <= a * (1.0 + 1e-15) && peak > a * (1.0 - 1e-6),
            "peak {peak}"
        );
        for t in [-1.0, 0.0, 5.999, end, end + 0.001, end + 100.0] {
            assert_eq!(at(t), 0.0, "t = {t}");
        }
        // The dwell is straight ahead.
        assert_eq!(at(0.5 * (t2 + t3)), 0.0);
    }

    #[test]
    fn lane_change_picks_its_piece_from_the_step_start() {
        let block = build(&STEER_LANE_CHANGE, vec![]);
        let delta = |t: f64, t_step: f64| {
            outputs_at(&*block, &[], (t, t_step), &[], &[], Wanted::All).unwrap()[0][0]
        };
        let lc = driver(vec![]);
        let [t0, t1, ..] = lc.breakpoints();
        // Past t1 inside a step that started before it: the first lobe, extended (positive).
        let t = t1 + 0.002;
        assert_eq!(
            delta(t, t1 - 0.008),
            0.0874409955249159 * lobe(t, t0, 1.543)
        );
        assert!(delta(t, t1 - 0.008) > 0.0);
        // The same time in a step that started at or after t1: the second lobe (negative).
        assert!(delta(t, t1) < 0.0);
        assert_eq!(delta(t, t), lc.steer(t, t));
        // Before t0 nothing, even at stage times past t0.
        assert_eq!(delta(t0 + 0.005, t0 - 0.005), 0.0);
        let err = build_error(&STEER_LANE_CHANGE, vec![("period2", num(0.0))]);
        assert_eq!(err.param.as_deref(), Some("period2"));
    }

    /// The emitted schedule is `steer` to the bit on every piece, at breakpoints within the
    /// tolerance and past them, in steps that started before a breakpoint, and with a
    /// negative amplitude and no dwell.
    #[test]
    fn lane_change_emits_its_steering_to_the_bit() {
        use crate::blocks::emit::Evaluate;
        let given = [
            vec![],
            vec![
                ("amplitude", num(-0.05)),
                ("dwell", num(0.0)),
                ("period2", num(2.0)),
            ],
        ];
        for given in given {
            let lc = driver(given);
            let mut times = vec![-1.0, 0.0, 100.0];
            for b in lc.breakpoints() {
                times.extend([b - 1e-3, b - 1e-10, b, b + 1e-10, b + 0.3]);
            }
            for &t_step in &times {
                for t in [t_step, t_step + 0.004, t_step + 0.01] {
                    let (mut e, _) = Evaluate::new(t, t_step, &[]);
                    let out = lc.emit(&mut e, &[], &[]).unwrap();
                    let (emitted, steered) = (e.value(out[0]), lc.steer(t_step, t));
                    assert_eq!(emitted.to_bits(), steered.to_bits(), "t {t}, step {t_step}");
                }
            }
        }
    }
}
