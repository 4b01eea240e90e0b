//! The plant as an FMI model: parameters in, one RK4-integrated communication step at a time.

use crate::variables::{declarations, Layout};
use crate::{plan_substeps, sense_y};
use mfosc_fmi2::{Context, Declaration, DefaultExperiment, Model, ModelError, ModelResult, StepStatus, Values};
pub use mfosc_fmi2::{ModelInfo, TableCell};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::marker::PhantomData;
use urdf_chain::{ChainSpec, SerialChain};

/// A serial arm a plant FMU is built for: the chain, the names of its joints and where it
/// starts.
#[derive(Clone, Copy, Debug)]
pub struct ArmSpec {
    pub chain: ChainSpec,
    pub joint_names: &'static [&'static str],
    /// The start of `q_start`: one value for every joint, or one per joint.
    pub q_start: &'static [f64],
}

/// An arm a plant FMU is built for, with the statics of its library ([`crate::urdf_plant!`]).
pub trait Plant: Clone + std::fmt::Debug + 'static {
    const SPEC: ArmSpec;
    const LAYOUT: Layout;
    fn info() -> &'static ModelInfo;
    fn table_cell() -> &'static TableCell;
}

/// The model-level facts of a URDF arm's plant FMU.
pub const fn plant_info(model_identifier: &'static str, description: &'static str) -> ModelInfo {
    ModelInfo {
        model_name: model_identifier,
        model_identifier,
        description,
        version: env!("CARGO_PKG_VERSION"),
        log_categories: &[("logStep", "Per-step diagnostics: the integration substeps of each communication step (verbose: on only when named in fmi2SetDebugLogging, or with logAll)")],
        verbose_log_categories: &["logStep"],
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 1e-3 },
        feedthrough: &[],
        enum_types: &[],
    }
}

/// What the parameters say besides the chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Params {
    gravity: f64,
    viscous: Vec<f64>,
    coulomb: Vec<f64>,
    coulomb_velocity: f64,
}

impl Params {
    fn gravity(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -self.gravity)
    }

    /// The torque on the joints at qdot: the actuator's `tau` plus friction.
    fn applied(&self, tau: &[f64], qdot: &[f64]) -> Vec<f64> {
        let friction = |k: usize| -self.viscous[k] * qdot[k] - self.coulomb[k] * (qdot[k] / self.coulomb_velocity).tanh();
        tau.iter().enumerate().map(|(k, t)| friction(k) + t).collect()
    }
}

/// The plant FMU of the arm `P`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct UrdfArm<P: Plant> {
    /// The arm with the payload (and the load once added); None before initialization.
    chain: Option<SerialChain>,
    params: Option<Params>,
    q: Vec<f64>,
    qdot: Vec<f64>,
    /// Communication steps taken: the index of the noise sample.
    steps: u64,
    /// The load (load_time, load_mass) has been added to the chain.
    loaded: bool,
    #[serde(skip)]
    plant: PhantomData<P>,
}

