//! The reference problems of the solver tests and benchmarks (Hairer–Nørsett–Wanner I and II)
//! as ODE systems, and a driver that integrates one from 0 to an end time.
#![allow(dead_code)]

use blocksim::fault::ModelFault;
use blocksim::solver::{Method, Solver, System, Tolerances, new_solver};

/// The Arenstorf orbit: a restricted three-body problem, periodic.
pub struct Arenstorf;
/// Van der Pol with μ = 1000 (stiff relaxation oscillations).
pub struct VanDerPol;
/// Robertson's chemical kinetics (stiff).
pub struct Robertson;
const MU_ARENSTORF: f64 = 0.012277471;
const MU_VDP: f64 = 1000.0;

impl System for Arenstorf {
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
        let (mu, mu1) = (MU_ARENSTORF, 1.0 - MU_ARENSTORF);
        let d1 = ((y[0] + mu).powi(2) + y[1].powi(2)).powf(1.5);
        let d2 = ((y[0] - mu1).powi(2) + y[1].powi(2)).powf(1.5);
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2;
        dy[3] = y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2;
        Ok(())
    }
}

impl System for VanDerPol {
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
        dy[0] = y[1];
        dy[1] = MU_VDP * (1.0 - y[0] * y[0]) * y[1] - y[0];
        Ok(())
    }
}

impl System for Robertson {
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelFault> {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        dy[2] = 3e7 * y[1] * y[1];
        Ok(())
    }
}

/// Integrates from 0 to `t_end`; returns the final state and the solver.
pub fn solve(
    system: &mut dyn System,
    method: Method,
    y0: &[f64],
    t_end: f64,
    rtol: f64,
    atol: f64,
) -> (Vec<f64>, Box<dyn Solver>) {
    let tol = Tolerances {
        rtol,
        atol,
        ..Tolerances::default()
    };
    let mut solver = new_solver(method, y0.len(), tol, None);
    let mut y = y0.to_vec();
    let mut t = 0.0;
    while t < t_end {
        let h_max = t_end - t;
        let h = solver
            .step(system, t, h_max, &mut y)
            .unwrap_or_else(|e| panic!("{} at t = {t}: {e:?}", method.name()));
        t = if h == h_max { t_end } else { t + h };
    }
    (y, solver)
}
