//! `MfoscPlanar2R` as an FMI model: the parameters configure a [`Controller`], the inputs
//! feed its samples, the outputs publish them.
//!
//! The controller has direct feedthrough: the torque at a communication point is computed
//! from the inputs set at that point (no extra sample of delay). A communication step of m
//! sample times commits m samples; the inputs are held over the internal ones, so a proper
//! loop uses a communication step equal to `sample_time`.

use crate::controller::{ConfigError, Controller, ControllerConfig, Event, Inputs, Law, SampleOutput};
use crate::kinematics::N1Form;
use crate::synthesis::problem::{GammaRule, ReferencePreview};
use crate::weights::{ChannelWeight, UncertaintyDesign, WeightDesign};
use crate::excitation::ExcitationConfig;
use crate::identification::{IdentificationConfig, PredictorMethod, RefreshOutcome};
use crate::variables::*;
use mfosc_fmi2::{Block, Context, DefaultExperiment, Model, ModelError, ModelInfo, ModelResult, StepStatus, Values, VariableTable};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

pub static INFO: ModelInfo = ModelInfo {
    model_name: "MfoscPlanar2R",
    model_identifier: "MfoscPlanar2R",
    description: "Model-free operational-space H-infinity control of a planar 2R arm (Saleem 2009): excites the arm, identifies a subspace predictor, synthesizes the torque",
    version: env!("CARGO_PKG_VERSION"),
    log_categories: &[
        ("logSample", "Per-sample diagnostics of the controller"),
        ("logIdentification", "Predictor refreshes and the rank gate; the identification window at each accepted refresh"),
        ("logControl", "Phase changes: the control law taking over from the excitation"),
    ],
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 20.0, step_size: 0.01 },
    direct_feedthrough: true,
    enum_types: &[&LAW_TYPE, &PREDICTOR_METHOD_TYPE, &N1_FORM_TYPE, &REFERENCE_PREVIEW_TYPE, &GAMMA_RULE_TYPE],
};

/// Relative tolerance for "the step is a whole multiple of sample_time".
pub const STEP_MULTIPLE_TOLERANCE: f64 = 1e-9;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MfoscPlanar2R {
    controller: Option<Controller>,
    /// The sample computed for the current inputs, committed by the next doStep.
    pending: Option<SampleOutput>,
}

/// A [gain, zero, pole] parameter block as gain (s + zero)/(s + pole).
fn first_order(v: &Values, b: Block) -> ChannelWeight {
    let w = v.real(b);
    ChannelWeight::FirstOrder { gain: w[0], zero: Some(w[1]), pole: w[2] }
}

