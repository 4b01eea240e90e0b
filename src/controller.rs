//! The controller that sequences a sample (thesis Figure 6.1): read y and r, record the data,
//! compute the torque, publish the diagnostics. Safe Rust, independent of FMI.
//!
//! Sampling convention (docs/sampling.md): tau_k is held over [t_k, t_k+1); the y seen at
//! t_k+1 is the measurement at the end of that interval, so the identification data pair
//! tau_k with the y of the next sample, and `commit` records as tau_k the torque the master
//! actually passed to the plant. Two ways to compute it ([`Sampling`]):
//! - direct feedthrough: [`Controller::sample`] computes tau_k from y_k (pure: it may run
//!   several times while a master sets inputs), [`Controller::commit`] records it;
//! - one-sample delay: [`Controller::advance_delayed`] commits tau_k, computed one sample
//!   earlier, with y_k, then computes tau_k+1 at the y_k+1 predicted from y_k and tau_k.

use crate::change::{ChangeConfig, ChangeKind, ChangeMonitor};
use crate::excitation::{Excitation, ExcitationConfig};
use crate::identification::{IdentificationConfig, IdentificationError, Identifier, Predictor, RefreshOutcome};
use crate::interaction::{ForceLoop, ReferenceOffset};
use crate::kinematics::{
    shift_orientation, zeros, Dims, JointState, JointVector, Kinematics, KinematicsError, N1Form, Robot, TaskState, TaskVector,
    MAX_DOF, MAX_JOINTS,
};
use crate::measurement::Differencing;
use crate::synthesis::damping::{LambdaRule, LAMBDA_FACTOR};
use crate::synthesis::hinf::BoundStarts;
use crate::synthesis::problem::{
    BoundsSetup, DampingSetup, GammaRule, PostureGains, ProblemError, ProblemSetup, ProblemWorkspace, ReferencePreview, Synthesis,
};
use crate::synthesis::robust::advance_robust_weight_states;
use crate::variables::{ALARM_SATURATION, ALARM_TRACKING, MODE_CONTROL, MODE_EXCITATION, MODE_FALLBACK};
use crate::weights::{ChannelWeight, StateSpace, UncertaintyDesign, UncertaintyWeights, WeightDesign, Weights};
use arrayvec::ArrayVec;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The control laws of the `law` parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    Hinf = 1,
    H2 = 2,
    Robust = 3,
    Hybrid = 4,
    Impedance = 5,
    BiasRemoval = 6,
    Parallel = 7,
}

impl Law {
    pub fn from_value(v: i32) -> Option<Law> {
        [Law::Hinf, Law::H2, Law::Robust, Law::Hybrid, Law::Impedance, Law::BiasRemoval, Law::Parallel]
            .into_iter()
            .find(|l| *l as i32 == v)
    }
    pub fn name(self) -> &'static str {
        crate::variables::LAW_TYPE.name_of(self as i32).expect("every law is an item of the Law enumeration")
    }

    /// The game the law plays (src/synthesis/): impedance (4.48), bias removal (Proposition
    /// 5.1) and the parallel law (Proposition 5.2) play the H-infinity game with a known torque offset.
    pub fn synthesis(self) -> Synthesis {
        match self {
            Law::Hinf | Law::Impedance | Law::BiasRemoval | Law::Parallel => Synthesis::Hinf,
            Law::H2 => Synthesis::H2,
            Law::Robust => Synthesis::Robust,
            Law::Hybrid => Synthesis::Hybrid,
        }
    }

    /// How the law uses the measured contact force.
    pub fn force_use(self) -> ForceUse {
        match self {
            Law::Hybrid => ForceUse::Disturbance,
            Law::Impedance => ForceUse::Offset,
            _ => ForceUse::None,
        }
    }

    /// Whether the law's game has a known torque offset in its torque weight, which bias
    /// removal (5.1) and impedance (4.48) need: the games on hinf and h2.
    pub fn has_torque_offset(self) -> bool {
        matches!(self.synthesis(), Synthesis::Hinf | Synthesis::H2)
    }

    /// Whether the law's game holds the posture term of a redundant arm (docs/design.md,
    /// "Redundancy"): the games on hinf and h2.
    pub fn holds_posture(self) -> bool {
        matches!(self.synthesis(), Synthesis::Hinf | Synthesis::H2)
    }
}

/// How a law uses the measured contact force f.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceUse {
    /// Not at all (position control).
    None,
    /// Hybrid (4.1): the end-effector's force beyond f_d is a disturbance known over the horizon.
    Disturbance,
    /// Impedance (4.48): the force is a known torque offset M3 f in the torque weight.
    Offset,
}

impl ForceUse {
    /// What the law sees of the end-effector's force f_e in one coordinate, before force_scale.
    fn of(self, f_e: f64, f_desired: f64) -> f64 {
        match self {
            ForceUse::Disturbance if f_e > f_desired => f_e - f_desired,
            ForceUse::Disturbance => 0.0,
            ForceUse::Offset => f_e,
            ForceUse::None => 0.0,
        }
    }
}

/// When the torque output is computed ([`crate::variables::SAMPLING_TYPE`], docs/sampling.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sampling {
    /// The torque at t_k is computed from the y set at t_k: right when the master passes the
    /// plant's output to the controller, then the controller's to the plant (Gauss-Seidel).
    DirectFeedthrough = 1,
    /// fmi2DoStep from t_k commits the torque published at t_k and computes the one for t_k+1
    /// from the inputs at t_k (the law at the predicted y_k+1): the output changes only in
    /// fmi2DoStep, and every master applies it the same way.
    #[default]
    OneSampleDelay = 2,
}

impl Sampling {
    pub fn from_value(v: i32) -> Option<Sampling> {
        [Sampling::DirectFeedthrough, Sampling::OneSampleDelay].into_iter().find(|s| *s as i32 == v)
    }
}

/// Everything the controller is configured with, validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    /// Actuated joints n of the robot (its [`Kinematics::joints`]).
    pub joints: usize,
    /// Operational-space coordinates l of the robot (its [`Kinematics::dof`]).
    pub dof: usize,
    pub sample_time: f64,
    pub horizon: usize,
    pub window: usize,
    /// Solver, rank tolerance, rank gate and Gram rebuild period (horizon and window as above).
    pub identification: IdentificationConfig,
    /// Samples between predictor refreshes.
    pub predictor_period: usize,
    /// Refresh the predictor in control too (else it is the one identified at the end of the
    /// PRBS, frozen: docs/robots.md, "Refreshing in control").
    #[serde(default = "refresh_in_control_default")]
    pub refresh_in_control: bool,
    /// The law's torque changes by at most this per second and joint (N.m/s; 0: no limit).
    #[serde(default)]
    pub torque_rate_limit: f64,
    /// Change detection on the prediction error, and the predictor held after a change
    /// (src/change.rs).
    #[serde(default = "change_default")]
    pub change: ChangeConfig,
    pub excitation_time: f64,
    pub settle_time: f64,
    pub excitation: ExcitationConfig,
    /// Torque limit per joint (n).
    pub tau_max: Vec<f64>,
    pub law: Law,
    pub gamma_factor: f64,
    pub lambda_fixed: f64,
    /// Fixed lambda, or optimal damping (Theorem 6.1, src/synthesis/damping.rs).
    pub damping: DampingMode,
    /// Delta_d of (6.12) (rad/s per joint), optimal damping.
    pub delta_d: f64,
    /// The constant gain of W3 on the joint velocities, optimal damping.
    pub damping_w3_gain: f64,
    /// [lambda_min_allowed, lambda_max_allowed] of optimal damping.
    pub lambda_allowed: [f64; 2],
    pub d_max: f64,
    /// The s-domain weights W1, W2 (discretized by Tustin at sample_time).
    pub weights: WeightDesign,
    /// W3, W4 of the robust law (Theorem 3.3).
    pub uncertainty: UncertaintyDesign,
    /// N1 of the law: the affine Taylor form (default) or the thesis' F(q)/q_1 (3.6).
    pub n1_form: N1Form,
    /// Where the law's known reference over the horizon comes from.
    pub reference_preview: ReferencePreview,
    /// gamma = gamma_factor max(gamma_min, sqrt(lambda_max P)) (default) or gamma_factor gamma_min (3.29).
    pub gamma_rule: GammaRule,
    /// Dither in control: this fraction of the excitation amplitude, as a PRBS, added to the law's torque.
    pub dither: f64,
    /// f_d of (4.1): the force the end-effector should exert (N), hybrid law.
    pub f_desired: Vec<f64>,
    /// alpha of Theorem 4.3 / Corollary 4.2: the measured force is scaled by it (hybrid, impedance).
    pub force_scale: f64,
    /// beta of Corollary 4.1: the reference is scaled by it before the law sees it.
    pub reference_scale: f64,
    /// Joint-torque feedback (Proposition 5.1): W2 fed tau_g (5.7), tau_g - tau known in the
    /// torque weight. Implied by law = bias_removal; refused with impedance (Section 5.1) and with
    /// robust and hybrid (their workspaces have no known torque offset).
    pub bias_removal: bool,
    /// Passive joints n_p whose torques tau_p the inputs carry (the kinematics'; 0: a serial arm).
    pub passive: usize,
    /// law = parallel: the predictor learns from tau + M4 tau_p and the actuators get the law's
    /// force minus M4 tau_p (docs/parallel.md); false: Proposition 5.2 as written.
    pub passive_compensation: bool,
    /// The force loop of the hybrid and impedance laws (src/interaction.rs); false: the thesis'
    /// laws as written.
    pub force_loop: bool,
    /// B of the force loop (N s/m).
    pub admittance_damping: f64,
    /// K of the impedance force loop (N/m): the end-effector's apparent stiffness.
    pub impedance_stiffness: f64,
    /// The `alarm` output flags the torque saturated for longer than this (s).
    pub alarm_saturation_time: f64,
    /// The `alarm` output flags a tracking error |x_r - x| above this (m).
    pub alarm_error: f64,
    /// When the torque is computed.
    pub sampling: Sampling,
    /// qdot and qddot estimated from q by backward differences instead of taken from y
    /// (src/measurement.rs).
    #[serde(default)]
    pub differencing: Differencing,
    /// The posture term of a redundant arm (n > l; docs/design.md, "Redundancy"): the
    /// self-motion held at the posture the excitation held. Unused when n = l.
    pub posture: PostureGains,
    /// The gamma bounds' per-sample work (`report_gamma_min`, `lanczos_warm_start`).
    #[serde(default)]
    pub bounds: BoundsSetup,
}

