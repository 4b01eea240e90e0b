//! Subspace identification (thesis chapter 2): the data window, the subspace predictor
//! `[Lw Ltau]` of (2.13) by four solvers, the rank gate of Section 6.1, and the one-step /
//! i-step predictions of (2.14).
//!
//! # Conventions (docs/thesis-errata.md, "Symbols and sizes"; docs/design.md, "Sampling")
//!
//! * `n` joints, horizon `i`, window `j`; `tau_k` in R^n, `y_k = [q; qdot; qddot]_k` in R^{3n}.
//!   `tau_k` is held over `[t_k, t_k+1)` and `y_k` is measured at the end of that interval,
//!   so its `qddot` already responds to `tau_k`.
//! * The window holds the last `2i + j - 1` samples. Column `c` (0-based) of the Hankel
//!   matrices uses window samples `c .. c + 2i - 1`: `Tp`, `Yp` block row `r` is sample `c + r`,
//!   `Tf`, `Yf` block row `r` is sample `c + i + r` ((2.8), (2.9)).
//! * `G = [Wp; Tf] = [Tp; Yp; Tf]` has `m = 5in` rows, `Yf` has `p = 3in` rows, and
//!   `A = [Tp; Yp; Tf; Yf]` (2.20) has `8in` rows; the Gram matrix kept by the window is `A A^T`
//!   (2.24) in exactly this row order.
//! * `w_p = [tau_{k-i}; ...; tau_{k-1}; y_{k-i}; ...; y_{k-1}]` (all torques first), where
//!   `k - 1` is the newest sample in the window; `tau_f = [tau_k; ...; tau_{k+i-1}]`.
//!   The predictor gives `[y_k; ...; y_{k+i-1}] ~ Lw w_p + Ltau tau_f` (2.14).
//!
//! # Scaling and the rank decision (a departure from the thesis: docs/design.md, "Identification")
//!
//! Before the rank decision the rows of `G` are divided by the standard deviation of their
//! signal (each torque component, each `q`, `qdot`, `qddot` component), computed over the
//! samples in the window and floored at `1e-3` of the signal's RMS ([`DataWindow::scales`]); the predictor is unscaled afterwards, so `Lw`, `Ltau` act on raw
//! data. The numerical rank counts the directions of the scaled `G` whose singular value
//! exceeds `rank_tolerance * sigma_max` (see [`IdentificationConfig::rank_tolerance`] for how
//! the Gram-matrix based solvers apply it).
//!
//! # Solvers
//!
//! [`PredictorMethod`]: the reference `PseudoInverse` and `QrSvd` work on the explicit Hankel
//! data; `CholeskySvd` and the default `RankDeficientCholesky` work on the Gram matrix kept by
//! the window. All four return the same truncated pseudo-inverse solution: to rounding on full
//! rank data and on data with a clear gap in the spectrum (noise-free linear systems); on data
//! whose spectrum decays without a gap (the arm) their ranks differ by a few and so do their
//! `Lw`, `Ltau` in the ill-determined directions, while their predictions agree (tests).
//! The default gathers the Gram matrix in the pivot order of its previous factorization, which
//! saves the pivoted Cholesky most of its row swaps; the pivot choice, and so the result, does not
//! depend on that order (up to exact ties).
//!
//! # One-step prediction
//!
//! [`Predictor::predict_next`] is the first block row of (2.14) with `tau_k` applied now and the
//! later torques of the horizon held at `tau_k`. On the arm's excitation data the held torques
//! change the one-step prediction by < 1 % of its error against the true later torques (the
//! least-squares weights of `y_k` on later torques are small); [`Predictor::predict_horizon`]
//! takes any future torques.
//!
//! # Per-sample cost
//!
//! [`Identifier::push`] updates the ring buffer and the Gram matrix by the entering and the
//! leaving column (2.32) in `O((8in)^2)`, plus a from-scratch rebuild every `rebuild_period`
//! pushes; [`Identifier::refresh`] computes a predictor from the Gram matrix in
//! `O((5in)^3 / 3 + 2 (3in) (5in)^2)` (pivoted Cholesky plus two triangular solves at full rank,
//! Courrieu's chain below it). Both run on workspaces allocated at construction and do not
//! allocate (checked with a counting allocator in `benches/identification.rs`; the unit tests
//! cannot install a global allocator without affecting the other tests of the crate).
//! Measured medians (criterion, one core of the 2-core Xeon this was developed on): push +
//! refresh 124 us at (n, i, j) = (2, 10, 1000) on arm data (rank 67 of 100), 80 us on full rank
//! random data, 1.22-1.33 ms at (6, 10, 600) on random data; a rebuild adds 125 us / 400 us to the
//! sample it falls on.

