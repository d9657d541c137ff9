//! The paper's 10-DOF double lane change (`diagrams/dlc.yaml`) written by hand as one Rust ODE
//! function and one RK4 loop, without the block engine: the yardstick the engine is measured
//! against (`examples/fused_dlc.rs`, `tests/fused.rs`, `benches/lane_change.rs`).
//!
//! It has the diagram's equations (docs: MODEL.md and each block's catalogue entry), parameters
//! (the defaults of `dlc.yaml` and the YAML library it uses, with the same derived values) and
//! solver semantics:
//!
//! - classic RK4 with the engine's stage times `t`, `t + h/2`, `t + h/2`, `t + h` and time
//!   computed as `n·h`, never accumulated;
//! - the steering source's left-limit rule: the lobe is chosen from the step's start time and
//!   evaluated at the stage time (`src/blocks/vehicle/steering.rs`);
//! - the MR controllers' `memory` block (`src/blocks/discrete.rs`): at each major time `t_n` the
//!   anchor accelerations are evaluated with the controllers' previous input, then latched; the
//!   four stages of the step from `t_n` read the latched value;
//! - the damper's current clipped to `[0, i_max]`, the anti-roll bars, Ackermann steering, the
//!   static spring deflection as the root of Eq. 11 at each corner load, and no traction (the
//!   car coasts).
//!
//! Crate functions it calls, each the single source of truth of its formula:
//! [`Pacejka89::lateral_force`] (the tire formula with Table 3), [`horner`] (Eq. 11's
//! polynomial) and [`polyroot`] (its static root, as the diagram's `polyroot(...)` parameter).
//! Everything else (rigid-body kinematics, the fuzzy controller, the MR damper, the tire spring,
//! the steering) is re-derived here from MODEL.md; nothing goes through the `Block` trait.
//!
//! The state has the engine's layout: chassis position, velocity, Euler angles, body rates (12),
//! then height and vertical velocity of the wheels FL, FR, RL, RR (8).

use std::f64::consts::PI;

use blocksim::blocks::vehicle::tire::Pacejka89;
use blocksim::expr::{horner, polyroot};
use nalgebra::{Matrix3, Vector3};

/// Number of continuous states.
pub const N_STATES: usize = 20;

/// Solver step (s) [P].
pub const DT: f64 = 0.01;

/// Gravitational acceleration (m/s²).
const G: f64 = 9.81;
/// Chassis mass (kg) and principal moments of inertia (kg·m²) [P].
const MASS: f64 = 1715.0;
const INERTIA: [f64; 3] = [638.0, 3865.0, 4035.0];
/// CG to the front and rear axles, to the left and right wheels, CG height (m) [P].
const A1: f64 = 1.652;
const A2: f64 = 1.885;
const B1: f64 = 0.7;
const B2: f64 = 0.7;
const H: f64 = 0.6;
/// Unsprung masses (kg) [P].
const WHEEL_MASS: [f64; 4] = [60.0, 60.0, 75.0, 75.0];
/// Anti-roll bar rate per axle (N/m) [A].
const K_ARB: f64 = 20_000.0;
/// Tire: stiffness up to and past `D_BREAK` (N/m), break deflection (m) [A].
const KP: f64 = 200_000.0;
const KA: f64 = 3.0e7;
const D_BREAK: f64 = 0.1;
/// Eq. 11, kN from m, highest power first [P]; polynomial range, linear outside (m) [A].
const SPRING: [f64; 7] = [36e5, -9e5, -60207.3, 46138.0, -5171.9, 219.3, 0.6695];
const SPRING_RANGE: (f64, f64) = (-0.10, 0.25);
/// Passive damper (N·s/m) [P].
const C_PASSIVE: f64 = 3200.0;
/// MR damper (Kwok's tanh model with k = δ = f0 = 0) and its current limit [P].
const MR_C: (f64, f64) = (3200.0, 1929.0);
const MR_ALPHA: (f64, f64, f64) = (32.0, 918.0, -244.0);
const MR_BETA: f64 = 100.0;
const I_MAX: f64 = 1.0;
/// Fuzzy controller: input gains X1 (relative velocity), X2 (anchor velocity), X3 (anchor
/// acceleration) and the output gain (A) [P].
const FIS_GAINS: [f64; 3] = [2.0, 2.0, 1.0 / 7.0];
const K_I: f64 = 1.8;
/// Table 2 as RULE[X1][X2][X3], MFs in the order N, Z, P; singletons I1…I5 [P].
const RULES: [[[f64; 3]; 3]; 3] = {
    const I1: f64 = 0.0;
    const I2: f64 = 0.25;
    const I3: f64 = 0.5;
    const I4: f64 = 0.75;
    const I5: f64 = 1.0;
    [
        [[I5, I4, I3], [I1, I1, I1], [I1, I1, I2]],
        [[I4, I1, I1], [I1, I1, I1], [I1, I1, I4]],
        [[I2, I1, I1], [I1, I1, I1], [I3, I4, I5]],
    ]
};
/// Pacejka '89, Table 3 [P].
const PACEJKA: [f64; 14] = [
    1.3,
    2.117302,
    1107.127089,
    1815.614546,
    9.049286,
    0.0,
    0.379372,
    -4.060309,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
];

