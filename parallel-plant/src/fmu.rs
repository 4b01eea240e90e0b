//! The plant as an FMI model: parameters in, one RK4-integrated communication step at a time.
//!
//! Sampling convention (as `Planar2RArm`'s, docs/design.md "Sampling"): the actuator forces
//! are held over each step [t, t + h); the outputs at t + h are the state at the end of the
//! step, with qddot_a, tau_g, f and tau_p evaluated under the forces held during it. No output
//! depends directly on the input set at the same communication point (ModelStructure
//! `dependencies=""`), except in initialization mode, where they are evaluated under the
//! current input.
//!
//! A start pose the plant cannot evaluate (a leg of length 0, a type II singularity) is
//! refused at initialization, so that `x_start` can be corrected; a step that reaches one
//! fails (the error state), with a message naming the pose.

use crate::dynamics::{self, PoseError, RprParameters, RprState, Wall};
use crate::variables::*;
use mfosc_fmi2::{Block, Context, Declaration, Model, ModelError, ModelInfo, ModelResult, StepStatus, TableCell, Values};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use urdf_arm::{gaussian, plan_substeps};

pub static INFO: ModelInfo = urdf_arm::model::plant_info(
    "Planar3RPR",
    "Rigid 3-RPR planar parallel manipulator (thesis Section 5.2) with payload, load change, gravity, joint friction and springs, sensor noise and a contact wall",
);

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Planar3RPR {
    /// The parameters (the load change applied once `loaded`); None before initialization.
    params: Option<RprParameters>,
    state: RprState,
    /// Communication steps taken: the index of the noise sample.
    steps: u64,
    /// The load change (load_time, load_factor) has been applied to `params`.
    loaded: bool,
}

fn real3(v: &Values, b: Block) -> [f64; 3] {
    let s = v.real(b);
    [s[0], s[1], s[2]]
}

impl Planar3RPR {
    /// The parameters, with the passive springs at rest at the start pose, or why they are
    /// impossible (refused: the instance stays in its state, so that a parameter can be
    /// corrected).
    fn read_parameters(v: &Values) -> Result<RprParameters, ModelError> {
        let wall = v.b(WALL_ENABLED).then(|| Wall {
            normal: v.real2(WALL_NORMAL),
            offset: v.r(WALL_OFFSET),
            stiffness: v.r(WALL_STIFFNESS),
            damping: v.r(WALL_DAMPING),
        });
        let p = RprParameters {
            base_x: real3(v, BASE_X),
            base_y: real3(v, BASE_Y),
            platform_radius: v.r(PLATFORM_RADIUS),
            platform_angles: real3(v, PLATFORM_ANGLES),
            cylinder_offset: v.r(CYLINDER_OFFSET),
            rod_offset: v.r(ROD_OFFSET),
            cylinder_mass: v.r(CYLINDER_MASS),
            cylinder_com: v.r(CYLINDER_COM),
            cylinder_inertia: v.r(CYLINDER_INERTIA),
            rod_mass: v.r(ROD_MASS),
            rod_com: v.r(ROD_COM),
            rod_inertia: v.r(ROD_INERTIA),
            platform_mass: v.r(PLATFORM_MASS),
            platform_inertia: v.r(PLATFORM_INERTIA),
            payload_mass: v.r(PAYLOAD_MASS),
            gravity: v.real2(GRAVITY),
            active_damping: v.r(ACTIVE_DAMPING),
            passive_damping: v.r(PASSIVE_DAMPING),
            passive_friction: v.r(PASSIVE_FRICTION),
            coulomb_velocity: v.r(COULOMB_VELOCITY),
            passive_stiffness: v.r(PASSIVE_STIFFNESS),
            passive_rest: [0.0; 6],
            wall,
        };
        p.validate().map_err(|e| ModelError::refused(e.to_string()))?;
        let factor = v.r(LOAD_FACTOR);
        if !(factor > 0.0 && factor.is_finite() && v.r(LOAD_TIME).is_finite()) {
            return Err(ModelError::refused(format!(
                "parameters load_factor = {factor} must be finite and > 0 and load_time = {} finite",
                v.r(LOAD_TIME)
            )));
        }
        if !(p.platform_total_mass() * factor).is_finite() || !(p.platform_inertia * factor).is_finite() {
            return Err(ModelError::refused(format!(
                "parameter load_factor = {factor} makes the platform's mass or inertia overflow"
            )));
        }
        let max_substep = v.r(MAX_SUBSTEP);
        if !(max_substep > 0.0 && max_substep.is_finite()) {
            return Err(ModelError::refused(format!("parameter max_substep must be finite and > 0, got {max_substep}")));
        }
        let start = RprState { x: real3(v, X_START).into(), xdot: real3(v, XDOT_START).into() };
        if let Some(x) = start.x.iter().chain(start.xdot.iter()).find(|x| !x.is_finite()) {
            return Err(ModelError::refused(format!("parameters x_start and xdot_start must be finite, got {x}")));
        }
        let p = p.normalized().with_rest_at(&start.x).map_err(|e| refused_start(&e))?;
        // the start must be a state the dynamics can evaluate, at rest or moving
        dynamics::rigid_body(&p, &start.x, &start.xdot).map_err(|e| refused_start(&e))?;
        Ok(p)
    }