mod gate;
mod pivchol;
mod predictor;
mod solver;
mod state;
pub mod synthetic;
mod window;

#[cfg(test)]
mod tests;

pub use gate::{GatedPredictor, RefreshOutcome};
pub use predictor::Predictor;
pub use solver::SolverWorkspace;
pub use window::{DataWindow, HankelViews};

use thiserror::Error;

/// The most rows of `A = [Tp; Yp; Tf; Yf]` (8in) an identifier holds: 8 x 6 joints x a horizon
/// of 100; the Gram matrix is then 4800^2 doubles (184 MB).
pub const MAX_ROWS_A: usize = 4800;
/// The most columns (the window j) an identifier holds.
pub const MAX_WINDOW: usize = 100_000;
/// The most joints n an identifier holds (checked first, so that no size computed from a
/// forged configuration can overflow).
pub const MAX_JOINTS: usize = 16;
/// The most bytes an identifier may allocate ([`IdentificationConfig::memory_estimate`]):
/// checked before anything is allocated, also when a saved state is read back.
pub const MEMORY_BUDGET: u64 = 1 << 30;

/// Machine epsilon, used for the documented floor of the Gram-based rank decisions.
const EPS: f64 = f64::EPSILON;

/// Which solver computes `[Lw Ltau]` (2.13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
pub enum PredictorMethod {
    /// (2.13) as the reference: `Yf G^+` with `G^+` from a truncated SVD of the explicit
    /// (scaled) `G`; `O(i^2 j)`, exact tolerance semantics.
    PseudoInverse,
    /// (2.16)-(2.19): LQ (QR of `A^T`) of the explicit data, then a truncated SVD of the
    /// triangular `[R11 0; R21 R22]`; `O(i^2 j + i^3)`.
    QrSvd,
    /// (2.20)-(2.24): Cholesky factor of `A A^T` (columns with a vanishing pivot are left out,
    /// as `cholinc(., 'inf')` does), then a truncated SVD of its `G` block; `O(i^3)` on the Gram.
    CholeskySvd,
    /// Theorem 2.1, (2.27)-(2.30): pivoted (rank-revealing) Cholesky `G G^T = L^T L` and
    /// Courrieu's `(G G^T)^+ = L^T (L L^T)^-1 (L L^T)^-1 L`; `O(i^3)` on the Gram. The default.
    #[default]
    RankDeficientCholesky,
}

impl PredictorMethod {
    /// All four methods, reference first.
    pub const ALL: [PredictorMethod; 4] = [
        PredictorMethod::PseudoInverse,
        PredictorMethod::QrSvd,
        PredictorMethod::CholeskySvd,
        PredictorMethod::RankDeficientCholesky,
    ];

    /// Short name (used by benchmarks and logs).
    pub fn name(self) -> &'static str {
        match self {
            PredictorMethod::PseudoInverse => "pseudo_inverse",
            PredictorMethod::QrSvd => "qr_svd",
            PredictorMethod::CholeskySvd => "cholesky_svd",
            PredictorMethod::RankDeficientCholesky => "rank_deficient_cholesky",
        }
    }

    /// Whether the method works on the Gram matrix `A A^T` (true) or on the explicit data.
    pub fn uses_gram(self) -> bool {
        matches!(self, PredictorMethod::CholeskySvd | PredictorMethod::RankDeficientCholesky)
    }
}