/// The suspension at all four corners (the diagram's `suspension` variant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Suspension {
    /// Linear dampers.
    Passive,
    /// MR dampers under the paper's fuzzy controller.
    Mr,
}

/// The steering schedule: four raised-cosine lobes (MODEL.md §5), as `dlc.yaml` derives it
/// from the speed.
#[derive(Debug, Clone, PartialEq)]
struct Steering {
    /// Breakpoints t0 … t4 and the end of the last lobe (s).
    breakpoints: [f64; 6],
    /// Amplitudes of the two lane changes (rad).
    amplitude: [f64; 2],
    /// Lobe duration (s), the same for both lane changes.
    period: f64,
}

impl Steering {
    /// δ (rad) at stage time `t` on the piece that holds the step start `t_step`.
    fn delta(&self, t_step: f64, t: f64) -> f64 {
        let [t0, t1, _, t3, t4, _] = self.breakpoints;
        let lobe = |start: f64| 0.5 * (1.0 - (2.0 * PI * (t - start) / self.period).cos());
        // a breakpoint within 1e-9 relative counts as reached, as in the engine
        let reached = |b: f64| t_step >= b - 1e-9 * b.abs().max(1.0);
        match self.breakpoints.iter().filter(|&&b| reached(b)).count() {
            1 => self.amplitude[0] * lobe(t0),
            2 => -self.amplitude[0] * lobe(t1),
            4 => -self.amplitude[1] * lobe(t3),
            5 => self.amplitude[1] * lobe(t4),
            _ => 0.0,
        }
    }
}

/// One corner's constants.
#[derive(Debug, Clone, PartialEq)]
struct Corner {
    /// Suspension anchor and tire contact point in the body frame (m).
    anchor: Vector3<f64>,
    contact: Vector3<f64>,
    /// Static tire deflection (m) and static spring compression (m).
    d0: f64,
    x_static: f64,
}

/// The model at one speed, with one suspension.
#[derive(Debug, Clone)]
pub struct FusedDlc {
    suspension: Suspension,
    /// Initial speed (m/s).
    v0: f64,
    /// End time (s).
    t_end: f64,
    /// Steps to reach it.
    steps: u64,
    steering: Steering,
    /// Ackermann's track/(2 wheelbase).
    ackermann: f64,
    corners: [Corner; 4],
    tire: Pacejka89,
    /// Eq. 11's tangents at the ends of its range: (value, slope), unscaled.
    tangents: [(f64, f64); 2],
}

/// The state of a run: the continuous states and the controllers' memory.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Chassis (12) and wheels (8), in the engine's order.
    pub x: [f64; N_STATES],
    /// Anchor vertical accelerations latched at the last major time (m/s², FL, FR, RL, RR).
    pub memory: [f64; 4],
}

/// What depends on the time and the state alone: kinematics, steering, tires and springs.
struct Frame {
    rot: Matrix3<f64>,
    /// sin ψ, cos ψ.
    yaw: (f64, f64),
    /// Body rates and inertial angular velocity.
    omega_b: Vector3<f64>,
    omega: Vector3<f64>,
    /// Anchors and contact points, inertial offsets from the CG.
    anchors: [Vector3<f64>; 4],
    contacts: [Vector3<f64>; 4],
    anchor_vz: [f64; 4],
    /// Spring compression and force, compression rate.
    compression: [f64; 4],
    spring_force: [f64; 4],
    rate: [f64; 4],
    /// Tire vertical force and (F_x, F_y) in the yaw frame.
    fz: [f64; 4],
    tire: [(f64, f64); 4],
}

/// Suspension forces and the accelerations they cause with the tire forces.
struct Forces {
    f_susp: [f64; 4],
    v_dot: Vector3<f64>,
    omega_b_dot: Vector3<f64>,
    /// Inertial angular acceleration R ω̇_b.
    alpha: Vector3<f64>,
}

