//! The chassis's arithmetic as an accelerated model compiles it ([`Block::emit`] and
//! [`Block::emit_derivatives`]): the operations of the Rust code in the parent module, in the
//! order nalgebra performs them, so that the two agree bit for bit (the registry's contract
//! test and the tests below check it at many states).
//!
//! [`Block::emit`]: crate::blocks::Block::emit
//! [`Block::emit_derivatives`]: crate::blocks::Block::emit_derivatives

use super::{Chassis, EULER, F_TIRE_AT, OMEGA, POS, VEL};
use crate::blocks::emit::{Binary, Emitter, Num, Unary};

/// A 3-vector of emitted numbers.
type V3 = [Num; 3];

/// A 3×3 matrix of emitted numbers, by rows.
type M3 = [[Num; 3]; 3];

/// nalgebra's operations on 3-vectors and 3×3 matrices, each with nalgebra's order of
/// operations (`(a₀b₀ + a₁b₁) + a₂b₂` for a dot product and a matrix's row, and so on).
struct Algebra<'e> {
    e: &'e mut dyn Emitter,
    zero: Num,
}

impl<'e> Algebra<'e> {
    fn new(e: &'e mut dyn Emitter) -> Self {
        let zero = e.constant(0.0);
        Self { e, zero }
    }

    fn constants(&mut self, v: [f64; 3]) -> V3 {
        v.map(|c| self.e.constant(c))
    }

    fn each(&mut self, a: V3, b: V3, op: Binary) -> V3 {
        [0, 1, 2].map(|i| self.e.binary(op, a[i], b[i]))
    }

    fn add(&mut self, a: V3, b: V3) -> V3 {
        self.each(a, b, Binary::Add)
    }

    fn sub(&mut self, a: V3, b: V3) -> V3 {
        self.each(a, b, Binary::Sub)
    }

    /// Each element times `s` (`v * s`).
    fn scale(&mut self, a: V3, s: Num) -> V3 {
        a.map(|x| self.e.mul(x, s))
    }

    /// Each element over `s` (`v / s`).
    fn over(&mut self, a: V3, s: Num) -> V3 {
        a.map(|x| self.e.div(x, s))
    }

    fn dot(&mut self, a: V3, b: V3) -> Num {
        let p = self.each(a, b, Binary::Mul);
        let s = self.e.add(p[0], p[1]);
        self.e.add(s, p[2])
    }

    fn cross(&mut self, a: V3, b: V3) -> V3 {
        let e = &mut *self.e;
        let mut term = |i: usize, j: usize| {
            let l = e.mul(a[i], b[j]);
            let r = e.mul(a[j], b[i]);
            e.sub(l, r)
        };
        [term(1, 2), term(2, 0), term(0, 1)]
    }

    /// `m v`, as nalgebra's gemv: column after column.
    fn mat_vec(&mut self, m: &M3, v: V3) -> V3 {
        m.map(|row| self.dot(row, v))
    }

    /// `mᵀ v`, as nalgebra's `tr_mul`: a dot product per column.
    fn tr_mat_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|j| self.dot([m[0][j], m[1][j], m[2][j]], v))
    }

    /// `v + ω × a`.
    fn point_velocity(&mut self, v: V3, omega: V3, a: V3) -> V3 {
        let spin = self.cross(omega, a);
        self.add(v, spin)
    }

    /// `(Σ F_i, Σ a_i × F_i)`, summed from zero as the parent's `wrench`.
    fn wrench(&mut self, a: &[V3; 4], f: &[V3; 4]) -> (V3, V3) {
        let zeros = [self.zero; 3];
        a.iter()
            .zip(f)
            .fold((zeros, zeros), |(force, moment), (a, f)| {
                let force = self.add(force, *f);
                let arm = self.cross(*a, *f);
                (force, self.add(moment, arm))
            })
    }
}

/// The emitted counterpart of the parent's `Kinematics`.
struct Kinematics {
    rot: M3,
    yaw: M3,
    velocity: V3,
    omega_b: V3,
    omega: V3,
    anchors: [V3; 4],
    contacts: [V3; 4],
}

/// The emitted counterpart of the parent's `Accelerations`.
struct Accelerations {
    v_dot: V3,
    omega_b_dot: V3,
    alpha: V3,
}

/// `a₀a₁ op b₀b₁`.
fn products(e: &mut dyn Emitter, a: (Num, Num), op: Binary, b: (Num, Num)) -> Num {
    let l = e.mul(a.0, a.1);
    let r = e.mul(b.0, b.1);
    e.binary(op, l, r)
}

fn vec3(x: &[Num], at: usize) -> V3 {
    [x[at], x[at + 1], x[at + 2]]
}

