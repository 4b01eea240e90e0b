//! The core on a 6-joint arm from its URDF: the UR5 of example-robot-data (tests/data), its
//! rigid-body dynamics from the same URDF (urdf-chain) integrated by the test, the controller
//! the library's, sized by the arm's kinematics (`SerialChain`, tip position, l = 3, so three
//! redundant degrees of freedom held by the posture term). The excitation is scaled per joint by
//! M_jj(q0) of the URDF's inertials (the wrist is 100 times lighter than the shoulder), as a
//! user would scale it from the same file; the law's parameters are the 2R FMU's defaults.
//! And the pose controller (`PoseChain`, l = 6) configured as the `MfoscUR5Pose` FMU.

use mfosc::controller::{Controller, ControllerConfig, DEFAULT_POSTURE};
use mfosc::fmu::{read_config, FmuRobot};
use mfosc::kinematics::Kinematics;
use mfosc::synthesis::problem::PostureGains;
use mfosc::urdf::{
    arm_defaults, ChainSpec, PoseChain, SerialChain, UrdfSpec, URDF_DEFAULTS, URDF_HOLD_GAINS, URDF_SETTLE_GAINS, URDF_WINDOW,
};
use mfosc_fmi2::Model;

mod common;
use common::{closed_loop, sized_config, step, Run};

const Q0: [f64; 6] = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0];

fn chain() -> SerialChain {
    let xml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5_robot.urdf")).unwrap();
    SerialChain::from_urdf(&xml, Some("base_link"), "tool0").unwrap()
}

/// The configuration a UR5 controller FMU starts with (fmu-build's defaults from the URDF).
fn config(arm: &SerialChain) -> ControllerConfig {
    let d = arm_defaults(arm, &Q0);
    let mut c = sized_config(6, 3, URDF_WINDOW as usize);
    c.tau_max = d.tau_max;
    c.excitation.amplitude = d.excitation_amplitude;
    c.excitation.hold_gains = URDF_HOLD_GAINS;
    c.excitation.settle_gains = URDF_SETTLE_GAINS;
    c.excitation.gain_scale = d.hold_gain_scale;
    c
}

/// Excitation for 11 s at rest at Q0, then `seconds` of a circle of 5 cm radius (period 8 s) in
/// the y-z plane through the start point; the plant the same URDF's dynamics, no friction.
fn run(seconds: f64, posture: PostureGains) -> Run {
    run_with_gamma_factor(seconds, posture, 1.0)
}

