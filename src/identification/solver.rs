//! The four solvers of `[Lw Ltau] = Yf G^T (G G^T)^+` (2.13) on preallocated workspaces.
//!
//! Every solver works on the row-scaled `G_s = D G` (`D = diag(1 / scale)`, see
//! [`DataWindow::scales`]) and produces `Theta_s = Yf G_s^+` (p x m) in `theta`;
//! `finish` unscales (`Theta = Theta_s D`) and splits it into `Lw`, `Ltau`.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{self as llt, LltRegularization};
use faer::linalg::matmul::matmul;
use faer::linalg::qr::no_pivoting::factor as qr;
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Col, Mat, MatMut, MatRef, Par};

use super::pivchol::pivoted_cholesky;
use super::predictor::Predictor;
use super::window::DataWindow;
use super::{IdentificationConfig, IdentificationError, PredictorMethod, EPS};

/// Workspaces of the rank-deficient Cholesky solver (sizes m x m, p x m).
#[derive(Debug)]
struct GramWork {
    /// Scaled `G G^T` in the previous pivot order, factored in place.
    gg: Mat<f64>,
    /// Right-hand side `(P^T D G Yf^T)^T` (p x m), overwritten by the permuted `Theta_s`.
    xt: Mat<f64>,
    /// Clean copy of the trapezoidal Cholesky factor `C` (m x r).
    c: Mat<f64>,
    /// `N = C^T C = L L^T` (r x r), factored in place.
    nn: Mat<f64>,
    /// `(C^T X)^T` (p x r).
    vt: Mat<f64>,
    /// Pivot order of the last factorization (the next gather starts from it).
    perm: Vec<usize>,
    dg: Vec<f64>,
}

/// Workspaces of the Cholesky/SVD solver.
#[derive(Debug)]
struct CholSvdWork {
    /// `[D G; Yf] [D G; Yf]^T` first m columns, column-major, ld = m + p; factored in place.
    ca: Vec<f64>,
    skipped: Vec<bool>,
    /// The `G` block of the factor (m x m) and its SVD.
    cg: Mat<f64>,
    u: Mat<f64>,
    vv: Mat<f64>,
    s: Col<f64>,
    /// p x m.
    t1: Mat<f64>,
}

/// Workspaces of the QR/SVD solver.
#[derive(Debug)]
struct QrWork {
    /// `A_s^T` (j x 8in), factored in place.
    a: Mat<f64>,
    h: Mat<f64>,
    /// `R[0..kk, 0..m]` (kk x m) and its SVD.
    rg: Mat<f64>,
    u: Mat<f64>,
    v: Mat<f64>,
    s: Col<f64>,
    /// p x kk.
    t1: Mat<f64>,
}

/// Workspaces of the pseudo-inverse (reference) solver.
#[derive(Debug)]
struct PinvWork {
    /// `G_s` (m x j).
    g: Mat<f64>,
    u: Mat<f64>,
    v: Mat<f64>,
    s: Col<f64>,
    /// p x q.
    t1: Mat<f64>,
}

/// Solver state: scales, per-method workspaces, and one `MemStack` buffer.
///
/// The workspaces of the configured method are allocated at construction; those of another
/// method on its first use (so only that first call allocates).
pub struct SolverWorkspace {
    n: usize,
    i: usize,
    j: usize,
    m: usize,
    p: usize,
    tau_scale: Vec<f64>,
    y_scale: Vec<f64>,
    /// Row multipliers of `G` (`1 / scale`), m.
    d: Vec<f64>,
    /// `Theta_s` (p x m).
    theta: Mat<f64>,
    gram: Option<GramWork>,
    cholsvd: Option<CholSvdWork>,
    qr: Option<QrWork>,
    pinv: Option<PinvWork>,
    mem: MemBuffer,
    mem_bytes: usize,
}

