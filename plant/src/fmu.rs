//! The plant as an FMI model: parameters in, one RK4-integrated communication step at a time.
//!
//! Sampling convention (the thesis', docs/design.md "Sampling"): the torque input is held over
//! each step [t, t + h); the outputs at t + h are the state at the end of the step, with qddot,
//! tau_g and f evaluated under the torque that was held during it. No output depends directly
//! on the input set at the same communication point (ModelStructure `dependencies=""`), except
//! in initialization mode, where qddot and tau_g are evaluated under the current input.

use crate::dynamics::{self, ArmParameters, ArmState, Wall};
use crate::variables::*;
use mfosc_fmi2::{Context, Declaration, Model, ModelError, ModelInfo, ModelResult, StepStatus, TableCell, Values};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use urdf_arm::{plan_substeps, sense_y};

pub static INFO: ModelInfo = urdf_arm::model::plant_info(
    "Planar2RArm",
    "Rigid two-link planar arm (thesis Section 6.2) with payload, gravity, friction, sensor noise and a contact wall",
);

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Planar2RArm {
    params: ArmParameters,
    state: ArmState,
    /// Communication steps taken: the index of the noise sample.
    steps: u64,
    /// The load change (load_time, load_factor) has been applied to `params`.
    #[serde(default)]
    loaded: bool,
    /// The wall before wall_time: moved into `params` then.
    #[serde(default)]
    pending_wall: Option<Wall>,
}

impl Planar2RArm {
    /// The parameters, or why they are impossible (refused: the instance stays in its state,
    /// so that the parameter can be corrected).
    fn read_parameters(v: &Values) -> Result<ArmParameters, ModelError> {
        let wall = v.b(WALL_ENABLED).then(|| Wall {
            normal: v.real2(WALL_NORMAL),
            offset: v.r(WALL_OFFSET),
            stiffness: v.r(WALL_STIFFNESS),
            damping: v.r(WALL_DAMPING),
        });
        let p = ArmParameters {
            link_length: v.real2(LINK_LENGTH),
            link_mass: v.real2(LINK_MASS),
            com_distance: v.real2(COM_DISTANCE),
            link_inertia: v.real2(LINK_INERTIA),
            payload_mass: v.r(PAYLOAD_MASS),
            gravity: v.r(GRAVITY),
            viscous_friction: v.real2(VISCOUS_FRICTION),
            coulomb_friction: v.real2(COULOMB_FRICTION),
            coulomb_velocity: v.r(COULOMB_VELOCITY),
            wall,
        };
        p.validate().map_err(|e| ModelError::refused(e.to_string()))?;
        let factor = v.r(LOAD_FACTOR);
        if factor <= 0.0 || !factor.is_finite() || !v.r(LOAD_TIME).is_finite() {
            return Err(ModelError::refused(format!(
                "parameters load_factor = {factor} must be finite and > 0 and load_time = {} finite",
                v.r(LOAD_TIME)
            )));
        }
        if !v.r(WALL_TIME).is_finite() {
            return Err(ModelError::refused(format!("parameter wall_time = {} must be finite", v.r(WALL_TIME))));
        }
        if v.r(MAX_SUBSTEP).is_nan() || v.r(MAX_SUBSTEP) <= 0.0 {
            return Err(ModelError::refused(format!("parameter max_substep must be > 0, got {}", v.r(MAX_SUBSTEP))));
        }
        Ok(p.normalized())
    }

    /// Write every output from the state, under the torque `tau` (held during the last step).
    fn publish(&self, v: &mut Values, tau: &Vector2<f64>) {
        let p = &self.params;
        let (q, qd) = (&self.state.q, &self.state.qdot);
        let qdd = dynamics::acceleration(p, q, qd, tau);
        let noise = [v.r(NOISE_STD_Q), v.r(NOISE_STD_QDOT), v.r(NOISE_STD_QDDOT)];
        let (seed, resolution) = (v.i(NOISE_SEED) as u64, v.r(ENCODER_RESOLUTION));
        let y = v.real_mut(Y);
        y.copy_from_slice(&[q[0], q[1], qd[0], qd[1], qdd[0], qdd[1]]);
        sense_y(y, noise, resolution, seed, self.steps);
        v.real_mut(X_EE).copy_from_slice(dynamics::forward_kinematics(p, q).as_slice());
        v.real_mut(TAU_G).copy_from_slice(dynamics::joint_torque_sensor(p, q, qd, tau).as_slice());
        v.real_mut(F).copy_from_slice(dynamics::contact_force(p, q, qd).as_slice());
        v.set_r(ENERGY, dynamics::kinetic_energy(p, q, qd) + dynamics::potential_energy(p, q));
    }

