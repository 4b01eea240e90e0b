//! One FMU instance: the FMI 2.0 Co-Simulation state machine, the value store, and the
//! argument checks shared by every model. Everything here is safe Rust; the C boundary
//! (pointers, panics) is in [`crate::export`].

use crate::description::ModelInfo;
use crate::logger::{LogStatus, Logger};
use crate::variables::{Causality, Declaration, Kind, TableCell, Type, Values, Variability, VariableTable};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// What a model's callback reports when it succeeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    Ok,
    /// Succeeded, with a warning already logged.
    Warning,
    /// The step could not be completed (state stepFailed); the reason is logged.
    Discard,
}

/// How bad a [`ModelError`] is: what it does to the instance state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The call was refused before anything changed (a bad argument): fmi2Error, state kept.
    Refused,
    /// The computation failed: fmi2Error, error state (fmi2Reset recovers).
    Error,
    /// The instance cannot go on: fmi2Fatal.
    Fatal,
}

/// A model error: logged by the glue and returned as fmi2Error (or fmi2Fatal).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ModelError {
    pub severity: Severity,
    pub message: String,
}

impl ModelError {
    pub fn error(message: impl Into<String>) -> Self {
        ModelError { severity: Severity::Error, message: message.into() }
    }
    pub fn fatal(message: impl Into<String>) -> Self {
        ModelError { severity: Severity::Fatal, message: message.into() }
    }
    /// A call the model refuses without changing anything (a bad argument).
    pub fn refused(message: impl Into<String>) -> Self {
        ModelError { severity: Severity::Refused, message: message.into() }
    }
}

pub type ModelResult = Result<StepStatus, ModelError>;

/// What a model callback sees besides its values: the logger and why it is called.
pub struct Context<'a> {
    logger: &'a Logger,
    /// A parameter was set since the last callback.
    pub parameters_changed: bool,
}

impl Context<'_> {
    /// A debug message in one of the model's log categories.
    pub fn debug(&self, category: &str, message: &str) {
        self.logger.log(LogStatus::Ok, category, message);
    }
    pub fn is_enabled(&self, category: &str) -> bool {
        self.logger.is_enabled(category)
    }
    /// A warning; return [`StepStatus::Warning`] after it.
    pub fn warning(&self, message: &str) {
        self.logger.log(LogStatus::Warning, "", message);
    }
}

/// What [`Model::publish_failure`] shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// fmi2DoStep or fmi2ExitInitializationMode was refused (fmi2Error without a state
    /// change): the step did not happen, the outputs the master last read still apply.
    Refused,
    /// The instance entered the error or fatal state.
    Failed,
}

/// A model that the glue turns into an FMU. The model owns its internal state; the glue owns
/// the variables' values and the lifecycle.
pub trait Model: Clone + Serialize + DeserializeOwned + 'static {
    fn info() -> &'static ModelInfo;
    /// The variable declarations, the one source of truth of the model's interface: a static
    /// table, or one built for a robot (called once, when the table is first needed).
    fn declarations() -> Cow<'static, [Declaration]>;
    /// The `static` holding the table built from them (freed when the library is unloaded).
    fn table_cell() -> &'static TableCell;
    fn variables() -> &'static VariableTable {
        Self::table_cell().get(Self::declarations)
    }
    /// A fresh model, as after fmi2Instantiate or fmi2Reset.
    fn new() -> Self;
    /// Compute the outputs from the current parameters and inputs (initialization mode, and
    /// after inputs were set at a communication point when the model has direct feedthrough).
    fn compute_outputs(&mut self, values: &mut Values, time: f64, ctx: &Context) -> ModelResult;
    /// Leave initialization mode: parameters are final from here on.
    fn exit_initialization(&mut self, values: &mut Values, time: f64, ctx: &Context) -> ModelResult;
    /// Advance from `time` by `step` (> 0) and leave the outputs valid at `time + step`.
    fn do_step(&mut self, values: &mut Values, time: f64, step: f64, ctx: &Context) -> ModelResult;

    /// Check a model state read back by fmi2DeSerializeFMUstate against its values before it
    /// is used (a state from another build or a corrupted buffer must not reach a panic). It
    /// must check every size it will allocate from before allocating.
    fn validate_state(&self, _values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// Whether the outputs at a communication point depend on the inputs set at that point
    /// (then a getter after fmi2Set* recomputes them); false: they change only in fmi2DoStep.
    /// At most what [`ModelInfo::feedthrough`] declares.
    fn direct_feedthrough(&self, _values: &Values) -> bool {
        !Self::info().feedthrough.is_empty()
    }

    /// The master read these outputs (after they were brought up to date): a model with direct
    /// feedthrough can tell which of the values it computed reached the master.
    fn outputs_read(&mut self, _vrs: &[u32]) {}

    /// Show in the outputs, for masters that drop statuses, that a step or the initialization
    /// was refused ([`Failure::Refused`]: the outputs the master holds stay valid) or that the
    /// instance entered the error or fatal state ([`Failure::Failed`]: no output is valid).
    fn publish_failure(&mut self, _values: &mut Values, _failure: Failure) {}

    /// The model description generated from [`Model::info`] and [`Model::variables`].
    fn description_xml() -> String {
        crate::description::model_description(Self::info(), Self::variables())
    }
}

