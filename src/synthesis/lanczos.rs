//! The largest eigenvalue of a symmetric positive semidefinite matrix, or the largest singular
//! value of a matrix, by Lanczos iteration with full reorthogonalization: what the laws need of
//! their gamma bounds (gamma_min, sqrt(lambda_max P)), without a full eigenvalue decomposition
//! at every sample (docs/results.md, "Per-sample cost of the controller").
//!
//! The iteration starts from a fixed pseudo-random vector, so on one machine the result is a
//! function of the matrix alone (a restored FMU state gives the same torques); the products run
//! through faer's matmul, which picks its SIMD kernels at run time, so another CPU may round
//! differently (docs/results.md, "Figures that hang on rounding"). The Ritz value theta_j, the
//! largest eigenvalue of the Lanczos tridiagonal T_j (by Laguerre's method from above), never
//! exceeds lambda_max and is accepted once the residual of its Ritz vector,
//! |beta_j s_j| = |A u - theta u| (s_j the last entry of T_j's unit eigenvector), is below
//! `TOL` theta: some eigenvalue of A is then within `TOL` theta of theta (Krylov-Weinstein),
//! and the top one by far the likeliest from a start with every eigenvector in it; in practice
//! the error is of order the residual squared over the gap. At an invariant subspace
//! (beta_j = 0) or after as many steps as the dimension, T_j holds the eigenvalues exactly.
//! Tested against the dense eigenvalue decomposition in this module and in every law's tests.
//!
//! A warm start ([`Start::Warm`], the controller's `lanczos_warm_start`) begins from the Ritz
//! vector of the previous sample's matrix, mixed with the fixed vector in a proportion
//! [`WARM_MIX`]: the operators change little from one sample to the next, so the iteration
//! converges in fewer steps (13 and 10 instead of 21 and 17 for the 3-RPR's two bounds at
//! horizon 20, 180 dimensions), while every eigenvector keeps a share of the start
//! (were the previous top eigenvector now a lower one, an iteration from it alone could accept
//! that lower eigenvalue; with the mix its residual stays above the tolerance unless the two
//! eigenvalues are within about `TOL / WARM_MIX` sqrt(dim) of each other, 1.3e-7 of them at
//! dim 180, and then the value accepted is off by at most that). The result is the same largest
//! eigenvalue to the tolerance, not the same bits.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use super::SynthesisError;

/// Relative residual at which the Ritz value is accepted.
const TOL: f64 = 1e-14;

/// Weight of the fixed start vector in a warm start (docs of the module).
pub const WARM_MIX: f64 = 1e-6;

/// Where an iteration starts.
#[derive(Clone, Copy, Debug)]
pub enum Start<'a> {
    /// The fixed pseudo-random vector: the result is a function of the matrix alone.
    Fixed,
    /// A previous Ritz vector (of the operator's dimension; a zero, short or non-finite one
    /// falls back to the fixed start), mixed with the fixed vector by [`WARM_MIX`].
    Warm(&'a [f64]),
}

/// Workspace for matrices of at most `dim` rows and columns (allocated once, none per call).
#[derive(Clone, Debug)]
pub struct LargestEigen {
    /// The Lanczos vectors, one per column (dim x dim).
    basis: Mat<f64>,
    /// The operator applied to the current vector, then the next residual (dim x 1).
    w: Mat<f64>,
    /// A^T v of a Gram operator (dim x 1).
    half: Mat<f64>,
    /// Reorthogonalization coefficients (dim x 1).
    coef: Mat<f64>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    /// Inverse iteration on T_j and its elimination (dim each).
    x: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    /// Lanczos steps of the last call (tests, benchmarks).
    steps: usize,
    /// The Ritz value of the last call (for [`LargestEigen::ritz_vector`]).
    theta: f64,
}

