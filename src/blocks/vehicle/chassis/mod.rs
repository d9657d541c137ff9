//! The sprung mass: a 6-DOF rigid body driven by four suspension forces and four tire forces,
//! with the paper's kinematic transformation matrix Θ (§7, Eqs. 19–31).

#[cfg(test)]
use nalgebra::{Matrix3, SMatrix, SVector};
use nalgebra::{Rotation3, Vector3};

use crate::blocks::emit::{Emitter, Num};
use crate::blocks::params::typed::{NonNegative, Positive};
use crate::blocks::params::{BuildError, Params};
use crate::blocks::registry::{BlockType, Family};
use crate::blocks::{
    Block, BlockSpec, Context, Fault, Feedthrough, Inputs, Outputs, PortSpec, Wanted,
};

use super::Finite;

mod emitted;

crate::block_params! {
    /// The parameters of `chassis_6dof`.
    pub struct ChassisParams {
        mass: Positive = 1715, "kg", "sprung mass [P]";
        ix: Positive = 638, "kg*m^2", "roll moment of inertia about the CG [P]";
        iy: Positive = 3865, "kg*m^2", "pitch moment of inertia about the CG [P]";
        iz: Positive = 4035, "kg*m^2", "yaw moment of inertia about the CG [P]";
        a1: Positive = 1.652, "m", "CG to front axle [P]";
        a2: Positive = 1.885, "m", "CG to rear axle, a positive distance [P]";
        b1: Positive = 0.7, "m", "CG to the left wheels [P]";
        b2: Positive = 0.7, "m", "CG to the right wheels, a positive distance [P]";
        h: NonNegative = 0.6, "m", "CG height above the tire contact points (at z = −h in the body frame) [P]";
        g: NonNegative = 9.81, "m/s^2", "gravitational acceleration along −z [S, ISO 8855]";
        speed: Finite = 0, "m/s", "initial forward speed V0 along the initial heading [A]";
        x0: Finite = 0, "m", "initial CG x, inertial [A]";
        y0: Finite = 0, "m", "initial CG y, inertial [A]";
        z0: Finite = 0, "m", "initial CG z, inertial [A]";
        roll0: Finite = 0, "rad", "initial roll φ [A]";
        pitch0: Finite = 0, "rad", "initial pitch θ [A]";
        yaw0: Finite = 0, "rad", "initial yaw ψ [A]";
        speed_hold: bool = false, "", "hold the speed with a force along the heading; false = coast as the paper does [A]";
    }
}

/// `chassis_6dof`: the vehicle body as a 6-DOF rigid body.
pub const CHASSIS_6DOF: BlockType = BlockType {
    name: "chassis_6dof",
    family: Family::Vehicle,
    summary: "6-DOF rigid chassis under 4 suspension and 4 tire forces, via the Θ matrix",
    doc: "ISO 8855 axes (x forward, y left, z up), gravity along −z. States: position p and \
velocity v of the CG (inertial), Euler angles φ θ ψ (roll, pitch, yaw; body-to-inertial \
R = Rz(ψ) Ry(θ) Rx(φ)) and body rates ω_b = (p, q, r). Corners in order FL, FR, RL, RR; \
anchors r_i = (x_i, y_i, 0) and tire contact points r_it = (x_i, y_i, −h) in the body frame, \
x = +a1 front, −a2 rear, y = +b1 left, −b2 right.\n\
Kinematics: a_i = R r_i, ω = R ω_b, point velocities Θ [v; ω] with each 3×6 block of Θ equal \
to [I₃  −ã_i] (ã the skew matrix of a_i); a second Θ does the same for the contact points.\n\
Forces: F_si = (0, 0, f_susp_i) at anchor i; F_it = Rz(ψ) (F_xi, F_yi, 0) at contact point i, \
with (F_xi, F_yi) from f_tire in the yaw frame. [F; M] = Θ_aᵀ [F_s] + Θ_cᵀ [F_t].\n\
  m v̇ = F − (0, 0, m g) (+ speed hold) ;  ṗ = v\n\
  I ω̇_b = Rᵀ M − ω_b × (I ω_b),  I = diag(ix, iy, iz)\n\
  φ̇ = p + (q sin φ + r cos φ) tan θ ;  θ̇ = q cos φ − r sin φ ;  ψ̇ = (q sin φ + r cos φ)/cos θ\n\
The tire moment uses the exact lever arm (R r_it) × F_it, not MODEL.md §4's \
Rz(ψ) Σ r_it × (F_x, F_y, 0), which ignores roll and pitch: the force then acts at the same \
point whose velocity gives the slip, so the tire power Σ F_it·v_it is exactly F·v + M·ω. \
speed_hold adds at the CG a force along the heading (cos ψ, sin ψ, 0) that cancels the heading \
component of the net horizontal force; off (the default), the car coasts as in the paper. \
The Euler rates fault at |cos θ| < 1e-6 (gimbal lock).\n\
Outputs from the state alone: position, velocity, euler, omega, anchor_z / anchor_vz \
(inertial height and vertical velocity of each anchor), contact_velocity ((u_x, u_y) of each \
contact point in the yaw frame, u_i = Rz(ψ)ᵀ v_it), contact_position (inertial x, y of each \
contact point), speed (horizontal). Outputs that read the inputs: anchor_az (vertical \
acceleration of each anchor), lateral_accel (yaw-frame lateral acceleration of the CG, Σ F_yi/m), \
accel (inertial CG acceleration).",
    params: ChassisParams::SPECS,
    build: build_chassis_6dof,
};

