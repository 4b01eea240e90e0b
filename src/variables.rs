//! The variables of `MfoscPlanar2R`: the one source of truth from which the model
//! description, the value store and the argument checks are derived.

use mfosc_fmi2::variables::{Block, Causality as C, Declaration, EnumType, Type, Variability as V};
use std::f64::consts::PI;

// Inputs
pub const R: Block = Block::array(0, 6);
pub const Y: Block = Block::array(6, 6);
pub const TAU_G: Block = Block::array(12, 2);
pub const F: Block = Block::array(14, 2);
// Outputs
pub const TAU_OPT: Block = Block::array(16, 2);
pub const LAMBDA: Block = Block::scalar(18);
pub const MODE: Block = Block::scalar(19);
pub const GAMMA: Block = Block::scalar(20);
pub const GAMMA_MIN: Block = Block::scalar(21);
pub const RANK: Block = Block::scalar(22);
pub const Y_PRED: Block = Block::array(23, 6);
pub const X: Block = Block::array(29, 6);
pub const PREDICTION_ERROR: Block = Block::scalar(35);
// Parameters
pub const LINK_LENGTH: Block = Block::array(36, 2);
pub const SAMPLE_TIME: Block = Block::scalar(38);
pub const HORIZON: Block = Block::scalar(39);
pub const WINDOW: Block = Block::scalar(40);
pub const EXCITATION_TIME: Block = Block::scalar(41);
pub const EXCITATION_AMPLITUDE: Block = Block::array(42, 2);
pub const EXCITATION_SEED: Block = Block::scalar(44);
pub const EXCITATION_HOLD: Block = Block::scalar(45);
pub const SETTLE_TIME: Block = Block::scalar(46);
pub const TAPER_TIME: Block = Block::scalar(47);
pub const JOINT_HOLD: Block = Block::scalar(48);
pub const HOLD_GAINS: Block = Block::array(49, 2);
pub const SETTLE_GAINS: Block = Block::array(51, 2);
pub const TAU_MAX: Block = Block::array(53, 2);
pub const LAW: Block = Block::scalar(55);
pub const GAMMA_FACTOR: Block = Block::scalar(56);
pub const LAMBDA_FIXED: Block = Block::scalar(57);
pub const D_MAX: Block = Block::scalar(58);
pub const W1_POSITION: Block = Block::array(59, 3);
pub const W1_VELOCITY_GAIN: Block = Block::scalar(62);
pub const W1_ACCELERATION_GAIN: Block = Block::scalar(63);
pub const W2: Block = Block::array(64, 3);
pub const PREDICTOR_METHOD: Block = Block::scalar(67);
pub const PREDICTOR_PERIOD: Block = Block::scalar(68);
pub const MIN_RANK: Block = Block::scalar(69);
pub const RANK_TOLERANCE: Block = Block::scalar(70);
pub const GRAM_REBUILD_PERIOD: Block = Block::scalar(71);
// Control (thesis chapters 3 and 6; docs/design.md, "Control")
pub const TRACKING_ERROR: Block = Block::scalar(72);
pub const ALARM: Block = Block::scalar(73);
pub const N1_FORM: Block = Block::scalar(74);
pub const REFERENCE_PREVIEW: Block = Block::scalar(75);
pub const GAMMA_RULE: Block = Block::scalar(76);
pub const ALARM_SATURATION_TIME: Block = Block::scalar(77);
pub const ALARM_ERROR: Block = Block::scalar(78);
pub const W1_SAMPLE_TIME_SCALING: Block = Block::scalar(79);
pub const DITHER: Block = Block::scalar(80);
pub const W3: Block = Block::array(81, 3);
pub const W4_GAINS: Block = Block::array(84, 3);
pub const F_DESIRED: Block = Block::array(87, 2);
pub const FORCE_SCALE: Block = Block::scalar(89);
pub const REFERENCE_SCALE: Block = Block::scalar(90);
pub const BIAS_REMOVAL: Block = Block::scalar(91);
// The force loop of the interaction laws (src/interaction.rs)
pub const REFERENCE_OFFSET: Block = Block::array(92, 2);
pub const FORCE_LOOP: Block = Block::scalar(94);
pub const ADMITTANCE_DAMPING: Block = Block::scalar(95);
pub const IMPEDANCE_STIFFNESS: Block = Block::scalar(96);
// Sampling semantics and what the controller recorded as applied
pub const SAMPLING: Block = Block::scalar(97);
pub const TAU_RECORDED: Block = Block::array(98, 2);
// Integer twins of the Enumeration parameters, for masters without Enumeration support
pub const LAW_CODE: Block = Block::scalar(100);
pub const PREDICTOR_METHOD_CODE: Block = Block::scalar(101);
pub const N1_FORM_CODE: Block = Block::scalar(102);
pub const REFERENCE_PREVIEW_CODE: Block = Block::scalar(103);
pub const GAMMA_RULE_CODE: Block = Block::scalar(104);
pub const SAMPLING_CODE: Block = Block::scalar(105);

