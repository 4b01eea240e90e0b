//! The controller that sequences a sample (thesis Figure 6.1): read y and r, record the data,
//! compute the torque, publish the diagnostics. Safe Rust, independent of FMI.
//!
//! A sample is computed by [`Controller::sample`] (pure: it may run several times while a
//! master sets inputs) and committed once by [`Controller::commit`] when the communication
//! step is taken.
//!
//! Sampling convention (reading notes, working formulation item 5): tau_k is held over
//! [t_k, t_k+1); the y seen at t_k+1 is the measurement at the end of that interval, so the
//! identification data pairs tau_k with the y of the next sample.

use crate::excitation::{Excitation, ExcitationConfig};
use crate::identification::{IdentificationConfig, IdentificationError, Identifier, RefreshOutcome};
use crate::kinematics::{Kinematics, Planar2R};
use crate::weights::{ChannelWeight, WeightDesign};
use crate::variables::MODE_EXCITATION;
use serde::{Deserialize, Serialize};

/// The control laws of the `law` parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    Hinf = 1,
    H2 = 2,
    Robust = 3,
    Hybrid = 4,
    Impedance = 5,
    BiasRemoval = 6,
}

impl Law {
    pub fn from_value(v: i32) -> Option<Law> {
        [Law::Hinf, Law::H2, Law::Robust, Law::Hybrid, Law::Impedance, Law::BiasRemoval].into_iter().find(|l| *l as i32 == v)
    }
    pub fn name(self) -> &'static str {
        crate::variables::LAW_TYPE.name_of(self as i32).expect("every law is an item of the Law enumeration")
    }
}

/// Everything the controller is configured with, validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    pub link_length: [f64; 2],
    pub sample_time: f64,
    pub horizon: usize,
    pub window: usize,
    /// Solver, rank tolerance, rank gate and Gram rebuild period (horizon and window as above).
    pub identification: IdentificationConfig,
    /// Samples between predictor refreshes.
    pub predictor_period: usize,
    pub excitation_time: f64,
    pub settle_time: f64,
    pub excitation: ExcitationConfig,
    pub tau_max: [f64; 2],
    pub law: Law,
    pub gamma_factor: f64,
    pub lambda_fixed: f64,
    pub d_max: f64,
    /// The s-domain weights W1, W2 (discretized by Tustin at sample_time).
    pub weights: WeightDesign,
}

/// A parameter the controller cannot work with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("parameter {name} = {value} must be {requirement}")]
    Invalid { name: &'static str, value: String, requirement: &'static str },
    #[error("parameter law = {0} is not one of hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6")]
    UnknownLaw(i32),
    #[error("parameter predictor_method = {0} is not one of pseudo_inverse=1, qr_svd=2, cholesky_svd=3, rank_deficient_cholesky=4")]
    UnknownPredictorMethod(i32),
    #[error("identification parameters: {0}")]
    Identification(String),
}

fn require(ok: bool, name: &'static str, value: impl ToString, requirement: &'static str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid { name, value: value.to_string(), requirement })
    }
}