/// Parameters of the identification engine.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdentificationConfig {
    /// `n`: number of joints (torque inputs); outputs are `3n`.
    pub joints: usize,
    /// `i`: prediction horizon, block rows of each Hankel matrix (2.8).
    pub horizon: usize,
    /// `j`: columns of the Hankel matrices (the data window).
    pub window: usize,
    /// Solver for `[Lw Ltau]`.
    pub method: PredictorMethod,
    /// Relative rank tolerance `rtol` on the row-scaled `G`: directions with singular value
    /// `<= rtol * sigma_max` are dropped. `PseudoInverse` and `QrSvd` apply it to the singular
    /// values of the data exactly. The Gram-based methods see squared singular values, whose
    /// rounding floor is about `m * eps` relative (`m = 5in`): they drop pivots
    /// `<= max(rtol^2, m * eps) * (largest pivot)` (and `CholeskySvd` then truncates its SVD at
    /// `max(rtol, sqrt(m * eps))`), so a tolerance below `sqrt(m * eps)` (1.5e-7 at `m = 100`)
    /// is clamped there. Default `1e-7` (prototype; `1e-7..1e-8` predicted equally well on the
    /// arm, numpy's default `eps * max(m, j)` did not).
    pub rank_tolerance: f64,
    /// Rebuild the Gram matrix from scratch ((2.26) recursion) every this many pushes once the
    /// window is full, bounding the drift of the per-sample update; 0 = never. Default 1000.
    pub rebuild_period: usize,
    /// Rank gate (Section 6.1): a new predictor replaces the current one only if its numerical
    /// rank is at least this. Default `2in + 2n` (prototype).
    pub min_rank: usize,
    /// Ridge (Tikhonov) term of the least squares (2.13), not in the thesis: `ridge * j` added to
    /// the diagonal of the row-scaled Gram matrix `D G G^T D` (rows of unit variance, so a
    /// fraction `ridge` of each diagonal entry) before the factorization; `rank_deficient_cholesky`
    /// only. A ridge makes every window full rank, so the rank gate passes every refresh: it is
    /// meant with the PRBS predictor kept (docs/design.md, "A ridge on the predictor"). Default 0.
    #[serde(default)]
    pub ridge: f64,
}

/// Refuse a `ridge` that is negative or not finite, or not 0 with a `method` other than
/// `rank_deficient_cholesky` (the only solver that takes it).
pub(crate) fn check_ridge(ridge: f64, method: PredictorMethod) -> Result<(), IdentificationError> {
    if !(ridge >= 0.0 && ridge.is_finite()) || (ridge > 0.0 && method != PredictorMethod::RankDeficientCholesky) {
        return Err(IdentificationError::InvalidConfig(format!(
            "ridge = {ridge} must be finite and >= 0, and 0 unless predictor_method is rank_deficient_cholesky"
        )));
    }
    Ok(())
}

impl IdentificationConfig {
    /// Defaults for `n` joints, horizon `i` and window `j` (see the field docs).
    pub fn new(joints: usize, horizon: usize, window: usize) -> Self {
        IdentificationConfig {
            joints,
            horizon,
            window,
            method: PredictorMethod::default(),
            rank_tolerance: 1e-7,
            rebuild_period: 1000,
            min_rank: 2 * horizon * joints + 2 * joints,
            ridge: 0.0,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), IdentificationError> {
        let bad = |s: String| Err(IdentificationError::InvalidConfig(s));
        if self.joints == 0 || self.horizon == 0 || self.window == 0 {
            return bad(format!(
                "joints, horizon and window must be >= 1 (got n = {}, i = {}, j = {})",
                self.joints, self.horizon, self.window
            ));
        }
        if self.joints > MAX_JOINTS {
            return bad(format!("{} joints, more than the identifier holds ({MAX_JOINTS})", self.joints));
        }
        // joints is bounded, so rows_a() cannot overflow once horizon is.
        if self.horizon > MAX_ROWS_A || self.window > MAX_WINDOW || self.rows_a() > MAX_ROWS_A {
            return bad(format!(
                "8in = 8 x {} x {} rows and a window of {} exceed what the identifier holds ({MAX_ROWS_A} rows, {MAX_WINDOW} columns)",
                self.horizon, self.joints, self.window
            ));
        }
        if self.memory_estimate() > MEMORY_BUDGET {
            return bad(format!(
                "the window ({} columns) and its workspaces for {} need about {} MB, more than {} MB",
                self.window,
                self.method.name(),
                self.memory_estimate() >> 20,
                MEMORY_BUDGET >> 20
            ));
        }
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return bad(format!("rank_tolerance must lie in (0, 1), got {}", self.rank_tolerance));
        }
        check_ridge(self.ridge, self.method)?;
        if self.min_rank > self.rows_g() {
            return bad(format!(
                "min_rank = {} exceeds the 5in = {} rows of G, no predictor could pass",
                self.min_rank,
                self.rows_g()
            ));
        }
        Ok(())
    }