impl Chassis {
    fn emit_kinematics(&self, g: &mut Algebra, x: &[Num]) -> Kinematics {
        let e = &mut *g.e;
        let [(sr, cr), (sp, cp), (sy, cy)] = [0, 1, 2].map(|i| {
            let angle = x[EULER + i];
            (e.unary(Unary::Sin, angle), e.unary(Unary::Cos, angle))
        });
        // Rotation3::from_euler_angles
        let cy_sp = e.mul(cy, sp);
        let sy_sp = e.mul(sy, sp);
        let rot = [
            [
                e.mul(cy, cp),
                products(e, (cy_sp, sr), Binary::Sub, (sy, cr)),
                products(e, (cy_sp, cr), Binary::Add, (sy, sr)),
            ],
            [
                e.mul(sy, cp),
                products(e, (sy_sp, sr), Binary::Add, (cy, cr)),
                products(e, (sy_sp, cr), Binary::Sub, (cy, sr)),
            ],
            [e.unary(Unary::Neg, sp), e.mul(cp, sr), e.mul(cp, cr)],
        ];
        // Rotation3::from_axis_angle(z, ψ): with the axis (0, 0, 1) its terms reduce exactly to
        // these (0·(1 − cos ψ) is +0, +0 ± 0·sin ψ is +0, 1 + 0·cos ψ is 1, 0 + cos ψ is cos ψ),
        // and ψ = 0, where nalgebra takes the identity, gives the identity too.
        let zero = g.zero;
        let one = e.constant(1.0);
        let yaw = [
            [cy, e.sub(zero, sy), zero],
            [e.add(zero, sy), cy, zero],
            [zero, zero, one],
        ];
        let omega_b = vec3(x, OMEGA);
        let omega = g.mat_vec(&rot, omega_b);
        let anchors = self.anchors.map(|r| {
            let r = g.constants(r.into());
            g.mat_vec(&rot, r)
        });
        let contacts = self.contacts.map(|r| {
            let r = g.constants(r.into());
            g.mat_vec(&rot, r)
        });
        Kinematics {
            rot,
            yaw,
            velocity: vec3(x, VEL),
            omega_b,
            omega,
            anchors,
            contacts,
        }
    }

    fn emit_accelerations(&self, g: &mut Algebra, k: &Kinematics, u: &[Num]) -> Accelerations {
        let zero = g.zero;
        let anchor_forces = std::array::from_fn(|i| [zero, zero, u[i]]);
        let contact_forces = std::array::from_fn(|i| {
            let at = F_TIRE_AT + 2 * i;
            g.mat_vec(&k.yaw, [u[at], u[at + 1], zero])
        });
        let (suspension, suspension_moment) = g.wrench(&k.anchors, &anchor_forces);
        let (tires, tire_moment) = g.wrench(&k.contacts, &contact_forces);
        let mut force = g.add(suspension, tires);
        let moment = g.add(suspension_moment, tire_moment);
        if self.speed_hold {
            let x_axis = g.constants([1.0, 0.0, 0.0]);
            let heading = g.mat_vec(&k.yaw, x_axis);
            let along = g.dot(heading, force);
            let held = g.scale(heading, along);
            force = g.sub(force, held);
        }
        let weight = g.e.constant(self.mass * self.g);
        force[2] = g.e.sub(force[2], weight);
        let inertia = g.constants(self.inertia.into());
        let momentum = g.each(inertia, k.omega_b, Binary::Mul);
        let spin = g.cross(k.omega_b, momentum);
        let body_moment = g.tr_mat_vec(&k.rot, moment);
        let net = g.sub(body_moment, spin);
        let omega_b_dot = g.each(net, inertia, Binary::Div);
        let mass = g.e.constant(self.mass);
        Accelerations {
            v_dot: g.over(force, mass),
            omega_b_dot,
            alpha: g.mat_vec(&k.rot, omega_b_dot),
        }
    }

    /// [`Block::emit`](crate::blocks::Block::emit): every output port, the state-only ones
    /// from the states alone.
    pub(super) fn emit_outputs(&self, e: &mut dyn Emitter, x: &[Num], u: &[Num]) -> Vec<Num> {
        let mut g = Algebra::new(e);
        let k = self.emit_kinematics(&mut g, x);
        let mut y: Vec<Num> = x.to_vec(); // position, velocity, euler, omega
        y.extend((0..4).map(|i| g.e.add(x[POS + 2], k.anchors[i][2])));
        y.extend((0..4).map(|i| g.point_velocity(k.velocity, k.omega, k.anchors[i])[2]));
        for i in 0..4 {
            let v = g.point_velocity(k.velocity, k.omega, k.contacts[i]);
            let local = g.tr_mat_vec(&k.yaw, v);
            y.extend(&local[..2]);
        }
        for i in 0..4 {
            let at = [
                g.e.add(x[POS], k.contacts[i][0]),
                g.e.add(x[POS + 1], k.contacts[i][1]),
            ];
            y.extend(at);
        }
        y.push(g.e.binary(Binary::Hypot, x[VEL], x[VEL + 1]));
        let a = self.emit_accelerations(&mut g, &k, u);
        for r in &k.anchors {
            let turn = g.cross(a.alpha, *r);
            let inner = g.cross(k.omega, *r);
            let centripetal = g.cross(k.omega, inner);
            let acc = g.add(a.v_dot, turn);
            y.push(g.add(acc, centripetal)[2]);
        }
        // Σ F_yi, summed as Rust sums floats (from −0, so the first term is exact)
        let lateral = (1..4).fold(u[F_TIRE_AT + 1], |s, i| {
            g.e.add(s, u[F_TIRE_AT + 2 * i + 1])
        });
        let mass = g.e.constant(self.mass);
        y.push(g.e.div(lateral, mass));
        y.extend(a.v_dot);
        y
    }