impl ControllerConfig {
    /// Check every parameter against what the controller needs; the message names it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (k, &l) in self.link_length.iter().enumerate() {
            require(l > 0.0 && l.is_finite(), ["link_length[1]", "link_length[2]"][k], l, "> 0")?;
        }
        require(self.sample_time > 0.0 && self.sample_time.is_finite(), "sample_time", self.sample_time, "> 0")?;
        require(self.horizon >= 1, "horizon", self.horizon, ">= 1")?;
        require(self.window >= 1, "window", self.window, ">= 1")?;
        require(self.predictor_period >= 1, "predictor_period", self.predictor_period, ">= 1")?;
        let id = &self.identification;
        if (id.joints, id.horizon, id.window) != (2, self.horizon, self.window) {
            return Err(ConfigError::Identification("sizes disagree with horizon and window".into()));
        }
        require(
            id.rank_tolerance > 0.0 && id.rank_tolerance < 1.0,
            "rank_tolerance",
            id.rank_tolerance,
            "in (0, 1), relative to the largest singular value",
        )?;
        require(
            id.min_rank <= id.rows_g(),
            "min_rank",
            id.min_rank,
            "<= 5 horizon n, the rows of G = [Tp; Yp; Tf] (no predictor could pass the gate)",
        )?;
        require(self.settle_time >= 0.0, "settle_time", self.settle_time, ">= 0")?;
        require(
            self.excitation_time >= self.settle_time,
            "excitation_time",
            self.excitation_time,
            ">= settle_time (the PRBS runs for excitation_time - settle_time)",
        )?;
        require(
            self.excitation.taper_time <= self.excitation_time - self.settle_time,
            "taper_time",
            self.excitation.taper_time,
            "<= excitation_time - settle_time (the taper ends the PRBS part)",
        )?;
        for (k, &t) in self.tau_max.iter().enumerate() {
            require(t > 0.0 && t.is_finite(), ["tau_max[1]", "tau_max[2]"][k], t, "> 0")?;
        }
        for (k, &a) in self.excitation.amplitude.iter().enumerate() {
            require(
                a <= self.tau_max[k],
                ["excitation_amplitude[1]", "excitation_amplitude[2]"][k],
                a,
                "<= tau_max of its joint (the excitation must respect the torque limits)",
            )?;
        }
        require(self.gamma_factor > 1.0, "gamma_factor", self.gamma_factor, "> 1 (gamma must exceed gamma_min)")?;
        require(self.d_max > 0.0, "d_max", self.d_max, "> 0")?;
        for (name, w) in [("w1_position", &self.weights.w1_position), ("w2", &self.weights.w2)] {
            let ChannelWeight::FirstOrder { gain, zero, pole } = *w else {
                return Err(ConfigError::Invalid { name, value: format!("{w:?}"), requirement: "a first-order weight" });
            };
            // Tustin maps s = -pole to z = (2 - pole dt)/(2 + pole dt): a pole or zero at or
            // beyond the Nyquist rate folds onto z <= 0.
            let zero = zero.unwrap_or(0.0);
            require(gain > 0.0, name, format!("{w:?}"), "gain > 0")?;
            require(
                pole * self.sample_time < 2.0 && zero * self.sample_time < 2.0,
                name,
                format!("{w:?}"),
                "zero and pole below 2 / sample_time (rad/s), where Tustin's map stays faithful",
            )?;
        }
        for (name, w) in [("w1_velocity_gain", &self.weights.w1_velocity), ("w1_acceleration_gain", &self.weights.w1_acceleration)] {
            let ChannelWeight::Constant { gain } = *w else {
                return Err(ConfigError::Invalid { name, value: format!("{w:?}"), requirement: "a constant weight" });
            };
            require(gain > 0.0, name, gain, "> 0")?;
        }
        self.weights
            .build(2, self.sample_time, self.horizon)
            .map_err(|e| ConfigError::Invalid { name: "w1_position, w2", value: e.to_string(), requirement: "valid weights" })?;
        Ok(())
    }
}

/// The inputs of one sample.
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// [x_r; xdot_r; xddot_r]
    pub r: &'a [f64],
    /// [q; qdot; qddot]
    pub y: &'a [f64],
    pub tau_g: &'a [f64],
    pub f: &'a [f64],
}

/// What a sample publishes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleOutput {
    pub tau: [f64; 2],
    pub lambda: f64,
    pub mode: i32,
    pub gamma: f64,
    pub gamma_min: f64,
    pub rank: i32,
    pub y_pred: [f64; 6],
    pub x: [f64; 6],
    pub prediction_error: f64,
    /// The torque hit tau_max on some joint.
    pub saturated: bool,
}

/// A sample the controller refuses to compute.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    #[error("input {name} = {value} is not finite")]
    NonFiniteInput { name: String, value: f64 },
    #[error("identification: {0}")]
    Identification(String),
}

/// What happened at a committed sample that the environment should hear about.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The excitation phase ended but the configured law cannot run in this build.
    LawUnavailable(Law),
    /// The excitation phase ended without a predictor that passed the rank gate.
    NoPredictor { rank: usize, min_rank: usize },
}

/// What a committed sample did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommitReport {
    pub event: Option<Event>,
    /// The predictor refresh of this sample, if one was due.
    pub refresh: Option<RefreshOutcome>,
}

/// The controller of one FMU instance.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Controller {
    pub config: ControllerConfig,
    kinematics: Planar2R,
    excitation: Excitation,
    /// Samples committed so far.
    k: u64,
    /// The torque of the last committed sample (held over the interval that ends now).
    last_tau: Option<[f64; 2]>,
    /// The subspace predictor, fed (tau_k, y_{k+1}) pairs (thesis chapter 2).
    identifier: Identifier,
    /// The prediction published with the last committed sample, for `prediction_error`.
    last_prediction: Option<[f64; 6]>,
    /// Scratch for w_p (4in): no allocation per sample.
    w_p: Vec<f64>,
    law_unavailable_reported: bool,
}

impl Controller {
    pub fn new(config: ControllerConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let identifier =
            Identifier::new(config.identification.clone()).map_err(|e| ConfigError::Identification(e.to_string()))?;
        Ok(Controller {
            kinematics: Planar2R::new(config.link_length[0], config.link_length[1]),
            excitation: Excitation::new(config.excitation.clone()),
            k: 0,
            last_tau: None,
            identifier,
            last_prediction: None,
            w_p: vec![0.0; 8 * config.horizon],
            law_unavailable_reported: false,
            config,
        })
    }

    /// The identification engine.
    pub fn identifier(&self) -> &Identifier {
        &self.identifier
    }