/// The kinematic transformation matrix of four points: point velocities = Θ [v; ω] and
/// generalized force [F; M] = Θᵀ [F_1 … F_4] (inertial frame).
#[cfg(test)]
type Theta = SMatrix<f64, 12, 6>;

/// Θ for the points `a` (inertial offsets from the CG): each 3×6 block is `[I₃  −ã_i]`, so
/// `v_i = v − ã_i ω = v + ω × a_i` and `Θᵀ F = [Σ F_i ; Σ a_i × F_i]`. The block applies Θ
/// through those two identities ([`point_velocity`], [`wrench`]) rather than as a 12×6 matrix,
/// mostly zeros; the tests check that they are the same.
#[cfg(test)]
fn theta(a: &[Vector3<f64>; 4]) -> Theta {
    let mut t = Theta::zeros();
    for (i, ai) in a.iter().enumerate() {
        t.fixed_view_mut::<3, 3>(3 * i, 0)
            .copy_from(&Matrix3::identity());
        t.fixed_view_mut::<3, 3>(3 * i, 3)
            .copy_from(&-ai.cross_matrix());
    }
    t
}

/// One 3-row block of Θ [v; ω]: the velocity `v + ω × a` of the point at offset `a`.
#[inline]
fn point_velocity(v: &Vector3<f64>, omega: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
    v + omega.cross(a)
}

/// Θᵀ applied to forces `f` at the points `a`: the resultant and its moment about the CG,
/// `(Σ F_i, Σ a_i × F_i)`.
#[inline]
fn wrench(a: &[Vector3<f64>; 4], f: &[Vector3<f64>; 4]) -> (Vector3<f64>, Vector3<f64>) {
    a.iter().zip(f).fold(
        (Vector3::zeros(), Vector3::zeros()),
        |(force, moment), (a, f)| (force + f, moment + a.cross(f)),
    )
}

// Offsets in the state vector.
const POS: usize = 0;
const VEL: usize = 3;
const EULER: usize = 6;
const OMEGA: usize = 9;

// Input ports, and where f_tire's elements start among the inputs'.
const F_SUSP: usize = 0;
const F_TIRE: usize = 1;
const F_TIRE_AT: usize = 4;

/// Below this |cos θ| the Euler-angle rates are singular (gimbal lock).
const GIMBAL_LOCK_COS: f64 = 1e-6;

// Output ports, the state-only ones first.
const POSITION: usize = 0;
const VELOCITY: usize = 1;
const ANGLES: usize = 2;
const RATES: usize = 3;
const ANCHOR_Z: usize = 4;
const ANCHOR_VZ: usize = 5;
const CONTACT_VELOCITY: usize = 6;
const CONTACT_POSITION: usize = 7;
const SPEED: usize = 8;
const ANCHOR_AZ: usize = 9;
const LATERAL_ACCEL: usize = 10;
const ACCEL: usize = 11;
const N_STATE_ONLY: usize = 9;

/// The 6-DOF chassis (see [`CHASSIS_6DOF`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Chassis {
    mass: f64,
    inertia: Vector3<f64>,
    g: f64,
    anchors: [Vector3<f64>; 4],
    contacts: [Vector3<f64>; 4],
    speed_hold: bool,
    initial: [f64; 12],
}

/// Everything the outputs and derivatives share that depends on the state alone.
struct Kinematics {
    rot: Rotation3<f64>,
    yaw: Rotation3<f64>,
    velocity: Vector3<f64>,
    omega_b: Vector3<f64>,
    omega: Vector3<f64>,
    anchors: [Vector3<f64>; 4],
    contacts: [Vector3<f64>; 4],
}

/// The accelerations the inputs cause.
struct Accelerations {
    v_dot: Vector3<f64>,
    omega_b_dot: Vector3<f64>,
    /// Inertial angular acceleration, R ω̇_b.
    alpha: Vector3<f64>,
}

fn vec3(x: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(x[at], x[at + 1], x[at + 2])
}

