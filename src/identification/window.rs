//! The data window: a ring buffer of the last `2i + j - 1` samples, the block-Hankel matrices
//! (2.8)-(2.9) as strided views into it, and the Gram matrix `A A^T` (2.24) kept current per
//! sample (2.32) and rebuilt from scratch with the Hankel recursion (2.26).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

use super::{IdentificationConfig, IdentificationError};

/// Floor of the per-signal scale relative to the signal's RMS (see [`DataWindow::scales`]).
const SCALE_FLOOR_REL_RMS: f64 = 1e-3;

/// The four block-Hankel matrices of the current window as views (no copies).
///
/// Each is column-major with row stride 1 and column stride `n` (torques) or `3n` (outputs):
/// consecutive columns overlap in memory, which is what makes them Hankel matrices.
#[derive(Clone, Copy, Debug)]
pub struct HankelViews<'a> {
    /// `Tp` (in x j), block row `r`, column `c` = `tau_{c+r}` (2.8).
    pub tp: MatRef<'a, f64>,
    /// `Yp` (3in x j), block row `r`, column `c` = `y_{c+r}`.
    pub yp: MatRef<'a, f64>,
    /// `Tf` (in x j), block row `r`, column `c` = `tau_{c+i+r}` (2.9).
    pub tf: MatRef<'a, f64>,
    /// `Yf` (3in x j), block row `r`, column `c` = `y_{c+i+r}`.
    pub yf: MatRef<'a, f64>,
}

/// Ring buffer of `(tau_k, y_k)` with the Gram matrix of `A = [Tp; Yp; Tf; Yf]`.
///
/// Storage is a mirrored ring: every sample is written at slot `s` and at slot `s + cap`
/// (`cap = 2i + j - 1`), so the window is always one contiguous run of memory and the Hankel
/// matrices are plain strided views into it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct DataWindow {
    n: usize,
    i: usize,
    j: usize,
    cap: usize,
    /// Samples accepted so far.
    count: usize,
    tau_buf: Vec<f64>,
    y_buf: Vec<f64>,
    /// `A A^T` (8in x 8in, both triangles), valid once the window is full.
    #[serde(with = "super::state::mat")]
    gram: Mat<f64>,
    gram_valid: bool,
    rebuild_period: usize,
    since_rebuild: usize,
    rebuilds: usize,
    /// `[a b]` (8in x 2, column-major): entering and leaving column of `A`.
    cols: Vec<f64>,
    /// `[a -b]`.
    cols_signed: Vec<f64>,
}

impl DataWindow {
    /// An empty window for `config` (all storage allocated here).
    pub fn new(config: &IdentificationConfig) -> Result<Self, IdentificationError> {
        config.validate()?;
        let (n, i, j) = (config.joints, config.horizon, config.window);
        let cap = config.samples_needed();
        let rows = config.rows_a();
        Ok(DataWindow {
            n,
            i,
            j,
            cap,
            count: 0,
            tau_buf: vec![0.0; 2 * cap * n],
            y_buf: vec![0.0; 2 * cap * 3 * n],
            gram: Mat::zeros(rows, rows),
            gram_valid: false,
            rebuild_period: config.rebuild_period,
            since_rebuild: 0,
            rebuilds: 0,
            cols: vec![0.0; 2 * rows],
            cols_signed: vec![0.0; 2 * rows],
        })
    }

    /// Check the sizes of a deserialized window against `config`.
    pub(super) fn check_consistent(&self, config: &IdentificationConfig) -> Result<(), String> {
        let rows = config.rows_a();
        let cap = config.samples_needed();
        let ok = self.n == config.joints
            && self.i == config.horizon
            && self.j == config.window
            && self.cap == cap
            && self.tau_buf.len() == 2 * cap * self.n
            && self.y_buf.len() == 2 * cap * 3 * self.n
            && self.gram.nrows() == rows
            && self.gram.ncols() == rows
            && self.cols.len() == 2 * rows
            && self.cols_signed.len() == 2 * rows
            && self.rebuild_period == config.rebuild_period
            && self.tau_buf.iter().chain(&self.y_buf).all(|x| x.is_finite());
        if ok {
            Ok(())
        } else {
            Err("identification window does not match its configuration".into())
        }
    }