impl<P: Plant> UrdfArm<P> {
    /// The chain with the payload and the other parameters, or why they are impossible
    /// (refused: the instance stays in its state, so that a parameter can be corrected).
    fn read_parameters(v: &Values) -> Result<(SerialChain, Params), ModelError> {
        let l = &P::LAYOUT;
        let refused = |what: String| ModelError::refused(what);
        let chain = P::SPEC.chain.chain().map_err(|e| ModelError::error(e.to_string()))?;
        let nonnegative = [l.payload_mass, l.gravity, l.viscous_friction, l.coulomb_friction, l.load_mass];
        let table = Self::variables();
        for b in nonnegative {
            for (k, &x) in v.real(b).iter().enumerate() {
                if !(x >= 0.0 && x.is_finite()) {
                    let name = table.get(b.at(k)).map_or("?", |s| s.name.as_str());
                    return Err(refused(format!("parameter {name} = {x} must be finite and >= 0")));
                }
            }
        }
        for (name, b) in [("coulomb_velocity", l.coulomb_velocity), ("max_substep", l.max_substep)] {
            let x = v.r(b);
            if !(x > 0.0 && x.is_finite()) {
                return Err(refused(format!("parameter {name} = {x} must be finite and > 0")));
            }
        }
        if !v.r(l.load_time).is_finite() {
            return Err(refused(format!("parameter load_time = {} must be finite", v.r(l.load_time))));
        }
        for b in [l.q_start, l.qdot_start] {
            if let Some(x) = v.real(b).iter().find(|x| !x.is_finite()) {
                return Err(refused(format!("the start state must be finite, got {x}")));
            }
        }
        let params = Params {
            gravity: v.r(l.gravity),
            viscous: v.real(l.viscous_friction).to_vec(),
            coulomb: v.real(l.coulomb_friction).to_vec(),
            coulomb_velocity: v.r(l.coulomb_velocity),
        };
        let loaded = chain.with_tip_mass(v.r(l.payload_mass));
        let finite = |c: &SerialChain| {
            c.bodies.iter().all(|b| b.mass.is_finite() && b.com.iter().chain(b.inertia.iter()).all(|x| x.is_finite()))
        };
        if !finite(&loaded) || !finite(&loaded.with_tip_mass(v.r(l.load_mass))) {
            return Err(refused(format!(
                "parameters payload_mass = {} and load_mass = {} make the arm's inertia overflow",
                v.r(l.payload_mass),
                v.r(l.load_mass)
            )));
        }
        Ok((loaded, params))
    }

    /// qddot at (q, qdot) under the actuator torque tau, or None where M(q) is singular.
    fn acceleration(chain: &SerialChain, p: &Params, q: &[f64], qdot: &[f64], tau: &[f64]) -> Option<Vec<f64>> {
        chain.forward_dynamics(q, qdot, &p.applied(tau, qdot), p.gravity()).map(|a| a.as_slice().to_vec())
    }

    /// Write every output from the state, under the torque `tau` (held during the last step).
    fn publish(&self, v: &mut Values, tau: &[f64]) -> Result<(), ModelError> {
        let l = &P::LAYOUT;
        let (Some(chain), Some(p)) = (&self.chain, &self.params) else {
            return Err(ModelError::error("the plant is not initialized"));
        };
        let (q, qd) = (&self.q, &self.qdot);
        let qdd = Self::acceleration(chain, p, q, qd, tau).ok_or_else(|| singular(q))?;
        let noise = [v.r(l.noise_std_q), v.r(l.noise_std_qdot), v.r(l.noise_std_qddot)];
        let (seed, resolution) = (v.i(l.noise_seed) as u64, v.r(l.encoder_resolution));
        let y = v.real_mut(l.y);
        for (y, x) in y.iter_mut().zip(q.iter().chain(qd).chain(&qdd)) {
            *y = *x;
        }
        sense_y(y, noise, resolution, seed, self.steps);
        let pose = chain.tip_pose(q);
        let x_ee = v.real_mut(l.x_ee);
        x_ee[..3].copy_from_slice(pose.translation.vector.as_slice());
        x_ee[3..].copy_from_slice(pose.rotation.scaled_axis().as_slice());
        // the sensor reads what moves the links: M qddot + C qdot
        let sensed = chain.rnea(q, qd, &qdd, Vector3::zeros());
        v.real_mut(l.tau_g).copy_from_slice(sensed.as_slice());
        v.real_mut(l.f).fill(0.0);
        v.set_r(l.energy, chain.kinetic_energy(q, qd) + chain.potential_energy(q, p.gravity()));
        Ok(())
    }

    fn start(&mut self, v: &Values, time: f64) -> Result<(), ModelError> {
        let (chain, params) = Self::read_parameters(v)?;
        (self.chain, self.params) = (Some(chain), Some(params));
        self.q = v.real(P::LAYOUT.q_start).to_vec();
        self.qdot = v.real(P::LAYOUT.qdot_start).to_vec();
        self.steps = 0;
        self.loaded = false;
        self.apply_load(v, time);
        Ok(())
    }