    /// Write every output from the state, under the actuator forces `tau` (held during the
    /// last step).
    fn publish(&self, v: &mut Values, tau: &Vector3<f64>) -> Result<(), ModelError> {
        let p = self.params.as_ref().ok_or_else(|| ModelError::error("the plant is not initialized"))?;
        let m = dynamics::measure(p, &self.state, tau).map_err(|e| ModelError::error(e.to_string()))?;
        let noise = [v.r(NOISE_STD_Q), v.r(NOISE_STD_QDOT), v.r(NOISE_STD_QDDOT)];
        let seed = v.i(NOISE_SEED) as u64;
        let clean = m.q_a.iter().chain(m.qdot_a.iter()).chain(m.qddot_a.iter());
        for (k, (y, x)) in v.real_mut(Y).iter_mut().zip(clean).enumerate() {
            let std = noise[k / 3];
            *y = if std > 0.0 { x + std * gaussian(seed, self.steps, k as u64) } else { *x };
        }
        v.real_mut(X_EE).copy_from_slice(self.state.x.as_slice());
        v.real_mut(XDOT_EE).copy_from_slice(self.state.xdot.as_slice());
        v.real_mut(TAU_G).copy_from_slice(m.tau_g.as_slice());
        v.real_mut(F).copy_from_slice(m.f.as_slice());
        v.real_mut(TAU_P).copy_from_slice(m.tau_p.as_slice());
        v.real_mut(Q_P).copy_from_slice(m.q_p.as_slice());
        v.set_r(ENERGY, m.energy);
        Ok(())
    }

    fn start(&mut self, v: &Values, time: f64) -> Result<(), ModelError> {
        self.params = Some(Self::read_parameters(v)?);
        self.state = RprState { x: real3(v, X_START).into(), xdot: real3(v, XDOT_START).into() };
        self.steps = 0;
        self.loaded = false;
        self.apply_load(v, time);
        Ok(())
    }

    /// From load_time on, the platform, payload included, is load_factor times heavier (mass
    /// and inertia about E): a load change during the run, with X and Xdot continuous.
    fn apply_load(&mut self, v: &Values, time: f64) {
        let factor = v.r(LOAD_FACTOR);
        if !self.loaded && factor != 1.0 && time >= v.r(LOAD_TIME) - 1e-9 {
            if let Some(p) = &mut self.params {
                p.scale_platform(factor);
                self.loaded = true;
            }
        }
    }

    /// Advance by `step` in RK4 substeps of at most `max_substep`, forces `tau` held.
    fn advance(&mut self, v: &mut Values, time: f64, step: f64) -> Result<(), ModelError> {
        self.apply_load(v, time);
        let tau = Vector3::from(real3(v, TAU));
        let p = self.params.as_ref().ok_or_else(|| ModelError::error("fmi2DoStep before initialization"))?;
        let next = dynamics::integrate(p, &self.state, &tau, step, v.r(MAX_SUBSTEP)).map_err(|e| {
            ModelError::error(format!(
                "in the step from t = {time} (forces {:?}): {e}; the plant cannot continue",
                tau.as_slice()
            ))
        })?;
        if !next.x.iter().chain(next.xdot.iter()).all(|x| x.is_finite()) {
            return Err(ModelError::error(format!(
                "the platform's state became non-finite in the step from t = {time} (forces {:?}); the plant cannot continue",
                tau.as_slice()
            )));
        }
        self.state = next;
        self.steps += 1;
        self.publish(v, &tau)
    }
}