/// The instance states of FMI 2.0 Co-Simulation (section 4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepFailed => "stepFailed",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
}

/// The states in which each group of functions may be called.
pub mod allowed {
    use super::State::{self, *};
    pub const ANY: &[State] = &[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error, Fatal];
    pub const ANY_BUT_FATAL: &[State] = &[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error];
    pub const SETUP: &[State] = &[Instantiated];
    pub const EXIT_INIT: &[State] = &[InitializationMode];
    pub const TERMINATE: &[State] = &[StepComplete, StepFailed];
    pub const GET: &[State] = &[InitializationMode, StepComplete, StepFailed, Terminated, Error];
    pub const SET: &[State] = &[Instantiated, InitializationMode, StepComplete];
    pub const STEP: &[State] = &[StepComplete];
    pub const STATUS: &[State] = &[StepComplete, StepFailed, Terminated];
    pub const DERIVATIVES: &[State] = &[InitializationMode, StepComplete];
}

/// Everything that fmi2GetFMUstate saves: enough to continue bit for bit.
#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    pub state: State,
    pub time: f64,
    pub values: Values,
    pub outputs_stale: bool,
    pub parameters_changed: bool,
    pub model: M,
}

/// Relative tolerance for "this step starts where the last one ended", relative to
/// max(|t|, 1 s): independent of the step size, so that a huge step cannot widen it.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// The most internal steps (controller samples, plant integration substeps) one fmi2DoStep
/// may run: a longer communication step is refused with a message instead of keeping the
/// host busy for minutes (1e5 samples of the controller take about 30 s).
pub const MAX_INTERNAL_STEPS: u64 = 100_000;

/// Version of the serialized FMU state format (fmi2SerializeFMUstate): header, values, rest.
pub const STATE_FORMAT_VERSION: u32 = 2;

/// What a serialized state starts with, read and checked before anything else is decoded.
#[derive(Serialize, Deserialize)]
struct StateHeader {
    /// b"mfosc-state".
    magic: [u8; 11],
    format: u32,
    model_identifier: String,
    guid: String,
    /// The number of variables of each kind in the values that follow.
    variables: u32,
}

const STATE_MAGIC: [u8; 11] = *b"mfosc-state";

/// The part of a snapshot after its values.
#[derive(Serialize, Deserialize)]
struct SnapshotRest<M> {
    state: State,
    time: f64,
    outputs_stale: bool,
    parameters_changed: bool,
    model: M,
}

pub struct Instance<M: Model> {
    pub state: State,
    pub logger: Logger,
    pub values: Values,
    pub model: M,
    pub time: f64,
    pub stop_time: Option<f64>,
    /// Outputs must be recomputed before they are read (inputs or parameters changed).
    outputs_stale: bool,
    parameters_changed: bool,
}

