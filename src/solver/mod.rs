//! Solvers behind one [`Solver`] trait: the fixed-step methods (RK4, Euler), the
//! variable-step Dormand–Prince 5(4) ([`Rk45`]) and the L-stable TR-BDF2 ([`TrBdf2`]) and
//! Radau IIA ([`Radau5`]).
//!
//! A solver sees only an ODE system `ẋ = f(t, x)` ([`System`]): how the model evaluates and
//! caches is the model's business. The caller (the run loop) owns time: it tells each step how
//! far it may go (`h_max`, the distance to the next stop: `t_end`, an output time, a
//! breakpoint); a fixed-step method takes exactly that step, a variable-step method takes the
//! step its error control allows, at most `h_max`, and says how long it was.

mod euler;
pub mod jacobian;
mod linear;
mod radau5;
mod rk4;
mod rk45;
mod trbdf2;

pub use euler::Euler;
pub use radau5::Radau5;
pub use rk4::Rk4;
pub use rk45::Rk45;
pub use trbdf2::TrBdf2;

use crate::fault::ModelFault;

/// The integration methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classic fourth-order Runge–Kutta, fixed step (Simulink's ode4).
    Rk4,
    /// Forward Euler, fixed step (Simulink's ode1).
    Euler,
    /// Dormand–Prince 5(4), variable step with error control (Simulink's ode45, scipy's RK45).
    Rk45,
    /// TR-BDF2, L-stable implicit of order 2, variable step (Simulink's ode23tb).
    TrBdf2,
    /// Radau IIA, L-stable implicit of order 5, variable step (Hairer's RADAU5, scipy's
    /// Radau); also called `stiff`.
    Radau5,
}

impl Method {
    /// The names accepted in `solver.method` and `--solver`.
    pub const NAMES: &'static [&'static str] =
        &["rk4", "euler", "rk45", "tr_bdf2", "radau5", "stiff"];

    /// The method called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rk4" => Some(Method::Rk4),
            "euler" => Some(Method::Euler),
            "rk45" => Some(Method::Rk45),
            "tr_bdf2" => Some(Method::TrBdf2),
            // the recommended stiff method
            "radau5" | "stiff" => Some(Method::Radau5),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Euler => "euler",
            Method::Rk45 => "rk45",
            Method::TrBdf2 => "tr_bdf2",
            Method::Radau5 => "radau5",
        }
    }

    /// Whether it chooses its own steps.
    pub fn is_variable_step(self) -> bool {
        matches!(self, Method::Rk45 | Method::TrBdf2 | Method::Radau5)
    }
}

/// Error control of a variable-step method: a step is accepted when its error estimate, in
/// the root-mean-square norm weighted by `atol + rtol·|x|`, is at most one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (default 1e-3, as Simulink and scipy).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-6).
    pub atol: f64,
    /// The longest step (s); default: unbounded.
    pub max_step: f64,
    /// The first step (s); default: chosen from the derivatives (Hairer–Nørsett–Wanner II.4).
    pub initial_step: Option<f64>,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol: 1e-6,
            max_step: f64::INFINITY,
            initial_step: None,
        }
    }
}

/// A first-order ODE system `ẋ = f(t, x)` as a solver sees it.
pub trait System {
    /// Evaluates `dx = f(t, x)`.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelFault>;
}

/// What a solver did, as `summary.json`'s `stats`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Stats {
    /// Steps accepted.
    pub steps_accepted: u64,
    /// Steps rejected by the error test.
    pub steps_rejected: u64,
    /// Evaluations of `f` by the method (finite-difference Jacobian columns included); in a
    /// run's summary also the outputs evaluated at each major step and event.
    pub rhs_evaluations: u64,
    /// Jacobians evaluated.
    pub jacobian_evaluations: u64,
    /// LU factorizations of the iteration matrix.
    pub factorizations: u64,
    /// Events located (counted by the run loop, not the method).
    pub events: u64,
    /// Shortest accepted step (s).
    pub h_min: f64,
    /// Longest accepted step (s).
    pub h_max: f64,
}

impl Stats {
    /// Counts an accepted step of length `h`.
    pub fn accept(&mut self, h: f64) {
        if self.steps_accepted == 0 {
            (self.h_min, self.h_max) = (h, h);
        } else {
            self.h_min = self.h_min.min(h);
            self.h_max = self.h_max.max(h);
        }
        self.steps_accepted += 1;
    }

