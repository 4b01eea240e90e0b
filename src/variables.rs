//! The variables of the controller FMUs: the one source of truth from which the model
//! description, the value store and the argument checks are derived, laid out for the robot
//! ([`Layout`]) with its defaults ([`RobotDefaults`]).

use mfosc_fmi2::variables::{Block, Causality as C, Declaration, EnumType, Type, Variability as V};
use std::borrow::Cow;
use std::f64::consts::PI;

/// Where each variable of a controller FMU sits: value references dense from 0 in the order
/// of the model description, arrays sized by the robot (n joints, l operational coordinates).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub joints: usize,
    pub dof: usize,
    pub r: Block,
    pub y: Block,
    pub tau_g: Block,
    pub f: Block,
    pub tau_opt: Block,
    pub lambda: Block,
    pub mode: Block,
    pub gamma: Block,
    pub gamma_min: Block,
    pub rank: Block,
    pub y_pred: Block,
    pub x: Block,
    pub prediction_error: Block,
    /// The kinematics' own parameters (the 2R's link lengths), absent for a URDF's chain.
    pub link_length: Option<Block>,
    pub sample_time: Block,
    pub horizon: Block,
    pub window: Block,
    pub excitation_time: Block,
    pub excitation_amplitude: Block,
    pub excitation_seed: Block,
    pub excitation_hold: Block,
    pub settle_time: Block,
    pub taper_time: Block,
    pub joint_hold: Block,
    pub hold_gains: Block,
    pub settle_gains: Block,
    pub tau_max: Block,
    pub law: Block,
    pub gamma_factor: Block,
    pub lambda_fixed: Block,
    pub d_max: Block,
    pub w1_position: Block,
    pub w1_velocity_gain: Block,
    pub w1_acceleration_gain: Block,
    pub w2: Block,
    pub predictor_method: Block,
    pub predictor_period: Block,
    pub min_rank: Block,
    pub rank_tolerance: Block,
    pub ridge: Block,
    pub gram_rebuild_period: Block,
    pub tracking_error: Block,
    pub alarm: Block,
    pub n1_form: Block,
    pub reference_preview: Block,
    pub gamma_rule: Block,
    pub alarm_saturation_time: Block,
    pub alarm_error: Block,
    pub w1_sample_time_scaling: Block,
    pub dither: Block,
    pub w3: Block,
    pub w4_gains: Block,
    pub f_desired: Block,
    pub force_scale: Block,
    pub reference_scale: Block,
    pub bias_removal: Block,
    pub reference_offset: Block,
    pub force_loop: Block,
    pub admittance_damping: Block,
    pub impedance_stiffness: Block,
    pub sampling: Block,
    pub tau_recorded: Block,
    pub law_code: Block,
    pub predictor_method_code: Block,
    pub n1_form_code: Block,
    pub reference_preview_code: Block,
    pub gamma_rule_code: Block,
    pub sampling_code: Block,
    pub hold_gain_scale: Block,
    pub refresh_in_control: Block,
    pub posture_gains: Block,
    pub damping: Block,
    pub damping_code: Block,
    pub delta_d: Block,
    pub damping_w3_gain: Block,
    pub lambda_min_allowed: Block,
    pub lambda_max_allowed: Block,
    pub change_threshold: Block,
    pub change_memory: Block,
    pub change_dither: Block,
    pub change_gamma_factor: Block,
    pub torque_rate_limit: Block,
    pub change_contact_force: Block,
    pub change_at_contact: Block,
    pub differenced_velocity: Block,
    pub differenced_acceleration: Block,
    pub change_detected: Block,
    pub predictor_age: Block,
    /// Passive joints n_p of a parallel manipulator (0: a serial arm, no tau_p input).
    pub passive: usize,
    /// tau_p (5.36): the passive joints' torques (n_p; empty for a serial arm).
    pub tau_p: Block,
    /// Whether the actuators are given the law's force minus M4 tau_p (empty for a serial arm).
    pub passive_compensation: Block,
    pub change_after_calm: Block,
    pub report_gamma_min: Block,
    pub lanczos_warm_start: Block,
    pub difference_span: Block,
}

impl Layout {
    /// The layout of an arm of `joints` joints and `dof` operational coordinates whose
    /// kinematics have `kinematic_parameters` parameters (0: none, fixed at build time).
    pub const fn new(joints: usize, dof: usize, kinematic_parameters: usize) -> Layout {
        Self::parallel(joints, dof, kinematic_parameters, 0)
    }

