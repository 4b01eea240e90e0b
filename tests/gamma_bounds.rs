//! The gamma bounds' per-sample options on the controller in closed loop (the FMU's defaults,
//! a simulated 2R arm, a 5 cm circle at 10 ms; docs/parallel.md, "Per-sample cost"):
//! `report_gamma_min = false` gives the default's torques to the bit, with gamma_min output 0;
//! `lanczos_warm_start` gives them to rounding, and its Ritz vectors are FMU state: a restored
//! state (a clone, or a postcard round trip as the FMU serializes it) continues to the bit.

use mfosc::controller::{Controller, Inputs, SampleOutput};
use mfosc::fmu::{read_config, FmuRobot, Planar2RFmu};
use mfosc::identification::synthetic::Arm2R;
use mfosc::kinematics::Planar2R;
use mfosc::variables::{MODE_CONTROL, PLANAR2R};
use mfosc::FmuModel;
use mfosc_fmi2::Model;

mod common;
use common::circle_5cm;

/// A controller from the FMU's defaults with the Boolean parameters `flags` set.
fn controller(flags: &[(mfosc_fmi2::Block, bool)]) -> Controller<Planar2R> {
    let mut v = FmuModel::variables().start_values();
    for &(b, x) in flags {
        v.set_b(b, x);
    }
    let config = read_config::<Planar2RFmu>(&v).expect("valid parameters");
    Controller::new(config, Planar2RFmu::robot(&v).unwrap()).expect("a valid configuration")
}

/// The arm under one controller: sample and commit at each step.
struct Loop {
    ctrl: Controller<Planar2R>,
    arm: Arm2R,
    q: [f64; 2],
    qd: [f64; 2],
    qdd: [f64; 2],
    k: usize,
}

impl Loop {
    fn new(ctrl: Controller<Planar2R>) -> Self {
        Loop { ctrl, arm: Arm2R::default(), q: [0.7, 1.5], qd: [0.0; 2], qdd: [0.0; 2], k: 0 }
    }

    /// One sample: its output.
    fn step(&mut self) -> SampleOutput {
        let dt = self.ctrl.config.sample_time;
        let t = self.k as f64 * dt;
        // F(q_start): the circle starts where the excitation held the arm
        let centre = [0.7f64.cos() + 2.2f64.cos(), 0.7f64.sin() + 2.2f64.sin()];
        let r = circle_5cm(t, self.ctrl.config.excitation_time, centre);
        let y = [self.q[0], self.q[1], self.qd[0], self.qd[1], self.qdd[0], self.qdd[1]];
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 2], f: &[0.0; 2], tau_p: &[] };
        let mut out = SampleOutput::default();
        self.ctrl.sample(&inputs, &mut out).expect("a sample");
        self.ctrl.commit(&inputs, &out).expect("a commit");
        let tau = [out.tau[0], out.tau[1]];
        let (q1, qd1) = self.arm.step(self.q, self.qd, tau, dt);
        self.qdd = self.arm.qdd(q1, qd1, tau);
        (self.q, self.qd) = (q1, qd1);
        self.k += 1;
        out
    }

    /// Run up to `samples` into control (sample count from the start).
    fn run_to(&mut self, k: usize) {
        while self.k < k {
            self.step();
        }
    }
}

/// The sample count of the switch to control plus `seconds`.
fn into_control(seconds: f64) -> usize {
    let v = FmuModel::variables().start_values();
    let c = read_config::<Planar2RFmu>(&v).unwrap();
    ((c.excitation_time + seconds) / c.sample_time).round() as usize
}

#[test]
fn without_gamma_min_the_torques_are_the_defaults_to_the_bit() {
    let (mut full, mut lean) = (Loop::new(controller(&[])), Loop::new(controller(&[(PLANAR2R.report_gamma_min, false)])));
    let mut control = 0;
    for _ in 0..into_control(3.0) {
        let (a, b) = (full.step(), lean.step());
        assert_eq!(a.tau, b.tau, "sample {}", full.k);
        assert_eq!(a.gamma.to_bits(), b.gamma.to_bits(), "sample {}", full.k);
        if a.mode == MODE_CONTROL {
            control += 1;
            assert!(a.gamma_min > 0.0 && b.gamma_min == 0.0, "gamma_min {} and {}", a.gamma_min, b.gamma_min);
        }
    }
    assert!(control > 250, "the law ran for {control} samples");
}

#[test]
fn warm_started_bounds_give_the_defaults_torques_to_rounding() {
    // The bounds agree to about 1e-14 of themselves (gamma measured 2.6e-14), the torques to
    // about 2e-10 of the largest (1.4e-10 N m of 0.7 N m over 3 s): the closed loop's states
    // carry each sample's rounding on. 1e-8 leaves room for another machine's rounding, and a
    // bound off by the warm start's worst case (about 1e-7 of itself, docs of
    // mfosc::synthesis::lanczos) would show at about 1e-6.
    let (mut fixed, mut warm) = (Loop::new(controller(&[])), Loop::new(controller(&[(PLANAR2R.lanczos_warm_start, true)])));
    let (mut worst, mut peak, mut gamma_worst, mut control) = (0.0f64, 0.0f64, 0.0f64, 0);
    for _ in 0..into_control(3.0) {
        let (a, b) = (fixed.step(), warm.step());
        if a.mode == MODE_CONTROL {
            control += 1;
            peak = a.tau.iter().fold(peak, |m, t| m.max(t.abs()));
            worst = a.tau.iter().zip(&b.tau).fold(worst, |m, (x, y)| m.max((x - y).abs()));
            gamma_worst = gamma_worst.max((a.gamma - b.gamma).abs() / a.gamma);
            assert!(((a.gamma_min - b.gamma_min) / a.gamma_min).abs() <= 1e-12, "gamma_min {} {}", a.gamma_min, b.gamma_min);
        }
    }
    assert!(control > 250, "the law ran for {control} samples");
    println!("warm start: torques differ by {worst:.1e} N m at most (peak {peak:.1} N m), gamma by {gamma_worst:.1e}");
    assert!(worst <= 1e-8 * peak, "torques differ by {worst:e} (peak {peak:e})");
    assert!(gamma_worst <= 1e-12, "gamma differs by {gamma_worst:e} of itself");
}

#[test]
fn a_restored_state_with_warm_starts_continues_to_the_bit() {
    let flags = [(PLANAR2R.lanczos_warm_start, true), (PLANAR2R.report_gamma_min, false)];
    let mut original = Loop::new(controller(&flags));
    original.run_to(into_control(1.0));
    // restored: a clone (its scratch rebuilt) and the postcard bytes of the FMU state
    let bytes = postcard::to_stdvec(&original.ctrl).expect("serialize");
    let restored: Controller<Planar2R> = postcard::from_bytes(&bytes).expect("deserialize");
    restored.validate_state().expect("a valid state");
    let mut copies = [
        Loop { ctrl: original.ctrl.clone(), ..Loop::new(controller(&flags)) },
        Loop { ctrl: restored, ..Loop::new(controller(&flags)) },
    ];
    for c in &mut copies {
        (c.q, c.qd, c.qdd, c.k) = (original.q, original.qd, original.qdd, original.k);
    }
    for _ in 0..200 {
        let a = original.step();
        assert_eq!(a.mode, MODE_CONTROL);
        for c in &mut copies {
            assert_eq!(c.step().tau, a.tau, "sample {}", original.k);
        }
    }
}
