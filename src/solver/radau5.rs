//! Radau IIA of order 5 (Hairer & Wanner, *Solving Ordinary Differential Equations II*, §IV.8,
//! the method of their code `RADAU5` and of scipy's `Radau`): a three-stage collocation method
//! at the Radau points, L-stable and stiffly accurate, variable step with error control.
//!
//! - The stage equations `Z = h·A·F(x + Z)` are solved by simplified Newton in the coordinates
//!   `W = T⁻¹Z` that diagonalize `A⁻¹` into one real eigenvalue γ and a complex pair: one real
//!   `n × n` system with `γ/h·I − J` and one complex one with `μ/h·I − J` per iteration instead
//!   of a `3n × 3n` one. `T`, γ, μ, the error weights and the dense-output matrix are computed
//!   once from the Butcher tableau ([`Tableau`]) and checked against the published constants.
//! - Newton starts from the previous step's collocation polynomial extrapolated, stops when its
//!   contraction-predicted remaining error is below `min(0.03, √rtol)` (Hairer's `FNEWT`), and
//!   gives up early when the predicted error after the last allowed iteration is too large.
//! - The error estimate is the embedded third-order difference filtered through
//!   `(γ/h·I − J)⁻¹` (Hairer's `ESTRAD`), with one more evaluation after a rejection or at the
//!   first step, so stiff components do not inflate it; steps follow Gustafsson's predictive
//!   controller, and `h` is kept when the new one is within 1…1.2× of it (no refactorization).
//! - The Jacobian comes from finite differences with the model's pattern ([`super::jacobian`])
//!   and is kept while Newton converges within two iterations or at a rate below 10⁻³.
//!
//! Why written here rather than taken from a crate: as for [`super::TrBdf2`], `diffsol` takes
//! right-hand sides that cannot fail and has no finite-difference Jacobian from a known pattern.

// The stage formulas index several vectors at once.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Complex, Matrix3, Vector3};

use super::jacobian::KeptJacobian;
use super::linear::Factored;
use super::{Solver, Stats, StepError, System, Tolerances, start_step, trial_by_estimate};

/// Most Newton iterations per step (Hairer's `NIT`).
const MAX_NEWTON: usize = 7;
/// Safety factor of the step-size control.
const SAFETY: f64 = 0.9;
/// A new step is at least 1/5 and at most 8 times the last.
const SHRINK_LIMIT: f64 = 0.2;
const GROW_LIMIT: f64 = 8.0;
/// A proposed step within this factor above the current one keeps the current one (and its LU).
const KEEP_STEP: f64 = 1.2;
/// A Newton rate below this keeps the Jacobian even after more than two iterations.
const FAST_RATE: f64 = 1e-3;

/// The three-stage Radau IIA tableau in the form the solver uses.
#[derive(Debug, Clone)]
pub(crate) struct Tableau {
    /// The nodes `c`.
    pub c: [f64; 3],
    /// `T` and `T⁻¹`: `T⁻¹·A⁻¹·T = [[γ, 0, 0], [0, a, b], [0, −b, a]]` with μ = a − ib.
    pub t: [[f64; 3]; 3],
    pub t_inv: [[f64; 3]; 3],
    /// The real eigenvalue of `A⁻¹`.
    pub gamma: f64,
    /// The complex one, as it acts on `W₁ + iW₂`.
    pub mu: Complex<f64>,
    /// The error estimate's weights on `Z/h` (Hairer's `DD1..3`).
    pub e: [f64; 3],
    /// `Q = P·Z` are the collocation polynomial's coefficients:
    /// `u(t + s·h) = x + Σₖ Qₖ·s^(k+1)`.
    pub p: [[f64; 3]; 3],
}