/// Membership of `x` in the triangle (a, b, c), as the `fuzzy_sugeno` block computes it.
fn tri(x: f64, a: f64, b: f64, c: f64) -> f64 {
    if x < a || x > c {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x <= b {
        1.0
    } else {
        (c - x) / (c - b)
    }
}

/// The paper's fuzzy controller: the current command (A) for the raw inputs X1, X2, X3.
fn fuzzy_current(inputs: [f64; 3]) -> f64 {
    let mu = std::array::from_fn::<[f64; 3], 3, _>(|k| {
        let x = (FIS_GAINS[k] * inputs[k]).clamp(-1.0, 1.0);
        [
            tri(x, -2.0, -1.0, 0.0),
            tri(x, -1.0, 0.0, 1.0),
            tri(x, 0.0, 1.0, 2.0),
        ]
    });
    let (mut sum_w, mut sum_wz) = (0.0, 0.0);
    for (i, plane) in RULES.iter().enumerate() {
        for (j, row) in plane.iter().enumerate() {
            for (k, z) in row.iter().enumerate() {
                let w = mu[0][i] * mu[1][j] * mu[2][k];
                sum_w += w;
                sum_wz += w * z;
            }
        }
    }
    let u = if sum_w == 0.0 { 0.0 } else { sum_wz / sum_w };
    K_I * u
}

impl FusedDlc {
    /// The model at `speed_kmh` with `suspension`, every other number as in `dlc.yaml`.
    pub fn new(speed_kmh: f64, suspension: Suspension) -> Self {
        let v0 = speed_kmh / 3.6;
        let wheelbase = A1 + A2;
        let track = B1 + B2;
        // The steering rule of dlc.yaml (docs/model.md §5).
        let (t0, lane_change_length, lane_offset, vehicle_width) = (6.0, 34.29, 3.5, 1.9);
        let exit_offset = lane_offset - 0.1 * vehicle_width;
        let dwell = ((82.5 - 30.0) - lane_change_length) / v0;
        let period = lane_change_length / (2.0 * v0);
        let amplitude =
            [lane_offset, exit_offset].map(|o| 8.0 * o * wheelbase / lane_change_length.powi(2));
        let t1 = t0 + period;
        let t2 = t1 + period;
        let t3 = t2 + dwell;
        let t4 = t3 + period;
        let entry_x = v0 * t0 - (30.0 - lane_change_length / 2.0);
        let t_track_end = (entry_x + 125.0 + A2 + 0.9) / v0;
        let t_end = f64::max(t0 + 4.0 * period + dwell, t_track_end) + 4.0;
        let load_front = MASS * G * A2 / (2.0 * wheelbase);
        let load_rear = MASS * G * A1 / (2.0 * wheelbase);
        let positions = [(A1, B1), (A1, -B2), (-A2, B1), (-A2, -B2)];
        let corners = std::array::from_fn(|i| {
            let (x, y) = positions[i];
            let load = if i < 2 { load_front } else { load_rear };
            Corner {
                anchor: Vector3::new(x, y, 0.0),
                contact: Vector3::new(x, y, -H),
                d0: (load + WHEEL_MASS[i] * G) / KP,
                x_static: polyroot(load / 1000.0, 0.0, 0.15, &SPRING),
            }
        });
        let spring_slope: [f64; 6] = std::array::from_fn(|i| SPRING[i] * (6 - i) as f64);
        let tangent = |x: f64| (horner(&SPRING, x), horner(&spring_slope, x));
        Self {
            suspension,
            v0,
            t_end,
            steps: Self::steps(t_end),
            steering: Steering {
                breakpoints: [t0, t1, t2, t3, t4, t4 + period],
                amplitude,
                period,
            },
            ackermann: track / (2.0 * wheelbase),
            corners,
            tire: Pacejka89::new(PACEJKA).expect("Table 3 has a0 ≠ 0"),
            tangents: [tangent(SPRING_RANGE.0), tangent(SPRING_RANGE.1)],
        }
    }

    /// The diagram's end time (s): the end of the track or of the steering, plus 4 s.
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// Steps of `DT` to reach `t_end` (rounded as the engine rounds).
    pub fn steps(t_end: f64) -> u64 {
        let ratio = t_end / DT;
        let nearest = ratio.round();
        if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
            nearest as u64
        } else {
            ratio.ceil() as u64
        }
    }

    /// Static equilibrium at the initial speed along +x, the controllers' memory at zero.
    pub fn initial_state(&self) -> State {
        let mut x = [0.0; N_STATES];
        x[3] = self.v0;
        State {
            x,
            memory: [0.0; 4],
        }
    }

    /// Eq. 11's spring force (N) at compression `x` (m), tangent beyond its range.
    fn spring(&self, x: f64) -> f64 {
        let (lo, hi) = SPRING_RANGE;
        let p = if x < lo {
            self.tangents[0].0 + self.tangents[0].1 * (x - lo)
        } else if x > hi {
            self.tangents[1].0 + self.tangents[1].1 * (x - hi)
        } else {
            horner(&SPRING, x)
        };
        1000.0 * p
    }

    /// The trilinear tire's vertical force (N) at deflection `d` (m).
    fn tire_vertical(d: f64) -> f64 {
        if d <= 0.0 {
            0.0
        } else if d <= D_BREAK {
            KP * d
        } else {
            KP * D_BREAK + KA * (d - D_BREAK)
        }
    }

    /// Kinematics, steering, tire forces and springs at stage time `t` of the step from
    /// `t_step`.
    fn frame(&self, t: f64, t_step: f64, x: &[f64; N_STATES]) -> Frame {
        let (sr, cr) = x[6].sin_cos();
        let (sp, cp) = x[7].sin_cos();
        let (sy, cy) = x[8].sin_cos();
        // R = Rz(ψ) Ry(θ) Rx(φ), body to inertial.
        let rot = Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        let v = Vector3::new(x[3], x[4], x[5]);
        let omega_b = Vector3::new(x[9], x[10], x[11]);
        let omega = rot * omega_b;
        let delta = self.steering.delta(t_step, t);
        let tan = delta.tan();
        let steer = [
            (tan / (1.0 - self.ackermann * tan)).atan(),
            (tan / (1.0 + self.ackermann * tan)).atan(),
            0.0,
            0.0,
        ];
        let anchors = self.corners.each_ref().map(|c| rot * c.anchor);
        let contacts = self.corners.each_ref().map(|c| rot * c.contact);
        let mut frame = Frame {
            rot,
            yaw: (sy, cy),
            omega_b,
            omega,
            anchors,
            contacts,
            anchor_vz: [0.0; 4],
            compression: [0.0; 4],
            spring_force: [0.0; 4],
            rate: [0.0; 4],
            fz: [0.0; 4],
            tire: [(0.0, 0.0); 4],
        };
        for (i, corner) in self.corners.iter().enumerate() {
            let (z, vz) = (x[12 + 2 * i], x[13 + 2 * i]);
            let anchor_z = x[2] + anchors[i].z;
            let anchor_vz = (v + omega.cross(&anchors[i])).z;
            // Contact-point velocity in the yaw frame, its slip angle and the tire forces.
            let vc = v + omega.cross(&contacts[i]);
            let (ux, uy) = (cy * vc.x + sy * vc.y, -sy * vc.x + cy * vc.y);
            let fz = Self::tire_vertical(corner.d0 - z);
            let alpha = uy.atan2(ux) - steer[i];
            let fy = -self.tire.lateral_force(alpha, fz, 0.0);
            let (sd, cd) = (steer[i].sin(), steer[i].cos());
            let compression = z - anchor_z + corner.x_static;
            frame.anchor_vz[i] = anchor_vz;
            frame.compression[i] = compression;
            frame.spring_force[i] = self.spring(compression);
            frame.rate[i] = vz - anchor_vz;
            frame.fz[i] = fz;
            frame.tire[i] = (-sd * fy, cd * fy);
        }
        frame
    }

    /// The suspension forces with the controllers reading `memory`, and the chassis
    /// accelerations they cause together with the tire forces and gravity.
    fn forces(&self, frame: &Frame, x: &[f64; N_STATES], memory: &[f64; 4]) -> Forces {
        let mut f_susp = [0.0; 4];
        for (i, f) in f_susp.iter_mut().enumerate() {
            let v = frame.rate[i];
            let damper = match self.suspension {
                Suspension::Passive => C_PASSIVE * v,
                Suspension::Mr => {
                    let anchor_vz = frame.anchor_vz[i];
                    let wheel_vz = x[13 + 2 * i];
                    let command = fuzzy_current([anchor_vz - wheel_vz, anchor_vz, memory[i]]);
                    let current = command.clamp(0.0, I_MAX);
                    let c = MR_C.1 * current + MR_C.0;
                    let alpha = (MR_ALPHA.2 * current + MR_ALPHA.1) * current + MR_ALPHA.0;
                    c * v + alpha * (MR_BETA * v).tanh()
                }
            };
            *f = frame.spring_force[i] + damper;
        }
        // Anti-roll bars, front (corners 0, 1) and rear (2, 3).
        for axle in [0, 2] {
            let bar = K_ARB * (frame.compression[axle] - frame.compression[axle + 1]);
            f_susp[axle] += bar;
            f_susp[axle + 1] -= bar;
        }
        let (sy, cy) = frame.yaw;
        let mut force = Vector3::new(0.0, 0.0, -MASS * G);
        let mut moment = Vector3::zeros();
        for (i, &f) in f_susp.iter().enumerate() {
            let suspension = Vector3::new(0.0, 0.0, f);
            let (fx, fy) = frame.tire[i];
            let tire = Vector3::new(cy * fx - sy * fy, sy * fx + cy * fy, 0.0);
            force += suspension + tire;
            moment += frame.anchors[i].cross(&suspension) + frame.contacts[i].cross(&tire);
        }
        let inertia = Vector3::from(INERTIA);
        let w = frame.omega_b;
        let spin = w.cross(&inertia.component_mul(&w));
        let omega_b_dot = (frame.rot.tr_mul(&moment) - spin).component_div(&inertia);
        Forces {
            f_susp,
            v_dot: force / MASS,
            omega_b_dot,
            alpha: frame.rot * omega_b_dot,
        }
    }

    /// Vertical acceleration of each anchor (m/s²): what the controllers' memory latches.
    fn anchor_accelerations(frame: &Frame, forces: &Forces) -> [f64; 4] {
        let w = frame.omega;
        frame
            .anchors
            .map(|a| (forces.v_dot + forces.alpha.cross(&a) + w.cross(&w.cross(&a))).z)
    }

    /// dx/dt from the frame and the forces.
    fn derivatives(frame: &Frame, forces: &Forces, x: &[f64; N_STATES]) -> [f64; N_STATES] {
        let mut dx = [0.0; N_STATES];
        dx[..3].copy_from_slice(&x[3..6]);
        dx[3..6].copy_from_slice(forces.v_dot.as_slice());
        let (roll, pitch) = (x[6], x[7]);
        let (s, c) = roll.sin_cos();
        let w = frame.omega_b;
        let yaw_like = w.y * s + w.z * c;
        dx[6] = w.x + yaw_like * pitch.tan();
        dx[7] = w.y * c - w.z * s;
        dx[8] = yaw_like / pitch.cos();
        dx[9..12].copy_from_slice(forces.omega_b_dot.as_slice());
        for i in 0..4 {
            dx[12 + 2 * i] = x[13 + 2 * i];
            dx[13 + 2 * i] = (frame.fz[i] - forces.f_susp[i]) / WHEEL_MASS[i] - G;
        }
        dx
    }

    /// dx/dt at stage time `t` of the step from `t_step`.
    fn rhs(&self, t: f64, t_step: f64, x: &[f64; N_STATES], memory: &[f64; 4]) -> [f64; N_STATES] {
        let frame = self.frame(t, t_step, x);
        let forces = self.forces(&frame, x, memory);
        Self::derivatives(&frame, &forces, x)
    }

    /// One RK4 step from `t_n = n·DT`.
    /// The last step is shorter when `t_end` is not a whole number of steps, so that the run ends
    /// exactly on it (as the engine does).
    pub fn step(&self, n: u64, state: &mut State) {
        let t = n as f64 * DT;
        let h = if n + 1 == self.steps && self.t_end < (n + 1) as f64 * DT {
            self.t_end - t
        } else {
            DT
        };
        let x = &state.x;
        let frame = self.frame(t, t, x);
        let k1 = match self.suspension {
            Suspension::Passive => {
                Self::derivatives(&frame, &self.forces(&frame, x, &state.memory), x)
            }
            Suspension::Mr => {
                // The major time: the memory latches the anchor accelerations evaluated with
                // its previous value; the stages then read the latched value.
                let before = self.forces(&frame, x, &state.memory);
                state.memory = Self::anchor_accelerations(&frame, &before);
                Self::derivatives(&frame, &self.forces(&frame, x, &state.memory), x)
            }
        };
        let memory = &state.memory;
        let x = &state.x;
        let axpy = |k: &[f64; N_STATES], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
        let k2 = self.rhs(t + 0.5 * h, t, &axpy(&k1, 0.5 * h), memory);
        let k3 = self.rhs(t + 0.5 * h, t, &axpy(&k2, 0.5 * h), memory);
        let k4 = self.rhs(t + h, t, &axpy(&k3, h), memory);
        for i in 0..N_STATES {
            state.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}