/// Euler-angle rates (φ̇, θ̇, ψ̇) from the body rates `w` (MODEL.md §2).
fn euler_rates(roll: f64, pitch: f64, w: &Vector3<f64>) -> Result<Vector3<f64>, Fault> {
    let cos_pitch = pitch.cos();
    if cos_pitch.abs() < GIMBAL_LOCK_COS {
        return Err(Fault::new(format!(
            "pitch is {pitch} rad, at ±90°: the Euler-angle rates are singular (gimbal lock)"
        )));
    }
    let (s, c) = roll.sin_cos();
    let (p, q, r) = (w.x, w.y, w.z);
    let yaw_like = q * s + r * c;
    Ok(Vector3::new(
        p + yaw_like * pitch.tan(),
        q * c - r * s,
        yaw_like / cos_pitch,
    ))
}

impl Chassis {
    /// The chassis from the parameters `chassis_6dof` takes.
    pub fn new(q: ChassisParams) -> Result<Self, BuildError> {
        let ChassisParams {
            mass: Positive(mass),
            ix: Positive(ix),
            iy: Positive(iy),
            iz: Positive(iz),
            a1: Positive(a1),
            a2: Positive(a2),
            b1: Positive(b1),
            b2: Positive(b2),
            h: NonNegative(h),
            g: NonNegative(g),
            speed: Finite(speed),
            x0: Finite(x0),
            y0: Finite(y0),
            z0: Finite(z0),
            roll0: Finite(roll0),
            pitch0: Finite(pitch0),
            yaw0: Finite(yaw0),
            speed_hold,
        } = q;
        let corners = [(a1, b1), (a1, -b2), (-a2, b1), (-a2, -b2)];
        if pitch0.cos().abs() < GIMBAL_LOCK_COS {
            return Err(BuildError::param(
                "pitch0",
                "`pitch0` at ±90° puts the Euler angles in gimbal lock",
            ));
        }
        let mut initial = [0.0; 12];
        initial[POS..VEL].copy_from_slice(&[x0, y0, z0]);
        initial[VEL..EULER].copy_from_slice(&[speed * yaw0.cos(), speed * yaw0.sin(), 0.0]);
        initial[EULER..OMEGA].copy_from_slice(&[roll0, pitch0, yaw0]);
        Ok(Self {
            mass,
            inertia: Vector3::new(ix, iy, iz),
            g,
            anchors: corners.map(|(x, y)| Vector3::new(x, y, 0.0)),
            contacts: corners.map(|(x, y)| Vector3::new(x, y, -h)),
            speed_hold,
            initial,
        })
    }

