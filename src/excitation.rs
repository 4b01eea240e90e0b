//! The excitation phase: a seeded, persistently exciting torque that lets the controller
//! identify the arm before it controls it (thesis 2.2 and 6.1; docs/design.md, "Excitation").
//!
//! The torque at sample k (time t = k dt since the start) is
//!
//! ```text
//! tau_k = a(t) A_j s_j(k) + kp(t) (q0 - q_k) - kd(t) qdot_k          (joint j)
//! ```
//!
//! - `s_j(k)` in {-1, +1}: a maximal-length PRBS from a 31-bit LFSR (x^31 + x^28 + 1), one
//!   per joint, seeded from `excitation_seed`, holding each level for `hold_samples` samples;
//! - `a(t)`: 1 during the PRBS part, then a linear taper to 0 over `taper_time`, ending at
//!   `prbs_end = excitation_time - settle_time`;
//! - the weak joint-space hold (switchable): the thesis' arm has no gravity and drifts away
//!   under pure excitation, while the predictor is only valid near where it was trained
//!   (thesis 6.2). The hold keeps it near the configuration q0 of the first sample; its gains
//!   ramp from `hold_gains` to the stiffer `settle_gains` over `taper_time` after `prbs_end`,
//!   so that control starts at rest near q0.
//!
//! The recorded torque is the total torque applied (after saturation), so the predictor sees
//! exactly what the arm received.

use serde::{Deserialize, Serialize};

/// Parameters of the excitation phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExcitationConfig {
    /// PRBS amplitude per joint (N m).
    pub amplitude: Vec<f64>,
    pub seed: u32,
    /// Samples per PRBS level (>= 1).
    pub hold_samples: u32,
    /// End of the PRBS part (s from the start): excitation_time - settle_time.
    pub prbs_end: f64,
    /// Length of the amplitude taper and of the gain ramp (s).
    pub taper_time: f64,
    pub joint_hold: bool,
    /// [kp, kd] during the PRBS.
    pub hold_gains: [f64; 2],
    /// [kp, kd] while settling.
    pub settle_gains: [f64; 2],
    /// Per joint, a factor on both gain pairs (empty: 1 for every joint): a light wrist needs
    /// a gentler hold than a shoulder (kd dt / M_jj must stay well below 2 for a sampled hold).
    #[serde(default)]
    pub gain_scale: Vec<f64>,
}

/// Maximal-length 31-bit Fibonacci LFSR, taps 31 and 28 (period 2^31 - 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Lfsr(u32);

impl Lfsr {
    const MASK: u32 = 0x7fff_ffff;

    /// A register seeded from `seed` and a stream index, never all zeros.
    pub fn new(seed: u32, stream: u32) -> Self {
        let mut z = (u64::from(seed) << 32 | u64::from(stream)).wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        let r = ((z ^ (z >> 31)) as u32) & Self::MASK;
        Lfsr(if r == 0 { 1 } else { r })
    }

    /// The current level, +1 or -1.
    pub fn level(self) -> f64 {
        if self.0 & 1 == 1 {
            1.0
        } else {
            -1.0
        }
    }

    pub fn advance(&mut self) {
        let bit = ((self.0 >> 30) ^ (self.0 >> 27)) & 1;
        self.0 = ((self.0 << 1) | bit) & Self::MASK;
    }
}

/// The excitation generator's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    pub config: ExcitationConfig,
    registers: Vec<Lfsr>,
    /// Samples spent on the current PRBS level.
    in_level: u32,
    /// The configuration held, taken from the first sample.
    q0: Option<Vec<f64>>,
}

impl Excitation {
    pub fn new(config: ExcitationConfig) -> Self {
        let registers = (0..config.amplitude.len() as u32).map(|j| Lfsr::new(config.seed, j)).collect();
        Excitation { config, registers, in_level: 0, q0: None }
    }

    /// Check the internal state's sizes (a deserialized FMU state).
    pub fn validate(&self, joints: usize) -> Result<(), String> {
        let ok = self.config.amplitude.len() == joints
            && self.registers.len() == joints
            && self.config.hold_samples >= 1
            && self.q0.as_ref().is_none_or(|q| q.len() == joints);
        if ok {
            Ok(())
        } else {
            Err("excitation state has the wrong size".into())
        }
    }

    /// Amplitude factor a(t) of the PRBS.
    pub fn taper(&self, t: f64) -> f64 {
        let c = &self.config;
        ramp_down(t, c.prbs_end - c.taper_time, c.prbs_end)
    }

    /// Hold gains [kp, kd] at time t.
    pub fn gains(&self, t: f64) -> [f64; 2] {
        let c = &self.config;
        let w = 1.0 - ramp_down(t, c.prbs_end, c.prbs_end + c.taper_time);
        [0, 1].map(|k| (1.0 - w) * c.hold_gains[k] + w * c.settle_gains[k])
    }

    /// The held configuration: q0 once the first sample was committed, else the current q.
    pub fn q0<'a>(&'a self, q: &'a [f64]) -> &'a [f64] {
        self.q0.as_deref().unwrap_or(q)
    }

    /// The torque at time t (s since the start) for the measurement `y = [q; qdot; qddot]`,
    /// before saturation. Pure: the sample is committed by [`Excitation::commit`].
    pub fn torque(&self, t: f64, y: &[f64], tau: &mut [f64]) {
        let n = tau.len();
        let (q, qdot) = (&y[..n], &y[n..2 * n]);
        let a = self.taper(t);
        let [kp, kd] = self.gains(t);
        let q0 = self.q0(q);
        for j in 0..n {
            let prbs = a * self.config.amplitude[j] * self.registers[j].level();
            let s = self.config.gain_scale.get(j).copied().unwrap_or(1.0);
            let hold = if self.config.joint_hold { s * (kp * (q0[j] - q[j]) - kd * qdot[j]) } else { 0.0 };
            tau[j] = prbs + hold;
        }
    }