/// Each Enumeration parameter with its Integer twin (0: as the Enumeration says).
pub const ENUM_TWINS: &[(Block, Block, &EnumType)] = &[
    (LAW, LAW_CODE, &LAW_TYPE),
    (PREDICTOR_METHOD, PREDICTOR_METHOD_CODE, &PREDICTOR_METHOD_TYPE),
    (N1_FORM, N1_FORM_CODE, &N1_FORM_TYPE),
    (REFERENCE_PREVIEW, REFERENCE_PREVIEW_CODE, &REFERENCE_PREVIEW_TYPE),
    (GAMMA_RULE, GAMMA_RULE_CODE, &GAMMA_RULE_TYPE),
    (SAMPLING, SAMPLING_CODE, &SAMPLING_TYPE),
];

/// Largest `horizon`: the thesis' largest (Table 2.1, i = 100); the Gram matrix of the data is
/// then (8 n i)^2 doubles (20 MB at n = 2) and a refresh costs seconds.
pub const MAX_HORIZON: i32 = 100;
/// Largest `window`: 1e5 samples (1000 s at 10 ms); the explicit-data solvers hold
/// 8 n i x j doubles.
pub const MAX_WINDOW: i32 = crate::identification::MAX_WINDOW as i32;
/// Largest `predictor_period` and `gram_rebuild_period` (samples): beyond 1e7 (28 h at 10 ms)
/// they mean "never".
pub const MAX_PERIOD: i32 = 10_000_000;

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
        ty: Type::Real { start: Some(&[0.0]), min: None, max: None, unit: unit(u) },
        causality: C::Input,
        variability: V::Continuous,
        description,
    }
}

const fn out(name: &'static str, block: Block, u: &'static str, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Real { start: None, min: None, max: None, unit: unit(u) },
        causality: C::Output,
        variability: V::Discrete,
        description,
    }
}

const fn int_out(name: &'static str, block: Block, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Integer { start: None, min: None, max: None },
        causality: C::Output,
        variability: V::Discrete,
        description,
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
        ty: Type::Real { start: Some(start), min, max: None, unit: unit(u) },
        causality: C::Parameter,
        variability: V::Fixed,
        description,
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
        ty: Type::Integer { start: Some(start), min: Some(min), max },
        causality: C::Parameter,
        variability: V::Fixed,
        description,
    }
}

/// The Integer twin of an Enumeration parameter: 0 (the start) defers to the Enumeration,
/// 1..N chooses an item (masters such as libcosim do not set Enumerations).
const fn code_par(name: &'static str, block: Block, ty: &'static EnumType, description: &'static str) -> Declaration {
    Declaration {
        name,
        block,
        ty: Type::Integer { start: Some(&[0]), min: Some(0), max: Some(ty.items.len() as i32) },
        causality: C::Parameter,
        variability: V::Fixed,
        description,
    }
}

