//! The classic fourth-order Runge–Kutta method (Simulink's ode4).

use super::{Solver, Stats, StepError, System};

/// Classic RK4: `x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
    stats: Stats,
}

impl Rk4 {
    /// Buffers for `n` states.
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
            stats: Stats::default(),
        }
    }
}

impl Solver for Rk4 {
    fn name(&self) -> &'static str {
        "rk4"
    }

    fn order(&self) -> u32 {
        4
    }

    fn step(
        &mut self,
        system: &mut dyn System,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<f64, StepError> {
        let [k1, k2, k3, k4] = &mut self.k;
        let stage = &mut self.stage;
        system.rhs(t, x, k1)?;
        for ((s, xi), ki) in stage.iter_mut().zip(x.iter()).zip(k1.iter()) {
            *s = xi + 0.5 * h * ki;
        }
        system.rhs(t + 0.5 * h, stage, k2)?;
        for ((s, xi), ki) in stage.iter_mut().zip(x.iter()).zip(k2.iter()) {
            *s = xi + 0.5 * h * ki;
        }
        system.rhs(t + 0.5 * h, stage, k3)?;
        for ((s, xi), ki) in stage.iter_mut().zip(x.iter()).zip(k3.iter()) {
            *s = xi + h * ki;
        }
        system.rhs(t + h, stage, k4)?;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.stats.rhs_evaluations += 4;
        self.stats.accept(h);
        Ok(h)
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}