    /// Counts `n` accepted steps, the first of `first` and the others of `h` (s).
    pub fn accept_steps(&mut self, first: f64, h: f64, n: u64) {
        if n == 0 {
            return;
        }
        self.accept(first);
        if n > 1 {
            self.accept(h);
            self.steps_accepted += n - 2;
        }
    }

    /// Adds the work counted in `other` (steps taken another way).
    pub fn merge(&mut self, other: &Stats) {
        if other.steps_accepted > 0 {
            if self.steps_accepted == 0 {
                (self.h_min, self.h_max) = (other.h_min, other.h_max);
            } else {
                self.h_min = self.h_min.min(other.h_min);
                self.h_max = self.h_max.max(other.h_max);
            }
        }
        self.steps_accepted += other.steps_accepted;
        self.steps_rejected += other.steps_rejected;
        self.rhs_evaluations += other.rhs_evaluations;
        self.jacobian_evaluations += other.jacobian_evaluations;
        self.factorizations += other.factorizations;
        self.events += other.events;
    }
}

/// Why a step could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The system refused (a block's fault, a non-finite value).
    Fault(ModelFault),
    /// The error control drove the step below 16 ulp of `t`; `state` is the state whose
    /// error estimate was the largest.
    Underflow {
        /// Time (s).
        t: f64,
        /// The step it came down to (s).
        h: f64,
        /// Index of the state with the largest weighted change.
        state: usize,
    },
    /// The iteration matrix `I − h·d·J` of an implicit method is singular.
    Singular {
        /// Time (s).
        t: f64,
        /// The state of the smallest pivot.
        state: usize,
    },
}

impl From<ModelFault> for StepError {
    fn from(fault: ModelFault) -> Self {
        StepError::Fault(fault)
    }
}

/// The root-mean-square of `v`, state `i` weighted by `atol + rtol·|x_i|`.
pub(crate) fn weighted_rms(tol: &Tolerances, v: &[f64], x: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let s: f64 = v
        .iter()
        .zip(x)
        .map(|(vi, xi)| (vi / (tol.atol + tol.rtol * xi.abs())).powi(2))
        .sum();
    (s / v.len() as f64).sqrt()
}

/// An implicit method's first step: `initial_step` when given, else one that moves the state by
/// about 1 % of its tolerance-weighted size (`f0` the derivative at the start); the error control
/// then grows it.
pub(crate) fn first_step_guess(tol: &Tolerances, f0: &[f64], x: &[f64]) -> f64 {
    let size = weighted_rms(tol, f0, x);
    let guess = if size > 0.0 { 0.01 / size } else { 1e-6 };
    tol.initial_step.unwrap_or(guess)
}

/// The start of an implicit method's step from `(t, x)`: the derivative `f0` there unless it is
/// carried (`f0_ready`), and a first step `h` unless there is one.
#[allow(clippy::too_many_arguments)]
pub(crate) fn start_step(
    system: &mut dyn System,
    t: f64,
    x: &[f64],
    tol: &Tolerances,
    f0: &mut [f64],
    f0_ready: &mut bool,
    h: &mut f64,
    stats: &mut Stats,
) -> Result<(), StepError> {
    if !*f0_ready {
        system.rhs(t, x, f0)?;
        stats.rhs_evaluations += 1;
        *f0_ready = true;
    }
    if *h <= 0.0 {
        *h = first_step_guess(tol, f0, x);
    }
    Ok(())
}

/// [`trial_step`] for an implicit method: on underflow it names the state of the largest
/// weighted error estimate `est` of the last attempt.
pub(crate) fn trial_by_estimate(
    proposed: f64,
    h_max: f64,
    t: f64,
    x: &[f64],
    est: &[f64],
    tol: &Tolerances,
) -> Result<f64, StepError> {
    trial_step(proposed, h_max, t, x.len(), |i| {
        (est[i] / (tol.atol + tol.rtol * x[i].abs())).abs()
    })
}

/// The step a variable-step method tries next: its `proposed` step, at most `h_max`, stretched to
/// `h_max` when within 10 % of it (so the stop is landed on rather than a sliver left); or,
/// below 16 ulp of `t`, the underflow error naming the state of the largest `weight`.
pub(crate) fn trial_step(
    proposed: f64,
    h_max: f64,
    t: f64,
    n: usize,
    weight: impl Fn(usize) -> f64,
) -> Result<f64, StepError> {
    let mut h = proposed.min(h_max);
    if h < h_max && h > 0.9 * h_max {
        h = h_max;
    }
    if h <= 16.0 * f64::EPSILON * t.abs() || h < f64::MIN_POSITIVE {
        let state = (0..n)
            .max_by(|&a, &b| weight(a).total_cmp(&weight(b)))
            .unwrap_or(0);
        return Err(StepError::Underflow { t, h, state });
    }
    Ok(h)
}