impl std::fmt::Debug for SolverWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SolverWorkspace")
            .field("n", &self.n)
            .field("i", &self.i)
            .field("j", &self.j)
            .field("rank_deficient_cholesky", &self.gram.is_some())
            .field("cholesky_svd", &self.cholsvd.is_some())
            .field("qr", &self.qr.is_some())
            .field("pinv", &self.pinv.is_some())
            .field("stack_bytes", &self.mem_bytes)
            .finish()
    }
}

impl SolverWorkspace {
    /// Workspaces for `config` (its method's allocated now).
    pub fn new(config: &IdentificationConfig) -> Self {
        let (n, i, j) = (config.joints, config.horizon, config.window);
        let (m, p) = (config.rows_g(), config.rows_yf());
        let mut ws = SolverWorkspace {
            n,
            i,
            j,
            m,
            p,
            tau_scale: vec![0.0; n],
            y_scale: vec![0.0; 3 * n],
            d: vec![0.0; m],
            theta: Mat::zeros(p, m),
            gram: None,
            cholsvd: None,
            qr: None,
            pinv: None,
            mem: MemBuffer::new(StackReq::EMPTY),
            mem_bytes: 0,
        };
        ws.ensure(config.method);
        ws
    }

    fn ensure_stack(&mut self, req: StackReq) {
        let bytes = req.unaligned_bytes_required();
        if bytes > self.mem_bytes {
            self.mem = MemBuffer::new(req);
            self.mem_bytes = bytes;
        }
    }

    /// Pivot order of the last rank-deficient Cholesky factorization (saved with the FMU state:
    /// the next gather starts from it).
    pub fn pivot_order(&self) -> Option<&[usize]> {
        self.gram.as_ref().map(|w| w.perm.as_slice())
    }

    /// Restore a saved pivot order (a permutation of `0..5in`).
    pub fn set_pivot_order(&mut self, perm: &[usize]) -> Result<(), String> {
        let m = self.m;
        let mut seen = vec![false; m];
        if perm.len() != m || !perm.iter().all(|&k| k < m && !std::mem::replace(&mut seen[k], true)) {
            return Err("saved pivot order is not a permutation of the rows of G".into());
        }
        self.ensure(PredictorMethod::RankDeficientCholesky);
        self.gram.as_mut().expect("just ensured").perm.copy_from_slice(perm);
        Ok(())
    }

    /// Allocates the workspaces of `method` if not yet done.
    pub fn ensure(&mut self, method: PredictorMethod) {
        let (m, p, j) = (self.m, self.p, self.j);
        let par = Par::Seq;
        match method {
            PredictorMethod::RankDeficientCholesky => {
                if self.gram.is_none() {
                    self.gram = Some(GramWork {
                        gg: Mat::zeros(m, m),
                        xt: Mat::zeros(p, m),
                        c: Mat::zeros(m, m),
                        nn: Mat::zeros(m, m),
                        vt: Mat::zeros(p, m),
                        perm: (0..m).collect(),
                        dg: vec![0.0; m],
                    });
                    self.ensure_stack(llt::cholesky_in_place_scratch::<f64>(m, par, Default::default()));
                }
            }
            PredictorMethod::CholeskySvd => {
                if self.cholsvd.is_none() {
                    self.cholsvd = Some(CholSvdWork {
                        ca: vec![0.0; (m + p) * m],
                        skipped: vec![false; m],
                        cg: Mat::zeros(m, m),
                        u: Mat::zeros(m, m),
                        vv: Mat::zeros(m, m),
                        s: Col::zeros(m),
                        t1: Mat::zeros(p, m),
                    });
                    self.ensure_stack(svd::svd_scratch::<f64>(
                        m,
                        m,
                        ComputeSvdVectors::Thin,
                        ComputeSvdVectors::Thin,
                        par,
                        Default::default(),
                    ));
                }
            }
            PredictorMethod::QrSvd => {
                if self.qr.is_none() {
                    let rows = m + p;
                    let k = j.min(rows);
                    let kk = k.min(m);
                    let bs = qr::recommended_block_size::<f64>(j, rows);
                    self.qr = Some(QrWork {
                        a: Mat::zeros(j, rows),
                        h: Mat::zeros(bs, k),
                        rg: Mat::zeros(kk, m),
                        u: Mat::zeros(kk, kk),
                        v: Mat::zeros(m, kk),
                        s: Col::zeros(kk),
                        t1: Mat::zeros(p, kk),
                    });
                    let req = StackReq::any_of(&[
                        qr::qr_in_place_scratch::<f64>(j, rows, bs, par, Default::default()),
                        svd::svd_scratch::<f64>(kk, m, ComputeSvdVectors::Thin, ComputeSvdVectors::Thin, par, Default::default()),
                    ]);
                    self.ensure_stack(req);
                }
            }
            PredictorMethod::PseudoInverse => {
                if self.pinv.is_none() {
                    let q = m.min(j);
                    self.pinv = Some(PinvWork {
                        g: Mat::zeros(m, j),
                        u: Mat::zeros(m, q),
                        v: Mat::zeros(j, q),
                        s: Col::zeros(q),
                        t1: Mat::zeros(p, q),
                    });
                    let req =
                        svd::svd_scratch::<f64>(m, j, ComputeSvdVectors::Thin, ComputeSvdVectors::Thin, par, Default::default());
                    self.ensure_stack(req);
                }
            }
        }
    }