/// The operator the iteration applies: A itself, or the smaller Gram matrix of A.
#[derive(Clone, Copy)]
enum Operator<'a> {
    Symmetric(MatRef<'a, f64>),
    /// A^T A (A has at least as many rows as columns).
    GramOfColumns(MatRef<'a, f64>),
    /// A A^T (A has more columns than rows).
    GramOfRows(MatRef<'a, f64>),
    /// A - Z^T Z (A symmetric, Z with as many columns as A).
    MinusGram(MatRef<'a, f64>, MatRef<'a, f64>),
}

impl Operator<'_> {
    fn dim(&self) -> usize {
        match self {
            Operator::Symmetric(a) | Operator::GramOfColumns(a) | Operator::MinusGram(a, _) => a.ncols(),
            Operator::GramOfRows(a) => a.nrows(),
        }
    }

    /// out <- Op v, with `half` the intermediate of a Gram operator.
    fn apply(&self, v: &[f64], half: &mut [f64], out: &mut [f64]) {
        match *self {
            Operator::Symmetric(a) => gemv(a, v, out),
            Operator::GramOfColumns(a) => {
                let h = &mut half[..a.nrows()];
                gemv(a, v, h);
                gemv_t(a, h, out);
            }
            Operator::GramOfRows(a) => {
                let h = &mut half[..a.ncols()];
                gemv_t(a, v, h);
                gemv(a, h, out);
            }
            Operator::MinusGram(a, z) => {
                let h = &mut half[..z.nrows()];
                gemv(z, v, h);
                gemv(a, v, out);
                matvec(out, Accum::Add, z.transpose(), h, -1.0);
            }
        }
    }
}

/// out <- accum out + alpha a x, by faer's matrix-vector kernel (it dispatches to the
/// machine's SIMD at run time; this crate's own loops are compiled for the baseline target).
fn matvec(out: &mut [f64], accum: Accum, a: MatRef<'_, f64>, x: &[f64], alpha: f64) {
    let (n, m) = (out.len(), x.len());
    matmul(MatMut::from_column_major_slice_mut(out, n, 1), accum, a, MatRef::from_column_major_slice(x, m, 1), alpha, Par::Seq);
}

/// out <- a x.
fn gemv(a: MatRef<'_, f64>, x: &[f64], out: &mut [f64]) {
    matvec(out, Accum::Replace, a, x, 1.0);
}

/// out <- a^T x.
fn gemv_t(a: MatRef<'_, f64>, x: &[f64], out: &mut [f64]) {
    matvec(out, Accum::Replace, a.transpose(), x, 1.0);
}

/// x . y with eight partial sums (a single running sum is bound by the latency of the adds).
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (xc, yc) = (x[..n].chunks_exact(8), y[..n].chunks_exact(8));
    let tail: f64 = xc.remainder().iter().zip(yc.remainder()).map(|(a, b)| a * b).sum();
    let mut acc = [0.0f64; 8];
    for (a, b) in xc.zip(yc) {
        for q in 0..8 {
            acc[q] += a[q] * b[q];
        }
    }
    acc.iter().sum::<f64>() + tail
}

impl LargestEigen {
    /// A workspace for matrices of at most `dim` rows and columns.
    pub fn new(dim: usize) -> Self {
        let d = dim.max(1);
        LargestEigen {
            basis: Mat::zeros(d, d),
            w: Mat::zeros(d, 1),
            half: Mat::zeros(d, 1),
            coef: Mat::zeros(d, 1),
            alpha: vec![0.0; d],
            beta: vec![0.0; d],
            x: vec![0.0; d],
            diag: vec![0.0; d],
            upper: vec![0.0; d],
            steps: 0,
            theta: 0.0,
        }
    }

    /// The largest dimension this workspace takes.
    pub fn capacity(&self) -> usize {
        self.basis.nrows()
    }

    /// Lanczos steps of the last call.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// lambda_max of the symmetric positive semidefinite `a` (only its values are read, both
    /// triangles: `a` must be symmetric).
    pub fn lambda_max(&mut self, a: MatRef<'_, f64>, stage: &'static str) -> Result<f64, SynthesisError> {
        self.lambda_max_from(a, Start::Fixed, stage)
    }

