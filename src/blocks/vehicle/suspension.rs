//! Suspension force elements: the paper's polynomial spring, the passive and the MR
//! (hyperbolic-tangent) dampers and the anti-roll bar. Forces are on the chassis, up positive,
//! for compression (x, v > 0 = wheel and chassis closing).

use crate::blocks::emit::{Binary, Emitter, Num, Unary};
use crate::blocks::params::typed::{NonNegative, Positive};
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Crossing, Fault, Outputs, PortSpec};
use crate::expr::{horner, sign};

use super::Finite;

crate::block_params! {
    /// The parameters of `spring_poly`.
    struct SpringPolyParams {
        coeffs: Vec<f64> = [36e5, -9e5, -60207.3, 46138, -5171.9, 219.3, 0.6695], "1", "polynomial coefficients, highest power first, force in units of unit_scale N, x in m [P, Eq. 11]";
        unit_scale: Positive = 1000, "N", "newtons per unit of the polynomial's value (the paper's kN) [P]";
        x_min: Finite = -0.10, "m", "lower end of the polynomial's range, linear below [A]";
        x_max: Finite = 0.25, "m", "upper end of the polynomial's range, linear above [A]";
    }
}

/// `spring_poly`: a polynomial spring with linear extension outside its fitted range.
pub const SPRING_POLY: BlockType = BlockType {
    name: "spring_poly",
    family: Family::Vehicle,
    summary: "polynomial spring force f (N) from compression x (m), extended linearly outside [x_min, x_max]",
    doc: "f = unit_scale · P(x), P(x) = coeffs[0] x^n + … + coeffs[n] (highest power first), for \
x_min ≤ x ≤ x_max. Outside, P continues along its tangent at the nearer end, so force and \
stiffness are continuous and the polynomial's divergence is never reached:\n\
  P(x) = P(x_min) + P'(x_min) (x − x_min)   for x < x_min\n\
  P(x) = P(x_max) + P'(x_max) (x − x_max)   for x > x_max\n\
The default is the paper's Eq. 11 (F in kN, x in m): \
F = 36e5 x⁶ − 9e5 x⁵ − 60207.3 x⁴ + 46138 x³ − 5171.9 x² + 219.3 x + 0.6695, \
implemented as given (its slope is slightly negative between 0.042 and 0.057 m).",
    params: SpringPolyParams::SPECS,
    build: build_spring_poly,
};

/// One end of the polynomial's range: where it is, the value and the slope there (unscaled).
#[derive(Debug, Clone, PartialEq)]
struct Tangent {
    x: f64,
    value: f64,
    slope: f64,
}

impl Tangent {
    fn at(x: f64, coeffs: &[f64], slope: &[f64]) -> Self {
        Self {
            x,
            value: horner(coeffs, x),
            slope: horner(slope, x),
        }
    }

    fn extend(&self, x: f64) -> f64 {
        self.value + self.slope * (x - self.x)
    }
}

/// Spring force `unit_scale · P(x)` (N) with tangent extension outside `[x_min, x_max]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringPoly {
    coeffs: Vec<f64>,
    unit_scale: f64,
    low: Tangent,
    high: Tangent,
}

impl SpringPoly {
    /// The force (N) at compression `x` (m).
    pub fn force(&self, x: f64) -> f64 {
        let p = if x < self.low.x {
            self.low.extend(x)
        } else if x > self.high.x {
            self.high.extend(x)
        } else {
            horner(&self.coeffs, x)
        };
        self.unit_scale * p
    }
}

