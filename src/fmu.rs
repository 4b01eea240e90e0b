//! The controller FMUs as FMI models ([`Mfosc`], for any [`FmuRobot`]: `MfoscPlanar2R`, and
//! the arms `fmu-build --urdf` builds): the parameters configure a [`Controller`], the inputs
//! feed its samples, the outputs publish them.
//!
//! Sampling (`sampling`, docs/sampling.md): with `one_sample_delay` (the default) fmi2DoStep
//! from t_k commits the torque published at t_k and publishes the one for t_k+1, computed from
//! the inputs at t_k; the outputs change only in fmi2DoStep, so every master applies the same
//! torques. With `direct_feedthrough` the torque at a communication point is computed from the
//! inputs set at that point, on demand, and fmi2DoStep commits the torque the master read
//! first since the last step (computed for the inputs set then if it read none): right for a
//! Gauss-Seidel master that sets y and then reads, and for a Jacobi master that reads right
//! after the step, wrong for a master that reads outputs before it sets the inputs and then
//! reads the torque again (docs/sampling.md). The torque recorded as applied
//! (`tau_recorded`) is the committed one. A
//! communication step of m sample times runs m samples on inputs held over the internal ones:
//! a closed loop uses a communication step equal to `sample_time`.

use crate::change::{ChangeConfig, ChangeKind};
use crate::controller::{
    require, ConfigError, Controller, ControllerConfig, DampingMode, Event, Inputs, Law, SampleOutput, Sampling,
};
use crate::excitation::ExcitationConfig;
use crate::identification::{IdentificationConfig, PredictorMethod, RefreshOutcome};
use crate::kinematics::{N1Form, Planar2R, Robot};
use crate::measurement::Differencing;
use crate::synthesis::problem::{BoundsSetup, GammaRule, PostureGains, ReferencePreview};
use crate::variables::*;
use crate::weights::{ChannelWeight, UncertaintyDesign, WeightDesign};
use mfosc_fmi2::instance::MAX_INTERNAL_STEPS;
use mfosc_fmi2::{
    Block, Causality, Context, DefaultExperiment, EnumType, Failure, Model, ModelError, ModelResult, StepStatus, Type,
    Variability,
};
pub use mfosc_fmi2::{Declaration, ModelInfo, TableCell, Values};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::marker::PhantomData;

/// The model-level facts of a controller FMU: its identifier and summary, the rest shared.
pub const fn controller_info(model_identifier: &'static str, description: &'static str) -> ModelInfo {
    ModelInfo {
        model_name: model_identifier,
        model_identifier,
        description,
        version: env!("CARGO_PKG_VERSION"),
        log_categories: &[
            ("logSample", "Per-sample diagnostics of the controller (verbose: on only when named in fmi2SetDebugLogging, or with logAll)"),
            ("logIdentification", "Predictor refreshes and the rank gate; the identification window at each accepted refresh (verbose, like logSample)"),
            ("logControl", "Phase changes: the control law taking over from the excitation"),
        ],
        verbose_log_categories: &["logSample", "logIdentification"],
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 20.0, step_size: 0.01 },
        feedthrough: FEEDTHROUGH,
        enum_types: ENUM_TYPES,
    }
}

const ENUM_TYPES: &[&EnumType] =
    &[&LAW_TYPE, &PREDICTOR_METHOD_TYPE, &N1_FORM_TYPE, &REFERENCE_PREVIEW_TYPE, &GAMMA_RULE_TYPE, &SAMPLING_TYPE, &DAMPING_TYPE];

/// What the outputs depend on at a communication point with `sampling = direct_feedthrough`
/// (the ModelStructure; with `one_sample_delay` no output depends on an input at the same
/// point): the torque and what describes it on every input, x and prediction_error on y,
/// tracking_error on r and y; lambda, rank and tau_recorded on none.
const ALL_INPUTS: &[&str] = &["r", "y", "tau_g", "f", "tau_p"];
const FEEDTHROUGH: &[(&str, &[&str])] = &[
    ("tau_opt", ALL_INPUTS),
    ("mode", ALL_INPUTS),
    ("gamma", ALL_INPUTS),
    ("gamma_min", ALL_INPUTS),
    ("y_pred", ALL_INPUTS),
    ("x", &["y"]),
    ("prediction_error", &["y"]),
    ("tracking_error", &["r", "y"]),
    ("alarm", ALL_INPUTS),
    ("reference_offset", ALL_INPUTS),
];

/// Relative tolerance for "the step is a whole multiple of sample_time".
pub const STEP_MULTIPLE_TOLERANCE: f64 = 1e-9;

/// A robot a controller FMU is built for: its kinematics, the layout and defaults of its
/// variables, and the statics of its library.
pub trait FmuRobot: Clone + std::fmt::Debug + 'static {
    type Robot: Robot;
    const LAYOUT: Layout;
    fn info() -> &'static ModelInfo;
    /// The declarations of [`crate::variables::declarations`] for this robot.
    fn declarations() -> Vec<Declaration>;
    fn table_cell() -> &'static TableCell;
    /// The kinematics, from the parameters (validated) or fixed at build time.
    fn robot(v: &Values) -> Result<Self::Robot, ConfigError>;
}