impl Tableau {
    /// The tableau, derived from Radau IIA's `A`, `b`, `c` (Hairer–Wanner II, Table IV.5.6).
    pub fn new() -> Self {
        let s6 = 6f64.sqrt();
        let c = [(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0];
        let a = Matrix3::new(
            (88.0 - 7.0 * s6) / 360.0,
            (296.0 - 169.0 * s6) / 1800.0,
            (-2.0 + 3.0 * s6) / 225.0,
            (296.0 + 169.0 * s6) / 1800.0,
            (88.0 + 7.0 * s6) / 360.0,
            (-2.0 - 3.0 * s6) / 225.0,
            (16.0 - s6) / 36.0,
            (16.0 + s6) / 36.0,
            1.0 / 9.0,
        );
        let a_inv = a.try_inverse().expect("Radau IIA's A is invertible");
        let gamma = 3.0 + 3f64.powf(2.0 / 3.0) - 3f64.powf(1.0 / 3.0);
        let lambda = Complex::new(
            3.0 + 0.5 * (3f64.powf(1.0 / 3.0) - 3f64.powf(2.0 / 3.0)),
            0.5 * (3f64.powf(5.0 / 6.0) + 3f64.powf(7.0 / 6.0)),
        );
        // eigenvectors: the null vector of A⁻¹ − λI is the cross product of two of its rows
        let real = a_inv - Matrix3::identity() * gamma;
        let v: Vector3<f64> = real.row(0).transpose().cross(&real.row(1).transpose());
        let shifted = a_inv.map(Complex::from) - Matrix3::identity() * lambda;
        let w: Vector3<Complex<f64>> = shifted
            .row(0)
            .transpose()
            .cross(&shifted.row(1).transpose());
        // with A⁻¹w = λw, λ = a + ib: A⁻¹·Re w = a·Re w − b·Im w and A⁻¹·Im w = b·Re w + a·Im w,
        // so in T = [v, Re w, Im w] the pair acts on W₁ + iW₂ as multiplication by a − ib
        let t = Matrix3::from_columns(&[v, w.map(|z| z.re), w.map(|z| z.im)]);
        let t_inv = t.try_inverse().expect("the eigenvectors are independent");
        // the embedded third-order formula on the nodes 0, c₁, c₂, c₃ with weight 1/γ on
        // f(t, x): its difference to the collocation solution is (1/γ)·h·f₀ + (b̂ − b)ᵀ·A⁻¹·Z,
        // estimated as (γ/h·I − J)⁻¹(f₀ + eᵀZ/h) with e = γ·(b̂ − b)ᵀA⁻¹
        let gamma0 = 1.0 / gamma;
        let nodes = Matrix3::from_fn(|k, i| c[i].powi(k as i32));
        let moments =
            Vector3::from_fn(|k, _| 1.0 / (k as f64 + 1.0) - if k == 0 { gamma0 } else { 0.0 });
        let b_hat = nodes.try_inverse().expect("distinct nodes") * moments;
        let b = a.row(2).transpose();
        let e = ((b_hat - b).transpose() * a_inv * gamma).transpose();
        // the collocation polynomial through Z at s = cᵢ and 0 at s = 0
        let vandermonde = Matrix3::from_fn(|i, k| c[i].powi(k as i32 + 1));
        let p = vandermonde.try_inverse().expect("distinct nodes");
        let rows = |m: Matrix3<f64>| std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        Self {
            c,
            t: rows(t),
            t_inv: rows(t_inv),
            gamma,
            mu: lambda.conj(),
            e: [e[0], e[1], e[2]],
            p: rows(p),
        }
    }
}

/// Radau IIA (order 5) with its matrices, stage buffers and what it keeps between steps.
#[derive(Debug, Clone)]
pub struct Radau5 {
    tol: Tolerances,
    tab: Tableau,
    kept: KeptJacobian,
    /// The LU of `γ/h·I − J` and of `μ/h·I − J`, and the `h` they were built for (`None`:
    /// not factored for this Jacobian).
    lu_real: Factored<f64>,
    lu_complex: Factored<Complex<f64>>,
    lu_h: Option<f64>,
    /// f at the step's start (the last accepted point).
    f0: Vec<f64>,
    f0_ready: bool,
    /// Stage increments `Z`, transformed `W = T⁻¹Z`, stage derivatives, and scratch.
    z: [Vec<f64>; 3],
    w: [Vec<f64>; 3],
    f: [Vec<f64>; 3],
    point: Vec<f64>,
    scale: Vec<f64>,
    real: Vec<f64>,
    complex: Vec<Complex<f64>>,
    /// The last accepted step's collocation polynomial `Σₖ Qₖ·s^(k+1)` and its length, to
    /// start Newton from; `None` after a restart.
    poly: [Vec<f64>; 3],
    poly_h: Option<f64>,
    /// That step's start and the state there.
    poly_t: f64,
    poly_x: Vec<f64>,
    /// Newton's convergence factor carried from step to step (Hairer's `FACCON`).
    faccon: f64,
    /// The last accepted step and its error, for the predictive controller; `None` at a start.
    last_accepted: Option<(f64, f64)>,
    h: f64,
    stats: Stats,
}

/// How an attempt ended.
enum Attempt {
    /// Newton converged in `iterations` at `rate`; the weighted error estimate.
    Converged {
        error: f64,
        iterations: usize,
        rate: f64,
    },
    /// Newton would not converge in time (`diverged: false`) or diverged: retry with
    /// `h·factor`, after a divergence with a fresh Jacobian.
    Failed { factor: f64, diverged: bool },
}

impl Radau5 {
    /// Buffers for `n` states with the Jacobian's sparsity `pattern` (rows of each column;
    /// `None`: dense).
    pub fn new(n: usize, tol: Tolerances, pattern: Option<Vec<Vec<usize>>>) -> Self {
        let v = || vec![0.0; n];
        Self {
            tol,
            tab: Tableau::new(),
            kept: KeptJacobian::new(n, pattern),
            lu_real: Factored::new(n),
            lu_complex: Factored::new(n),
            lu_h: None,
            f0: v(),
            f0_ready: false,
            z: [v(), v(), v()],
            w: [v(), v(), v()],
            f: [v(), v(), v()],
            point: v(),
            scale: v(),
            real: v(),
            complex: vec![Complex::new(0.0, 0.0); n],
            poly: [v(), v(), v()],
            poly_h: None,
            poly_t: 0.0,
            poly_x: v(),
            faccon: 1.0,
            last_accepted: None,
            h: 0.0,
            stats: Stats::default(),
        }
    }

