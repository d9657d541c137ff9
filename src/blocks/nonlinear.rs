//! Primitive blocks: nonlinear, piecewise and saturating functions, element-wise with inherited
//! widths and direct feedthrough.

use super::kit::{ElementWise, ScalarFn};
use super::params::BuildError;
use super::params::typed::{NonNegative, Positive};
use super::{
    Block, BlockSpec, BlockType, Context, Crossing, Family, Fault, Feedthrough, Outputs, PortSpec,
};

/// The nonlinear block types.
pub const TYPES: &[BlockType] = &[
    SATURATION,
    DEAD_ZONE,
    SWITCH,
    COULOMB_VISCOUS_FRICTION,
    QUANTIZER,
    RATE_LIMITER,
    RELAY,
    BACKLASH,
    HIT_CROSSING,
];

/// Checks that `lower ≤ upper` (both numbers), blaming `lower` otherwise.
pub(crate) fn ordered(lower: f64, upper: f64) -> Result<(), BuildError> {
    ordered_as(("lower", lower), ("upper", upper))
}

/// Checks that the parameter `lower.0` (value `lower.1`) does not exceed `upper.0`, blaming
/// the lower one otherwise.
pub(crate) fn ordered_as(lower: (&str, f64), upper: (&str, f64)) -> Result<(), BuildError> {
    if lower.1 <= upper.1 {
        Ok(())
    } else {
        Err(BuildError::param(
            lower.0,
            format!(
                "`{}` ({}) must not exceed `{}` ({})",
                lower.0, lower.1, upper.0, upper.1
            ),
        ))
    }
}

crate::block_params! {
    /// The parameters of `saturation`.
    struct SaturationParams {
        lower: f64 = -1.0, "-", "lower limit";
        upper: f64 = 1.0, "-", "upper limit (≥ lower)";
    }
}

/// `saturation`: clamps to [lower, upper].
pub const SATURATION: BlockType = BlockType {
    name: "saturation",
    family: Family::Nonlinear,
    summary: "Limits the input to [lower, upper], element-wise",
    doc: "out = min(max(in, lower), upper) element-wise.\n\
          Simulink: Saturation; bdsim: Clip.",
    params: SaturationParams::SPECS,
    build: |p| {
        let SaturationParams { lower, upper } = SaturationParams::read(p)?;
        ordered(lower, upper)?;
        ElementWise::boxed(
            Saturation {
                limits: [lower, upper],
            },
            ("-", "signal"),
            ("-", "in limited to [lower, upper]"),
        )
    },
};

#[derive(Debug)]
struct Saturation {
    /// Lower and upper limit.
    limits: [f64; 2],
}

impl ScalarFn for Saturation {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(u.max(self.limits[0]).min(self.limits[1]))
    }

    fn kinks(&self) -> &[f64] {
        &self.limits
    }

    fn on_piece(&self, piece: usize, u: f64) -> f64 {
        [self.limits[0], u, self.limits[1]][piece]
    }
}

crate::block_params! {
    /// The parameters of `dead_zone`.
    struct DeadZoneParams {
        lower: f64 = -0.5, "-", "start of the dead zone";
        upper: f64 = 0.5, "-", "end of the dead zone (≥ lower)";
    }
}

/// `dead_zone`: zero inside [lower, upper], shifted outside.
pub const DEAD_ZONE: BlockType = BlockType {
    name: "dead_zone",
    family: Family::Nonlinear,
    summary: "Zero inside [lower, upper], the excess outside, element-wise",
    doc: "out = in − upper where in > upper, in − lower where in < lower, 0 in between.\n\
          Simulink: Dead Zone; bdsim: —.",
    params: DeadZoneParams::SPECS,
    build: |p| {
        let DeadZoneParams { lower, upper } = DeadZoneParams::read(p)?;
        ordered(lower, upper)?;
        ElementWise::boxed(
            DeadZone {
                zone: [lower, upper],
            },
            ("-", "signal"),
            ("-", "excess of in beyond the zone"),
        )
    },
};