/// Read and validate the configuration from the parameters.
pub fn read_config(v: &Values) -> Result<ControllerConfig, ConfigError> {
    let sample_time = v.r(SAMPLE_TIME);
    let excitation_time = v.r(EXCITATION_TIME);
    let settle_time = v.r(SETTLE_TIME);
    let hold = v.r(EXCITATION_HOLD);
    let law = Law::from_value(v.i(LAW)).ok_or(ConfigError::UnknownLaw(v.i(LAW)))?;
    let method = match v.i(PREDICTOR_METHOD) {
        1 => PredictorMethod::PseudoInverse,
        2 => PredictorMethod::QrSvd,
        3 => PredictorMethod::CholeskySvd,
        4 => PredictorMethod::RankDeficientCholesky,
        other => return Err(ConfigError::UnknownPredictorMethod(other)),
    };
    let n1_form = match v.i(N1_FORM) {
        1 => N1Form::Affine,
        2 => N1Form::Thesis,
        other => return Err(ConfigError::UnknownItem { name: "n1_form", value: other, items: "affine=1, thesis=2" }),
    };
    let reference_preview = ReferencePreview::from_value(v.i(REFERENCE_PREVIEW)).ok_or(ConfigError::UnknownItem {
        name: "reference_preview",
        value: v.i(REFERENCE_PREVIEW),
        items: "none=1, hold=2, extrapolate=3, lead=4",
    })?;
    let gamma_rule = match v.i(GAMMA_RULE) {
        1 => GammaRule::Saddle,
        2 => GammaRule::Thesis,
        other => return Err(ConfigError::UnknownItem { name: "gamma_rule", value: other, items: "saddle=1, thesis=2" }),
    };
    let (horizon, window) = (v.i(HORIZON).max(1) as usize, v.i(WINDOW).max(1) as usize);
    let mut identification = IdentificationConfig::new(2, horizon, window);
    identification.method = method;
    identification.rank_tolerance = v.r(RANK_TOLERANCE);
    identification.rebuild_period = v.i(GRAM_REBUILD_PERIOD).max(0) as usize;
    if v.i(MIN_RANK) > 0 {
        identification.min_rank = v.i(MIN_RANK) as usize;
    }
    // The s-domain weights are designed at 10 ms; over the same horizon i a shorter sample
    // covers a shorter time, and the error weight must grow to keep the loop as stiff (README).
    let w1_scale = if v.b(W1_SAMPLE_TIME_SCALING) { W1_DESIGN_SAMPLE_TIME / sample_time } else { 1.0 };
    let config = ControllerConfig {
        link_length: v.real2(LINK_LENGTH),
        sample_time,
        horizon,
        window,
        identification,
        predictor_period: v.i(PREDICTOR_PERIOD).max(1) as usize,
        excitation_time,
        settle_time,
        excitation: ExcitationConfig {
            amplitude: v.real(EXCITATION_AMPLITUDE).to_vec(),
            seed: v.i(EXCITATION_SEED) as u32,
            hold_samples: ((hold / sample_time).round() as u32).max(1),
            prbs_end: excitation_time - settle_time,
            taper_time: v.r(TAPER_TIME),
            joint_hold: v.b(JOINT_HOLD),
            hold_gains: v.real2(HOLD_GAINS),
            settle_gains: v.real2(SETTLE_GAINS),
        },
        tau_max: v.real2(TAU_MAX),
        law,
        gamma_factor: v.r(GAMMA_FACTOR),
        lambda_fixed: v.r(LAMBDA_FIXED),
        d_max: v.r(D_MAX),
        weights: WeightDesign {
            w1_position: match first_order(v, W1_POSITION) {
                ChannelWeight::FirstOrder { gain, zero, pole } => ChannelWeight::FirstOrder { gain: gain * w1_scale, zero, pole },
                other => other,
            },
            w1_velocity: ChannelWeight::Constant { gain: v.r(W1_VELOCITY_GAIN) * w1_scale },
            w1_acceleration: ChannelWeight::Constant { gain: v.r(W1_ACCELERATION_GAIN) },
            w2: first_order(v, W2),
        },
        uncertainty: UncertaintyDesign {
            w3: first_order(v, W3),
            w4: [0, 1, 2].map(|k| ChannelWeight::Constant { gain: v.real(W4_GAINS)[k] }),
        },
        n1_form,
        reference_preview,
        gamma_rule,
        dither: v.r(DITHER),
        f_desired: v.real2(F_DESIRED),
        force_scale: v.r(FORCE_SCALE),
        reference_scale: v.r(REFERENCE_SCALE),
        bias_removal: v.b(BIAS_REMOVAL),
        force_loop: v.b(FORCE_LOOP),
        admittance_damping: v.r(ADMITTANCE_DAMPING),
        impedance_stiffness: v.r(IMPEDANCE_STIFFNESS),
        alarm_saturation_time: v.r(ALARM_SATURATION_TIME),
        alarm_error: v.r(ALARM_ERROR),
    };
    config.validate()?;
    Ok(config)
}

fn inputs(v: &Values) -> Inputs<'_> {
    Inputs { r: v.real(R), y: v.real(Y), tau_g: v.real(TAU_G), f: v.real(F) }
}

fn publish(v: &mut Values, out: &SampleOutput) {
    v.real_mut(TAU_OPT).copy_from_slice(&out.tau);
    v.set_r(LAMBDA, out.lambda);
    v.set_i(MODE, out.mode);
    v.set_r(GAMMA, out.gamma);
    v.set_r(GAMMA_MIN, out.gamma_min);
    v.set_i(RANK, out.rank);
    v.real_mut(Y_PRED).copy_from_slice(&out.y_pred);
    v.real_mut(X).copy_from_slice(&out.x);
    v.set_r(PREDICTION_ERROR, out.prediction_error);
    v.set_r(TRACKING_ERROR, out.tracking_error);
    v.set_i(ALARM, out.alarm);
    v.real_mut(REFERENCE_OFFSET).copy_from_slice(&out.reference_offset.position);
}

/// The number of sample times in a communication step, or why it is not a whole number.
pub fn samples_in_step(step: f64, sample_time: f64) -> Result<u64, String> {
    let m = (step / sample_time).round();
    if m < 1.0 || (step - m * sample_time).abs() > STEP_MULTIPLE_TOLERANCE * step {
        return Err(format!(
            "fmi2DoStep: the communication step {step} s is not a whole multiple of sample_time = {sample_time} s \
             (the controller runs at a fixed rate; use a step of k x {sample_time} s)"
        ));
    }
    Ok(m as u64)
}

impl MfoscPlanar2R {
    fn controller(&mut self, v: &Values, ctx: &Context) -> Result<&mut Controller, ModelError> {
        if ctx.parameters_changed || self.controller.is_none() {
            let config = read_config(v).map_err(|e| ModelError::error(e.to_string()))?;
            self.controller = Some(Controller::new(config).map_err(|e| ModelError::error(e.to_string()))?);
        }
        Ok(self.controller.as_mut().expect("just built"))
    }
}

/// Bytes of the window dump per log message.
const DUMP_PART: usize = 1500;