    /// A fresh Jacobian at the step's start `(t, x)`.
    fn jacobian(&mut self, system: &mut dyn System, t: f64, x: &[f64]) -> Result<(), StepError> {
        self.kept
            .refresh(system, t, x, &self.tol, &mut self.point, &mut self.stats)?;
        self.lu_h = None;
        Ok(())
    }

    /// The weighted RMS of the three stage vectors `v` (weights in `self.scale`).
    fn stage_norm(&self, v: &[Vec<f64>; 3]) -> f64 {
        let n = self.scale.len();
        if n == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for vk in v {
            for i in 0..n {
                sum += (vk[i] / self.scale[i]).powi(2);
            }
        }
        (sum / (3 * n) as f64).sqrt()
    }

    /// The weighted RMS of `v` (weights in `self.scale`).
    fn weighted(&self, v: &[f64]) -> f64 {
        let n = self.scale.len();
        if n == 0 {
            return 0.0;
        }
        let sum: f64 = (0..n).map(|j| (v[j] / self.scale[j]).powi(2)).sum();
        (sum / n as f64).sqrt()
    }

    /// The step-size quotient `h/h_new` from the error after `iterations` Newton iterations
    /// (Hairer's: a safety factor that shrinks with the iterations, within the growth limits).
    fn quotient(error: f64, iterations: usize) -> f64 {
        let nit = MAX_NEWTON as f64;
        let fac = SAFETY.min(SAFETY * (1.0 + 2.0 * nit) / (iterations as f64 + 2.0 * nit));
        (error.powf(0.25) / fac).clamp(1.0 / GROW_LIMIT, 1.0 / SHRINK_LIMIT)
    }

    /// Newton's starting values for a step of `h`: the last collocation polynomial
    /// extrapolated, `Zᵢ = u(t + cᵢh) − x`, or zero after a restart.
    fn predict(&mut self, h: f64) {
        let n = self.scale.len();
        for (i, zi) in self.z.iter_mut().enumerate() {
            match self.poly_h {
                None => zi.fill(0.0),
                Some(h_old) => {
                    // u(t_old + s·h_old) with s = 1 + cᵢ·h/h_old, minus u at s = 1
                    let s = 1.0 + self.tab.c[i] * h / h_old;
                    let powers = [s - 1.0, s * s - 1.0, s * s * s - 1.0];
                    for j in 0..n {
                        zi[j] = (0..3).map(|k| self.poly[k][j] * powers[k]).sum();
                    }
                }
            }
        }
    }

