//! Rank gate (Section 6.1): a new predictor replaces the current one only while the data
//! window is rich enough; otherwise the last good predictor stays.

use super::predictor::Predictor;

/// What became of a freshly computed predictor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefreshOutcome {
    /// Rank `>= min_rank`: it is now the current predictor.
    Accepted {
        /// Its numerical rank.
        rank: usize,
    },
    /// Rank `< min_rank`: discarded.
    Rejected {
        /// Its numerical rank.
        rank: usize,
        /// The gate's threshold.
        min_rank: usize,
        /// Whether an earlier good predictor stays current (false: none exists yet, so the
        /// controller must stay in excitation).
        kept_previous: bool,
    },
}

impl RefreshOutcome {
    /// Whether the candidate became current.
    pub fn accepted(&self) -> bool {
        matches!(self, RefreshOutcome::Accepted { .. })
    }

    /// Rank of the candidate.
    pub fn rank(&self) -> usize {
        match *self {
            RefreshOutcome::Accepted { rank } | RefreshOutcome::Rejected { rank, .. } => rank,
        }
    }
}

/// The current predictor behind a rank gate, with counters.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct GatedPredictor {
    current: Predictor,
    valid: bool,
    min_rank: usize,
    accepted: usize,
    rejected: usize,
    last_rank: usize,
}

impl GatedPredictor {
    /// Check the sizes of a deserialized gate against `config`.
    pub(super) fn check_consistent(&self, config: &super::IdentificationConfig) -> Result<(), String> {
        let ok = self.current.fits(config.joints, config.horizon) && self.min_rank == config.min_rank;
        if ok {
            Ok(())
        } else {
            Err("identification predictor does not match its configuration".into())
        }
    }

    /// No current predictor yet; storage for one is allocated here.
    pub fn new(joints: usize, horizon: usize, min_rank: usize) -> Self {
        GatedPredictor {
            current: Predictor::zeros(joints, horizon),
            valid: false,
            min_rank,
            accepted: 0,
            rejected: 0,
            last_rank: 0,
        }
    }

    /// Offers `candidate`: if `candidate.rank >= min_rank` it becomes current (swapped in, so
    /// `candidate` then holds the previous storage; no allocation), otherwise nothing changes.
    pub fn offer(&mut self, candidate: &mut Predictor) -> RefreshOutcome {
        let rank = candidate.rank;
        self.last_rank = rank;
        if rank >= self.min_rank {
            std::mem::swap(&mut self.current, candidate);
            self.valid = true;
            self.accepted += 1;
            RefreshOutcome::Accepted { rank }
        } else {
            self.rejected += 1;
            RefreshOutcome::Rejected { rank, min_rank: self.min_rank, kept_previous: self.valid }
        }
    }

    /// Makes a copy of `p` current (no allocation: the storage is reused), as if accepted.
    pub fn reinstate(&mut self, p: &Predictor) {
        self.current.lw.copy_from(&p.lw);
        self.current.ltau.copy_from(&p.ltau);
        self.current.rank = p.rank;
        self.valid = true;
    }

    /// The last accepted predictor, if any.
    pub fn current(&self) -> Option<&Predictor> {
        self.valid.then_some(&self.current)
    }

    /// The threshold.
    pub fn min_rank(&self) -> usize {
        self.min_rank
    }

    /// Changes the threshold (takes effect at the next offer).
    pub fn set_min_rank(&mut self, min_rank: usize) {
        self.min_rank = min_rank;
    }

    /// Offers accepted so far.
    pub fn accepted_count(&self) -> usize {
        self.accepted
    }

    /// Offers rejected so far.
    pub fn rejected_count(&self) -> usize {
        self.rejected
    }

    /// Rank of the last offered candidate (0 before the first offer).
    pub fn last_rank(&self) -> usize {
        self.last_rank
    }
}