    /// Computes the predictor of the full `window` with `method` and relative rank tolerance
    /// `rtol` into `out` (rank included).
    pub fn solve(
        &mut self,
        window: &DataWindow,
        method: PredictorMethod,
        rtol: f64,
        ridge: f64,
        out: &mut Predictor,
    ) -> Result<(), IdentificationError> {
        if window.joints() != self.n || window.horizon() != self.i || window.columns() != self.j {
            return Err(IdentificationError::DimensionMismatch {
                what: "window (n i j) vs solver",
                expected: self.n * self.i * self.j,
                got: window.joints() * window.horizon() * window.columns(),
            });
        }
        if out.joints() != self.n || out.horizon() != self.i {
            return Err(IdentificationError::DimensionMismatch {
                what: "predictor (n i) vs solver",
                expected: self.n * self.i,
                got: out.joints() * out.horizon(),
            });
        }
        if !(rtol > 0.0 && rtol < 1.0) {
            return Err(IdentificationError::InvalidConfig(format!("rank_tolerance must lie in (0, 1), got {rtol}")));
        }
        super::check_ridge(ridge, method)?;
        if !window.is_full() {
            return Err(IdentificationError::NotEnoughSamples { have: window.len(), need: window.capacity() });
        }
        self.ensure(method);
        self.prepare_scales(window)?;
        let rank = match method {
            PredictorMethod::RankDeficientCholesky => {
                // Unscales straight from its permuted workspace (one pass less).
                return self.rank_deficient_cholesky(window, rtol, ridge, out);
            }
            PredictorMethod::CholeskySvd => self.cholesky_svd(window, rtol)?,
            PredictorMethod::QrSvd => self.qr_svd(window, rtol)?,
            PredictorMethod::PseudoInverse => self.pseudo_inverse(window, rtol)?,
        };
        finish(&self.theta, None, &self.d, self.i * self.n, out, rank);
        Ok(())
    }

    /// The row scales used by the last solve: `(torque, output)` per-signal scales.
    pub fn last_scales(&self) -> (&[f64], &[f64]) {
        (&self.tau_scale, &self.y_scale)
    }

    fn prepare_scales(&mut self, window: &DataWindow) -> Result<(), IdentificationError> {
        window.scales(&mut self.tau_scale, &mut self.y_scale)?;
        let (n, i) = (self.n, self.i);
        for r in 0..i {
            for a in 0..n {
                self.d[r * n + a] = 1.0 / self.tau_scale[a];
                self.d[4 * i * n + r * n + a] = 1.0 / self.tau_scale[a];
            }
            for a in 0..3 * n {
                self.d[i * n + r * 3 * n + a] = 1.0 / self.y_scale[a];
            }
        }
        Ok(())
    }

