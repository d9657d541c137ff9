//! Events: the zero crossings of the blocks' zero-crossing functions, located inside an accepted
//! step on the method's own continuous extension (rk45's fourth-order one, radau5's collocation
//! polynomial) or, for a method without one, the step's cubic Hermite interpolant (from the
//! states and derivatives at both ends), with the Illinois variant of regula falsi, to 1e-12 s
//! relative.
//!
//! ```text
//!  z(t)  +  .                          the step (t, t+h] was accepted; z changed sign in it:
//!           ' .                        the crossing t* is found on the interpolant, the step
//!  ─────────────*──────────── t        is cut back to t*, a row is logged just before the
//!               t*  .                  event, the event acts (a reset, a stop), a row is
//!                     ' .              logged just after, and the method restarts there.
//! ```

use serde::Serialize;

use crate::solver::Solver;

/// One event, as `summary.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRecord {
    /// Time (s).
    pub t: f64,
    /// The block whose function crossed.
    pub block: String,
    /// The function, `block.name` (`v.reset`, `halt.in`).
    pub signal: String,
    /// `rising` or `falling`.
    pub direction: &'static str,
}

/// The step just taken, interpolated: where events are located and where the rows of an output
/// grid are read. The method's own continuous extension when it has one, else the cubic
/// Hermite polynomial through the states and derivatives at the step's two ends.
#[derive(Debug, Clone)]
pub struct StepInterpolant {
    /// Start of the step (s).
    pub t: f64,
    /// Its length (s).
    pub h: f64,
    /// State and derivative at the start.
    pub x0: Vec<f64>,
    /// Derivative at the start.
    pub f0: Vec<f64>,
    /// Derivative at the end (the state at the end is the run's).
    pub f1: Vec<f64>,
    /// The interpolated state at the last probe.
    pub x: Vec<f64>,
}

impl StepInterpolant {
    /// Buffers for `n` states.
    pub fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            t: 0.0,
            h: 0.0,
            x0: v(),
            f0: v(),
            f1: v(),
            x: v(),
        }
    }

    /// The state at `tau` inside the step that ends at `x1`, into `self.x`: from the method's
    /// own continuous extension when it has one, else the cubic Hermite polynomial through
    /// the step's ends.
    pub fn at(&mut self, tau: f64, x1: &[f64], method: &dyn Solver) {
        if method.dense_output(tau, &mut self.x) {
            return;
        }
        let s = if self.h > 0.0 {
            (tau - self.t) / self.h
        } else {
            1.0
        };
        hermite(s, self.h, &self.x0, &self.f0, x1, &self.f1, &mut self.x);
    }
}

/// The default most events per second of simulated time; more is a chattering (Zeno) run.
pub const DEFAULT_MAX_EVENTS_PER_S: f64 = 1e4;

/// Relative tolerance of a located crossing time.
pub const TIME_TOLERANCE: f64 = 1e-12;

/// The cubic Hermite interpolant of a step of length `h` from `(x0, f0)` to `(x1, f1)` at the
/// fraction `s` of the step, into `out`.
pub fn hermite(s: f64, h: f64, x0: &[f64], f0: &[f64], x1: &[f64], f1: &[f64], out: &mut [f64]) {
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for i in 0..out.len() {
        out[i] = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
    }
}

/// The first time in `(a, b]` where `g` crosses, given `g(a) = ga` and `g(b) = gb` of
/// `crossed` sign; the right end of the final bracket, so that the crossing has happened there.
/// `g` may fail (a block fault at an interpolated point): that ends the search with the error.
pub fn illinois<E>(
    mut g: impl FnMut(f64) -> Result<f64, E>,
    crossed: impl Fn(f64) -> bool,
    (mut a, mut ga): (f64, f64),
    (mut b, mut gb): (f64, f64),
) -> Result<f64, E> {
    let tol = TIME_TOLERANCE * a.abs().max(b.abs()).max(1.0);
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut t = if gb != ga {
            b - gb * (b - a) / (gb - ga)
        } else {
            0.5 * (a + b)
        };
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = g(t)?;
        if crossed(gt) {
            (b, gb) = (t, gt);
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            (a, ga) = (t, gt);
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_on_cubics() {
        // x = t³ − t on [1, 3]
        let x = |t: f64| t * t * t - t;
        let f = |t: f64| 3.0 * t * t - 1.0;
        let mut out = [0.0];
        for s in [0.0, 0.25, 0.7, 1.0] {
            hermite(s, 2.0, &[x(1.0)], &[f(1.0)], &[x(3.0)], &[f(3.0)], &mut out);
            assert!((out[0] - x(1.0 + 2.0 * s)).abs() < 1e-12);
        }
    }

    #[test]
    fn illinois_finds_the_root_to_the_tolerance() {
        let g = |t: f64| Ok::<f64, ()>(t.cos() - 0.5);
        let root = illinois(g, |v| v <= 0.0, (0.0, 0.5), (2.0, 2f64.cos() - 0.5)).unwrap();
        let exact = (0.5f64).acos();
        assert!(root >= exact && root - exact < 1e-11, "{root} vs {exact}");
        // a step function: bisection-like convergence onto the switch
        let step = |t: f64| Ok::<f64, ()>(if t < 0.3 { 1.0 } else { -1.0 });
        let root = illinois(step, |v| v <= 0.0, (0.0, 1.0), (1.0, -1.0)).unwrap();
        assert!((root - 0.3).abs() < 1e-11, "{root}");
    }
}
