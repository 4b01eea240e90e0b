//! The glue with a toy model, through the same generic functions the exported symbols call:
//! the state machine, argument checks, panics caught at the boundary, FMU state round trips.

use mfosc_fmi2::export as glue;
use mfosc_fmi2::sys::*;
use mfosc_fmi2::variables::{Block, Causality, Declaration, Type, Variability};
use mfosc_fmi2::{Context, DefaultExperiment, Model, ModelError, ModelInfo, ModelResult, StepStatus, TableCell, Values};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::ptr::{null, null_mut};

const GAIN: Block = Block::scalar(0);
const U: Block = Block::scalar(1);
const Y: Block = Block::scalar(2);
const COUNT: Block = Block::scalar(3);
const PANIC_AT: Block = Block::scalar(4);

/// y = gain * u + steps; panics in the step whose index equals panic_at.
#[derive(Clone, Serialize, Deserialize)]
struct Toy {
    steps: i32,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "Toy",
    model_identifier: "Toy",
    description: "test model",
    version: "1",
    log_categories: &[],
    verbose_log_categories: &[],
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
    feedthrough: &[("y", &["u"])],
    enum_types: &[],
};

const DECLS: &[Declaration] = &[
    Declaration {
        name: "gain",
        block: GAIN,
        ty: Type::Real { start: Some(Cow::Borrowed(&[2.0])), min: Some(0.0), max: None, unit: None },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        description: Cow::Borrowed(""),
    },
    Declaration {
        name: "u",
        block: U,
        ty: Type::Real { start: Some(Cow::Borrowed(&[0.0])), min: None, max: None, unit: None },
        causality: Causality::Input,
        variability: Variability::Continuous,
        description: Cow::Borrowed(""),
    },
    Declaration {
        name: "y",
        block: Y,
        ty: Type::Real { start: None, min: None, max: None, unit: None },
        causality: Causality::Output,
        variability: Variability::Discrete,
        description: Cow::Borrowed(""),
    },
    Declaration {
        name: "count",
        block: COUNT,
        ty: Type::Integer { start: None, min: None, max: None },
        causality: Causality::Output,
        variability: Variability::Discrete,
        description: Cow::Borrowed(""),
    },
    Declaration {
        name: "panic_at",
        block: PANIC_AT,
        ty: Type::Integer { start: Some(Cow::Borrowed(&[-1])), min: None, max: None },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        description: Cow::Borrowed(""),
    },
];

impl Model for Toy {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn declarations() -> Cow<'static, [Declaration]> {
        Cow::Borrowed(DECLS)
    }
    fn table_cell() -> &'static TableCell {
        static T: TableCell = TableCell::new();
        &T
    }
    fn new() -> Self {
        Toy { steps: 0 }
    }
    fn compute_outputs(&mut self, v: &mut Values, _t: f64, _ctx: &Context) -> ModelResult {
        v.set_r(Y, v.r(GAIN) * v.r(U) + f64::from(self.steps));
        v.set_i(COUNT, self.steps);
        Ok(StepStatus::Ok)
    }
    fn exit_initialization(&mut self, v: &mut Values, t: f64, ctx: &Context) -> ModelResult {
        self.compute_outputs(v, t, ctx)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, _h: f64, _ctx: &Context) -> ModelResult {
        if v.i(PANIC_AT) == self.steps {
            panic!("deliberate panic at step {}", self.steps);
        }
        if v.r(U) < -100.0 {
            return Err(ModelError::error("u below -100"));
        }
        self.steps += 1;
        Ok(StepStatus::Ok)
    }
}

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;
const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

fn instantiate(cb: &fmi2CallbackFunctions) -> fmi2Component {
    let guid = std::ffi::CString::new(INFO.guid(Toy::variables())).unwrap();
    unsafe { glue::instantiate::<Toy>(c"toy".as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr(), null(), cb, 0, 0) }
}

