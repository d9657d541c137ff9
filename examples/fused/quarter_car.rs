//! The linear quarter car of `diagrams/quarter_car.yaml` written by hand: its ODE and one RK4
//! step with the engine's semantics (the road step held at its value at the step start, the
//! left-limit rule). `tests/engine.rs` checks the engine against it; `benches/quarter_car.rs`
//! times the two.

/// Sprung mass (kg).
pub const MS: f64 = 430.0;
/// Unsprung mass (kg).
pub const MU: f64 = 60.0;
/// Suspension spring (N/m).
pub const KS: f64 = 30_000.0;
/// Suspension damper (N·s/m).
pub const CS: f64 = 3200.0;
/// Tire stiffness (N/m).
pub const KT: f64 = 200_000.0;

/// dx/dt for x = (z_s, v_s, z_u, v_u) during the step that starts at `t_step`: the road is a
/// 0.05 m step at t = 0.5 s.
pub fn rhs(t_step: f64, x: &[f64; 4]) -> [f64; 4] {
    let road = if t_step >= 0.5 { 0.05 } else { 0.0 };
    let fs = KS * (x[0] - x[2]) + CS * (x[1] - x[3]);
    let ft = KT * (x[2] - road);
    [x[1], (-1.0 / MS) * fs, x[3], (1.0 / MU) * (fs - ft)]
}

/// One classic RK4 step of `h` from t = n·h.
pub fn step(n: u64, h: f64, x: &mut [f64; 4]) {
    let t = n as f64 * h;
    let axpy = |x: &[f64; 4], k: &[f64; 4], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
    let k1 = rhs(t, x);
    let k2 = rhs(t, &axpy(x, &k1, 0.5 * h));
    let k3 = rhs(t, &axpy(x, &k2, 0.5 * h));
    let k4 = rhs(t, &axpy(x, &k3, h));
    *x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
}
