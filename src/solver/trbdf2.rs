//! TR-BDF2 (Bank et al. 1985; Hosea & Shampine, *Analysis and implementation of TR-BDF2*,
//! Appl. Numer. Math. 20, 1996 — Simulink's `ode23tb`): a one-step, L-stable, stiffly accurate
//! implicit Runge–Kutta method of order 2. Each step is a trapezoidal stage to `t + γh` and a
//! BDF2 stage to `t + h`, with γ = 2 − √2 so that both stages share one iteration matrix
//! `W = I − d·h·J` (d = γ/2).
//!
//! - Newton's method is simplified (the chord method with `W`), its convergence judged by the
//!   contraction rate as in Hosea–Shampine (κ = 0.5, at most 5 iterations, a rate above 0.9
//!   diverges).
//! - The Jacobian comes from finite differences with the model's sparsity pattern and column
//!   grouping ([`super::jacobian`]) and is kept across steps until Newton fails or converges
//!   slowly (as Radau5 and CVODE do); `W` is refactored only when `h` changes by more than 20 %
//!   or the Jacobian is new.
//! - The error estimate is the embedded third-order difference
//!   `h·((√2−1)/3·f₀ − 1/3·f_γ + (2−√2)/3·f₁)`, filtered through `W⁻¹` (Hosea–Shampine, as
//!   `ode23tb` does) so that it stays bounded on stiff components; steps follow `err^(−1/3)`.
//! - The right-hand side at the accepted point starts the next step (first same as last).
//!
//! Why TR-BDF2 and not a crate: `diffsol` (which has it) cannot take a right-hand side that
//! fails, has no finite-difference Jacobian or known-pattern input, and allocates in its LU; and
//! TR-BDF2 rather than BDF: a one-step method restarts at full order after every event and sample
//! hit, where BDF drops to order one.

// The stage formulas index several vectors at once.
#![allow(clippy::needless_range_loop)]

use super::jacobian::KeptJacobian;
use super::linear::Factored;
use super::{
    Solver, Stats, StepError, System, Tolerances, start_step, trial_by_estimate, weighted_rms,
};

const SQRT2: f64 = std::f64::consts::SQRT_2;
/// The trapezoidal stage's end, as a fraction of the step.
const GAMMA: f64 = 2.0 - SQRT2;
/// The diagonal coefficient of both implicit stages.
const D: f64 = GAMMA / 2.0;
/// The BDF2 stage's weight on f₀ and f_γ.
const W: f64 = SQRT2 / 4.0;
/// Error-estimate weights on f₀, f_γ, f₁.
const E0: f64 = (SQRT2 - 1.0) / 3.0;
const E1: f64 = -1.0 / 3.0;
const E2: f64 = (2.0 - SQRT2) / 3.0;
/// Newton: the contraction target, most iterations, divergence rate.
const KAPPA: f64 = 0.5;
const MAX_ITERATIONS: usize = 8;
const DIVERGENT_RATE: f64 = 0.9;
/// A Newton rate above this asks for a fresh Jacobian at the next step.
const SLOW_RATE: f64 = 0.5;
/// Refactor `W` when `h·d` moved by more than this fraction.
const REFACTOR_CHANGE: f64 = 0.2;

/// TR-BDF2 with its matrices, stage buffers and the state it keeps between steps.
#[derive(Debug, Clone)]
pub struct TrBdf2 {
    tol: Tolerances,
    kept: KeptJacobian,
    /// LU of `W` and the `h·d` it was built for (`None`: not factored for this Jacobian).
    lu: Factored<f64>,
    lu_hd: Option<f64>,
    /// f at the step's start (the last accepted point).
    f0: Vec<f64>,
    f0_ready: bool,
    stages: Stages,
    /// The previous step, to predict the stages from: its start, stage and end times, its
    /// start state and its trapezoidal stage (the end is the current state).
    previous: Option<(f64, f64, f64)>,
    previous_x: Vec<f64>,
    previous_z: Vec<f64>,
    h: f64,
    stats: Stats,
}

/// The buffers of one step.
#[derive(Debug, Clone)]
struct Stages {
    z: Vec<f64>,
    f_gamma: Vec<f64>,
    y: Vec<f64>,
    f1: Vec<f64>,
    base: Vec<f64>,
    est: Vec<f64>,
    chord: Chord,
}

/// The simplified Newton (chord) iteration with a fixed `W`.
#[derive(Debug, Clone)]
struct Chord {
    delta: Vec<f64>,
}