    /// The layout of a parallel manipulator with `passive` passive joints: that of a serial
    /// arm, then the input tau_p and the parameter passive_compensation (none when `passive` is
    /// 0, so that a serial arm's value references do not change).
    pub const fn parallel(joints: usize, dof: usize, kinematic_parameters: usize, passive: usize) -> Layout {
        let mut vr = 0;
        Layout {
            joints,
            dof,
            r: Block::next(&mut vr, 3 * dof),
            y: Block::next(&mut vr, 3 * joints),
            tau_g: Block::next(&mut vr, joints),
            f: Block::next(&mut vr, dof),
            tau_opt: Block::next(&mut vr, joints),
            lambda: Block::next(&mut vr, 1),
            mode: Block::next(&mut vr, 1),
            gamma: Block::next(&mut vr, 1),
            gamma_min: Block::next(&mut vr, 1),
            rank: Block::next(&mut vr, 1),
            y_pred: Block::next(&mut vr, 3 * joints),
            x: Block::next(&mut vr, 3 * dof),
            prediction_error: Block::next(&mut vr, 1),
            link_length: if kinematic_parameters == 0 { None } else { Some(Block::next(&mut vr, kinematic_parameters)) },
            sample_time: Block::next(&mut vr, 1),
            horizon: Block::next(&mut vr, 1),
            window: Block::next(&mut vr, 1),
            excitation_time: Block::next(&mut vr, 1),
            excitation_amplitude: Block::next(&mut vr, joints),
            excitation_seed: Block::next(&mut vr, 1),
            excitation_hold: Block::next(&mut vr, 1),
            settle_time: Block::next(&mut vr, 1),
            taper_time: Block::next(&mut vr, 1),
            joint_hold: Block::next(&mut vr, 1),
            hold_gains: Block::next(&mut vr, 2),
            settle_gains: Block::next(&mut vr, 2),
            tau_max: Block::next(&mut vr, joints),
            law: Block::next(&mut vr, 1),
            gamma_factor: Block::next(&mut vr, 1),
            lambda_fixed: Block::next(&mut vr, 1),
            d_max: Block::next(&mut vr, 1),
            w1_position: Block::next(&mut vr, 3),
            w1_velocity_gain: Block::next(&mut vr, 1),
            w1_acceleration_gain: Block::next(&mut vr, 1),
            w2: Block::next(&mut vr, 3),
            predictor_method: Block::next(&mut vr, 1),
            predictor_period: Block::next(&mut vr, 1),
            min_rank: Block::next(&mut vr, 1),
            rank_tolerance: Block::next(&mut vr, 1),
            gram_rebuild_period: Block::next(&mut vr, 1),
            tracking_error: Block::next(&mut vr, 1),
            alarm: Block::next(&mut vr, 1),
            n1_form: Block::next(&mut vr, 1),
            reference_preview: Block::next(&mut vr, 1),
            gamma_rule: Block::next(&mut vr, 1),
            alarm_saturation_time: Block::next(&mut vr, 1),
            alarm_error: Block::next(&mut vr, 1),
            w1_sample_time_scaling: Block::next(&mut vr, 1),
            dither: Block::next(&mut vr, 1),
            w3: Block::next(&mut vr, 3),
            w4_gains: Block::next(&mut vr, 3),
            f_desired: Block::next(&mut vr, dof),
            force_scale: Block::next(&mut vr, 1),
            reference_scale: Block::next(&mut vr, 1),
            bias_removal: Block::next(&mut vr, 1),
            reference_offset: Block::next(&mut vr, dof),
            force_loop: Block::next(&mut vr, 1),
            admittance_damping: Block::next(&mut vr, 1),
            impedance_stiffness: Block::next(&mut vr, 1),
            sampling: Block::next(&mut vr, 1),
            tau_recorded: Block::next(&mut vr, joints),
            law_code: Block::next(&mut vr, 1),
            predictor_method_code: Block::next(&mut vr, 1),
            n1_form_code: Block::next(&mut vr, 1),
            reference_preview_code: Block::next(&mut vr, 1),
            gamma_rule_code: Block::next(&mut vr, 1),
            sampling_code: Block::next(&mut vr, 1),
            hold_gain_scale: Block::next(&mut vr, joints),
            refresh_in_control: Block::next(&mut vr, 1),
            posture_gains: Block::next(&mut vr, 2),
            damping: Block::next(&mut vr, 1),
            damping_code: Block::next(&mut vr, 1),
            delta_d: Block::next(&mut vr, 1),
            damping_w3_gain: Block::next(&mut vr, 1),
            lambda_min_allowed: Block::next(&mut vr, 1),
            lambda_max_allowed: Block::next(&mut vr, 1),
            change_threshold: Block::next(&mut vr, 1),
            change_memory: Block::next(&mut vr, 1),
            change_dither: Block::next(&mut vr, 1),
            change_gamma_factor: Block::next(&mut vr, 1),
            torque_rate_limit: Block::next(&mut vr, 1),
            change_contact_force: Block::next(&mut vr, 1),
            change_at_contact: Block::next(&mut vr, 1),
            ridge: Block::next(&mut vr, 1),
            differenced_velocity: Block::next(&mut vr, 1),
            differenced_acceleration: Block::next(&mut vr, 1),
            change_detected: Block::next(&mut vr, 1),
            predictor_age: Block::next(&mut vr, 1),
            passive,
            tau_p: Block::next(&mut vr, passive),
            passive_compensation: Block::next(&mut vr, if passive > 0 { 1 } else { 0 }),
            change_after_calm: Block::next(&mut vr, 1),
            report_gamma_min: Block::next(&mut vr, 1),
            lanczos_warm_start: Block::next(&mut vr, 1),
            difference_span: Block::next(&mut vr, 1),
        }
    }

