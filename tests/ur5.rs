//! The core on a 6-joint arm from its URDF: the UR5 of example-robot-data (tests/data), its
//! rigid-body dynamics from the same URDF (urdf-chain) integrated by the test, the controller
//! the library's, sized by the arm's kinematics (`SerialChain`, tip position, l = 3, so three
//! redundant degrees of freedom held by the posture term). The excitation is scaled per joint by
//! M_jj(q0) of the URDF's inertials (the wrist is 100 times lighter than the shoulder), as a
//! user would scale it from the same file; the law's parameters are the 2R FMU's defaults.

use mfosc::controller::{Controller, ControllerConfig, Inputs, SampleOutput};
use mfosc::fmu::read_config;
use mfosc::identification::IdentificationConfig;
use mfosc::kinematics::Kinematics;
use mfosc::urdf::SerialChain;
use mfosc::variables::MODE_CONTROL;
use mfosc::FmuModel;
use mfosc_fmi2::Model;
use nalgebra::Vector3;

const DT: f64 = 0.01;
const Q0: [f64; 6] = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0];

fn chain() -> SerialChain {
    let xml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5_robot.urdf")).unwrap();
    SerialChain::from_urdf(&xml, Some("base_link"), "tool0").unwrap()
}

/// y = [q; qdot; qddot] after `DT` at the held torque, no gravity (RK4, 1 ms substeps).
fn step(arm: &SerialChain, y: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = tau.len();
    let (mut q, mut v) = (y[..n].to_vec(), y[n..2 * n].to_vec());
    let g = Vector3::zeros();
    let f = |q: &[f64], v: &[f64]| arm.forward_dynamics(q, v, tau, g).expect("M(q) > 0").as_slice().to_vec();
    let add = |x: &[f64], d: &[f64], s: f64| x.iter().zip(d).map(|(a, b)| a + s * b).collect::<Vec<_>>();
    let h = DT / 10.0;
    for _ in 0..10 {
        let (k1q, k1v) = (v.clone(), f(&q, &v));
        let (k2q, k2v) = (add(&v, &k1v, h / 2.0), f(&add(&q, &k1q, h / 2.0), &add(&v, &k1v, h / 2.0)));
        let (k3q, k3v) = (add(&v, &k2v, h / 2.0), f(&add(&q, &k2q, h / 2.0), &add(&v, &k2v, h / 2.0)));
        let (k4q, k4v) = (add(&v, &k3v, h), f(&add(&q, &k3q, h), &add(&v, &k3v, h)));
        for c in 0..n {
            q[c] += h / 6.0 * (k1q[c] + 2.0 * k2q[c] + 2.0 * k3q[c] + k4q[c]);
            v[c] += h / 6.0 * (k1v[c] + 2.0 * k2v[c] + 2.0 * k3v[c] + k4v[c]);
        }
    }
    let a = f(&q, &v);
    q.into_iter().chain(v).chain(a).collect()
}

fn config(m_diag: &[f64]) -> ControllerConfig {
    let mut c = read_config(&FmuModel::variables().start_values()).expect("the defaults are valid");
    let defaults = c.identification.clone();
    let (n, window) = (6, 500);
    (c.joints, c.dof, c.window) = (n, 3, window);
    c.identification = IdentificationConfig::new(n, c.horizon, window);
    c.identification.method = defaults.method;
    c.identification.rank_tolerance = defaults.rank_tolerance;
    c.identification.rebuild_period = defaults.rebuild_period;
    c.tau_max = vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0];
    c.f_desired = vec![0.0; 3];
    c.excitation.amplitude = m_diag.iter().map(|m| 5.0 * m).collect();
    c.excitation.hold_gains = [25.0, 10.0];
    c.excitation.settle_gains = [100.0, 20.0];
    c.excitation.gain_scale = m_diag.to_vec();
    c
}

/// What a run measured after the law took over.
#[derive(Debug)]
struct Run {
    /// RMS and max of |x_r - x| after the first second of the circle (m).
    rms: f64,
    max: f64,
    /// Largest joint excursion from q0 (rad).
    drift: f64,
    /// Largest |tau| (N m).
    tau_peak: f64,
    control_samples: usize,
}