    /// [`LargestEigen::lambda_max`] from a given start.
    pub fn lambda_max_from(&mut self, a: MatRef<'_, f64>, start: Start<'_>, stage: &'static str) -> Result<f64, SynthesisError> {
        assert_eq!(a.nrows(), a.ncols(), "lambda_max of a square matrix");
        self.run(Operator::Symmetric(a), start, stage)
    }

    /// lambda_max(a - z^T z) of the symmetric `a` (a Schur complement: positive semidefinite
    /// where it is one in exact arithmetic; rounding can make a zero one slightly negative).
    pub fn lambda_max_minus_gram(
        &mut self,
        a: MatRef<'_, f64>,
        z: MatRef<'_, f64>,
        stage: &'static str,
    ) -> Result<f64, SynthesisError> {
        self.lambda_max_minus_gram_from(a, z, Start::Fixed, stage)
    }

    /// [`LargestEigen::lambda_max_minus_gram`] from a given start.
    pub fn lambda_max_minus_gram_from(
        &mut self,
        a: MatRef<'_, f64>,
        z: MatRef<'_, f64>,
        start: Start<'_>,
        stage: &'static str,
    ) -> Result<f64, SynthesisError> {
        assert_eq!(a.nrows(), a.ncols(), "lambda_max of a square matrix");
        assert_eq!(z.ncols(), a.ncols(), "{stage}: z and a differ in columns");
        assert!(z.nrows() <= self.capacity(), "{stage}: larger than the workspace");
        self.run(Operator::MinusGram(a, z), start, stage)
    }

