//! Tire blocks: the Pacejka '89 lateral force, the trilinear vertical spring and the slip angle.

use crate::blocks::emit::{Binary, Emitter, Num, Unary};
use crate::blocks::params::typed::Positive;
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Crossing, Fault, Outputs, PortSpec};

use super::Finite;

crate::block_params! {
    /// The parameters of `pacejka89`.
    struct Pacejka89Params {
        a0: Finite = 1.3, "1", "shape factor C [P, Table 3]";
        a1: Finite = 2.117302, "N/kN^2", "peak factor D, load-squared term [P, Table 3]";
        a2: Finite = 1107.127089, "N/kN", "peak factor D, linear term [P, Table 3]";
        a3: Finite = 1815.614546, "N/deg", "maximum cornering stiffness BCD [P, Table 3]";
        a4: Finite = 9.049286, "kN", "load at which BCD peaks [P, Table 3]";
        a5: Finite = 0, "1/deg", "camber sensitivity of BCD [P, Table 3]";
        a6: Finite = 0.379372, "1/kN", "curvature factor E, load term [P, Table 3]";
        a7: Finite = -4.060309, "1", "curvature factor E, constant [P, Table 3]";
        a8: Finite = 0, "1", "horizontal shift Sh, camber term (deg/deg) [P, Table 3]";
        a9: Finite = 0, "deg/kN", "horizontal shift Sh, load term [P, Table 3]";
        a10: Finite = 0, "deg", "horizontal shift Sh, constant [P, Table 3]";
        a11: Finite = 0, "N/(kN*deg)", "vertical shift Sv, load·camber term [P, Table 3]";
        a12: Finite = 0, "N/kN", "vertical shift Sv, load term [P, Table 3]";
        a13: Finite = 0, "N", "vertical shift Sv, constant [P, Table 3]";
    }
}

/// `pacejka89`: lateral tire force from the Bakker–Nyborg–Pacejka 1989 formula.
pub const PACEJKA89: BlockType = BlockType {
    name: "pacejka89",
    family: Family::Vehicle,
    summary: "Pacejka '89 lateral tire force fy (N) from slip angle, load and camber",
    doc: "Bakker–Nyborg–Pacejka 1989 lateral force as in the paper (Eqs. 1–9, corrected as in \
Chrono's ChPac89Tire). Internally Fz is in kN and α, γ in degrees; the ports are SI.\n\
  C   = a0\n\
  D   = (a1 Fz + a2) Fz\n\
  BCD = a3 sin(2 atan(Fz / a4)) (1 − a5 |γ|)\n\
  B   = BCD / (C D)\n\
  E   = a6 Fz + a7\n\
  Sh  = a8 γ + a9 Fz + a10\n\
  Sv  = a11 Fz γ + a12 Fz + a13\n\
  x   = α + Sh\n\
  Fy  = D sin(C atan(B x − E (B x − atan(B x)))) + Sv\n\
Output fy = −Fy: the force on the tire along the wheel's lateral axis opposes the slip \
(a positive slip angle gives a negative force). Fz ≤ 0 (lift-off) gives fy = 0. \
Corrections to the paper: its Eq. 1 omits E, Eq. 4 has a1 for a3, Eq. 6 means BCD/(C·D).",
    params: Pacejka89Params::SPECS,
    build: build_pacejka89,
};

/// The Pacejka '89 lateral-force formula with its fourteen coefficients `a0`…`a13`
/// (Fz in kN, angles in degrees, force in N, as Table 3 of the paper gives them).
#[derive(Debug, Clone, PartialEq)]
pub struct Pacejka89 {
    a: [f64; 14],
}

impl Pacejka89 {
    /// The formula with coefficients `a[0]`…`a[13]`; `a0` (the shape factor C) must not be zero.
    pub fn new(a: [f64; 14]) -> Result<Self, BuildError> {
        if a[0] == 0.0 {
            return Err(BuildError::param(
                "a0",
                "`a0` (the shape factor C) must not be zero: B = BCD/(C·D) divides by it",
            ));
        }
        Ok(Self { a })
    }