    /// One attempt at a step of `h` from `(t, x)`; the stages are left in `z`.
    fn attempt(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        x: &[f64],
        retry_estimate: bool,
    ) -> Result<Attempt, StepError> {
        let n = x.len();
        let (gamma, mu) = (self.tab.gamma / h, self.tab.mu / h);
        if self.lu_h != Some(h) {
            self.stats.factorizations += 1;
            self.lu_h = None;
            self.lu_real.factor(gamma, 1.0, &self.kept.jac, t)?;
            self.lu_complex.factor(mu, 1.0, &self.kept.jac, t)?;
            self.lu_h = Some(h);
        }
        for i in 0..n {
            self.scale[i] = self.tol.atol + self.tol.rtol * x[i].abs();
        }
        self.predict(h);
        let (t_m, t_inv) = (self.tab.t, self.tab.t_inv);
        for k in 0..3 {
            for j in 0..n {
                self.w[k][j] = (0..3).map(|i| t_inv[k][i] * self.z[i][j]).sum();
            }
        }
        let newton_tol = (10.0 * f64::EPSILON / self.tol.rtol).max(self.tol.rtol.sqrt().min(0.03));
        self.faccon = self.faccon.max(f64::EPSILON).powf(0.8);
        let (mut rate, mut previous_rate, mut previous_size) = (0.0, 0.0, 0.0);
        let mut converged = None;
        for iteration in 0..MAX_NEWTON {
            for i in 0..3 {
                for j in 0..n {
                    self.point[j] = x[j] + self.z[i][j];
                }
                system.rhs(t + self.tab.c[i] * h, &self.point, &mut self.f[i])?;
            }
            self.stats.rhs_evaluations += 3;
            // the transformed residuals T⁻¹F − (M/h)·W, solved block by block
            for j in 0..n {
                let tf = |k: usize| (0..3).map(|i| t_inv[k][i] * self.f[i][j]).sum::<f64>();
                self.real[j] = tf(0) - gamma * self.w[0][j];
                let u = Complex::new(self.w[1][j], self.w[2][j]);
                self.complex[j] = Complex::new(tf(1), tf(2)) - mu * u;
            }
            self.lu_real.solve(&mut self.real);
            self.lu_complex.solve(&mut self.complex);
            // the correction, in `f` (no longer needed this iteration)
            for j in 0..n {
                self.f[0][j] = self.real[j];
                self.f[1][j] = self.complex[j].re;
                self.f[2][j] = self.complex[j].im;
            }
            let size = self.stage_norm(&self.f);
            if !size.is_finite() {
                return Ok(Attempt::Failed {
                    factor: 0.5,
                    diverged: true,
                });
            }
            if iteration >= 1 {
                let ratio = size / previous_size;
                rate = if iteration == 1 {
                    ratio
                } else {
                    (ratio * previous_rate).sqrt()
                };
                previous_rate = ratio;
                if rate >= 0.99 {
                    return Ok(Attempt::Failed {
                        factor: 0.5,
                        diverged: true,
                    });
                }
                self.faccon = rate / (1.0 - rate);
                let left = (MAX_NEWTON - 1 - iteration) as i32;
                let predicted = self.faccon * size * rate.powi(left) / newton_tol;
                if predicted >= 1.0 {
                    // it would not converge within the iterations left: shorten the step
                    let q = predicted.clamp(1e-4, 20.0);
                    return Ok(Attempt::Failed {
                        factor: 0.8 * q.powf(-1.0 / (4.0 + left as f64)),
                        diverged: false,
                    });
                }
            }
            previous_size = size.max(f64::EPSILON);
            for k in 0..3 {
                for j in 0..n {
                    self.w[k][j] += self.f[k][j];
                }
            }
            for i in 0..3 {
                for j in 0..n {
                    self.z[i][j] = (0..3).map(|k| t_m[i][k] * self.w[k][j]).sum();
                }
            }
            if self.faccon * size <= newton_tol {
                converged = Some(iteration + 1);
                break;
            }
        }
        let Some(iterations) = converged else {
            return Ok(Attempt::Failed {
                factor: 0.5,
                diverged: true,
            });
        };
        let error = self.error_estimate(system, t, h, x, retry_estimate)?;
        Ok(Attempt::Converged {
            error,
            iterations,
            rate,
        })
    }