#[derive(Debug)]
struct DeadZone {
    /// Start and end of the zone.
    zone: [f64; 2],
}

impl ScalarFn for DeadZone {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        let [lower, upper] = self.zone;
        Ok(if u > upper {
            u - upper
        } else if u < lower {
            u - lower
        } else {
            0.0
        })
    }

    fn kinks(&self) -> &[f64] {
        &self.zone
    }

    fn on_piece(&self, piece: usize, u: f64) -> f64 {
        [u - self.zone[0], 0.0, u - self.zone[1]][piece]
    }
}

crate::param_choice! {
    /// How `switch` tests its control input.
    enum Criterion { AtLeast = "ge", Above = "gt", NonZero = "ne" }
}

crate::block_params! {
    /// The parameters of `switch`.
    struct SwitchParams {
        criterion: Criterion = ge, "", "test of in2: ge (≥ threshold), gt (> threshold), ne (≠ 0)";
        threshold: f64 = 0.0, "-", "threshold for ge and gt, in the unit of in2";
    }
}

/// `switch`: in1 or in3 by a test of in2.
pub const SWITCH: BlockType = BlockType {
    name: "switch",
    family: Family::Nonlinear,
    summary: "Passes in1 where the control in2 passes the criterion, else in3, element-wise",
    doc: "out = in1 where in2 passes, else in3, element-wise (width-1 inputs broadcast). \
          criterion ge: in2 ≥ threshold; gt: in2 > threshold; ne: in2 ≠ 0 (threshold unused).\n\
          Simulink: Switch (u2 >= Threshold, u2 > Threshold, u2 ~= 0); bdsim: Switch.",
    params: SwitchParams::SPECS,
    build: |p| {
        let SwitchParams {
            criterion,
            threshold,
        } = SwitchParams::read(p)?;
        Ok(Box::new(Switch {
            criterion,
            threshold,
        }))
    },
};

#[derive(Debug)]
struct Switch {
    criterion: Criterion,
    threshold: f64,
}

impl Switch {
    fn passes(&self, control: f64) -> bool {
        match self.criterion {
            Criterion::AtLeast => control >= self.threshold,
            Criterion::Above => control > self.threshold,
            Criterion::NonZero => control != 0.0,
        }
    }
}

impl Block for Switch {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::inherit("in1", "-", "passed where the control passes the criterion"),
                PortSpec::inherit("in2", "-", "control, tested against the criterion"),
                PortSpec::inherit("in3", "-", "passed where the control fails the criterion"),
            ],
            vec![PortSpec::inherit(
                "out",
                "-",
                "in1 or in3, element by element",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let controls = ctx.u.port(1).len();
        for (k, out) in y.port(0).iter_mut().enumerate() {
            // a held side: above the threshold passes (for `ne`, either side of zero does)
            let function = if controls == 1 { 0 } else { k };
            let passes = match ctx.held(function) {
                Some(above) => above || self.criterion == Criterion::NonZero,
                None => self.passes(ctx.u.elem(1, k)),
            };
            *out = ctx.u.elem(if passes { 0 } else { 2 }, k);
        }
        Ok(())
    }

    /// The control crossing the threshold (or zero, for `ne`), per element.
    fn zero_crossings(&self, input_widths: &[usize]) -> usize {
        input_widths.get(1).copied().unwrap_or(1)
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let level = match self.criterion {
            Criterion::NonZero => 0.0,
            _ => self.threshold,
        };
        for (zk, &c) in z.iter_mut().zip(ctx.u.port(1)) {
            *zk = c - level;
        }
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("switch")
    }
}

crate::block_params! {
    /// The parameters of `coulomb_viscous_friction`.
    struct FrictionParams {
        offset: NonNegative = 1.0, "-", "Coulomb friction level (≥ 0)";
        gain: f64 = 0.0, "-", "viscous friction coefficient";
    }
}