/// How the damping lambda of the DLS inverse (3.21) is chosen (`damping`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DampingMode {
    /// lambda = lambda_fixed.
    Fixed,
    /// Optimal damping (Theorem 6.1 in the working form, src/synthesis/damping.rs).
    Optimal,
}

/// The posture gains a controller gets unless told otherwise: on the planar 3R arm of
/// tests/planar3r.rs it tracks for kq from 10 to 1e3, degrades at 1e4 and diverges at 3 (docs/design.md, "Redundancy").
pub const DEFAULT_POSTURE: PostureGains = PostureGains { kq: 100.0, kqd: 10.0 };

/// A parameter the controller cannot work with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("parameter {name} = {value} must be {requirement}")]
    Invalid { name: Cow<'static, str>, value: String, requirement: Cow<'static, str> },
    #[error("parameter law = {0} is not one of hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6")]
    UnknownLaw(i32),
    #[error(
        "parameter predictor_method = {0} is not one of pseudo_inverse=1, qr_svd=2, cholesky_svd=3, rank_deficient_cholesky=4"
    )]
    UnknownPredictorMethod(i32),
    #[error("parameter {name} = {value} is not one of {items}")]
    UnknownItem { name: &'static str, value: i32, items: &'static str },
    #[error("identification parameters: {0}")]
    Identification(#[from] IdentificationError),
    #[error("the robot's kinematics: {0}")]
    Urdf(#[from] urdf_chain::UrdfError),
    #[error("the robot has {joints} joints and {dof} operational coordinates; the controller is configured for {config_joints} and {config_dof}")]
    RobotMismatch { joints: usize, dof: usize, config_joints: usize, config_dof: usize },
}

fn refresh_in_control_default() -> bool {
    true
}

fn change_default() -> ChangeConfig {
    ChangeConfig::OFF
}

pub(crate) fn require(
    ok: bool,
    name: impl Into<Cow<'static, str>>,
    value: impl ToString,
    requirement: impl Into<Cow<'static, str>>,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid { name: name.into(), value: value.to_string(), requirement: requirement.into() })
    }
}

/// The most a controller may allocate (bytes, [`ControllerConfig::memory_estimate`]): the
/// identifier's budget, which the law's horizon matrices share (an FMU inside a host's
/// process should not claim more than a gigabyte).
pub const MEMORY_BUDGET: u64 = crate::identification::MEMORY_BUDGET;

impl ControllerConfig {
    /// An upper estimate of what the controller allocates (bytes): the identifier's (its
    /// window, Gram matrix and solver workspaces) and the law's horizon matrices (checked
    /// against the allocator in tests/memory_budget.rs).
    pub fn memory_estimate(&self) -> u64 {
        let (n, l, i) = (self.joints as u64, self.dof as u64, self.horizon as u64);
        let horizon = (3 * l + 4 * n).saturating_mul(i);
        let law = horizon.saturating_mul(horizon).saturating_mul(16);
        self.identification.memory_estimate().saturating_add(law.saturating_mul(8)).saturating_add(1 << 20)
    }

    /// The size-like parameters within their bounds and the allocation they imply within
    /// [`MEMORY_BUDGET`]: checked before anything is allocated from them.
    fn validate_sizes(&self) -> Result<(), ConfigError> {
        use crate::variables::{MAX_HORIZON, MAX_PERIOD, MAX_WINDOW};
        let bounded = |v: usize, max: i32| v <= max as usize;
        require(
            self.horizon >= 1 && bounded(self.horizon, MAX_HORIZON),
            "horizon",
            self.horizon,
            format!("in 1..={MAX_HORIZON}"),
        )?;
        require(self.window >= 1 && bounded(self.window, MAX_WINDOW), "window", self.window, format!("in 1..={MAX_WINDOW}"))?;
        require(
            self.predictor_period >= 1 && bounded(self.predictor_period, MAX_PERIOD),
            "predictor_period",
            self.predictor_period,
            format!("in 1..={MAX_PERIOD}"),
        )?;
        require(
            bounded(self.identification.rebuild_period, MAX_PERIOD),
            "gram_rebuild_period",
            self.identification.rebuild_period,
            format!("in 0..={MAX_PERIOD}"),
        )?;
        let bytes = self.memory_estimate();
        if bytes > MEMORY_BUDGET {
            return Err(ConfigError::Invalid {
                name: "horizon, window".into(),
                value: format!(
                    "{}, {} ({} needs about {} MB)",
                    self.horizon,
                    self.window,
                    self.identification.method.name(),
                    bytes >> 20
                ),
                requirement: format!(
                    "within the controller's memory budget of {} MB (a shorter window, a smaller horizon, \
                     or a Gram-matrix solver: cholesky_svd, rank_deficient_cholesky)",
                    MEMORY_BUDGET >> 20
                )
                .into(),
            });
        }
        Ok(())
    }