/// The planar 2R arm of `MfoscPlanar2R`, its link lengths parameters.
#[derive(Clone, Copy, Debug)]
pub struct Planar2RFmu;

static PLANAR2R_INFO: ModelInfo = controller_info(
    "MfoscPlanar2R",
    "Model-free operational-space H-infinity control of a planar 2R arm (Saleem 2009): excites the arm, identifies a subspace predictor, synthesizes the torque",
);

impl FmuRobot for Planar2RFmu {
    type Robot = Planar2R;
    const LAYOUT: Layout = PLANAR2R;
    fn info() -> &'static ModelInfo {
        &PLANAR2R_INFO
    }
    fn declarations() -> Vec<Declaration> {
        let link_length = Declaration {
            name: "link_length",
            block: PLANAR2R.link_length.expect("the 2R's link lengths are parameters"),
            ty: Type::Real { start: Some(Cow::Borrowed(&[1.0])), min: Some(0.0), max: None, unit: Some("m") },
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            description: Cow::Borrowed("Link lengths of the planar 2R kinematics (6.8)"),
        };
        declarations(&PLANAR2R, &PLANAR2R_DEFAULTS, Some(link_length))
    }
    fn table_cell() -> &'static TableCell {
        static TABLE: TableCell = TableCell::new();
        &TABLE
    }
    /// The arm of the `link_length` parameters, validated.
    fn robot(v: &Values) -> Result<Planar2R, ConfigError> {
        let lengths = v.real(PLANAR2R.link_length.expect("the 2R's link lengths are parameters"));
        for (k, &lk) in lengths.iter().enumerate() {
            require(lk > 0.0 && lk.is_finite(), format!("link_length[{}]", k + 1), lk, "> 0")?;
        }
        Ok(Planar2R::new(lengths[0], lengths[1]))
    }
}

/// The controller FMU of the planar 2R arm.
pub type MfoscPlanar2R = Mfosc<Planar2RFmu>;

/// The 3-RPR parallel manipulator of `MfoscPlanar3RPR` (docs/parallel.md): its actuators are
/// the joints (n = 3), the platform pose the operational space (l = 3), six passive joints
/// whose torques come in as tau_p; the geometry is the plant `Planar3RPR`'s default, fixed at
/// build time.
#[derive(Clone, Copy, Debug)]
pub struct Planar3RprFmu;

/// The layout of `MfoscPlanar3RPR`.
pub const PLANAR3RPR: Layout = Layout::parallel(3, 3, 0, crate::parallel::PASSIVE);

/// The defaults of `MfoscPlanar3RPR`: forces in N on legs of a few kg of effective mass; the
/// excitation moves each leg by about amplitude / kp = 0.1 m against the hold.
pub const PLANAR3RPR_DEFAULTS: RobotDefaults = RobotDefaults {
    joint_names: &["leg1", "leg2", "leg3"],
    excitation_amplitude: &[3.0],
    tau_max: &[200.0],
    hold_gain_scale: &[1.0],
    hold_gains: &[30.0, 10.0],
    settle_gains: &[100.0, 40.0],
    // 200 samples (the 2R's) lose the loop at 1 ms: the excitation moves the legs too little in
    // 0.2 s for the predictor (docs/parallel.md)
    window: &[400],
    posture_gains: &[0.0, 0.0],
    w1_position: &crate::weights::DEFAULT_W1_POSITION,
    // the predictor of the excitation's PRBS is kept, as on the URDF arms: the calm tracking
    // data, with friction in the passive joints, make poorer predictors (docs/parallel.md)
    refresh_in_control: &[false],
};

static PLANAR3RPR_INFO: ModelInfo = controller_info(
    "MfoscPlanar3RPR",
    "Model-free operational-space H-infinity control of the 3-RPR planar parallel manipulator (Saleem 2009, Section 5.2): the platform pose from the three actuators, the passive joints' torques tau_p as a known input (law = parallel)",
);

impl FmuRobot for Planar3RprFmu {
    type Robot = crate::parallel::Planar3Rpr;
    const LAYOUT: Layout = PLANAR3RPR;
    fn info() -> &'static ModelInfo {
        &PLANAR3RPR_INFO
    }
    fn declarations() -> Vec<Declaration> {
        declarations(&PLANAR3RPR, &PLANAR3RPR_DEFAULTS, None)
    }
    fn table_cell() -> &'static TableCell {
        static TABLE: TableCell = TableCell::new();
        &TABLE
    }
    fn robot(_: &Values) -> Result<crate::parallel::Planar3Rpr, ConfigError> {
        Ok(crate::parallel::Planar3Rpr::default_robot())
    }
}

