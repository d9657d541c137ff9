//! The unsprung mass: one wheel's vertical motion between its tire and its suspension.

use crate::blocks::emit::{Emitter, Num};
use crate::blocks::params::typed::{NonNegative, Positive};
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{Block, BlockSpec, Context, Fault, Feedthrough, Inline, Outputs, PortSpec};

use super::Finite;

crate::block_params! {
    /// The parameters of `wheel_vertical`.
    struct WheelVerticalParams {
        mass: Positive, example 60, "kg", "unsprung mass of the corner: 60 front, 75 rear [P]";
        z0: Finite = 0, "m", "initial height [A]";
        vz0: Finite = 0, "m/s", "initial vertical velocity [A]";
        g: NonNegative = 9.81, "m/s^2", "gravitational acceleration along −z [S, ISO 8855]";
    }
}

/// `wheel_vertical`: a point mass moving vertically under tire, suspension and gravity.
pub const WHEEL_VERTICAL: BlockType = BlockType {
    name: "wheel_vertical",
    family: Family::Vehicle,
    summary: "wheel (unsprung mass) vertical motion z, vz under tire and suspension forces",
    doc: "States z (m, inertial, up) and vz (m/s):\n\
  ż = vz\n\
  m v̇z = f_tire − f_susp − m g\n\
f_susp is the suspension force on the chassis (up positive), so the wheel receives −f_susp; \
f_tire is the ground's vertical force on the tire. Outputs are the states (no feedthrough).",
    params: WheelVerticalParams::SPECS,
    build: build_wheel_vertical,
};

/// One wheel's vertical dynamics (see [`WHEEL_VERTICAL`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelVertical {
    mass: f64,
    z0: f64,
    vz0: f64,
    g: f64,
}

impl Block for WheelVertical {
    fn spec(&self) -> BlockSpec {
        BlockSpec {
            inputs: vec![
                PortSpec::scalar(
                    "f_susp",
                    "N",
                    "suspension force on the chassis, up (the wheel gets −f_susp)",
                ),
                PortSpec::scalar("f_tire", "N", "tire vertical force on the wheel, up"),
            ],
            outputs: vec![
                PortSpec::scalar("z", "m", "wheel height, inertial"),
                PortSpec::scalar("vz", "m/s", "wheel vertical velocity"),
            ],
            n_states: 2,
            n_discrete: 0,
            feedthrough: Feedthrough::None,
        }
    }

    fn initial_state(&self, x0: &mut [f64], _xd0: &mut [f64]) {
        x0[0] = self.z0;
        x0[1] = self.vz0;
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        y.set(0, ctx.x[0]);
        y.set(1, ctx.x[1]);
        Ok(())
    }

    /// The outputs are the states (height, velocity).
    fn inline(&self) -> Option<Inline<'_>> {
        Some(Inline::ContinuousState)
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        dx[0] = ctx.x[1];
        dx[1] = (ctx.u.scalar(1) - ctx.u.scalar(0)) / self.mass - self.g;
        Ok(())
    }

    fn emit_derivatives(&self, e: &mut dyn Emitter, x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        let net = e.sub(u[1], u[0]);
        let mass = e.constant(self.mass);
        let acceleration = e.div(net, mass);
        let g = e.constant(self.g);
        Some(vec![x[1], e.sub(acceleration, g)])
    }
}

fn build_wheel_vertical(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    let WheelVerticalParams {
        mass: Positive(mass),
        z0: Finite(z0),
        vz0: Finite(vz0),
        g: NonNegative(g),
    } = WheelVerticalParams::read(p)?;
    Ok(Box::new(WheelVertical { mass, z0, vz0, g }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Wanted;
    use crate::blocks::params::num;
    use crate::blocks::testing::{build, build_error, derivatives, initial, outputs_at, rk4_step};

    fn wheel(mass: f64) -> Box<dyn Block> {
        build(
            &WHEEL_VERTICAL,
            vec![("mass", num(mass)), ("z0", num(0.3)), ("vz0", num(0.5))],
        )
    }

    #[test]
    fn free_fall_is_a_parabola() {
        let block = wheel(60.0);
        let mut x = initial(&*block).0;
        assert_eq!(x, vec![0.3, 0.5]);
        let h = 0.01;
        for n in 0..100 {
            rk4_step(&*block, &[&[0.0], &[0.0]], n as f64 * h, &mut x, h).unwrap();
        }
        let t = 1.0;
        assert!(
            (x[0] - (0.3 + 0.5 * t - 9.81 * t * t / 2.0)).abs() < 1e-12,
            "{x:?}"
        );
        assert!((x[1] - (0.5 - 9.81 * t)).abs() < 1e-12, "{x:?}");
        let y = outputs_at(
            &*block,
            &[&[0.0], &[0.0]],
            (t, t),
            &x,
            &[],
            Wanted::StateOnly,
        )
        .unwrap();
        assert_eq!(y, vec![vec![x[0]], vec![x[1]]]);
    }

    #[test]
    fn static_equilibrium_has_no_acceleration() {
        let (m, f_susp) = (75.0, 3929.0);
        let block = wheel(m);
        let dx = derivatives(
            &*block,
            &[&[f_susp], &[f_susp + m * 9.81]],
            0.0,
            &[0.3, 0.0],
            &[],
        )
        .unwrap();
        assert_eq!(dx[0], 0.0);
        assert!(dx[1].abs() < 1e-12, "{dx:?}");
        // The suspension pushes the wheel down: more f_susp, more downward acceleration.
        let dx = derivatives(
            &*block,
            &[&[f_susp + 75.0], &[f_susp + m * 9.81]],
            0.0,
            &[0.3, 0.0],
            &[],
        )
        .unwrap();
        assert!((dx[1] + 1.0).abs() < 1e-12, "{dx:?}");
        assert_eq!(
            build_error(&WHEEL_VERTICAL, vec![("mass", num(-60.0))])
                .param
                .as_deref(),
            Some("mass")
        );
    }
}