    /// The weighted error estimate `‖(γ/h·I − J)⁻¹(f₀ + eᵀZ/h)‖`, re-evaluated once at
    /// `x + estimate` when above one at the first step or after a rejection (Hairer's
    /// `ESTRAD`), which removes the stiff components' overestimate.
    fn error_estimate(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        x: &[f64],
        retry_estimate: bool,
    ) -> Result<f64, StepError> {
        let n = x.len();
        let e = self.tab.e;
        for j in 0..n {
            let end = x[j] + self.z[2][j];
            self.scale[j] = self.tol.atol + self.tol.rtol * x[j].abs().max(end.abs());
            // eᵀZ/h, kept in f[1] for the second estimate
            self.f[1][j] = (0..3).map(|i| e[i] * self.z[i][j]).sum::<f64>() / h;
            self.real[j] = self.f0[j] + self.f[1][j];
        }
        self.lu_real.solve(&mut self.real);
        let mut error = self.weighted(&self.real);
        if error > 1.0 && retry_estimate {
            for j in 0..n {
                self.point[j] = x[j] + self.real[j];
            }
            system.rhs(t, &self.point, &mut self.f[0])?;
            self.stats.rhs_evaluations += 1;
            for j in 0..n {
                self.real[j] = self.f[0][j] + self.f[1][j];
            }
            self.lu_real.solve(&mut self.real);
            error = self.weighted(&self.real);
        }
        Ok(if error.is_nan() {
            f64::INFINITY
        } else {
            error.max(1e-10)
        })
    }
}

impl Solver for Radau5 {
    fn name(&self) -> &'static str {
        "radau5"
    }

    fn order(&self) -> u32 {
        5
    }

    fn restart(&mut self) {
        self.f0_ready = false;
        self.kept.current = false;
        self.poly_h = None;
        self.last_accepted = None;
    }

    fn rhs_changed(&mut self) {
        self.f0_ready = false;
    }