    /// Check every parameter against what the controller needs; the message names it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // The identifier's sizes first: a forged state could carry any, and everything else is
        // sized from them.
        require((1..=MAX_JOINTS).contains(&self.joints), "joints", self.joints, format!("in 1..={MAX_JOINTS}"))?;
        require(
            (1..=self.joints.min(MAX_DOF)).contains(&self.dof),
            "dof",
            self.dof,
            format!("in 1..={} (at most the joints and {MAX_DOF})", self.joints.min(MAX_DOF)),
        )?;
        let id = &self.identification;
        if (id.joints, id.horizon, id.window) != (self.joints, self.horizon, self.window) {
            return Err(ConfigError::Invalid {
                name: "identification".into(),
                value: format!("joints {}, horizon {}, window {}", id.joints, id.horizon, id.window),
                requirement: format!("the controller's {}, {} and {}", self.joints, self.horizon, self.window).into(),
            });
        }
        self.validate_sizes()?;
        let per = |name: &str, len: usize, want: usize, what: &'static str| {
            require(len == want, name.to_string(), format!("{len} values"), format!("{want} values, one per {what}"))
        };
        per("tau_max", self.tau_max.len(), self.joints, "joint")?;
        per("excitation_amplitude", self.excitation.amplitude.len(), self.joints, "joint")?;
        per("f_desired", self.f_desired.len(), self.dof, "operational coordinate")?;
        let scale = &self.excitation.gain_scale;
        if !scale.is_empty() {
            per("hold_gain_scale", scale.len(), self.joints, "joint")?;
            for (k, &g) in scale.iter().enumerate() {
                require(g > 0.0 && g.is_finite(), format!("hold_gain_scale[{}]", k + 1), g, "> 0")?;
            }
        }
        require(self.sample_time > 0.0 && self.sample_time.is_finite(), "sample_time", self.sample_time, "> 0")?;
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
            require(t > 0.0 && t.is_finite(), format!("tau_max[{}]", k + 1), t, "> 0")?;
        }
        for (k, &a) in self.excitation.amplitude.iter().enumerate() {
            require(
                a <= self.tau_max[k],
                format!("excitation_amplitude[{}]", k + 1),
                a,
                "<= tau_max of its joint (the excitation must respect the torque limits)",
            )?;
        }
        require(self.gamma_factor > 1.0, "gamma_factor", self.gamma_factor, "> 1 (gamma must exceed gamma_min)")?;
        require(self.d_max > 0.0, "d_max", self.d_max, "> 0")?;
        for (name, w) in [("w1_position", &self.weights.w1_position), ("w2", &self.weights.w2)] {
            let ChannelWeight::FirstOrder { gain, zero, pole } = *w else {
                return Err(ConfigError::Invalid {
                    name: name.into(),
                    value: format!("{w:?}"),
                    requirement: "a first-order weight".into(),
                });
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
        for (name, w) in
            [("w1_velocity_gain", &self.weights.w1_velocity), ("w1_acceleration_gain", &self.weights.w1_acceleration)]
        {
            let ChannelWeight::Constant { gain } = *w else {
                return Err(ConfigError::Invalid {
                    name: name.into(),
                    value: format!("{w:?}"),
                    requirement: "a constant weight".into(),
                });
            };
            require(gain > 0.0, name, gain, "> 0")?;
        }
        self.weights.build(self.joints, self.sample_time, self.horizon).map_err(|e| ConfigError::Invalid {
            name: "w1_position, w2".into(),
            value: e.to_string(),
            requirement: "valid weights".into(),
        })?;
        self.uncertainty.build(self.joints, self.sample_time, self.horizon).map_err(|e| ConfigError::Invalid {
            name: "w3, w4".into(),
            value: e.to_string(),
            requirement: "valid weights".into(),
        })?;
        require(self.force_scale > 0.0 && self.force_scale.is_finite(), "force_scale", self.force_scale, "> 0")?;
        require(self.reference_scale > 0.0 && self.reference_scale.is_finite(), "reference_scale", self.reference_scale, "> 0")?;
        require(
            self.admittance_damping > 0.0 && self.admittance_damping.is_finite(),
            "admittance_damping",
            self.admittance_damping,
            "> 0 (N s/m)",
        )?;
        require(
            self.impedance_stiffness >= 0.0 && self.impedance_stiffness.is_finite(),
            "impedance_stiffness",
            self.impedance_stiffness,
            ">= 0 (N/m)",
        )?;
        if self.law == Law::Impedance && self.bias_removal {
            return Err(ConfigError::Invalid {
                name: "bias_removal".into(),
                value: "true".into(),
                requirement: "false with law = impedance: impedance control cannot be combined with bias removal \
                              (thesis Section 5.1: the joint torques are mainly gravity, the arm would lose its stiffness and collapse)".into(),
            });
        }
        if self.bias_removal && !self.law.has_torque_offset() {
            return Err(ConfigError::Invalid {
                name: "bias_removal".into(),
                value: "true".into(),
                requirement: "false with law = robust or hybrid: the known torque offset tau_g - tau of bias removal (5.1) \
                              exists in the hinf and h2 laws only (use law = bias_removal, Proposition 5.1 on hinf)"
                    .into(),
            });
        }
        if self.law == Law::Parallel && self.passive == 0 {
            return Err(ConfigError::Invalid {
                name: "law".into(),
                value: "parallel".into(),
                requirement:
                    "a parallel manipulator's law (Proposition 5.2): this robot has no passive joints and no tau_p input".into(),
            });
        }
        if self.law == Law::Parallel && self.bias_removal {
            return Err(ConfigError::Invalid {
                name: "bias_removal".into(),
                value: "true".into(),
                requirement: "false with law = parallel: the parallel law's known torque is M4 tau_p (5.40), not tau_g - tau"
                    .into(),
            });
        }
        require((0.0..=1.0).contains(&self.dither), "dither", self.dither, "in [0, 1] (a fraction of excitation_amplitude)")?;
        let span = self.differencing.span;
        require(
            (1..=crate::measurement::MAX_SPAN).contains(&span),
            "difference_span",
            span,
            format!("in [1, {}] (samples a difference spans)", crate::measurement::MAX_SPAN),
        )?;
        let rate = self.torque_rate_limit;
        require(rate >= 0.0 && rate.is_finite(), "torque_rate_limit", rate, ">= 0 (N.m/s; 0: no limit)")?;
        let c = &self.change;
        require(c.threshold >= 0.0 && c.threshold.is_finite(), "change_threshold", c.threshold, ">= 0 (0: no detection)")?;
        require(c.memory > 0.0 && c.memory.is_finite(), "change_memory", c.memory, "> 0 (s)")?;
        require((0.0..=1.0).contains(&c.dither), "change_dither", c.dither, "in [0, 1] (a fraction of excitation_amplitude)")?;
        require(c.gamma_factor >= 1.0 && c.gamma_factor.is_finite(), "change_gamma_factor", c.gamma_factor, ">= 1")?;
        require(c.contact_force >= 0.0 && c.contact_force.is_finite(), "change_contact_force", c.contact_force, ">= 0 (N)")?;
        require(self.alarm_saturation_time > 0.0, "alarm_saturation_time", self.alarm_saturation_time, "> 0")?;
        require(self.alarm_error > 0.0, "alarm_error", self.alarm_error, "> 0")?;
        if self.damping == DampingMode::Optimal {
            let [lo, hi] = self.lambda_allowed;
            require(
                self.delta_d > 0.0 && self.delta_d.is_finite(),
                "delta_d",
                self.delta_d,
                "> 0 (rad/s) with damping = optimal",
            )?;
            let g = self.damping_w3_gain;
            require(g > 0.0 && g.is_finite(), "damping_w3_gain", g, "> 0 with damping = optimal")?;
            require(lo > 0.0 && lo.is_finite(), "lambda_min_allowed", lo, "> 0 with damping = optimal")?;
            require(hi >= lo && hi.is_finite(), "lambda_max_allowed", hi, "finite and >= lambda_min_allowed")?;
            if self.has_posture_term() {
                return Err(ConfigError::Invalid {
                    name: "damping".into(),
                    value: "optimal".into(),
                    requirement: "fixed with the posture term of a redundant arm (posture_gains > 0): the game of \
                                  Theorem 6.1 has no posture term (set posture_gains to 0 for optimal damping)"
                        .into(),
                });
            }
        }
        let PostureGains { kq, kqd } = self.posture;
        require(kq >= 0.0 && kq.is_finite(), "posture kq", kq, ">= 0")?;
        require(kqd >= 0.0 && kqd.is_finite(), "posture kqd", kqd, ">= 0")?;
        if self.joints > self.dof && !self.law.holds_posture() {
            return Err(ConfigError::Invalid {
                name: "law".into(),
                value: self.law.name().into(),
                requirement: format!(
                    "hinf, h2, impedance or bias_removal for a redundant arm ({} joints, {} coordinates): \
                     only their games hold the posture term that keeps the self-motion in place",
                    self.joints, self.dof
                )
                .into(),
            });
        }
        Ok(())
    }

    /// The force loop of the configured law (src/interaction.rs).
    pub fn force_loop(&self) -> ForceLoop {
        match self.law {
            Law::Hybrid if self.force_loop => {
                ForceLoop::Hybrid { f_desired: self.f_desired.iter().copied().collect(), damping: self.admittance_damping }
            }
            Law::Impedance if self.force_loop => {
                ForceLoop::Impedance { stiffness: self.impedance_stiffness, damping: self.admittance_damping }
            }
            _ => ForceLoop::Off,
        }
    }

    /// Whether the law's game holds the posture term (a redundant arm, hinf or h2 family, a gain set).
    fn has_posture_term(&self) -> bool {
        self.joints > self.dof
            && matches!(self.law.synthesis(), Synthesis::Hinf | Synthesis::H2)
            && (self.posture.kq > 0.0 || self.posture.kqd > 0.0)
    }

    /// The lambda of the first sample: lambda_fixed, clamped to the allowed range with optimal damping.
    pub fn initial_lambda(&self) -> f64 {
        match self.damping {
            DampingMode::Fixed => self.lambda_fixed,
            DampingMode::Optimal => self.lambda_fixed.clamp(self.lambda_allowed[0], self.lambda_allowed[1]),
        }
    }

    /// The problem's sizes: the robot's n and l, the horizon.
    pub fn dims(&self) -> Dims {
        Dims { n: self.joints, l: self.dof, i: self.horizon }
    }

    fn problem_setup(&self, synthesis: Synthesis) -> ProblemSetup {
        ProblemSetup {
            synthesis,
            n1_form: self.n1_form,
            preview: self.reference_preview,
            gamma_rule: self.gamma_rule,
            gamma_factor: self.gamma_factor,
            lambda: self.initial_lambda(),
            damping: (self.damping == DampingMode::Optimal).then_some(DampingSetup {
                w3_gain: self.damping_w3_gain,
                rule: LambdaRule {
                    delta_d: self.delta_d,
                    factor: LAMBDA_FACTOR,
                    lambda_min_allowed: self.lambda_allowed[0],
                    lambda_max_allowed: self.lambda_allowed[1],
                },
            }),
            d_max: self.d_max,
            sample_time: self.sample_time,
            horizon: self.horizon,
            posture: self.posture,
            bounds: self.bounds,
        }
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
    /// The passive joints' torques (n_p; empty for a serial arm).
    pub tau_p: &'a [f64],
}

/// What a sample publishes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleOutput {
    /// tau_opt (n).
    pub tau: JointVector,
    /// The damping lambda this sample's N2 was built with.
    pub lambda: f64,
    /// The lambda optimal damping chose for the next sample (= lambda when fixed).
    pub lambda_next: f64,
    pub mode: i32,
    pub gamma: f64,
    pub gamma_min: f64,
    pub rank: i32,
    /// The y predicted for the next sample (3n).
    pub y_pred: JointState,
    /// The operational state [x; xdot; xddot] of the measured y (3l).
    pub x: TaskState,
    pub prediction_error: f64,
    /// |x_r - x| of the position rows (m).
    pub tracking_error: f64,
    /// Bit flags ALARM_SATURATION, ALARM_TRACKING (control mode only).
    pub alarm: i32,
    /// The torque hit tau_max on some joint.
    pub saturated: bool,
    /// torque_rate_limit held the torque of some joint back.
    pub rate_limited: bool,
    /// What the force loop added to the reference the law tracks (control mode only).
    pub reference_offset: ReferenceOffset,
    /// `y_pred` holds a prediction (a predictor existed for this sample).
    pub has_prediction: bool,
    /// A change was detected within the last window: the predictor is held (src/change.rs).
    pub change_detected: bool,
    /// Time since the current predictor was accepted (s; 0 before the first).
    pub predictor_age: f64,
}