impl Block for SpringPoly {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::scalar(
                "x",
                "m",
                "spring compression, positive = compressed",
            )],
            vec![PortSpec::scalar(
                "f",
                "N",
                "spring force on the chassis, up positive",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let x = ctx.u.scalar(0);
        let force = match ctx.held_piece(0, 2) {
            Some(0) => self.unit_scale * self.low.extend(x),
            Some(1) => self.unit_scale * horner(&self.coeffs, x),
            Some(_) => self.unit_scale * self.high.extend(x),
            None => self.force(x),
        };
        y.set(0, force);
        Ok(())
    }

    /// [`SpringPoly::force`], with no mode held.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let x = u[0];
        let extend = |e: &mut dyn Emitter, end: &Tangent| {
            let (value, slope, at) = (
                e.constant(end.value),
                e.constant(end.slope),
                e.constant(end.x),
            );
            let offset = e.sub(x, at);
            let rise = e.mul(slope, offset);
            (e.add(value, rise), at)
        };
        let (low, low_x) = extend(e, &self.low);
        let (high, high_x) = extend(e, &self.high);
        let inside = e.horner(&self.coeffs, x);
        let below = e.binary(Binary::Lt, x, low_x);
        let above = e.binary(Binary::Gt, x, high_x);
        let upper = e.select(above, high, inside);
        let p = e.select(below, low, upper);
        let scale = e.constant(self.unit_scale);
        Some(vec![e.mul(scale, p)])
    }

    /// The ends of the polynomial's range, where the tangent extensions take over.
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        2
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let x = ctx.u.scalar(0);
        z[0] = x - self.low.x;
        z[1] = x - self.high.x;
    }

    fn zero_crossing(&self, k: usize) -> Crossing {
        Crossing::kink(if k == 0 { "range_low" } else { "range_high" })
    }
}

fn build_spring_poly(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let SpringPolyParams {
        coeffs,
        unit_scale: Positive(unit_scale),
        x_min: Finite(x_min),
        x_max: Finite(x_max),
    } = SpringPolyParams::read(p)?;
    if coeffs.is_empty() || coeffs.iter().any(|c| !c.is_finite()) {
        return Err(BuildError::param(
            "coeffs",
            "`coeffs` must be a non-empty list of finite numbers (highest power first)",
        ));
    }
    if x_min >= x_max {
        return Err(BuildError::param(
            "x_max",
            format!("`x_max` ({x_max}) must be greater than `x_min` ({x_min})"),
        ));
    }
    let n = coeffs.len();
    let slope: Vec<f64> = coeffs[..n - 1]
        .iter()
        .enumerate()
        .map(|(i, c)| c * (n - 1 - i) as f64)
        .collect();
    Ok(Box::new(SpringPoly {
        low: Tangent::at(x_min, &coeffs, &slope),
        high: Tangent::at(x_max, &coeffs, &slope),
        unit_scale,
        coeffs,
    }))
}

crate::block_params! {
    /// The parameters of `damper_linear`.
    struct DamperLinearParams {
        c: NonNegative = 3200, "N*s/m", "damping coefficient [P]";
    }
}

/// `damper_linear`: the paper's passive damper.
pub const DAMPER_LINEAR: BlockType = BlockType {
    name: "damper_linear",
    family: Family::Vehicle,
    summary: "linear viscous damper f = c v (N)",
    doc: "f = c v, v the compression rate (m/s, positive = compressing); the force acts on the \
chassis, up positive.",
    params: DamperLinearParams::SPECS,
    build: build_damper_linear,
};

/// Viscous damper `f = c v` (N).
#[derive(Debug, Clone, PartialEq)]
pub struct DamperLinear {
    c: f64,
}

impl Block for DamperLinear {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::scalar(
                "v",
                "m/s",
                "compression rate, positive = compressing",
            )],
            vec![PortSpec::scalar(
                "f",
                "N",
                "damper force on the chassis, up positive",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, self.c * ctx.u.scalar(0));
        Ok(())
    }

    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let c = e.constant(self.c);
        Some(vec![e.mul(c, u[0])])
    }
}

fn build_damper_linear(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let NonNegative(c) = DamperLinearParams::read(p)?.c;
    Ok(Box::new(DamperLinear { c }))
}