/// The controller FMU of the 3-RPR.
pub type MfoscPlanar3RPR = Mfosc<Planar3RprFmu>;

/// A controller FMU: the parameters configure a [`Controller`], the inputs feed its samples,
/// the outputs publish them.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Mfosc<R: FmuRobot> {
    controller: Option<Controller<R::Robot>>,
    /// The sample whose outputs are published: with one-sample delay the one the next doStep
    /// commits; with direct feedthrough the one computed for the inputs last seen.
    pending: Option<SampleOutput>,
    /// Direct feedthrough: the sample whose tau_opt the master read first since the last step,
    /// the one the next doStep commits. A Gauss-Seidel master reads it after setting y; a
    /// Jacobi master reads it right after the step and passes it on, then sets y, and may read
    /// again (Ecos does) a torque it does not apply.
    read: Option<SampleOutput>,
    #[serde(skip)]
    robot: PhantomData<R>,
}

/// A [gain, zero, pole] parameter block as gain (s + zero)/(s + pole).
fn first_order(v: &Values, b: Block) -> ChannelWeight {
    let w = v.real(b);
    ChannelWeight::FirstOrder { gain: w[0], zero: Some(w[1]), pole: w[2] }
}

/// The item chosen for an Enumeration parameter: its Integer twin when that is set (non-zero),
/// else the Enumeration; both set away from their defaults must agree.
fn enum_choice<R: FmuRobot>(v: &Values, e: Block) -> Result<i32, ConfigError> {
    let twins = R::LAYOUT.enum_twins();
    let (_, code, ty) = twins.iter().find(|(b, _, _)| *b == e).expect("every Enumeration parameter has a twin");
    let (value, twin) = (v.i(e), v.i(*code));
    let table = Mfosc::<R>::variables();
    let default = table.get(e.vr).and_then(|s| s.start_integer()).expect("Enumeration parameters have a start");
    if twin == 0 {
        return Ok(value);
    }
    if value != default && value != twin {
        let name = |x| EnumType::name_of(ty, x).unwrap_or("?");
        return Err(ConfigError::Invalid {
            name: table.get(code.vr).map_or("?", |s| s.decl.name).into(),
            value: format!(
                "{twin} ({}) while {} = {value} ({})",
                name(twin),
                table.get(e.vr).map_or("?", |s| s.decl.name),
                name(value)
            ),
            requirement: "the same item as its Enumeration, or 0 (set one of the two)".into(),
        });
    }
    Ok(twin)
}

