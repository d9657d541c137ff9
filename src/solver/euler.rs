//! Forward Euler (Simulink's ode1), for comparison and for stiff-free quick looks.

use super::{Solver, Stats, StepError, System};

/// Forward Euler: `x⁺ = x + h f(t, x)`.
#[derive(Debug, Clone)]
pub struct Euler {
    k: Vec<f64>,
    stats: Stats,
}

impl Euler {
    /// Buffers for `n` states.
    pub fn new(n: usize) -> Self {
        Self {
            k: vec![0.0; n],
            stats: Stats::default(),
        }
    }
}

impl Solver for Euler {
    fn name(&self) -> &'static str {
        "euler"
    }

    fn order(&self) -> u32 {
        1
    }

    fn step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<f64, StepError> {
        system.rhs(t, x, &mut self.k)?;
        for (xi, ki) in x.iter_mut().zip(&self.k) {
            *xi += h * ki;
        }
        self.stats.rhs_evaluations += 1;
        self.stats.accept(h);
        Ok(h)
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