/// An integration method with its own preallocated buffers.
pub trait Solver: Send {
    /// The method's name (`rk4`, `euler`, `rk45`).
    fn name(&self) -> &'static str;

    /// Its order of accuracy.
    fn order(&self) -> u32;

    /// Advances `x` from `t` by one accepted step of at most `h_max` (exactly `h_max` for a
    /// fixed-step method) and returns the step taken. A step that ends on `t + h_max` returns
    /// `h_max` itself, so the caller can land exactly on its stop.
    fn step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h_max: f64,
        x: &mut [f64],
    ) -> Result<f64, StepError>;

    /// Forgets what the method carries from step to step (the last derivative, the previous
    /// step's polynomial to start Newton from, the step-size history): the state jumped (an
    /// event reset it).
    fn restart(&mut self) {}

    /// Forgets the derivative carried from the last step, keeping the rest: the right-hand side
    /// jumped while the state stayed (a discrete update, a source's new piece).
    fn rhs_changed(&mut self) {
        self.restart();
    }

    /// The state at `t` inside the last accepted step, from the method's own continuous
    /// extension, into `out`; `false` when it has none (the run then interpolates the step's
    /// ends by a cubic Hermite polynomial).
    fn dense_output(&self, _t: f64, _out: &mut [f64]) -> bool {
        false
    }

    /// The work done so far.
    fn stats(&self) -> Stats;
}

/// A solver of the given method for `n` states; `pattern` is the Jacobian's sparsity for an
/// implicit method (the rows of each column; `None`: dense).
pub fn new_solver(
    method: Method,
    n: usize,
    tolerances: Tolerances,
    pattern: Option<Vec<Vec<usize>>>,
) -> Box<dyn Solver> {
    match method {
        Method::Rk4 => Box::new(Rk4::new(n)),
        Method::Euler => Box::new(Euler::new(n)),
        Method::Rk45 => Box::new(Rk45::new(n, tolerances)),
        Method::TrBdf2 => Box::new(TrBdf2::new(n, tolerances, pattern)),
        Method::Radau5 => Box::new(Radau5::new(n, tolerances, pattern)),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn merged_stats_count_both_and_span_both_step_ranges() {
        let mut a = Stats::default();
        let mut b = Stats::default();
        b.accept(0.01);
        b.accept(0.004);
        b.rhs_evaluations = 8;
        // into nothing: b's own range
        a.merge(&b);
        assert_eq!((a.steps_accepted, a.h_min, a.h_max), (2, 0.004, 0.01));
        let mut c = Stats::default();
        c.accept(0.02);
        c.steps_rejected = 1;
        c.rhs_evaluations = 6;
        a.merge(&c);
        assert_eq!((a.steps_accepted, a.steps_rejected), (3, 1));
        assert_eq!((a.h_min, a.h_max, a.rhs_evaluations), (0.004, 0.02, 14));
        // nothing merged in leaves the range alone
        a.merge(&Stats::default());
        assert_eq!((a.steps_accepted, a.h_min, a.h_max), (3, 0.004, 0.02));
    }

    /// ẋ = cos(t) − x: a smooth, non-autonomous test problem with the exact solution
    /// x(t) = (sin t + cos t)/2 + (x0 − 1/2) e^{−t}.
    pub struct Forced;

    impl System for Forced {
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelFault> {
            dx[0] = t.cos() - x[0];
            Ok(())
        }
    }

    pub fn exact(t: f64) -> f64 {
        (t.sin() + t.cos()) / 2.0 + (2.0 - 0.5) * (-t).exp()
    }

    fn error(method: Method, h: f64) -> f64 {
        let mut solver = new_solver(method, 1, Tolerances::default(), None);
        let mut x = [2.0];
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            solver.step(&mut Forced, k as f64 * h, h, &mut x).unwrap();
        }
        (x[0] - exact(n as f64 * h)).abs()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let ratio = error(Method::Rk4, 0.02) / error(Method::Rk4, 0.01);
        assert!(
            (ratio - 16.0).abs() < 1.6,
            "halving h divided the error by {ratio}"
        );
    }

    #[test]
    fn euler_is_first_order() {
        let ratio = error(Method::Euler, 0.002) / error(Method::Euler, 0.001);
        assert!(
            (ratio - 2.0).abs() < 0.2,
            "halving h divided the error by {ratio}"
        );
    }
}