    /// The formula's own force Fy (N) at slip angle `alpha` (rad), load `fz` (N) and camber
    /// `gamma` (rad), in the paper's sign (positive for a positive slip angle); 0 for `fz` ≤ 0.
    pub fn lateral_force(&self, alpha: f64, fz: f64, gamma: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        let a = &self.a;
        let fz = fz / 1000.0;
        let (alpha, gamma) = (alpha.to_degrees(), gamma.to_degrees());
        let c = a[0];
        let d = (a[1] * fz + a[2]) * fz;
        let bcd = a[3] * (2.0 * (fz / a[4]).atan()).sin() * (1.0 - a[5] * gamma.abs());
        let e = a[6] * fz + a[7];
        let sh = a[8] * gamma + a[9] * fz + a[10];
        let sv = a[11] * fz * gamma + a[12] * fz + a[13];
        // D = 0 (a load where the peak factor vanishes): the curve is flat, only Sv remains.
        let shaped = if d == 0.0 {
            0.0
        } else {
            let bx = bcd / (c * d) * (alpha + sh);
            d * (c * (bx - e * (bx - bx.atan())).atan()).sin()
        };
        shaped + sv
    }

    /// [`Pacejka89::lateral_force`] as arithmetic ([`crate::blocks::emit`]).
    fn emit_lateral_force(&self, e: &mut dyn Emitter, alpha: Num, fz: Num, gamma: Num) -> Num {
        let a: Vec<Num> = self.a.iter().map(|&v| e.constant(v)).collect();
        let (zero, one, two, thousand) = (
            e.constant(0.0),
            e.constant(1.0),
            e.constant(2.0),
            e.constant(1000.0),
        );
        let unloaded = e.binary(Binary::Le, fz, zero);
        let fz = e.div(fz, thousand);
        let alpha = e.unary(Unary::Deg, alpha);
        let gamma = e.unary(Unary::Deg, gamma);
        let c = a[0];
        let d = {
            let t = e.mul(a[1], fz);
            let t = e.add(t, a[2]);
            e.mul(t, fz)
        };
        let bcd = {
            let ratio = e.div(fz, a[4]);
            let angle = e.unary(Unary::Atan, ratio);
            let twice = e.mul(two, angle);
            let s = e.unary(Unary::Sin, twice);
            let t = e.mul(a[3], s);
            let g = e.unary(Unary::Abs, gamma);
            let g = e.mul(a[5], g);
            let g = e.sub(one, g);
            e.mul(t, g)
        };
        let e_curv = {
            let t = e.mul(a[6], fz);
            e.add(t, a[7])
        };
        let sh = {
            let t = e.mul(a[8], gamma);
            let u = e.mul(a[9], fz);
            let t = e.add(t, u);
            e.add(t, a[10])
        };
        let sv = {
            let t = e.mul(a[11], fz);
            let t = e.mul(t, gamma);
            let u = e.mul(a[12], fz);
            let t = e.add(t, u);
            e.add(t, a[13])
        };
        let shaped = {
            let cd = e.mul(c, d);
            let b = e.div(bcd, cd);
            let shifted = e.add(alpha, sh);
            let bx = e.mul(b, shifted);
            let atan_bx = e.unary(Unary::Atan, bx);
            let t = e.sub(bx, atan_bx);
            let t = e.mul(e_curv, t);
            let t = e.sub(bx, t);
            let t = e.unary(Unary::Atan, t);
            let t = e.mul(c, t);
            let t = e.unary(Unary::Sin, t);
            let curve = e.mul(d, t);
            let flat = e.binary(Binary::Eq, d, zero);
            e.select(flat, zero, curve)
        };
        let loaded = e.add(shaped, sv);
        e.select(unloaded, zero, loaded)
    }
}

impl Block for Pacejka89 {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::scalar("alpha", "rad", "slip angle α of the tire"),
                PortSpec::scalar("fz", "N", "vertical load on the tire (≤ 0 = lift-off)"),
                PortSpec::scalar("gamma", "rad", "camber angle γ").optional(0.0),
            ],
            vec![PortSpec::scalar(
                "fy",
                "N",
                "lateral force on the tire, −Fy(α): opposes the slip",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = &ctx.u;
        y.set(
            0,
            -self.lateral_force(u.scalar(0), u.scalar(1), u.scalar(2)),
        );
        Ok(())
    }

    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let fy = self.emit_lateral_force(e, u[0], u[1], u[2]);
        Some(vec![e.unary(Unary::Neg, fy)])
    }
}