    /// Each Enumeration parameter with its Integer twin (0: as the Enumeration says).
    pub const fn enum_twins(&self) -> [(Block, Block, &'static EnumType); 7] {
        [
            (self.law, self.law_code, &LAW_TYPE),
            (self.predictor_method, self.predictor_method_code, &PREDICTOR_METHOD_TYPE),
            (self.n1_form, self.n1_form_code, &N1_FORM_TYPE),
            (self.reference_preview, self.reference_preview_code, &REFERENCE_PREVIEW_TYPE),
            (self.gamma_rule, self.gamma_rule_code, &GAMMA_RULE_TYPE),
            (self.sampling, self.sampling_code, &SAMPLING_TYPE),
            (self.damping, self.damping_code, &DAMPING_TYPE),
        ]
    }
}

/// The planar 2R arm of `MfoscPlanar2R`: n = l = 2, two link lengths.
pub const PLANAR2R: Layout = Layout::new(2, 2, 2);

/// Largest `horizon`: the thesis' largest (Table 2.1, i = 100); the Gram matrix of the data is
/// then (8 n i)^2 doubles (20 MB at n = 2) and a refresh costs seconds.
pub const MAX_HORIZON: i32 = 100;
/// Largest `window`: 1e5 samples (1000 s at 10 ms); the explicit-data solvers hold
/// 8 n i x j doubles.
pub const MAX_WINDOW: i32 = crate::identification::MAX_WINDOW as i32;
/// Largest `predictor_period` and `gram_rebuild_period` (samples): beyond 1e7 (28 h at 10 ms)
/// they mean "never".
pub const MAX_PERIOD: i32 = 10_000_000;

/// The defaults of optimal damping (docs/design.md, "Optimal damping"): Delta_d (rad/s), the
/// gain of W3 and [lambda_min_allowed, lambda_max_allowed].
pub const DEFAULT_DELTA_D: f64 = 1.0;
pub const DEFAULT_DAMPING_W3_GAIN: f64 = 1.0;
pub const DEFAULT_LAMBDA_RANGE: [f64; 2] = [1.0, 10.0];

/// The defaults of change detection (docs/design.md, "Sudden changes").
pub const DEFAULT_CHANGE: crate::change::ChangeConfig = crate::change::ChangeConfig {
    threshold: 10.0,
    memory: 1.0,
    dither: 0.0,
    gamma_factor: 2.0,
    contact_force: 1.0,
    at_contact: false,
    after_calm: true,
};

/// The sample time the default weights were designed for (s).
pub const W1_DESIGN_SAMPLE_TIME: f64 = 0.01;

/// The predictor solvers (`predictor_method`), thesis chapter 2.
pub static PREDICTOR_METHOD_TYPE: EnumType = EnumType {
    name: "PredictorMethod",
    description: "Solver of the subspace predictor [Lw Ltau] (2.13)",
    items: &[
        ("pseudo_inverse", 1, "Truncated SVD pseudo-inverse of the data (2.13), the reference"),
        ("qr_svd", 2, "QR of the data, then SVD (2.16)-(2.19)"),
        ("cholesky_svd", 3, "Cholesky of the Gram matrix, then SVD (2.20)-(2.24)"),
        ("rank_deficient_cholesky", 4, "Pivoted Cholesky and Courrieu's pseudo-inverse (Theorem 2.1, 2.27)"),
    ],
};

/// The control laws (`law`), thesis chapters 3, 4 and 5.
pub static LAW_TYPE: EnumType = EnumType {
    name: "Law",
    description: "Control law synthesized at every sample",
    items: &[
        ("hinf", 1, "Operational-space H-infinity control (Theorem 3.1)"),
        ("h2", 2, "Operational-space H2 control (Theorem 3.2)"),
        ("robust", 3, "Robust H-infinity control with uncertainty weights (Theorem 3.3)"),
        ("hybrid", 4, "Hybrid force/position control (Theorem 4.1)"),
        ("impedance", 5, "Impedance control (Theorem 4.2)"),
        ("bias_removal", 6, "Bias removal with joint-torque sensors (Proposition 5.1)"),
        (
            "parallel",
            7,
            "Parallel manipulator control with the passive joints' torques tau_p (Proposition 5.2); parallel manipulators only",
        ),
    ],
};

/// N1 of the law (`n1_form`).
pub static N1_FORM_TYPE: EnumType = EnumType {
    name: "N1Form",
    description: "Forward kinematics matrix N1 of the law (3.6)",
    items: &[
        ("affine", 1, "First-order Taylor form F(q_k) + J(q_k) (q - q_k): N1 = [J 0 0; 0 J 0; 0 Jdot J] plus an offset (not in the thesis; tracks)"),
        ("thesis", 2, "F(q)/q_1 in the position block with the q_1 >= 0.1 clamp, as the thesis writes it (3.6), (6.2) (diverges on the 2R arm)"),
    ],
};

/// The law's known reference over the horizon (`reference_preview`).
pub static REFERENCE_PREVIEW_TYPE: EnumType = EnumType {
    name: "ReferencePreview",
    description: "Where the law's known reference over the horizon comes from",
    items: &[
        ("none", 1, "None: the reference enters only through the state of W1, as the thesis writes it (3.58)"),
        ("hold", 2, "The current clamped reference (6.7) held over the horizon"),
        ("extrapolate", 3, "Second-order Taylor extrapolation of [x_r; xdot_r; xddot_r] over the horizon, clamped (6.7)"),
        ("lead", 4, "The input r is the reference horizon samples ahead, r(t + horizon sample_time): the controller delays it by as much and uses the samples in between as the exact preview"),
    ],
};

/// The damping of the DLS inverse (`damping`).
pub static DAMPING_TYPE: EnumType = EnumType {
    name: "Damping",
    description: "How the damping factor lambda of the DLS inverse (3.21) is chosen",
    items: &[
        ("fixed", 1, "lambda = lambda_fixed at every sample"),
        ("optimal", 2, "Optimal damping (thesis Section 6.3, Theorem 6.1, in the working form of docs/design.md, Optimal damping): the joint velocity the inverse kinematics asks for is held within the game's worst case |l_wc| + Delta_d, lambda in [lambda_min_allowed, lambda_max_allowed]"),
    ],
};

/// How gamma is chosen (`gamma_rule`).
pub static GAMMA_RULE_TYPE: EnumType = EnumType {
    name: "GammaRule",
    description: "Choice of the H-infinity bound gamma",
    items: &[
        ("saddle", 1, "gamma_factor x max(gamma_min, sqrt(lambda_max(P))): a true min-max saddle (not in the thesis)"),
        ("thesis", 2, "gamma_factor x gamma_min (3.29): the max-min point, as the thesis writes it"),
    ],
};

/// The sampling semantics (`sampling`): when the torque output is computed.
pub static SAMPLING_TYPE: EnumType = EnumType {
    name: "Sampling",
    description: "When tau_opt is computed, from which inputs, and when it changes",
    items: &[
        ("direct_feedthrough", 1, "tau_opt at a communication point is computed from the inputs set at that point (for Gauss-Seidel masters that pass the plant's output to the controller, then the controller's to the plant)"),
        ("one_sample_delay", 2, "fmi2DoStep computes the torque of the next sample from the inputs present at its start; outputs change only in fmi2DoStep (any master: Jacobi or Gauss-Seidel)"),
    ],
};

/// Values of `mode`.
pub const MODE_EXCITATION: i32 = 0;
pub const MODE_CONTROL: i32 = 1;
pub const MODE_FALLBACK: i32 = 2;
pub const MODE_FAILED: i32 = 3;

/// Flags of `alarm`.
pub const ALARM_SATURATION: i32 = 1;
pub const ALARM_TRACKING: i32 = 2;
pub const ALARM_FMU_ERROR: i32 = 4;

const fn unit(u: &'static str) -> Option<&'static str> {
    if u.is_empty() {
        None
    } else {
        Some(u)
    }
}

const fn input(name: &'static str, block: Block, u: &'static str, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Real { start: Some(Cow::Borrowed(&[0.0])), min: None, max: None, unit: unit(u) },
        causality: C::Input,
        variability: V::Continuous,
        description: Cow::Borrowed(description),
    }
}

const fn out(name: &'static str, block: Block, u: &'static str, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Real { start: None, min: None, max: None, unit: unit(u) },
        causality: C::Output,
        variability: V::Discrete,
        description: Cow::Borrowed(description),
    }
}