/// `coulomb_viscous_friction`: a friction force with a jump at zero velocity.
pub const COULOMB_VISCOUS_FRICTION: BlockType = BlockType {
    name: "coulomb_viscous_friction",
    family: Family::Nonlinear,
    summary: "Coulomb and viscous friction: sign(in)·offset + gain·in, element-wise",
    doc: "out = sign(in)·offset + gain·in (0 at in = 0): the Coulomb level `offset` jumps at \
          zero velocity, a zero crossing with a mode (each side's line extended within a step).\n\
          Simulink: Coulomb and Viscous Friction; bdsim: —.",
    params: FrictionParams::SPECS,
    build: |p| {
        let FrictionParams {
            offset: NonNegative(offset),
            gain,
        } = FrictionParams::read(p)?;
        ElementWise::boxed(
            Friction { offset, gain },
            ("-", "velocity"),
            ("-", "friction force"),
        )
    },
};

#[derive(Debug)]
struct Friction {
    offset: f64,
    gain: f64,
}

impl ScalarFn for Friction {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(crate::expr::sign(u) * self.offset + self.gain * u)
    }

    fn kinks(&self) -> &[f64] {
        &[0.0]
    }

    fn on_piece(&self, piece: usize, u: f64) -> f64 {
        let side = if piece == 0 { -1.0 } else { 1.0 };
        side * self.offset + self.gain * u
    }
}

crate::block_params! {
    /// The parameters of `quantizer`.
    struct QuantizerParams {
        interval: Positive = 0.5, "-", "quantization interval (> 0)";
    }
}

/// `quantizer`: rounds to a multiple of the interval.
pub const QUANTIZER: BlockType = BlockType {
    name: "quantizer",
    family: Family::Nonlinear,
    summary: "Rounds the input to a multiple of `interval`, element-wise",
    doc: "out = interval·round(in/interval) (halves away from zero). Its steps are not zero \
          crossings (as Simulink's Quantizer).\n\
          Simulink: Quantizer; bdsim: —.",
    params: QuantizerParams::SPECS,
    build: |p| {
        let Positive(interval) = QuantizerParams::read(p)?.interval;
        ElementWise::boxed(
            Quantizer(interval),
            ("-", "signal"),
            ("-", "in rounded to the interval"),
        )
    },
};

#[derive(Debug)]
struct Quantizer(f64);

impl ScalarFn for Quantizer {
    fn apply(&self, u: f64) -> Result<f64, &'static str> {
        Ok(self.0 * (u / self.0).round())
    }
}

crate::block_params! {
    /// The parameters of `rate_limiter`.
    struct RateLimiterParams {
        rising: NonNegative = 1.0, "-/s", "fastest rise (≥ 0)";
        falling: f64 = -1.0, "-/s", "fastest fall (≤ 0)";
    }
}

/// `rate_limiter`: bounds the output's rate of change.
pub const RATE_LIMITER: BlockType = BlockType {
    name: "rate_limiter",
    family: Family::Nonlinear,
    summary: "Limits how fast the output may rise and fall",
    doc: "out = in limited to [y_prev + falling·Δt, y_prev + rising·Δt], y_prev the output at \
          the previous major step and Δt the time since (Simulink's rule: the rate is measured \
          between major steps, so under a variable step the limit is on the accepted steps); the \
          first output is the input itself.\n\
          Simulink: Rate Limiter; bdsim: —.",
    params: RateLimiterParams::SPECS,
    build: |p| {
        let RateLimiterParams {
            rising: NonNegative(rising),
            falling,
        } = RateLimiterParams::read(p)?;
        if falling > 0.0 {
            return Err(BuildError::param(
                "falling",
                format!("`falling` is a rate of fall: it must be ≤ 0, found {falling}"),
            ));
        }
        Ok(Box::new(RateLimiter { rising, falling }))
    },
};

/// The rate limiter. Discrete states: the output and the time of the last major step (NaN
/// before the first).
#[derive(Debug)]
struct RateLimiter {
    rising: f64,
    falling: f64,
}

impl RateLimiter {
    fn limited(&self, ctx: &Context) -> f64 {
        let (u, y_prev, t_prev) = (ctx.u.scalar(0), ctx.xd[0], ctx.xd[1]);
        if t_prev.is_nan() {
            return u;
        }
        let dt = ctx.t - t_prev;
        u.clamp(y_prev + self.falling * dt, y_prev + self.rising * dt)
    }
}

