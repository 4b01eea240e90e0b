//! The core on a robot it was not written for: a redundant planar 3R arm (n = 3, l = 2),
//! whose rigid-body dynamics this test integrates. The controller is the library's, sized by
//! the arm's kinematics (`PlanarChain`), configured with the 2R FMU's defaults apart from the
//! sizes: it excites the arm, identifies it, and the hinf law with the posture term tracks the
//! 0.1 m circle of the README scenarios (figures in docs/results.md, "A redundant arm").

use mfosc::controller::{Controller, ControllerConfig, Inputs, SampleOutput, DEFAULT_POSTURE};
use mfosc::fmu::read_config;
use mfosc::identification::IdentificationConfig;
use mfosc::kinematics::{Kinematics, PlanarChain};
use mfosc::synthesis::problem::PostureGains;
use mfosc::variables::MODE_CONTROL;
use mfosc::FmuModel;
use mfosc_fmi2::Model;

mod common;
use common::{allocations, ChainDynamics};

const DT: f64 = 0.01;

/// The 2R FMU's default configuration, sized for `n` joints and a window of `window` samples.
fn config(n: usize, window: usize, posture: PostureGains) -> ControllerConfig {
    let mut c = read_config(&FmuModel::variables().start_values()).expect("the defaults are valid");
    let defaults = c.identification.clone();
    c.joints = n;
    c.window = window;
    c.identification = IdentificationConfig::new(n, c.horizon, window);
    c.identification.method = defaults.method;
    c.identification.rank_tolerance = defaults.rank_tolerance;
    c.identification.rebuild_period = defaults.rebuild_period;
    c.tau_max = vec![200.0; n];
    c.excitation.amplitude = vec![8.0, 4.0, 1.5];
    // The joint hold's gains are absolute (one pair for every joint): the defaults, made for the
    // 2R arm, make the hold of this arm's light wrist unstable at 10 ms (kd dt / I_3 = 1.7).
    c.excitation.hold_gains = [15.0, 4.0];
    c.excitation.settle_gains = [40.0, 12.0];
    c.posture = posture;
    c
}

/// What a run measured after the law took over.
#[derive(Debug)]
struct Run {
    /// RMS and max of |x_r - x| over the circle after its first second (m).
    rms: f64,
    max: f64,
    /// Largest joint excursion from the posture at the switch to control (rad).
    drift: f64,
    control_samples: usize,
    /// Heap allocations of the controller over its 100th to 200th control samples.
    allocated: usize,
}

/// Excitation for 11 s at rest, then two turns of the circle of radius 0.1 m and period 8 s
/// through the rest position, under the FMU's one-sample-delay sampling.
fn run(posture: PostureGains) -> Run {
    let arm = PlanarChain::new(vec![1.0, 0.8, 0.6]);
    let plant = ChainDynamics { length: arm.link_length.clone(), mass: vec![2.0, 1.5, 2.0], friction: 0.5 };
    let cfg = config(3, 400, posture);
    let t_start = cfg.excitation_time;
    let mut ctrl = Controller::new(cfg, arm.clone()).expect("a valid configuration");
    let q0 = [0.3, 1.2, 0.9];
    let mut y: Vec<f64> = q0.iter().copied().chain([0.0; 6]).collect();
    let mut xc = [0.0; 2];
    arm.forward(&q0, &mut xc);
    let (radius, w) = (0.1, 2.0 * std::f64::consts::PI / 8.0);
    let reference = |t: f64| -> [f64; 6] {
        if t < t_start {
            return [xc[0], xc[1], 0.0, 0.0, 0.0, 0.0];
        }
        let (s, c) = (w * (t - t_start)).sin_cos();
        [
            xc[0] + radius * (c - 1.0),
            xc[1] + radius * s,
            -radius * w * s,
            radius * w * c,
            -radius * w * w * c,
            -radius * w * w * s,
        ]
    };
    const ZEROS: [f64; 3] = [0.0; 3];
    fn inputs<'a>(r: &'a [f64], y: &'a [f64]) -> Inputs<'a> {
        Inputs { r, y, tau_g: &ZEROS, f: &ZEROS[..2] }
    }
    let r0 = reference(0.0);
    let mut pending = SampleOutput::default();
    ctrl.sample(&inputs(&r0, &y), &mut pending).expect("first sample");
    let (mut sum, mut max, mut count, mut drift, mut control) = (0.0, 0.0f64, 0usize, 0.0f64, 0usize);
    let mut allocated = 0;
    let mut q_switch: Option<Vec<f64>> = None;
    let steps = ((t_start + 16.0) / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let r = reference(t);
        let mut out = SampleOutput::default();
        let before = allocations();
        ctrl.advance_delayed(&inputs(&r, &y), &pending, &mut out).expect("a sample");
        if (100..200).contains(&control) {
            allocated += allocations() - before;
        }
        if pending.mode == MODE_CONTROL {
            control += 1;
            let qs = q_switch.get_or_insert_with(|| y[..3].to_vec());
            drift = drift.max(y[..3].iter().zip(qs.iter()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max));
            if t >= t_start + 1.0 {
                let e = out.tracking_error;
                sum += e * e;
                max = max.max(e);
                count += 1;
            }
        }
        y = plant.step(&y, &pending.tau, DT);
        assert!(y.iter().all(|v| v.is_finite()), "the arm diverged at t = {t}");
        pending = out;
    }
    Run { rms: (sum / count.max(1) as f64).sqrt(), max, drift, control_samples: control, allocated }
}

#[test]
fn a_redundant_planar_3r_arm_is_identified_and_tracks_a_circle() {
    let with = run(DEFAULT_POSTURE);
    let without = run(PostureGains { kq: 0.0, kqd: 0.0 });
    println!("3R circle, posture {DEFAULT_POSTURE:?}: {with:?}; without the posture term: {without:?}");
    // the law ran from the end of the excitation on (16 s at 10 ms)
    assert_eq!(with.control_samples, 1600);
    // Measured: 1.5 um RMS, 3.3 um max (10 ms, i = 10, j = 400), the joints within 0.12 rad of
    // the switch posture (the circle's own joint motion). The bounds leave about 7x and 15x for
    // the rounding of other CPUs' kernels, far below the circle's 0.1 m radius.
    assert!(with.rms < 1e-5 && with.max < 5e-5, "{with:?}");
    assert!(with.drift < 0.2, "{with:?}");
    // the posture term keeps the sample allocation-free
    assert_eq!(with.allocated, 0, "{with:?}");
    // Without it the self-motion runs away (measured: the joints turn by tens of radians and
    // the error reaches metres): the term is what makes a redundant arm controllable.
    assert!(without.max > 0.1 && without.drift > 1.0, "{without:?}");
}
