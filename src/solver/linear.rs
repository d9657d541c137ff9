//! The implicit methods' linear algebra: the iteration matrix `σ·I − c·J` (σ real or complex)
//! factored in place by LU with partial pivoting, and solved in place.
//!
//! Why not nalgebra's `LU`: it consumes its matrix and allocates its permutation at every
//! factorization, and a stiff method refactors whenever its step changes; here the factors and
//! pivots live in buffers allocated once, so the step loop allocates nothing.

use nalgebra::{ComplexField, DMatrix};

use super::StepError;

/// The LU factors of an `n × n` iteration matrix, in buffers reused across factorizations.
#[derive(Debug, Clone)]
pub(crate) struct Factored<T> {
    /// `L` (unit lower, below the diagonal) and `U` (on and above it), rows permuted.
    lu: DMatrix<T>,
    /// `pivots[k]`: the row swapped with row `k` at elimination step `k`.
    pivots: Vec<usize>,
}

impl<T> Factored<T>
where
    T: ComplexField<RealField = f64> + Copy,
{
    /// Buffers for `n × n`.
    pub fn new(n: usize) -> Self {
        Self {
            lu: DMatrix::from_element(n, n, T::zero()),
            pivots: vec![0; n],
        }
    }

    /// Factors `sigma·I − c·jac`; [`StepError::Singular`] at `t` names the state (column)
    /// whose pivot is zero or not finite.
    pub fn factor(
        &mut self,
        sigma: T,
        c: f64,
        jac: &DMatrix<f64>,
        t: f64,
    ) -> Result<(), StepError> {
        let n = jac.nrows();
        for j in 0..n {
            for i in 0..n {
                let shift = if i == j { sigma } else { T::zero() };
                self.lu[(i, j)] = shift - T::from_real(c * jac[(i, j)]);
            }
        }
        let a = &mut self.lu;
        for k in 0..n {
            // the largest entry of column k at or below the diagonal
            let mut p = k;
            let mut largest = a[(k, k)].modulus();
            for i in k + 1..n {
                let m = a[(i, k)].modulus();
                if m > largest {
                    (p, largest) = (i, m);
                }
            }
            if largest == 0.0 || !largest.is_finite() {
                return Err(StepError::Singular { t, state: k });
            }
            self.pivots[k] = p;
            if p != k {
                a.swap_rows(k, p);
            }
            let pivot = a[(k, k)];
            for i in k + 1..n {
                a[(i, k)] /= pivot;
            }
            for j in k + 1..n {
                let akj = a[(k, j)];
                if akj == T::zero() {
                    continue;
                }
                for i in k + 1..n {
                    let l = a[(i, k)];
                    a[(i, j)] -= l * akj;
                }
            }
        }
        Ok(())
    }

    /// Solves `A·x = b` in place with the last factors.
    pub fn solve(&self, b: &mut [T]) {
        let (a, n) = (&self.lu, self.pivots.len());
        for k in 0..n {
            b.swap(k, self.pivots[k]);
        }
        for j in 0..n {
            let bj = b[j];
            for i in j + 1..n {
                b[i] -= a[(i, j)] * bj;
            }
        }
        for j in (0..n).rev() {
            b[j] /= a[(j, j)];
            let bj = b[j];
            for i in 0..j {
                b[i] -= a[(i, j)] * bj;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    #[test]
    fn a_zero_pivot_names_its_state() {
        // 2·I − J is singular in its second state
        let jac = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let mut f = Factored::new(2);
        let err = f.factor(2.0, 1.0, &jac, 1.5).unwrap_err();
        assert_eq!(err, StepError::Singular { t: 1.5, state: 1 });
        assert!(f.factor(3.0, 1.0, &jac, 0.0).is_ok());
        let nan = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(Factored::new(1).factor(1.0, 1.0, &nan, 0.0).is_err());
    }

    /// The residual `‖(σI − cJ)x − b‖` of the solution.
    fn residual<T: ComplexField<RealField = f64> + Copy>(
        sigma: T,
        c: f64,
        jac: &DMatrix<f64>,
        b: &[T],
    ) -> f64 {
        let n = jac.nrows();
        let mut f = Factored::new(n);
        f.factor(sigma, c, jac, 0.0).unwrap();
        let mut x = b.to_vec();
        f.solve(&mut x);
        (0..n)
            .map(|i| {
                let row: T = (0..n)
                    .map(|j| {
                        let shift = if i == j { sigma } else { T::zero() };
                        (shift - T::from_real(c * jac[(i, j)])) * x[j]
                    })
                    .fold(T::zero(), |s, v| s + v);
                (row - b[i]).modulus()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn it_solves_real_and_complex_systems_that_need_pivoting() {
        // a zero on the first diagonal entry forces a row swap
        let jac = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.5, -3.0, 0.0, 1.0, 4.0, 1.0, -2.0]);
        assert!(residual(1.0, 1.0, &jac, &[1.0, -2.0, 0.5]) < 1e-14);
        let sigma = Complex::new(2.0, -1.5);
        let b = [
            Complex::new(1.0, 2.0),
            Complex::new(-0.5, 0.0),
            Complex::new(0.0, 3.0),
        ];
        assert!(residual(sigma, 0.7, &jac, &b) < 1e-14);
    }
}
