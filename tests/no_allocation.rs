//! No allocation per sample, for every law and both samplings: the controller, built from the
//! FMU's defaults, excites a simulated 2R arm and then runs its law on a circle; once the law
//! has run for a second (its workspaces and faer's per-thread scratch warmed up), a control
//! sample (sample and commit, or the one-sample-delay step) allocates nothing, events
//! included. (The posture term of a redundant arm: tests/planar3r.rs.)

use mfosc::controller::{Controller, DampingMode, Inputs, Law, SampleOutput, Sampling};
use mfosc::fmu::{read_config, FmuRobot, Planar2RFmu};
use mfosc::identification::synthetic::Arm2R;
use mfosc::kinematics::Planar2R;
use mfosc::synthesis::problem::BoundsSetup;
use mfosc::variables::MODE_CONTROL;
use mfosc::FmuModel;
use mfosc_fmi2::Model;

mod common;
use common::{allocations, circle_5cm};

/// One sample of `ctrl` under `sampling` (the `k`-th): sample and commit, or the
/// one-sample-delay step; `pending` is the sample whose torque the plant applies next.
fn sample_once<K: mfosc::kinematics::Robot>(
    ctrl: &mut Controller<K>,
    sampling: Sampling,
    k: usize,
    inputs: &Inputs,
    pending: &mut SampleOutput,
) {
    let mut out = SampleOutput::default();
    match sampling {
        Sampling::DirectFeedthrough => {
            ctrl.sample(inputs, &mut out).expect("a sample");
            ctrl.commit(inputs, &out).expect("a commit");
            *pending = out;
        }
        Sampling::OneSampleDelay => {
            if k == 0 {
                ctrl.sample(inputs, pending).expect("the first sample");
            }
            ctrl.advance_delayed(inputs, pending, &mut out).expect("a step");
            std::mem::swap(pending, &mut out);
        }
    }
}

/// Allocations over 100 control samples of `law` under `sampling`, after 100 warm-up ones.
fn control_allocations(law: Law, sampling: Sampling, damping: DampingMode, bounds: BoundsSetup) -> usize {
    let v = FmuModel::variables().start_values();
    let mut config = read_config::<Planar2RFmu>(&v).expect("the defaults are valid");
    config.law = law;
    config.sampling = sampling;
    config.damping = damping;
    config.bounds = bounds;
    let dt = config.sample_time;
    let mut ctrl: Controller<Planar2R> = Controller::new(config, Planar2RFmu::robot(&v).unwrap()).expect("a valid configuration");
    let arm = Arm2R::default();
    let (mut q, mut qd, mut qdd): ([f64; 2], [f64; 2], [f64; 2]) = ([0.7, 1.5], [0.0; 2], [0.0; 2]);
    let centre = [q[0].cos() + (q[0] + q[1]).cos(), q[0].sin() + (q[0] + q[1]).sin()];
    let (zeros_n, zeros_l) = ([0.0; 2], [0.0; 2]);
    let mut pending = SampleOutput::default();
    let (mut control, mut counted, mut before) = (0, 0, 0);
    for k in 0..3000 {
        let t = k as f64 * dt;
        // held until the law takes over at 11 s, then a circle of 5 cm
        let r = circle_5cm(t, 11.0, centre);
        let y = [q[0], q[1], qd[0], qd[1], qdd[0], qdd[1]];
        let inputs = Inputs { r: &r, y: &y, tau_g: &zeros_n, f: &zeros_l, tau_p: &[] };
        if control == 100 {
            before = allocations();
        }
        sample_once(&mut ctrl, sampling, k, &inputs, &mut pending);
        if pending.mode == MODE_CONTROL {
            control += 1;
        }
        if control == 200 {
            counted = allocations() - before;
            break;
        }
        let tau = [pending.tau[0], pending.tau[1]];
        let (q1, qd1) = arm.step(q, qd, tau, dt);
        qdd = arm.qdd(q1, qd1, tau);
        (q, qd) = (q1, qd1);
    }
    assert_eq!(control, 200, "{law:?} under {sampling:?}: the law ran for {control} samples only");
    counted
}