    /// An upper estimate of the bytes the identifier allocates: the window's samples, the
    /// Gram matrix with the square workspaces of the solvers, and the explicit Hankel data of
    /// the solvers that work on it (checked against the allocator in tests/memory_budget.rs).
    /// Saturates rather than overflows, so that a forged configuration reads as too large.
    pub fn memory_estimate(&self) -> u64 {
        let (n, i, j) = (self.joints as u64, self.horizon as u64, self.window as u64);
        let rows_a = n.saturating_mul(i).saturating_mul(8);
        let samples = i.saturating_mul(2).saturating_add(j);
        // DataWindow's mirrored ring: 2 copies of (n torques + 3n outputs) per held sample.
        let window = n.saturating_mul(8).saturating_mul(samples);
        let gram = rows_a.saturating_mul(rows_a).saturating_mul(8);
        let explicit = if self.method.uses_gram() { 0 } else { rows_a.saturating_mul(4).saturating_mul(samples) };
        window.saturating_add(gram).saturating_add(explicit).saturating_mul(8)
    }

    /// `m = 5in`, rows of `G = [Tp; Yp; Tf]`.
    pub fn rows_g(&self) -> usize {
        5 * self.horizon * self.joints
    }

    /// `p = 3in`, rows of `Yf`.
    pub fn rows_yf(&self) -> usize {
        3 * self.horizon * self.joints
    }

    /// `8in`, rows of `A = [Tp; Yp; Tf; Yf]`.
    pub fn rows_a(&self) -> usize {
        8 * self.horizon * self.joints
    }

    /// `2i + j - 1`, samples held by the window.
    pub fn samples_needed(&self) -> usize {
        2 * self.horizon + self.window - 1
    }
}

/// Errors of the identification engine.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentificationError {
    /// A configuration parameter is out of range.
    #[error("invalid identification configuration: {0}")]
    InvalidConfig(String),
    /// A slice argument has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A sample contains NaN or an infinity; it was not stored.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// First offending index.
        index: usize,
    },
    /// The window is not yet full.
    #[error("not enough samples: the window holds {have} of the {need} needed")]
    NotEnoughSamples {
        /// Samples held.
        have: usize,
        /// `2i + j - 1`.
        need: usize,
    },
    /// No predictor has passed the rank gate yet.
    #[error("no predictor has passed the rank gate yet")]
    NoPredictor,
    /// A factorization failed (it should not on positive semidefinite data).
    #[error("numerical failure in {stage}")]
    NumericalFailure {
        /// Which step.
        stage: &'static str,
    },
}

/// The identification engine: window, solver workspaces and the gated current predictor.
///
/// Per sample the controller calls [`push`](Self::push), every `predictor_period` samples
/// [`refresh`](Self::refresh), and [`predict_next`](Self::predict_next) to publish `y_pred`.
pub struct Identifier {
    config: IdentificationConfig,
    window: DataWindow,
    solver: SolverWorkspace,
    candidate: Predictor,
    gated: GatedPredictor,
}