/// Debug log of a refresh; at an accepted one also the window it came from (full precision,
/// in parts of DUMP_PART bytes: "dump K part p of P: ..."), so that a test can recompute
/// (2.13) independently.
fn log_refresh(ctx: &Context, controller: &Controller, outcome: &RefreshOutcome) {
    let k = controller.samples();
    match outcome {
        RefreshOutcome::Accepted { rank } => {
            let id = controller.identifier();
            let (tau, y) = id.window().hankel_data();
            let c = id.config();
            let dump = format!("sample {k}: predictor accepted, rank {rank}; window n={} i={} j={} tau={tau:?} y={y:?}", c.joints, c.horizon, c.window);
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
fn log_event(ctx: &Context, controller: &Controller, event: &Event, t_sample: f64) -> bool {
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
            ctx.debug("logControl", &format!("t = {t:.6} s: control law '{}' takes over (predictor rank {rank})", controller.config.law.name()));
            false
        }
        Event::SynthesisFailed(why) => {
            ctx.warning(&format!("t = {t:.6} s: the control law failed at this sample ({why}); the joint hold held the arm (mode 2)"));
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
    }
}

impl Model for MfoscPlanar2R {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static VariableTable {
        static TABLE: OnceLock<VariableTable> = OnceLock::new();
        TABLE.get_or_init(|| VariableTable::new(DECLARATIONS).expect("the MfoscPlanar2R variable table is valid"))
    }

    fn new() -> Self {
        MfoscPlanar2R { controller: None, pending: None }
    }

    fn compute_outputs(&mut self, v: &mut Values, _time: f64, ctx: &Context) -> ModelResult {
        let controller = self.controller(v, ctx)?;
        let mut out = SampleOutput::default();
        controller.sample(&inputs(v), &mut out).map_err(|e| ModelError::error(e.to_string()))?;
        publish(v, &out);
        self.pending = Some(out);
        Ok(StepStatus::Ok)
    }

    fn exit_initialization(&mut self, v: &mut Values, time: f64, ctx: &Context) -> ModelResult {
        self.compute_outputs(v, time, ctx)
    }

    fn validate_state(&self, v: &Values) -> Result<(), String> {
        match &self.controller {
            Some(c) => {
                c.config.validate().map_err(|e| e.to_string())?;
                c.validate_state()
            }
            None => read_config(v).map(|_| ()).map_err(|e| e.to_string()),
        }
    }

    fn do_step(&mut self, v: &mut Values, _time: f64, step: f64, ctx: &Context) -> ModelResult {
        let controller = self.controller.as_mut().ok_or_else(|| ModelError::error("fmi2DoStep before initialization"))?;
        let m = samples_in_step(step, controller.config.sample_time).map_err(ModelError::refused)?;
        let mut status = StepStatus::Ok;
        for s in 0..m {
            let out = match (s, self.pending.take()) {
                (0, Some(out)) => out,
                _ => {
                    let mut out = SampleOutput::default();
                    controller.sample(&inputs(v), &mut out).map_err(|e| ModelError::error(e.to_string()))?;
                    out
                }
            };
            let t_sample = controller.time();
            let report = controller.commit(&inputs(v), &out).map_err(|e| ModelError::error(e.to_string()))?;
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
                ctx.debug("logSample", &format!("sample {} tau = {:?} saturated = {}", controller.samples(), out.tau, out.saturated));
            }
            publish(v, &out);
        }
        Ok(status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variable_table_is_valid() {
        assert_eq!(MfoscPlanar2R::variables().len(), 97);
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
    fn impossible_parameters_are_named() {
        let mut v = MfoscPlanar2R::variables().start_values();
        v.real_mut(EXCITATION_AMPLITUDE)[0] = 500.0;
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("excitation_amplitude[1]"), "{e}");
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_r(SETTLE_TIME, 20.0);
        assert!(read_config(&v).unwrap_err().to_string().contains("excitation_time"));
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_r(GAMMA_FACTOR, 1.0);
        assert!(read_config(&v).unwrap_err().to_string().contains("gamma_factor"));
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(LAW, 9);
        assert!(matches!(read_config(&v), Err(ConfigError::UnknownLaw(9))));
        // Section 5.1: impedance with bias removal is refused, and says why.
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(LAW, 5);
        v.boolean[BIAS_REMOVAL.vr as usize] = true;
        let e = read_config(&v).unwrap_err().to_string();
        assert!(e.contains("bias_removal") && e.contains("impedance") && e.contains("Section 5.1"), "{e}");
        // The known torque offset exists in the hinf and h2 laws only.
        for law in [3, 4] {
            v.set_i(LAW, law);
            let e = read_config(&v).unwrap_err().to_string();
            assert!(e.contains("bias_removal") && e.contains("robust or hybrid"), "{e}");
        }
        for law in [1, 2, 6] {
            v.set_i(LAW, law);
            assert!(read_config(&v).is_ok(), "law {law} with bias_removal");
        }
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
        assert!(MfoscPlanar2R::description_xml() == checked_in, "modelDescription/MfoscPlanar2R.xml is stale: run `cargo run -p fmu-build -- --update`");
    }
}
