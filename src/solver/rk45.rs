//! Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*,
//! §II.4–II.6): seven stages, first-same-as-last, the fifth-order solution propagated, the
//! embedded fourth-order one for the error estimate, Gustafsson's PI step-size control with
//! Hairer's `dopri5` constants (β = 0.04, safety 0.9, step ratio within 0.2…10), the initial
//! step from Hairer's `hinit`, and the fourth-order continuous extension (`CONTD5`).
//!
//! Written here rather than taken from a crate: `diffsol`, the candidate, has no Dormand–Prince
//! (its explicit method is Tsit5), its right-hand side cannot return an error (a block's fault
//! must stop the run with its name), and its interpolation allocates.

// The stage formulas index up to seven vectors at once; they read as the tableau does.
#![allow(clippy::needless_range_loop)]

use super::{Solver, Stats, StepError, System, Tolerances, trial_step};

// Nodes and coefficients (Hairer–Nørsett–Wanner I, Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Fifth- minus fourth-order weights: the error estimate.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// The continuous extension's last term (`CONTD5`).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size control (Hairer's `dopri5` defaults).
const BETA: f64 = 0.04;
const SAFETY: f64 = 0.9;
const SHRINK_MOST: f64 = 0.2;
const GROW_MOST: f64 = 10.0;

/// Dormand–Prince 5(4) with its stage buffers, step-size state and dense output.
#[derive(Debug, Clone)]
pub struct Rk45 {
    tol: Tolerances,
    /// Stage derivatives k1…k7 (k7 is the next step's k1).
    k: [Vec<f64>; 7],
    stage: Vec<f64>,
    x_new: Vec<f64>,
    /// The continuous extension of the last accepted step: five coefficient vectors.
    dense: [Vec<f64>; 5],
    /// The last accepted step: start time and length.
    last: (f64, f64),
    /// The step to try next (0 = not chosen yet).
    h: f64,
    /// The previous accepted error (for the PI controller).
    err_old: f64,
    /// Whether `k[0]` holds `f(t, x)` for the coming step (first same as last).
    k1_ready: bool,
    stats: Stats,
}

impl Rk45 {
    /// Buffers for `n` states.
    pub fn new(n: usize, tol: Tolerances) -> Self {
        Self {
            tol,
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
            x_new: vec![0.0; n],
            dense: std::array::from_fn(|_| vec![0.0; n]),
            last: (0.0, 0.0),
            h: 0.0,
            err_old: 1e-4,
            k1_ready: false,
            stats: Stats::default(),
        }
    }

    /// The weight of state `i` in the error norm.
    fn scale(&self, a: f64, b: f64) -> f64 {
        self.tol.atol + self.tol.rtol * a.abs().max(b.abs())
    }

