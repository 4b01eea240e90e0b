//! Control-law synthesis (thesis chapter 3): one module per law.

pub mod h2;
pub mod hinf;
pub mod hybrid;
pub mod impedance;
pub mod problem;
pub mod robust;

use faer::{MatRef, Side};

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