/// `run` with the configuration's `gamma_factor` multiplied by `scale`.
fn run_with_gamma_factor(seconds: f64, posture: PostureGains, scale: f64) -> Run {
    let arm = chain();
    let mut cfg = config(&arm);
    cfg.gamma_factor *= scale;
    cfg.posture = posture;
    let t_start = cfg.excitation_time;
    let mut ctrl = Controller::new(cfg, arm.clone()).expect("a valid configuration");
    let mut xc = [0.0; 3];
    arm.forward(&Q0, &mut xc);
    let (radius, w) = (0.05, 2.0 * std::f64::consts::PI / 8.0);
    let reference = |t: f64| -> Vec<f64> {
        if t < t_start {
            return vec![xc[0], xc[1], xc[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        }
        let (s, c) = (w * (t - t_start)).sin_cos();
        let (a, aw, aww) = (radius, radius * w, radius * w * w);
        vec![xc[0], xc[1] + a * (c - 1.0), xc[2] + a * s, 0.0, -aw * s, aw * c, 0.0, -aww * c, -aww * s]
    };
    closed_loop(&mut ctrl, &Q0, reference, |y, tau| step(&arm, 0.0, y, tau), seconds)
}

#[test]
fn a_ur5_from_its_urdf_is_identified_and_tracks_a_circle() {
    // The run has a burst at 19.5 s, after a predictor refresh from calm data (the rank drops to
    // 139 and the new predictor mixes regimes; the error is 4 um before it). How large the burst
    // is hangs on rounding: with gamma_factor moved by -2e-12 .. 2e-12 of itself, measured
    // 0.15 to 1.04 mm RMS and 0.81 to 6.0 mm max (docs/results.md, "Figures that hang on
    // rounding"). So the error bounds hold for the median of five runs, the run itself and
    // four moved by rounding (measured 0.37 mm RMS, 2.8 mm max; 0.34 and 2.3 mm on the build
    // before the Lanczos gamma bounds): about 3x and 2x above the medians; torque (2.8 to 7.3 N m
    // measured) and drift (0.16 rad) for every run.
    let runs: Vec<Run> =
        [0.0, -2e-12, -1e-12, 1e-12, 2e-12].iter().map(|e| run_with_gamma_factor(16.0, DEFAULT_POSTURE, 1.0 + e)).collect();
    for r in &runs {
        println!("UR5 circle (position, no gravity): {r:?}");
        assert_eq!(r.control_samples, 1600, "the law ran from the end of the excitation on");
        assert!(r.tau_peak < 10.0 && r.drift < 0.3, "{r:?}");
    }
    let median = |f: fn(&Run) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (rms, max) = (median(|r| r.rms), median(|r| r.max));
    assert!(rms < 1e-3 && max < 5e-3, "median RMS {rms:e}, median max {max:e}: {runs:?}");
    // Without the posture term the tip still tracks, but the self-motion runs away (measured:
    // 17 rad in 3 s; wrist 3 turns freely, tool0 lies on its axis).
    let r0 = run(3.0, PostureGains { kq: 0.0, kqd: 0.0 });
    println!("without the posture term: {r0:?}");
    assert!(r0.drift > 1.0, "{r0:?}");
}

/// The UR5's pose controller as `MfoscUR5Pose` is built (fmu-build's defaults; those from the
/// inertials are set at run time from the same function fmu-build uses).
mod pose_fmu {
    use super::*;
    pub const SPEC: UrdfSpec = UrdfSpec {
        chain: ChainSpec {
            identifier: "TestUR5Pose",
            summary: "",
            urdf: include_str!("data/ur5_robot.urdf"),
            base: Some("base_link"),
            tip: "tool0",
            joints: 6,
        },
        defaults: URDF_DEFAULTS,
    };
    mfosc::urdf_controller!(Ur5Pose, SPEC, pose);
}

#[test]
fn the_ur5_pose_controller_tracks_the_position_of_a_circle_without_allocating() {
    use pose_fmu::{FmuModel, Ur5Pose};
    let arm = chain();
    let l = &<Ur5Pose as FmuRobot>::LAYOUT;
    let d = arm_defaults(&arm, &Q0);
    let mut v = FmuModel::variables().start_values();
    v.real_mut(l.excitation_amplitude).copy_from_slice(&d.excitation_amplitude);
    v.real_mut(l.hold_gain_scale).copy_from_slice(&d.hold_gain_scale);
    v.real_mut(l.tau_max).copy_from_slice(&d.tau_max);
    let cfg = read_config::<Ur5Pose>(&v).expect("the pose FMU's defaults are valid");
    assert_eq!((cfg.dof, cfg.refresh_in_control), (6, false));
    let t_start = cfg.excitation_time;
    let mut ctrl = Controller::new(cfg, PoseChain(arm.clone())).expect("a valid configuration");
    let mut x0 = [0.0; 6];
    PoseChain(arm.clone()).forward(&Q0, &mut x0);
    let (radius, w) = (0.05, 2.0 * std::f64::consts::PI / 8.0);
    // the 5 cm circle of the position test, the start orientation held: [p; theta; v; w; a; alpha]
    let reference = |t: f64| -> Vec<f64> {
        let (s, c) = if t < t_start { (0.0, 1.0) } else { (w * (t - t_start)).sin_cos() };
        let on = if t < t_start { 0.0 } else { 1.0 };
        let (a, aw, aww) = (radius, radius * w * on, radius * w * w * on);
        let mut r = vec![0.0; 18];
        r[..6].copy_from_slice(&[x0[0], x0[1] + a * (c - 1.0), x0[2] + a * s, x0[3], x0[4], x0[5]]);
        r[6..9].copy_from_slice(&[0.0, -aw * s, aw * c]);
        r[12..15].copy_from_slice(&[0.0, -aww * c, -aww * s]);
        r
    };
    let r = closed_loop(&mut ctrl, &Q0, reference, |y, tau| step(&arm, 0.0, y, tau), 4.0);
    println!("UR5 circle (pose, no gravity): {r:?}");
    assert_eq!(r.control_samples, 400, "the law ran from the end of the excitation on");
    assert_eq!(r.allocated, 0, "a control sample of the pose task allocates nothing");
    // Measured: 0.011 mm RMS (0.013 mm max) of the position from 1 s on, torque peak 4.2 N m
    // (the orientation is measured by the FMU's scenarios, docs/robots.md)
    assert!(r.rms < 0.1e-3 && r.tau_peak < 20.0, "{r:?}");
}