impl Chord {
    /// Solves `u = base + hd·f(t, u)` from the start `u`, leaving `f(t, u)` in `f_out`;
    /// `Some(rate)` when it converged.
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        system: &mut dyn System,
        lu: &Factored<f64>,
        t: f64,
        hd: f64,
        base: &[f64],
        u: &mut [f64],
        f_out: &mut [f64],
        norm: impl Fn(&[f64]) -> f64,
        stats: &mut Stats,
    ) -> Result<Option<f64>, StepError> {
        let n = u.len();
        let mut previous = f64::INFINITY;
        let mut rate: f64 = 0.0;
        for iteration in 0..MAX_ITERATIONS {
            system.rhs(t, u, f_out)?;
            stats.rhs_evaluations += 1;
            for i in 0..n {
                self.delta[i] = base[i] + hd * f_out[i] - u[i];
            }
            lu.solve(&mut self.delta);
            for i in 0..n {
                u[i] += self.delta[i];
            }
            let size = norm(&self.delta);
            if !size.is_finite() {
                return Ok(None);
            }
            if iteration > 0 {
                rate = size / previous;
            }
            // converged: the remaining error (estimated from the contraction rate) is within
            // κ of the tolerance, or the correction itself is (rounding then dominates it)
            let converged = size == 0.0
                || if iteration == 0 {
                    size <= 1e-3 * KAPPA
                } else {
                    rate < 1.0 && rate / (1.0 - rate) * size <= KAPPA || size <= 0.1 * KAPPA
                };
            if converged {
                // f at the solution from the stage equation itself, u = base + hd·f(u): no
                // evaluation, and no Newton error amplified through the stiff Jacobian
                for i in 0..n {
                    f_out[i] = (u[i] - base[i]) / hd;
                }
                return Ok(Some(rate));
            }
            if rate > DIVERGENT_RATE {
                return Ok(None);
            }
            previous = size;
        }
        Ok(None)
    }
}

impl TrBdf2 {
    /// Buffers for `n` states with the Jacobian's sparsity `pattern` (rows of each column;
    /// `None`: dense).
    pub fn new(n: usize, tol: Tolerances, pattern: Option<Vec<Vec<usize>>>) -> Self {
        let v = || vec![0.0; n];
        Self {
            tol,
            kept: KeptJacobian::new(n, pattern),
            lu: Factored::new(n),
            lu_hd: None,
            f0: v(),
            f0_ready: false,
            stages: Stages {
                z: v(),
                f_gamma: v(),
                y: v(),
                f1: v(),
                base: v(),
                est: v(),
                chord: Chord { delta: v() },
            },
            previous: None,
            previous_x: v(),
            previous_z: v(),
            h: 0.0,
            stats: Stats::default(),
        }
    }

    /// A stage's starting value at `tau` into `out`: the quadratic through the previous step's
    /// start, trapezoidal stage and end (the current `x`) extrapolated, or `x` itself after a
    /// restart (an explicit predictor such as `x + γh·f₀` lands far off the slow manifold on
    /// stiff components when h is large).
    fn predict(&self, tau: f64, x: &[f64], out: &mut [f64]) {
        let Some((ta, tb, tc)) = self.previous else {
            out.copy_from_slice(x);
            return;
        };
        let la = (tau - tb) * (tau - tc) / ((ta - tb) * (ta - tc));
        let lb = (tau - ta) * (tau - tc) / ((tb - ta) * (tb - tc));
        let lc = (tau - ta) * (tau - tb) / ((tc - ta) * (tc - tb));
        for i in 0..out.len() {
            out[i] = la * self.previous_x[i] + lb * self.previous_z[i] + lc * x[i];
        }
    }

    /// Factors `W = I − hd·J`.
    fn factor(&mut self, hd: f64, t: f64) -> Result<(), StepError> {
        self.stats.factorizations += 1;
        self.lu_hd = None;
        self.lu.factor(1.0, hd, &self.kept.jac, t)?;
        self.lu_hd = Some(hd);
        Ok(())
    }

    /// A fresh Jacobian at the step's start `(t, x)`.
    fn jacobian(&mut self, system: &mut dyn System, t: f64, x: &[f64]) -> Result<(), StepError> {
        let f_here = &mut self.stages.f1;
        self.kept
            .refresh(system, t, x, &self.tol, f_here, &mut self.stats)?;
        self.lu_hd = None;
        Ok(())
    }