    /// The solution at `t` within the last accepted step (fourth order), into `out`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let (t0, h) = self.last;
        let s = if h == 0.0 { 1.0 } else { (t - t0) / h };
        let s1 = 1.0 - s;
        let [r1, r2, r3, r4, r5] = &self.dense;
        for i in 0..out.len() {
            out[i] = r1[i] + s * (r2[i] + s1 * (r3[i] + s * (r4[i] + s1 * r5[i])));
        }
    }

    /// Hairer's `hinit`: a first step from the size of the state and of its first two
    /// derivatives (one extra evaluation).
    fn initial_step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        x: &[f64],
        h_max: f64,
    ) -> Result<f64, StepError> {
        let n = x.len().max(1) as f64;
        let (mut d0, mut d1) = (0.0, 0.0);
        for i in 0..x.len() {
            let sc = self.scale(x[i], x[i]);
            d0 += (x[i] / sc).powi(2);
            d1 += (self.k[0][i] / sc).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(h_max);
        for i in 0..x.len() {
            self.stage[i] = x[i] + h0 * self.k[0][i];
        }
        system.rhs(t + h0, &self.stage, &mut self.k[1])?;
        self.stats.rhs_evaluations += 1;
        let mut d2 = 0.0;
        for i in 0..x.len() {
            let sc = self.scale(x[i], x[i]);
            d2 += ((self.k[1][i] - self.k[0][i]) / sc).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        Ok((100.0 * h0).min(h1).min(h_max))
    }
}

impl Solver for Rk45 {
    fn name(&self) -> &'static str {
        "rk45"
    }

    fn order(&self) -> u32 {
        5
    }

    fn restart(&mut self) {
        self.k1_ready = false;
    }

    fn dense_output(&self, t: f64, out: &mut [f64]) -> bool {
        self.interpolate(t, out);
        true
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h_max: f64,
        x: &mut [f64],
    ) -> Result<f64, StepError> {
        let n = x.len();
        let h_max = h_max.min(self.tol.max_step);
        if !self.k1_ready {
            system.rhs(t, x, &mut self.k[0])?;
            self.stats.rhs_evaluations += 1;
            self.k1_ready = true;
        }
        if self.h <= 0.0 {
            self.h = match self.tol.initial_step {
                Some(h) => h,
                None => self.initial_step(system, t, x, h_max)?,
            };
        }
        let mut rejected = false;
        loop {
            // land on the stop when it is near, rather than leave a sliver
            // on underflow, the state whose last trial moved most against its tolerance
            let trial = &self.x_new;
            let h = trial_step(self.h, h_max, t, n, |i| {
                ((trial[i] - x[i]) / self.scale(x[i], trial[i])).abs()
            })?;
            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let stage = &mut self.stage;
            for i in 0..n {
                stage[i] = x[i] + h * A21 * k1[i];
            }
            system.rhs(t + C2 * h, stage, k2)?;
            for i in 0..n {
                stage[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            system.rhs(t + C3 * h, stage, k3)?;
            for i in 0..n {
                stage[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            system.rhs(t + C4 * h, stage, k4)?;
            for i in 0..n {
                stage[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            system.rhs(t + C5 * h, stage, k5)?;
            for i in 0..n {
                stage[i] = x[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let t_new = if h == h_max { t + h_max } else { t + h };
            system.rhs(t_new, stage, k6)?;
            let x_new = &mut self.x_new;
            for i in 0..n {
                x_new[i] = x[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            system.rhs(t_new, x_new, k7)?;
            self.stats.rhs_evaluations += 6;
            let mut err = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.tol.atol + self.tol.rtol * x[i].abs().max(x_new[i].abs());
                err += (e / sc).powi(2);
            }
            let err = if n == 0 { 0.0 } else { (err / n as f64).sqrt() };
            let err = if err.is_nan() { f64::INFINITY } else { err };
            let fac11 = err.powf(0.2 - BETA * 0.75);
            if err <= 1.0 {
                let fac = (fac11 / self.err_old.powf(BETA) / SAFETY)
                    .clamp(1.0 / GROW_MOST, 1.0 / SHRINK_MOST);
                let mut h_next = h / fac;
                if rejected {
                    h_next = h_next.min(h);
                }
                self.err_old = err.max(1e-4);
                let [r1, r2, r3, r4, r5] = &mut self.dense;
                for i in 0..n {
                    let dx = x_new[i] - x[i];
                    let bspl = h * k1[i] - dx;
                    r1[i] = x[i];
                    r2[i] = dx;
                    r3[i] = bspl;
                    r4[i] = dx - h * k7[i] - bspl;
                    r5[i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                x.copy_from_slice(x_new);
                std::mem::swap(k1, k7);
                self.last = (t, h);
                self.h = h_next;
                self.stats.accept(h);
                return Ok(h);
            }
            self.stats.steps_rejected += 1;
            rejected = true;
            self.h = h / (fac11 / SAFETY).min(1.0 / SHRINK_MOST);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::ModelFault;
    use crate::solver::tests::{Forced, exact};

    fn solve(system: &mut dyn System, x0: &[f64], t_end: f64, tol: Tolerances) -> (Vec<f64>, Rk45) {
        let mut s = Rk45::new(x0.len(), tol);
        let mut x = x0.to_vec();
        let mut t = 0.0;
        while t < t_end {
            let h_max = t_end - t;
            let h = s.step(system, t, h_max, &mut x).unwrap();
            t = if h == h_max { t_end } else { t + h };
        }
        (x, s)
    }

    fn tol(rtol: f64, atol: f64) -> Tolerances {
        Tolerances {
            rtol,
            atol,
            ..Tolerances::default()
        }
    }

    #[test]
    fn the_error_follows_the_tolerance() {
        let (x, s) = solve(&mut Forced, &[2.0], 10.0, tol(1e-8, 1e-10));
        let e = (x[0] - exact(10.0)).abs();
        assert!(e < 1e-7 && e > 1e-13, "error {e}");
        assert!(s.stats().steps_accepted < 200, "{:?}", s.stats());
    }

    #[test]
    fn the_dense_output_is_fourth_order_inside_a_step() {
        let mut s = Rk45::new(1, tol(1e-6, 1e-8));
        let mut x = [2.0];
        let h = s.step(&mut Forced, 0.0, 0.5, &mut x).unwrap();
        let mut out = [0.0];
        let mut worst: f64 = 0.0;
        for j in 0..=10 {
            let t = h * j as f64 / 10.0;
            s.interpolate(t, &mut out);
            worst = worst.max((out[0] - exact(t)).abs());
        }
        assert!(worst < 1e-6, "dense output off by {worst}");
        s.interpolate(h, &mut out);
        assert_eq!(out[0], x[0], "ends on the step's solution");
    }

    /// Van der Pol with μ = 1 on 0–20 s: non-stiff, a limit cycle.
    struct VanDerPol;

    impl System for VanDerPol {
        fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
            dy[0] = y[1];
            dy[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
            Ok(())
        }
    }

    #[test]
    fn the_global_error_is_proportional_to_the_tolerance() {
        let (reference, _) = solve(&mut VanDerPol, &[2.0, 0.0], 20.0, tol(1e-13, 1e-15));
        let points: Vec<(f64, f64)> = (3..=10)
            .map(|k| {
                let rtol = 10f64.powi(-k);
                let (y, _) = solve(&mut VanDerPol, &[2.0, 0.0], 20.0, tol(rtol, rtol));
                let e = (0..2)
                    .map(|i| (y[i] - reference[i]).abs())
                    .fold(0.0, f64::max);
                (rtol.log10(), e.log10())
            })
            .collect();
        let n = points.len() as f64;
        let (mx, my) = (
            points.iter().map(|p| p.0).sum::<f64>() / n,
            points.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
            / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        assert!(
            (0.7..=1.3).contains(&slope),
            "log-log slope {slope}: {points:?}"
        );
    }
}