fn build_pacejka89(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let Pacejka89Params {
        a0,
        a1,
        a2,
        a3,
        a4,
        a5,
        a6,
        a7,
        a8,
        a9,
        a10,
        a11,
        a12,
        a13,
    } = Pacejka89Params::read(p)?;
    let a = [a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13].map(|Finite(x)| x);
    Ok(Box::new(Pacejka89::new(a)?))
}

crate::block_params! {
    /// The parameters of `tire_vertical`.
    struct TireVerticalParams {
        kp: Positive = 200e3, "N/m", "radial stiffness in normal use [A, parameter file matching Table 3]";
        ka: Positive = 3e7, "N/m", "stiffness past d_break (rim contact) [A, same file]";
        d_break: Positive = 0.1, "m", "deflection where the stiffness changes from kp to ka [A, same file]";
    }
}

/// `tire_vertical`: the trilinear radial tire spring of the paper (§2).
pub const TIRE_VERTICAL: BlockType = BlockType {
    name: "tire_vertical",
    family: Family::Vehicle,
    summary: "trilinear tire vertical force fz (N) from deflection, zero in lift-off",
    doc: "Vertical tire force from the tire's radial deflection d (m, positive = compressed):\n\
  fz = 0                                 d ≤ 0 (lift-off, contact = 0)\n\
  fz = kp d                              0 < d ≤ d_break\n\
  fz = kp d_break + ka (d − d_break)     d > d_break (bottoming, very stiff)\n\
contact is 1 while d > 0, else 0.",
    params: TireVerticalParams::SPECS,
    build: build_tire_vertical,
};

/// Trilinear tire spring: stiffness `kp` (N/m) up to `d_break` (m), `ka` beyond, no pull.
#[derive(Debug, Clone, PartialEq)]
pub struct TireVertical {
    kp: f64,
    ka: f64,
    d_break: f64,
}

impl TireVertical {
    /// The vertical force (N) at deflection `d` (m, compression positive).
    pub fn force(&self, d: f64) -> f64 {
        if d <= 0.0 {
            0.0
        } else if d <= self.d_break {
            self.kp * d
        } else {
            self.kp * self.d_break + self.ka * (d - self.d_break)
        }
    }
}

impl Block for TireVertical {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![PortSpec::scalar(
                "deflection",
                "m",
                "radial tire deflection, positive = compressed",
            )],
            vec![
                PortSpec::scalar("fz", "N", "vertical force of the ground on the tire, up"),
                PortSpec::scalar(
                    "contact",
                    "1",
                    "1 while the tire touches the ground, else 0",
                ),
            ],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let d = ctx.u.scalar(0);
        let (force, contact) = match ctx.held_piece(0, 2) {
            Some(0) => (0.0, false),
            Some(1) => (self.kp * d, true),
            Some(_) => (self.kp * self.d_break + self.ka * (d - self.d_break), true),
            None => (self.force(d), d > 0.0),
        };
        y.set(0, force);
        y.set(1, if contact { 1.0 } else { 0.0 });
        Ok(())
    }

    /// [`TireVertical::force`] and the contact, with no mode held.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let d = u[0];
        let (zero, kp, ka, d_break) = (
            e.constant(0.0),
            e.constant(self.kp),
            e.constant(self.ka),
            e.constant(self.d_break),
        );
        let linear = e.mul(kp, d);
        let knee = e.mul(kp, d_break);
        let beyond = e.sub(d, d_break);
        let stiff = e.mul(ka, beyond);
        let bottomed = e.add(knee, stiff);
        let within = e.binary(Binary::Le, d, d_break);
        let loaded = e.select(within, linear, bottomed);
        let off = e.binary(Binary::Le, d, zero);
        let force = e.select(off, zero, loaded);
        let contact = e.binary(Binary::Gt, d, zero);
        Some(vec![force, contact])
    }

    /// The contact (d = 0: lift-off and touch-down) and the stiffness knee (d = d_break).
    fn zero_crossings(&self, _input_widths: &[usize]) -> usize {
        2
    }

    fn zero_crossing_values(&self, ctx: &Context, z: &mut [f64]) {
        let d = ctx.u.scalar(0);
        z[0] = d;
        z[1] = d - self.d_break;
    }

    fn zero_crossing(&self, k: usize) -> Crossing {
        Crossing::kink(if k == 0 { "contact" } else { "knee" })
    }
}