impl Block for RateLimiter {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::scalar("in", "-", "signal")],
            outputs: vec![PortSpec::scalar("out", "-", "in, rate-limited")],
            n_states: 0,
            n_discrete: 2,
            feedthrough: Feedthrough::All,
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        xd0.copy_from_slice(&[0.0, f64::NAN]);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.limited(ctx));
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        xd[0] = self.limited(ctx);
        xd[1] = ctx.t;
    }
}

crate::block_params! {
    /// The parameters of `relay`.
    struct RelayParams {
        on: f64 = 0.5, "-", "switch-on point";
        off: f64 = -0.5, "-", "switch-off point (≤ on)";
        on_value: f64 = 1.0, "-", "output while on";
        off_value: f64 = 0.0, "-", "output while off";
    }
}

/// `relay`: on above one threshold, off below another, unchanged between.
pub const RELAY: BlockType = BlockType {
    name: "relay",
    family: Family::Nonlinear,
    summary: "A relay with hysteresis: on from in ≥ on until in ≤ off",
    doc: "out = on_value once in ≥ on, off_value once in ≤ off (off ≤ on), unchanged while in \
          lies between; it starts off. The state changes at major times only; the threshold that \
          would switch it is a zero crossing, so a variable step ends exactly where it switches \
          (and both event rows there show the new state).\n\
          Simulink: Relay; bdsim: —.",
    params: RelayParams::SPECS,
    build: |p| {
        let RelayParams {
            on,
            off,
            on_value,
            off_value,
        } = RelayParams::read(p)?;
        ordered_as(("off", off), ("on", on))?;
        Ok(Box::new(Relay {
            on,
            off,
            values: [off_value, on_value],
        }))
    },
};

/// The relay. Discrete state: 1 while on, 0 while off.
#[derive(Debug)]
struct Relay {
    on: f64,
    off: f64,
    /// The output while off and while on.
    values: [f64; 2],
}

impl Relay {
    /// The state: the stored one, switched at a major time where a threshold is reached.
    fn state(&self, ctx: &Context) -> bool {
        let u = ctx.u.scalar(0);
        let stored = ctx.xd[0] != 0.0;
        if ctx.t != ctx.t_step {
            stored
        } else if u >= self.on {
            true
        } else if u <= self.off {
            false
        } else {
            stored
        }
    }
}

impl Block for Relay {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::scalar("in", "-", "signal")],
            outputs: vec![PortSpec::scalar("out", "-", "on_value or off_value")],
            n_states: 0,
            n_discrete: 1,
            feedthrough: Feedthrough::All,
        }
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.values[usize::from(self.state(ctx))]);
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        xd[0] = if self.state(ctx) { 1.0 } else { 0.0 };
    }

    /// The input against the threshold that would switch the stored state: `on` while off,
    /// `off` while on (so only a real switch is an event).
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        1
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let threshold = if ctx.xd[0] != 0.0 { self.off } else { self.on };
        z[0] = ctx.u.scalar(0) - threshold;
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing::kink("switch")
    }
}

crate::block_params! {
    /// The parameters of `backlash`.
    struct BacklashParams {
        width: NonNegative = 1.0, "-", "total play (≥ 0)";
        initial: f64 = 0.0, "-", "output at the start";
    }
}

/// `backlash`: play between an input and an output that it drives.
pub const BACKLASH: BlockType = BlockType {
    name: "backlash",
    family: Family::Nonlinear,
    summary: "Backlash (play of `width`): the output moves only when the input pushes it",
    doc: "out = y_prev limited to [in − width/2, in + width/2], y_prev the output at the previous \
          major step: inside the play the output stays, at its edges the input drags it along \
          (Simulink's rule, major step to major step); the first output is `initial`.\n\
          Simulink: Backlash; bdsim: —.",
    params: BacklashParams::SPECS,
    build: |p| {
        let BacklashParams {
            width: NonNegative(width),
            initial,
        } = BacklashParams::read(p)?;
        Ok(Box::new(Backlash {
            half: width / 2.0,
            initial,
        }))
    },
};