    /// Whether the predictor may be refreshed at time t: during the PRBS, and after the
    /// excitation phase; not while settling, so that the first predictor comes from the
    /// PRBS data (a window of calm data predicts badly; reading notes, item 6).
    fn refresh_allowed(&self, t: f64) -> bool {
        t < self.config.excitation.prbs_end || t >= self.config.excitation_time
    }

    /// One-step-ahead prediction (2.14) of y_{k+1} under tau_k: w_p is the window's newest
    /// i - 1 pairs and the pair (tau_{k-1}, y_k) that this sample will commit.
    fn predict(&mut self, y: &[f64], tau: &[f64; 2], out: &mut [f64; 6]) -> Result<bool, IdentificationError> {
        let (Some(p), Some(last_tau)) = (self.identifier.predictor(), self.last_tau) else {
            return Ok(false);
        };
        let (n, i) = (2, self.config.horizon);
        let ni = n * i;
        let w = &mut self.w_p;
        self.identifier.window().past_vector(w)?;
        w.copy_within(n..ni, 0);
        w[ni - n..ni].copy_from_slice(&last_tau);
        w.copy_within(ni + 3 * n..4 * ni, ni);
        w[4 * ni - 3 * n..].copy_from_slice(y);
        p.predict_next(w, tau, out)?;
        Ok(true)
    }

    /// Check the internal state against the configuration (a deserialized FMU state).
    pub fn validate_state(&self) -> Result<(), String> {
        let n = self.config.link_length.len();
        if self.excitation.config != self.config.excitation || self.kinematics.link_length != self.config.link_length {
            return Err("controller state disagrees with its configuration".into());
        }
        if self.identifier.config() != &self.config.identification {
            return Err("controller state: identifier disagrees with the configuration".into());
        }
        self.excitation.validate(n)
    }

    /// Time since the start of the run, at the current sample.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.config.sample_time
    }

    /// Samples committed so far.
    pub fn samples(&self) -> u64 {
        self.k
    }

    /// Compute the sample at the current time from the inputs (no state changes but scratch).
    pub fn sample(&mut self, inputs: &Inputs, out: &mut SampleOutput) -> Result<(), SampleError> {
        for (name, values) in [("r", inputs.r), ("y", inputs.y), ("tau_g", inputs.tau_g), ("f", inputs.f)] {
            if let Some((i, &v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(SampleError::NonFiniteInput { name: format!("{name}[{}]", i + 1), value: v });
            }
        }
        self.kinematics.operational_state(inputs.y, &mut out.x);
        // The excitation torque, also after excitation_time until a control law exists: the
        // PRBS is off by then and the settle gains hold the arm at rest.
        let mut tau = [0.0; 2];
        self.excitation.torque(self.time(), inputs.y, &mut tau);
        out.saturated = false;
        for (t, max) in tau.iter_mut().zip(self.config.tau_max) {
            if t.abs() > max {
                *t = t.clamp(-max, max);
                out.saturated = true;
            }
        }
        out.tau = tau;
        out.mode = MODE_EXCITATION;
        out.lambda = self.config.lambda_fixed;
        out.gamma = 0.0;
        out.gamma_min = 0.0;
        out.rank = self.identifier.last_rank() as i32;
        out.prediction_error = match self.last_prediction {
            Some(p) => p.iter().zip(inputs.y).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt(),
            None => 0.0,
        };
        let mut y_pred = [0.0; 6];
        match self.predict(inputs.y, &tau, &mut y_pred) {
            Ok(_) => out.y_pred = y_pred,
            Err(e) => return Err(SampleError::Identification(e.to_string())),
        }
        Ok(())
    }

    /// Commit the sample computed by [`Controller::sample`] for these inputs: record the
    /// identification data, refresh the predictor when due, advance the excitation and the
    /// sample counter.
    pub fn commit(&mut self, inputs: &Inputs, out: &SampleOutput) -> Result<CommitReport, SampleError> {
        let mut report = CommitReport::default();
        let t = self.time();
        if let Some(tau) = self.last_tau {
            self.identifier.push(&tau, inputs.y).map_err(|e| SampleError::Identification(e.to_string()))?;
            let due = self.k % self.config.predictor_period as u64 == 0;
            if self.identifier.window().is_full() && due && self.refresh_allowed(t) {
                let outcome = self.identifier.refresh().map_err(|e| SampleError::Identification(e.to_string()))?;
                report.refresh = Some(outcome);
            }
        }
        self.last_prediction = self.identifier.predictor().map(|_| out.y_pred);
        self.last_tau = Some(out.tau);
        self.excitation.commit(inputs.y);
        self.k += 1;
        if self.time() >= self.config.excitation_time - 0.5 * self.config.sample_time && !self.law_unavailable_reported {
            self.law_unavailable_reported = true;
            report.event = Some(match self.identifier.predictor() {
                None => Event::NoPredictor { rank: self.identifier.last_rank(), min_rank: self.config.identification.min_rank },
                Some(_) => Event::LawUnavailable(self.config.law),
            });
        }
        Ok(report)
    }
}
