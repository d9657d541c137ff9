//! Finite-difference Jacobians with a known sparsity pattern: the columns that share no row are
//! perturbed together (Curtis, Powell & Reid 1974, greedy grouping), so a Jacobian costs one
//! evaluation per group instead of one per state.

use nalgebra::DMatrix;

use super::{StepError, System, Tolerances};

/// Which rows of each column may be non-zero, and the column groups.
#[derive(Debug, Clone)]
pub struct Pattern {
    /// `rows[j]`: the derivatives that may depend on state `j`.
    rows: Vec<Vec<usize>>,
    /// Groups of columns with disjoint rows.
    groups: Vec<Vec<usize>>,
}

impl Pattern {
    /// The pattern from the rows of each column; `None` means dense.
    pub fn new(n: usize, rows: Option<Vec<Vec<usize>>>) -> Self {
        let rows = rows.unwrap_or_else(|| vec![(0..n).collect(); n]);
        // greedy: each column joins the first group none of whose rows it shares
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut used: Vec<Vec<bool>> = Vec::new();
        for (j, col) in rows.iter().enumerate() {
            let fits = used.iter().position(|u| col.iter().all(|&i| !u[i]));
            let g = fits.unwrap_or_else(|| {
                groups.push(Vec::new());
                used.push(vec![false; n]);
                groups.len() - 1
            });
            groups[g].push(j);
            for &i in col {
                used[g][i] = true;
            }
        }
        Self { rows, groups }
    }

    /// Evaluations a Jacobian costs.
    pub fn groups(&self) -> usize {
        self.groups.len()
    }
}

/// An implicit method's Jacobian: differenced when asked, kept while it serves (Radau5's and
/// CVODE's policy; each method decides when it stops serving).
#[derive(Debug, Clone)]
pub(crate) struct KeptJacobian {
    fd: FiniteDifferences,
    /// ∂f/∂x.
    pub jac: DMatrix<f64>,
    /// Whether `jac` was taken at the current step's start.
    pub current: bool,
    /// Whether `jac` is still worth using.
    pub valid: bool,
}

impl KeptJacobian {
    /// Buffers for `n` states with the sparsity `pattern` (rows of each column; `None`: dense).
    pub fn new(n: usize, pattern: Option<Vec<Vec<usize>>>) -> Self {
        Self {
            fd: FiniteDifferences::new(n, Pattern::new(n, pattern)),
            jac: DMatrix::zeros(n, n),
            current: false,
            valid: false,
        }
    }

    /// A fresh Jacobian at `(t, x)`, its evaluations counted in `stats`; `scratch` (n values)
    /// holds f(t, x) on return.
    pub fn refresh(
        &mut self,
        system: &mut dyn System,
        t: f64,
        x: &[f64],
        tol: &Tolerances,
        scratch: &mut [f64],
        stats: &mut super::Stats,
    ) -> Result<(), StepError> {
        stats.rhs_evaluations += self.fd.fresh(system, t, x, tol, scratch, &mut self.jac)?;
        stats.jacobian_evaluations += 1;
        self.valid = true;
        self.current = true;
        Ok(())
    }
}

/// Buffers for evaluating Jacobians by forward differences.
#[derive(Debug, Clone)]
pub struct FiniteDifferences {
    pattern: Pattern,
    perturbed: Vec<f64>,
    f_perturbed: Vec<f64>,
    steps: Vec<f64>,
}

impl FiniteDifferences {
    /// Buffers for `n` states with `pattern`.
    pub fn new(n: usize, pattern: Pattern) -> Self {
        Self {
            pattern,
            perturbed: vec![0.0; n],
            f_perturbed: vec![0.0; n],
            steps: vec![0.0; n],
        }
    }

    /// `jac = ∂f/∂x` at `(t, x)` differenced against a fresh `f(t, x)` (left in `f_here`), the
    /// perturbation floor `atol/rtol` (at least 1e-8); returns the evaluations spent, that one
    /// included. An implicit method's carried derivative comes from its stage equation and is
    /// only as exact as its Newton iteration, too rough to difference against.
    pub fn fresh(
        &mut self,
        system: &mut dyn System,
        t: f64,
        x: &[f64],
        tol: &Tolerances,
        f_here: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<u64, StepError> {
        let floor = (tol.atol / tol.rtol).max(1e-8);
        system.rhs(t, x, f_here)?;
        Ok(1 + self.evaluate(system, t, x, f_here, |_| floor, jac)?)
    }

    /// `jac = ∂f/∂x` at `(t, x)` where `f0 = f(t, x)`; returns the evaluations spent. The
    /// perturbation of state `j` is `√ε·max(|x_j|, floor_j)`.
    pub fn evaluate(
        &mut self,
        system: &mut dyn System,
        t: f64,
        x: &[f64],
        f0: &[f64],
        floor: impl Fn(usize) -> f64,
        jac: &mut DMatrix<f64>,
    ) -> Result<u64, StepError> {
        let sqrt_eps = f64::EPSILON.sqrt();
        jac.fill(0.0);
        for group in &self.pattern.groups {
            self.perturbed.copy_from_slice(x);
            for &j in group {
                let h = sqrt_eps * x[j].abs().max(floor(j));
                // the perturbed value minus the value: the step actually represented
                self.perturbed[j] = x[j] + h;
                self.steps[j] = self.perturbed[j] - x[j];
            }
            system.rhs(t, &self.perturbed, &mut self.f_perturbed)?;
            for &j in group {
                for &i in &self.pattern.rows[j] {
                    jac[(i, j)] = (self.f_perturbed[i] - f0[i]) / self.steps[j];
                }
            }
        }
        Ok(self.pattern.groups.len() as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::ModelFault;

    #[test]
    fn columns_with_disjoint_rows_share_a_group() {
        // a tridiagonal pattern of 9 columns needs 3 groups
        let rows = (0..9)
            .map(|j: usize| (j.saturating_sub(1)..(j + 2).min(9)).collect())
            .collect();
        assert_eq!(Pattern::new(9, Some(rows)).groups(), 3);
        assert_eq!(Pattern::new(4, None).groups(), 4);
    }

    struct Tridiagonal;
    impl System for Tridiagonal {
        fn rhs(&mut self, _: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ModelFault> {
            let n = x.len();
            for i in 0..n {
                let left = if i > 0 { x[i - 1] } else { 0.0 };
                let right = if i + 1 < n { x[i + 1] } else { 0.0 };
                dx[i] = left * left - 2.0 * x[i] + 3.0 * right;
            }
            Ok(())
        }
    }

    #[test]
    fn the_grouped_jacobian_equals_the_exact_one() {
        let n = 7;
        let rows = (0..n)
            .map(|j: usize| (j.saturating_sub(1)..(j + 2).min(n)).collect())
            .collect();
        let mut fd = FiniteDifferences::new(n, Pattern::new(n, Some(rows)));
        let x: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
        let mut f0 = vec![0.0; n];
        Tridiagonal.rhs(0.0, &x, &mut f0).unwrap();
        let mut jac = DMatrix::zeros(n, n);
        let evals = fd
            .evaluate(&mut Tridiagonal, 0.0, &x, &f0, |_| 1.0, &mut jac)
            .unwrap();
        assert_eq!(evals, 3);
        for i in 0..n {
            for j in 0..n {
                let exact = match j as i64 - i as i64 {
                    -1 => 2.0 * x[j],
                    0 => -2.0,
                    1 => 3.0,
                    _ => 0.0,
                };
                assert!(
                    (jac[(i, j)] - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                    "J[{i},{j}]"
                );
            }
        }
    }
}