const fn bool_out(name: &'static str, block: Block, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Boolean { start: None },
        causality: C::Output,
        variability: V::Discrete,
        description: Cow::Borrowed(description),
    }
}

/// A fixed Boolean parameter.
const fn bool_par(name: &'static str, block: Block, start: &'static [bool], description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Boolean { start: Some(Cow::Borrowed(start)) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed(description),
    }
}

const fn int_out(name: &'static str, block: Block, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Integer { start: None, min: None, max: None },
        causality: C::Output,
        variability: V::Discrete,
        description: Cow::Borrowed(description),
    }
}

/// A fixed Real parameter; `min` is inclusive (FMI semantics); strict bounds are checked by
/// the model with a message.
const fn par(
    name: &'static str,
    block: Block,
    start: &'static [f64],
    min: Option<f64>,
    u: &'static str,
    description: &'static str,
) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Real { start: Some(Cow::Borrowed(start)), min, max: None, unit: unit(u) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed(description),
    }
}

const fn int_par(
    name: &'static str,
    block: Block,
    start: &'static [i32],
    min: i32,
    max: Option<i32>,
    description: &'static str,
) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Integer { start: Some(Cow::Borrowed(start)), min: Some(min), max },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed(description),
    }
}

/// The Integer twin of an Enumeration parameter: 0 (the start) defers to the Enumeration,
/// 1..N chooses an item (masters such as libcosim do not set Enumerations).
const fn code_par(name: &'static str, block: Block, ty: &'static EnumType, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Integer { start: Some(Cow::Borrowed(&[0])), min: Some(0), max: Some(ty.items.len() as i32) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed(description),
    }
}

/// What a robot's FMU starts with where arms differ, and the names of its joints.
#[derive(Clone, Copy, Debug)]
pub struct RobotDefaults {
    /// Names for the descriptions of the per-joint variables (none: the 2R's texts).
    pub joint_names: &'static [&'static str],
    /// One value for every joint, or one per joint.
    pub excitation_amplitude: &'static [f64],
    pub tau_max: &'static [f64],
    pub hold_gain_scale: &'static [f64],
    pub hold_gains: &'static [f64; 2],
    pub settle_gains: &'static [f64; 2],
    pub window: &'static [i32; 1],
    /// [kq, kqd] of the posture term (unused when n = l).
    pub posture_gains: &'static [f64; 2],
    /// [gain, zero, pole] of the error weight on the position rows.
    pub w1_position: &'static [f64; 3],
    /// Whether the predictor is refreshed in control as well.
    pub refresh_in_control: &'static [bool; 1],
}

/// The defaults of the planar 2R arm (thesis Section 6.2).
pub const PLANAR2R_DEFAULTS: RobotDefaults = RobotDefaults {
    joint_names: &[],
    excitation_amplitude: &[8.0, 3.0],
    tau_max: &[200.0],
    hold_gain_scale: &[1.0],
    hold_gains: &[30.0, 10.0],
    // not stiffer than the hold: kd dt / M_22 must stay well below 2 at 10 ms on the lightest
    // arm of the tested family (docs/design.md, "Sudden changes")
    settle_gains: &[30.0, 10.0],
    window: &[200],
    posture_gains: &[crate::controller::DEFAULT_POSTURE.kq, crate::controller::DEFAULT_POSTURE.kqd],
    w1_position: &crate::weights::DEFAULT_W1_POSITION,
    refresh_in_control: &[true],
};