impl Identifier {
    /// Allocates every workspace for `config`.
    pub fn new(config: IdentificationConfig) -> Result<Self, IdentificationError> {
        config.validate()?;
        let window = DataWindow::new(&config)?;
        let solver = SolverWorkspace::new(&config);
        let candidate = Predictor::zeros(config.joints, config.horizon);
        let gated = GatedPredictor::new(config.joints, config.horizon, config.min_rank);
        Ok(Identifier { config, window, solver, candidate, gated })
    }

    /// The configuration.
    pub fn config(&self) -> &IdentificationConfig {
        &self.config
    }

    /// The data window (Hankel views, Gram matrix, `w_p`, dump).
    pub fn window(&self) -> &DataWindow {
        &self.window
    }

    /// Appends `(tau_k, y_k)` and updates the Gram matrix (2.32). A rejected sample (wrong
    /// length, non-finite) leaves the window unchanged.
    pub fn push(&mut self, tau: &[f64], y: &[f64]) -> Result<(), IdentificationError> {
        self.window.push(tau, y)
    }

    /// Computes a predictor from the current window with the configured method and offers it
    /// to the rank gate; the current predictor changes only if the outcome is `Accepted`.
    pub fn refresh(&mut self) -> Result<RefreshOutcome, IdentificationError> {
        self.compute_candidate(self.config.method)?;
        Ok(self.gated.offer(&mut self.candidate))
    }

    /// As [`Identifier::refresh`], except that with `withhold` a candidate the gate would accept
    /// is discarded instead (None; the current predictor stays).
    pub fn refresh_unless(&mut self, withhold: bool) -> Result<Option<RefreshOutcome>, IdentificationError> {
        self.compute_candidate(self.config.method)?;
        if withhold && self.candidate.rank >= self.gated.min_rank() {
            return Ok(None);
        }
        Ok(Some(self.gated.offer(&mut self.candidate)))
    }

    /// Computes a predictor with `method` into the candidate slot without touching the
    /// current predictor or the gate (for comparisons and benchmarks).
    pub fn compute_candidate(&mut self, method: PredictorMethod) -> Result<&Predictor, IdentificationError> {
        self.solver.solve(&self.window, method, self.config.rank_tolerance, self.config.ridge, &mut self.candidate)?;
        Ok(&self.candidate)
    }

    /// Rebuilds the Gram matrix from scratch ((2.26) recursion).
    pub fn rebuild_gram(&mut self) -> Result<(), IdentificationError> {
        self.window.rebuild()
    }

    /// The current (last accepted) predictor, if any passed the gate yet.
    pub fn predictor(&self) -> Option<&Predictor> {
        self.gated.current()
    }

    /// Makes a copy of `p` (of this identifier's sizes) the current predictor, bypassing the
    /// gate: a predictor saved earlier, reinstated after a change (src/change.rs).
    pub fn reinstate(&mut self, p: &Predictor) -> Result<(), IdentificationError> {
        if !p.fits(self.config.joints, self.config.horizon) {
            return Err(IdentificationError::DimensionMismatch {
                what: "reinstated predictor joints x horizon",
                expected: self.config.joints * self.config.horizon,
                got: p.joints() * p.horizon(),
            });
        }
        self.gated.reinstate(p);
        Ok(())
    }

    /// The gate with its counters.
    pub fn gate(&self) -> &GatedPredictor {
        &self.gated
    }

    /// Rank of the last computed candidate (accepted or not), 0 before the first refresh.
    pub fn last_rank(&self) -> usize {
        self.gated.last_rank()
    }

    /// One-step-ahead prediction of `y_k` (3n values into `out`): the first block row of
    /// (2.14) with `w_p` from the window (newest sample `k - 1`), `tau_now = tau_k`, and the
    /// later torques of the horizon held at `tau_now` (see [`Predictor::predict_next`]).
    pub fn predict_next(&self, tau_now: &[f64], out: &mut [f64]) -> Result<(), IdentificationError> {
        let p = self.gated.current().ok_or(IdentificationError::NoPredictor)?;
        p.predict_next_from_window(&self.window, tau_now, out)
    }
}