/// Backlash. Discrete state: the output at the last major step.
#[derive(Debug)]
struct Backlash {
    half: f64,
    initial: f64,
}

impl Backlash {
    fn engaged(&self, ctx: &Context) -> f64 {
        let u = ctx.u.scalar(0);
        ctx.xd[0].clamp(u - self.half, u + self.half)
    }
}

impl Block for Backlash {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::scalar("in", "-", "driving position")],
            outputs: vec![PortSpec::scalar("out", "-", "driven position")],
            n_states: 0,
            n_discrete: 1,
            feedthrough: Feedthrough::All,
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        xd0[0] = self.initial;
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.engaged(ctx));
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        xd[0] = self.engaged(ctx);
    }
}

crate::block_params! {
    /// The parameters of `hit_crossing`.
    struct HitCrossingParams {
        offset: f64 = 0.0, "-", "the level watched";
        direction: super::Direction = either, "", "which crossings count";
    }
}

/// `hit_crossing`: 1 at the instant the input crosses a level.
pub const HIT_CROSSING: BlockType = BlockType {
    name: "hit_crossing",
    family: Family::Nonlinear,
    summary: "1 at the major time where the input crosses `offset` (rising, falling or either), else 0",
    doc: "out = 1 at a major time where in − offset has changed sign (in the chosen direction) \
          since the previous major step, or sits on zero; 0 at every other time. The crossing is \
          a zero crossing, so under a variable step (or `zero_crossing: true`) that major time \
          is the located instant itself.\n\
          Simulink: Hit Crossing; bdsim: —.",
    params: HitCrossingParams::SPECS,
    build: |p| {
        let HitCrossingParams { offset, direction } = HitCrossingParams::read(p)?;
        Ok(Box::new(HitCrossing { offset, direction }))
    },
};

/// Hit crossing. Discrete state: in − offset at the last major step (NaN before the first).
#[derive(Debug)]
struct HitCrossing {
    offset: f64,
    direction: super::Direction,
}

impl HitCrossing {
    fn hit(&self, ctx: &Context) -> bool {
        let (before, now) = (ctx.xd[0], ctx.u.scalar(0) - self.offset);
        ctx.t == ctx.t_step
            && !before.is_nan()
            && (now == 0.0 || self.direction.crossed(before, now))
    }
}