/// A call refused before it reached the model: logged, returned as fmi2Error, state unchanged.
#[derive(Debug, thiserror::Error)]
pub enum CallError {
    #[error("{function}: unknown value reference {vr}")]
    UnknownVr { function: &'static str, vr: u32 },
    #[error("{function}: value reference {vr} ({name}) is not of this type")]
    WrongType { function: &'static str, vr: u32, name: String },
    #[error("{function}: {name} (causality {causality}, variability {variability}) cannot be set in state {state}")]
    NotSettable { function: &'static str, name: String, causality: &'static str, variability: &'static str, state: &'static str },
    #[error("{function}: {name} = {value} is not a finite number")]
    NotFinite { function: &'static str, name: String, value: f64 },
    #[error("{function}: {name} = {value} is outside [{min}, {max}]")]
    OutOfRange { function: &'static str, name: String, value: String, min: String, max: String },
    #[error("{0}")]
    Invalid(String),
}

/// Whether the instance is past initialization: its fixed parameters are final.
fn initialized(state: State) -> bool {
    matches!(state, State::StepComplete | State::StepFailed | State::Terminated | State::Error | State::Fatal)
}

impl<M: Model> Instance<M> {
    pub fn new(logger: Logger) -> Self {
        Instance {
            state: State::Instantiated,
            logger,
            values: M::variables().start_values(),
            model: M::new(),
            time: 0.0,
            stop_time: None,
            outputs_stale: true,
            parameters_changed: true,
        }
    }

    pub fn log_error(&self, message: &str) {
        self.logger.log(LogStatus::Error, "", message);
    }

    pub fn log_event(&self, message: &str) {
        self.logger.log(LogStatus::Ok, "logEvents", message);
    }

    /// Map a model callback's result to a status, moving to error or fatal state on failure;
    /// a success that left a non-finite Real output is an error too (named in the message).
    /// `shows_refusal`: a refusal shows in the outputs too (a step or the initialization that
    /// did not happen).
    fn finish(&mut self, function: &str, result: ModelResult, shows_refusal: bool) -> LogStatus {
        let result = result.and_then(|status| match self.non_finite_output() {
            Some((name, x)) => Err(ModelError::error(format!(
                "{function}: output {name} = {x} is not finite (the parameters or inputs drove the computation out of range)"
            ))),
            None => Ok(status),
        });
        match result {
            Ok(StepStatus::Ok) => LogStatus::Ok,
            Ok(StepStatus::Warning) => LogStatus::Warning,
            Ok(StepStatus::Discard) => {
                self.state = State::StepFailed;
                LogStatus::Discard
            }
            Err(e) => {
                let status = if e.severity == Severity::Fatal { LogStatus::Fatal } else { LogStatus::Error };
                self.logger.log(status, "", &e.message);
                match e.severity {
                    Severity::Refused => {}
                    Severity::Error => self.state = State::Error,
                    Severity::Fatal => self.state = State::Fatal,
                }
                match e.severity {
                    Severity::Refused if shows_refusal => self.model.publish_failure(&mut self.values, Failure::Refused),
                    Severity::Refused => {}
                    Severity::Error | Severity::Fatal => self.model.publish_failure(&mut self.values, Failure::Failed),
                }
                status
            }
        }
    }

    /// The first Real output that is not finite, if any.
    fn non_finite_output(&self) -> Option<(&'static str, f64)> {
        M::variables().scalars.iter().filter(|s| s.decl.causality == Causality::Output && s.kind() == Kind::Real).find_map(|s| {
            let x = self.values.real[s.vr as usize];
            (!x.is_finite()).then_some((s.name.as_str(), x))
        })
    }

    /// Mark the instance failed from outside a model callback (a panic caught at the boundary).
    pub fn fail_fatal(&mut self) {
        self.state = State::Fatal;
        self.model.publish_failure(&mut self.values, Failure::Failed);
    }

    /// Show a refusal by the state check in the outputs (fmi2DoStep or
    /// fmi2ExitInitializationMode called in a state that does not allow it).
    pub fn show_refusal(&mut self) {
        self.model.publish_failure(&mut self.values, Failure::Refused);
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Result<(), CallError> {
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(CallError::Invalid(format!("fmi2SetupExperiment: tolerance {tol} must be finite and > 0")));
            }
        }
        if !start_time.is_finite() {
            return Err(CallError::Invalid(format!("fmi2SetupExperiment: startTime {start_time} is not finite")));
        }
        if let Some(stop) = stop_time {
            if !stop.is_finite() || stop < start_time {
                return Err(CallError::Invalid(format!(
                    "fmi2SetupExperiment: stopTime {stop} must be finite and not before startTime {start_time}"
                )));
            }
        }
        self.time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> LogStatus {
        self.state = State::InitializationMode;
        self.log_event(&format!("entered initialization mode at t = {}", self.time));
        LogStatus::Ok
    }

    /// Recompute the outputs if inputs or parameters changed since they were last computed.
    fn refresh_outputs(&mut self) -> LogStatus {
        // Without direct feedthrough, outputs between steps come from the last doStep alone.
        let due = match self.state {
            State::InitializationMode => true,
            State::StepComplete => self.model.direct_feedthrough(&self.values),
            _ => false,
        };
        if !self.outputs_stale || !due {
            return LogStatus::Ok;
        }
        let ctx = Context { logger: &self.logger, parameters_changed: self.parameters_changed };
        let result = self.model.compute_outputs(&mut self.values, self.time, &ctx);
        if result.is_ok() {
            self.outputs_stale = false;
            self.parameters_changed = false;
        }
        self.finish("computing the outputs", result, false)
    }

    pub fn exit_initialization(&mut self) -> LogStatus {
        let ctx = Context { logger: &self.logger, parameters_changed: self.parameters_changed };
        let result = self.model.exit_initialization(&mut self.values, self.time, &ctx);
        if result.is_ok() {
            self.parameters_changed = false;
            self.outputs_stale = false;
        }
        let status = self.finish("fmi2ExitInitializationMode", result, true);
        if status <= LogStatus::Warning {
            self.state = State::StepComplete;
            self.log_event(&format!("initialized at t = {}", self.time));
        }
        status
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> Result<LogStatus, CallError> {
        let refused = self.check_step(current, step);
        if refused.is_err() {
            // A master that drops the status still sees that the step did not happen.
            self.model.publish_failure(&mut self.values, Failure::Refused);
            return refused.map(|_| LogStatus::Error);
        }
        // The model chooses the sample it commits (src/fmu.rs: the one it published with
        // one-sample delay, the one the master read first with direct feedthrough).
        let ctx = Context { logger: &self.logger, parameters_changed: self.parameters_changed };
        let result = self.model.do_step(&mut self.values, self.time, step, &ctx);
        let status = self.finish("fmi2DoStep", result, true);
        // Time advances only over a step that happened (finish also fails a step that left a
        // non-finite output); a discarded step reached its end too.
        if status < LogStatus::Error {
            self.time += step;
            self.outputs_stale = self.model.direct_feedthrough(&self.values);
            self.parameters_changed = false;
        }
        Ok(status)
    }

    /// Refuse a step that is not positive and finite, does not start where the last one ended,
    /// or goes beyond the stop time.
    fn check_step(&self, current: f64, step: f64) -> Result<(), CallError> {
        if !step.is_finite() || step <= 0.0 {
            return Err(CallError::Invalid(format!("fmi2DoStep: communicationStepSize {step} must be positive and finite")));
        }
        let scale = self.time.abs().max(1.0);
        if !current.is_finite() || (current - self.time).abs() > TIME_TOLERANCE * scale {
            return Err(CallError::Invalid(format!(
                "fmi2DoStep: currentCommunicationPoint {current} is not where the last step ended ({}); \
                 this FMU does not roll back without fmi2SetFMUstate",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time {
            if current + step > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return Err(CallError::Invalid(format!(
                    "fmi2DoStep: the step to {} goes beyond stopTime = {stop} set in fmi2SetupExperiment",
                    current + step
                )));
            }
        }
        Ok(())
    }

    pub fn terminate(&mut self) -> LogStatus {
        self.state = State::Terminated;
        self.log_event(&format!("terminated at t = {}", self.time));
        LogStatus::Ok
    }

    pub fn reset(&mut self) -> LogStatus {
        self.state = State::Instantiated;
        self.values = M::variables().start_values();
        self.model = M::new();
        self.time = 0.0;
        self.stop_time = None;
        self.outputs_stale = true;
        self.parameters_changed = true;
        self.log_event("reset to the instantiated state");
        LogStatus::Ok
    }

    fn lookup(
        &self,
        function: &'static str,
        vr: u32,
        kind: Kind,
    ) -> Result<&'static crate::variables::ScalarVariable, CallError> {
        let v = M::variables().get(vr).ok_or(CallError::UnknownVr { function, vr })?;
        if v.kind() != kind {
            return Err(CallError::WrongType { function, vr, name: v.name.clone() });
        }
        Ok(v)
    }

    /// Read values; `out[k]` receives the value of `vrs[k]`. A Real that is not finite (an
    /// output of a computation that failed) is never delivered: the call is refused.
    pub fn get<T: Copy>(
        &mut self,
        function: &'static str,
        kind: Kind,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Values, usize) -> T,
    ) -> Result<LogStatus, CallError> {
        for &vr in vrs {
            self.lookup(function, vr, kind)?;
        }
        let status = self.refresh_outputs();
        if kind == Kind::Real {
            if let Some(&vr) = vrs.iter().find(|&&vr| !self.values.real[vr as usize].is_finite()) {
                let name = &M::variables().scalars[vr as usize].name;
                return Err(CallError::Invalid(format!(
                    "{function}: {name} has no finite value (state {}: the computation that set it failed)",
                    self.state.name()
                )));
            }
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = read(&self.values, vr as usize);
        }
        if status <= LogStatus::Warning {
            self.model.outputs_read(vrs);
        }
        Ok(status)
    }

    /// Check that a variable may be set now (FMI 2.0, section 4.2.4 and table 2.2.7).
    fn check_settable(&self, function: &'static str, v: &crate::variables::ScalarVariable) -> Result<(), CallError> {
        let d = &v.decl;
        let ok = match (d.causality, d.variability, self.state) {
            (_, Variability::Constant, _) => false,
            (Causality::Parameter, Variability::Fixed, State::Instantiated | State::InitializationMode) => true,
            (
                Causality::Parameter,
                Variability::Tunable,
                State::Instantiated | State::InitializationMode | State::StepComplete,
            ) => true,
            (Causality::Input, _, State::Instantiated | State::InitializationMode | State::StepComplete) => true,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(CallError::NotSettable {
                function,
                name: v.name.clone(),
                causality: d.causality.name(),
                variability: d.variability.name(),
                state: self.state.name(),
            })
        }
    }

    /// Set Real values: all are checked (settable, finite, within min/max) before any is stored.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        const F: &str = "fmi2SetReal";
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.lookup(F, vr, Kind::Real)?;
            self.check_settable(F, v)?;
            if !x.is_finite() {
                return Err(CallError::NotFinite { function: F, name: v.name.clone(), value: x });
            }
            if let Type::Real { min, max, .. } = v.decl.ty {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return Err(CallError::OutOfRange {
                        function: F,
                        name: v.name.clone(),
                        value: x.to_string(),
                        min: min.map_or("-inf".into(), |m| m.to_string()),
                        max: max.map_or("inf".into(), |m| m.to_string()),
                    });
                }
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.values.real[vr as usize] = x;
            self.mark_changed(vr);
        }
        Ok(())
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        const F: &str = "fmi2SetInteger";
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.lookup(F, vr, Kind::Integer)?;
            self.check_settable(F, v)?;
            let range = match v.decl.ty {
                Type::Integer { min, max, .. } => (min, max),
                Type::Enumeration { ty, .. } if !ty.contains(x) => {
                    return Err(CallError::Invalid(format!(
                        "{F}: {} = {x} is not an item of enumeration {} ({})",
                        v.name,
                        ty.name,
                        ty.items.iter().map(|(n, k, _)| format!("{n}={k}")).collect::<Vec<_>>().join(", ")
                    )))
                }
                _ => (None, None),
            };
            if range.0.is_some_and(|m| x < m) || range.1.is_some_and(|m| x > m) {
                return Err(CallError::OutOfRange {
                    function: F,
                    name: v.name.clone(),
                    value: x.to_string(),
                    min: range.0.map_or("-inf".into(), |m| m.to_string()),
                    max: range.1.map_or("inf".into(), |m| m.to_string()),
                });
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.values.integer[vr as usize] = x;
            self.mark_changed(vr);
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        const F: &str = "fmi2SetBoolean";
        for &vr in vrs {
            let v = self.lookup(F, vr, Kind::Boolean)?;
            self.check_settable(F, v)?;
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.values.boolean[vr as usize] = x;
            self.mark_changed(vr);
        }
        Ok(())
    }

    fn mark_changed(&mut self, vr: u32) {
        self.outputs_stale = true;
        if M::variables().get(vr).is_some_and(|v| v.decl.causality == Causality::Parameter) {
            self.parameters_changed = true;
        }
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            state: self.state,
            time: self.time,
            values: self.values.clone(),
            outputs_stale: self.outputs_stale,
            parameters_changed: self.parameters_changed,
            model: self.model.clone(),
        }
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.state = s.state;
        self.time = s.time;
        self.values = s.values.clone();
        self.outputs_stale = s.outputs_stale;
        self.parameters_changed = s.parameters_changed;
        self.model = s.model.clone();
    }

    /// The serialized state: a header (format version, model identifier, GUID, number of
    /// variables), the values, the rest of the snapshot, each postcard-encoded, then their
    /// 64-bit FNV-1a checksum.
    pub fn serialize(s: &Snapshot<M>) -> Result<Vec<u8>, CallError> {
        let fail = |e: postcard::Error| CallError::Invalid(format!("fmi2SerializeFMUstate: {e}"));
        let info = M::info();
        let header = StateHeader {
            magic: STATE_MAGIC,
            format: STATE_FORMAT_VERSION,
            model_identifier: info.model_identifier.to_string(),
            guid: info.guid(M::variables()),
            variables: M::variables().len() as u32,
        };
        let rest = SnapshotRest {
            state: s.state,
            time: s.time,
            outputs_stale: s.outputs_stale,
            parameters_changed: s.parameters_changed,
            model: s.model.clone(),
        };
        let mut bytes = postcard::to_stdvec(&header).map_err(fail)?;
        bytes.extend(postcard::to_stdvec(&s.values).map_err(fail)?);
        bytes.extend(postcard::to_stdvec(&rest).map_err(fail)?);
        let sum = checksum(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        Ok(bytes)
    }

    /// Read a serialized state back, in time proportional to its length: the checksum, the
    /// header (another FMU's or another build's state is named and refused), the values (their
    /// number and, once this instance is initialized, its fixed parameters must match), then
    /// the model, which checks its own sizes before it allocates from them.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, CallError> {
        const F: &str = "fmi2DeSerializeFMUstate";
        let corrupt = |why: &str| CallError::Invalid(format!("{F}: not a valid state of this FMU ({why})"));
        if bytes.len() < 8 {
            return Err(corrupt("too short"));
        }
        let (payload, sum) = bytes.split_at(bytes.len() - 8);
        if checksum(payload).to_le_bytes() != sum {
            return Err(corrupt("checksum mismatch: truncated or corrupted"));
        }
        let (header, rest): (StateHeader, _) =
            postcard::take_from_bytes(payload).map_err(|e| corrupt(&format!("header: {e}")))?;
        if header.magic != STATE_MAGIC {
            return Err(corrupt("it does not start with an mfosc state header"));
        }
        if header.format != STATE_FORMAT_VERSION {
            return Err(corrupt(&format!("format version {} where this build reads {STATE_FORMAT_VERSION}", header.format)));
        }
        let info = M::info();
        let guid = info.guid(M::variables());
        if header.model_identifier != info.model_identifier || header.guid != guid {
            return Err(CallError::Invalid(format!(
                "{F}: the state belongs to {} {}, not to this FMU ({} {guid})",
                header.model_identifier, header.guid, info.model_identifier
            )));
        }
        let n = M::variables().len();
        if header.variables as usize != n {
            return Err(corrupt(&format!("{} variables where this FMU has {n}", header.variables)));
        }
        let (values, rest): (Values, _) = postcard::take_from_bytes(rest).map_err(|e| corrupt(&format!("values: {e}")))?;
        if values.real.len() != n || values.integer.len() != n || values.boolean.len() != n {
            return Err(corrupt("wrong number of values"));
        }
        if let Some(s) = values.real.iter().zip(&M::variables().scalars).find(|(x, s)| s.kind() == Kind::Real && !x.is_finite()) {
            return Err(corrupt(&format!("{} = {} is not finite", s.1.name, s.0)));
        }
        let rest: SnapshotRest<M> = postcard::from_bytes(rest).map_err(|e| corrupt(&e.to_string()))?;
        if initialized(self.state) && initialized(rest.state) {
            if let Some(name) = self.differing_fixed_parameter(&values) {
                return Err(CallError::Invalid(format!(
                    "{F}: the state was saved with another value of the fixed parameter {name} than this instance's; \
                     fixed parameters cannot change after initialization (fmi2Reset, set the parameters, then restore)"
                )));
            }
        }
        if !rest.time.is_finite() {
            return Err(corrupt("its time is not finite"));
        }
        rest.model.validate_state(&values).map_err(|e| corrupt(&e))?;
        Ok(Snapshot {
            state: rest.state,
            time: rest.time,
            values,
            outputs_stale: rest.outputs_stale,
            parameters_changed: rest.parameters_changed,
            model: rest.model,
        })
    }

    /// The first fixed parameter whose value in `other` differs from this instance's.
    fn differing_fixed_parameter(&self, other: &Values) -> Option<&'static str> {
        M::variables()
            .scalars
            .iter()
            .filter(|s| s.decl.causality == Causality::Parameter && s.decl.variability == Variability::Fixed)
            .find(|s| {
                let i = s.vr as usize;
                match s.kind() {
                    Kind::Real => self.values.real[i].to_bits() != other.real[i].to_bits(),
                    Kind::Integer => self.values.integer[i] != other.integer[i],
                    Kind::Boolean => self.values.boolean[i] != other.boolean[i],
                }
            })
            .map(|s| s.name.as_str())
    }
}

fn checksum(bytes: &[u8]) -> u64 {
    crate::description::fnv1a64(bytes, crate::description::FNV_OFFSET)
}