/// Read and validate the configuration from the parameters (sized for the robot's layout).
pub fn read_config<R: FmuRobot>(v: &Values) -> Result<ControllerConfig, ConfigError> {
    let l = &R::LAYOUT;
    let sample_time = v.r(l.sample_time);
    let excitation_time = v.r(l.excitation_time);
    let settle_time = v.r(l.settle_time);
    let hold = v.r(l.excitation_hold);
    let law_value = enum_choice::<R>(v, l.law)?;
    let law = Law::from_value(law_value).ok_or(ConfigError::UnknownLaw(law_value))?;
    let sampling_value = enum_choice::<R>(v, l.sampling)?;
    let sampling = Sampling::from_value(sampling_value).ok_or(ConfigError::UnknownItem {
        name: "sampling",
        value: sampling_value,
        items: "direct_feedthrough=1, one_sample_delay=2",
    })?;
    let method = match enum_choice::<R>(v, l.predictor_method)? {
        1 => PredictorMethod::PseudoInverse,
        2 => PredictorMethod::QrSvd,
        3 => PredictorMethod::CholeskySvd,
        4 => PredictorMethod::RankDeficientCholesky,
        other => return Err(ConfigError::UnknownPredictorMethod(other)),
    };
    let n1_form = match enum_choice::<R>(v, l.n1_form)? {
        1 => N1Form::Affine,
        2 => N1Form::Thesis,
        other => return Err(ConfigError::UnknownItem { name: "n1_form", value: other, items: "affine=1, thesis=2" }),
    };
    let preview_value = enum_choice::<R>(v, l.reference_preview)?;
    let reference_preview = ReferencePreview::from_value(preview_value).ok_or(ConfigError::UnknownItem {
        name: "reference_preview",
        value: preview_value,
        items: "none=1, hold=2, extrapolate=3, lead=4",
    })?;
    let gamma_rule = match enum_choice::<R>(v, l.gamma_rule)? {
        1 => GammaRule::Saddle,
        2 => GammaRule::Thesis,
        other => return Err(ConfigError::UnknownItem { name: "gamma_rule", value: other, items: "saddle=1, thesis=2" }),
    };
    let damping = match enum_choice::<R>(v, l.damping)? {
        1 => DampingMode::Fixed,
        2 => DampingMode::Optimal,
        other => return Err(ConfigError::UnknownItem { name: "damping", value: other, items: "fixed=1, optimal=2" }),
    };
    let (horizon, window) = (v.i(l.horizon).max(1) as usize, v.i(l.window).max(1) as usize);
    let mut identification = IdentificationConfig::new(l.joints, horizon, window);
    identification.method = method;
    identification.rank_tolerance = v.r(l.rank_tolerance);
    identification.ridge = v.r(l.ridge);
    identification.rebuild_period = v.i(l.gram_rebuild_period).max(0) as usize;
    if v.i(l.min_rank) > 0 {
        identification.min_rank = v.i(l.min_rank) as usize;
    }
    // The s-domain weights are designed at 10 ms; over the same horizon i a shorter sample
    // covers a shorter time, and the error weight must grow to keep the loop as stiff
    // (docs/design.md, "Control"; measured in docs/results.md).
    let w1_scale = if v.b(l.w1_sample_time_scaling) { W1_DESIGN_SAMPLE_TIME / sample_time } else { 1.0 };
    let config = ControllerConfig {
        joints: l.joints,
        dof: l.dof,
        sample_time,
        horizon,
        window,
        identification,
        predictor_period: v.i(l.predictor_period).max(1) as usize,
        refresh_in_control: v.b(l.refresh_in_control),
        torque_rate_limit: v.r(l.torque_rate_limit),
        differencing: Differencing {
            velocity: v.b(l.differenced_velocity),
            acceleration: v.b(l.differenced_acceleration),
            span: v.i(l.difference_span).clamp(0, i32::MAX) as u32,
        },
        change: ChangeConfig {
            threshold: v.r(l.change_threshold),
            memory: v.r(l.change_memory),
            dither: v.r(l.change_dither),
            gamma_factor: v.r(l.change_gamma_factor),
            contact_force: v.r(l.change_contact_force),
            at_contact: v.b(l.change_at_contact),
            after_calm: v.b(l.change_after_calm),
        },
        excitation_time,
        settle_time,
        excitation: ExcitationConfig {
            amplitude: v.real(l.excitation_amplitude).to_vec(),
            seed: v.i(l.excitation_seed) as u32,
            hold_samples: ((hold / sample_time).round() as u32).max(1),
            prbs_end: excitation_time - settle_time,
            taper_time: v.r(l.taper_time),
            joint_hold: v.b(l.joint_hold),
            hold_gains: v.real2(l.hold_gains),
            settle_gains: v.real2(l.settle_gains),
            gain_scale: v.real(l.hold_gain_scale).to_vec(),
        },
        tau_max: v.real(l.tau_max).to_vec(),
        law,
        gamma_factor: v.r(l.gamma_factor),
        lambda_fixed: v.r(l.lambda_fixed),
        damping,
        delta_d: v.r(l.delta_d),
        damping_w3_gain: v.r(l.damping_w3_gain),
        lambda_allowed: [v.r(l.lambda_min_allowed), v.r(l.lambda_max_allowed)],
        d_max: v.r(l.d_max),
        weights: WeightDesign {
            w1_position: match first_order(v, l.w1_position) {
                ChannelWeight::FirstOrder { gain, zero, pole } => ChannelWeight::FirstOrder { gain: gain * w1_scale, zero, pole },
                other => other,
            },
            w1_velocity: ChannelWeight::Constant { gain: v.r(l.w1_velocity_gain) * w1_scale },
            w1_acceleration: ChannelWeight::Constant { gain: v.r(l.w1_acceleration_gain) },
            w2: first_order(v, l.w2),
        },
        uncertainty: UncertaintyDesign {
            w3: first_order(v, l.w3),
            w4: [0, 1, 2].map(|k| ChannelWeight::Constant { gain: v.real(l.w4_gains)[k] }),
        },
        n1_form,
        reference_preview,
        gamma_rule,
        dither: v.r(l.dither),
        f_desired: v.real(l.f_desired).to_vec(),
        force_scale: v.r(l.force_scale),
        reference_scale: v.r(l.reference_scale),
        bias_removal: v.b(l.bias_removal),
        passive: l.passive,
        passive_compensation: l.passive > 0 && v.b(l.passive_compensation),
        force_loop: v.b(l.force_loop),
        admittance_damping: v.r(l.admittance_damping),
        impedance_stiffness: v.r(l.impedance_stiffness),
        alarm_saturation_time: v.r(l.alarm_saturation_time),
        alarm_error: v.r(l.alarm_error),
        sampling,
        posture: PostureGains { kq: v.real(l.posture_gains)[0], kqd: v.real(l.posture_gains)[1] },
        bounds: BoundsSetup { report_gamma_min: v.b(l.report_gamma_min), warm_start: v.b(l.lanczos_warm_start) },
    };
    config.validate()?;
    Ok(config)
}

fn inputs<'a>(l: &Layout, v: &'a Values) -> Inputs<'a> {
    Inputs { r: v.real(l.r), y: v.real(l.y), tau_g: v.real(l.tau_g), f: v.real(l.f), tau_p: v.real(l.tau_p) }
}