/// A start state the plant cannot evaluate, refused with the parameter to correct.
fn refused_start(e: &PoseError) -> ModelError {
    ModelError::refused(format!("parameter x_start: {e}"))
}

impl Model for Planar3RPR {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn declarations() -> std::borrow::Cow<'static, [Declaration]> {
        std::borrow::Cow::Borrowed(DECLARATIONS)
    }

    fn table_cell() -> &'static TableCell {
        static TABLE: TableCell = TableCell::new();
        &TABLE
    }

    fn new() -> Self {
        Planar3RPR { params: None, state: RprState { x: Vector3::zeros(), xdot: Vector3::zeros() }, steps: 0, loaded: false }
    }

    fn compute_outputs(&mut self, v: &mut Values, time: f64, _ctx: &Context) -> ModelResult {
        // Only initialization mode reaches here with changed values (no feedthrough).
        self.start(v, time)?;
        let tau = Vector3::from(real3(v, TAU));
        // in initialization mode a failure comes from the parameters or inputs: refused, so
        // that they can be corrected
        self.publish(v, &tau).map_err(|e| ModelError::refused(e.message))?;
        Ok(StepStatus::Ok)
    }

    fn exit_initialization(&mut self, v: &mut Values, time: f64, ctx: &Context) -> ModelResult {
        self.compute_outputs(v, time, ctx)
    }

    fn validate_state(&self, v: &Values) -> Result<(), String> {
        if self.state.x.iter().chain(self.state.xdot.iter()).any(|x| !x.is_finite()) {
            return Err("the platform's state is not finite".into());
        }
        let mut expected = Self::read_parameters(v).map_err(|e| e.message)?;
        let Some(p) = &self.params else { return Ok(()) };
        if self.loaded {
            expected.scale_platform(v.r(LOAD_FACTOR));
        }
        if *p != expected {
            return Err("the platform's dynamics disagree with the parameter values".into());
        }
        dynamics::rigid_body(p, &self.state.x, &self.state.xdot).map(|_| ()).map_err(|e| e.to_string())
    }

    fn do_step(&mut self, v: &mut Values, time: f64, step: f64, ctx: &Context) -> ModelResult {
        plan_substeps(step, v.r(MAX_SUBSTEP), time, ctx)?;
        self.advance(v, time, step)?;
        Ok(StepStatus::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::HOME;
    use mfosc_fmi2::export as glue;
    use mfosc_fmi2::sys::*;
    use std::ptr::{null, null_mut};

    const OK: fmi2Status = fmi2Status_fmi2OK;
    const ERROR: fmi2Status = fmi2Status_fmi2Error;

    /// One instance driven through the same functions the exported symbols call, as a host
    /// would (no logger: the messages are checked on the model below).
    struct Fmu(fmi2Component);

    impl Fmu {
        fn new() -> Fmu {
            let cb = fmi2CallbackFunctions {
                logger: None,
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: null_mut(),
            };
            let guid = std::ffi::CString::new(INFO.guid(Planar3RPR::variables())).unwrap();
            // SAFETY: valid strings and callbacks that outlive the call (the glue copies them).
            let c = unsafe {
                glue::instantiate::<Planar3RPR>(c"plant".as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr(), null(), &cb, 0, 0)
            };
            assert!(!c.is_null());
            let fmu = Fmu(c);
            // SAFETY: a live instance.
            assert_eq!(unsafe { glue::setup_experiment::<Planar3RPR>(fmu.0, 0, 0.0, 0.0, 0, 0.0) }, OK);
            fmu
        }
        fn set(&self, b: Block, values: &[f64]) -> fmi2Status {
            let vrs: Vec<u32> = (0..values.len()).map(|k| b.at(k)).collect();
            // SAFETY: arrays of the given length.
            unsafe { glue::set_real::<Planar3RPR>(self.0, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        }
        fn get(&self, b: Block) -> Vec<f64> {
            let vrs: Vec<u32> = (0..b.len).map(|k| b.at(k)).collect();
            let mut out = vec![f64::NAN; b.len];
            // SAFETY: arrays of the given length.
            let status = unsafe { glue::get_real::<Planar3RPR>(self.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
            assert_eq!(status, OK);
            out
        }
        fn enter(&self) -> fmi2Status {
            // SAFETY: a live instance.
            unsafe { glue::enter_initialization_mode::<Planar3RPR>(self.0) }
        }
        fn exit(&self) -> fmi2Status {
            // SAFETY: a live instance.
            unsafe { glue::exit_initialization_mode::<Planar3RPR>(self.0) }
        }
        fn step(&self, t: f64, h: f64) -> fmi2Status {
            // SAFETY: a live instance.
            unsafe { glue::do_step::<Planar3RPR>(self.0, t, h, 1) }
        }
        /// Initialized with `setup` applied in initialization mode.
        fn initialized(setup: impl Fn(&Fmu)) -> Fmu {
            let fmu = Fmu::new();
            assert_eq!(fmu.enter(), OK);
            setup(&fmu);
            assert_eq!(fmu.exit(), OK);
            fmu
        }
        /// `n` steps of `h` from t = 0 under constant forces; the platform poses after each.
        fn run(&self, tau: &[f64; 3], n: usize, h: f64) -> Vec<Vec<f64>> {
            assert_eq!(self.set(TAU, tau), OK);
            (0..n)
                .map(|k| {
                    assert_eq!(self.step(k as f64 * h, h), OK);
                    self.get(X_EE)
                })
                .collect()
        }
    }

    impl Drop for Fmu {
        fn drop(&mut self) {
            // SAFETY: the instance is freed once, here.
            unsafe { glue::free_instance::<Planar3RPR>(self.0) }
        }
    }

    #[test]
    fn variable_table_is_valid() {
        let table = Planar3RPR::variables();
        assert_eq!(table.len(), 84);
        assert_eq!(table.get(Y.at(0)).unwrap().name, "y[1]");
        assert_eq!(table.get(Q_P.at(5)).unwrap().name, "q_p[6]");
        assert_eq!(table.get(WALL_DAMPING.vr).unwrap().name, "wall_damping");
        // the defaults are the default robot's, its springs at rest at the home pose
        let v = table.start_values();
        let p = Planar3RPR::read_parameters(&v).unwrap();
        assert_eq!(p, RprParameters::default());
        assert_eq!(v.real(X_START), &HOME);
    }

    /// A step from the default start runs: the outputs at the home pose, at rest, with tau_g
    /// reading the forces; then 100 steps of 1 ms move the platform, X and q_a consistent.
    #[test]
    fn steps_from_the_default_start() {
        let fmu = Fmu::new();
        assert_eq!(fmu.enter(), OK);
        let tau = [20.0, -10.0, 5.0];
        assert_eq!(fmu.set(TAU, &tau), OK);
        // initialization mode: the outputs under the current input
        assert_eq!(fmu.get(X_EE), HOME);
        let y = fmu.get(Y);
        assert!(y[..3].iter().all(|q| (q - 0.3327).abs() < 5e-5), "{y:?}");
        assert_eq!(&y[3..6], &[0.0; 3]);
        let tau_g = fmu.get(TAU_G);
        assert!(tau_g.iter().zip(&tau).all(|(a, b)| (a - b).abs() < 1e-12), "{tau_g:?}");
        assert_eq!(fmu.get(F), [0.0; 3]);
        assert_eq!(fmu.get(TAU_P), [0.0; 6]);
        assert_eq!(fmu.exit(), OK);
        let xs = fmu.run(&tau, 100, 1e-3);
        let x = &xs[99];
        assert!(x.iter().zip(&HOME).any(|(a, b)| (a - b).abs() > 1e-3), "the platform moved: {x:?}");
        let p = RprParameters::default();
        let q_a = dynamics::pose(&p, &Vector3::new(x[0], x[1], x[2])).unwrap().q_a(&p);
        let y = fmu.get(Y);
        assert!((Vector3::new(y[0], y[1], y[2]) - q_a).amax() < 1e-15);
        assert_eq!(fmu.get(XDOT_EE).len(), 3);
        assert!(fmu.get(ENERGY)[0] > 0.0);
        // the next step runs on
        assert_eq!(fmu.step(0.1, 1e-3), OK);
    }

    /// A bad parameter is refused at fmi2ExitInitializationMode with a message naming it, and
    /// the instance stays in initialization mode to be corrected; so is a singular start pose.
    #[test]
    fn bad_parameters_are_refused() {
        let fmu = Fmu::new();
        assert_eq!(fmu.enter(), OK);
        assert_eq!(fmu.set(ROD_MASS, &[-1.0]), ERROR, "below the declared min");
        assert_eq!(fmu.set(PLATFORM_MASS, &[0.0]), OK);
        assert_eq!(fmu.exit(), ERROR);
        assert_eq!(fmu.set(PLATFORM_MASS, &[3.0]), OK, "still in initialization mode");
        let singular = [HOME[0], HOME[1], -std::f64::consts::PI / 6.0];
        assert_eq!(fmu.set(X_START, &singular), OK);
        assert_eq!(fmu.exit(), ERROR);
        assert_eq!(fmu.set(X_START, &HOME), OK);
        assert_eq!(fmu.exit(), OK);
        assert_eq!(fmu.step(0.0, 1e-3), OK);

        // the messages
        let mut v = Planar3RPR::variables().start_values();
        let message = |v: &Values| Planar3RPR::read_parameters(v).unwrap_err().message;
        v.set_r(PLATFORM_MASS, 0.0);
        assert_eq!(message(&v), "parameter platform_mass must be > 0, got 0");
        v.set_r(PLATFORM_MASS, 3.0);
        v.real_mut(X_START).copy_from_slice(&singular);
        let m = message(&v);
        assert!(m.starts_with("parameter x_start: ") && m.contains("type II singularity"), "{m}");
        let p = RprParameters::default();
        let b1 = p.attachment(0);
        v.real_mut(X_START).copy_from_slice(&[p.base_x[0] - b1.x, p.base_y[0] - b1.y, 0.0]);
        let m = message(&v);
        assert!(m.starts_with("parameter x_start: ") && m.contains("leg 1 has length 0"), "{m}");
        v.real_mut(X_START).copy_from_slice(&HOME);
        v.set_r(LOAD_FACTOR, 0.0);
        assert!(message(&v).contains("load_factor = 0 must be finite and > 0"));
        v.set_r(LOAD_FACTOR, 1.0);
        v.set_r(MAX_SUBSTEP, 0.0);
        assert!(message(&v).contains("max_substep"));
        v.set_r(MAX_SUBSTEP, 1e-4);
        v.set_r(COULOMB_VELOCITY, 0.0);
        assert!(message(&v).contains("coulomb_velocity"));
        v.set_r(COULOMB_VELOCITY, 0.01);
        v.boolean[WALL_ENABLED.vr as usize] = true;
        v.real_mut(WALL_NORMAL).copy_from_slice(&[0.0, 0.0]);
        assert!(message(&v).contains("wall_normal"));
        v.real_mut(WALL_NORMAL).copy_from_slice(&[0.0, 2.0]);
        assert!(Planar3RPR::read_parameters(&v).is_ok());
    }

    /// (6) load_time and load_factor: the same run until load_time, then the platform, three
    /// times heavier, travels less; load_time 0 is the heavier platform from the start.
    #[test]
    fn load_change_slows_the_platform() {
        let tau = [20.0, -10.0, 0.0];
        let plain = Fmu::initialized(|_| {}).run(&tau, 300, 1e-3);
        let loaded = Fmu::initialized(|f| {
            assert_eq!(f.set(LOAD_TIME, &[0.1]), OK);
            assert_eq!(f.set(LOAD_FACTOR, &[3.0]), OK);
        })
        .run(&tau, 300, 1e-3);
        assert_eq!(plain[..100], loaded[..100], "the same run before load_time");
        let travel = |x: &[f64]| ((x[0] - HOME[0]).powi(2) + (x[1] - HOME[1]).powi(2)).sqrt();
        assert!(plain[101] != loaded[101]);
        assert!(travel(&loaded[299]) < 0.9 * travel(&plain[299]), "{} {}", travel(&loaded[299]), travel(&plain[299]));
        let from_start = Fmu::initialized(|f| assert_eq!(f.set(LOAD_FACTOR, &[3.0]), OK)).run(&tau, 300, 1e-3);
        let heavier = Fmu::initialized(|f| {
            assert_eq!(f.set(PLATFORM_MASS, &[9.0]), OK);
            assert_eq!(f.set(PLATFORM_INERTIA, &[0.24]), OK);
        })
        .run(&tau, 300, 1e-3);
        for (a, b) in from_start.iter().zip(&heavier) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12), "{a:?} {b:?}");
        }
        // a payload slows it too
        let payload = Fmu::initialized(|f| assert_eq!(f.set(PAYLOAD_MASS, &[2.0]), OK)).run(&tau, 300, 1e-3);
        assert!(travel(&payload[299]) < 0.9 * travel(&plain[299]));
    }

    /// A saved state continues bit for bit, in the same instance and, serialized, in another.
    #[test]
    fn fmu_state_round_trips() {
        let setup = |f: &Fmu| {
            assert_eq!(f.set(NOISE_STD_Q, &[1e-4]), OK);
            assert_eq!(f.set(PASSIVE_DAMPING, &[0.1]), OK);
            assert_eq!(f.set(LOAD_TIME, &[0.06]), OK);
            assert_eq!(f.set(LOAD_FACTOR, &[2.0]), OK);
        };
        let (a, b) = (Fmu::initialized(setup), Fmu::initialized(setup));
        let h = 1e-3;
        a.run(&[10.0, 5.0, -5.0], 50, h);
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: live instances, buffers of the sizes given.
        unsafe {
            assert_eq!(glue::get_fmu_state::<Planar3RPR>(a.0, &mut s), OK);
            let mut size = 0usize;
            assert_eq!(glue::serialized_fmu_state_size::<Planar3RPR>(a.0, s, &mut size), OK);
            let mut bytes = vec![0 as fmi2Byte; size];
            assert_eq!(glue::serialize_fmu_state::<Planar3RPR>(a.0, s, bytes.as_mut_ptr(), size), OK);
            let go_on = |f: &Fmu| {
                (50..100)
                    .map(|k| {
                        assert_eq!(f.step(k as f64 * h, h), OK);
                        f.get(Y).iter().chain(&f.get(TAU_G)).map(|x| x.to_bits()).collect::<Vec<_>>()
                    })
                    .collect::<Vec<_>>()
            };
            let first = go_on(&a);
            assert_eq!(glue::set_fmu_state::<Planar3RPR>(a.0, s), OK);
            assert_eq!(go_on(&a), first, "rolled back and re-run");
            let mut s2: fmi2FMUstate = null_mut();
            assert_eq!(glue::deserialize_fmu_state::<Planar3RPR>(b.0, bytes.as_ptr(), size, &mut s2), OK);
            assert_eq!(glue::set_fmu_state::<Planar3RPR>(b.0, s2), OK);
            assert_eq!(go_on(&b), first, "deserialized into another instance");
            assert_eq!(glue::free_fmu_state::<Planar3RPR>(a.0, &mut s), OK);
            assert_eq!(glue::free_fmu_state::<Planar3RPR>(b.0, &mut s2), OK);
        }
    }

    /// Noise reaches y only, reproducibly.
    #[test]
    fn noise_on_the_measurement_only() {
        let noisy = |f: &Fmu| assert_eq!(f.set(NOISE_STD_Q, &[1e-3]), OK);
        let (a, b, clean) = (Fmu::initialized(noisy), Fmu::initialized(noisy), Fmu::initialized(|_| {}));
        for f in [&a, &b, &clean] {
            f.run(&[1.0, 2.0, 3.0], 10, 1e-3);
        }
        assert_eq!(a.get(Y), b.get(Y));
        assert_eq!(a.get(X_EE), clean.get(X_EE));
        let (ya, yc) = (a.get(Y), clean.get(Y));
        assert!(ya[..3].iter().zip(&yc[..3]).all(|(n, c)| n != c && (n - c).abs() < 6e-3));
        assert_eq!(ya[3..], yc[3..]);
    }
}

#[cfg(test)]
mod description_tests {
    use super::*;

    /// The checked-in model description is the one generated from the variables.
    #[test]
    fn checked_in_model_description_is_current() {
        let checked_in = include_str!("../../modelDescription/Planar3RPR.xml");
        assert!(
            Planar3RPR::description_xml() == checked_in,
            "modelDescription/Planar3RPR.xml is stale: run `cargo run -p fmu-build -- --update`"
        );
    }
}