    /// The collocation polynomial of the last accepted step (order 3 inside it, exact at its
    /// nodes and end).
    fn dense_output(&self, t: f64, out: &mut [f64]) -> bool {
        let Some(h) = self.poly_h else {
            return false;
        };
        let s = (t - self.poly_t) / h;
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.poly_x[j]
                + s * (self.poly[0][j] + s * (self.poly[1][j] + s * self.poly[2][j]));
        }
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
        start_step(
            system,
            t,
            x,
            &self.tol,
            &mut self.f0,
            &mut self.f0_ready,
            &mut self.h,
            &mut self.stats,
        )?;
        let mut rejected = false;
        loop {
            // on underflow: the largest error estimate of the last attempt (its Newton
            // correction when Newton failed)
            let h = trial_by_estimate(self.h, h_max, t, x, &self.real, &self.tol)?;
            if !self.kept.valid {
                self.jacobian(system, t, x)?;
            }
            let first = self.last_accepted.is_none();
            match self.attempt(system, t, h, x, first || rejected)? {
                Attempt::Failed { factor, diverged } => {
                    self.stats.steps_rejected += 1;
                    rejected = true;
                    self.h = h * factor;
                    if diverged && !self.kept.current {
                        self.kept.valid = false;
                    }
                }
                Attempt::Converged {
                    error,
                    iterations,
                    rate,
                } if error < 1.0 => {
                    let mut quot = Self::quotient(error, iterations);
                    if let Some((h_acc, err_acc)) = self.last_accepted {
                        // Gustafsson's predictive controller
                        let predictive = h_acc / h * (error * error / err_acc).powf(0.25) / SAFETY;
                        quot = quot.max(predictive.clamp(1.0 / GROW_LIMIT, 1.0 / SHRINK_LIMIT));
                    }
                    self.last_accepted = Some((h, error.max(1e-2)));
                    let mut h_new = h / quot;
                    if rejected {
                        h_new = h_new.min(h);
                    }
                    let p = self.tab.p;
                    for k in 0..3 {
                        for j in 0..n {
                            self.poly[k][j] = (0..3).map(|i| p[k][i] * self.z[i][j]).sum();
                        }
                    }
                    self.poly_h = Some(h);
                    self.poly_t = t;
                    self.poly_x.copy_from_slice(x);
                    for j in 0..n {
                        x[j] += self.z[2][j];
                    }
                    system.rhs(t + h, x, &mut self.f0)?;
                    self.stats.rhs_evaluations += 1;
                    self.kept.current = false;
                    if iterations > 2 && rate > FAST_RATE {
                        self.kept.valid = false;
                    }
                    // a small growth keeps the step and its factorization
                    self.h = if (1.0..=KEEP_STEP).contains(&(h_new / h)) {
                        h
                    } else {
                        h_new
                    };
                    self.stats.accept(h);
                    return Ok(h);
                }
                Attempt::Converged {
                    error, iterations, ..
                } => {
                    self.stats.steps_rejected += 1;
                    rejected = true;
                    self.h = if first {
                        h * 0.1
                    } else {
                        h / Self::quotient(error, iterations)
                    };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::ModelFault;
    use crate::solver::tests::{Forced, exact};

    #[test]
    fn the_tableau_diagonalizes_a_inverse_and_matches_hairers_constants() {
        let tab = Tableau::new();
        let s6 = 6f64.sqrt();
        // Hairer's DD1..3 and U1, ALPH, BETA (RADAU5)
        let dd = [
            -(13.0 + 7.0 * s6) / 3.0,
            (-13.0 + 7.0 * s6) / 3.0,
            -1.0 / 3.0,
        ];
        for i in 0..3 {
            assert!((tab.e[i] - dd[i]).abs() < 1e-12, "e[{i}] = {}", tab.e[i]);
        }
        let (c81, c9) = (81f64.powf(1.0 / 3.0), 9f64.powf(1.0 / 3.0));
        let u1 = 30.0 / (6.0 + c81 - c9);
        let (alpha, beta) = ((12.0 - c81 + c9) / 60.0, (c81 + c9) * 3f64.sqrt() / 60.0);
        let cno = alpha * alpha + beta * beta;
        assert!((tab.gamma - u1).abs() < 1e-12);
        assert!((tab.mu.re - alpha / cno).abs() < 1e-12);
        assert!((tab.mu.im.abs() - beta / cno).abs() < 1e-12);
        // T⁻¹·A⁻¹·T has the block form, read back through the collocation condition:
        // T·M·T⁻¹ = A⁻¹ with M = [[γ,0,0],[0,a,b],[0,−b,a]], μ = a − ib
        let (a, b) = (tab.mu.re, -tab.mu.im);
        let m = Matrix3::new(tab.gamma, 0.0, 0.0, 0.0, a, b, 0.0, -b, a);
        let t = Matrix3::from_fn(|i, j| tab.t[i][j]);
        let t_inv = Matrix3::from_fn(|i, j| tab.t_inv[i][j]);
        let a_inv = t * m * t_inv;
        // A⁻¹ applied to the stages of u(s) = s (Zᵢ = cᵢ) gives the derivative 1 at every node
        let ones = a_inv * Vector3::new(tab.c[0], tab.c[1], tab.c[2]);
        for i in 0..3 {
            assert!((ones[i] - 1.0).abs() < 1e-12, "{ones}");
        }
    }

    fn error(h: f64) -> f64 {
        // fixed steps: an error control so loose that every step of h is accepted; the problem
        // is linear, so one Newton iteration with its exact Jacobian solves the stages exactly
        let tol = Tolerances {
            rtol: 1e30,
            atol: 1e30,
            ..Tolerances::default()
        };
        let mut solver = Radau5::new(1, tol, None);
        let mut x = [2.0];
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            let taken = solver.step(&mut Forced, k as f64 * h, h, &mut x).unwrap();
            assert_eq!(taken, h);
        }
        (x[0] - exact(n as f64 * h)).abs()
    }

    #[test]
    fn radau_iia_is_fifth_order() {
        let ratio = error(0.2) / error(0.1);
        assert!(
            (ratio - 32.0).abs() < 6.0,
            "halving h divided the error by {ratio}"
        );
    }

    /// y' = −λ(y − cos t) − sin t: the solution is cos t for every λ.
    struct ProtheroRobinson;
    impl System for ProtheroRobinson {
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
            dy[0] = -1e8 * (y[0] - t.cos()) - t.sin();
            Ok(())
        }
    }

    #[test]
    fn it_steps_over_a_stiff_mode_at_the_smooth_solutions_pace() {
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
            ..Tolerances::default()
        };
        let mut solver = Radau5::new(1, tol, None);
        let (mut t, mut x) = (0.0, [1.0]);
        while t < 10.0 {
            let h_max = 10.0 - t;
            let h = solver
                .step(&mut ProtheroRobinson, t, h_max, &mut x)
                .unwrap();
            t = if h == h_max { 10.0 } else { t + h };
        }
        let st = solver.stats();
        assert!(
            (x[0] - 10f64.cos()).abs() < 1e-6,
            "{} vs {}",
            x[0],
            10f64.cos()
        );
        assert!(st.steps_accepted < 200, "{st:?}");
    }
}