/// A sample for the inputs set in `v`, not committed ([`Controller::sample`]).
fn sample_now<K: Robot>(l: &Layout, controller: &mut Controller<K>, v: &Values) -> Result<SampleOutput, ModelError> {
    let mut out = SampleOutput::default();
    controller.sample(&inputs(l, v), &mut out).map_err(|e| ModelError::error(e.to_string()))?;
    Ok(out)
}

fn publish(l: &Layout, v: &mut Values, out: &SampleOutput) {
    v.real_mut(l.tau_opt).copy_from_slice(&out.tau);
    v.set_r(l.lambda, out.lambda);
    v.set_i(l.mode, out.mode);
    v.set_r(l.gamma, out.gamma);
    v.set_r(l.gamma_min, out.gamma_min);
    v.set_i(l.rank, out.rank);
    v.real_mut(l.y_pred).copy_from_slice(&out.y_pred);
    v.real_mut(l.x).copy_from_slice(&out.x);
    v.set_r(l.prediction_error, out.prediction_error);
    v.set_r(l.tracking_error, out.tracking_error);
    v.set_i(l.alarm, out.alarm);
    v.set_b(l.change_detected, out.change_detected);
    v.set_r(l.predictor_age, out.predictor_age);
    v.real_mut(l.reference_offset).copy_from_slice(&out.reference_offset.position);
}

/// The outputs of an instance that failed or refused a step: mode 3, alarm flag 4, no torque
/// (a master that drops the status still sees the failure and the arm is not driven on).
fn publish_failed(l: &Layout, v: &mut Values, failure: Failure) {
    // A refused step leaves the torque the master read (the plant keeps applying it, and it is
    // what the next step commits); a failed instance computes none.
    if failure == Failure::Failed {
        v.real_mut(l.tau_opt).fill(0.0);
    }
    v.set_i(l.mode, MODE_FAILED);
    let alarm = v.i(l.alarm) | ALARM_FMU_ERROR;
    v.set_i(l.alarm, alarm);
}

/// The number of sample times in a communication step, or why it is not a whole number or
/// more than [`MAX_INTERNAL_STEPS`].
pub fn samples_in_step(step: f64, sample_time: f64) -> Result<u64, String> {
    let m = (step / sample_time).round();
    if m > MAX_INTERNAL_STEPS as f64 {
        return Err(format!(
            "fmi2DoStep: the communication step {step} s is {m:e} samples of sample_time = {sample_time} s, \
             more than the {MAX_INTERNAL_STEPS} one step may run (use shorter communication steps)"
        ));
    }
    if m < 1.0 || (step - m * sample_time).abs() > STEP_MULTIPLE_TOLERANCE * step {
        return Err(format!(
            "fmi2DoStep: the communication step {step} s is not a whole multiple of sample_time = {sample_time} s \
             (the controller runs at a fixed rate; use a step of k x {sample_time} s)"
        ));
    }
    Ok(m as u64)
}

impl<R: FmuRobot> Mfosc<R> {
    /// The controller of the current parameters, built when they changed. An impossible
    /// parameter is refused without changing the instance's state, so that it can be corrected.
    fn controller(&mut self, v: &Values, ctx: &Context) -> Result<&mut Controller<R::Robot>, ModelError> {
        if ctx.parameters_changed || self.controller.is_none() {
            let refused = |e: ConfigError| ModelError::refused(e.to_string());
            let (robot, config) = (R::robot(v).map_err(refused)?, read_config::<R>(v).map_err(refused)?);
            self.controller = Some(Controller::new(config, robot).map_err(refused)?);
            self.pending = None;
        }
        Ok(self.controller.as_mut().expect("just built"))
    }
}

/// Bytes of the window dump per log message.
const DUMP_PART: usize = 1500;

/// Debug log of a refresh; at an accepted one also the window it came from (full precision,
/// in parts of DUMP_PART bytes: "dump K part p of P: ..."), so that a test can recompute
/// (2.13) independently.
fn log_refresh<K: Robot>(ctx: &Context, controller: &Controller<K>, outcome: &RefreshOutcome) {
    let k = controller.samples();
    match outcome {
        RefreshOutcome::Accepted { rank } => {
            let id = controller.identifier();
            let (tau, y) = id.window().hankel_data();
            let c = id.config();
            let dump = format!(
                "sample {k}: predictor accepted, rank {rank}; window n={} i={} j={} tau={tau:?} y={y:?}",
                c.joints, c.horizon, c.window
            );
            // Masters cap a message (FMPy at 2048 bytes): send the dump in numbered parts.
            let parts: Vec<&str> = dump.as_bytes().chunks(DUMP_PART).map(|b| std::str::from_utf8(b).expect("ASCII")).collect();
            for (p, part) in parts.iter().enumerate() {
                ctx.debug("logIdentification", &format!("dump {k} part {} of {}: {part}", p + 1, parts.len()));
            }
        }
        RefreshOutcome::Rejected { rank, min_rank, kept_previous } => ctx.debug(
            "logIdentification",
            &format!("sample {k}: predictor rejected, rank {rank} < min_rank {min_rank}; previous kept: {kept_previous}"),
        ),
    }
}