crate::block_params! {
    /// The parameters of `damper_mr_tanh`.
    struct DamperMrTanhParams {
        c0: Finite = 3200, "N*s/m", "viscous coefficient at zero current [P]";
        c1: Finite = 1929, "N*s/(m*A)", "viscous coefficient per ampere [P]";
        alpha0: Finite = 32, "N", "hysteretic force amplitude at zero current [P]";
        alpha1: Finite = 918, "N/A", "hysteretic force amplitude, linear current term [P]";
        alpha2: Finite = -244, "N/A^2", "hysteretic force amplitude, quadratic current term [P]";
        beta_mr: Finite = 100, "s/m", "velocity scale of the tanh [P]";
        k: Finite = 0, "N/m", "stiffness of the damper's accumulator [P]";
        delta_mr: Finite = 0, "1", "stroke-sign offset inside the tanh [P]";
        f0: Finite = 0, "N", "force offset [P]";
        i_max: Positive = 1.0, "A", "largest coil current; commands are clipped to [0, i_max] [P, the paper's safety limit]";
    }
}

/// `damper_mr_tanh`: the magnetorheological damper, Kwok's hyperbolic-tangent model.
pub const DAMPER_MR_TANH: BlockType = BlockType {
    name: "damper_mr_tanh",
    family: Family::Vehicle,
    summary: "MR damper force f (N), hyperbolic-tangent model, from rate, stroke and coil current",
    doc: "Kwok et al. 2006, paper Eqs. 12–15. The commanded current is clipped to the coil's \
range, i = clamp(current, 0, i_max), and output as `i`; then\n\
  c(i) = c1 i + c0\n\
  α(i) = alpha2 i² + alpha1 i + alpha0\n\
  f    = c(i) v + k x + α(i) tanh(beta_mr v + delta_mr sign(x)) + f0\n\
with v the compression rate and x the compression (sign(0) = 0). The tanh slope at v = 0 is \
beta_mr·α(i) (43 kN·s/m at 0.5 A): stiff for explicit solvers near zero velocity.",
    params: DamperMrTanhParams::SPECS,
    build: build_damper_mr_tanh,
};

/// MR damper, hyperbolic-tangent model (see [`DAMPER_MR_TANH`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DamperMrTanh {
    c0: f64,
    c1: f64,
    alpha: [f64; 3],
    beta: f64,
    k: f64,
    delta: f64,
    f0: f64,
    i_max: f64,
}

impl DamperMrTanh {
    /// The current (A) the coil actually carries for the command `current`: clipped to
    /// `[0, i_max]`.
    pub fn applied_current(&self, current: f64) -> f64 {
        current.clamp(0.0, self.i_max)
    }

    /// The force (N) at compression rate `v` (m/s), compression `x` (m) and applied current
    /// `i` (A, already clipped).
    pub fn force(&self, v: f64, x: f64, i: f64) -> f64 {
        let [a0, a1, a2] = self.alpha;
        let c = self.c1 * i + self.c0;
        let alpha = (a2 * i + a1) * i + a0;
        c * v + self.k * x + alpha * (self.beta * v + self.delta * sign(x)).tanh() + self.f0
    }
}