impl SampleOutput {
    /// Whether its vectors have the sizes of a robot of n joints and l coordinates (a restored
    /// state is checked with this).
    pub fn has_dims(&self, d: Dims) -> bool {
        let o = &self.reference_offset;
        (self.tau.len(), self.y_pred.len(), self.x.len(), o.position.len(), o.velocity.len()) == (d.n, 3 * d.n, 3 * d.l, d.l, d.l)
    }

    /// Every number in it is finite (a restored state is checked with this).
    pub fn is_finite(&self) -> bool {
        [
            self.lambda,
            self.lambda_next,
            self.gamma,
            self.gamma_min,
            self.prediction_error,
            self.tracking_error,
            self.predictor_age,
        ]
        .iter()
        .chain(&self.tau)
        .chain(&self.y_pred)
        .chain(&self.x)
        .all(|v| v.is_finite())
            && self.reference_offset.is_finite()
    }
}

/// A sample the controller refuses to compute.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    #[error("input {name} = {value} is not finite")]
    NonFiniteInput { name: String, value: f64 },
    #[error("input {name} has {len} values, the robot needs {expected}")]
    InputSize { name: &'static str, len: usize, expected: usize },
    #[error("identification: {0}")]
    Identification(#[from] IdentificationError),
    #[error("kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
}

/// Why the law gave no torque at a sample (the joint hold holds the arm instead, mode 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LawError {
    #[error("no predictor (a restored state without one)")]
    NoPredictor,
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("the synthesized torque of joint {joint} is {value}, not finite")]
    NonFiniteTorque { joint: usize, value: f64 },
}

/// What happened at a committed sample that the environment should hear about.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The excitation phase ended without a predictor that passed the rank gate.
    NoPredictor { rank: usize, min_rank: usize },
    /// The law took over from the excitation (first control sample).
    ControlStarted { rank: usize },
    /// The law could not be synthesized at this sample; the joint hold held the arm instead.
    SynthesisFailed(Option<LawError>),
    /// An alarm flag rose (ALARM_SATURATION or ALARM_TRACKING).
    Alarm { flag: i32, tracking_error: f64, saturated_time: f64 },
    /// A change was detected (src/change.rs), from the prediction error or the start of a
    /// contact: the predictor is held for `hold` s.
    ChangeDetected { kind: ChangeKind, prediction_error: f64, hold: f64 },
    /// torque_rate_limit started to hold the torque back (after a sample it did not).
    RateLimited,
}

/// The most events a committed sample reports: the start of control, a failed synthesis, two
/// alarms, a detected change and the rate limit (the end of the excitation without a predictor
/// excludes the first two).
pub const MAX_EVENTS: usize = 6;

/// What a committed sample did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommitReport {
    /// At most a few per sample: the phase change and alarms.
    pub events: ArrayVec<Event, MAX_EVENTS>,
    /// The predictor refresh of this sample, if one was due.
    pub refresh: Option<RefreshOutcome>,
}

/// The controller of one FMU instance, for the robot `K` (its kinematics only): its
/// configuration, its state (what a sample changes and the FMU state serializes) and its
/// scratch (derived from the configuration, preallocated, rebuilt after a restore).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Controller<K: Robot> {
    pub config: ControllerConfig,
    kinematics: K,
    state: State,
    /// Weights, law workspace and per-sample scratch: rebuilt from the configuration (not
    /// part of the FMU state), allocated at construction and after a state is restored.
    #[serde(skip)]
    scratch: Scratch,
}

/// What a committed sample changes: the controller's part of the FMU state.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct State {
    excitation: Excitation,
    /// Samples committed so far.
    k: u64,
    /// The torque of the last committed sample (held over the interval that ends now).
    last_tau: Option<JointVector>,
    /// The subspace predictor, fed (tau_k, y_{k+1}) pairs (thesis chapter 2).
    identifier: Identifier,
    /// The prediction published with the last committed sample, for `prediction_error`.
    last_prediction: Option<JointState>,
    no_predictor_reported: bool,
    /// The law runs (mode 1 or 2) from the first sample after the excitation with a predictor.
    in_control: bool,
    /// State of W1, fed the error from the first control sample on (6.1).
    x_w1: Vec<f64>,
    /// State of W2, fed the torque actually applied, from the first sample on (6.2).
    x_w2: Vec<f64>,
    /// States of W3 (fed the applied torque, like W2) and W4 (fed zero) of the robust law.
    x_w3: Vec<f64>,
    x_w4: Vec<f64>,
    /// Time the torque has been saturated without a break, in control (s).
    saturated_time: f64,
    /// The alarm flags of the last committed sample.
    alarm: i32,
    /// With `reference_preview = lead`: the last `horizon` reference inputs, oldest first (3l each).
    reference_lead: Vec<f64>,
    /// The force loop's offset of the reference at the last committed sample.
    reference_offset: ReferenceOffset,
    /// The damping lambda of the DLS inverse for the next sample.
    lambda: f64,
    /// The change monitor on the prediction error.
    #[serde(default)]
    change: ChangeMonitor,
    /// torque_rate_limit acted at the last committed sample.
    #[serde(default)]
    rate_limited: bool,
    /// The sample count k at which the current predictor was accepted.
    #[serde(default)]
    accepted_at: u64,
    /// In control: the sample count k from which every refresh was rejected (the switch to
    /// control, the last accepted refresh or the end of a hold after a change).
    #[serde(default)]
    calm_since: u64,
    /// The predictor of the excitation's PRBS data, saved at the first control sample and
    /// reinstated when a change is detected (src/change.rs); None before.
    #[serde(default)]
    anchor: Option<Predictor>,
    /// With `differencing`: the y's taken at the last `difference_span` committed samples,
    /// oldest first (3n each; empty before the first).
    #[serde(default)]
    y_history: Vec<f64>,
    /// With `lanczos_warm_start`: the gamma bounds' Ritz vectors of the last committed control
    /// sample, where the next sample's Lanczos runs start (zeros before the first: the fixed start).
    #[serde(default)]
    bound_starts: BoundStarts,
}

/// The controller's derived, preallocated data (see [`Controller`]).
#[derive(Default)]
struct Scratch(Option<Box<LawScratch>>);

struct LawScratch {
    /// w_p (4ni) of this sample (2.14).
    w_p: Vec<f64>,
    weights: Weights,
    uncertainty: UncertaintyWeights,
    problem: ProblemWorkspace,
    /// e_k (3n) and x_w1 after e_k.
    e: Vec<f64>,
    x_w1_next: Vec<f64>,
    x_w2_next: Vec<f64>,
    x_w3_next: Vec<f64>,
    x_w4_next: Vec<f64>,
    /// Force over the horizon (l i), torque offset over the horizon (n i), W2's input (n),
    /// the force of this sample (l), the reference the law sees (3l).
    force: Vec<f64>,
    offset: Vec<f64>,
    w2_in: Vec<f64>,
    f_k: Vec<f64>,
    r_law: Vec<f64>,
    /// The preview of `lead` (3l i).
    preview: Vec<f64>,
    /// The synthesis failure of the last `sample`, reported at commit.
    failure: Option<LawError>,
    /// The sample count k of the last synthesis, whose Ritz vectors the problem holds.
    synthesized_at: Option<u64>,
}

impl Clone for Scratch {
    /// A clone rebuilds its scratch on first use (workspaces are not cloneable).
    fn clone(&self) -> Self {
        Scratch(None)
    }
}

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Scratch(built)" } else { "Scratch(empty)" })
    }
}

impl LawScratch {
    fn new<K: Kinematics>(config: &ControllerConfig, kinematics: &K) -> Self {
        let Dims { n, l, i } = config.dims();
        let weights = config.weights.build(n, config.sample_time, i).expect("weights were validated with the configuration");
        let uncertainty = config
            .uncertainty
            .build(n, config.sample_time, i)
            .expect("uncertainty weights were validated with the configuration");
        let setup = config.problem_setup(config.law.synthesis());
        let problem = ProblemWorkspace::new(kinematics, &weights, Some(&uncertainty), setup);
        LawScratch {
            w_p: vec![0.0; 4 * n * i],
            force: vec![0.0; l * i],
            offset: vec![0.0; n * i],
            w2_in: vec![0.0; n],
            f_k: vec![0.0; l],
            r_law: vec![0.0; 3 * l],
            preview: vec![0.0; 3 * l * i],
            x_w3_next: vec![0.0; uncertainty.w3.states()],
            x_w4_next: vec![0.0; uncertainty.w4.states()],
            uncertainty,
            e: vec![0.0; weights.w1.inputs()],
            x_w1_next: vec![0.0; weights.w1.states()],
            x_w2_next: vec![0.0; weights.w2.states()],
            weights,
            problem,
            failure: None,
            synthesized_at: None,
        }
    }
}