#[test]
fn no_law_allocates_per_sample() {
    let mut failures = Vec::new();
    for law in [Law::Hinf, Law::H2, Law::Robust, Law::Hybrid, Law::Impedance, Law::BiasRemoval] {
        for sampling in [Sampling::DirectFeedthrough, Sampling::OneSampleDelay] {
            for damping in [DampingMode::Fixed, DampingMode::Optimal] {
                let n = control_allocations(law, sampling, damping, BoundsSetup::default());
                if n != 0 {
                    failures
                        .push(format!("{law:?} under {sampling:?}, {damping:?} damping: {n} allocations in 100 control samples"));
                }
            }
        }
    }
    // the gamma bounds' options: gamma_min skipped, Lanczos warm-started (its starts copied
    // into the law and back into the state at every sample)
    let lean = BoundsSetup { report_gamma_min: false, warm_start: true };
    for law in [Law::Hinf, Law::H2] {
        for sampling in [Sampling::DirectFeedthrough, Sampling::OneSampleDelay] {
            let n = control_allocations(law, sampling, DampingMode::Fixed, lean);
            if n != 0 {
                failures.push(format!("{law:?} under {sampling:?} with {lean:?}: {n} allocations in 100 control samples"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    // the counter is live: one Vec is one allocation
    let before = allocations();
    let probe = std::hint::black_box(vec![0u8; 16]);
    assert_eq!(allocations(), before + 1);
    drop(probe);
}

/// Allocations over 100 control samples of the 3-RPR's controller (law = parallel, the passive
/// torques fed) under `sampling`, after 100 warm-up ones, on a stand-in for the 3-RPR: the
/// platform a rigid body of inertia diag(6, 6, 0.3) driven through the legs, M xddot = J_a^T tau.
fn parallel_allocations(sampling: Sampling, compensation: bool) -> usize {
    use mfosc::fmu::{MfoscPlanar3RPR, Planar3RprFmu};
    use mfosc::parallel::Planar3Rpr;
    use nalgebra::Vector3;
    let v = MfoscPlanar3RPR::variables().start_values();
    let mut config = read_config::<Planar3RprFmu>(&v).expect("the defaults are valid");
    config.law = Law::Parallel;
    config.sampling = sampling;
    config.passive_compensation = compensation;
    let dt = config.sample_time;
    let robot = Planar3Rpr::default_robot();
    let mut ctrl = Controller::new(config, robot).expect("a valid configuration");
    let (mut x, mut xd, mut xdd) = (Vector3::from(robot.home), Vector3::zeros(), Vector3::zeros());
    let tau_p = [0.1, -0.05, 0.02, 0.1, -0.1, 0.03];
    let mut pending = SampleOutput::default();
    let (mut control, mut counted, mut before) = (0, 0, 0);
    for k in 0..3000 {
        let t = k as f64 * dt;
        let (s, c) = (0.5 * (t - 11.0).max(0.0)).sin_cos();
        let on = if t >= 11.0 { 1.0 } else { 0.0 };
        let h = robot.home;
        let r = [
            h[0] + 0.05 * (c - 1.0),
            h[1] + 0.05 * s,
            0.0,
            -0.025 * s * on,
            0.025 * c * on,
            0.0,
            -0.0125 * c * on,
            -0.0125 * s * on,
            0.0,
        ];
        let xa = [x[0], x[1], x[2]];
        let ja = robot.inverse_jacobian(&xa);
        let (qa, qd) = (robot.actuators(&xa), ja * xd);
        let qdd = ja * xdd + robot.inverse_jacobian_dot(&xa, &xd) * xd;
        let y = [qa[0], qa[1], qa[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2]];
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 3], f: &[0.0; 3], tau_p: &tau_p };
        if control == 100 {
            before = allocations();
        }
        sample_once(&mut ctrl, sampling, k, &inputs, &mut pending);
        if pending.mode == MODE_CONTROL {
            control += 1;
        }
        if control == 200 {
            counted = allocations() - before;
            break;
        }
        let tau = Vector3::new(pending.tau[0], pending.tau[1], pending.tau[2]);
        let substeps = 10;
        for _ in 0..substeps {
            let xa = [x[0], x[1], x[2]];
            xdd = (robot.inverse_jacobian(&xa).transpose() * tau).component_mul(&Vector3::new(1.0 / 6.0, 1.0 / 6.0, 1.0 / 0.3));
            xd += dt / substeps as f64 * xdd;
            x += dt / substeps as f64 * xd;
        }
    }
    assert_eq!(control, 200, "parallel under {sampling:?}: the law ran for {control} samples only");
    counted
}

#[test]
fn the_parallel_law_does_not_allocate_per_sample() {
    for sampling in [Sampling::DirectFeedthrough, Sampling::OneSampleDelay] {
        for compensation in [true, false] {
            let n = parallel_allocations(sampling, compensation);
            assert_eq!(n, 0, "parallel under {sampling:?}, compensation {compensation}: {n} allocations in 100 control samples");
        }
    }
}