    /// `n` joints.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// `i` horizon.
    pub fn horizon(&self) -> usize {
        self.i
    }

    /// `j` Hankel columns.
    pub fn columns(&self) -> usize {
        self.j
    }

    /// `2i + j - 1`, the number of samples a full window holds.
    pub fn capacity(&self) -> usize {
        self.cap
    }

    /// Samples currently held (at most `2i + j - 1`).
    pub fn len(&self) -> usize {
        self.count.min(self.cap)
    }

    /// Whether no sample has been pushed.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether the window holds `2i + j - 1` samples (Hankel matrices and Gram available).
    pub fn is_full(&self) -> bool {
        self.count >= self.cap
    }

    /// Samples accepted since construction.
    pub fn total_pushed(&self) -> usize {
        self.count
    }

    /// How many times the Gram matrix was built from scratch.
    pub fn rebuild_count(&self) -> usize {
        self.rebuilds
    }

    fn origin(&self) -> usize {
        if self.count >= self.cap {
            self.count % self.cap
        } else {
            0
        }
    }

    /// `tau` of window sample `t` (0 = oldest).
    pub fn tau(&self, t: usize) -> &[f64] {
        assert!(t < self.len(), "sample {t} outside the window");
        let s = (self.origin() + t) * self.n;
        &self.tau_buf[s..s + self.n]
    }

    /// `y` of window sample `t` (0 = oldest).
    pub fn y(&self, t: usize) -> &[f64] {
        assert!(t < self.len(), "sample {t} outside the window");
        let s = (self.origin() + t) * 3 * self.n;
        &self.y_buf[s..s + 3 * self.n]
    }

    fn not_enough(&self) -> IdentificationError {
        IdentificationError::NotEnoughSamples { have: self.len(), need: self.cap }
    }