    fn kinematics(&self, x: &[f64]) -> Kinematics {
        let rot = Rotation3::from_euler_angles(x[EULER], x[EULER + 1], x[EULER + 2]);
        let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), x[EULER + 2]);
        let omega_b = vec3(x, OMEGA);
        let omega = rot * omega_b;
        Kinematics {
            anchors: self.anchors.map(|r| rot * r),
            contacts: self.contacts.map(|r| rot * r),
            rot,
            yaw,
            velocity: vec3(x, VEL),
            omega_b,
            omega,
        }
    }

    fn accelerations(&self, k: &Kinematics, u: &Inputs) -> Accelerations {
        let (f_susp, f_tire) = (u.port(F_SUSP), u.port(F_TIRE));
        let anchor_forces = std::array::from_fn(|i| Vector3::new(0.0, 0.0, f_susp[i]));
        let contact_forces =
            std::array::from_fn(|i| k.yaw * Vector3::new(f_tire[2 * i], f_tire[2 * i + 1], 0.0));
        let (suspension, suspension_moment) = wrench(&k.anchors, &anchor_forces);
        let (tires, tire_moment) = wrench(&k.contacts, &contact_forces);
        let mut force = suspension + tires;
        let moment = suspension_moment + tire_moment;
        if self.speed_hold {
            let heading = k.yaw * Vector3::x();
            force -= heading * heading.dot(&force);
        }
        force.z -= self.mass * self.g;
        let spin = k.omega_b.cross(&self.inertia.component_mul(&k.omega_b));
        let omega_b_dot =
            (k.rot.inverse_transform_vector(&moment) - spin).component_div(&self.inertia);
        Accelerations {
            v_dot: force / self.mass,
            omega_b_dot,
            alpha: k.rot * omega_b_dot,
        }
    }

    fn state_outputs(x: &[f64], k: &Kinematics, y: &mut Outputs) {
        y.port(POSITION).copy_from_slice(&x[POS..VEL]);
        y.port(VELOCITY).copy_from_slice(&x[VEL..EULER]);
        y.port(ANGLES).copy_from_slice(&x[EULER..OMEGA]);
        y.port(RATES).copy_from_slice(&x[OMEGA..]);
        for i in 0..4 {
            y.port(ANCHOR_Z)[i] = x[POS + 2] + k.anchors[i].z;
            y.port(ANCHOR_VZ)[i] = point_velocity(&k.velocity, &k.omega, &k.anchors[i]).z;
            let u = k.yaw.inverse_transform_vector(&point_velocity(
                &k.velocity,
                &k.omega,
                &k.contacts[i],
            ));
            y.port(CONTACT_VELOCITY)[2 * i..2 * i + 2].copy_from_slice(&[u.x, u.y]);
            y.port(CONTACT_POSITION)[2 * i..2 * i + 2]
                .copy_from_slice(&[x[POS] + k.contacts[i].x, x[POS + 1] + k.contacts[i].y]);
        }
        y.set(SPEED, x[VEL].hypot(x[VEL + 1]));
    }

    fn input_outputs(k: &Kinematics, a: &Accelerations, u: &Inputs, y: &mut Outputs, mass: f64) {
        for (i, r) in k.anchors.iter().enumerate() {
            let acc = a.v_dot + a.alpha.cross(r) + k.omega.cross(&k.omega.cross(r));
            y.port(ANCHOR_AZ)[i] = acc.z;
        }
        // Only the tires push sideways in the yaw frame (suspension and gravity are vertical,
        // the speed hold acts along the heading), so this reads f_tire alone.
        let lateral: f64 = u.port(F_TIRE).iter().skip(1).step_by(2).sum();
        y.set(LATERAL_ACCEL, lateral / mass);
        y.port(ACCEL).copy_from_slice(a.v_dot.as_slice());
    }

    /// The derivatives from the kinematics and the accelerations.
    fn write_derivatives(
        x: &[f64],
        k: &Kinematics,
        a: &Accelerations,
        dx: &mut [f64],
    ) -> Result<(), Fault> {
        let rates = euler_rates(x[EULER], x[EULER + 1], &k.omega_b)?;
        dx[POS..VEL].copy_from_slice(&x[VEL..EULER]);
        dx[VEL..EULER].copy_from_slice(a.v_dot.as_slice());
        dx[EULER..OMEGA].copy_from_slice(rates.as_slice());
        dx[OMEGA..].copy_from_slice(a.omega_b_dot.as_slice());
        Ok(())
    }
}

impl Block for Chassis {
    fn spec(&self) -> BlockSpec {
        let mut deps = vec![Vec::new(); N_STATE_ONLY];
        deps.extend([vec![F_SUSP, F_TIRE], vec![F_TIRE], vec![F_SUSP, F_TIRE]]);
        BlockSpec {
            inputs: vec![
                PortSpec::new(
                    "f_susp",
                    4,
                    "N",
                    "suspension force on the chassis at each anchor, inertial +z (FL, FR, RL, RR)",
                ),
                PortSpec::new(
                    "f_tire",
                    8,
                    "N",
                    "(F_x, F_y) of each tire in the yaw frame (FL, FR, RL, RR)",
                ),
            ],
            outputs: vec![
                PortSpec::new("position", 3, "m", "CG position, inertial"),
                PortSpec::new("velocity", 3, "m/s", "CG velocity, inertial"),
                PortSpec::new("euler", 3, "rad", "roll φ, pitch θ, yaw ψ"),
                PortSpec::new("omega", 3, "rad/s", "body angular rates (p, q, r)"),
                PortSpec::new(
                    "anchor_z",
                    4,
                    "m",
                    "inertial height of each suspension anchor",
                ),
                PortSpec::new(
                    "anchor_vz",
                    4,
                    "m/s",
                    "inertial vertical velocity of each anchor",
                ),
                PortSpec::new(
                    "contact_velocity",
                    8,
                    "m/s",
                    "(u_x, u_y) of each tire contact point in the yaw frame",
                ),
                PortSpec::new(
                    "contact_position",
                    8,
                    "m",
                    "inertial (x, y) of each tire contact point",
                ),
                PortSpec::scalar("speed", "m/s", "horizontal speed of the CG"),
                PortSpec::new(
                    "anchor_az",
                    4,
                    "m/s^2",
                    "inertial vertical acceleration of each anchor",
                ),
                PortSpec::scalar(
                    "lateral_accel",
                    "m/s^2",
                    "CG acceleration along the yaw frame's y (left)",
                ),
                PortSpec::new("accel", 3, "m/s^2", "CG acceleration, inertial"),
            ],
            n_states: 12,
            n_discrete: 0,
            feedthrough: Feedthrough::PerOutput(deps),
        }
    }

    fn initial_state(&self, x0: &mut [f64], _xd0: &mut [f64]) {
        x0.copy_from_slice(&self.initial);
    }

