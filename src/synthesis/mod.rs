//! Control-law synthesis (thesis chapter 3): one module per law.

pub mod damping;
pub mod game;
pub mod h2;
pub mod hinf;
pub mod hybrid;
pub mod impedance;
pub mod lanczos;
pub mod parallel;
pub mod problem;
pub mod robust;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{self as llt, LltRegularization};
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::prelude::ReborrowMut;
use faer::{Mat, MatMut, MatRef, Par, Side};

/// Failures of a law's synthesis (every law: hinf, h2, robust, hybrid, impedance).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthesisError {
    /// A matrix that must be symmetric positive definite was not.
    #[error("synthesis: {stage} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        stage: &'static str,
    },
    /// The Lanczos iteration behind a gamma bound (gamma_min, sqrt(lambda_max P)) met a non-finite value.
    #[error("synthesis: eigenvalues of {stage} failed")]
    Eigen {
        /// Which matrix.
        stage: &'static str,
    },
    /// A matrix that must be invertible was singular to working precision: an LU pivot was zero or
    /// non-finite, or the solution was not finite (gamma at an eigenvalue of A1 - A2 A3^-1 A2^T).
    #[error("synthesis: {stage} is singular (zero or non-finite LU pivot, or non-finite solution) at gamma = {gamma}")]
    Singular {
        /// Which matrix.
        stage: &'static str,
        /// The gamma it was assembled at.
        gamma: f64,
    },
}

/// A slice as a one-column matrix view.
pub(crate) fn col(s: &[f64]) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(s, s.len(), 1)
}

/// The first column of a matrix as a vector.
pub(crate) fn to_vec(m: MatRef<'_, f64>) -> Vec<f64> {
    (0..m.nrows()).map(|k| m[(k, 0)]).collect()
}

/// Eigenvalues of the symmetric part of m, ascending (inertia checks of the saddle systems).
pub(crate) fn sym_eigs(m: MatRef<'_, f64>) -> Vec<f64> {
    let s = (m + m.transpose()) * 0.5;
    let mut e = s.self_adjoint_eigenvalues(Side::Lower).expect("symmetric eigenvalues");
    e.sort_by(|a, b| a.total_cmp(b));
    e
}

// Allocation-free building blocks of the law workspaces (`MemBuffer` sized by the caller).

/// Cholesky factor of the symmetric positive definite `m` in its lower triangle.
pub(crate) fn chol_ws(m: MatMut<'_, f64>, mem: &mut MemBuffer, stage: &'static str) -> Result<(), SynthesisError> {
    llt::cholesky_in_place(m, LltRegularization::default(), Par::Seq, MemStack::new(mem), Default::default())
        .map(|_| ())
        .map_err(|_| SynthesisError::NotPositiveDefinite { stage })
}

/// rhs <- (L L^T)^-1 rhs with L the lower triangle of `l`.
pub(crate) fn chol_solve_ws(l: MatRef<'_, f64>, mut rhs: MatMut<'_, f64>) {
    solve_lower_triangular_in_place(l, rhs.rb_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.transpose(), rhs.rb_mut(), Par::Seq);
}

/// The n x n identity (the allocating reference functions).
pub(crate) fn identity(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// m <- m + f I (its leading square part).
pub(crate) fn add_identity(mut m: MatMut<'_, f64>, f: f64) {
    for k in 0..m.nrows().min(m.ncols()) {
        m[(k, k)] += f;
    }
}

/// Largest singular value by a dense SVD (the law modules' reference functions); where faer's
/// SVD does not converge, sqrt(lambda_max) of the smaller Gram matrix.
pub(crate) fn sigma_max(a: MatRef<'_, f64>, stage: &'static str) -> Result<f64, SynthesisError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(0.0);
    }
    if let Ok(s) = a.singular_values() {
        return Ok(s.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    }
    let g = if a.nrows() >= a.ncols() { a.transpose() * a } else { a * a.transpose() };
    let e = g.self_adjoint_eigenvalues(Side::Lower).map_err(|_| SynthesisError::Eigen { stage })?;
    Ok(e.iter().fold(0.0f64, |m, x| m.max(*x)).max(0.0).sqrt())
}

/// Largest absolute entry (test tolerances relative to a matrix's scale).
#[cfg(test)]
pub(crate) fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut a = 0.0f64;
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            a = a.max(m[(r, c)].abs());
        }
    }
    a
}
