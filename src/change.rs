//! Change-aware identification (docs/design.md, "Sudden changes"): a change of the arm (a
//! payload picked up, a first contact) is detected from the one-step prediction error, and the
//! predictor is then held until the data window holds only samples taken after it.
//!
//! Why: refreshed in control, the predictor is identified from closed-loop data. After a
//! change the window mixes both regimes, and a predictor fitted to the mixture (the rank gate
//! passes it) can throw the arm about, while the predictor of before the change, stale as it
//! is, holds the arm as a computed-torque law holds it with a stale model
//! (docs/results.md, "Sudden changes on a family of arms"). The thesis refreshes at every
//! sample (Section 6.1).
//!
//! Detection: with `e_k` the prediction error (the `prediction_error` output) and `s_k` its
//! running mean square (an exponential average of time constant `memory`), a change is detected
//! at `e_k > threshold sqrt(s_k-1)`, once `memory` s of control have been observed. From then
//! on no refresh is accepted for `window + 2i - 1` samples (every detection restarts the
//! count), optionally with a burst of dither. In contact (a measured force above
//! `contact_force`) nothing is detected from the error; with `at_contact` the start of a contact
//! is a change itself (the force sensor sees the arm change before the error does; off by
//! default: docs/results.md, "Sudden changes on a family of arms").
//!
//! With `after_calm` the controller also takes as a change the first window the rank gate would
//! accept after it rejected every window of calm control for a whole window: that candidate is
//! discarded and the current predictor held ([`ChangeMonitor::hold_now`]). A payload that barely
//! moves the prediction error is seen so, before the predictor of both regimes is accepted.

use serde::{Deserialize, Serialize};

/// The parameters of the change monitor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChangeConfig {
    /// A change is detected when the prediction error exceeds this multiple of its running RMS
    /// (0: never; then the predictor is refreshed as the thesis has it).
    pub threshold: f64,
    /// Time constant of the running RMS (s).
    pub memory: f64,
    /// Dither while the predictor is held after a change: this fraction of the excitation
    /// amplitude, as the `dither` parameter (whichever is larger applies).
    pub dither: f64,
    /// gamma_factor while the predictor is held after a change (whichever is larger applies):
    /// a stale predictor's law needs the margin.
    pub gamma_factor: f64,
    /// A measured force above this (N, any coordinate) is a contact, and no change is detected
    /// in contact: the force sensor sees it, the interaction laws are made for it, and the
    /// predictor re-learns the arm in contact.
    pub contact_force: f64,
    /// The start of a contact (a measured force above `contact_force` after a control sample
    /// without one) is a change.
    #[serde(default)]
    pub at_contact: bool,
    /// A window the rank gate would accept after it rejected every window of calm control for
    /// a whole window is a change: that candidate is discarded and the current predictor held.
    #[serde(default)]
    pub after_calm: bool,
}

/// What a detected change was detected from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChangeKind {
    /// The prediction error jumped (`threshold`).
    PredictionError,
    /// A contact started (`at_contact`).
    Contact,
    /// The rank gate would accept a window after it rejected every window of calm control for
    /// a whole window (`after_calm`): the window's newest samples differ from the arm the
    /// calm ones showed.
    AcceptedAfterCalm,
}

impl ChangeConfig {
    /// No detection: every refresh is offered to the rank gate.
    pub const OFF: ChangeConfig = ChangeConfig {
        threshold: 0.0,
        memory: 1.0,
        dither: 0.0,
        gamma_factor: 1.0,
        contact_force: 1.0,
        at_contact: false,
        after_calm: false,
    };
}

/// The monitor's state (part of the FMU state).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ChangeMonitor {
    /// Running mean square of the prediction error (meaningless while `observed` is 0).
    mean_square: f64,
    /// Samples the predictor is still held for.
    hold: u64,
    /// Changes detected so far.
    detections: u64,
    /// Samples observed so far: nothing is detected before `memory` s of them (the running
    /// RMS means nothing yet).
    observed: u64,
    /// The last observed sample was in contact.
    #[serde(default)]
    in_contact: bool,
}

impl ChangeMonitor {
    /// Observe the prediction error `error` of a control sample of length `dt`, in `contact` or
    /// not; `hold_samples` is how long a detection holds the predictor. Returns what a change
    /// was detected from now, if one was.
    pub fn observe(
        &mut self,
        config: &ChangeConfig,
        error: f64,
        dt: f64,
        hold_samples: u64,
        contact: bool,
    ) -> Option<ChangeKind> {
        // memory > 0, so nothing is detected at the first observation, before mean_square exists
        let warm = self.observed as f64 * dt >= config.memory;
        let e2 = error * error;
        let jumped = !contact && warm && config.threshold > 0.0 && e2 > config.threshold * config.threshold * self.mean_square;
        // a contact already there at the first control sample did not start in control
        let touched = config.at_contact && contact && !self.in_contact && self.observed > 0;
        let a = (dt / config.memory).min(1.0);
        self.mean_square = if self.observed == 0 { e2 } else { (1.0 - a) * self.mean_square + a * e2 };
        self.observed = self.observed.saturating_add(1);
        self.in_contact = contact;
        let kind = match (touched, jumped) {
            (true, _) => Some(ChangeKind::Contact),
            (false, true) => Some(ChangeKind::PredictionError),
            (false, false) => None,
        };
        if kind.is_some() {
            self.hold_now(hold_samples);
        } else {
            self.hold = self.hold.saturating_sub(1);
        }
        kind
    }

    /// A change detected now (by `observe`, or by the controller itself:
    /// `ChangeKind::AcceptedAfterCalm`): the predictor is held for `hold_samples` from now.
    pub fn hold_now(&mut self, hold_samples: u64) {
        self.hold = hold_samples;
        self.detections += 1;
    }