    fn start(&mut self, v: &Values, time: f64) -> Result<(), ModelError> {
        self.params = Self::read_parameters(v)?;
        self.state = ArmState { q: v.real2(Q_START).into(), qdot: v.real2(QDOT_START).into() };
        self.steps = 0;
        self.loaded = false;
        self.pending_wall = self.params.wall.take();
        self.apply_load(v, time);
        self.apply_wall(v, time);
        Ok(())
    }

    /// From wall_time on, the wall is there.
    fn apply_wall(&mut self, v: &Values, time: f64) {
        if self.pending_wall.is_some() && time >= v.r(WALL_TIME) - 1e-9 {
            self.params.wall = self.pending_wall.take();
        }
    }

    /// From load_time on, link 2 is load_factor times heavier (mass and inertia about its
    /// centre of mass): a load change during the run, with q and qdot continuous.
    fn apply_load(&mut self, v: &Values, time: f64) {
        let factor = v.r(LOAD_FACTOR);
        if !self.loaded && factor != 1.0 && time >= v.r(LOAD_TIME) - 1e-9 {
            self.params.link_mass[1] *= factor;
            self.params.link_inertia[1] *= factor;
            self.loaded = true;
        }
    }
}

impl Model for Planar2RArm {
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
        Planar2RArm {
            params: ArmParameters::default(),
            state: ArmState { q: Vector2::zeros(), qdot: Vector2::zeros() },
            steps: 0,
            loaded: false,
            pending_wall: None,
        }
    }

    fn compute_outputs(&mut self, v: &mut Values, time: f64, _ctx: &Context) -> ModelResult {
        // Only initialization mode reaches here with changed values (no feedthrough).
        self.start(v, time)?;
        let tau = Vector2::from(v.real2(TAU));
        self.publish(v, &tau);
        Ok(StepStatus::Ok)
    }

    fn exit_initialization(&mut self, v: &mut Values, time: f64, ctx: &Context) -> ModelResult {
        self.compute_outputs(v, time, ctx)
    }

    fn validate_state(&self, v: &Values) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        if self.state.q.iter().chain(self.state.qdot.iter()).any(|x| !x.is_finite()) {
            return Err("the arm's state is not finite".into());
        }
        Self::read_parameters(v).map(|_| ()).map_err(|e| e.message)
    }

    fn do_step(&mut self, v: &mut Values, time: f64, step: f64, ctx: &Context) -> ModelResult {
        let max_substep = v.r(MAX_SUBSTEP);
        plan_substeps(step, max_substep, time, ctx)?;
        self.apply_load(v, time);
        self.apply_wall(v, time);
        let tau = Vector2::from(v.real2(TAU));
        let next = dynamics::integrate(&self.params, &self.state, &tau, step, max_substep);
        if !(next.q.iter().chain(next.qdot.iter()).all(|x| x.is_finite())) {
            return Err(ModelError::error(format!(
                "the arm's state became non-finite in the step from t = {time} (torque {:?}); the plant cannot continue",
                tau.as_slice()
            )));
        }
        self.state = next;
        self.steps += 1;
        self.publish(v, &tau);
        Ok(StepStatus::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variable_table_is_valid() {
        assert_eq!(Planar2RArm::variables().len(), 49);
    }
}

#[cfg(test)]
mod description_tests {
    use super::*;

    /// The checked-in model description is the one generated from the variables.
    #[test]
    fn checked_in_model_description_is_current() {
        let checked_in = include_str!("../../modelDescription/Planar2RArm.xml");
        assert!(
            Planar2RArm::description_xml() == checked_in,
            "modelDescription/Planar2RArm.xml is stale: run `cargo run -p fmu-build -- --update`"
        );
    }
}