/// The variable declarations of a controller FMU of layout `l`: the one source of truth of
/// its interface; `kinematics` declares the parameters of the kinematics, if any
/// (`l.link_length`).
pub fn declarations(l: &Layout, d: &RobotDefaults, kinematics: Option<Declaration>) -> Vec<Declaration> {
    // a per-joint variable's description, naming the joints when the robot has names for them
    let named = |decl: Declaration| -> Declaration {
        if d.joint_names.is_empty() {
            decl
        } else {
            Declaration { description: Cow::Owned(format!("{}; joints: {}", decl.description, d.joint_names.join(", "))), ..decl }
        }
    };
    // l = 6: the tool's pose, its orientation a rotation vector
    let pose = l.dof == 6;
    let mut all = Vec::with_capacity(80);
    all.extend([
    if pose {
        input("r", l.r, "", "Reference pose [p_r; theta_r; v_r; w_r; a_r; alpha_r]: tool position, its orientation as a rotation vector (axis times angle), linear and angular velocity and acceleration, all in the base frame (m, rad, m/s, rad/s, m/s2, rad/s2)")
    } else {
        input("r", l.r, "", "Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)")
    },
    named(input("y", l.y, "", "Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2)")),
    named(input("tau_g", l.tau_g, "N.m", "Joint-torque sensor readings")),
    if pose {
        input("f", l.f, "", "Measured contact wrench [force (N); moment about the tool (N.m)] the environment exerts on the end-effector, base frame (a plant's contact force f goes to f[1..3]); the laws use f_e = -f")
    } else {
        input("f", l.f, "N", "Measured contact force: the force the environment exerts on the end-effector (the plant's f); the laws use f_e = -f")
    },
    named(out("tau_opt", l.tau_opt, "N.m", "Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed)")),
    out("lambda", l.lambda, "", "Damping factor of the DLS inverse kinematics at this sample: lambda_fixed, or the optimal damping's"),
    int_out("mode", l.mode, "0: excitation, 1: control, 2: the law failed at this sample and the joint hold holds the arm, 3: the FMU refused the last step or the initialization (fmi2Error, logged; tau_opt stays the torque published before) or failed (error state; tau_opt is 0)"),
    out("gamma", l.gamma, "", "H-infinity bound used at this sample (0 in excitation)"),
    out("gamma_min", l.gamma_min, "", "Smallest achievable gamma at this sample (3.29) (0 in excitation)"),
    int_out("rank", l.rank, "Numerical rank of the identification data (0 until the window is full)"),
    out("y_pred", l.y_pred, "", "One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one"),
    if pose {
        out("x", l.x, "", "Operational state [p; theta; v; w; a; alpha] of the arm computed from y, as r (m, rad, m/s, rad/s, m/s2, rad/s2)")
    } else {
        out("x", l.x, "", "Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)")
    },
    out("prediction_error", l.prediction_error, "", "Norm of the last y minus the prediction made for it (0 until a predictor exists)"),
    ]);
    all.extend(kinematics);
    all.extend([
    par("sample_time", l.sample_time, &[0.01], Some(0.0), "s", "Controller sample time; communication steps must be whole multiples of it"),
    int_par("horizon", l.horizon, &[10], 1, Some(MAX_HORIZON), "Prediction horizon i (block rows of the Hankel matrices)"),
    int_par("window", l.window, d.window, 1, Some(MAX_WINDOW), "Identification window j (columns of the Hankel matrices), j x sample_time seconds of data: a shorter window forgets a load change sooner (docs/results.md, The window length)"),
    par("excitation_time", l.excitation_time, &[11.0], Some(0.0), "s", "Length of the excitation phase (PRBS, then settling)"),
    named(par("excitation_amplitude", l.excitation_amplitude, d.excitation_amplitude, Some(0.0), "N.m", "PRBS amplitude per joint")),
    int_par("excitation_seed", l.excitation_seed, &[1], 0, None, "Seed of the PRBS"),
    par("excitation_hold", l.excitation_hold, &[0.05], Some(0.0), "s", "Time the PRBS holds each level (rounded to whole samples)"),
    par("settle_time", l.settle_time, &[3.0], Some(0.0), "s", "Final part of the excitation with the PRBS off and the stiffer settle gains, so that control starts at rest"),
    par("taper_time", l.taper_time, &[0.5], Some(0.0), "s", "Ramp of the PRBS amplitude down to zero, and of the hold gains up to the settle gains"),
    Declaration {
        name: "joint_hold",
        block: l.joint_hold,
        ty: Type::Boolean { start: Some(Cow::Borrowed(&[true])) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Add the joint-space hold kp (q0 - q) - kd qdot to the excitation (keeps the arm near q0)"),
    },
    par("hold_gains", l.hold_gains, d.hold_gains, Some(0.0), "", "[kp (N m/rad), kd (N m s/rad)] of the hold during the PRBS"),
    par("settle_gains", l.settle_gains, d.settle_gains, Some(0.0), "", "[kp (N m/rad), kd (N m s/rad)] of the hold while settling"),
    named(par("tau_max", l.tau_max, d.tau_max, Some(0.0), "N.m", "Actuator torque limits per joint")),
    Declaration {
        name: "law",
        block: l.law,
        ty: Type::Enumeration { ty: &LAW_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Control law after the excitation phase"),
    },
    par("gamma_factor", l.gamma_factor, &[1.1], Some(1.0), "", "gamma = gamma_factor x max(gamma_min, sqrt(lambda_max(P)))"),
    par("lambda_fixed", l.lambda_fixed, &[5.0], Some(0.0), "", "Damping factor lambda of the DLS inverse (3.21)"),
    if pose {
        par("d_max", l.d_max, &[0.05], Some(0.0), "", "Largest step of the clamped reference (3.12), (6.7): the norm of the pose error [p (m); theta (rad)]")
    } else {
        par("d_max", l.d_max, &[0.05], Some(0.0), "m", "Largest step of the clamped reference (3.12), (6.7)")
    },
    par("w1_position", l.w1_position, d.w1_position, Some(0.0), "", "Error weight W1 on the position rows: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)"),
    par("w1_velocity_gain", l.w1_velocity_gain, &[300.0], Some(0.0), "", "Error weight W1 on the velocity rows (constant)"),
    par("w1_acceleration_gain", l.w1_acceleration_gain, &[1.0], Some(0.0), "", "Error weight W1 on the acceleration rows (constant)"),
    par("w2", l.w2, &[1.0, 2.0 * PI, 40.0 * PI], Some(0.0), "", "Torque weight W2 per joint: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)"),
    Declaration {
        name: "predictor_method",
        block: l.predictor_method,
        ty: Type::Enumeration { ty: &PREDICTOR_METHOD_TYPE, start: Some(4) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Solver of the subspace predictor"),
    },
    int_par("predictor_period", l.predictor_period, &[1], 1, Some(MAX_PERIOD), "Samples between predictor refreshes"),
    int_par("min_rank", l.min_rank, &[0], 0, Some(5 * 2 * MAX_HORIZON), "Rank gate: a new predictor replaces the current one only if the data's numerical rank is at least this (0: 2 horizon n + 2 n)"),
    par("rank_tolerance", l.rank_tolerance, &[1e-7], Some(0.0), "", "Numerical rank: singular values of the row-scaled data above rank_tolerance x the largest count"),
    int_par("gram_rebuild_period", l.gram_rebuild_period, &[1000], 0, Some(MAX_PERIOD), "Rebuild the Gram matrix from scratch every this many samples (0: never), bounding the drift of its update"),
    out("tracking_error", l.tracking_error, "m", "Distance |x_r - x| between the reference position and the end-effector position computed from y"),
    int_out("alarm", l.alarm, "Alarm flags: +1 torque saturated longer than alarm_saturation_time, +2 tracking_error above alarm_error (both in control), +4 the FMU refused the last step or the initialization, or failed (0: none)"),
    Declaration {
        name: "n1_form",
        block: l.n1_form,
        ty: Type::Enumeration { ty: &N1_FORM_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Forward kinematics matrix N1 of the law"),
    },
    Declaration {
        name: "reference_preview",
        block: l.reference_preview,
        ty: Type::Enumeration { ty: &REFERENCE_PREVIEW_TYPE, start: Some(3) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Known reference over the horizon in the law's cost"),
    },
    Declaration {
        name: "gamma_rule",
        block: l.gamma_rule,
        ty: Type::Enumeration { ty: &GAMMA_RULE_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Choice of gamma for the H-infinity law"),
    },
    par("alarm_saturation_time", l.alarm_saturation_time, &[0.5], Some(0.0), "s", "Raise alarm +1 when the torque has been saturated for longer than this"),
    par("alarm_error", l.alarm_error, &[0.3], Some(0.0), "m", "Raise alarm +2 when tracking_error exceeds this"),
    Declaration {
        name: "w1_sample_time_scaling",
        block: l.w1_sample_time_scaling,
        ty: Type::Boolean { start: Some(Cow::Borrowed(&[true])) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Multiply the gains of w1_position and w1_velocity_gain by 0.01 s / sample_time (the weights are designed for 10 ms; measured to track at 10 ms and 1 ms)"),
    },
    par("w3", l.w3, &[0.1, 2.0 * PI, 2.0 * PI], Some(0.0), "", "Robust law: torque weight W3 per joint, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole) (zero = pole: a constant)"),
    par("w4_gains", l.w4_gains, &[1e-5, 1e-3, 0.1], Some(0.0), "", "Robust law: uncertainty weight W4 on the q, qdot, qddot rows of y (constants; rad, rad/s, rad/s2 per unit of s)"),
    par("f_desired", l.f_desired, &[0.0], None, "N", "Hybrid law: the force f_d the end-effector should exert on the environment (4.1)"),
    par("force_scale", l.force_scale, &[1.0], Some(0.0), "", "alpha of Theorem 4.3 / Corollary 4.2: scale of the measured force (hybrid, impedance); > 0"),
    par("reference_scale", l.reference_scale, &[1.0], Some(0.0), "", "beta of Corollary 4.1: scale of the reference before the law sees it; > 0"),
    Declaration {
        name: "bias_removal",
        block: l.bias_removal,
        ty: Type::Boolean { start: Some(Cow::Borrowed(&[false])) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Joint-torque feedback (Proposition 5.1) on top of hinf or h2: W2 fed tau_g (5.7), tau_g - tau known in the torque weight; implied by law = bias_removal; refused with impedance, robust and hybrid"),
    },
    out("reference_offset", l.reference_offset, "m", "What the force loop of the hybrid and impedance laws adds to the reference position the law tracks (0 otherwise)"),
    Declaration {
        name: "force_loop",
        block: l.force_loop,
        ty: Type::Boolean { start: Some(Cow::Borrowed(&[true])) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("Hybrid and impedance: move the reference by the measured force (hybrid: the force settles at f_desired; impedance: the arm yields with impedance_stiffness); false: the thesis' laws as written, which are position control"),
    },
    par("admittance_damping", l.admittance_damping, &[500.0], Some(0.0), "N.s/m", "B of the force loop: the reference moves at (force error) / B; keep wall stiffness x sample_time / B below 1; > 0"),
    par("impedance_stiffness", l.impedance_stiffness, &[300.0], Some(0.0), "N/m", "K of the impedance force loop: the end-effector's apparent stiffness against the environment"),
    par("dither", l.dither, &[0.0], Some(0.0), "", "Persistent excitation in control: the PRBS continues at this fraction of excitation_amplitude, added to the law's torque (0: off)"),
    Declaration {
        name: "sampling",
        block: l.sampling,
        ty: Type::Enumeration { ty: &SAMPLING_TYPE, start: Some(2) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: Cow::Borrowed("When tau_opt is computed (docs/sampling.md): one_sample_delay for any master, direct_feedthrough for Gauss-Seidel masters"),
    },
    out("tau_recorded", l.tau_recorded, "N.m", "The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)"),
    code_par("law_code", l.law_code, &LAW_TYPE, "law as an Integer, for masters that do not set Enumerations (libcosim): 0 = as law says; otherwise hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6, parallel=7 (when law is also set away from its default, the two must agree)"),
    code_par("predictor_method_code", l.predictor_method_code, &PREDICTOR_METHOD_TYPE, "predictor_method as an Integer, for masters that do not set Enumerations (libcosim): 0 = as predictor_method says; otherwise pseudo_inverse=1, qr_svd=2, cholesky_svd=3, rank_deficient_cholesky=4 (when predictor_method is also set away from its default, the two must agree)"),
    code_par("n1_form_code", l.n1_form_code, &N1_FORM_TYPE, "n1_form as an Integer, for masters that do not set Enumerations (libcosim): 0 = as n1_form says; otherwise affine=1, thesis=2 (when n1_form is also set away from its default, the two must agree)"),
    code_par("reference_preview_code", l.reference_preview_code, &REFERENCE_PREVIEW_TYPE, "reference_preview as an Integer, for masters that do not set Enumerations (libcosim): 0 = as reference_preview says; otherwise none=1, hold=2, extrapolate=3, lead=4 (when reference_preview is also set away from its default, the two must agree)"),
    code_par("gamma_rule_code", l.gamma_rule_code, &GAMMA_RULE_TYPE, "gamma_rule as an Integer, for masters that do not set Enumerations (libcosim): 0 = as gamma_rule says; otherwise saddle=1, thesis=2 (when gamma_rule is also set away from its default, the two must agree)"),
    code_par("sampling_code", l.sampling_code, &SAMPLING_TYPE, "sampling as an Integer, for masters that do not set Enumerations (libcosim): 0 = as sampling says; otherwise direct_feedthrough=1, one_sample_delay=2 (when sampling is also set away from its default, the two must agree)"),
        named(par("hold_gain_scale", l.hold_gain_scale, d.hold_gain_scale, Some(0.0), "", "Per-joint factor of hold_gains and settle_gains: a light wrist joint needs a hold in proportion to its inertia (the diagonal of M(q0), say); > 0")),
        Declaration {
            name: "refresh_in_control",
            block: l.refresh_in_control,
            ty: Type::Boolean { start: Some(Cow::Borrowed(d.refresh_in_control)) },
            causality: C::Parameter,
            variability: V::Fixed,
            description: Cow::Borrowed("Refresh the predictor in control as well, every predictor_period samples (false: the predictor of the excitation's PRBS data is kept: the data of calm tracking are poorer, docs/robots.md)"),
        },
        par("posture_gains", l.posture_gains, d.posture_gains, Some(0.0), "", "Posture term of a redundant arm (n > l, hinf and h2): [kq, kqd] of z3 = Kn (y_ref - yhat), the weights of the null-space motion's q and qdot against the excitation's q0 (docs/design.md, Redundancy); unused when n = l"),
        Declaration {
            name: "damping",
            block: l.damping,
            ty: Type::Enumeration { ty: &DAMPING_TYPE, start: Some(1) },
            causality: C::Parameter,
            variability: V::Fixed,
            description: Cow::Borrowed("Damping of the DLS inverse: fixed (lambda_fixed) or optimal (Theorem 6.1)"),
        },
        code_par("damping_code", l.damping_code, &DAMPING_TYPE, "damping as an Integer, for masters that do not set Enumerations (libcosim): 0 = as damping says; otherwise fixed=1, optimal=2 (when damping is also set away from its default, the two must agree)"),
        par("delta_d", l.delta_d, &[DEFAULT_DELTA_D], Some(0.0), "rad/s", "Delta_d of (6.12), optimal damping: the joint speed per joint the inverse kinematics may ask for beyond the worst case l_wc; > 0"),
        par("damping_w3_gain", l.damping_w3_gain, &[DEFAULT_DAMPING_W3_GAIN], Some(0.0), "", "W3 of Theorem 6.1 (constant, every joint): the weight of the joint-velocity output z3 = H3 (l - qdot)"),
        par("lambda_min_allowed", l.lambda_min_allowed, &[DEFAULT_LAMBDA_RANGE[0]], Some(0.0), "", "Smallest lambda optimal damping may choose (> 0); lambda_fixed is the first sample's, clamped to the range"),
        par("lambda_max_allowed", l.lambda_max_allowed, &[DEFAULT_LAMBDA_RANGE[1]], Some(0.0), "", "Largest lambda optimal damping may choose (>= lambda_min_allowed)"),
        par("change_threshold", l.change_threshold, &[DEFAULT_CHANGE.threshold], Some(0.0), "", "A change of the arm (a payload, a contact) is detected when prediction_error exceeds this multiple of its running RMS; the predictor is then held until the window holds only later samples (docs/design.md, Sudden changes); 0: never (with change_after_calm false as well, the predictor is refreshed as the thesis has it)"),
        par("change_memory", l.change_memory, &[DEFAULT_CHANGE.memory], Some(0.0), "s", "Time constant of the running RMS of prediction_error that change_threshold compares with; > 0"),
        par("change_dither", l.change_dither, &[DEFAULT_CHANGE.dither], Some(0.0), "", "Dither while a detected change holds the predictor, a fraction of excitation_amplitude as dither (the larger of the two applies)"),
        par("change_gamma_factor", l.change_gamma_factor, &[DEFAULT_CHANGE.gamma_factor], Some(1.0), "", "gamma_factor while a detected change holds the predictor (the larger of the two applies): the held predictor is stale, its law needs the margin"),
        par("torque_rate_limit", l.torque_rate_limit, &[0.0], Some(0.0), "N.m/s", "In control the torque of each joint changes by at most this per second (0: no limit); logged when it starts to act (docs/design.md, Sudden changes)"),
        par("change_contact_force", l.change_contact_force, &[DEFAULT_CHANGE.contact_force], Some(0.0), "N", "A measured force f above this (any coordinate) is a contact, and change_threshold detects nothing in contact (the interaction laws and the refreshed predictor take it)"),
        par("ridge", l.ridge, &[0.0], Some(0.0), "", "Ridge term of the predictor's least squares (not in the thesis): ridge x window added to the diagonal of the row-scaled Gram matrix, rank_deficient_cholesky only; every window then has full rank, so use it with refresh_in_control = false (docs/design.md, A ridge on the predictor)"),
        bool_par("change_at_contact", l.change_at_contact, &[false], "The start of a contact (a measured force above change_contact_force after a control sample without one) is a change: the excitation's predictor is reinstated and held as after change_threshold (docs/results.md, Sudden changes on a family of arms: it holds two more arms at 10 ms and costs a third at 1 ms)"),
        bool_par("change_after_calm", l.change_after_calm, &[DEFAULT_CHANGE.after_calm], "In control, after the rank gate rejected every window for a whole window (calm tracking), a window it would accept is a change: that predictor is discarded and the current one held as after change_threshold (docs/design.md, Sudden changes)"),
        bool_par("differenced_velocity", l.differenced_velocity, &[false], "Take qdot as the backward difference of q over the sample, (q_k - q_k-1) / sample_time, for an arm whose drives report q only; the y input's qdot is ignored (docs/design.md, Measured and differenced y)"),
        bool_par("differenced_acceleration", l.differenced_acceleration, &[false], "Take qddot as the backward difference of qdot (the measured one, or the differenced one with differenced_velocity), for an arm that does not measure qddot; the y input's qddot is ignored"),
        bool_par("report_gamma_min", l.report_gamma_min, &[true], "Compute gamma_min (3.29) at every sample and output it. false: only where it sets gamma (gamma_rule = thesis), and gamma_min outputs 0; the torque is the same (under the saddle rule gamma is gamma_factor x sqrt(lambda_max(P))), a sample of the hinf, h2 and parallel laws saves its Schur-complement Lanczos run and a Cholesky factor (docs/parallel.md, Per-sample cost)"),
        bool_par("lanczos_warm_start", l.lanczos_warm_start, &[false], "The Lanczos runs of the gamma bounds of the hinf, h2 and parallel laws start from the previous sample's Ritz vectors (part of the FMU state) instead of a fixed vector: fewer steps (13 and 10 instead of 21 and 17 on the 3-RPR at horizon 20), the same bounds to about 1e-14 but not the same bits (docs/parallel.md, Per-sample cost)"),
        int_par("difference_span", l.difference_span, &[1], 1, Some(crate::measurement::MAX_SPAN as i32), "Samples m the differences of differenced_velocity and differenced_acceleration span: qdot_k = (q_k - q_k-m) / (m sample_time), qddot likewise; the encoder's noise falls by m in qdot and m^2 in qddot, at a lag of m/2 and m samples (at 1 ms, 10 gives the noise of 10 ms) (docs/results.md, Sensor noise)"),
        bool_out("change_detected", l.change_detected, "A change was detected within the last window: the predictor is held, not refreshed (change_threshold)"),
        out("predictor_age", l.predictor_age, "s", "Time since the current predictor passed the rank gate (0 before the first)"),
    ]);
    if l.passive > 0 {
        all.extend([
            input("tau_p", l.tau_p, "N.m", "Torques of the passive joints (5.36), as torque sensors in them measure them, positive along the passive joints (the plant's tau_p); law = parallel projects them onto the actuators by -B_a^T (B_p^-1)^T (5.37)"),
            Declaration {
                name: "passive_compensation",
                block: l.passive_compensation,
                ty: Type::Boolean { start: Some(Cow::Borrowed(&[true])) },
                causality: C::Parameter,
                variability: V::Fixed,
                description: Cow::Borrowed("law = parallel: the predictor learns from the actuator force plus M4 tau_p, and the actuators get the law's force minus M4 tau_p (docs/parallel.md); false: Proposition 5.2 as written, M4 tau_p known in the torque weight only"),
            },
        ]);
    }
    all
}
