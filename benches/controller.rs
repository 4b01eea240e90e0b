//! Benchmark of the controller's whole per-sample step in control, the cost a master pays per
//! sample (docs/results.md, "Per-sample cost of the controller"): `Controller::sample` plus
//! `Controller::commit`, i.e. the maps, the law's synthesis, the weight states, the window
//! update (2.32) and the predictor refresh, for every law, with the FMU's default parameters.
//!
//! * `control/<law>_<dt>`: one sample in control on the synthetic 2R arm
//!   (`identification::synthetic::Arm2R`, the plant FMU's nominal arm without friction),
//!   tracking a circle after the default 11 s excitation.
//!
//! Run: `cargo bench --bench controller`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion};
use mfosc::controller::{Controller, Inputs, SampleOutput};
use mfosc::fmu::{read_config, FmuRobot, MfoscPlanar2R, Planar2RFmu};
use mfosc::identification::synthetic::Arm2R;
use mfosc::kinematics::Planar2R;
use mfosc::variables::PLANAR2R;
use mfosc_fmi2::Model;

/// The controller in closed loop with the synthetic arm.
struct Loop {
    controller: Controller<Planar2R>,
    arm: Arm2R,
    q: [f64; 2],
    qd: [f64; 2],
    qdd: [f64; 2],
    dt: f64,
    k: u64,
    centre: [f64; 2],
    out: SampleOutput,
}

impl Loop {
    fn new(law: i32, dt: f64) -> Self {
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(PLANAR2R.law, law);
        v.set_r(PLANAR2R.sample_time, dt);
        let config = read_config::<Planar2RFmu>(&v).expect("the default parameters are valid");
        let controller =
            Controller::new(config, Planar2RFmu::robot(&v).expect("valid link lengths")).expect("valid configuration");
        let q: [f64; 2] = [0.7, 1.5];
        let centre = [q[0].cos() + (q[0] + q[1]).cos(), q[0].sin() + (q[0] + q[1]).sin()];
        Loop { controller, arm: Arm2R::default(), q, qd: [0.0; 2], qdd: [0.0; 2], dt, k: 0, centre, out: SampleOutput::default() }
    }

    /// One sample: the controller's sample and commit, then the arm over the interval.
    fn step(&mut self) -> f64 {
        let t = self.k as f64 * self.dt;
        let t_ref = (t - self.controller.config.excitation_time).max(0.0);
        // circle of 0.1 m radius, period 8 s, through the start point
        let w = 2.0 * std::f64::consts::PI / 8.0;
        let (c, s) = ((w * t_ref).cos(), (w * t_ref).sin());
        let a = 0.1;
        let r = [self.centre[0] + a * (c - 1.0), self.centre[1] + a * s, -a * w * s, a * w * c, -a * w * w * c, -a * w * w * s];
        let y = [self.q[0], self.q[1], self.qd[0], self.qd[1], self.qdd[0], self.qdd[1]];
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 2], f: &[0.0; 2] };
        self.controller.sample(&inputs, &mut self.out).expect("finite inputs");
        self.controller.commit(&inputs, &self.out).expect("commit");
        let tau = [self.out.tau[0], self.out.tau[1]];
        let (q, qd) = self.arm.step(self.q, self.qd, tau, self.dt);
        self.q = q;
        self.qd = qd;
        self.qdd = self.arm.qdd(q, qd, tau);
        self.k += 1;
        self.out.tracking_error
    }
}

fn bench_control(c: &mut Criterion) {
    let mut group = c.benchmark_group("control");
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    let laws = [(1, "hinf"), (2, "h2"), (3, "robust"), (4, "hybrid"), (5, "impedance"), (6, "bias_removal")];
    for dt in [0.01, 0.001] {
        for (law, name) in laws {
            let mut l = Loop::new(law, dt);
            let switch = (l.controller.config.excitation_time / dt).round() as u64;
            while l.k < switch + 10 {
                l.step();
            }
            assert!(l.controller.in_control(), "{name}: the law took over");
            let error = l.step();
            println!("control {name} dt = {dt}: tracking error {error:.2e} m at the first measured sample");
            group.bench_function(BenchmarkId::from_parameter(format!("{name}_{}ms", dt * 1e3)), |b| {
                b.iter(|| black_box(l.step()))
            });
            assert!(l.out.mode == 1, "{name}: still in control after the measurement");
        }
    }
    group.finish();
}

fn main() {
    let mut c = Criterion::default().without_plots().configure_from_args();
    bench_control(&mut c);
    c.final_summary();
}