    /// Theorem 2.1: pivoted Cholesky `P^T (D G G^T D) P = C C^T` (C m x r), then Courrieu's
    /// formula (2.27) / (2.30) `Theta_s = (D G Yf^T)^T L^T (L L^T)^-1 (L L^T)^-1 L` with
    /// `L = C^T P^T`, evaluated by triangular solves with the Cholesky factor of `L L^T`
    /// (never by explicit inverses). At full rank this is `(G Yf^T)^T (G G^T)^-1` by two
    /// triangular solves with `C`. The Gram matrix is gathered in the previous pivot order, so
    /// that the factorization rarely has to swap (its result does not depend on that order).
    fn rank_deficient_cholesky(
        &mut self,
        window: &DataWindow,
        rtol: f64,
        ridge: f64,
        out: &mut Predictor,
    ) -> Result<(), IdentificationError> {
        let (m, p) = (self.m, self.p);
        let gram = window.gram()?;
        let w = self.gram.as_mut().expect("ensured");
        let d = &self.d;
        // gg[k, l] = d[pi_k] d[pi_l] Gram[pi_k, pi_l] (lower triangle is what is read).
        for (l, &gl) in w.perm.iter().enumerate() {
            let src = gram.col(gl);
            let dl = d[gl];
            let dst = w.gg.col_as_slice_mut(l);
            for (k, &gk) in w.perm.iter().enumerate().skip(l) {
                dst[k] = d[gk] * src[gk] * dl;
            }
        }
        // The ridge term (not in the thesis; IdentificationConfig::ridge): rho j on the diagonal
        // of the row-scaled Gram matrix, whose rows have unit variance, so about rho of each
        // diagonal entry.
        if ridge > 0.0 {
            for k in 0..m {
                w.gg[(k, k)] += ridge * self.j as f64;
            }
        }
        let r = pivoted_cholesky(w.gg.as_mut(), &mut w.perm, &mut w.dg, gram_pivot_tolerance(rtol, m));
        // Right-hand side, transposed: xt[:, k] = d[pi_k] (Yf G^T)[:, pi_k].
        for (k, &g) in w.perm.iter().enumerate() {
            let src = gram.col(g).try_as_col_major().expect("column-major").as_slice();
            let dg = d[g];
            for (x, &v) in w.xt.col_as_slice_mut(k).iter_mut().zip(&src[m..m + p]) {
                *x = dg * v;
            }
        }
        let ni = self.i * self.n;
        if r == 0 {
            out.lw.fill(0.0);
            out.ltau.fill(0.0);
            out.rank = 0;
            return Ok(());
        }
        if r == m {
            // xt <- xt C^-T C^-1, i.e. solves on the transposed right-hand side.
            let l = w.gg.as_ref();
            solve_lower_triangular_in_place(l, w.xt.as_mut().transpose_mut(), Par::Seq);
            solve_upper_triangular_in_place(l.transpose(), w.xt.as_mut().transpose_mut(), Par::Seq);
            finish(&w.xt, Some(&w.perm), &self.d, ni, out, r);
            return Ok(());
        }
        // Clean trapezoidal C (m x r): the factor's lower part, zeros above the diagonal.
        for k in 0..r {
            let src = w.gg.col_as_slice(k);
            let dst = w.c.col_as_slice_mut(k);
            dst[..k].fill(0.0);
            dst[k..m].copy_from_slice(&src[k..m]);
        }
        let c = w.c.as_ref().submatrix(0, 0, m, r);
        // N = L L^T = C^T C (r x r), V^T = (L X)^T = X^T C (p x r).
        let mut nn = w.nn.as_mut().submatrix_mut(0, 0, r, r);
        matmul(nn.rb_mut(), Accum::Replace, c.transpose(), c, 1.0, Par::Seq);
        let mut vt = w.vt.as_mut().submatrix_mut(0, 0, p, r);
        matmul(vt.rb_mut(), Accum::Replace, w.xt.as_ref(), c, 1.0, Par::Seq);
        let stack = MemStack::new(&mut self.mem);
        llt::cholesky_in_place(nn.rb_mut(), LltRegularization::default(), Par::Seq, stack, Default::default())
            .map_err(|_| IdentificationError::NumericalFailure { stage: "Cholesky of L L^T (Courrieu)" })?;
        // V <- (L L^T)^-1 (L L^T)^-1 V, each inverse as two triangular solves.
        let k = nn.rb();
        for _ in 0..2 {
            solve_lower_triangular_in_place(k, vt.rb_mut().transpose_mut(), Par::Seq);
            solve_upper_triangular_in_place(k.transpose(), vt.rb_mut().transpose_mut(), Par::Seq);
        }
        // Theta_s (permuted columns) = (L^T V)^T = V^T C^T (p x m); undo the permutation.
        matmul(w.xt.as_mut(), Accum::Replace, vt.rb(), c.transpose(), 1.0, Par::Seq);
        finish(&w.xt, Some(&w.perm), &self.d, ni, out, r);
        Ok(())
    }