    /// From load_time on, load_mass more sits at the tip: a load change during the run, with q
    /// and qdot continuous.
    fn apply_load(&mut self, v: &Values, time: f64) {
        let mass = v.r(P::LAYOUT.load_mass);
        if !self.loaded && mass > 0.0 && time >= v.r(P::LAYOUT.load_time) - 1e-9 {
            self.chain = self.chain.as_ref().map(|c| c.with_tip_mass(mass));
            self.loaded = true;
        }
    }
}

fn singular(q: &[f64]) -> ModelError {
    ModelError::error(format!("the mass matrix is not positive definite at q = {q:?} (a joint moves no mass)"))
}

impl<P: Plant> Model for UrdfArm<P> {
    fn info() -> &'static ModelInfo {
        P::info()
    }

    fn declarations() -> Cow<'static, [Declaration]> {
        Cow::Owned(declarations(&P::LAYOUT, &P::SPEC))
    }

    fn table_cell() -> &'static TableCell {
        P::table_cell()
    }

    fn new() -> Self {
        UrdfArm { chain: None, params: None, q: Vec::new(), qdot: Vec::new(), steps: 0, loaded: false, plant: PhantomData }
    }

    fn compute_outputs(&mut self, v: &mut Values, time: f64, _ctx: &Context) -> ModelResult {
        // Only initialization mode reaches here with changed values (no feedthrough).
        self.start(v, time)?;
        let tau = v.real(P::LAYOUT.tau).to_vec();
        // in initialization mode a failure comes from the parameters or inputs: refused, so that
        // they can be corrected
        self.publish(v, &tau).map_err(|e| ModelError::refused(e.message))?;
        Ok(StepStatus::Ok)
    }

    fn exit_initialization(&mut self, v: &mut Values, time: f64, ctx: &Context) -> ModelResult {
        self.compute_outputs(v, time, ctx)
    }

    fn validate_state(&self, v: &Values) -> Result<(), String> {
        let n = P::LAYOUT.joints;
        if self.q.len() != n || self.qdot.len() != n {
            return Err(format!("the arm's state has {} and {} values for {n} joints", self.q.len(), self.qdot.len()));
        }
        if self.q.iter().chain(&self.qdot).any(|x| !x.is_finite()) {
            return Err("the arm's state is not finite".into());
        }
        let (mut chain, params) = Self::read_parameters(v).map_err(|e| e.message)?;
        if self.loaded {
            chain = chain.with_tip_mass(v.r(P::LAYOUT.load_mass));
        }
        match (&self.chain, &self.params) {
            (Some(c), Some(p)) if *c == chain && *p == params => Ok(()),
            (None, None) => Ok(()),
            _ => Err("the arm's dynamics disagree with the parameter values".into()),
        }
    }

    fn do_step(&mut self, v: &mut Values, time: f64, step: f64, ctx: &Context) -> ModelResult {
        let count = plan_substeps(step, v.r(P::LAYOUT.max_substep), time, ctx)?;
        self.apply_load(v, time);
        let tau = v.real(P::LAYOUT.tau).to_vec();
        let (Some(chain), Some(p)) = (&self.chain, &self.params) else {
            return Err(ModelError::error("fmi2DoStep before initialization"));
        };
        let h = step / count;
        let (mut q, mut qd) = (self.q.clone(), self.qdot.clone());
        for _ in 0..count as u64 {
            (q, qd) = chain.rk4_step(&q, &qd, |v| p.applied(&tau, v), p.gravity(), h).ok_or_else(|| singular(&q))?;
        }
        if !q.iter().chain(&qd).all(|x| x.is_finite()) {
            return Err(ModelError::error(format!(
                "the arm's state became non-finite in the step from t = {time} (torque {tau:?}); the plant cannot continue"
            )));
        }
        (self.q, self.qdot) = (q, qd);
        self.steps += 1;
        self.publish(v, &tau)?;
        Ok(StepStatus::Ok)
    }
}