    /// Whether the predictor is held (a change was detected within the last window).
    pub fn holding(&self) -> bool {
        self.hold > 0
    }

    /// Changes detected so far.
    pub fn detections(&self) -> u64 {
        self.detections
    }

    /// Whether the state is one the monitor can be in (a restored FMU state).
    pub fn is_valid(&self) -> bool {
        self.mean_square.is_finite() && self.mean_square >= 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ON: ChangeConfig = ChangeConfig {
        threshold: 10.0,
        memory: 1.0,
        dither: 0.0,
        gamma_factor: 3.0,
        contact_force: 1.0,
        at_contact: false,
        after_calm: false,
    };
    const FREE: bool = false;
    const CONTACT: bool = true;
    const ERROR: Option<ChangeKind> = Some(ChangeKind::PredictionError);

    #[test]
    fn a_jump_of_the_error_holds_the_predictor_for_the_given_samples() {
        let mut m = ChangeMonitor::default();
        for _ in 0..500 {
            assert_eq!(m.observe(&ON, 1e-3, 0.01, 7, FREE), None);
        }
        assert!(!m.holding());
        assert_eq!(m.observe(&ON, 0.02, 0.01, 7, FREE), ERROR, "20 times the running RMS");
        for _ in 0..6 {
            m.observe(&ON, 1e-3, 0.01, 7, FREE);
            assert!(m.holding());
        }
        m.observe(&ON, 1e-3, 0.01, 7, FREE);
        assert!(!m.holding());
        assert_eq!(m.detections(), 1);
    }

    #[test]
    fn nothing_is_detected_before_memory_seconds_of_control() {
        let mut early = ChangeMonitor::default();
        for _ in 0..50 {
            early.observe(&ON, 1e-3, 0.01, 7, FREE);
        }
        assert_eq!(early.observe(&ON, 1.0, 0.01, 7, FREE), None, "0.5 s observed, memory 1 s");
        let mut late = ChangeMonitor::default();
        for _ in 0..100 {
            late.observe(&ON, 1e-3, 0.01, 7, FREE);
        }
        assert_eq!(late.observe(&ON, 1.0, 0.01, 7, FREE), ERROR, "1 s observed");
    }

    #[test]
    fn nothing_is_detected_from_the_error_in_contact_and_the_average_keeps_running() {
        let mut m = ChangeMonitor::default();
        for _ in 0..100 {
            m.observe(&ON, 1e-3, 0.01, 7, FREE);
        }
        assert_eq!(m.observe(&ON, 1.0, 0.01, 7, CONTACT), None, "in contact");
        assert!(!m.holding());
        // the jump entered the average: a second one of the same size is no longer 10 times it
        assert_eq!(m.observe(&ON, 1.0, 0.01, 7, FREE), None);
    }

    #[test]
    fn a_steady_error_or_a_zero_threshold_detects_nothing() {
        let mut m = ChangeMonitor::default();
        for k in 0..1000 {
            let e = 1e-3 * (1.0 + 0.5 * (k as f64 * 0.37).sin());
            assert_eq!(m.observe(&ON, e, 0.01, 7, FREE), None);
        }
        let mut off = ChangeMonitor::default();
        off.observe(&ChangeConfig::OFF, 1e-6, 0.01, 7, FREE);
        assert_eq!(off.observe(&ChangeConfig::OFF, 1e6, 0.01, 7, FREE), None);
    }

    #[test]
    fn the_running_rms_follows_a_lasting_change() {
        let mut m = ChangeMonitor::default();
        for _ in 0..100 {
            m.observe(&ON, 1e-3, 0.01, 7, FREE);
        }
        // a lasting tenfold error: detected once, then the average catches up within memory
        let hits = (0..300).filter(|_| m.observe(&ON, 5e-2, 0.01, 7, FREE).is_some()).count();
        assert!((1..=30).contains(&hits), "{hits}");
        assert_eq!(m.observe(&ON, 5e-2, 0.01, 7, FREE), None);
    }

    #[test]
    fn a_hold_started_by_the_controller_counts_as_a_detection_and_runs_out() {
        let mut m = ChangeMonitor::default();
        m.hold_now(3);
        assert!(m.holding());
        assert_eq!(m.detections(), 1);
        for _ in 0..3 {
            assert!(m.holding());
            m.observe(&ON, 1e-3, 0.01, 7, FREE);
        }
        assert!(!m.holding());
    }

    #[test]
    fn with_at_contact_the_start_of_each_contact_is_a_change() {
        let on = ChangeConfig { at_contact: true, ..ON };
        let mut m = ChangeMonitor::default();
        // a contact at the first control sample did not start in control
        assert_eq!(m.observe(&on, 1e-3, 0.01, 7, CONTACT), None);
        assert_eq!(m.observe(&on, 1e-3, 0.01, 7, FREE), None);
        // early in control, before memory: a contact is still seen
        assert_eq!(m.observe(&on, 5.0, 0.01, 7, CONTACT), Some(ChangeKind::Contact));
        assert!(m.holding());
        for _ in 0..20 {
            assert_eq!(m.observe(&on, 5.0, 0.01, 7, CONTACT), None, "the same contact");
        }
        assert!(!m.holding());
        m.observe(&on, 1e-3, 0.01, 7, FREE);
        assert_eq!(m.observe(&on, 1e-3, 0.01, 7, CONTACT), Some(ChangeKind::Contact), "a contact again");
        assert_eq!(m.detections(), 2);
        // off: contacts detect nothing
        let mut off = ChangeMonitor::default();
        for k in 0..200 {
            assert_eq!(off.observe(&ON, 1e-3, 0.01, 7, k % 2 == 0), None);
        }
    }
}