/// x_next = A x + B u of a discrete weight (6.1), (6.2), without allocating.
fn advance(w: &StateSpace, x: &[f64], u: &[f64], next: &mut [f64]) {
    for (r, nx) in next.iter_mut().enumerate() {
        let ax: f64 = x.iter().enumerate().map(|(c, xc)| w.a[(r, c)] * xc).sum();
        let bu: f64 = u.iter().enumerate().map(|(c, uc)| w.b[(r, c)] * uc).sum();
        *nx = ax + bu;
    }
}

impl<K: Robot> Controller<K> {
    /// The controller of `config` for the robot of `kinematics` (its sizes must be the
    /// configuration's joints and dof).
    pub fn new(config: ControllerConfig, kinematics: K) -> Result<Self, ConfigError> {
        config.validate()?;
        if (kinematics.joints(), kinematics.dof()) != (config.joints, config.dof) {
            return Err(ConfigError::RobotMismatch {
                joints: kinematics.joints(),
                dof: kinematics.dof(),
                config_joints: config.joints,
                config_dof: config.dof,
            });
        }
        if kinematics.passive_joints() != config.passive
            || config.passive * config.joints > crate::kinematics::MAX_STACK_JACOBIAN_ENTRIES
        {
            return Err(ConfigError::Invalid {
                name: "tau_p".into(),
                value: config.passive.to_string(),
                requirement: format!(
                    "the robot's {} passive joints (at most {} entries of M4's block)",
                    kinematics.passive_joints(),
                    crate::kinematics::MAX_STACK_JACOBIAN_ENTRIES
                )
                .into(),
            });
        }
        let identifier = Identifier::new(config.identification.clone())?;
        let scratch = LawScratch::new(&config, &kinematics);
        let state = State {
            x_w1: vec![0.0; scratch.x_w1_next.len()],
            x_w2: vec![0.0; scratch.x_w2_next.len()],
            x_w3: vec![0.0; scratch.x_w3_next.len()],
            x_w4: vec![0.0; scratch.x_w4_next.len()],
            in_control: false,
            saturated_time: 0.0,
            alarm: 0,
            reference_lead: Vec::new(),
            reference_offset: ReferenceOffset::zero(config.dof),
            excitation: Excitation::new(config.excitation.clone()),
            k: 0,
            last_tau: None,
            identifier,
            last_prediction: None,
            no_predictor_reported: false,
            lambda: config.initial_lambda(),
            change: ChangeMonitor::default(),
            rate_limited: false,
            accepted_at: 0,
            calm_since: 0,
            anchor: None,
            y_history: Vec::with_capacity(3 * config.joints * config.differencing.kept()),
            bound_starts: scratch.problem.bound_starts().cloned().unwrap_or_default(),
        };
        Ok(Controller { scratch: Scratch(Some(Box::new(scratch))), kinematics, state, config })
    }

    /// The robot's kinematics.
    pub fn kinematics(&self) -> &K {
        &self.kinematics
    }

    /// The problem's sizes.
    pub fn dims(&self) -> Dims {
        self.config.dims()
    }

    /// The identification engine.
    pub fn identifier(&self) -> &Identifier {
        &self.state.identifier
    }

    /// Whether the predictor may be refreshed at time t: during the PRBS, and after the
    /// excitation phase; not while settling, so that the first predictor comes from the
    /// PRBS data (a window of calm data predicts badly; docs/design.md, "Excitation").
    fn refresh_allowed(&self, t: f64) -> bool {
        t < self.config.excitation.prbs_end
            || (t >= self.config.excitation_time && self.config.refresh_in_control && !self.state.change.holding())
    }

    /// The gamma_factor of a control sample: `gamma_factor`, or while a change holds the
    /// predictor the change's if larger.
    fn gamma_factor_now(&self) -> f64 {
        if self.state.change.holding() {
            self.config.gamma_factor.max(self.config.change.gamma_factor)
        } else {
            self.config.gamma_factor
        }
    }

    /// The dither of a control sample: `dither`, or while a change holds the predictor the
    /// change's burst if larger.
    fn dither_now(&self) -> f64 {
        if self.state.change.holding() {
            self.config.dither.max(self.config.change.dither)
        } else {
            self.config.dither
        }
    }

    /// Fill w_p (2.14) for this sample: the window's newest i - 1 pairs and the pair
    /// (tau_{k-1}, y_k) that this sample will commit. False before the first committed sample.
    fn fill_past(&mut self, y: &[f64]) -> Result<bool, IdentificationError> {
        let Dims { n, i, .. } = self.dims();
        self.scratch();
        let sc = self.scratch.0.as_mut().expect("built above");
        let Some(last_tau) = self.state.last_tau.as_ref().filter(|_| self.state.identifier.window().len() >= i) else {
            return Ok(false);
        };
        let ni = n * i;
        let w = &mut sc.w_p;
        self.state.identifier.window().past_vector(w)?;
        w.copy_within(n..ni, 0);
        w[ni - n..ni].copy_from_slice(last_tau);
        w.copy_within(ni + 3 * n..4 * ni, ni);
        w[4 * ni - 3 * n..].copy_from_slice(y);
        Ok(true)
    }

    /// Whether the law runs at this sample: after the excitation, with a predictor, for a law this build has.
    fn control_due(&self) -> bool {
        self.state.in_control
            || (self.time() >= self.config.excitation_time - 0.5 * self.config.sample_time
                && self.state.identifier.predictor().is_some())
    }

    fn scratch(&mut self) -> &mut LawScratch {
        let (config, kinematics) = (&self.config, &self.kinematics);
        self.scratch.0.get_or_insert_with(|| Box::new(LawScratch::new(config, kinematics)))
    }

    /// The reference at t_k: the input r, or with `reference_preview = lead` the input of
    /// `horizon` samples ago (the oldest one while fewer were committed).
    fn current_reference<'a>(&'a self, r: &'a [f64]) -> &'a [f64] {
        if self.config.reference_preview != ReferencePreview::Lead || self.state.reference_lead.is_empty() {
            return r;
        }
        &self.state.reference_lead[..3 * self.config.dof]
    }

    /// The reference the law tracks at t_k (3l): reference_scale times the current reference,
    /// moved by the force loop's offset.
    fn law_reference(&self, r: &[f64], offset: &ReferenceOffset, out: &mut [f64]) {
        for (o, r) in out.iter_mut().zip(self.current_reference(r)) {
            *o = self.config.reference_scale * r;
        }
        offset.apply(out);
    }

    /// The exact preview r(t_k+1) .. r(t_k+i) for `lead`: with the buffer B of the last i inputs
    /// (B[0] = r(t_k) once full), block m is B[m] for m < i and the current input for m = i
    /// (while the buffer fills, the current input stands in for the missing ones).
    fn lead_preview(&self, r: &[f64], out: &mut [f64]) {
        let s = 3 * self.config.dof;
        let have = self.state.reference_lead.len() / s;
        for (m, block) in (1..).zip(out.chunks_exact_mut(s)) {
            if m < have {
                block.copy_from_slice(&self.state.reference_lead[s * m..s * m + s]);
            } else {
                block.copy_from_slice(r);
            }
        }
    }