    /// The dither of the control phase: `fraction` of the PRBS amplitude, same sequence (the
    /// registers keep running after the excitation), added to the law's torque.
    pub fn dither(&self, fraction: f64, tau: &mut [f64]) {
        for (j, t) in tau.iter_mut().enumerate() {
            *t += fraction * self.config.amplitude[j] * self.registers[j].level();
        }
    }

    /// Commit the sample: remember q0 on the first one, advance the PRBS.
    pub fn commit(&mut self, y: &[f64]) {
        let n = self.registers.len();
        if self.q0.is_none() {
            self.q0 = Some(y[..n].to_vec());
        }
        self.in_level += 1;
        if self.in_level >= self.config.hold_samples {
            self.in_level = 0;
            self.registers.iter_mut().for_each(Lfsr::advance);
        }
    }
}

/// 1 before `from`, 0 after `to`, linear between (a step at `to` when from >= to).
fn ramp_down(t: f64, from: f64, to: f64) -> f64 {
    if t >= to {
        0.0
    } else if t <= from {
        1.0
    } else {
        (to - t) / (to - from)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ExcitationConfig {
        ExcitationConfig {
            amplitude: vec![8.0, 3.0],
            seed: 1,
            hold_samples: 5,
            prbs_end: 8.0,
            taper_time: 0.5,
            joint_hold: true,
            hold_gains: [30.0, 10.0],
            settle_gains: [100.0, 40.0],
            gain_scale: Vec::new(),
        }
    }

    #[test]
    fn lfsr_has_maximal_period_structure_and_balanced_levels() {
        // A maximal-length sequence has 2^30 ones and 2^30 - 1 zeros per period; over a long
        // prefix the mean level is close to 0 (|mean| < 4 / sqrt(N) here, N = 2^20).
        let mut r = Lfsr::new(1, 0);
        let n = 1 << 20;
        let mut sum = 0.0;
        let first = r;
        for k in 0..n {
            sum += r.level();
            r.advance();
            assert!(r != first || k == n - 1, "the register repeated after {k} steps");
        }
        assert!((sum / n as f64).abs() < 4.0 / (n as f64).sqrt());
        assert_ne!(Lfsr::new(1, 0), Lfsr::new(1, 1));
        assert_ne!(Lfsr::new(1, 0), Lfsr::new(2, 0));
    }

    #[test]
    fn levels_hold_for_hold_samples_and_torque_respects_the_amplitude() {
        let mut e = Excitation::new(config());
        let y = [0.7, 1.5, 0.0, 0.0, 0.0, 0.0];
        let mut tau = [0.0; 2];
        let mut changes = 0;
        let mut last = [0.0; 2];
        // 700 samples of 10 ms: 7 s, before the taper starts at 7.5 s.
        for k in 0..700 {
            e.torque(k as f64 * 0.01, &y, &mut tau);
            // At q = q0, qdot = 0 the hold is zero: the torque is the PRBS.
            assert_eq!(tau[0].abs(), 8.0);
            assert_eq!(tau[1].abs(), 3.0);
            if k % 5 != 0 {
                assert_eq!(tau, last, "the level changed inside a hold period at k = {k}");
            } else if tau != last {
                changes += 1;
            }
            last = tau;
            e.commit(&y);
        }
        assert!(changes > 50, "either joint's level switches in about 3 of 4 periods; got {changes} of 140");
    }

    #[test]
    fn taper_and_gain_ramp_are_continuous_and_end_in_the_settle_gains() {
        let e = Excitation::new(config());
        assert_eq!(e.taper(7.0), 1.0);
        assert!((e.taper(7.75) - 0.5).abs() < 1e-12);
        assert_eq!(e.taper(8.0), 0.0);
        assert_eq!(e.gains(7.9), [30.0, 10.0]);
        assert_eq!(e.gains(8.25), [65.0, 25.0]);
        assert_eq!(e.gains(9.0), [100.0, 40.0]);
        let mut prev = e.taper(0.0);
        for k in 1..10_000 {
            let a = e.taper(k as f64 * 1e-3);
            assert!(a <= prev && prev - a <= 1e-3 / 0.5 + 1e-12);
            prev = a;
        }
    }

    #[test]
    fn hold_pulls_towards_the_first_configuration() {
        let mut e = Excitation::new(ExcitationConfig { amplitude: vec![0.0, 0.0], ..config() });
        e.commit(&[0.7, 1.5, 0.0, 0.0, 0.0, 0.0]);
        let mut tau = [0.0; 2];
        e.torque(1.0, &[0.8, 1.4, 0.5, 0.0, 0.0, 0.0], &mut tau);
        assert!((tau[0] - (30.0 * -0.1 - 10.0 * 0.5)).abs() < 1e-12);
        assert!((tau[1] - 30.0 * 0.1).abs() < 1e-12);
    }

    #[test]
    fn same_seed_same_sequence() {
        let run = |seed| {
            let mut e = Excitation::new(ExcitationConfig { seed, ..config() });
            let mut out = Vec::new();
            let y = [0.7, 1.5, 0.0, 0.0, 0.0, 0.0];
            for k in 0..200 {
                let mut tau = [0.0; 2];
                e.torque(k as f64 * 0.01, &y, &mut tau);
                out.push(tau);
                e.commit(&y);
            }
            out
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