fn build_tire_vertical(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let TireVerticalParams {
        kp: Positive(kp),
        ka: Positive(ka),
        d_break: Positive(d_break),
    } = TireVerticalParams::read(p)?;
    Ok(Box::new(TireVertical { kp, ka, d_break }))
}

/// `slip_angle`: the tire slip angle from the contact-point velocity and the steer angle.
pub const SLIP_ANGLE: BlockType = BlockType {
    name: "slip_angle",
    family: Family::Vehicle,
    summary: "tire slip angle alpha (rad) from the contact velocity in the yaw frame and the steer angle",
    doc: "Paper Eq. 10: with u = (u_x, u_y) the velocity of the tire's contact point in the yaw \
frame (x along the heading, y to the left),\n\
  β = atan2(u_y, u_x)      (sideslip of the contact point)\n\
  α = β − δ\n\
A tire at rest (u_x = u_y = 0) has no slip angle: the block faults.",
    params: &[],
    build: build_slip_angle,
};

/// Slip angle α = atan2(u_y, u_x) − δ (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct SlipAngle;

impl Block for SlipAngle {
    fn spec(&self) -> BlockSpec {
        BlockSpec::function(
            vec![
                PortSpec::new(
                    "contact_velocity",
                    2,
                    "m/s",
                    "(u_x, u_y): contact-point velocity in the yaw frame",
                ),
                PortSpec::scalar("delta", "rad", "road-wheel steer angle δ of this tire"),
            ],
            vec![PortSpec::scalar(
                "alpha",
                "rad",
                "slip angle α = atan2(u_y, u_x) − δ",
            )],
        )
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        let u = ctx.u.port(0);
        let (ux, uy) = (u[0], u[1]);
        if ux == 0.0 && uy == 0.0 {
            return Err(Fault::new(
                "the contact velocity is (0, 0): a tire at rest has no slip angle (atan2(0, 0))",
            ));
        }
        y.set(0, uy.atan2(ux) - ctx.u.scalar(1));
        Ok(())
    }

    /// The slip angle; at rest NaN, so that the run stops and the block's fault is told.
    fn emit(&self, e: &mut dyn Emitter, _x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let (ux, uy, steer) = (u[0], u[1], u[2]);
        let angle = e.binary(Binary::Atan2, uy, ux);
        let slip = e.sub(angle, steer);
        let zero = e.constant(0.0);
        let still_x = e.binary(Binary::Eq, ux, zero);
        let still_y = e.binary(Binary::Eq, uy, zero);
        let at_rest = e.binary(Binary::And, still_x, still_y);
        let nan = e.constant(f64::NAN);
        Some(vec![e.select(at_rest, nan, slip)])
    }
}