    /// M4 tau_p (5.37), (5.41): the passive joints' torques `tau_p` projected onto the actuators
    /// at the joints of `y`, into `out` (n); zero for a serial arm. Allocation-free.
    fn passive_force(&self, y: &[f64], tau_p: &[f64], out: &mut JointVector) -> Result<(), KinematicsError> {
        let (n, np) = (self.config.joints, self.config.passive);
        out.iter_mut().for_each(|o| *o = 0.0);
        if np == 0 {
            return Ok(());
        }
        let mut buf = [0.0; crate::kinematics::MAX_STACK_JACOBIAN_ENTRIES];
        let mut m4 = faer::MatMut::from_column_major_slice_mut(&mut buf[..n * np], n, np);
        self.kinematics.passive_projection(&y[..n], m4.as_mut())?;
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..np).map(|c| m4[(r, c)] * tau_p[c]).sum();
        }
        Ok(())
    }

    /// Whether the parallel law's predictor learns from tau + M4 tau_p and the actuators get the
    /// law's force minus M4 tau_p (`passive_compensation`).
    fn compensates(&self) -> bool {
        self.config.law == Law::Parallel && self.config.passive_compensation
    }

    /// The force the predictor sees for the actuator force `tau` under the passive torques of
    /// `inputs`: tau + M4 tau_p when the parallel law compensates, else tau (and tau at a pose
    /// where M4 is undefined, where the law itself falls back).
    fn predictor_torque(&self, inputs: &Inputs, tau: &[f64]) -> JointVector {
        let mut out: JointVector = tau.iter().copied().collect();
        let mut p: JointVector = zeros(self.config.joints);
        if self.compensates() && self.passive_force(inputs.y, inputs.tau_p, &mut p).is_ok() {
            out.iter_mut().zip(&p).for_each(|(o, p)| *o += p);
        }
        out
    }

    /// Whether joint-torque feedback (bias removal, Proposition 5.1) is on.
    fn bias_removal(&self) -> bool {
        self.config.bias_removal || self.config.law == Law::BiasRemoval
    }

    /// The force of this sample for the interaction laws (l): the force the end-effector
    /// exerts, f_e = -f (the input `f` is the force the environment exerts on it), as the
    /// disturbance (4.1) for the hybrid law, raw for impedance; times force_scale.
    fn sample_force(config: &ControllerConfig, f_input: &[f64], out: &mut [f64]) {
        let used = config.law.force_use();
        for (k, o) in out.iter_mut().enumerate() {
            *o = config.force_scale * used.of(-f_input[k], config.f_desired[k]);
        }
    }

    /// The known torque offset over the horizon, held (n i): M3 f (impedance; the hybrid law
    /// gets its force as the known force instead) plus tau_g - tau_{k-1} with bias removal (5.1),
    /// or M4 tau_p for the parallel law as written (5.38).
    fn fill_offset(
        config: &ControllerConfig,
        bias: bool,
        inputs: &Inputs,
        last_tau: &[f64],
        passive: &[f64],
        sc: &mut LawScratch,
    ) {
        let (n, l) = (config.joints, config.dof);
        // Proposition 5.2 as written: M4 tau_p known in the torque weight (5.38)
        let mut d: JointVector = if config.law == Law::Parallel && !config.passive_compensation {
            passive.iter().copied().collect()
        } else {
            zeros(n)
        };
        if config.law.force_use() == ForceUse::Offset {
            let j = sc.problem.jacobian();
            for (c, dc) in d.iter_mut().enumerate() {
                *dc = (0..l).map(|r| j[(r, c)] * sc.f_k[r]).sum();
            }
        }
        if bias {
            for (c, dc) in d.iter_mut().enumerate() {
                *dc += inputs.tau_g[c] - last_tau[c];
            }
        }
        for chunk in sc.offset.chunks_exact_mut(n) {
            chunk.copy_from_slice(&d);
        }
        for chunk in sc.force.chunks_exact_mut(l) {
            chunk.copy_from_slice(&sc.f_k);
        }
    }

    /// The law's torque for this sample into `tau` (first n of tau_opt), or why it failed.
    fn law_torque(&mut self, inputs: &Inputs, last_tau: &[f64], tau: &mut [f64], out: &mut SampleOutput) -> Result<(), LawError> {
        self.scratch();
        let bias = self.bias_removal();
        let lead = self.config.reference_preview == ReferencePreview::Lead;
        let mut sc = self.scratch.0.take().expect("built above");
        if lead {
            self.lead_preview(inputs.r, &mut sc.preview);
            sc.preview.iter_mut().for_each(|p| *p *= self.config.reference_scale);
            // block m is t_k + m dt: the offset moves on at its rate, as `extrapolate` would have it
            for (m, block) in (1..).zip(sc.preview.chunks_exact_mut(3 * self.config.dof)) {
                out.reference_offset.moved(m as f64 * self.config.sample_time).apply(block);
            }
            sc.problem.set_preview(&sc.preview);
        }
        self.law_reference(inputs.r, &out.reference_offset, &mut sc.r_law);
        let result = self.law_torque_with(inputs, tau, out, bias, last_tau, &mut sc);
        self.scratch.0 = Some(sc);
        result
    }

    fn law_torque_with(
        &self,
        inputs: &Inputs,
        tau: &mut [f64],
        out: &mut SampleOutput,
        bias: bool,
        last_tau: &[f64],
        sc: &mut LawScratch,
    ) -> Result<(), LawError> {
        let predictor = self.state.identifier.predictor().ok_or(LawError::NoPredictor)?;
        sc.problem.set_lambda(self.state.lambda);
        sc.problem.set_gamma_factor(self.gamma_factor_now());
        sc.problem.update_maps(&self.kinematics, inputs.y)?;
        // the posture: where the excitation held the arm
        sc.problem.set_posture(self.state.excitation.q0(&inputs.y[..self.config.joints]));
        sc.problem.error_input(&sc.r_law, &mut sc.e);
        advance(&sc.weights.w1, &self.state.x_w1, &sc.e, &mut sc.x_w1_next);
        Self::sample_force(&self.config, inputs.f, &mut sc.f_k);
        let mut passive: JointVector = zeros(self.config.joints);
        if self.config.law == Law::Parallel {
            self.passive_force(inputs.y, inputs.tau_p, &mut passive)?;
        }
        Self::fill_offset(&self.config, bias, inputs, last_tau, &passive, sc);
        sc.problem.set_torque_offset(&sc.offset);
        sc.problem.set_bound_starts(&self.state.bound_starts);
        sc.synthesized_at = None;
        let s = sc.problem.synthesize(
            predictor,
            &sc.weights,
            &sc.r_law,
            &sc.w_p,
            &sc.x_w1_next,
            &self.state.x_w2,
            Some((&sc.uncertainty, &self.state.x_w3, &self.state.x_w4)),
            Some(&sc.force),
        )?;
        sc.synthesized_at = Some(self.state.k);
        let t = &sc.problem.tau()[..self.config.joints];
        if let Some((k, &value)) = t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LawError::NonFiniteTorque { joint: k + 1, value });
        }
        tau.copy_from_slice(t);
        if self.compensates() {
            // the law's tau is the force the active coordinates should feel: the actuators add
            // what the passive joints do not (docs/parallel.md)
            tau.iter_mut().zip(&passive).for_each(|(t, p)| *t -= p);
        }
        out.lambda_next = sc.problem.next_lambda();
        out.gamma = s.gamma;
        out.gamma_min = s.gamma_min;
        Ok(())
    }

    /// Check the internal state against the configuration (a deserialized FMU state).
    pub fn validate_state(&self) -> Result<(), String> {
        let Dims { n, l, i } = self.dims();
        if self.state.excitation.config != self.config.excitation
            || (self.kinematics.joints(), self.kinematics.dof()) != (self.config.joints, self.config.dof)
        {
            return Err("controller state disagrees with its configuration".into());
        }
        if self.state.identifier.config() != &self.config.identification {
            return Err("controller state: identifier disagrees with the configuration".into());
        }
        let w = self.config.weights.build(n, self.config.sample_time, i).map_err(|e| e.to_string())?;
        let u = self.config.uncertainty.build(n, self.config.sample_time, i).map_err(|e| e.to_string())?;
        if self.state.x_w1.len() != w.w1.states()
            || self.state.x_w2.len() != w.w2.states()
            || self.state.x_w3.len() != u.w3.states()
            || self.state.x_w4.len() != u.w4.states()
        {
            return Err("controller state: weight states have the wrong size".into());
        }
        if self.state.in_control && self.state.identifier.predictor().is_none() {
            return Err("controller state: in control without a predictor".into());
        }
        if !self.state.reference_lead.len().is_multiple_of(3 * l) || self.state.reference_lead.len() > 3 * l * i {
            return Err("controller state: the reference buffer has the wrong size".into());
        }
        let sized = |v: Option<&[f64]>, len: usize| v.is_none_or(|v| v.len() == len);
        if !sized(self.state.last_tau.as_deref(), n)
            || !sized(self.state.last_prediction.as_deref(), 3 * n)
            || !sized(Some(&self.state.reference_offset.position), l)
            || !sized(Some(&self.state.reference_offset.velocity), l)
            || !self.state.y_history.len().is_multiple_of(3 * n)
            || self.state.y_history.len() > 3 * n * self.config.differencing.kept()
        {
            return Err("controller state: the last torque, prediction, y or force loop offset has the wrong size".into());
        }
        let starts = [&self.state.bound_starts.gamma_min, &self.state.bound_starts.lambda_max_p];
        if starts.iter().any(|v| !v.is_empty() && v.len() != 3 * l * i) {
            return Err("controller state: the Lanczos warm starts have the wrong size".into());
        }
        if self.state.x_w1.iter().chain(&self.state.x_w2).chain(&self.state.x_w3).chain(&self.state.x_w4).any(|x| !x.is_finite())
            || !self.state.saturated_time.is_finite()
            || !self.state.reference_offset.is_finite()
            || self.state.y_history.iter().any(|v| !v.is_finite())
            || !self.state.lambda.is_finite()
            || self.state.lambda < 0.0
        {
            return Err("controller state: weight states, the last y or the force loop's offset are not finite".into());
        }
        if self.state.anchor.as_ref().is_some_and(|p| !p.fits(n, i)) {
            return Err("controller state: the saved excitation predictor has the wrong size".into());
        }
        if !self.state.change.is_valid() || self.state.accepted_at > self.state.k {
            return Err("controller state: the change monitor's state is not one it can be in".into());
        }
        self.state.excitation.validate(n)
    }

    /// Time since the start of the run, at the current sample.
    pub fn time(&self) -> f64 {
        self.state.k as f64 * self.config.sample_time
    }

    /// Samples committed so far.
    pub fn samples(&self) -> u64 {
        self.state.k
    }

    /// Refuse an input of the wrong size or not finite, naming it.
    fn check_inputs(&self, inputs: &Inputs) -> Result<(), SampleError> {
        let Dims { n, l, .. } = self.dims();
        for (name, values, len) in [
            ("r", inputs.r, 3 * l),
            ("y", inputs.y, 3 * n),
            ("tau_g", inputs.tau_g, n),
            ("f", inputs.f, l),
            ("tau_p", inputs.tau_p, self.config.passive),
        ] {
            if values.len() != len {
                return Err(SampleError::InputSize { name, len: values.len(), expected: len });
            }
            if let Some((i, &v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(SampleError::NonFiniteInput { name: format!("{name}[{}]", i + 1), value: v });
            }
        }
        Ok(())
    }

    /// The diagnostics of the measurement of the current sample, before it is committed: x,
    /// tracking_error, and prediction_error against `prediction` (the y predicted for it).
    fn diagnose(&self, measured: &Inputs, prediction: Option<&[f64]>, out: &mut SampleOutput) {
        out.x = zeros(3 * self.config.dof);
        self.kinematics.operational_state(measured.y, &mut out.x);
        let r_now = self.current_reference(measured.r);
        // the position rows (the first three of a pose)
        let rows = self.config.dof.min(3);
        out.tracking_error = (0..rows).map(|c| (r_now[c] - out.x[c]).powi(2)).sum::<f64>().sqrt();
        out.prediction_error = match prediction {
            Some(p) => p.iter().zip(measured.y).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt(),
            None => 0.0,
        };
    }

    /// Compute the sample at the current time from the inputs (no state changes but scratch):
    /// the torque from the y set now (`sampling = direct_feedthrough`).
    pub fn sample(&mut self, inputs: &Inputs, out: &mut SampleOutput) -> Result<(), SampleError> {
        self.check_inputs(inputs)?;
        let mut y = JointState::new();
        let inputs = &self.measured(inputs, &mut y);
        self.diagnose(inputs, self.state.last_prediction.as_deref(), out);
        let tau_under_sensor = self.recorded_torque();
        let has_past = self.torque_sample(inputs, &tau_under_sensor, out)?;
        out.y_pred = zeros(3 * self.config.joints);
        out.has_prediction = false;
        if let (true, Some(p)) = (has_past, self.state.identifier.predictor()) {
            let tau = self.predictor_torque(inputs, &out.tau);
            let w_p = &self.scratch.0.as_ref().expect("built by fill_past").w_p;
            p.predict_next(w_p, &tau, &mut out.y_pred)?;
            out.has_prediction = true;
        }
        Ok(())
    }

    /// One fmi2DoStep sample with `sampling = one_sample_delay` (docs/sampling.md): commit
    /// `published`, the sample whose torque tau_k the master read at t_k and applies from now
    /// on, with the measurement y_k of `inputs`; then compute into `out` the sample of t_k+1,
    /// whose torque is applied from t_k+1: the law at the predicted y_k+1 (2.14) of the window
    /// with tau_k, the reference at t_k+1. The diagnostics (x, tracking_error,
    /// prediction_error) are those of y_k.
    pub fn advance_delayed(
        &mut self,
        inputs: &Inputs,
        published: &SampleOutput,
        out: &mut SampleOutput,
    ) -> Result<CommitReport, SampleError> {
        self.check_inputs(inputs)?;
        let mut y = JointState::new();
        let inputs = &self.measured(inputs, &mut y);
        self.diagnose(inputs, published.has_prediction.then_some(&published.y_pred[..]), out);
        let tau_under_sensor = self.recorded_torque();
        let report = self.commit_measured(inputs, published)?;
        let dt = self.config.sample_time;
        // y_k+1: the one-step prediction (2.14) from the window, which now ends with
        // (tau_k-1, y_k), and the committed tau_k; before a predictor exists, y_k extrapolated
        // at constant acceleration over the sample (docs/sampling.md).
        let mut y_next: JointState = zeros(3 * self.config.joints);
        let predicted = match self.state.identifier.predictor() {
            Some(p) if self.state.identifier.window().len() >= self.config.horizon => {
                let tau = self.predictor_torque(inputs, &published.tau);
                p.predict_next_from_window(self.state.identifier.window(), &tau, &mut y_next)?;
                y_next.iter().all(|v| v.is_finite())
            }
            _ => false,
        };
        if !predicted {
            taylor_shift(inputs.y, dt, &mut y_next);
        }
        let mut r_law: TaskState = inputs.r.iter().copied().collect();
        if self.config.reference_preview == ReferencePreview::Extrapolate {
            // r(t_k+1) from [x_r; xdot_r; xddot_r] at t_k, as the preview extrapolates it; an
            // orientation turns by its angular velocity
            taylor_shift(inputs.r, dt, &mut r_law);
            if let Some(o) = self.kinematics.rotation_rows() {
                shift_orientation(o, inputs.r, dt, &mut r_law);
            }
        }
        let view = Inputs { r: &r_law, y: &y_next, tau_g: inputs.tau_g, f: inputs.f, tau_p: inputs.tau_p };
        self.torque_sample(&view, &tau_under_sensor, out)?;
        if !predicted {
            y_next.iter_mut().for_each(|v| *v = 0.0);
        }
        out.y_pred = y_next;
        out.has_prediction = predicted;
        Ok(report)
    }

    /// The torque of the current sample from `law` (the y and r the law and the excitation's
    /// joint hold see); `tau_under_sensor` is the torque applied while
    /// `law.tau_g` was measured (bias removal). Sets mode, tau, saturation, lambda, gamma,
    /// reference_offset, rank and alarm (which reads `out.tracking_error`). Returns whether
    /// the past vector w_p of this sample exists.
    fn torque_sample(&mut self, law: &Inputs, tau_under_sensor: &[f64], out: &mut SampleOutput) -> Result<bool, SampleError> {
        let has_past = self.fill_past(law.y)?;
        out.mode = MODE_EXCITATION;
        out.gamma = 0.0;
        out.gamma_min = 0.0;
        let mut tau: JointVector = zeros(self.config.joints);
        let control = self.control_due() && has_past;
        out.reference_offset = ReferenceOffset::zero(self.config.dof);
        out.lambda = self.state.lambda;
        out.lambda_next = self.state.lambda;
        if control {
            out.mode = MODE_CONTROL;
            let f_e: TaskVector = law.f.iter().map(|f| -f).collect();
            out.reference_offset = self.state.reference_offset.next(&self.config.force_loop(), &f_e, self.config.sample_time);
            let failure = self.law_torque(law, tau_under_sensor, &mut tau, out).err();
            if failure.is_some() {
                out.mode = MODE_FALLBACK;
                // the joint hold holds the arm: the force loop holds its offset, no wind-up
                out.reference_offset =
                    ReferenceOffset { position: self.state.reference_offset.position.clone(), velocity: zeros(self.config.dof) };
            } else if self.dither_now() > 0.0 {
                self.state.excitation.dither(self.dither_now(), &mut tau);
            }
            self.scratch().failure = failure;
        }
        if out.mode != MODE_CONTROL {
            // The excitation torque, also after excitation_time until a control law exists (the
            // PRBS is off by then and the settle gains hold the arm at rest), and the fallback
            // when the law fails at a sample.
            self.state.excitation.torque(self.time(), law.y, &mut tau);
        }
        out.rate_limited = false;
        if let (true, Some(last)) = (control && self.config.torque_rate_limit > 0.0, self.state.last_tau.as_ref()) {
            // the torque applied before this one: the last committed (one-sample delay commits
            // before it computes, direct feedthrough after)
            let d = self.config.torque_rate_limit * self.config.sample_time;
            for (t, &l) in tau.iter_mut().zip(last) {
                if (*t - l).abs() > d {
                    *t = t.clamp(l - d, l + d);
                    out.rate_limited = true;
                }
            }
        }
        out.saturated = false;
        for (t, &max) in tau.iter_mut().zip(&self.config.tau_max) {
            if t.abs() > max {
                *t = t.clamp(-max, max);
                out.saturated = true;
            }
        }
        out.tau = tau;
        out.alarm = 0;
        if control {
            let sat = if out.saturated { self.state.saturated_time + self.config.sample_time } else { 0.0 };
            if sat > self.config.alarm_saturation_time {
                out.alarm |= ALARM_SATURATION;
            }
            if out.tracking_error > self.config.alarm_error {
                out.alarm |= ALARM_TRACKING;
            }
        }
        out.rank = self.state.identifier.last_rank() as i32;
        out.change_detected = self.state.change.holding();
        out.predictor_age = match self.state.identifier.predictor() {
            Some(_) => (self.state.k - self.state.accepted_at) as f64 * self.config.sample_time,
            None => 0.0,
        };
        Ok(has_past)
    }

    /// The torque recorded as applied over the last committed sample's interval (zero before
    /// the first commit): what the identification window pairs with the y that follows.
    pub fn recorded_torque(&self) -> JointVector {
        self.state.last_tau.clone().unwrap_or_else(|| zeros(self.config.joints))
    }

    /// Commit the sample computed by [`Controller::sample`] for these inputs: record the
    /// identification data, refresh the predictor when due, advance the weight states, the
    /// excitation and the sample counter.
    pub fn commit(&mut self, inputs: &Inputs, out: &SampleOutput) -> Result<CommitReport, SampleError> {
        let mut y = JointState::new();
        let inputs = &self.measured(inputs, &mut y);
        self.commit_measured(inputs, out)
    }

    /// The inputs with the y the controller takes from them (src/measurement.rs): `inputs`
    /// itself unless `differencing` estimates derivatives, then the estimate in `y`.
    fn measured<'a>(&self, inputs: &Inputs<'a>, y: &'a mut JointState) -> Inputs<'a> {
        if !self.config.differencing.any() {
            return *inputs;
        }
        self.config.differencing.estimate(inputs.y, &self.state.y_history, self.config.sample_time, y);
        Inputs { y, ..*inputs }
    }

    /// [`Controller::commit`] of inputs whose y is the one the controller takes.
    fn commit_measured(&mut self, inputs: &Inputs, out: &SampleOutput) -> Result<CommitReport, SampleError> {
        let mut report = CommitReport::default();
        let t = self.time();
        let control = out.mode != MODE_EXCITATION;
        if control {
            // x_w1 <- A1 x_w1 + B1 e_k (6.1), recomputed from the inputs: the scratch of `sample`
            // is not part of the FMU state.
            let mut r_law: TaskState = zeros(3 * self.config.dof);
            self.law_reference(inputs.r, &out.reference_offset, &mut r_law);
            let sc = self.scratch.0.get_or_insert_with(|| Box::new(LawScratch::new(&self.config, &self.kinematics)));
            sc.problem.set_lambda(self.state.lambda);
            // At a pose the kinematics refuse (a parallel manipulator's singular or unassembled
            // pose) W1 holds its state; the law's next sample fails at the same maps and falls
            // back to the joint hold with a warning.
            if sc.problem.update_maps(&self.kinematics, inputs.y).is_ok() {
                sc.problem.error_input(&r_law, &mut sc.e);
                advance(&sc.weights.w1, &self.state.x_w1, &sc.e, &mut sc.x_w1_next);
                self.state.x_w1.copy_from_slice(&sc.x_w1_next);
            }
            self.state.lambda = out.lambda_next;
            self.state.reference_offset.clone_from(&out.reference_offset);
            // the Ritz vectors of this sample's synthesis (not of one recomputed since, or lost
            // with a restored state: the starts then stay those of the last committed sample)
            if sc.synthesized_at == Some(self.state.k) {
                if let Some(starts) = sc.problem.bound_starts() {
                    self.state.bound_starts.copy_from(starts);
                }
            }
            // The committed sample decides (with direct feedthrough a sample may have been
            // recomputed since the one the master read): its mode, with the last message.
            let failure = sc.failure.take();
            if out.mode == MODE_FALLBACK {
                report.events.push(Event::SynthesisFailed(failure));
            }
            if !self.state.in_control {
                self.state.in_control = true;
                // one allocation, at the switch: the excitation's predictor, kept
                self.state.anchor = self.state.identifier.predictor().cloned();
                self.state.calm_since = self.state.k;
                report.events.push(Event::ControlStarted { rank: self.state.identifier.predictor().map_or(0, |p| p.rank) });
            }
            self.state.saturated_time = if out.saturated { self.state.saturated_time + self.config.sample_time } else { 0.0 };
            let risen = out.alarm & !self.state.alarm;
            for flag in [ALARM_SATURATION, ALARM_TRACKING] {
                if risen & flag != 0 {
                    report.events.push(Event::Alarm {
                        flag,
                        tracking_error: out.tracking_error,
                        saturated_time: self.state.saturated_time,
                    });
                }
            }
            self.state.alarm = out.alarm;
            if out.rate_limited && !self.state.rate_limited {
                report.events.push(Event::RateLimited);
            }
            self.state.rate_limited = out.rate_limited;
        }
        // x_w2 <- A2 x_w2 + B2 u (6.2), from the first sample on (bumpless switch): u is the
        // torque applied, plus alpha J^T f for the interaction laws (docs/thesis-errata.md, (4.52), (4.68));
        // with bias removal the joint-torque sensor reading tau_g (5.7).
        {
            let bias = self.bias_removal();
            let interaction = control && self.config.law.force_use() != ForceUse::None;
            // (5.40): with the parallel law W2 (the thesis writes W1) is fed tau + M4 tau_p
            let mut passive: JointVector = zeros(self.config.joints);
            if control && self.config.law == Law::Parallel && self.passive_force(inputs.y, inputs.tau_p, &mut passive).is_err() {
                passive.iter_mut().for_each(|p| *p = 0.0); // undefined at this pose: the law falls back
            }
            let sc = self.scratch.0.get_or_insert_with(|| Box::new(LawScratch::new(&self.config, &self.kinematics)));
            if bias && control {
                sc.w2_in.copy_from_slice(inputs.tau_g);
            } else {
                sc.w2_in.copy_from_slice(&out.tau);
            }
            sc.w2_in.iter_mut().zip(&passive).for_each(|(w, p)| *w += p);
            if interaction {
                // J(q_k) is in the maps (updated above for this sample); f_k as the law used it.
                Self::sample_force(&self.config, inputs.f, &mut sc.f_k);
                let j = sc.problem.jacobian();
                for (c, w) in sc.w2_in.iter_mut().enumerate() {
                    *w += (0..j.nrows()).map(|r| j[(r, c)] * sc.f_k[r]).sum::<f64>();
                }
            }
            advance(&sc.weights.w2, &self.state.x_w2, &sc.w2_in, &mut sc.x_w2_next);
            self.state.x_w2.copy_from_slice(&sc.x_w2_next);
            let u = &sc.uncertainty;
            advance_robust_weight_states(
                &u.w3,
                &u.w4,
                &out.tau,
                &self.state.x_w3,
                &self.state.x_w4,
                &mut sc.x_w3_next,
                &mut sc.x_w4_next,
            );
            self.state.x_w3.copy_from_slice(&sc.x_w3_next);
            self.state.x_w4.copy_from_slice(&sc.x_w4_next);
        }
        if let Some(tau) = &self.state.last_tau {
            // with passive compensation the data are (tau + M4 tau_p, y): tau_p measured with y
            let tau = self.predictor_torque(inputs, tau);
            self.state.identifier.push(&tau, inputs.y)?;
            // a detected change holds the predictor for a whole window (2i + j - 1 samples)
            let hold = self.config.identification.samples_needed() as u64;
            if control && self.state.last_prediction.is_some() {
                let contact = inputs.f.iter().any(|f| f.abs() > self.config.change.contact_force);
                let observed =
                    self.state.change.observe(&self.config.change, out.prediction_error, self.config.sample_time, hold, contact);
                if let Some(kind) = observed {
                    if let Some(anchor) = &self.state.anchor {
                        self.state.identifier.reinstate(anchor)?;
                        self.state.accepted_at = self.state.k + 1;
                    }
                    // the window after the hold holds only later samples: its refresh is the re-learning
                    self.state.calm_since = self.state.k + 1 + hold;
                    report.events.push(Event::ChangeDetected {
                        kind,
                        prediction_error: out.prediction_error,
                        hold: hold as f64 * self.config.sample_time,
                    });
                }
            }
            let due = self.state.k.is_multiple_of(self.config.predictor_period as u64);
            if self.state.identifier.window().is_full() && due && self.refresh_allowed(t) {
                // in control, every refresh rejected for a whole window: a window the gate
                // would accept now differs by its newest samples (src/change.rs)
                let calm = self.state.in_control
                    && self.config.change.after_calm
                    && self.state.k.saturating_sub(self.state.calm_since) >= hold;
                match self.state.identifier.refresh_unless(calm)? {
                    Some(outcome) => {
                        if outcome.accepted() {
                            self.state.accepted_at = self.state.k + 1;
                            self.state.calm_since = self.state.k + 1;
                        }
                        report.refresh = Some(outcome);
                    }
                    None => {
                        self.state.change.hold_now(hold);
                        self.state.calm_since = self.state.k + 1 + hold;
                        report.events.push(Event::ChangeDetected {
                            kind: ChangeKind::AcceptedAfterCalm,
                            prediction_error: out.prediction_error,
                            hold: hold as f64 * self.config.sample_time,
                        });
                    }
                }
            }
        }
        if self.config.reference_preview == ReferencePreview::Lead {
            // keep the last `horizon` inputs; allocation only while the buffer fills
            let (s, cap) = (3 * self.config.dof, 3 * self.config.dof * self.config.horizon);
            if self.state.reference_lead.len() == cap {
                self.state.reference_lead.copy_within(s.., 0);
                self.state.reference_lead[cap - s..].copy_from_slice(inputs.r);
            } else {
                self.state.reference_lead.extend_from_slice(inputs.r);
            }
        }
        self.state.last_prediction = out.has_prediction.then(|| out.y_pred.clone());
        self.state.last_tau = Some(out.tau.clone());
        self.state.excitation.commit(inputs.y);
        self.config.differencing.remember(inputs.y, &mut self.state.y_history);
        self.state.k += 1;
        if !self.state.in_control
            && self.time() >= self.config.excitation_time - 0.5 * self.config.sample_time
            && !self.state.no_predictor_reported
            && self.state.identifier.predictor().is_none()
        {
            self.state.no_predictor_reported = true;
            report.events.push(Event::NoPredictor {
                rank: self.state.identifier.last_rank(),
                min_rank: self.config.identification.min_rank,
            });
        }
        Ok(report)
    }

    /// Whether the law has taken over from the excitation.
    pub fn in_control(&self) -> bool {
        self.state.in_control
    }
}

/// `[p; v; a]` (three blocks of `x.len() / 3`) shifted by `dt` at constant acceleration:
/// `p + dt v + dt^2 a / 2`, `v + dt a`, `a`.
fn taylor_shift(x: &[f64], dt: f64, out: &mut [f64]) {
    let m = x.len() / 3;
    for c in 0..m {
        let (p, v, a) = (x[c], x[m + c], x[2 * m + c]);
        out[c] = p + dt * v + 0.5 * dt * dt * a;
        out[m + c] = v + dt * a;
        out[2 * m + c] = a;
    }
}