fn init(c: fmi2Component) {
    unsafe {
        assert_eq!(glue::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(glue::enter_initialization_mode::<Toy>(c), OK);
        assert_eq!(glue::exit_initialization_mode::<Toy>(c), OK);
    }
}

fn get_y(c: fmi2Component) -> (fmi2Status, f64) {
    let mut y = f64::NAN;
    let s = unsafe { glue::get_real::<Toy>(c, &Y.vr, 1, &mut y) };
    (s, y)
}

#[test]
fn guid_and_type_are_checked_at_instantiation() {
    let cb = callbacks();
    let c =
        unsafe { glue::instantiate::<Toy>(c"toy".as_ptr(), fmi2Type_fmi2CoSimulation, c"{wrong}".as_ptr(), null(), &cb, 0, 0) };
    assert!(c.is_null());
    let guid = std::ffi::CString::new(INFO.guid(Toy::variables())).unwrap();
    let c = unsafe { glue::instantiate::<Toy>(c"toy".as_ptr(), fmi2Type_fmi2ModelExchange, guid.as_ptr(), null(), &cb, 0, 0) };
    assert!(c.is_null());
    let c = unsafe { glue::instantiate::<Toy>(c"toy".as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr(), null(), null(), 0, 0) };
    assert!(c.is_null());
}

#[test]
fn feedthrough_outputs_follow_inputs_and_steps() {
    let cb = callbacks();
    let c = instantiate(&cb);
    init(c);
    unsafe {
        assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &3.0), OK);
        assert_eq!(get_y(c), (OK, 6.0));
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), OK);
        assert_eq!(get_y(c), (OK, 7.0));
        // Not where the last step ended.
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), ERROR);
        assert_eq!(glue::do_step::<Toy>(c, 0.1, -0.1, 1), ERROR);
        assert_eq!(glue::do_step::<Toy>(c, 0.1, 0.1, 1), OK);
        // NaN refused, value unchanged; fixed parameter refused after initialization.
        assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &f64::NAN), ERROR);
        assert_eq!(glue::set_real::<Toy>(c, &GAIN.vr, 1, &1.0), ERROR);
        assert_eq!(get_y(c), (OK, 8.0));
        // Unknown and wrongly typed value references, NULL arrays.
        assert_eq!(glue::get_real::<Toy>(c, &99, 1, &mut 0.0), ERROR);
        assert_eq!(glue::get_real::<Toy>(c, &COUNT.vr, 1, &mut 0.0), ERROR);
        assert_eq!(glue::get_real::<Toy>(c, null(), 1, &mut 0.0), ERROR);
        assert_eq!(glue::get_real::<Toy>(c, null(), 0, null_mut()), OK);
        glue::free_instance::<Toy>(c);
    }
}

#[test]
fn a_panic_is_caught_and_reported_as_fatal() {
    let cb = callbacks();
    let c = instantiate(&cb);
    unsafe {
        assert_eq!(glue::set_integer::<Toy>(c, &PANIC_AT.vr, 1, &1), OK);
        init(c);
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), OK);
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let s = glue::do_step::<Toy>(c, 0.1, 0.1, 1);
        std::panic::set_hook(hook);
        assert_eq!(s, FATAL);
        // After a fatal error every call is refused, but the instance can still be freed.
        assert_eq!(get_y(c).0, ERROR);
        assert_eq!(glue::reset::<Toy>(c), ERROR);
        glue::free_instance::<Toy>(c);
    }
}

#[test]
fn a_model_error_moves_to_the_error_state_and_reset_recovers() {
    let cb = callbacks();
    let c = instantiate(&cb);
    init(c);
    unsafe {
        assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &-200.0), OK);
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), ERROR);
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), ERROR, "no stepping in the error state");
        assert_eq!(get_y(c).0, OK, "values are still readable in the error state");
        assert_eq!(glue::reset::<Toy>(c), OK);
        init(c);
        assert_eq!(get_y(c), (OK, 0.0));
        glue::free_instance::<Toy>(c);
    }
}

#[test]
fn fmu_state_round_trips_bit_for_bit_and_across_instances() {
    let cb = callbacks();
    let (a, b) = (instantiate(&cb), instantiate(&cb));
    init(a);
    init(b);
    unsafe {
        for k in 0..5 {
            assert_eq!(glue::set_real::<Toy>(a, &U.vr, 1, &(k as f64 * 0.3)), OK);
            assert_eq!(glue::do_step::<Toy>(a, k as f64 * 0.1, 0.1, 0), OK);
        }
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(glue::get_fmu_state::<Toy>(a, &mut s), OK);
        let mut size = 0usize;
        assert_eq!(glue::serialized_fmu_state_size::<Toy>(a, s, &mut size), OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(glue::serialize_fmu_state::<Toy>(a, s, bytes.as_mut_ptr(), size - 1), ERROR, "buffer too small");
        assert_eq!(glue::serialize_fmu_state::<Toy>(a, s, bytes.as_mut_ptr(), size), OK);
        let run = |c: fmi2Component| {
            let mut ys = Vec::new();
            for k in 5..10 {
                assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &(k as f64 * 0.3)), OK);
                assert_eq!(glue::do_step::<Toy>(c, k as f64 * 0.1, 0.1, 0), OK);
                ys.push(get_y(c).1.to_bits());
            }
            ys
        };
        let first = run(a);
        assert_eq!(glue::set_fmu_state::<Toy>(a, s), OK);
        assert_eq!(run(a), first, "rolled back and re-run: identical bits");
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(glue::deserialize_fmu_state::<Toy>(b, bytes.as_ptr(), size, &mut s2), OK);
        assert_eq!(glue::set_fmu_state::<Toy>(b, s2), OK);
        assert_eq!(run(b), first, "deserialized into another instance: identical bits");
        // Garbage and truncated buffers are refused.
        assert_eq!(glue::deserialize_fmu_state::<Toy>(b, bytes.as_ptr(), size / 2, &mut s2), ERROR);
        let junk = vec![0x5a as fmi2Byte; size];
        let mut s3: fmi2FMUstate = null_mut();
        assert_eq!(glue::deserialize_fmu_state::<Toy>(b, junk.as_ptr(), size, &mut s3), ERROR);
        assert!(s3.is_null());
        // A state belongs to the instance that made it: another instance refuses it unread.
        assert_eq!(glue::set_fmu_state::<Toy>(b, s), ERROR);
        let mut foreign = s;
        assert_eq!(glue::free_fmu_state::<Toy>(b, &mut foreign), ERROR);
        assert_eq!(foreign, s, "a refused free leaves the pointer");
        for (c, mut st) in [(a, s), (b, s2)] {
            assert_eq!(glue::free_fmu_state::<Toy>(c, &mut st), OK);
            assert!(st.is_null());
            assert_eq!(glue::free_fmu_state::<Toy>(c, &mut st), OK, "freeing a NULL state is harmless");
        }
        // States still allocated are freed with their instance (valgrind: tests/test_memory.py).
        let mut kept: fmi2FMUstate = null_mut();
        assert_eq!(glue::get_fmu_state::<Toy>(a, &mut kept), OK);
        glue::free_instance::<Toy>(a);
        glue::free_instance::<Toy>(b);
    }
}