    /// [`Block::emit_derivatives`](crate::blocks::Block::emit_derivatives); the Euler rates
    /// are NaN at gimbal lock, so that the run stops and the block's fault is told.
    pub(super) fn emit_state_derivatives(
        &self,
        e: &mut dyn Emitter,
        x: &[Num],
        u: &[Num],
    ) -> Vec<Num> {
        let mut g = Algebra::new(e);
        let k = self.emit_kinematics(&mut g, x);
        let a = self.emit_accelerations(&mut g, &k, u);
        let e = &mut *g.e;
        let (roll, pitch) = (x[EULER], x[EULER + 1]);
        let cos_pitch = e.unary(Unary::Cos, pitch);
        let size = e.unary(Unary::Abs, cos_pitch);
        let least = e.constant(super::GIMBAL_LOCK_COS);
        let locked = e.binary(Binary::Lt, size, least);
        let nan = e.constant(f64::NAN);
        let (s, c) = (e.unary(Unary::Sin, roll), e.unary(Unary::Cos, roll));
        let [p, q, r] = k.omega_b;
        let qs = e.mul(q, s);
        let rc = e.mul(r, c);
        let yaw_like = e.add(qs, rc);
        let tan_pitch = e.unary(Unary::Tan, pitch);
        let roll_rate = {
            let t = e.mul(yaw_like, tan_pitch);
            e.add(p, t)
        };
        let pitch_rate = {
            let qc = e.mul(q, c);
            let rs = e.mul(r, s);
            e.sub(qc, rs)
        };
        let yaw_rate = e.div(yaw_like, cos_pitch);
        let rates = [roll_rate, pitch_rate, yaw_rate].map(|v| e.select(locked, nan, v));
        let mut dx = vec3(x, VEL).to_vec();
        dx.extend(a.v_dot);
        dx.extend(rates);
        dx.extend(a.omega_b_dot);
        dx
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{all_outputs, chassis, random_case};
    use super::{EULER, OMEGA};
    use crate::blocks::Block;
    use crate::blocks::ParamValue;
    use crate::blocks::emit::Evaluate;
    use crate::blocks::testing::{Rng, derivatives};

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The block's emitted outputs and derivatives at state `x` under the given forces.
    fn emitted(c: &dyn Block, x: &[f64], f_susp: &[f64], f_tire: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let values = [x, f_susp, f_tire].concat();
        let (mut e, handles) = Evaluate::new(0.0, 0.0, &values);
        let (xh, uh) = handles.split_at(x.len());
        let y = c.emit(&mut e, xh, uh).unwrap();
        let dx = c.emit_derivatives(&mut e, xh, uh).unwrap();
        let value = |n: &[_]| n.iter().map(|&n| e.value(n)).collect();
        (value(&y), value(&dx))
    }

    /// The emitted outputs and derivatives at many random states and forces, with and without
    /// the speed hold, equal the block's to the bit, signed zeros included.
    #[test]
    fn emitted_arithmetic_is_the_blocks_to_the_bit() {
        let mut rng = Rng::new(17);
        for hold in [false, true] {
            let c = chassis(vec![("speed_hold", ParamValue::Bool(hold))]);
            for case in 0..200 {
                let (mut x, mut f_susp, mut f_tire) = random_case(&mut rng);
                if case % 4 == 0 {
                    // zeros of both signs, where a reordered or shortened sum would show
                    x[EULER + 2] = [0.0, -0.0][case % 8 / 4];
                    x[OMEGA] = -0.0;
                    f_tire.iter_mut().step_by(3).for_each(|f| *f = -0.0);
                    f_susp[1] = -0.0;
                }
                let expected_y = all_outputs(&c, &x, &f_susp, &f_tire).concat();
                let expected_dx = derivatives(&c, &[&f_susp, &f_tire], 0.0, &x, &[]).unwrap();
                let (y, dx) = emitted(&c, &x, &f_susp, &f_tire);
                assert_eq!(bits(&y), bits(&expected_y), "outputs, case {case}");
                assert_eq!(bits(&dx), bits(&expected_dx), "derivatives, case {case}");
            }
        }
    }

    /// At gimbal lock the emitted Euler rates are NaN, where the block faults.
    #[test]
    fn emitted_rates_are_nan_at_gimbal_lock() {
        let c = chassis(vec![]);
        let mut x = [0.0; 12];
        x[EULER + 1] = std::f64::consts::FRAC_PI_2;
        x[OMEGA + 2] = 0.1;
        let (_, dx) = emitted(&c, &x, &[0.0; 4], &[0.0; 8]);
        assert!(dx[EULER..OMEGA].iter().all(|v| v.is_nan()), "{dx:?}");
        assert!(derivatives(&c, &[&[0.0; 4], &[0.0; 8]], 0.0, &x, &[]).is_err());
    }
}