    /// One attempt at a step of `h` from `(t, x)`: `Some((error, rate))` when both stages
    /// converged (the solution in `stages.y`, its derivative in `stages.f1`).
    fn attempt(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        t_new: f64,
        x: &[f64],
    ) -> Result<Option<(f64, f64)>, StepError> {
        let n = x.len();
        let hd = h * D;
        let needs_factor = match self.lu_hd {
            None => true,
            Some(lu_hd) => ((hd - lu_hd) / lu_hd).abs() > REFACTOR_CHANGE,
        };
        if needs_factor {
            self.factor(hd, t)?;
        }
        let lu = &self.lu;
        let tol = self.tol;
        let mut z = std::mem::take(&mut self.stages.z);
        let mut y = std::mem::take(&mut self.stages.y);
        self.predict(t + GAMMA * h, x, &mut z);
        self.predict(t_new, x, &mut y);
        let s = &mut self.stages;
        (s.z, s.y) = (z, y);
        // stage 1, the trapezoidal rule to t + γh: z = x + hd·(f₀ + f(z))
        for i in 0..n {
            s.base[i] = x[i] + hd * self.f0[i];
        }
        let norm = |v: &[f64]| weighted_rms(&tol, v, x);
        let Some(r1) = s.chord.solve(
            system,
            lu,
            t + GAMMA * h,
            hd,
            &s.base,
            &mut s.z,
            &mut s.f_gamma,
            norm,
            &mut self.stats,
        )?
        else {
            return Ok(None);
        };
        // stage 2, BDF2 to t + h: y = x + h·w·(f₀ + f_γ) + hd·f(y), from the prediction (or
        // z after a restart)
        let restarted = self.previous.is_none();
        for i in 0..n {
            s.base[i] = x[i] + h * W * (self.f0[i] + s.f_gamma[i]);
            if restarted {
                s.y[i] = s.z[i];
            }
        }
        let Some(r2) = s.chord.solve(
            system,
            lu,
            t_new,
            hd,
            &s.base,
            &mut s.y,
            &mut s.f1,
            norm,
            &mut self.stats,
        )?
        else {
            return Ok(None);
        };
        // the error estimate, filtered through W⁻¹
        for i in 0..n {
            s.est[i] = h * (E0 * self.f0[i] + E1 * s.f_gamma[i] + E2 * s.f1[i]);
        }
        lu.solve(&mut s.est);
        let mut sum = 0.0;
        for i in 0..n {
            let scale = tol.atol + tol.rtol * x[i].abs().max(s.y[i].abs());
            sum += (s.est[i] / scale).powi(2);
        }
        let err = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
        Ok(Some((
            if err.is_nan() { f64::INFINITY } else { err },
            r1.max(r2),
        )))
    }
}

impl Solver for TrBdf2 {
    fn name(&self) -> &'static str {
        "tr_bdf2"
    }

    fn order(&self) -> u32 {
        2
    }

    fn restart(&mut self) {
        self.f0_ready = false;
        self.kept.current = false;
        self.previous = None;
    }

    fn rhs_changed(&mut self) {
        self.f0_ready = false;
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
            // on underflow: the largest error estimate of the last attempt whose Newton
            // iterations converged
            let h = trial_by_estimate(self.h, h_max, t, x, &self.stages.est, &self.tol)?;
            if !self.kept.valid {
                self.jacobian(system, t, x)?;
            }
            let t_new = if h == h_max { t + h_max } else { t + h };
            match self.attempt(system, t, h, t_new, x)? {
                None => {
                    // Newton failed: a fresh Jacobian first, then a shorter step
                    self.stats.steps_rejected += 1;
                    rejected = true;
                    if self.kept.current {
                        self.h = h * 0.3;
                    } else {
                        self.kept.valid = false;
                    }
                }
                Some((err, rate)) if err <= 1.0 => {
                    let grow = (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 5.0);
                    self.previous_x.copy_from_slice(x);
                    self.previous_z.copy_from_slice(&self.stages.z);
                    self.previous = Some((t, t + GAMMA * h, t_new));
                    x.copy_from_slice(&self.stages.y);
                    std::mem::swap(&mut self.f0, &mut self.stages.f1);
                    self.h = if rejected {
                        h * grow.min(1.0)
                    } else {
                        h * grow
                    };
                    self.kept.current = false;
                    if rate > SLOW_RATE {
                        self.kept.valid = false;
                    }
                    self.stats.accept(h);
                    return Ok(h);
                }
                Some((err, _)) => {
                    self.stats.steps_rejected += 1;
                    rejected = true;
                    self.h = h * (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 0.9);
                }
            }
        }
    }
}