    /// The unit Ritz vector of the last call's Ritz value into `out`, which is as long as that
    /// call's operator's dimension: the warm start of the next sample's call.
    pub fn ritz_vector(&mut self, out: &mut [f64]) {
        let m = self.steps;
        let k = out.len();
        if m == 0 {
            out.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        if m == 1 {
            self.x[0] = 1.0;
        } else {
            self.last_ritz_entry(m, self.theta);
        }
        gemv(self.basis.as_ref().submatrix(0, 0, k, m), &self.x[..m], out);
    }

    /// sigma_max(a), as sqrt(lambda_max) of its smaller Gram matrix, applied without forming it
    /// (0 for an empty `a`).
    pub fn sigma_max(&mut self, a: MatRef<'_, f64>, stage: &'static str) -> Result<f64, SynthesisError> {
        let op = if a.nrows() >= a.ncols() { Operator::GramOfColumns(a) } else { Operator::GramOfRows(a) };
        assert!(a.nrows().max(a.ncols()) <= self.capacity(), "{stage}: larger than the workspace");
        Ok(self.run(op, Start::Fixed, stage)?.max(0.0).sqrt())
    }

    fn run(&mut self, op: Operator<'_>, start: Start<'_>, stage: &'static str) -> Result<f64, SynthesisError> {
        let k = op.dim();
        assert!(k <= self.capacity(), "{stage}: larger than the workspace");
        self.steps = 0;
        self.theta = 0.0;
        if k == 0 {
            return Ok(0.0);
        }
        start_vector(self.basis.as_mut().submatrix_mut(0, 0, k, 1));
        if let Start::Warm(warm) = start {
            mix_warm_start(warm, &mut self.basis.col_as_slice_mut(0)[..k]);
        }
        let mut theta = 0.0f64;
        for j in 0..k {
            self.steps = j + 1;
            let alpha = {
                let done = self.basis.as_ref().submatrix(0, 0, k, j + 1);
                let w = &mut self.w.col_as_slice_mut(0)[..k];
                let v = &self.basis.col_as_slice(j)[..k];
                op.apply(v, self.half.col_as_slice_mut(0), w);
                let alpha = dot(v, w);
                // full reorthogonalization against every Lanczos vector, twice (CGS2): it
                // subsumes the three-term recurrence
                let c = &mut self.coef.col_as_slice_mut(0)[..j + 1];
                for _ in 0..2 {
                    gemv_t(done, w, c);
                    matvec(w, Accum::Add, done, c, -1.0);
                }
                alpha
            };
            let w = &self.w.col_as_slice(0)[..k];
            let beta = dot(w, w).sqrt();
            if !alpha.is_finite() || !beta.is_finite() {
                return Err(SynthesisError::Eigen { stage });
            }
            self.alpha[j] = alpha;
            self.beta[j] = beta;
            theta = largest_tridiagonal(&self.alpha[..=j], &self.beta[..j], theta);
            let scale = theta.abs().max(f64::MIN_POSITIVE);
            if j + 1 == k || beta <= f64::EPSILON * scale {
                break; // the Krylov space is invariant (or all of it): T_j's eigenvalues are A's
            }
            if (beta * self.last_ritz_entry(j + 1, theta)).abs() <= TOL * scale {
                break;
            }
            let (w, next) = (&self.w.col_as_slice(0)[..k], &mut self.basis.col_as_slice_mut(j + 1)[..k]);
            next.iter_mut().zip(w).for_each(|(n, w)| *n = w / beta);
        }
        self.theta = theta;
        Ok(theta)
    }

    /// The last entry of the unit eigenvector of T_m (alpha, beta) for its eigenvalue theta, by
    /// two steps of inverse iteration (tridiagonal elimination with partial pivoting is not
    /// needed: a zero pivot is replaced by a tiny one, the usual guard of inverse iteration).
    fn last_ritz_entry(&mut self, m: usize, theta: f64) -> f64 {
        let (a, b) = (&self.alpha[..m], &self.beta[..m - 1]);
        let tiny = f64::EPSILON * theta.abs().max(f64::MIN_POSITIVE);
        let x = &mut self.x[..m];
        x.iter_mut().for_each(|v| *v = 1.0);
        for _ in 0..2 {
            // (T - theta I) x_new = x: forward elimination, then back substitution
            let (d, u) = (&mut self.diag[..m], &mut self.upper[..m]);
            d[0] = a[0] - theta;
            for r in 1..m {
                if d[r - 1].abs() < tiny {
                    d[r - 1] = tiny;
                }
                let l = b[r - 1] / d[r - 1];
                d[r] = a[r] - theta - l * b[r - 1];
                x[r] -= l * x[r - 1];
            }
            if d[m - 1].abs() < tiny {
                d[m - 1] = tiny;
            }
            u[..m - 1].copy_from_slice(b);
            x[m - 1] /= d[m - 1];
            for r in (0..m - 1).rev() {
                x[r] = (x[r] - u[r] * x[r + 1]) / d[r];
            }
            let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !norm.is_finite() || norm == 0.0 {
                return 1.0; // no estimate: keep iterating
            }
            x.iter_mut().for_each(|v| *v /= norm);
        }
        x[m - 1]
    }
}

/// A fixed unit vector with no structure (so no eigenvector of a structured matrix is
/// orthogonal to it by construction): a xorshift sequence in [-1, 1).
fn start_vector(mut v: MatMut<'_, f64>) {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut norm = 0.0;
    for r in 0..v.nrows() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let x = (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
        v[(r, 0)] = x;
        norm += x * x;
    }
    let norm = norm.sqrt();
    for r in 0..v.nrows() {
        v[(r, 0)] /= norm;
    }
}

/// v <- (warm / |warm| + WARM_MIX v) normalized, for the fixed unit start `v`; `v` unchanged
/// unless `warm` has its length and a finite, nonzero norm.
fn mix_warm_start(warm: &[f64], v: &mut [f64]) {
    if warm.len() != v.len() {
        return;
    }
    let norm = dot(warm, warm).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return;
    }
    v.iter_mut().zip(warm).for_each(|(v, w)| *v = w / norm + WARM_MIX * *v);
    let mixed = dot(v, v).sqrt();
    v.iter_mut().for_each(|v| *v /= mixed);
}