    /// `Tp`, `Yp`, `Tf`, `Yf` of the full window as views (2.8)-(2.9).
    pub fn hankel(&self) -> Result<HankelViews<'_>, IdentificationError> {
        if !self.is_full() {
            return Err(self.not_enough());
        }
        let (n, i, j, o) = (self.n, self.i, self.j, self.origin());
        Ok(HankelViews {
            tp: hankel_view(&self.tau_buf, o, n, i, j),
            yp: hankel_view(&self.y_buf, o, 3 * n, i, j),
            tf: hankel_view(&self.tau_buf, o + i, n, i, j),
            yf: hankel_view(&self.y_buf, o + i, 3 * n, i, j),
        })
    }

    /// `A A^T` with `A = [Tp; Yp; Tf; Yf]` (2.24), 8in x 8in, both triangles.
    pub fn gram(&self) -> Result<MatRef<'_, f64>, IdentificationError> {
        if !self.gram_valid {
            return Err(self.not_enough());
        }
        Ok(self.gram.as_ref())
    }

    /// First row of block row `r` (0..2i) of the torque Hankel `[Tp; Tf]` inside `A`.
    #[inline]
    pub(crate) fn tau_row(&self, r: usize) -> usize {
        let (n, i) = (self.n, self.i);
        if r < i {
            r * n
        } else {
            4 * i * n + (r - i) * n
        }
    }

    /// First row of block row `r` (0..2i) of the output Hankel `[Yp; Yf]` inside `A`.
    #[inline]
    pub(crate) fn y_row(&self, r: usize) -> usize {
        let (n, i) = (self.n, self.i);
        if r < i {
            i * n + r * 3 * n
        } else {
            5 * i * n + (r - i) * 3 * n
        }
    }

    /// Column `c` of `A` (8in values) into `out`.
    pub fn column(&self, c: usize, out: &mut [f64]) -> Result<(), IdentificationError> {
        if !self.is_full() {
            return Err(self.not_enough());
        }
        check_len("column output", out, 8 * self.i * self.n)?;
        assert!(c < self.j, "column {c} outside the window");
        self.column_into(c, out);
        Ok(())
    }

    fn column_into(&self, c: usize, out: &mut [f64]) {
        let n = self.n;
        for r in 0..2 * self.i {
            let tr = self.tau_row(r);
            out[tr..tr + n].copy_from_slice(self.tau(c + r));
            let yr = self.y_row(r);
            out[yr..yr + 3 * n].copy_from_slice(self.y(c + r));
        }
    }

    /// Appends `(tau_k, y_k)`. Once the window is full, the Gram matrix is updated by the
    /// entering column's outer product minus the leaving one's (2.32), and rebuilt from scratch
    /// every `rebuild_period` pushes. Wrong lengths or non-finite values leave the window as it
    /// was.
    pub fn push(&mut self, tau: &[f64], y: &[f64]) -> Result<(), IdentificationError> {
        let n = self.n;
        check_len("tau", tau, n)?;
        check_len("y", y, 3 * n)?;
        check_finite("tau", tau)?;
        check_finite("y", y)?;
        let was_full = self.is_full();
        if was_full {
            // The leaving column (column 0 of the current window), before it is overwritten.
            let rows = 8 * self.i * self.n;
            let mut cols = std::mem::take(&mut self.cols);
            self.column_into(0, &mut cols[rows..]);
            self.cols = cols;
        }
        let slot = self.count % self.cap;
        for s in [slot, slot + self.cap] {
            self.tau_buf[s * n..(s + 1) * n].copy_from_slice(tau);
            self.y_buf[s * 3 * n..(s + 1) * 3 * n].copy_from_slice(y);
        }
        self.count += 1;
        if !self.is_full() {
            return Ok(());
        }
        if !was_full || !self.gram_valid {
            return self.rebuild();
        }
        let rows = 8 * self.i * self.n;
        let mut cols = std::mem::take(&mut self.cols);
        self.column_into(self.j - 1, &mut cols[..rows]);
        self.cols = cols;
        self.cols_signed[..rows].copy_from_slice(&self.cols[..rows]);
        for (s, &b) in self.cols_signed[rows..].iter_mut().zip(&self.cols[rows..]) {
            *s = -b;
        }
        rank2_update(&mut self.gram, &self.cols, &self.cols_signed);
        self.since_rebuild += 1;
        if self.rebuild_period > 0 && self.since_rebuild >= self.rebuild_period {
            self.rebuild()?;
        }
        Ok(())
    }

    /// Rebuilds the Gram matrix from scratch: the first block row of every signal pair by
    /// direct products, the rest by the Hankel recursion (2.26)
    /// `X_{r+1,s+1} = X_{r,s} + z_{r+j} z'_{s+j}^T - z_r z'_s^T`.
    pub fn rebuild(&mut self) -> Result<(), IdentificationError> {
        if !self.is_full() {
            return Err(self.not_enough());
        }
        let mut gram = std::mem::replace(&mut self.gram, Mat::new());
        self.build_gram_into(&mut gram);
        self.gram = gram;
        self.gram_valid = true;
        self.since_rebuild = 0;
        self.rebuilds += 1;
        Ok(())
    }

    fn build_gram_into(&self, gram: &mut Mat<f64>) {
        let (n, i, j) = (self.n, self.i, self.j);
        let h = self.hankel().expect("window is full");
        let rows = 8 * i * n;
        // Column ranges of Tp, Yp, Tf, Yf inside A.
        let parts: [(usize, MatRef<'_, f64>); 4] = [(0, h.tp), (i * n, h.yp), (4 * i * n, h.tf), (5 * i * n, h.yf)];
        // First block row of each signal: z_0-rows of A times A^T.
        for (row0, p0) in [(0usize, h.tp.subrows(0, n)), (i * n, h.yp.subrows(0, 3 * n))] {
            let np = p0.nrows();
            for (col0, part) in parts {
                matmul(
                    gram.as_mut().submatrix_mut(row0, col0, np, part.nrows()),
                    Accum::Replace,
                    p0,
                    part.transpose(),
                    1.0,
                    Par::Seq,
                );
            }
            // Mirror into the first block column.
            for c in 0..rows {
                for a in row0..row0 + np {
                    let v = gram[(a, c)];
                    gram[(c, a)] = v;
                }
            }
        }
        // Recursion (2.26) over the 2i x 2i block grid of every signal pair, row blocks in
        // increasing order so that block (r-1, s-1) is ready.
        for r in 1..2 * i {
            for p_is_tau in [true, false] {
                let (pr, pr_prev, np) =
                    if p_is_tau { (self.tau_row(r), self.tau_row(r - 1), n) } else { (self.y_row(r), self.y_row(r - 1), 3 * n) };
                let p_new = self.signal(p_is_tau, r - 1 + j);
                let p_old = self.signal(p_is_tau, r - 1);
                for s in 1..2 * i {
                    for q_is_tau in [true, false] {
                        let (qc, qc_prev, nq) = if q_is_tau {
                            (self.tau_row(s), self.tau_row(s - 1), n)
                        } else {
                            (self.y_row(s), self.y_row(s - 1), 3 * n)
                        };
                        let q_new = self.signal(q_is_tau, s - 1 + j);
                        let q_old = self.signal(q_is_tau, s - 1);
                        for b in 0..nq {
                            let (qn, qo) = (q_new[b], q_old[b]);
                            for a in 0..np {
                                let v = gram[(pr_prev + a, qc_prev + b)] + p_new[a] * qn - p_old[a] * qo;
                                gram[(pr + a, qc + b)] = v;
                            }
                        }
                    }
                }
            }
        }
    }

    #[inline]
    fn signal(&self, is_tau: bool, t: usize) -> &[f64] {
        if is_tau {
            self.tau(t)
        } else {
            self.y(t)
        }
    }

    /// `A A^T` by the direct product of the explicit `A` (allocates; for tests).
    pub fn gram_brute_force(&self) -> Result<Mat<f64>, IdentificationError> {
        let h = self.hankel()?;
        let (i, n, j) = (self.i, self.n, self.j);
        let mut a = Mat::<f64>::zeros(8 * i * n, j);
        a.as_mut().submatrix_mut(0, 0, i * n, j).copy_from(h.tp);
        a.as_mut().submatrix_mut(i * n, 0, 3 * i * n, j).copy_from(h.yp);
        a.as_mut().submatrix_mut(4 * i * n, 0, i * n, j).copy_from(h.tf);
        a.as_mut().submatrix_mut(5 * i * n, 0, 3 * i * n, j).copy_from(h.yf);
        Ok(&a * a.transpose())
    }

    /// A from-scratch Gram of the current window into a new matrix (allocates; for tests).
    pub fn gram_from_scratch(&self) -> Result<Mat<f64>, IdentificationError> {
        if !self.is_full() {
            return Err(self.not_enough());
        }
        let rows = 8 * self.i * self.n;
        let mut g = Mat::zeros(rows, rows);
        self.build_gram_into(&mut g);
        Ok(g)
    }

    /// Per-signal row scales over the samples in the window: for each torque component
    /// (`n` values into `tau_scale`) and each output component (`3n` into `y_scale`),
    /// `max(std, 1e-3 * rms)`, or 1 for a signal that is zero throughout. The floor keeps a
    /// signal that is (nearly) constant over the window from being blown up to where its offset
    /// alone sets `sigma_max` and pushes every other direction under the rank tolerance.
    pub fn scales(&self, tau_scale: &mut [f64], y_scale: &mut [f64]) -> Result<(), IdentificationError> {
        let n = self.n;
        check_len("tau_scale", tau_scale, n)?;
        check_len("y_scale", y_scale, 3 * n)?;
        if self.is_empty() {
            return Err(self.not_enough());
        }
        // One pass over the window's contiguous memory, shifted by its first sample (exact
        // for a signal that is constant, in particular zero, throughout).
        let len = self.len();
        let o = self.origin();
        stats(&self.tau_buf[o * n..(o + len) * n], n, tau_scale);
        stats(&self.y_buf[o * 3 * n..(o + len) * 3 * n], 3 * n, y_scale);
        Ok(())
    }

    /// `w_p = [tau_{k-i}; ...; tau_{k-1}; y_{k-i}; ...; y_{k-1}]` (4in values, all torques
    /// first), `k - 1` being the newest sample in the window.
    pub fn past_vector(&self, out: &mut [f64]) -> Result<(), IdentificationError> {
        let (n, i) = (self.n, self.i);
        check_len("w_p", out, 4 * i * n)?;
        if self.len() < i {
            return Err(IdentificationError::NotEnoughSamples { have: self.len(), need: i });
        }
        let t0 = self.len() - i;
        for s in 0..i {
            out[s * n..(s + 1) * n].copy_from_slice(self.tau(t0 + s));
            let y0 = i * n + s * 3 * n;
            out[y0..y0 + 3 * n].copy_from_slice(self.y(t0 + s));
        }
        Ok(())
    }

    /// Debug dump of the window in chronological order, row-major: `(tau, y)` with
    /// `tau[t * n + a]` and `y[t * 3n + a]` for window sample `t` (0 = oldest). With it a numpy
    /// script can rebuild (2.8)-(2.9) and recompute (2.13).
    pub fn hankel_data(&self) -> (Vec<f64>, Vec<f64>) {
        let len = self.len();
        let mut tau = Vec::with_capacity(len * self.n);
        let mut y = Vec::with_capacity(len * 3 * self.n);
        for t in 0..len {
            tau.extend_from_slice(self.tau(t));
            y.extend_from_slice(self.y(t));
        }
        (tau, y)
    }
}

/// Per-component `max(std, 1e-3 rms)` (or 1 if zero) of `len x w` row-major `data` into `out`.
fn stats(data: &[f64], w: usize, out: &mut [f64]) {
    let len = data.len() / w;
    let first = &data[..w];
    let nf = len as f64;
    let finish = |a: usize, t1: f64, t2: f64| {
        let mean_s = t1 / nf;
        let var = (t2 / nf - mean_s * mean_s).max(0.0);
        let mean = first[a] + mean_s;
        let rms = (var + mean * mean).sqrt();
        let s = var.sqrt().max(SCALE_FLOOR_REL_RMS * rms);
        if s > 0.0 && s.is_finite() {
            s
        } else {
            1.0
        }
    };
    if w > 48 {
        for a in 0..w {
            let (mut t1, mut t2) = (0.0, 0.0);
            for row in data.chunks_exact(w) {
                let v = row[a] - first[a];
                t1 += v;
                t2 += v * v;
            }
            out[a] = finish(a, t1, t2);
        }
        return;
    }
    // Accumulate lanes of several samples at once so that the inner loop vectorizes.
    let mut s1 = [0.0f64; 48];
    let mut s2 = [0.0f64; 48];
    let lanes = 48 / w;
    let chunk = lanes * w;
    let mut shift = [0.0f64; 48];
    for (l, v) in shift[..chunk].iter_mut().enumerate() {
        *v = first[l % w];
    }
    let full = len / lanes;
    for block in data[..full * chunk].chunks_exact(chunk) {
        for ((x, (a, b)), sh) in block.iter().zip(s1.iter_mut().zip(s2.iter_mut())).zip(&shift) {
            let v = x - sh;
            *a += v;
            *b += v * v;
        }
    }
    for (l, x) in data[full * chunk..].iter().enumerate() {
        let v = x - shift[l];
        s1[l] += v;
        s2[l] += v * v;
    }
    for a in 0..w {
        let (mut t1, mut t2) = (0.0, 0.0);
        for l in 0..lanes {
            t1 += s1[l * w + a];
            t2 += s2[l * w + a];
        }
        out[a] = finish(a, t1, t2);
    }
}

/// Block-Hankel view: `i` block rows of width `w` starting at sample slot `start`, `j`
/// columns, column stride `w` (columns overlap).
fn hankel_view(buf: &[f64], start: usize, w: usize, i: usize, j: usize) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice_with_stride(&buf[start * w..], i * w, j, w)
}

/// `gram += a a^T - b b^T` on the full (symmetric) matrix as one product `[a b] [a -b]^T`
/// (faer's kernels, vectorized at run time): `ab = [a b]`, `ab_signed = [a -b]`, both
/// 8in x 2 column-major.
fn rank2_update(gram: &mut Mat<f64>, ab: &[f64], ab_signed: &[f64]) {
    let rows = gram.nrows();
    let lhs = MatRef::from_column_major_slice(ab, rows, 2);
    let rhs = MatRef::from_column_major_slice(ab_signed, rows, 2);
    matmul(gram.as_mut(), Accum::Add, lhs, rhs.transpose(), 1.0, Par::Seq);
}

pub(crate) fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), IdentificationError> {
    if v.len() != expected {
        return Err(IdentificationError::DimensionMismatch { what, expected, got: v.len() });
    }
    Ok(())
}

pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), IdentificationError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(IdentificationError::NonFinite { what, index }),
        None => Ok(()),
    }
}