impl Block for DamperMrTanh {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::scalar("v", "m/s", "compression rate, positive = compressing"),
                PortSpec::scalar("x", "m", "compression (stroke), positive = compressed")
                    .optional(0.0),
                PortSpec::scalar("current", "A", "commanded coil current"),
            ],
            vec![
                PortSpec::scalar("f", "N", "damper force on the chassis, up positive"),
                PortSpec::scalar(
                    "i",
                    "A",
                    "coil current applied, the command clipped to [0, i_max]",
                ),
            ],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = &ctx.u;
        let i = self.applied_current(u.scalar(2));
        y.set(0, self.force(u.scalar(0), u.scalar(1), i));
        y.set(1, i);
        Ok(())
    }

    /// [`DamperMrTanh::force`] at the applied current, and the current.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let (v, x) = (u[0], u[1]);
        let i = e.clamp(u[2], 0.0, self.i_max);
        let k = |e: &mut dyn Emitter, value: f64| e.constant(value);
        let [a0, a1, a2] = self.alpha;
        let (c0, c1, a0, a1, a2) = (k(e, self.c0), k(e, self.c1), k(e, a0), k(e, a1), k(e, a2));
        let c = e.mul(c1, i);
        let c = e.add(c, c0);
        let alpha = e.mul(a2, i);
        let alpha = e.add(alpha, a1);
        let alpha = e.mul(alpha, i);
        let alpha = e.add(alpha, a0);
        let (beta, stiffness, delta, f0) = (
            k(e, self.beta),
            k(e, self.k),
            k(e, self.delta),
            k(e, self.f0),
        );
        let viscous = e.mul(c, v);
        let spring = e.mul(stiffness, x);
        let sum = e.add(viscous, spring);
        let bv = e.mul(beta, v);
        let sx = e.unary(Unary::Sign, x);
        let ds = e.mul(delta, sx);
        let arg = e.add(bv, ds);
        let th = e.unary(Unary::Tanh, arg);
        let hysteresis = e.mul(alpha, th);
        let sum = e.add(sum, hysteresis);
        Some(vec![e.add(sum, f0), i])
    }
}

fn build_damper_mr_tanh(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let DamperMrTanhParams {
        c0: Finite(c0),
        c1: Finite(c1),
        alpha0: Finite(alpha0),
        alpha1: Finite(alpha1),
        alpha2: Finite(alpha2),
        beta_mr: Finite(beta),
        k: Finite(k),
        delta_mr: Finite(delta),
        f0: Finite(f0),
        i_max: Positive(i_max),
    } = DamperMrTanhParams::read(p)?;
    Ok(Box::new(DamperMrTanh {
        c0,
        c1,
        alpha: [alpha0, alpha1, alpha2],
        beta,
        k,
        delta,
        f0,
        i_max,
    }))
}

crate::block_params! {
    /// The parameters of `anti_roll_bar`.
    struct AntiRollBarParams {
        k: NonNegative = 20000, "N/m", "bar stiffness per unit of compression difference [A, parameter file matching Table 3]";
    }
}

/// `anti_roll_bar`: the torsion bar linking the two corners of one axle.
pub const ANTI_ROLL_BAR: BlockType = BlockType {
    name: "anti_roll_bar",
    family: Family::Vehicle,
    summary: "anti-roll bar forces f_left = k (x_left − x_right), f_right = −f_left (N)",
    doc: "Per axle: f_left = k (x_left − x_right), f_right = −f_left, added to the suspension \
forces on the chassis (up positive). k = 20 000 N/m is 39.2 kN·m/rad of roll stiffness at \
a 1.4 m track.",
    params: AntiRollBarParams::SPECS,
    build: build_anti_roll_bar,
};

/// Anti-roll bar of stiffness `k` (N/m).
#[derive(Debug, Clone, PartialEq)]
pub struct AntiRollBar {
    k: f64,
}

impl Block for AntiRollBar {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::scalar("x_left", "m", "left suspension compression"),
                PortSpec::scalar("x_right", "m", "right suspension compression"),
            ],
            vec![
                PortSpec::scalar(
                    "f_left",
                    "N",
                    "bar force on the chassis at the left corner, up",
                ),
                PortSpec::scalar(
                    "f_right",
                    "N",
                    "bar force on the chassis at the right corner, up",
                ),
            ],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let f = self.k * (ctx.u.scalar(0) - ctx.u.scalar(1));
        y.set(0, f);
        y.set(1, -f);
        Ok(())
    }

    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let k = e.constant(self.k);
        let difference = e.sub(u[0], u[1]);
        let f = e.mul(k, difference);
        Some(vec![f, e.unary(Unary::Neg, f)])
    }
}

