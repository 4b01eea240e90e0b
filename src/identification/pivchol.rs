//! Pivoted (rank-revealing) Cholesky `P^T A P = L L^T` of a positive semidefinite matrix with a
//! caller-chosen relative stopping tolerance (faer's fixes it at `m eps`).
//!
//! Blocked: each panel of `NB` columns is factored left-looking against the panel only, with
//! the Schur-complement diagonal kept in a contiguous vector for the pivot search; the trailing
//! matrix then gets one triangular rank-`NB` update (a gemm). The pivot chosen at every step is
//! the largest remaining Schur-complement diagonal, so the result does not depend on the order
//! the matrix comes in (up to ties); a matrix that already is in pivot order needs no swaps.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, Par};

/// Panel width.
const NB: usize = 16;

/// Factors the lower triangle of `a` (m x m) in place: on return, for `k < rank`, column `k`
/// of the lower triangle holds `L[k.., k]` (diagonal included) and `perm[k]` is the index of
/// the row/column of the input that was eliminated at step `k` (`perm` is composed with its
/// input content, which must be a permutation). Stops at the first step whose largest remaining
/// pivot is `<= rel_tol * d_1` (`d_1` the largest diagonal of `a`); returns the rank. `dg` is
/// workspace of length m. The upper triangle and the columns from `rank` on are left in an
/// unspecified state.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)`: NaN counts as not above
pub(crate) fn pivoted_cholesky(mut a: MatMut<'_, f64>, perm: &mut [usize], dg: &mut [f64], rel_tol: f64) -> usize {
    let m = a.nrows();
    assert_eq!(a.ncols(), m);
    assert_eq!(perm.len(), m);
    assert_eq!(dg.len(), m);
    for l in 0..m {
        // A PSD diagonal is >= 0; a rounding residue below zero means zero.
        dg[l] = a[(l, l)].max(0.0);
    }
    let d1 = dg.iter().copied().fold(0.0f64, f64::max);
    if !(d1 > 0.0) || !d1.is_finite() {
        return 0;
    }
    let thr = rel_tol * d1;
    let mut k0 = 0;
    while k0 < m {
        let k1 = (k0 + NB).min(m);
        for k in k0..k1 {
            // Pivot: the largest remaining Schur-complement diagonal.
            let mut p = k;
            for l in k + 1..m {
                if dg[l] > dg[p] {
                    p = l;
                }
            }
            if !(dg[p] > thr) {
                return k;
            }
            if p != k {
                symmetric_swap(a.rb_mut(), k, p);
                dg.swap(k, p);
                perm.swap(k, p);
            }
            // Column k against the panel columns k0..k (earlier panels are already applied):
            // a[k.., k] -= L[k.., k0..k] L[k, k0..k]^T, one matrix-vector product.
            let (left, mut right) = a.rb_mut().split_at_col_mut(k);
            let left = left.rb();
            if k > k0 {
                let lhs = left.submatrix(k, k0, m - k, k - k0);
                let rhs = left.submatrix(k, k0, 1, k - k0).transpose();
                let dst = right.rb_mut().submatrix_mut(k, 0, m - k, 1);
                matmul(dst, Accum::Add, lhs, rhs, -1.0, Par::Seq);
            }
            let col = right.col_mut(0).try_as_col_major_mut().expect("column-major workspace").as_slice_mut();
            // dg[k] is this pivot (same Schur complement, summed in another order).
            let akk = dg[k].sqrt();
            col[k] = akk;
            let inv = 1.0 / akk;
            for (x, d) in col[k + 1..].iter_mut().zip(&mut dg[k + 1..]) {
                *x *= inv;
                *d -= *x * *x;
            }
        }
        if k1 < m {
            let (left, right) = a.rb_mut().split_at_col_mut(k1);
            let panel = left.rb().submatrix(k1, k0, m - k1, k1 - k0);
            let trailing = right.submatrix_mut(k1, 0, m - k1, m - k1);
            triangular::matmul(
                trailing,
                BlockStructure::TriangularLower,
                Accum::Add,
                panel,
                BlockStructure::Rectangular,
                panel.transpose(),
                BlockStructure::Rectangular,
                -1.0,
                Par::Seq,
            );
        }
        k0 = k1;
    }
    m
}

/// Swaps index `k < p` of the symmetric matrix stored in the lower triangle: rows `k`, `p` of
/// the factored columns `0..k`, and rows and columns `k`, `p` of the trailing part.
fn symmetric_swap(mut a: MatMut<'_, f64>, k: usize, p: usize) {
    debug_assert!(k < p);
    let m = a.nrows();
    for c in 0..k {
        let t = a[(k, c)];
        a[(k, c)] = a[(p, c)];
        a[(p, c)] = t;
    }
    let t = a[(k, k)];
    a[(k, k)] = a[(p, p)];
    a[(p, p)] = t;
    for l in k + 1..p {
        let t = a[(l, k)];
        a[(l, k)] = a[(p, l)];
        a[(p, l)] = t;
    }
    for l in p + 1..m {
        let t = a[(l, k)];
        a[(l, k)] = a[(l, p)];
        a[(l, p)] = t;
    }
}
