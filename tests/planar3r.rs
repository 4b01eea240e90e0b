//! The core on a robot it was not written for: a redundant planar 3R arm (n = 3, l = 2),
//! whose rigid-body dynamics this test integrates. The controller is the library's, sized by
//! the arm's kinematics (`PlanarChain`), configured with the 2R FMU's defaults apart from the
//! sizes: it excites the arm, identifies it, and the hinf law with the posture term tracks the
//! 0.1 m circle of the README scenarios (figures in docs/results.md, "A redundant arm").

use mfosc::controller::{Controller, ControllerConfig, DEFAULT_POSTURE};
use mfosc::kinematics::{Kinematics, PlanarChain};
use mfosc::synthesis::problem::PostureGains;
use mfosc::urdf::SerialChain;

mod common;
use common::{closed_loop, planar_urdf, sized_config, step, Run};

/// The 2R FMU's default configuration, sized for the 3R arm with a window of 400 samples.
fn config(posture: PostureGains) -> ControllerConfig {
    let mut c = sized_config(3, 2, 400);
    c.tau_max = vec![200.0; 3];
    c.excitation.amplitude = vec![8.0, 4.0, 1.5];
    // The joint hold's gains are absolute (one pair for every joint): the defaults, made for the
    // 2R arm, make the hold of this arm's light wrist unstable at 10 ms (kd dt / I_3 = 1.7).
    c.excitation.hold_gains = [15.0, 4.0];
    c.excitation.settle_gains = [40.0, 12.0];
    c.posture = posture;
    c
}

/// Excitation for 11 s at rest, then two turns of the circle of radius 0.1 m and period 8 s
/// through the rest position. The plant: links of 1.0, 0.8, 0.6 m and 2.0, 1.5, 2.0 kg,
/// uniform rods in the horizontal plane, joint viscous friction 0.5 N m s/rad.
fn run(posture: PostureGains) -> Run {
    let (length, mass) = ([1.0, 0.8, 0.6], [2.0, 1.5, 2.0]);
    let arm = PlanarChain::new(length.to_vec());
    let plant = SerialChain::from_urdf(&planar_urdf(&length, &mass), None, "tool").expect("the planar URDF");
    let cfg = config(posture);
    let t_start = cfg.excitation_time;
    let mut ctrl = Controller::new(cfg, arm.clone()).expect("a valid configuration");
    let q0 = [0.3, 1.2, 0.9];
    let mut xc = [0.0; 2];
    arm.forward(&q0, &mut xc);
    let (radius, w) = (0.1, 2.0 * std::f64::consts::PI / 8.0);
    let reference = |t: f64| -> Vec<f64> {
        if t < t_start {
            return vec![xc[0], xc[1], 0.0, 0.0, 0.0, 0.0];
        }
        let (s, c) = (w * (t - t_start)).sin_cos();
        let (a, aw, aww) = (radius, radius * w, radius * w * w);
        vec![xc[0] + a * (c - 1.0), xc[1] + a * s, -aw * s, aw * c, -aww * c, -aww * s]
    };
    closed_loop(&mut ctrl, &q0, reference, |y, tau| step(&plant, 0.5, y, tau), 16.0)
}

#[test]
fn a_redundant_planar_3r_arm_is_identified_and_tracks_a_circle() {
    let with = run(DEFAULT_POSTURE);
    let without = run(PostureGains { kq: 0.0, kqd: 0.0 });
    println!("3R circle, posture {DEFAULT_POSTURE:?}: {with:?}; without the posture term: {without:?}");
    // the law ran from the end of the excitation on (16 s at 10 ms)
    assert_eq!(with.control_samples, 1600);
    // Measured: 1.5 um RMS, 5.1 um max (10 ms, i = 10, j = 400), the joints within 0.12 rad of
    // the switch posture (the circle's own joint motion). The bounds leave about 7x and 10x for
    // the rounding of other CPUs' kernels, far below the circle's 0.1 m radius.
    assert!(with.rms < 1e-5 && with.max < 5e-5, "{with:?}");
    assert!(with.drift < 0.2, "{with:?}");
    // the posture term keeps the sample allocation-free
    assert_eq!(with.allocated, 0, "{with:?}");
    // Without it the self-motion runs away (measured: the joints turn by tens of radians and
    // the error reaches metres): the term is what makes a redundant arm controllable.
    assert!(without.max > 0.1 && without.drift > 1.0, "{without:?}");
}

/// The posture-gain table of docs/results.md ("A redundant arm"): a measurement, not a check.
#[test]
#[ignore = "a measurement: cargo test --release --test planar3r -- --ignored --nocapture"]
fn posture_gain_sweep() {
    for (kq, kqd) in [(100.0, 10.0), (10.0, 1.0), (1000.0, 100.0), (1e4, 1e3), (3.0, 0.3), (0.0, 0.0)] {
        let r = run(PostureGains { kq, kqd });
        println!("(kq, kqd) = ({kq}, {kqd}): RMS {:.2e} m, max {:.2e} m, joint excursion {:.3} rad", r.rms, r.max, r.drift);
    }
}