fn build_anti_roll_bar(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let NonNegative(k) = AntiRollBarParams::read(p)?.k;
    Ok(Box::new(AntiRollBar { k }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::params::{list, num};
    use crate::blocks::testing::{build, build_error, outputs};
    use crate::expr::polyroot;

    #[test]
    fn the_spring_holds_its_range_piece_for_the_step() {
        use crate::blocks::testing::held_outputs;
        let b = build(
            &SPRING_POLY,
            vec![
                ("coeffs", list(&[1.0, 0.0, 1.0, 0.0])),
                ("unit_scale", num(1.0)),
                ("x_min", num(-1.0)),
                ("x_max", num(1.0)),
            ],
        );
        // inside the range at the step's start: the polynomial itself past x_max
        assert_eq!(
            held_outputs(&*b, &[&[1.5]], &[], &[1.0, -1.0])[0],
            [1.5 + 1.5f64.powi(3)]
        );
        // past x_max at the step's start: the tangent (value 2, slope 4 at x = 1) inside too
        assert_eq!(
            held_outputs(&*b, &[&[0.5]], &[], &[1.0, 1.0])[0],
            [2.0 - 4.0 * 0.5]
        );
    }

    const M: f64 = 1715.0;
    const G: f64 = 9.81;
    const A1: f64 = 1.652;
    const A2: f64 = 1.885;

    #[test]
    fn spring_holds_the_static_corner_loads() {
        let spring = build(&SPRING_POLY, vec![]);
        let f = |x: f64| outputs(&*spring, &[&[x]], (0.0, 0.0))[0][0];
        let l = A1 + A2;
        let coeffs = [36e5, -9e5, -60207.3, 46138.0, -5171.9, 219.3, 0.6695];
        for (load, deflection) in [
            (M * G * A2 / (2.0 * l), 0.0847),
            (M * G * A1 / (2.0 * l), 0.0676),
        ] {
            // MODEL.md's rounded deflections give the rounded loads within 1 N.
            assert!(
                (f(deflection) - load).abs() < 1.0,
                "F({deflection}) = {}",
                f(deflection)
            );
            // The exact root (above the flat spot, where F rises monotonically) holds the load.
            let root = polyroot(load / 1000.0, 0.057, 0.25, &coeffs);
            assert!((root - deflection).abs() < 1e-4, "root {root}");
            assert!(
                (f(root) - load).abs() < 1e-6,
                "F({root}) = {} vs {load}",
                f(root)
            );
        }
        assert!((f(0.0) - 669.5).abs() < 1e-9);
    }

    #[test]
    fn spring_extends_linearly_with_continuous_value_and_slope() {
        let spring = build(&SPRING_POLY, vec![]);
        let f = |x: f64| outputs(&*spring, &[&[x]], (0.0, 0.0))[0][0];
        for end in [-0.10, 0.25] {
            let inward = if end < 0.0 { 1.0 } else { -1.0 };
            let h = 1e-7;
            let (inside, outside) = (end + inward * h, end - inward * h);
            // Slope just outside (exactly linear there) against the polynomial's slope inside.
            let slope_out = (f(outside) - f(end)) / (outside - end);
            let slope_in = (f(inside) - f(end)) / (inside - end);
            assert!(
                (slope_out - slope_in).abs() < 1e-4 * slope_in.abs(),
                "slope at {end}: {slope_out} vs {slope_in}"
            );
            // No jump: the change across the end shrinks with the step like the slope predicts.
            for h in [1e-5, 1e-7, 1e-9] {
                let jump = f(end + h) - f(end - h);
                assert!(
                    (jump - 2.0 * h * slope_in).abs() < 1e-3 * h * slope_in.abs() + 1e-9,
                    "value jumps at {end}"
                );
            }
            // Far outside the force is the tangent line, not the polynomial.
            let far = if end < 0.0 { end - 0.5 } else { end + 0.5 };
            let tangent = f(end) + slope_out * (far - end);
            assert!(
                (f(far) - tangent).abs() < 1e-6 * tangent.abs(),
                "{} vs {tangent}",
                f(far)
            );
        }
        let linear = build(
            &SPRING_POLY,
            vec![("coeffs", list(&[2.0, 1.0])), ("unit_scale", num(1.0))],
        );
        assert_eq!(outputs(&*linear, &[&[3.0]], (0.0, 0.0))[0][0], 7.0);
        let err = build_error(&SPRING_POLY, vec![("x_min", num(0.3))]);
        assert_eq!(err.param.as_deref(), Some("x_max"));
    }

    fn mr(block: &dyn Block, v: f64, i: f64) -> (f64, f64) {
        let y = outputs(block, &[&[v], &[0.0], &[i]], (0.0, 0.0));
        (y[0][0], y[1][0])
    }

    #[test]
    fn mr_damper_matches_the_check_values() {
        let damper = build(&DAMPER_MR_TANH, vec![]);
        for (i, v, expected) in [(0.5, 0.1, 846.4), (1.0, 0.5, 3270.5), (0.0, 1.0, 3232.0)] {
            let (f, applied) = mr(&*damper, v, i);
            assert!((f - expected).abs() < 0.05, "i = {i}, v = {v}: {f} N");
            assert_eq!(applied, i);
        }
    }

    #[test]
    fn mr_damper_at_zero_current_is_passive_plus_tanh() {
        let damper = build(&DAMPER_MR_TANH, vec![]);
        let passive = build(&DAMPER_LINEAR, vec![]);
        for v in [-1.0, -0.2, -0.01, 0.0, 0.003, 0.05, 0.7] {
            let f_passive = outputs(&*passive, &[&[v]], (0.0, 0.0))[0][0];
            let expected = f_passive + 32.0 * (100.0 * v).tanh();
            assert!((mr(&*damper, v, 0.0).0 - expected).abs() < 1e-9, "v = {v}");
        }
    }

    #[test]
    fn mr_damper_clips_the_current() {
        let damper = build(&DAMPER_MR_TANH, vec![]);
        assert_eq!(mr(&*damper, 0.3, 1.8), mr(&*damper, 0.3, 1.0));
        assert_eq!(mr(&*damper, 0.3, 1.8).1, 1.0);
        assert_eq!(mr(&*damper, 0.3, -0.5), mr(&*damper, 0.3, 0.0));
        assert_eq!(mr(&*damper, 0.3, -0.5).1, 0.0);
        // The stroke terms: k x and δ sign(x), with sign(0) = 0.
        let stroked = build(
            &DAMPER_MR_TANH,
            vec![("k", num(1000.0)), ("delta_mr", num(0.5))],
        );
        let f = |x: f64| outputs(&*stroked, &[&[0.0], &[x], &[0.0]], (0.0, 0.0))[0][0];
        assert!((f(0.02) - (20.0 + 32.0 * 0.5f64.tanh())).abs() < 1e-12);
        assert!((f(-0.02) + (20.0 + 32.0 * 0.5f64.tanh())).abs() < 1e-12);
        assert_eq!(f(0.0), 0.0);
        assert_eq!(
            build_error(&DAMPER_MR_TANH, vec![("i_max", num(0.0))])
                .param
                .as_deref(),
            Some("i_max")
        );
    }

    #[test]
    fn anti_roll_bar_and_linear_damper_by_hand() {
        let bar = build(&ANTI_ROLL_BAR, vec![]);
        assert_eq!(
            outputs(&*bar, &[&[0.75], &[0.25]], (0.0, 0.0)),
            vec![vec![10000.0], vec![-10000.0]]
        );
        assert_eq!(
            outputs(&*bar, &[&[-0.125], &[0.125]], (0.0, 0.0)),
            vec![vec![-5000.0], vec![5000.0]]
        );
        let damper = build(&DAMPER_LINEAR, vec![]);
        assert_eq!(outputs(&*damper, &[&[-0.25]], (0.0, 0.0))[0][0], -800.0);
        assert_eq!(
            build_error(&DAMPER_LINEAR, vec![("c", num(-1.0))])
                .param
                .as_deref(),
            Some("c")
        );
    }
}