fn run(seconds: f64, posture: mfosc::synthesis::problem::PostureGains) -> Run {
    let arm = chain();
    let m = arm.mass_matrix(&Q0);
    let m_diag: Vec<f64> = (0..6).map(|k| m[(k, k)]).collect();
    let mut cfg = config(&m_diag);
    cfg.posture = posture;
    let t_start = cfg.excitation_time;
    let mut ctrl = Controller::new(cfg, arm.clone()).expect("a valid configuration");
    let mut y: Vec<f64> = Q0.iter().copied().chain([0.0; 12]).collect();
    let mut xc = [0.0; 3];
    arm.forward(&Q0, &mut xc);
    let (radius, w) = (0.05, 2.0 * std::f64::consts::PI / 8.0);
    // a circle in the y-z plane through the start point, from the switch to control on
    let reference = |t: f64| -> [f64; 9] {
        if t < t_start {
            return [xc[0], xc[1], xc[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        }
        let (s, c) = (w * (t - t_start)).sin_cos();
        let (a, aw, aww) = (radius, radius * w, radius * w * w);
        [xc[0], xc[1] + a * (c - 1.0), xc[2] + a * s, 0.0, -aw * s, aw * c, 0.0, -aww * c, -aww * s]
    };
    const ZEROS: [f64; 6] = [0.0; 6];
    fn inputs<'a>(r: &'a [f64], y: &'a [f64]) -> Inputs<'a> {
        Inputs { r, y, tau_g: &ZEROS, f: &ZEROS[..3] }
    }
    let mut pending = SampleOutput::default();
    ctrl.sample(&inputs(&reference(0.0), &y), &mut pending).expect("first sample");
    let (mut sum, mut max, mut count, mut drift, mut tau_peak, mut control) = (0.0, 0.0f64, 0usize, 0.0f64, 0.0f64, 0usize);
    let steps = ((t_start + seconds) / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let r = reference(t);
        let mut out = SampleOutput::default();
        ctrl.advance_delayed(&inputs(&r, &y), &pending, &mut out).expect("a sample");
        if pending.mode == MODE_CONTROL {
            control += 1;
            drift = drift.max(y[..6].iter().zip(&Q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max));
            tau_peak = tau_peak.max(pending.tau.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
            if t >= t_start + 1.0 {
                sum += out.tracking_error * out.tracking_error;
                max = max.max(out.tracking_error);
                count += 1;
            }
        }
        y = step(&arm, &y, &pending.tau);
        assert!(y.iter().all(|v| v.is_finite()), "the arm diverged at t = {t}");
        pending = out;
    }
    Run { rms: (sum / count.max(1) as f64).sqrt(), max, drift, tau_peak, control_samples: control }
}

#[test]
fn a_ur5_from_its_urdf_is_identified_and_tracks_a_circle() {
    let r = run(16.0, mfosc::controller::DEFAULT_POSTURE);
    println!("UR5 circle (position, no gravity): {r:?}");
    assert_eq!(r.control_samples, 1600, "the law ran from the end of the excitation on");
    // Measured: 0.34 mm RMS, 2.3 mm max (a burst at 19.5 s, after a predictor refresh from calm
    // data: the rank drops to 139 and the new predictor mixes regimes; the error is 4 um before
    // it), torque peak 3.6 N m, joints within 0.16 rad of q0. Bounds about 3x and 2x above: a
    // deterministic run, a regression past them is a change of behaviour, not noise.
    assert!(r.rms < 1e-3 && r.max < 5e-3, "{r:?}");
    assert!(r.tau_peak < 10.0 && r.drift < 0.3, "{r:?}");
    // Without the posture term the tip still tracks, but the self-motion runs away (measured:
    // 17 rad in 3 s; wrist 3 turns freely, tool0 lies on its axis).
    let r0 = run(3.0, mfosc::synthesis::problem::PostureGains { kq: 0.0, kqd: 0.0 });
    println!("without the posture term: {r0:?}");
    assert!(r0.drift > 1.0, "{r0:?}");
}