#[test]
fn calls_in_the_wrong_state_are_refused_and_harmless() {
    let cb = callbacks();
    let c = instantiate(&cb);
    unsafe {
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), ERROR);
        assert_eq!(get_y(c).0, ERROR, "no outputs before initialization");
        assert_eq!(glue::exit_initialization_mode::<Toy>(c), ERROR);
        assert_eq!(glue::terminate::<Toy>(c), ERROR);
        init(c);
        assert_eq!(glue::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!(glue::terminate::<Toy>(c), OK);
        assert_eq!(glue::do_step::<Toy>(c, 0.0, 0.1, 1), ERROR);
        assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &1.0), ERROR, "no inputs after termination");
        assert_eq!(get_y(c).0, OK);
        glue::free_instance::<Toy>(c);
        // NULL components.
        assert_eq!(glue::do_step::<Toy>(null_mut(), 0.0, 0.1, 1), ERROR);
        glue::free_instance::<Toy>(null_mut());
    }
}

#[test]
fn non_finite_outputs_are_an_error_and_are_never_delivered() {
    let cb = callbacks();
    let c = instantiate(&cb);
    init(c);
    unsafe {
        // y = gain u overflows: the computation fails, the instance is in the error state.
        assert_eq!(glue::set_real::<Toy>(c, &U.vr, 1, &1e308), OK);
        assert_eq!(get_y(c).0, ERROR);
        assert_eq!(get_y(c).0, ERROR, "the non-finite value is not delivered in the error state either");
        let mut gain = 0.0;
        assert_eq!(glue::get_real::<Toy>(c, &GAIN.vr, 1, &mut gain), OK, "finite values stay readable");
        assert_eq!(gain, 2.0);
        assert_eq!(glue::reset::<Toy>(c), OK);
        glue::free_instance::<Toy>(c);
    }
}

#[test]
fn the_communication_point_check_does_not_widen_with_the_step() {
    let cb = callbacks();
    let c = instantiate(&cb);
    init(c);
    unsafe {
        assert_eq!(glue::do_step::<Toy>(c, 5.0, 1e300, 1), ERROR, "t = 5 is not where the last step ended (0)");
        assert_eq!(glue::do_step::<Toy>(c, 1e-12, 0.1, 1), OK, "rounding of the communication point is accepted");
        glue::free_instance::<Toy>(c);
    }
}

#[test]
fn setup_experiment_refuses_non_finite_times_and_tolerances() {
    let cb = callbacks();
    let c = instantiate(&cb);
    unsafe {
        for (tol_defined, tol, start, stop_defined, stop) in [
            (1, f64::NAN, 0.0, 0, 0.0),
            (1, f64::INFINITY, 0.0, 0, 0.0),
            (1, 0.0, 0.0, 0, 0.0),
            (0, 0.0, f64::NAN, 0, 0.0),
            (0, 0.0, 0.0, 1, f64::INFINITY),
        ] {
            assert_eq!(
                glue::setup_experiment::<Toy>(c, tol_defined, tol, start, stop_defined, stop),
                ERROR,
                "{tol} {start} {stop}"
            );
        }
        assert_eq!(glue::setup_experiment::<Toy>(c, 0, f64::NAN, 0.0, 0, f64::NAN), OK, "undefined values are not read");
        glue::free_instance::<Toy>(c);
    }
}