/// The largest eigenvalue of the symmetric tridiagonal T_m of diagonal `a` and off-diagonal `b`,
/// given theta_m-1 = lambda_max(T_m-1) (any value for m = 1): Laguerre's method on the
/// characteristic polynomial p from the upper bound max(theta_m-1, a_m) + |b_m-1| (Weyl: T_m is
/// blockdiag(T_m-1, a_m) plus a perturbation of norm |b_m-1|). From above the largest root of a
/// polynomial with real roots Laguerre's iterates decrease monotonically to it, cubically near
/// it (Newton's would crawl there by a factor 1 - 1/m per step while far). G = p'/p and
/// H = -(p'/p)' come from the pivots d_r of T_m - x I and their derivatives.
fn largest_tridiagonal(a: &[f64], b: &[f64], previous: f64) -> f64 {
    let m = a.len();
    if m == 1 {
        return a[0];
    }
    let mut x = previous.max(a[m - 1]) + b[m - 2].abs();
    let mf = m as f64;
    for _ in 0..60 {
        // d_r = a_r - x - b_r-1^2 / d_r-1, with d_r' and d_r''; G = sum d'/d, H = sum (d'/d)^2 - d''/d
        let (mut d, mut d1, mut d2) = (a[0] - x, -1.0, 0.0);
        let (mut g, mut h) = (d1 / d, (d1 / d) * (d1 / d));
        for r in 1..m {
            let bb = b[r - 1] * b[r - 1];
            let (p, p2) = (1.0 / d, 1.0 / (d * d));
            let n2 = bb * (d2 * p2 - 2.0 * d1 * d1 * p2 * p);
            let n1 = -1.0 + bb * d1 * p2;
            d = a[r] - x - bb * p;
            d1 = n1;
            d2 = n2;
            let q = d1 / d;
            g += q;
            h += q * q - d2 / d;
        }
        // Laguerre: x - m / (G + sqrt((m - 1)(m H - G^2))) with G > 0 above the spectrum; G < 0
        // only once rounding has put x below the root (then x is within rounding of it)
        let step = mf / (g + ((mf - 1.0) * (mf * h - g * g)).max(0.0).sqrt());
        if !step.is_finite() || step <= 0.0 || g <= 0.0 {
            break; // at a root to working precision (a zero pivot), or rounding at convergence
        }
        x -= step;
        if step <= 2.0 * f64::EPSILON * x.abs() {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn dense_lambda_max(a: MatRef<'_, f64>) -> f64 {
        *crate::synthesis::sym_eigs(a).last().unwrap()
    }

    fn random(rng: &mut Rng, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| rng.normal())
    }

    #[test]
    fn the_largest_eigenvalue_matches_the_dense_decomposition() {
        // Gram matrices of random matrices of every shape and rank (rank-deficient ones reach an
        // invariant subspace before the dimension), graded spectra, and clustered tops: 1e-13.
        let mut rng = Rng::new(7);
        let mut ws = LargestEigen::new(120);
        for &(n, rank, grade) in
            &[(1, 1, 0.0), (5, 5, 0.0), (60, 60, 0.0), (90, 90, 3.0), (90, 12, 0.0), (120, 40, 6.0), (90, 90, 0.0)]
        {
            let g = random(&mut rng, n, rank);
            let d =
                Mat::<f64>::from_fn(rank, rank, |r, c| if r == c { 10f64.powf(-grade * r as f64 / rank as f64) } else { 0.0 });
            let a = &g * &d * g.transpose();
            let a = (&a + a.transpose()) * 0.5;
            let want = dense_lambda_max(a.as_ref());
            let got = ws.lambda_max(a.as_ref(), "test").unwrap();
            assert!((got - want).abs() <= 1e-13 * want, "n {n} rank {rank}: {got:e} vs {want:e} ({} steps)", ws.steps());
            println!("n {n} rank {rank} grade {grade}: {} Lanczos steps, relative error {:.1e}", ws.steps(), (got - want) / want);
        }
    }

    #[test]
    fn the_largest_singular_value_matches_the_dense_svd_for_both_shapes() {
        let mut rng = Rng::new(11);
        let mut ws = LargestEigen::new(90);
        for &(r, c) in &[(90, 90), (30, 90), (90, 30), (1, 7), (7, 1)] {
            let a = random(&mut rng, r, c);
            let want = a.singular_values().unwrap()[0];
            let got = ws.sigma_max(a.as_ref(), "test").unwrap();
            assert!((got - want).abs() <= 1e-13 * want, "{r}x{c}: {got:e} vs {want:e}");
        }
        assert_eq!(ws.sigma_max(Mat::<f64>::zeros(0, 4).as_ref(), "empty").unwrap(), 0.0);
        assert_eq!(ws.sigma_max(Mat::<f64>::zeros(5, 4).as_ref(), "zero").unwrap(), 0.0);
    }

    #[test]
    fn a_repeated_top_eigenvalue_and_the_identity_are_exact() {
        let mut ws = LargestEigen::new(40);
        let i = Mat::<f64>::identity(40, 40) * 3.0;
        assert!((ws.lambda_max(i.as_ref(), "I").unwrap() - 3.0).abs() <= 1e-15 * 3.0);
        assert_eq!(ws.steps(), 1, "the start vector is an eigenvector of 3 I");
        let d = Mat::<f64>::from_fn(40, 40, |r, c| {
            if r == c {
                if r < 5 {
                    2.0
                } else {
                    1.0 / (1.0 + r as f64)
                }
            } else {
                0.0
            }
        });
        assert!((ws.lambda_max(d.as_ref(), "d").unwrap() - 2.0).abs() <= 1e-14 * 2.0);
    }

    #[test]
    fn the_schur_complement_matches_the_dense_decomposition() {
        // lambda_max(A - Z^T Z) as gamma_min uses it, A positive definite: Z small (a positive
        // result), Z of A's size (cancellation), Z large (an indefinite or negative definite
        // result). The rounding of applying A - Z^T Z is of order eps (|A| + |Z|^2), the bound's
        // unit here; 1e-13 of it leaves room for 90 steps of reorthogonalized products.
        let mut rng = Rng::new(13);
        let mut ws = LargestEigen::new(90);
        for &(n, k, zscale) in &[(30, 3, 0.1), (60, 6, 1.0), (90, 9, 1.0), (40, 40, 0.5), (40, 40, 3.0), (20, 25, 10.0)] {
            let g = random(&mut rng, n, n);
            let a = &g * g.transpose() * (1.0 / n as f64) + Mat::<f64>::identity(n, n) * 0.01;
            let a = (&a + a.transpose()) * 0.5;
            let z = random(&mut rng, k, n) * zscale;
            let s = &a - z.transpose() * &z;
            let s = (&s + s.transpose()) * 0.5;
            let want = dense_lambda_max(s.as_ref());
            let got = ws.lambda_max_minus_gram(a.as_ref(), z.as_ref(), "test").unwrap();
            let unit = dense_lambda_max(a.as_ref()) + z.singular_values().unwrap()[0].powi(2);
            assert!((got - want).abs() <= 1e-13 * unit, "n {n} k {k} |Z| {zscale}: {got:e} vs {want:e} (unit {unit:e})");
        }
    }

    #[test]
    fn a_near_cluster_at_the_top_is_resolved_to_its_spread() {
        // top eigenvalues 2 and 2 (1 - 1e-8) (and 2 (1 - 1e-6)) over a decaying rest: the residual
        // test cannot tell the two apart, but the result lies in the cluster, never above it.
        let n = 60;
        let top = [2.0, 2.0 * (1.0 - 1e-8), 2.0 * (1.0 - 1e-6)];
        let d = Mat::<f64>::from_fn(n, n, |r, c| match (r == c, r < 3) {
            (true, true) => top[r],
            (true, false) => 1.0 / (1.0 + r as f64),
            _ => 0.0,
        });
        // a random orthogonal basis, so that the start vector is not aligned with the axes
        let mut rng = Rng::new(17);
        let q = random(&mut rng, n, n).qr().compute_Q();
        let a = &q * &d * q.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let got = LargestEigen::new(n).lambda_max(a.as_ref(), "cluster").unwrap();
        let cluster = 2.0 * (1.0 - 1e-8) * (1.0 - 1e-14)..=2.0 * (1.0 + 1e-14);
        assert!(cluster.contains(&got), "{got:.17e}");
    }

    /// Q diag(top, rest) Q^T with Q a random orthogonal basis (so no axis is an eigenvector).
    fn with_spectrum(rng: &mut Rng, eigenvalues: &[f64]) -> (Mat<f64>, Mat<f64>) {
        let n = eigenvalues.len();
        let q = random(rng, n, n).qr().compute_Q();
        let d = Mat::<f64>::from_fn(n, n, |r, c| if r == c { eigenvalues[r] } else { 0.0 });
        let a = &q * &d * q.transpose();
        ((&a + a.transpose()) * 0.5, q)
    }

    #[test]
    fn a_warm_start_from_the_last_ritz_vector_converges_in_fewer_steps_to_the_same_value() {
        // A, then A + 1e-4 E (a sample later): from A's Ritz vector the iteration reaches
        // lambda_max(A + 1e-4 E) to 1e-13, as the fixed start and the dense decomposition do, in
        // fewer steps; the Ritz vector is a unit eigenvector to the tolerance
        let mut rng = Rng::new(23);
        let n = 120;
        let g = random(&mut rng, n, n);
        let grade = Mat::<f64>::from_fn(n, n, |r, c| if r == c { 10f64.powf(-6.0 * r as f64 / n as f64) } else { 0.0 });
        let a = &g * &grade * g.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let e = random(&mut rng, n, n);
        let moved = &a + (&e + e.transpose()) * (0.5e-4 * dense_lambda_max(a.as_ref()) / n as f64);
        let mut ws = LargestEigen::new(n);
        let theta = ws.lambda_max(a.as_ref(), "A").unwrap();
        let mut u = vec![0.0; n];
        ws.ritz_vector(&mut u);
        let au = &a * MatRef::from_column_major_slice(&u, n, 1);
        let residual = (0..n).map(|r| (au[(r, 0)] - theta * u[r]).powi(2)).sum::<f64>().sqrt();
        assert!(residual <= 1e-12 * theta, "residual {residual:e}");
        assert!((u.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() <= 1e-12);
        let fixed = ws.lambda_max(moved.as_ref(), "fixed").unwrap();
        let fixed_steps = ws.steps();
        let warm = ws.lambda_max_from(moved.as_ref(), Start::Warm(&u), "warm").unwrap();
        let want = dense_lambda_max(moved.as_ref());
        assert!((warm - want).abs() <= 1e-13 * want && (fixed - want).abs() <= 1e-13 * want, "{warm} {fixed} {want}");
        assert!(ws.steps() < fixed_steps, "warm {} steps, fixed {fixed_steps}", ws.steps());
        println!("warm start: {} Lanczos steps, fixed start {fixed_steps}", ws.steps());
    }

    #[test]
    fn a_warm_start_on_a_lower_eigenvector_still_finds_the_top() {
        // the previous top eigenvector is now the second one (eigenvalues crossed): the share
        // of the fixed start keeps the top one in the Krylov space, and it is found
        let mut rng = Rng::new(29);
        let n = 60;
        let spectrum: Vec<f64> = (0..n).map(|r| if r == 0 { 2.0 } else { 1.0 / r as f64 }).collect();
        let (a, q) = with_spectrum(&mut rng, &spectrum);
        let second: Vec<f64> = (0..n).map(|r| q[(r, 1)]).collect();
        let mut ws = LargestEigen::new(n);
        let got = ws.lambda_max_from(a.as_ref(), Start::Warm(&second), "crossed").unwrap();
        assert!((got - 2.0).abs() <= 1e-13 * 2.0, "{got}");
        // and from the Schur-complement operator's side: A - Z^T Z with Z = 0
        let z = Mat::<f64>::zeros(3, n);
        let got = ws.lambda_max_minus_gram_from(a.as_ref(), z.as_ref(), Start::Warm(&second), "crossed").unwrap();
        assert!((got - 2.0).abs() <= 1e-13 * 2.0, "{got}");
    }

    #[test]
    fn an_unusable_warm_start_is_the_fixed_start() {
        // empty, of another length, zero or not finite: the same bits as the fixed start
        let mut rng = Rng::new(31);
        let (a, _) = with_spectrum(&mut rng, &(1..=40).map(|r| 1.0 / r as f64).collect::<Vec<_>>());
        let mut ws = LargestEigen::new(40);
        let fixed = ws.lambda_max(a.as_ref(), "fixed").unwrap();
        for warm in [vec![], vec![1.0; 39], vec![0.0; 40], vec![f64::NAN; 40], vec![f64::INFINITY; 40]] {
            let got = ws.lambda_max_from(a.as_ref(), Start::Warm(&warm), "unusable").unwrap();
            assert_eq!(got.to_bits(), fixed.to_bits(), "start {:?}", &warm[..warm.len().min(2)]);
        }
    }

    #[test]
    fn non_finite_entries_are_an_error() {
        let mut ws = LargestEigen::new(3);
        let mut a = Mat::<f64>::identity(3, 3);
        a[(1, 2)] = f64::NAN;
        a[(2, 1)] = f64::NAN;
        assert!(matches!(ws.lambda_max(a.as_ref(), "nan"), Err(SynthesisError::Eigen { stage: "nan" })));
    }

    #[test]
    fn random_shapes_and_ranks_match_the_dense_svd() {
        // 1000 matrices of 1..30 rows and columns and rank 1..30 (full-dimension runs, invariant
        // subspaces, both Gram operators) in a workspace larger than all of them
        let mut rng = Rng::new(5);
        let mut ws = LargestEigen::new(40);
        for t in 0..1000 {
            let (r, c, rank) =
                (1 + (rng.next_u64() % 30) as usize, 1 + (rng.next_u64() % 30) as usize, 1 + (rng.next_u64() % 30) as usize);
            let a = random(&mut rng, r, rank) * random(&mut rng, rank, c);
            let want = a.singular_values().unwrap()[0];
            let got = ws.sigma_max(a.as_ref(), "random").unwrap();
            assert!((got - want).abs() <= 1e-13 * want, "case {t}, {r}x{c} rank {rank}: {got:e} vs {want:e}");
        }
    }

    #[test]
    fn the_tridiagonal_root_is_the_largest_eigenvalue() {
        // T_1 .. T_m in turn, as the iteration calls it, against the dense decomposition of T_m
        let mut rng = Rng::new(5);
        for t in 0..2000 {
            let m = 1 + (rng.next_u64() % 20) as usize;
            let a: Vec<f64> = (0..m).map(|_| rng.normal()).collect();
            let b: Vec<f64> = (0..m - 1).map(|_| rng.normal()).collect();
            let mut theta = 0.0;
            for j in 1..=m {
                theta = largest_tridiagonal(&a[..j], &b[..j - 1], theta);
            }
            let tm = Mat::<f64>::from_fn(m, m, |r, c| match r.abs_diff(c) {
                0 => a[r],
                1 => b[r.min(c)],
                _ => 0.0,
            });
            let want = dense_lambda_max(tm.as_ref());
            assert!((theta - want).abs() <= 1e-13 * want.abs().max(1.0), "case {t}, m {m}: {theta} vs {want}");
        }
    }
}