fn build_slip_angle(_: &Params) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(SlipAngle))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::num;
    use crate::blocks::testing::{build, build_error, outputs, outputs_at};

    #[test]
    fn the_vertical_tire_holds_its_contact_mode_for_the_step() {
        use crate::blocks::testing::{assert_near, held_outputs};
        let b = build(
            &TIRE_VERTICAL,
            vec![("kp", num(2e5)), ("ka", num(3e7)), ("d_break", num(0.1))],
        );
        // in contact at the step's start: the spring extends below d = 0 (pulls), within a
        // step that the engine cuts at the lift-off
        assert_eq!(
            held_outputs(&*b, &[&[-0.001]], &[], &[1.0, -1.0])[0],
            [-200.0]
        );
        // airborne at the step's start: no force though a stage touches down
        assert_eq!(held_outputs(&*b, &[&[0.001]], &[], &[-1.0, -1.0])[0], [0.0]);
        // past the knee
        assert_near(
            &held_outputs(&*b, &[&[0.09]], &[], &[1.0, 1.0])[0],
            &[2e4 - 3e7 * 0.01],
        );
    }

    fn fy(block: &dyn Block, alpha_deg: f64, fz: f64) -> f64 {
        outputs(
            block,
            &[&[alpha_deg.to_radians()], &[fz], &[0.0]],
            (0.0, 0.0),
        )[0][0]
    }

    #[test]
    fn pacejka_matches_the_check_values() {
        let tire = build(&PACEJKA89, vec![]);
        // MODEL.md §3 at Fz = 4 kN, rounded there to 0.1 N; the output is −Fy.
        for (alpha, expected) in [(1.0, 1353.8), (2.0, 2669.5), (5.0, 4409.9), (10.0, 4348.7)] {
            let f = -fy(&*tire, alpha, 4000.0);
            assert!(
                (f - expected).abs() < 0.05,
                "α = {alpha}°: {f} N, expected {expected}"
            );
        }
        // Cornering stiffness: the slope at α = 0 is BCD (N/deg).
        let h = 1e-6;
        let bcd = -(fy(&*tire, h, 4000.0) - fy(&*tire, -h, 4000.0)) / (2.0 * h);
        assert!((bcd - 1342.7).abs() < 0.05, "BCD = {bcd}");
    }

    #[test]
    fn pacejka_is_antisymmetric_and_opposes_slip() {
        let tire = build(&PACEJKA89, vec![]);
        for alpha in [0.1, 0.5, 1.0, 3.0, 7.0, 15.0, 40.0] {
            for fz in [500.0, 4000.0, 9000.0] {
                let (pos, neg) = (fy(&*tire, alpha, fz), fy(&*tire, -alpha, fz));
                assert!(
                    pos < 0.0,
                    "α = {alpha}°, Fz = {fz}: fy = {pos} must be negative"
                );
                assert_eq!(pos, -neg, "α = {alpha}°, Fz = {fz}");
            }
        }
        assert_eq!(fy(&*tire, 0.0, 4000.0), 0.0);
    }

    #[test]
    fn pacejka_gives_no_force_without_load() {
        let tire = build(&PACEJKA89, vec![("a13", num(50.0))]);
        for fz in [0.0, -1.0, -5000.0] {
            assert_eq!(fy(&*tire, 5.0, fz), 0.0, "Fz = {fz}");
        }
        let err = build_error(&PACEJKA89, vec![("a0", num(0.0))]);
        assert_eq!(err.param.as_deref(), Some("a0"));
    }

    #[test]
    fn tire_vertical_is_trilinear_with_lift_off() {
        let tire = build(&TIRE_VERTICAL, vec![]);
        let at = |d: f64| outputs(&*tire, &[&[d]], (0.0, 0.0));
        assert_eq!(at(-0.01), vec![vec![0.0], vec![0.0]]);
        assert_eq!(at(0.0), vec![vec![0.0], vec![0.0]]);
        let mid = at(0.05);
        assert!(
            (mid[0][0] - 10e3).abs() < 1e-9 && mid[1][0] == 1.0,
            "{mid:?}"
        );
        let deep = at(0.12);
        assert!((deep[0][0] - (20e3 + 3e7 * 0.02)).abs() < 1e-6, "{deep:?}");
        assert!((at(0.1)[0][0] - 20e3).abs() < 1e-9);
        assert_eq!(
            build_error(&TIRE_VERTICAL, vec![("kp", num(-1.0))])
                .param
                .as_deref(),
            Some("kp")
        );
    }

    #[test]
    fn slip_angle_by_hand_and_at_rest() {
        let block = build(&SLIP_ANGLE, vec![]);
        let alpha = |ux: f64, uy: f64, delta: f64| {
            outputs_at(
                &*block,
                &[&[ux, uy], &[delta]],
                (0.0, 0.0),
                &[],
                &[],
                Wanted::All,
            )
            .map(|y| y[0][0])
        };
        assert!((alpha(10.0, 1.0, 0.0).unwrap() - 0.1f64.atan()).abs() < 1e-15);
        assert!(
            (alpha(10.0, 10.0, 0.1).unwrap() - (std::f64::consts::FRAC_PI_4 - 0.1)).abs() < 1e-15
        );
        assert!((alpha(10.0, -1.0, -0.05).unwrap() - (-(0.1f64.atan()) + 0.05)).abs() < 1e-15);
        let fault = alpha(0.0, 0.0, 0.1).unwrap_err();
        assert!(fault.message.contains("atan2(0, 0)"), "{}", fault.message);
    }
}