pub const DECLARATIONS: &[Declaration] = &[
    input("r", R, "", "Reference in operational space [x_r; xdot_r; xddot_r] (m, m/s, m/s2)"),
    input("y", Y, "", "Measured [q; qdot; qddot] of the arm (rad, rad/s, rad/s2)"),
    input("tau_g", TAU_G, "N.m", "Joint-torque sensor readings"),
    input("f", F, "N", "Measured contact force: the force the environment exerts on the end-effector (the plant's f); the laws use f_e = -f"),
    out("tau_opt", TAU_OPT, "N.m", "Torque command to hold until the next communication point, saturated at tau_max (sampling: when it is computed)"),
    out("lambda", LAMBDA, "", "Damping factor of the DLS inverse kinematics (lambda_fixed until optimal damping exists)"),
    int_out("mode", MODE, "0: excitation, 1: control, 2: the law failed at this sample and the joint hold holds the arm, 3: the FMU refused the last step or the initialization (fmi2Error, logged; tau_opt stays the torque published before) or failed (error state; tau_opt is 0)"),
    out("gamma", GAMMA, "", "H-infinity bound used at this sample (0 in excitation)"),
    out("gamma_min", GAMMA_MIN, "", "Smallest achievable gamma at this sample (3.29) (0 in excitation)"),
    int_out("rank", RANK, "Numerical rank of the identification data (0 until the window is full)"),
    out("y_pred", Y_PRED, "", "One-step-ahead prediction of y (eq 2.14), 0 until a predictor exists: with one_sample_delay of y at this communication point (the y the published tau_opt was computed for), with direct_feedthrough of y at the next one"),
    out("x", X, "", "Operational state [x; xdot; xddot] of the arm computed from y (m, m/s, m/s2)"),
    out("prediction_error", PREDICTION_ERROR, "", "Norm of the last y minus the prediction made for it (0 until a predictor exists)"),
    par("link_length", LINK_LENGTH, &[1.0], Some(0.0), "m", "Link lengths of the planar 2R kinematics (6.8)"),
    par("sample_time", SAMPLE_TIME, &[0.01], Some(0.0), "s", "Controller sample time; communication steps must be whole multiples of it"),
    int_par("horizon", HORIZON, &[10], 1, Some(MAX_HORIZON), "Prediction horizon i (block rows of the Hankel matrices)"),
    int_par("window", WINDOW, &[200], 1, Some(MAX_WINDOW), "Identification window j (columns of the Hankel matrices); 2 s at the default sample time: a shorter window forgets a load change sooner (docs/results.md, The window length)"),
    par("excitation_time", EXCITATION_TIME, &[11.0], Some(0.0), "s", "Length of the excitation phase (PRBS, then settling)"),
    par("excitation_amplitude", EXCITATION_AMPLITUDE, &[8.0, 3.0], Some(0.0), "N.m", "PRBS amplitude per joint"),
    int_par("excitation_seed", EXCITATION_SEED, &[1], 0, None, "Seed of the PRBS"),
    par("excitation_hold", EXCITATION_HOLD, &[0.05], Some(0.0), "s", "Time the PRBS holds each level (rounded to whole samples)"),
    par("settle_time", SETTLE_TIME, &[3.0], Some(0.0), "s", "Final part of the excitation with the PRBS off and the stiffer settle gains, so that control starts at rest"),
    par("taper_time", TAPER_TIME, &[0.5], Some(0.0), "s", "Ramp of the PRBS amplitude down to zero, and of the hold gains up to the settle gains"),
    Declaration {
        name: "joint_hold",
        block: JOINT_HOLD,
        ty: Type::Boolean { start: Some(&[true]) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Add the joint-space hold kp (q0 - q) - kd qdot to the excitation (keeps the arm near q0)",
    },
    par("hold_gains", HOLD_GAINS, &[30.0, 10.0], Some(0.0), "", "[kp (N m/rad), kd (N m s/rad)] of the hold during the PRBS"),
    par("settle_gains", SETTLE_GAINS, &[100.0, 40.0], Some(0.0), "", "[kp (N m/rad), kd (N m s/rad)] of the hold while settling"),
    par("tau_max", TAU_MAX, &[200.0], Some(0.0), "N.m", "Actuator torque limits per joint"),
    Declaration {
        name: "law",
        block: LAW,
        ty: Type::Enumeration { ty: &LAW_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Control law after the excitation phase",
    },
    par("gamma_factor", GAMMA_FACTOR, &[1.1], Some(1.0), "", "gamma = gamma_factor x max(gamma_min, sqrt(lambda_max(P)))"),
    par("lambda_fixed", LAMBDA_FIXED, &[5.0], Some(0.0), "", "Damping factor lambda of the DLS inverse (3.21)"),
    par("d_max", D_MAX, &[0.05], Some(0.0), "m", "Largest step of the clamped reference (3.12), (6.7)"),
    par("w1_position", W1_POSITION, &[1e4, 4.0 * PI, 0.5], Some(0.0), "", "Error weight W1 on the position rows: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)"),
    par("w1_velocity_gain", W1_VELOCITY_GAIN, &[300.0], Some(0.0), "", "Error weight W1 on the velocity rows (constant)"),
    par("w1_acceleration_gain", W1_ACCELERATION_GAIN, &[1.0], Some(0.0), "", "Error weight W1 on the acceleration rows (constant)"),
    par("w2", W2, &[1.0, 2.0 * PI, 40.0 * PI], Some(0.0), "", "Torque weight W2 per joint: [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole)"),
    Declaration {
        name: "predictor_method",
        block: PREDICTOR_METHOD,
        ty: Type::Enumeration { ty: &PREDICTOR_METHOD_TYPE, start: Some(4) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Solver of the subspace predictor",
    },
    int_par("predictor_period", PREDICTOR_PERIOD, &[1], 1, Some(MAX_PERIOD), "Samples between predictor refreshes"),
    int_par("min_rank", MIN_RANK, &[0], 0, Some(5 * 2 * MAX_HORIZON), "Rank gate: a new predictor replaces the current one only if the data's numerical rank is at least this (0: 2 horizon n + 2 n)"),
    par("rank_tolerance", RANK_TOLERANCE, &[1e-7], Some(0.0), "", "Numerical rank: singular values of the row-scaled data above rank_tolerance x the largest count"),
    int_par("gram_rebuild_period", GRAM_REBUILD_PERIOD, &[1000], 0, Some(MAX_PERIOD), "Rebuild the Gram matrix from scratch every this many samples (0: never), bounding the drift of its update"),
    out("tracking_error", TRACKING_ERROR, "m", "Distance |x_r - x| between the reference position and the end-effector position computed from y"),
    int_out("alarm", ALARM, "Alarm flags: +1 torque saturated longer than alarm_saturation_time, +2 tracking_error above alarm_error (both in control), +4 the FMU refused the last step or the initialization, or failed (0: none)"),
    Declaration {
        name: "n1_form",
        block: N1_FORM,
        ty: Type::Enumeration { ty: &N1_FORM_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Forward kinematics matrix N1 of the law",
    },
    Declaration {
        name: "reference_preview",
        block: REFERENCE_PREVIEW,
        ty: Type::Enumeration { ty: &REFERENCE_PREVIEW_TYPE, start: Some(3) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Known reference over the horizon in the law's cost",
    },
    Declaration {
        name: "gamma_rule",
        block: GAMMA_RULE,
        ty: Type::Enumeration { ty: &GAMMA_RULE_TYPE, start: Some(1) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Choice of gamma for the H-infinity law",
    },
    par("alarm_saturation_time", ALARM_SATURATION_TIME, &[0.5], Some(0.0), "s", "Raise alarm +1 when the torque has been saturated for longer than this"),
    par("alarm_error", ALARM_ERROR, &[0.3], Some(0.0), "m", "Raise alarm +2 when tracking_error exceeds this"),
    Declaration {
        name: "w1_sample_time_scaling",
        block: W1_SAMPLE_TIME_SCALING,
        ty: Type::Boolean { start: Some(&[true]) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Multiply the gains of w1_position and w1_velocity_gain by 0.01 s / sample_time (the weights are designed for 10 ms; measured to track at 10 ms and 1 ms)",
    },
    par("w3", W3, &[0.1, 2.0 * PI, 2.0 * PI], Some(0.0), "", "Robust law: torque weight W3 per joint, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole) (zero = pole: a constant)"),
    par("w4_gains", W4_GAINS, &[1e-5, 1e-3, 0.1], Some(0.0), "", "Robust law: uncertainty weight W4 on the q, qdot, qddot rows of y (constants; rad, rad/s, rad/s2 per unit of s)"),
    par("f_desired", F_DESIRED, &[0.0], None, "N", "Hybrid law: the force f_d the end-effector should exert on the environment (4.1)"),
    par("force_scale", FORCE_SCALE, &[1.0], Some(0.0), "", "alpha of Theorem 4.3 / Corollary 4.2: scale of the measured force (hybrid, impedance); > 0"),
    par("reference_scale", REFERENCE_SCALE, &[1.0], Some(0.0), "", "beta of Corollary 4.1: scale of the reference before the law sees it; > 0"),
    Declaration {
        name: "bias_removal",
        block: BIAS_REMOVAL,
        ty: Type::Boolean { start: Some(&[false]) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Joint-torque feedback (Proposition 5.1) on top of hinf or h2: W2 fed tau_g (5.7), tau_g - tau known in the torque weight; implied by law = bias_removal; refused with impedance, robust and hybrid",
    },
    out("reference_offset", REFERENCE_OFFSET, "m", "What the force loop of the hybrid and impedance laws adds to the reference position the law tracks (0 otherwise)"),
    Declaration {
        name: "force_loop",
        block: FORCE_LOOP,
        ty: Type::Boolean { start: Some(&[true]) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "Hybrid and impedance: move the reference by the measured force (hybrid: the force settles at f_desired; impedance: the arm yields with impedance_stiffness); false: the thesis' laws as written, which are position control",
    },
    par("admittance_damping", ADMITTANCE_DAMPING, &[500.0], Some(0.0), "N.s/m", "B of the force loop: the reference moves at (force error) / B; keep wall stiffness x sample_time / B below 1; > 0"),
    par("impedance_stiffness", IMPEDANCE_STIFFNESS, &[300.0], Some(0.0), "N/m", "K of the impedance force loop: the end-effector's apparent stiffness against the environment"),
    par("dither", DITHER, &[0.0], Some(0.0), "", "Persistent excitation in control: the PRBS continues at this fraction of excitation_amplitude, added to the law's torque (0: off)"),
    Declaration {
        name: "sampling",
        block: SAMPLING,
        ty: Type::Enumeration { ty: &SAMPLING_TYPE, start: Some(2) },
        causality: C::Parameter,
        variability: V::Fixed,
        description: "When tau_opt is computed (docs/sampling.md): one_sample_delay for any master, direct_feedthrough for Gauss-Seidel masters",
    },
    out("tau_recorded", TAU_RECORDED, "N.m", "The torque the controller recorded as applied over the last communication step (what its identification data pair with the y that follows)"),
    code_par("law_code", LAW_CODE, &LAW_TYPE, "law as an Integer, for masters that do not set Enumerations (libcosim): 0 = as law says; otherwise hinf=1, h2=2, robust=3, hybrid=4, impedance=5, bias_removal=6 (when law is also set away from its default, the two must agree)"),
    code_par("predictor_method_code", PREDICTOR_METHOD_CODE, &PREDICTOR_METHOD_TYPE, "predictor_method as an Integer, for masters that do not set Enumerations (libcosim): 0 = as predictor_method says; otherwise pseudo_inverse=1, qr_svd=2, cholesky_svd=3, rank_deficient_cholesky=4 (when predictor_method is also set away from its default, the two must agree)"),
    code_par("n1_form_code", N1_FORM_CODE, &N1_FORM_TYPE, "n1_form as an Integer, for masters that do not set Enumerations (libcosim): 0 = as n1_form says; otherwise affine=1, thesis=2 (when n1_form is also set away from its default, the two must agree)"),
    code_par("reference_preview_code", REFERENCE_PREVIEW_CODE, &REFERENCE_PREVIEW_TYPE, "reference_preview as an Integer, for masters that do not set Enumerations (libcosim): 0 = as reference_preview says; otherwise none=1, hold=2, extrapolate=3, lead=4 (when reference_preview is also set away from its default, the two must agree)"),
    code_par("gamma_rule_code", GAMMA_RULE_CODE, &GAMMA_RULE_TYPE, "gamma_rule as an Integer, for masters that do not set Enumerations (libcosim): 0 = as gamma_rule says; otherwise saddle=1, thesis=2 (when gamma_rule is also set away from its default, the two must agree)"),
    code_par("sampling_code", SAMPLING_CODE, &SAMPLING_TYPE, "sampling as an Integer, for masters that do not set Enumerations (libcosim): 0 = as sampling says; otherwise direct_feedthrough=1, one_sample_delay=2 (when sampling is also set away from its default, the two must agree)"),
];