/// Log what the committed sample at time `t_sample` reports; true if it was a warning.
fn log_event<K: Robot>(ctx: &Context, controller: &Controller<K>, event: &Event, t_sample: f64) -> bool {
    // The end of the excitation is reported at the time it is over (after the last excitation
    // sample); everything else at the time of the sample.
    let t = match event {
        Event::NoPredictor { .. } => controller.time(),
        _ => t_sample,
    };
    match event {
        Event::NoPredictor { rank, min_rank } => {
            ctx.warning(&format!(
                "t = {t:.6} s: the excitation phase is over, but no predictor passed the rank gate \
                 (last rank {rank} < min_rank {min_rank}); the controller stays in excitation mode, holding the arm \
                 (excite longer, or lower min_rank or rank_tolerance)"
            ));
            true
        }
        Event::ControlStarted { rank } => {
            ctx.debug(
                "logControl",
                &format!("t = {t:.6} s: control law '{}' takes over (predictor rank {rank})", controller.config.law.name()),
            );
            false
        }
        Event::SynthesisFailed(failure) => {
            let why = failure.as_ref().map_or_else(|| "the law failed at this sample".to_string(), |e| e.to_string());
            ctx.warning(&format!(
                "t = {t:.6} s: the control law failed at this sample ({why}); the joint hold held the arm (mode 2)"
            ));
            true
        }
        Event::Alarm { flag, tracking_error, saturated_time } => {
            let what = if *flag == ALARM_SATURATION {
                format!("the torque has been saturated at tau_max for {saturated_time:.3} s")
            } else {
                format!("the tracking error {tracking_error:.4} m exceeds alarm_error")
            };
            ctx.warning(&format!("t = {t:.6} s: divergence alarm: {what} (output alarm = {flag})"));
            true
        }
        Event::RateLimited => {
            ctx.debug(
                "logControl",
                &format!("t = {t:.6} s: torque_rate_limit holds the law's torque back (the torque would change faster)"),
            );
            false
        }
        Event::ChangeDetected { kind, prediction_error, hold } => {
            let reinstated = "the excitation's predictor is reinstated and";
            let (from, kept) = match kind {
                ChangeKind::PredictionError => {
                    (format!("prediction error {prediction_error:.3e}, change_threshold times its running RMS"), reinstated)
                }
                ChangeKind::Contact => ("a contact started: change_at_contact".to_string(), reinstated),
                ChangeKind::AcceptedAfterCalm => (
                    "the rank gate would accept a window after a whole window of calm control: change_after_calm".to_string(),
                    "that predictor is discarded and the current one",
                ),
            };
            ctx.debug(
                "logControl",
                &format!("t = {t:.6} s: change detected ({from}); {kept} held for {hold:.3} s (output change_detected = true)"),
            );
            false
        }
    }
}

