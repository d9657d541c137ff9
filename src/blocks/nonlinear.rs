//! Primitive blocks: nonlinear, piecewise and saturating functions, element-wise with inherited
//! widths and direct feedthrough.

use super::math::{ElementWise, ScalarFn};
use super::params::{BuildError, ParamKind, ParamSpec, Params};
use super::{Block, BlockSpec, BlockType, Context, Crossing, Family, Fault, Outputs, PortSpec};

/// The nonlinear block types.
pub const TYPES: &[BlockType] = &[SATURATION, DEAD_ZONE, SWITCH];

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

/// The `lower` and `upper` parameters, checked to be ordered.
fn limits(p: &Params) -> Result<(f64, f64), BuildError> {
    let (lower, upper) = (p.number("lower")?, p.number("upper")?);
    ordered(lower, upper)?;
    Ok((lower, upper))
}

/// `saturation`: clamps to [lower, upper].
pub const SATURATION: BlockType = BlockType {
    name: "saturation",
    family: Family::Nonlinear,
    summary: "Limits the input to [lower, upper], element-wise",
    doc: "out = min(max(in, lower), upper) element-wise.\n\
          Ports: in (-), out (-).\n\
          Simulink: Saturation; bdsim: Clip.",
    params: &[
        ParamSpec::number("lower", "-", "-1.0", "lower limit"),
        ParamSpec::number("upper", "-", "1.0", "upper limit (≥ lower)"),
    ],
    build: |p| {
        let (lower, upper) = limits(p)?;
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

/// `dead_zone`: zero inside [lower, upper], shifted outside.
pub const DEAD_ZONE: BlockType = BlockType {
    name: "dead_zone",
    family: Family::Nonlinear,
    summary: "Zero inside [lower, upper], the excess outside, element-wise",
    doc: "out = in − upper where in > upper, in − lower where in < lower, 0 in between.\n\
          Ports: in (-), out (-).\n\
          Simulink: Dead Zone; bdsim: —.",
    params: &[
        ParamSpec::number("lower", "-", "-0.5", "start of the dead zone"),
        ParamSpec::number("upper", "-", "0.5", "end of the dead zone (≥ lower)"),
    ],
    build: |p| {
        let (lower, upper) = limits(p)?;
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

/// How `switch` tests its control input.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Criterion {
    AtLeast,
    Above,
    NonZero,
}

/// `switch`: in1 or in3 by a test of in2.
pub const SWITCH: BlockType = BlockType {
    name: "switch",
    family: Family::Nonlinear,
    summary: "Passes in1 where the control in2 passes the criterion, else in3, element-wise",
    doc: "out = in1 where in2 passes, else in3, element-wise (width-1 inputs broadcast). \
          criterion ge: in2 ≥ threshold; gt: in2 > threshold; ne: in2 ≠ 0 (threshold unused).\n\
          Ports: in1 (-) passed when the test holds, in2 (-) control, in3 (-) passed otherwise, \
          out (-).\n\
          Simulink: Switch (u2 >= Threshold, u2 > Threshold, u2 ~= 0); bdsim: Switch.",
    params: &[
        ParamSpec::with_default(
            "criterion",
            ParamKind::Choice(&["ge", "gt", "ne"]),
            "",
            "ge",
            "test of in2: ge (≥ threshold), gt (> threshold), ne (≠ 0)",
        ),
        ParamSpec::number(
            "threshold",
            "-",
            "0.0",
            "threshold for ge and gt, in the unit of in2",
        ),
    ],
    build: |p| {
        let criterion = match p.text("criterion")? {
            "ge" => Criterion::AtLeast,
            "gt" => Criterion::Above,
            "ne" => Criterion::NonZero,
            other => {
                return Err(BuildError::param(
                    "criterion",
                    format!("`criterion` must be ge, gt or ne, found `{other}`"),
                ));
            }
        };
        Ok(Box::new(Switch {
            criterion,
            threshold: p.number("threshold")?,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{num, text};
    use crate::blocks::sources::testing::{build, out, refuses};

    #[test]
    fn held_modes_extend_the_piece_of_the_steps_start() {
        use crate::blocks::sources::testing::held_out;
        // functions: per element, in − lower then in − upper
        let sat = build(&SATURATION, vec![("lower", num(-1.0)), ("upper", num(1.0))]);
        // held in the linear piece, an input past the limit extends it; held at the upper
        // limit, an input back inside still gives the limit
        assert_eq!(held_out(&*sat, &[&[1.5]], &[], &[1.0, -1.0]), [1.5]);
        assert_eq!(held_out(&*sat, &[&[0.5]], &[], &[1.0, 1.0]), [1.0]);
        assert_eq!(held_out(&*sat, &[&[0.5]], &[], &[-1.0, -1.0]), [-1.0]);
        // a function not held (0) leaves the element free
        assert_eq!(held_out(&*sat, &[&[1.5]], &[], &[1.0, 0.0]), [1.0]);
        let dz = build(&DEAD_ZONE, vec![("lower", num(-0.5)), ("upper", num(0.5))]);
        assert_eq!(held_out(&*dz, &[&[0.25]], &[], &[1.0, 1.0]), [-0.25]);
        assert_eq!(held_out(&*dz, &[&[0.75]], &[], &[1.0, -1.0]), [0.0]);
        let switch = build(&SWITCH, vec![("threshold", num(0.0))]);
        let u: [&[f64]; 3] = [&[10.0, 11.0], &[-1.0], &[20.0, 21.0]];
        assert_eq!(held_out(&*switch, &u, &[], &[1.0]), [10.0, 11.0]);
        assert_eq!(held_out(&*switch, &u, &[], &[]), [20.0, 21.0]);
    }

    #[test]
    fn saturation_clamps() {
        let b = build(&SATURATION, vec![("lower", num(-2.0)), ("upper", num(3.0))]);
        assert_eq!(out(&*b, &[&[-5.0, 0.5, 3.0, 7.0]]), [-2.0, 0.5, 3.0, 3.0]);
        assert_eq!(
            out(&*build(&SATURATION, vec![]), &[&[-1.5, 0.25]]),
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
            out(&*b, &[&[-2.0, -0.5, 0.1, 0.5, 1.5]]),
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
        assert_eq!(out(&*ge, &u), [1.0, 2.0, -9.0]);
        let gt = build(
            &SWITCH,
            vec![("criterion", text("gt")), ("threshold", num(0.0))],
        );
        assert_eq!(out(&*gt, &u), [1.0, -9.0, -9.0]);
        let ne = build(
            &SWITCH,
            vec![("criterion", text("ne")), ("threshold", num(5.0))],
        );
        assert_eq!(out(&*ne, &u), [1.0, -9.0, 3.0]);
        // A scalar control switches every element.
        assert_eq!(out(&*ge, &[&[1.0, 2.0], &[-1.0], &[7.0, 8.0]]), [7.0, 8.0]);
        refuses(
            &SWITCH,
            vec![("criterion", text("lt"))],
            "criterion",
            "ge, gt, ne",
        );
    }
}