impl Block for HitCrossing {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![PortSpec::scalar("in", "-", "signal")],
            outputs: vec![PortSpec::scalar("out", "1", "1 at the crossing, else 0")],
            n_states: 0,
            n_discrete: 1,
            feedthrough: Feedthrough::All,
        }
    }

    fn initial_state(&self, _x0: &mut [f64], xd0: &mut [f64]) {
        xd0[0] = f64::NAN;
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, if self.hit(ctx) { 1.0 } else { 0.0 });
        Ok(())
    }

    fn update(&self, ctx: &Context, xd: &mut [f64]) {
        xd[0] = ctx.u.scalar(0) - self.offset;
    }

    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        1
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        z[0] = ctx.u.scalar(0) - self.offset;
    }

    fn zero_crossing(&self, _k: usize) -> Crossing {
        Crossing {
            name: "hit",
            direction: self.direction,
            acts: false,
            always: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::{num, text};
    use crate::blocks::testing::{build, outputs, refuses};

    #[test]
    fn backlash_and_hit_crossing_by_hand() {
        use crate::blocks::params::text;
        use crate::blocks::testing::{initial, outputs_at, update};
        // play 1: the output follows only past ±0.5
        let b = build(&BACKLASH, vec![("width", num(1.0))]);
        let (x, mut xd) = initial(&*b);
        let mut seen = Vec::new();
        for (k, u) in [0.0, 0.4, 1.0, 0.7, 0.0, -1.0].into_iter().enumerate() {
            let t = k as f64;
            seen.push(outputs_at(&*b, &[&[u]], (t, t), &x, &xd, Wanted::All).unwrap()[0][0]);
            xd = update(&*b, &[&[u]], t, &x, &xd);
        }
        assert_eq!(seen, [0.0, 0.0, 0.5, 0.5, 0.5, -0.5]);
        let h = build(
            &HIT_CROSSING,
            vec![("offset", num(1.0)), ("direction", text("rising"))],
        );
        let (x, mut xd) = initial(&*h);
        let mut hits = Vec::new();
        for (k, u) in [0.0, 0.5, 1.5, 2.0, 0.5, 1.0].into_iter().enumerate() {
            let t = k as f64;
            hits.push(outputs_at(&*h, &[&[u]], (t, t), &x, &xd, Wanted::All).unwrap()[0][0]);
            xd = update(&*h, &[&[u]], t, &x, &xd);
        }
        // rising through 1 between t = 1 and 2; falling at 4 does not count; on 1 at t = 5
        assert_eq!(hits, [0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn friction_quantizer_rate_limiter_and_relay_by_hand() {
        use crate::blocks::testing::{held_outputs, initial, outputs_at, update};
        let f = build(
            &COULOMB_VISCOUS_FRICTION,
            vec![("offset", num(2.0)), ("gain", num(0.5))],
        );
        assert_eq!(
            outputs(&*f, &[&[-1.0, 0.0, 4.0]], (0.0, 0.0))[0],
            [-2.5, 0.0, 4.0]
        );
        // held on the positive side while a stage's velocity is negative
        assert_eq!(held_outputs(&*f, &[&[-0.2]], &[], &[1.0])[0], [1.9]);
        let q = build(&QUANTIZER, vec![("interval", num(0.25))]);
        assert_eq!(
            outputs(&*q, &[&[0.1, 0.13, -0.375]], (0.0, 0.0))[0],
            [0.0, 0.25, -0.5]
        );
        // rising 2/s, falling −1/s: a step of 10 at t = 0 reaches 10 only gradually
        let r = build(
            &RATE_LIMITER,
            vec![("rising", num(2.0)), ("falling", num(-1.0))],
        );
        let (x, mut xd) = initial(&*r);
        let at = |t: f64, u: f64, xd: &[f64]| {
            outputs_at(&*r, &[&[u]], (t, t), &x, xd, Wanted::All).unwrap()[0][0]
        };
        assert_eq!(at(0.0, 0.0, &xd), 0.0);
        xd = update(&*r, &[&[0.0]], 0.0, &x, &xd);
        assert_eq!(at(0.5, 10.0, &xd), 1.0);
        xd = update(&*r, &[&[10.0]], 0.5, &x, &xd);
        assert_eq!(at(1.0, -10.0, &xd), 0.5);
        // the relay: on at ≥ 0.5, off at ≤ −0.5, unchanged between
        let relay = build(&RELAY, vec![]);
        let (x, mut xd) = initial(&*relay);
        let mut seen = Vec::new();
        for (t, u) in [(0.0, 0.0), (1.0, 0.6), (2.0, 0.0), (3.0, -0.5), (4.0, 0.4)] {
            seen.push(outputs_at(&*relay, &[&[u]], (t, t), &x, &xd, Wanted::All).unwrap()[0][0]);
            xd = update(&*relay, &[&[u]], t, &x, &xd);
        }
        assert_eq!(seen, [0.0, 1.0, 1.0, 0.0, 0.0]);
        // within a step the stored state holds, whatever a stage's input
        assert_eq!(
            outputs_at(&*relay, &[&[9.0]], (4.5, 4.0), &x, &xd, Wanted::All).unwrap(),
            [vec![0.0]]
        );
        refuses(
            &RELAY,
            vec![("on", num(0.0)), ("off", num(1.0))],
            "off",
            "must not exceed",
        );
        refuses(&RATE_LIMITER, vec![("falling", num(1.0))], "falling", "≤ 0");
    }

    #[test]
    fn held_modes_extend_the_piece_of_the_steps_start() {
        use crate::blocks::testing::held_outputs;
        // functions: per element, in − lower then in − upper
        let sat = build(&SATURATION, vec![("lower", num(-1.0)), ("upper", num(1.0))]);
        // held in the linear piece, an input past the limit extends it; held at the upper
        // limit, an input back inside still gives the limit
        assert_eq!(held_outputs(&*sat, &[&[1.5]], &[], &[1.0, -1.0])[0], [1.5]);
        assert_eq!(held_outputs(&*sat, &[&[0.5]], &[], &[1.0, 1.0])[0], [1.0]);
        assert_eq!(
            held_outputs(&*sat, &[&[0.5]], &[], &[-1.0, -1.0])[0],
            [-1.0]
        );
        // a function not held (0) leaves the element free
        assert_eq!(held_outputs(&*sat, &[&[1.5]], &[], &[1.0, 0.0])[0], [1.0]);
        let dz = build(&DEAD_ZONE, vec![("lower", num(-0.5)), ("upper", num(0.5))]);
        assert_eq!(held_outputs(&*dz, &[&[0.25]], &[], &[1.0, 1.0])[0], [-0.25]);
        assert_eq!(held_outputs(&*dz, &[&[0.75]], &[], &[1.0, -1.0])[0], [0.0]);
        let switch = build(&SWITCH, vec![("threshold", num(0.0))]);
        let u: [&[f64]; 3] = [&[10.0, 11.0], &[-1.0], &[20.0, 21.0]];
        assert_eq!(held_outputs(&*switch, &u, &[], &[1.0])[0], [10.0, 11.0]);
        assert_eq!(held_outputs(&*switch, &u, &[], &[])[0], [20.0, 21.0]);
    }

    #[test]
    fn saturation_clamps() {
        let b = build(&SATURATION, vec![("lower", num(-2.0)), ("upper", num(3.0))]);
        assert_eq!(
            outputs(&*b, &[&[-5.0, 0.5, 3.0, 7.0]], (0.0, 0.0))[0],
            [-2.0, 0.5, 3.0, 3.0]
        );
        assert_eq!(
            outputs(&*build(&SATURATION, vec![]), &[&[-1.5, 0.25]], (0.0, 0.0))[0],
            [-1.0, 0.25]
        );
        refuses(
            &SATURATION,
            vec![("lower", num(2.0)), ("upper", num(1.0))],
            "lower",
            "must not exceed `upper` (1)",
        );
    }

    #[test]
    fn dead_zone_removes_the_zone() {
        let b = build(&DEAD_ZONE, vec![]);
        assert_eq!(
            outputs(&*b, &[&[-2.0, -0.5, 0.1, 0.5, 1.5]], (0.0, 0.0))[0],
            [-1.5, 0.0, 0.0, 0.0, 1.0]
        );
        refuses(
            &DEAD_ZONE,
            vec![("lower", num(1.0))],
            "lower",
            "must not exceed",
        );
    }

    #[test]
    fn switch_tests_the_control_per_element() {
        let u: [&[f64]; 3] = [&[1.0, 2.0, 3.0], &[0.5, 0.0, -1.0], &[-9.0]];
        let ge = build(&SWITCH, vec![("threshold", num(0.0))]);
        assert_eq!(outputs(&*ge, &u, (0.0, 0.0))[0], [1.0, 2.0, -9.0]);
        let gt = build(
            &SWITCH,
            vec![("criterion", text("gt")), ("threshold", num(0.0))],
        );
        assert_eq!(outputs(&*gt, &u, (0.0, 0.0))[0], [1.0, -9.0, -9.0]);
        let ne = build(
            &SWITCH,
            vec![("criterion", text("ne")), ("threshold", num(5.0))],
        );
        assert_eq!(outputs(&*ne, &u, (0.0, 0.0))[0], [1.0, -9.0, 3.0]);
        // A scalar control switches every element.
        assert_eq!(
            outputs(&*ge, &[&[1.0, 2.0], &[-1.0], &[7.0, 8.0]], (0.0, 0.0))[0],
            [7.0, 8.0]
        );
        refuses(
            &SWITCH,
            vec![("criterion", text("lt"))],
            "criterion",
            "ge, gt, ne",
        );
    }
}