    fn outputs(&self, ctx: &Context, y: &mut Outputs) -> Result<(), Fault> {
        self.outputs_with(ctx, y);
        Ok(())
    }

    fn derivatives(&self, ctx: &Context, dx: &mut [f64]) -> Result<(), Fault> {
        let k = self.kinematics(ctx.x);
        let a = self.accelerations(&k, &ctx.u);
        Self::write_derivatives(ctx.x, &k, &a, dx)
    }

    fn outputs_and_derivatives(
        &self,
        ctx: &Context,
        y: &mut Outputs,
        dx: &mut [f64],
    ) -> Result<(), Fault> {
        let (k, a) = self.outputs_with(ctx, y);
        let a = a.unwrap_or_else(|| self.accelerations(&k, &ctx.u));
        Self::write_derivatives(ctx.x, &k, &a, dx)
    }

    fn emit(&self, e: &mut dyn Emitter, x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        Some(self.emit_outputs(e, x, u))
    }

    fn emit_derivatives(&self, e: &mut dyn Emitter, x: &[Num], u: &[Num]) -> Option<Vec<Num>> {
        Some(self.emit_state_derivatives(e, x, u))
    }
}

impl Chassis {
    /// The wanted outputs; returns the kinematics and, when computed, the accelerations.
    fn outputs_with(&self, ctx: &Context, y: &mut Outputs) -> (Kinematics, Option<Accelerations>) {
        let k = self.kinematics(ctx.x);
        let wanted = y.wanted();
        if wanted != Wanted::InputDependent {
            Self::state_outputs(ctx.x, &k, y);
        }
        let a = (wanted != Wanted::StateOnly).then(|| {
            let a = self.accelerations(&k, &ctx.u);
            Self::input_outputs(&k, &a, &ctx.u, y, self.mass);
            a
        });
        (k, a)
    }
}

