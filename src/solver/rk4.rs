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
        let n = x.len();
        let [k1, k2, k3, k4] = &mut self.k;
        let (k1, k2, k3, k4) = (&mut k1[..n], &mut k2[..n], &mut k3[..n], &mut k4[..n]);
        let stage = &mut self.stage[..n];
        system.rhs(t, x, k1)?;
        along(stage, x, 0.5 * h, k1);
        system.rhs(t + 0.5 * h, stage, k2)?;
        along(stage, x, 0.5 * h, k2);
        system.rhs(t + 0.5 * h, stage, k3)?;
        along(stage, x, h, k3);
        system.rhs(t + h, stage, k4)?;
        let sixth = h / 6.0;
        for ((((xi, a), b), c), d) in x.iter_mut().zip(&*k1).zip(&*k2).zip(&*k3).zip(&*k4) {
            *xi += sixth * (a + 2.0 * b + 2.0 * c + d);
        }
        self.stats.rhs_evaluations += 4;
        self.stats.accept(h);
        Ok(h)
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

/// `stage = x + a·k`, element by element (slices of one length, so that it vectorizes).
fn along(stage: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    for ((s, xi), ki) in stage.iter_mut().zip(x).zip(k) {
        *s = xi + a * ki;
    }
}