    /// (2.20)-(2.24): Cholesky factor of `A_s A_s^T` with `A_s = [D G; Yf]`, first m columns
    /// (`[R11 0; R21 R22]` and `[R31 R32]` of (2.16)); a column whose pivot is
    /// `<= max(rtol^2, m eps) * (largest pivot)` is left at zero (`cholinc(., 'inf')`). Then
    /// `Theta_s = [R31 R32] [R11 0; R21 R22]^+` by a truncated SVD (2.17)-(2.19).
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > t)`: NaN counts as not above
    fn cholesky_svd(&mut self, window: &DataWindow, rtol: f64) -> Result<usize, IdentificationError> {
        let (m, p) = (self.m, self.p);
        let ld = m + p;
        let gram = window.gram()?;
        let w = self.cholsvd.as_mut().expect("ensured");
        let d = &self.d;
        let mut dmax = 0.0f64;
        for c in 0..m {
            let src = gram.col(c);
            let col = &mut w.ca[c * ld..(c + 1) * ld];
            for r in 0..ld {
                let dr = if r < m { d[r] } else { 1.0 };
                col[r] = dr * src[r] * d[c];
            }
            col[c] = col[c].max(0.0);
            dmax = dmax.max(col[c]);
        }
        let thr = gram_pivot_tolerance(rtol, m) * dmax;
        // Left-looking, unpivoted; skipped columns stay zero.
        for k in 0..m {
            let (left, right) = w.ca.split_at_mut(k * ld);
            let col = &mut right[..ld];
            for l in 0..k {
                if w.skipped[l] {
                    continue;
                }
                let cl = &left[l * ld..(l + 1) * ld];
                let f = cl[k];
                if f != 0.0 {
                    for (x, &y) in col[k..].iter_mut().zip(&cl[k..]) {
                        *x -= f * y;
                    }
                }
            }
            let piv = col[k];
            if !(piv > thr) || dmax <= 0.0 {
                w.skipped[k] = true;
                col.fill(0.0);
            } else {
                w.skipped[k] = false;
                let s = piv.sqrt();
                col[..k].fill(0.0);
                col[k] = s;
                let inv = 1.0 / s;
                for x in &mut col[k + 1..] {
                    *x *= inv;
                }
            }
        }
        // C_G (m x m) and the SVD C_G = U S V^T.
        for c in 0..m {
            w.cg.col_as_slice_mut(c).copy_from_slice(&w.ca[c * ld..c * ld + m]);
        }
        thin_svd(w.cg.as_ref(), &mut w.s, w.u.as_mut(), w.vv.as_mut(), &mut self.mem, "SVD of the Cholesky factor")?;
        let tol = gram_pivot_tolerance(rtol, m).sqrt();
        let r = svd_rank(sing(&w.s), tol);
        if r == 0 {
            self.theta.fill(0.0);
            return Ok(0);
        }
        // Theta_s = R_Y C_G^+ = R_Y V_r S_r^-1 U_r^T.
        let ry = MatRef::from_column_major_slice_with_stride(&w.ca[m..], p, m, ld);
        theta_from_svd(
            self.theta.as_mut(),
            w.t1.as_mut().submatrix_mut(0, 0, p, r),
            ry,
            w.vv.as_ref().submatrix(0, 0, m, r),
            sing(&w.s),
            w.u.as_ref().submatrix(0, 0, m, r),
        );
        Ok(r)
    }

    /// (2.16)-(2.19): QR of `A_s^T = [D G; Yf]^T` (j x 8in), so `A_s = R^T Q^T` with
    /// `R^T = [R11 0 0; R21 R22 0; R31 R32 R33]`; then
    /// `Theta_s = [R31 R32] [R11 0; R21 R22]^+` by a truncated SVD. Works on the explicit data,
    /// so the tolerance applies to the singular values of `G_s` themselves.
    fn qr_svd(&mut self, window: &DataWindow, rtol: f64) -> Result<usize, IdentificationError> {
        let (m, p, j) = (self.m, self.p, self.j);
        let h = window.hankel()?;
        let w = self.qr.as_mut().expect("ensured");
        // A_s^T column by column: G rows scaled, Yf rows raw.
        let parts: [(usize, MatRef<'_, f64>); 4] = [(0, h.tp), (self.i * self.n, h.yp), (4 * self.i * self.n, h.tf), (m, h.yf)];
        for (row0, part) in parts {
            for r in 0..part.nrows() {
                let g = row0 + r;
                let dg = if g < m { self.d[g] } else { 1.0 };
                let dst = w.a.col_as_slice_mut(g);
                for c in 0..j {
                    dst[c] = part[(r, c)] * dg;
                }
            }
        }
        let stack = MemStack::new(&mut self.mem);
        qr::qr_in_place(w.a.as_mut(), w.h.as_mut(), Par::Seq, stack, Default::default());
        let kk = w.rg.nrows();
        for c in 0..m {
            let src = w.a.col_as_slice(c);
            let dst = w.rg.col_as_slice_mut(c);
            let top = (c + 1).min(kk);
            dst[..top].copy_from_slice(&src[..top]);
            dst[top..].fill(0.0);
        }
        thin_svd(w.rg.as_ref(), &mut w.s, w.u.as_mut(), w.v.as_mut(), &mut self.mem, "SVD of R (QR/SVD)")?;
        let r = svd_rank(sing(&w.s), rtol);
        if r == 0 {
            self.theta.fill(0.0);
            return Ok(0);
        }
        // R_Y = R[0..kk, m..m+p] (all in the upper trapezoid, as its columns are >= m >= kk).
        // Theta_s = R_Y^T (Rg^T)^+ = R_Y^T U_r S_r^-1 V_r^T.
        let ry = w.a.as_ref().submatrix(0, m, kk, p);
        theta_from_svd(
            self.theta.as_mut(),
            w.t1.as_mut().submatrix_mut(0, 0, p, r),
            ry.transpose(),
            w.u.as_ref().submatrix(0, 0, kk, r),
            sing(&w.s),
            w.v.as_ref().submatrix(0, 0, m, r),
        );
        Ok(r)
    }

    /// (2.13) as the reference: `Theta_s = Yf G_s^+` with `G_s^+ = V_r S_r^-1 U_r^T` from the
    /// thin SVD of the explicit `G_s` (m x j).
    fn pseudo_inverse(&mut self, window: &DataWindow, rtol: f64) -> Result<usize, IdentificationError> {
        let (m, p, j) = (self.m, self.p, self.j);
        let h = window.hankel()?;
        let w = self.pinv.as_mut().expect("ensured");
        let (i, n) = (self.i, self.n);
        for (row0, part) in [(0, h.tp), (i * n, h.yp), (4 * i * n, h.tf)] {
            for c in 0..j {
                let dst = w.g.col_as_slice_mut(c);
                for r in 0..part.nrows() {
                    dst[row0 + r] = part[(r, c)] * self.d[row0 + r];
                }
            }
        }
        thin_svd(w.g.as_ref(), &mut w.s, w.u.as_mut(), w.v.as_mut(), &mut self.mem, "SVD of G (pseudo-inverse)")?;
        let r = svd_rank(sing(&w.s), rtol);
        if r == 0 {
            self.theta.fill(0.0);
            return Ok(0);
        }
        // Theta_s = Yf V_r S_r^-1 U_r^T.
        theta_from_svd(
            self.theta.as_mut(),
            w.t1.as_mut().submatrix_mut(0, 0, p, r),
            h.yf,
            w.v.as_ref().submatrix(0, 0, j, r),
            sing(&w.s),
            w.u.as_ref().submatrix(0, 0, m, r),
        );
        Ok(r)
    }
}

/// `Theta = Theta_s D` split into `Lw` (first 4in columns) and `Ltau`: column `k` of `src`
/// (p x m) is column `perm[k]` of `Theta_s` (`perm` = identity if `None`).
fn finish(src: &Mat<f64>, perm: Option<&[usize]>, d: &[f64], ni: usize, out: &mut Predictor, rank: usize) {
    for k in 0..src.ncols() {
        let g = perm.map_or(k, |p| p[k]);
        let dg = d[g];
        let dst = if g < 4 * ni { out.lw.col_as_slice_mut(g) } else { out.ltau.col_as_slice_mut(g - 4 * ni) };
        for (o, &v) in dst.iter_mut().zip(src.col_as_slice(k)) {
            *o = v * dg;
        }
    }
    out.rank = rank;
}

/// Relative pivot tolerance of the Gram-based methods: `max(rtol^2, m eps)`.
pub(crate) fn gram_pivot_tolerance(rtol: f64, m: usize) -> f64 {
    (rtol * rtol).max(m as f64 * EPS)
}

/// Number of singular values `> rtol * s[0]` (`s` sorted nonincreasing).
/// Thin SVD `a = U S V^T` into the preallocated `s`, `u`, `v`, on the solver's stack buffer.
fn thin_svd(
    a: MatRef<'_, f64>,
    s: &mut Col<f64>,
    u: MatMut<'_, f64>,
    v: MatMut<'_, f64>,
    mem: &mut MemBuffer,
    stage: &'static str,
) -> Result<(), IdentificationError> {
    svd::svd(a, s.as_diagonal_mut(), Some(u), Some(v), Par::Seq, MemStack::new(mem), Default::default())
        .map_err(|_| IdentificationError::NumericalFailure { stage })
}

fn svd_rank(s: &[f64], rtol: f64) -> usize {
    match s.first() {
        Some(&s0) if s0 > 0.0 && s0.is_finite() => s.iter().take_while(|&&x| x > rtol * s0).count(),
        _ => 0,
    }
}

/// `theta = (x right) diag(s)^-1 left^T`, the truncated-SVD solution shared by the SVD
/// solvers; `t1` (rows of x by r) is scratch.
fn theta_from_svd(
    theta: MatMut<'_, f64>,
    mut t1: MatMut<'_, f64>,
    x: MatRef<'_, f64>,
    right: MatRef<'_, f64>,
    s: &[f64],
    left: MatRef<'_, f64>,
) {
    matmul(t1.rb_mut(), Accum::Replace, x, right, 1.0, Par::Seq);
    scale_cols(t1.rb_mut(), s);
    matmul(theta, Accum::Replace, t1.rb(), left.transpose(), 1.0, Par::Seq);
}

/// Column k of `t` divided by `s[k]`.
fn scale_cols(mut t: MatMut<'_, f64>, s: &[f64]) {
    for c in 0..t.ncols() {
        let inv = 1.0 / s[c];
        for k in 0..t.nrows() {
            t[(k, c)] *= inv;
        }
    }
}

/// The singular values as a slice.
fn sing(s: &Col<f64>) -> &[f64] {
    s.as_ref().try_as_col_major().expect("contiguous").as_slice()
}
