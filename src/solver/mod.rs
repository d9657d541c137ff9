//! Fixed-step solvers behind one [`Solver`] trait, so an adaptive method can be added later.
//!
//! A solver advances `x` by one step `h` from `t` by calling [`System::rhs`] at its stages.
//! Every stage of a step is told the step's start time `t_step` (see the left-limit rule in
//! [`crate::blocks`]); time itself is computed by the caller as `t0 + n·h`, never accumulated.

mod euler;
mod rk4;

pub use euler::Euler;
pub use rk4::Rk4;

use crate::diagram::Method;
use crate::model::ModelFault;

/// A first-order ODE system `ẋ = f(t, x)` as a solver sees it.
pub trait System {
    /// Evaluates `dx = f(t, x)` at a stage of the step that starts at `t_step`. `fresh` tells
    /// that the system's outputs were already evaluated at exactly `(t, x)` (the major step's
    /// evaluation) and need not be recomputed.
    fn rhs(
        &mut self,
        t: f64,
        t_step: f64,
        x: &[f64],
        dx: &mut [f64],
        fresh: bool,
    ) -> Result<(), ModelFault>;
}

/// A fixed-step integration method with its own preallocated stage buffers.
pub trait Solver: Send {
    /// The method's name (`rk4`, `euler`).
    fn name(&self) -> &'static str;

    /// Its order of accuracy.
    fn order(&self) -> u32;

    /// Advances `x` from `t` to `t + h`. `fresh`: see [`System::rhs`].
    fn step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        x: &mut [f64],
        fresh: bool,
    ) -> Result<(), ModelFault>;
}

/// A solver of the given method for `n` states.
pub fn new_solver(method: Method, n: usize) -> Box<dyn Solver> {
    match method {
        Method::Rk4 => Box::new(Rk4::new(n)),
        Method::Euler => Box::new(Euler::new(n)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = cos(t) − x: a smooth, non-autonomous test problem with the exact solution
    /// x(t) = (sin t + cos t)/2 + (x0 − 1/2) e^{−t}.
    struct Forced;

    impl System for Forced {
        fn rhs(
            &mut self,
            t: f64,
            _: f64,
            x: &[f64],
            dx: &mut [f64],
            _: bool,
        ) -> Result<(), ModelFault> {
            dx[0] = t.cos() - x[0];
            Ok(())
        }
    }

    fn exact(t: f64) -> f64 {
        (t.sin() + t.cos()) / 2.0 + (2.0 - 0.5) * (-t).exp()
    }

    fn error(method: Method, h: f64) -> f64 {
        let mut solver = new_solver(method, 1);
        let mut x = [2.0];
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            solver
                .step(&mut Forced, k as f64 * h, h, &mut x, false)
                .unwrap();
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