impl<R: FmuRobot> Model for Mfosc<R> {
    fn info() -> &'static ModelInfo {
        R::info()
    }

    fn declarations() -> Cow<'static, [Declaration]> {
        Cow::Owned(R::declarations())
    }

    fn table_cell() -> &'static TableCell {
        R::table_cell()
    }

    fn new() -> Self {
        Mfosc { controller: None, pending: None, read: None, robot: PhantomData }
    }

    fn compute_outputs(&mut self, v: &mut Values, _time: f64, ctx: &Context) -> ModelResult {
        let controller = self.controller(v, ctx)?;
        let out = sample_now(&R::LAYOUT, controller, v)?;
        publish(&R::LAYOUT, v, &out);
        self.pending = Some(out);
        Ok(StepStatus::Ok)
    }

    fn exit_initialization(&mut self, v: &mut Values, time: f64, ctx: &Context) -> ModelResult {
        // What was read in initialization mode is not a torque applied over a step.
        self.read = None;
        self.compute_outputs(v, time, ctx)
    }

    fn validate_state(&self, v: &Values) -> Result<(), String> {
        if let Some(c) = &self.controller {
            c.config.validate().map_err(|e| format!("the controller's configuration: {e}"))?;
        }
        let config = read_config::<R>(v).map_err(|e| e.to_string())?;
        for out in self.pending.iter().chain(&self.read) {
            if !out.is_finite() {
                return Err("a published sample is not finite".into());
            }
            if !out.has_dims(config.dims()) {
                return Err("a published sample has the wrong sizes".into());
            }
        }
        match &self.controller {
            Some(c) if c.config != config || c.kinematics() != &R::robot(v).map_err(|e| e.to_string())? => {
                Err("the controller's configuration disagrees with the parameter values".into())
            }
            Some(c) => c.validate_state(),
            None => Ok(()),
        }
    }

    fn do_step(&mut self, v: &mut Values, _time: f64, step: f64, ctx: &Context) -> ModelResult {
        let controller = self.controller.as_mut().ok_or_else(|| ModelError::error("fmi2DoStep before initialization"))?;
        let m = samples_in_step(step, controller.config.sample_time).map_err(ModelError::refused)?;
        if ctx.is_enabled("logSample") {
            ctx.debug(
                "logSample",
                &format!("fmi2DoStep runs {m} sample(s) of {} s on inputs held over the step", controller.config.sample_time),
            );
        }
        let mut status = StepStatus::Ok;
        for s in 0..m {
            let t_sample = controller.time();
            let (report, out) = match controller.config.sampling {
                Sampling::DirectFeedthrough => {
                    // The torque the master read, else the one for the inputs set now.
                    self.pending = None;
                    let read = if s == 0 { self.read.take() } else { None };
                    let out = match read {
                        Some(out) => out,
                        None => sample_now(&R::LAYOUT, controller, v)?,
                    };
                    (controller.commit(&inputs(&R::LAYOUT, v), &out).map_err(|e| ModelError::error(e.to_string()))?, out)
                }
                Sampling::OneSampleDelay => {
                    // None not after initialization (which publishes the first sample): a
                    // step after a state restored from another build, say.
                    let published = match self.pending.take() {
                        Some(p) => p,
                        None => sample_now(&R::LAYOUT, controller, v)?,
                    };
                    let mut out = SampleOutput::default();
                    let report = controller
                        .advance_delayed(&inputs(&R::LAYOUT, v), &published, &mut out)
                        .map_err(|e| ModelError::error(e.to_string()))?;
                    self.pending = Some(out.clone());
                    (report, out)
                }
            };
            for event in &report.events {
                if log_event(ctx, controller, event, t_sample) {
                    status = StepStatus::Warning;
                }
            }
            if let Some(outcome) = report.refresh {
                if ctx.is_enabled("logIdentification") {
                    log_refresh(ctx, controller, &outcome);
                }
            }
            if ctx.is_enabled("logSample") {
                ctx.debug(
                    "logSample",
                    &format!(
                        "sample {} tau = {:?} saturated = {} recorded = {:?}",
                        controller.samples(),
                        out.tau,
                        out.saturated,
                        controller.recorded_torque()
                    ),
                );
            }
            publish(&R::LAYOUT, v, &out);
            v.real_mut(R::LAYOUT.tau_recorded).copy_from_slice(&controller.recorded_torque());
        }
        Ok(status)
    }

    fn direct_feedthrough(&self, v: &Values) -> bool {
        match &self.controller {
            Some(c) => c.config.sampling == Sampling::DirectFeedthrough,
            None => enum_choice::<R>(v, R::LAYOUT.sampling).map_or(true, |s| s == Sampling::DirectFeedthrough as i32),
        }
    }

    fn outputs_read(&mut self, vrs: &[u32]) {
        let direct = self.controller.as_ref().is_some_and(|c| c.config.sampling == Sampling::DirectFeedthrough);
        if direct && self.read.is_none() && vrs.iter().any(|&vr| R::LAYOUT.tau_opt.holds(vr)) {
            self.read.clone_from(&self.pending);
        }
    }

    fn publish_failure(&mut self, v: &mut Values, failure: Failure) {
        publish_failed(&R::LAYOUT, v, failure);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: Layout = PLANAR2R;

    fn read_config(v: &Values) -> Result<ControllerConfig, ConfigError> {
        super::read_config::<Planar2RFmu>(v)
    }

    #[test]
    fn variable_table_is_valid() {
        assert_eq!(MfoscPlanar2R::variables().len(), 133);
    }

    #[test]
    fn start_values_give_a_valid_configuration() {
        let v = MfoscPlanar2R::variables().start_values();
        let config = read_config(&v).unwrap();
        // The weight parameters start at the prototype's 10 ms design (weights.rs).
        assert_eq!(config.weights, WeightDesign::default());
    }

    #[test]
    fn steps_must_be_whole_multiples_of_the_sample_time() {
        assert_eq!(samples_in_step(0.10000000000000003, 0.1), Ok(1));
        assert_eq!(samples_in_step(0.01, 0.001), Ok(10));
        assert_eq!(samples_in_step(0.3, 0.1), Ok(3));
        assert!(samples_in_step(0.15, 0.1).is_err());
        assert!(samples_in_step(0.0004, 0.001).is_err());
        assert!(samples_in_step(0.1 * (1.0 + 1e-7), 0.1).is_err());
    }

    #[test]
    fn an_enumeration_is_chosen_through_its_integer_twin() {
        let mut v = MfoscPlanar2R::variables().start_values();
        assert_eq!(read_config(&v).unwrap().law, Law::Hinf);
        v.set_i(L.law_code, 4);
        assert_eq!(read_config(&v).unwrap().law, Law::Hybrid, "the twin alone decides");
        v.set_i(L.law, 4);
        assert_eq!(read_config(&v).unwrap().law, Law::Hybrid, "both set, agreeing");
        v.set_i(L.law, 3);
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("law_code = 4 (hybrid) while law = 3 (robust)"), "{e}");
        v.set_i(L.law_code, 0);
        assert_eq!(read_config(&v).unwrap().law, Law::Robust, "0 defers to the Enumeration");
        v.set_i(L.sampling_code, 1);
        assert_eq!(read_config(&v).unwrap().sampling, Sampling::DirectFeedthrough);
        // Every twin spans exactly its Enumeration's items, 1..=N.
        let table = MfoscPlanar2R::variables();
        for (e, code, ty) in L.enum_twins() {
            assert_eq!(ty.items.iter().map(|(_, k, _)| *k).collect::<Vec<_>>(), (1..=ty.items.len() as i32).collect::<Vec<_>>());
            let (twin, primary) = (table.get(code.vr).unwrap(), table.get(e.vr).unwrap());
            assert_eq!(twin.name, format!("{}_code", primary.name));
            assert!(
                matches!(twin.decl.ty, mfosc_fmi2::Type::Integer { min: Some(0), max: Some(m), .. } if m == ty.items.len() as i32)
            );
        }
    }

    #[test]
    fn a_step_of_more_samples_than_the_bound_is_refused() {
        assert_eq!(samples_in_step(1000.0, 0.01), Ok(100_000));
        let e = samples_in_step(1e6, 0.01).unwrap_err();
        assert!(e.contains("more than the 100000"), "{e}");
        assert!(samples_in_step(1e300, 0.01).is_err());
        // libcosim's steps from its nanosecond clock
        assert_eq!(samples_in_step(0.009999999999999787, 0.01), Ok(1));
    }

    #[test]
    fn impossible_parameters_are_named() {
        let mut v = MfoscPlanar2R::variables().start_values();
        v.real_mut(L.excitation_amplitude)[0] = 500.0;
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("excitation_amplitude[1]"), "{e}");
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_r(L.settle_time, 20.0);
        assert!(read_config(&v).unwrap_err().to_string().contains("excitation_time"));
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_r(L.gamma_factor, 1.0);
        assert!(read_config(&v).unwrap_err().to_string().contains("gamma_factor"));
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(L.law, 9);
        assert!(matches!(read_config(&v), Err(ConfigError::UnknownLaw(9))));
        for span in [0, -3, 101] {
            let mut v = MfoscPlanar2R::variables().start_values();
            v.set_i(L.difference_span, span);
            assert!(read_config(&v).unwrap_err().to_string().contains("difference_span"), "span {span}");
        }
        // Section 5.1: impedance with bias removal is refused, and says why.
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(L.law, 5);
        v.boolean[L.bias_removal.vr as usize] = true;
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("bias_removal") && e.contains("impedance") && e.contains("Section 5.1"), "{e}");
        // The known torque offset exists in the hinf and h2 laws only.
        for law in [3, 4] {
            v.set_i(L.law, law);
            let e = read_config(&v).unwrap_err().to_string();
            assert!(e.contains("bias_removal") && e.contains("robust or hybrid"), "{e}");
        }
        for law in [1, 2, 6] {
            v.set_i(L.law, law);
            assert!(read_config(&v).is_ok(), "law {law} with bias_removal");
        }
        // the parallel law needs passive joints: refused on the 2R, accepted on the 3-RPR
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(L.law, 7);
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("parallel") && e.contains("passive joints"), "{e}");
        let mut v = MfoscPlanar3RPR::variables().start_values();
        v.set_i(PLANAR3RPR.law, 7);
        assert!(super::read_config::<Planar3RprFmu>(&v).is_ok());
    }

    #[test]
    fn the_3rpr_controller_declares_tau_p_and_the_serial_ones_do_not() {
        let names = |d: Vec<Declaration>| d.into_iter().map(|d| d.name).collect::<Vec<_>>();
        let parallel = names(Planar3RprFmu::declarations());
        assert!(parallel.contains(&"tau_p") && parallel.contains(&"passive_compensation"));
        assert_eq!(PLANAR3RPR.tau_p.len, 6);
        let serial = names(Planar2RFmu::declarations());
        assert!(!serial.contains(&"tau_p") && !serial.contains(&"passive_compensation"));
    }
}

#[cfg(test)]
mod description_tests {
    use super::*;

    /// The checked-in model description is the one generated from the variables: a change to
    /// the variables must come with `cargo run -p fmu-build -- --update` and a reviewed diff.
    #[test]
    fn checked_in_model_description_is_current() {
        let checked_in = include_str!("../modelDescription/MfoscPlanar2R.xml");
        assert!(
            MfoscPlanar2R::description_xml() == checked_in,
            "modelDescription/MfoscPlanar2R.xml is stale: run `cargo run -p fmu-build -- --update`"
        );
    }
}
