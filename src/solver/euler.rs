//! Forward Euler (Simulink's ode1), for comparison and for stiff-free quick looks.

use super::{Solver, System};
use crate::model::ModelFault;

/// Forward Euler: `x⁺ = x + h f(t, x)`.
#[derive(Debug, Clone)]
pub struct Euler {
    k: Vec<f64>,
}

impl Euler {
    /// Buffers for `n` states.
    pub fn new(n: usize) -> Self {
        Self { k: vec![0.0; n] }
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
        fresh: bool,
    ) -> Result<(), ModelFault> {
        system.rhs(t, t, x, &mut self.k, fresh)?;
        for (xi, ki) in x.iter_mut().zip(&self.k) {
            *xi += h * ki;
        }
        Ok(())
    }
}
