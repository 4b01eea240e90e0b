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
//! `contact_force`) nothing is detected.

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
}

impl ChangeConfig {
    /// No detection: every refresh is offered to the rank gate.
    pub const OFF: ChangeConfig =
        ChangeConfig { threshold: 0.0, memory: 1.0, dither: 0.0, gamma_factor: 1.0, contact_force: 1.0 };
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
}

impl ChangeMonitor {
    /// Observe the prediction error `error` of a control sample of length `dt`; `hold_samples`
    /// is how long a detection holds the predictor, `armed` whether one may happen now (not in
    /// contact). Returns whether a change was detected now.
    pub fn observe(&mut self, config: &ChangeConfig, error: f64, dt: f64, hold_samples: u64, armed: bool) -> bool {
        // memory > 0, so nothing is detected at the first observation, before mean_square exists
        let warm = self.observed as f64 * dt >= config.memory;
        let e2 = error * error;
        let detected = armed && warm && config.threshold > 0.0 && e2 > config.threshold * config.threshold * self.mean_square;
        let a = (dt / config.memory).min(1.0);
        self.mean_square = if self.observed == 0 { e2 } else { (1.0 - a) * self.mean_square + a * e2 };
        self.observed = self.observed.saturating_add(1);
        if detected {
            self.hold = hold_samples;
            self.detections += 1;
        } else {
            self.hold = self.hold.saturating_sub(1);
        }
        detected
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

    const ON: ChangeConfig = ChangeConfig { threshold: 10.0, memory: 1.0, dither: 0.0, gamma_factor: 3.0, contact_force: 1.0 };

    #[test]
    fn a_jump_of_the_error_holds_the_predictor_for_the_given_samples() {
        let mut m = ChangeMonitor::default();
        for _ in 0..500 {
            assert!(!m.observe(&ON, 1e-3, 0.01, 7, true));
        }
        assert!(!m.holding());
        assert!(m.observe(&ON, 0.02, 0.01, 7, true), "20 times the running RMS");
        for _ in 0..6 {
            m.observe(&ON, 1e-3, 0.01, 7, true);
            assert!(m.holding());
        }
        m.observe(&ON, 1e-3, 0.01, 7, true);
        assert!(!m.holding());
        assert_eq!(m.detections(), 1);
    }

    #[test]
    fn nothing_is_detected_before_memory_seconds_of_control() {
        let mut early = ChangeMonitor::default();
        for _ in 0..50 {
            early.observe(&ON, 1e-3, 0.01, 7, true);
        }
        assert!(!early.observe(&ON, 1.0, 0.01, 7, true), "0.5 s observed, memory 1 s");
        let mut late = ChangeMonitor::default();
        for _ in 0..100 {
            late.observe(&ON, 1e-3, 0.01, 7, true);
        }
        assert!(late.observe(&ON, 1.0, 0.01, 7, true), "1 s observed");
    }

    #[test]
    fn nothing_is_detected_unarmed_and_the_average_keeps_running() {
        let mut m = ChangeMonitor::default();
        for _ in 0..100 {
            m.observe(&ON, 1e-3, 0.01, 7, true);
        }
        assert!(!m.observe(&ON, 1.0, 0.01, 7, false), "in contact");
        assert!(!m.holding());
        // the jump entered the average: a second one of the same size is no longer 10 times it
        assert!(!m.observe(&ON, 1.0, 0.01, 7, true));
    }

    #[test]
    fn a_steady_error_or_a_zero_threshold_detects_nothing() {
        let mut m = ChangeMonitor::default();
        for k in 0..1000 {
            let e = 1e-3 * (1.0 + 0.5 * (k as f64 * 0.37).sin());
            assert!(!m.observe(&ON, e, 0.01, 7, true));
        }
        let mut off = ChangeMonitor::default();
        off.observe(&ChangeConfig::OFF, 1e-6, 0.01, 7, true);
        assert!(!off.observe(&ChangeConfig::OFF, 1e6, 0.01, 7, true));
    }

    #[test]
    fn the_running_rms_follows_a_lasting_change() {
        let mut m = ChangeMonitor::default();
        for _ in 0..100 {
            m.observe(&ON, 1e-3, 0.01, 7, true);
        }
        // a lasting tenfold error: detected once, then the average catches up within memory
        let hits = (0..300).filter(|_| m.observe(&ON, 5e-2, 0.01, 7, true)).count();
        assert!((1..=30).contains(&hits), "{hits}");
        assert!(!m.observe(&ON, 5e-2, 0.01, 7, true));
    }
}