fn build_chassis_6dof(p: &Params) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Chassis::new(ChassisParams::read(p)?)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::ParamValue;
    use crate::blocks::params::num;
    use crate::blocks::testing::{
        Rng, build, build_error, derivatives, initial, outputs_at, rk4_step,
    };

    const ZERO_SUSP: [f64; 4] = [0.0; 4];
    const ZERO_TIRE: [f64; 8] = [0.0; 8];

    pub(super) fn all_outputs(
        block: &dyn Block,
        x: &[f64],
        f_susp: &[f64],
        f_tire: &[f64],
    ) -> Vec<Vec<f64>> {
        outputs_at(block, &[f_susp, f_tire], (0.0, 0.0), x, &[], Wanted::All).unwrap()
    }

    pub(super) fn chassis(given: Vec<(&str, ParamValue)>) -> Chassis {
        let params = CHASSIS_6DOF.params_with(given, false).unwrap();
        Chassis::new(ChassisParams::read(&params).unwrap()).unwrap()
    }

    #[test]
    fn free_fall_keeps_speed_and_attitude() {
        let (v0, yaw0) = (12.0, 0.3);
        let block = build(
            &CHASSIS_6DOF,
            vec![
                ("speed", num(v0)),
                ("yaw0", num(yaw0)),
                ("z0", num(1.0)),
                ("roll0", num(0.02)),
            ],
        );
        let mut x = initial(&*block).0;
        let h = 0.01;
        for n in 0..200 {
            rk4_step(&*block, &[&ZERO_SUSP, &ZERO_TIRE], n as f64 * h, &mut x, h).unwrap();
        }
        let t = 2.0;
        let expected = [
            v0 * yaw0.cos() * t,
            v0 * yaw0.sin() * t,
            1.0 - 9.81 * t * t / 2.0,
            v0 * yaw0.cos(),
            v0 * yaw0.sin(),
            -9.81 * t,
            0.02,
            0.0,
            yaw0,
            0.0,
            0.0,
            0.0,
        ];
        for (i, (got, want)) in x.iter().zip(expected).enumerate() {
            assert!((got - want).abs() < 1e-10, "state {i}: {got} vs {want}");
        }
        let y = all_outputs(&*block, &x, &ZERO_SUSP, &ZERO_TIRE);
        assert!((y[SPEED][0] - v0).abs() < 1e-10);
        assert!(
            (y[ACCEL][2] + 9.81).abs() < 1e-12
                && y[ANCHOR_AZ].iter().all(|a| (a + 9.81).abs() < 1e-12)
        );
    }

    fn momentum_and_energy(c: &Chassis, x: &[f64]) -> (Vector3<f64>, f64) {
        let rot = Rotation3::from_euler_angles(x[EULER], x[EULER + 1], x[EULER + 2]);
        let w = vec3(x, OMEGA);
        let iw = c.inertia.component_mul(&w);
        (rot * iw, 0.5 * w.dot(&iw))
    }

    #[test]
    fn torque_free_spin_conserves_momentum_and_energy() {
        let given = || vec![("g", num(0.0)), ("roll0", num(0.1)), ("pitch0", num(-0.05))];
        let block = build(&CHASSIS_6DOF, given());
        let c = chassis(given());
        let mut x = initial(&*block).0;
        x[OMEGA..].copy_from_slice(&[0.4, -0.3, 1.2]);
        let (l0, e0) = momentum_and_energy(&c, &x);
        let h = 1e-3;
        for n in 0..10_000 {
            rk4_step(&*block, &[&ZERO_SUSP, &ZERO_TIRE], n as f64 * h, &mut x, h).unwrap();
        }
        let (l, e) = momentum_and_energy(&c, &x);
        assert!(
            (l - l0).norm() < 1e-8 * l0.norm(),
            "L drifted from {l0} to {l}"
        );
        assert!(
            (e - e0).abs() < 1e-8 * e0,
            "energy drifted from {e0} to {e}"
        );
        // The body rates did precess (the test would pass trivially otherwise).
        assert!(
            (vec3(&x, OMEGA) - Vector3::new(0.4, -0.3, 1.2)).norm() > 0.05,
            "{x:?}"
        );
    }

    #[test]
    fn theta_maps_equal_vertical_forces_to_their_sum() {
        let c = chassis(vec![
            ("a1", num(1.7)),
            ("a2", num(1.7)),
            ("b1", num(0.75)),
            ("b2", num(0.75)),
        ]);
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let rot = Rotation3::from_euler_angles(
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-3.0, 3.0),
            );
            let f = rng.uniform(1000.0, 6000.0);
            let mut forces = SVector::<f64, 12>::zeros();
            for i in 0..4 {
                forces[3 * i + 2] = f;
            }
            let wrench = theta(&c.anchors.map(|r| rot * r)).tr_mul(&forces);
            let expected =
                SVector::<f64, 6>::from_column_slice(&[0.0, 0.0, 4.0 * f, 0.0, 0.0, 0.0]);
            assert!((wrench - expected).norm() < 1e-12 * f, "{wrench}");
        }
    }

    #[test]
    fn point_velocities_and_wrenches_are_theta_and_its_transpose() {
        let mut rng = Rng::new(11);
        for _ in 0..20 {
            let points: [Vector3<f64>; 4] = std::array::from_fn(|_| {
                Vector3::new(
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-0.7, 0.1),
                )
            });
            let forces: [Vector3<f64>; 4] = std::array::from_fn(|_| {
                Vector3::new(
                    rng.uniform(-4e3, 4e3),
                    rng.uniform(-4e3, 4e3),
                    rng.uniform(0.0, 8e3),
                )
            });
            let (v, omega) = (
                Vector3::new(
                    rng.uniform(-20.0, 20.0),
                    rng.uniform(-5.0, 5.0),
                    rng.uniform(-1.0, 1.0),
                ),
                Vector3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ),
            );
            let theta = theta(&points);
            let mut twist = SVector::<f64, 6>::zeros();
            twist.fixed_rows_mut::<3>(0).copy_from(&v);
            twist.fixed_rows_mut::<3>(3).copy_from(&omega);
            let velocities = theta * twist;
            let mut stacked = SVector::<f64, 12>::zeros();
            for i in 0..4 {
                let by_theta = velocities.fixed_rows::<3>(3 * i).into_owned();
                assert!((point_velocity(&v, &omega, &points[i]) - by_theta).norm() < 1e-12);
                stacked.fixed_rows_mut::<3>(3 * i).copy_from(&forces[i]);
            }
            let generalized = theta.tr_mul(&stacked);
            let (force, moment) = wrench(&points, &forces);
            assert!((force - generalized.fixed_rows::<3>(0)).norm() < 1e-9);
            assert!((moment - generalized.fixed_rows::<3>(3)).norm() < 1e-9);
        }
    }

    /// A random state and random inputs for the property tests.
    pub(super) fn random_case(rng: &mut Rng) -> ([f64; 12], [f64; 4], [f64; 8]) {
        let mut x = [0.0; 12];
        let ranges = [
            (-50.0, 50.0),
            (-20.0, 20.0),
            (-0.5, 0.5),
            (-20.0, 20.0),
            (-5.0, 5.0),
            (-2.0, 2.0),
            (-0.3, 0.3),
            (-0.3, 0.3),
            (-3.1, 3.1),
            (-1.0, 1.0),
            (-1.0, 1.0),
            (-1.0, 1.0),
        ];
        for (xi, (lo, hi)) in x.iter_mut().zip(ranges) {
            *xi = rng.uniform(lo, hi);
        }
        let f_susp = [0; 4].map(|_| rng.uniform(-2000.0, 8000.0));
        let f_tire = [0; 8].map(|_| rng.uniform(-4000.0, 4000.0));
        (x, f_susp, f_tire)
    }

    #[test]
    fn point_forces_and_the_body_exchange_the_same_power() {
        let block = build(
            &CHASSIS_6DOF,
            vec![("g", num(0.0)), ("b2", num(0.75)), ("h", num(0.55))],
        );
        let c = chassis(vec![("g", num(0.0)), ("b2", num(0.75)), ("h", num(0.55))]);
        let mut rng = Rng::new(42);
        for _ in 0..50 {
            let (x, f_susp, f_tire) = random_case(&mut rng);
            let y = all_outputs(&*block, &x, &f_susp, &f_tire);
            let dx = derivatives(&*block, &[&f_susp, &f_tire], 0.0, &x, &[]).unwrap();
            // Power of the point forces, from the block's point velocities.
            let mut terms = Vec::new();
            for i in 0..4 {
                terms.push(f_susp[i] * y[ANCHOR_VZ][i]);
                terms.push(f_tire[2 * i] * y[CONTACT_VELOCITY][2 * i]);
                terms.push(f_tire[2 * i + 1] * y[CONTACT_VELOCITY][2 * i + 1]);
            }
            let point_power: f64 = terms.iter().sum();
            // Power of the resultant at the CG, from the block's accelerations (g = 0).
            let rot = Rotation3::from_euler_angles(x[EULER], x[EULER + 1], x[EULER + 2]);
            let w = vec3(&x, OMEGA);
            let force = c.mass * vec3(&dx, VEL);
            let moment = rot
                * (c.inertia.component_mul(&vec3(&dx, OMEGA))
                    + w.cross(&c.inertia.component_mul(&w)));
            let body_power = force.dot(&vec3(&x, VEL)) + moment.dot(&(rot * w));
            let scale: f64 = terms.iter().map(|t| t.abs()).sum();
            assert!(
                (point_power - body_power).abs() < 1e-9 * scale,
                "{point_power} vs {body_power}"
            );
        }
    }

    #[test]
    fn point_velocities_and_accelerations_are_derivatives_of_the_points() {
        let block = build(&CHASSIS_6DOF, vec![]);
        let mut rng = Rng::new(3);
        let eps = 1e-5;
        for _ in 0..20 {
            let (x, f_susp, f_tire) = random_case(&mut rng);
            let u: [&[f64]; 2] = [&f_susp, &f_tire];
            let dx = derivatives(&*block, &u, 0.0, &x, &[]).unwrap();
            let moved = |s: f64| -> Vec<f64> {
                x.iter()
                    .zip(&dx)
                    .map(|(xi, di)| xi + s * eps * di)
                    .collect()
            };
            let y = all_outputs(&*block, &x, &f_susp, &f_tire);
            let (ahead, behind) = (
                all_outputs(&*block, &moved(1.0), &f_susp, &f_tire),
                all_outputs(&*block, &moved(-1.0), &f_susp, &f_tire),
            );
            let rate = |port: usize, k: usize| (ahead[port][k] - behind[port][k]) / (2.0 * eps);
            for i in 0..4 {
                assert!(
                    (rate(ANCHOR_Z, i) - y[ANCHOR_VZ][i]).abs() < 1e-6,
                    "anchor {i} vz"
                );
                assert!(
                    (rate(ANCHOR_VZ, i) - y[ANCHOR_AZ][i]).abs() < 1e-5,
                    "anchor {i} az"
                );
                // The contact velocity is in the yaw frame; the position is inertial.
                let yaw = x[EULER + 2];
                let (ux, uy) = (y[CONTACT_VELOCITY][2 * i], y[CONTACT_VELOCITY][2 * i + 1]);
                let (vx, vy) = (
                    ux * yaw.cos() - uy * yaw.sin(),
                    ux * yaw.sin() + uy * yaw.cos(),
                );
                assert!(
                    (rate(CONTACT_POSITION, 2 * i) - vx).abs() < 1e-6,
                    "contact {i} x"
                );
                assert!(
                    (rate(CONTACT_POSITION, 2 * i + 1) - vy).abs() < 1e-6,
                    "contact {i} y"
                );
            }
            for k in 0..3 {
                assert_eq!(y[ACCEL][k], dx[VEL + k]);
            }
            let yaw = x[EULER + 2];
            let lateral = -y[ACCEL][0] * yaw.sin() + y[ACCEL][1] * yaw.cos();
            assert!(
                (y[LATERAL_ACCEL][0] - lateral).abs() < 1e-12,
                "{} vs {lateral}",
                y[LATERAL_ACCEL][0]
            );
        }
    }

    #[test]
    fn corner_loads_hold_the_car_at_rest() {
        let block = build(&CHASSIS_6DOF, vec![]);
        let (m, g, a1, a2) = (1715.0, 9.81, 1.652, 1.885);
        let l = a1 + a2;
        let (front, rear) = (m * g * a2 / (2.0 * l), m * g * a1 / (2.0 * l));
        let f_susp = [front, front, rear, rear];
        let x = initial(&*block).0;
        let dx = derivatives(&*block, &[&f_susp, &ZERO_TIRE], 0.0, &x, &[]).unwrap();
        assert!(dx.iter().all(|d| d.abs() < 1e-12), "{dx:?}");
        let y = all_outputs(&*block, &x, &f_susp, &ZERO_TIRE);
        assert!(
            y[ANCHOR_AZ].iter().all(|a| a.abs() < 1e-12),
            "{:?}",
            y[ANCHOR_AZ]
        );
        assert_eq!(y[ANCHOR_Z], vec![0.0; 4]);
        assert_eq!(
            y[CONTACT_POSITION],
            vec![a1, 0.7, a1, -0.7, -a2, 0.7, -a2, -0.7]
        );
    }

    #[test]
    fn speed_hold_cancels_the_heading_force() {
        let yaw0 = 0.4;
        let f_tire = [-300.0, 500.0, -300.0, 500.0, -200.0, 400.0, -200.0, 400.0];
        let heading_accel = |hold: bool| {
            let block = build(
                &CHASSIS_6DOF,
                vec![
                    ("speed", num(10.0)),
                    ("yaw0", num(yaw0)),
                    ("speed_hold", ParamValue::Bool(hold)),
                ],
            );
            let x = initial(&*block).0;
            let dx = derivatives(&*block, &[&ZERO_SUSP, &f_tire], 0.0, &x, &[]).unwrap();
            (
                dx[VEL] * yaw0.cos() + dx[VEL + 1] * yaw0.sin(),
                -dx[VEL] * yaw0.sin() + dx[VEL + 1] * yaw0.cos(),
            )
        };
        let (coast, coast_lateral) = heading_accel(false);
        let (held, held_lateral) = heading_accel(true);
        assert!((coast + 1000.0 / 1715.0).abs() < 1e-12, "{coast}");
        assert!(held.abs() < 1e-12, "{held}");
        assert!(
            (coast_lateral - 1800.0 / 1715.0).abs() < 1e-12
                && (held_lateral - coast_lateral).abs() < 1e-12
        );
    }

    #[test]
    fn wanted_selects_the_outputs_computed() {
        let block = build(&CHASSIS_6DOF, vec![("speed", num(5.0))]);
        let spec = block.spec();
        for o in 0..spec.outputs.len() {
            assert_eq!(
                spec.feedthrough.output_has_feedthrough(o, 2),
                o >= N_STATE_ONLY,
                "{}",
                spec.outputs[o].name
            );
        }
        let x = initial(&*block).0;
        let u: [&[f64]; 2] = [&ZERO_SUSP, &ZERO_TIRE];
        let state_only = outputs_at(&*block, &u, (0.0, 0.0), &x, &[], Wanted::StateOnly).unwrap();
        let input_dependent =
            outputs_at(&*block, &u, (0.0, 0.0), &x, &[], Wanted::InputDependent).unwrap();
        for o in 0..spec.outputs.len() {
            let (written, skipped) = if o < N_STATE_ONLY {
                (&state_only, &input_dependent)
            } else {
                (&input_dependent, &state_only)
            };
            assert!(
                written[o].iter().all(|v| v.is_finite()),
                "{}",
                spec.outputs[o].name
            );
            assert!(
                skipped[o].iter().all(|v| v.is_nan()),
                "{}",
                spec.outputs[o].name
            );
        }
        assert_eq!(state_only[SPEED][0], 5.0);
    }

    #[test]
    fn gimbal_lock_faults_and_bad_parameters_are_refused() {
        let block = build(&CHASSIS_6DOF, vec![]);
        let mut x = initial(&*block).0;
        x[EULER + 1] = std::f64::consts::FRAC_PI_2;
        let fault = derivatives(&*block, &[&ZERO_SUSP, &ZERO_TIRE], 0.0, &x, &[]).unwrap_err();
        assert!(fault.message.contains("gimbal"), "{}", fault.message);
        for (name, value) in [
            ("mass", -1.0),
            ("iz", 0.0),
            ("a2", -1.885),
            ("pitch0", std::f64::consts::FRAC_PI_2),
        ] {
            assert_eq!(
                build_error(&CHASSIS_6DOF, vec![(name, num(value))])
                    .param
                    .as_deref(),
                Some(name)
            );
        }
    }
}
