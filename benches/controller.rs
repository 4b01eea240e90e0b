//! Benchmark of the controller's whole per-sample step in control, the cost a master pays per
//! sample (docs/results.md, "Per-sample cost of the controller"): `Controller::sample` plus
//! `Controller::commit`, i.e. the maps, the law's synthesis, the weight states, the window
//! update (2.32) and the predictor refresh, for every law, with the FMU's default parameters.
//!
//! * `control/<law>_<dt>`: one sample in control on the synthetic 2R arm
//!   (`identification::synthetic::Arm2R`, the plant FMU's nominal arm without friction),
//!   tracking a circle after the default 11 s excitation.
//! * `ur5/...`: the same on the UR5 (n = 6), configured as the `MfoscUR5` FMU (l = 3, the
//!   posture term) or the `MfoscUR5Pose` FMU (l = 6) (their variables' defaults, those from the
//!   URDF's inertials at q0), on the URDF's rigid-body dynamics (RK4, 1 ms substeps; the arm's
//!   step is not timed), the 0.1 m circle: `hinf_10ms` (the default: the predictor of the
//!   excitation kept), `hinf_10ms_refreshed` (`refresh_in_control = true`: the predictor
//!   refreshed every sample), `pose_10ms`, and `hinf_1ms_h20` (1 ms, `horizon` = 20,
//!   `window` = 2000: the settings that track at 1 ms), and `hinf_10ms_lean`, `pose_10ms_lean`
//!   (`report_gamma_min = false`, `lanczos_warm_start = true`).
//!
//! * `parallel/...`: the `MfoscPlanar3RPR` FMU's controller (law = parallel) on a stand-in
//!   for the 3-RPR ([`ParallelLoop`]), the 0.1 m circle: `parallel_10ms`, `parallel_1ms`
//!   (the defaults) and `parallel_1ms_h20` (`horizon` = 20, which tracks to 0.1 mm at 1 ms),
//!   the latter also with `report_gamma_min = false` (`..._no_gamma_min`: the same torques),
//!   with `lanczos_warm_start` (`..._warm`) and with both (`..._lean`).
//!
//! Run: `cargo bench --bench controller`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion};
use mfosc::controller::{Controller, ControllerConfig, Inputs, SampleOutput};
use mfosc::fmu::{read_config, FmuRobot, MfoscPlanar2R, MfoscPlanar3RPR, Planar2RFmu, Planar3RprFmu, PLANAR3RPR};
use mfosc::identification::synthetic::Arm2R;
use mfosc::kinematics::{Kinematics, Planar2R, Robot};
use mfosc::parallel::Planar3Rpr;
use mfosc::synthesis::problem::BoundsSetup;
use mfosc::urdf::{arm_defaults, ChainSpec, PoseChain, SerialChain, UrdfSpec, URDF_DEFAULTS, URDF_WINDOW};
use mfosc::variables::PLANAR2R;
use mfosc_fmi2::Model;
use nalgebra::Vector3;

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
    fn new(law: i32, dt: f64, damping: i32) -> Self {
        let mut v = MfoscPlanar2R::variables().start_values();
        v.set_i(PLANAR2R.law, law);
        v.set_i(PLANAR2R.damping, damping);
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
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 2], f: &[0.0; 2], tau_p: &[] };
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
    // (law, damping, name): damping 2 is optimal damping (Theorem 6.1)
    let laws = [
        (1, 1, "hinf"),
        (2, 1, "h2"),
        (3, 1, "robust"),
        (4, 1, "hybrid"),
        (5, 1, "impedance"),
        (6, 1, "bias_removal"),
        (1, 2, "hinf_optimal_damping"),
        (2, 2, "h2_optimal_damping"),
        (3, 2, "robust_optimal_damping"),
    ];
    for dt in [0.01, 0.001] {
        for (law, damping, name) in laws {
            let mut l = Loop::new(law, dt, damping);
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

/// The UR5 as the `MfoscUR5` and `MfoscUR5Pose` FMUs see it; the defaults that come from the
/// inertials are set at run time from the same function fmu-build uses.
const UR5: UrdfSpec = UrdfSpec {
    chain: ChainSpec {
        identifier: "BenchUR5",
        summary: "",
        urdf: include_str!("../tests/data/ur5_robot.urdf"),
        base: Some("base_link"),
        tip: "tool0",
        joints: 6,
    },
    defaults: URDF_DEFAULTS,
};
mod position {
    mfosc::urdf_controller!(Ur5, super::UR5);
}
mod pose {
    mfosc::urdf_controller!(Ur5Pose, super::UR5, pose);
}

const UR5_Q0: [f64; 6] = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0];

/// A UR5 controller's configuration: the FMU `R`'s defaults, those from the inertials, then
/// `refresh_in_control`, the sample time, the horizon and the window.
fn ur5_config<R: FmuRobot>(refresh: bool, dt: f64, horizon: i32, window: i32) -> ControllerConfig {
    let l = &R::LAYOUT;
    let d = arm_defaults(&UR5.chain().expect("the UR5's URDF"), &UR5_Q0);
    let mut v = mfosc::fmu::Mfosc::<R>::variables().start_values();
    v.real_mut(l.excitation_amplitude).copy_from_slice(&d.excitation_amplitude);
    v.real_mut(l.hold_gain_scale).copy_from_slice(&d.hold_gain_scale);
    v.real_mut(l.tau_max).copy_from_slice(&d.tau_max);
    v.boolean[l.refresh_in_control.vr as usize] = refresh;
    v.set_r(l.sample_time, dt);
    v.set_i(l.horizon, horizon);
    v.set_i(l.window, window);
    read_config::<R>(&v).expect("the UR5 FMU's defaults are valid")
}

/// A UR5 controller in closed loop with the URDF's dynamics.
struct Ur5Loop<K: Robot> {
    controller: Controller<K>,
    arm: SerialChain,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    k: u64,
    dt: f64,
    /// The tip's pose at q0.
    start: [f64; 6],
    out: SampleOutput,
}

impl<K: Robot> Ur5Loop<K> {
    fn new(config: ControllerConfig, kinematics: K) -> Self {
        let arm = UR5.chain().expect("the UR5's URDF");
        let mut start = [0.0; 6];
        PoseChain(arm.clone()).forward(&UR5_Q0, &mut start);
        let dt = config.sample_time;
        let controller = Controller::new(config, kinematics).expect("valid configuration");
        Ur5Loop {
            controller,
            arm,
            q: UR5_Q0.to_vec(),
            qd: vec![0.0; 6],
            qdd: vec![0.0; 6],
            k: 0,
            dt,
            start,
            out: SampleOutput::default(),
        }
    }

    /// One sample; returns the time the controller took (sample and commit).
    fn step(&mut self) -> Duration {
        let dt = self.dt;
        let t_ref = (self.k as f64 * dt - self.controller.config.excitation_time).max(0.0);
        let (w, a) = (2.0 * std::f64::consts::PI / 8.0, 0.1);
        let (c, s) = ((w * t_ref).cos(), (w * t_ref).sin());
        let x = self.start;
        // the 0.1 m circle; a pose holds the start orientation: [p; theta; v; w; a; alpha]
        let (p, v, acc) =
            ([x[0], x[1] + a * (c - 1.0), x[2] + a * s], [0.0, -a * w * s, a * w * c], [0.0, -a * w * w * c, -a * w * w * s]);
        let r: Vec<f64> = if self.controller.config.dof == 6 {
            [&p[..], &x[3..], &v, &[0.0; 3], &acc, &[0.0; 3]].concat()
        } else {
            [p, v, acc].concat()
        };
        let y: Vec<f64> = self.q.iter().chain(&self.qd).chain(&self.qdd).copied().collect();
        let f = vec![0.0; self.controller.config.dof];
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 6], f: &f, tau_p: &[] };
        let start = Instant::now();
        self.controller.sample(&inputs, &mut self.out).expect("finite inputs");
        self.controller.commit(&inputs, &self.out).expect("commit");
        let took = start.elapsed();
        let tau = self.out.tau.to_vec();
        let substeps = (dt / 1e-3).round().max(1.0) as usize;
        for _ in 0..substeps {
            (self.q, self.qd) =
                self.arm.rk4_step(&self.q, &self.qd, |_| tau.clone(), Vector3::zeros(), dt / substeps as f64).expect("M(q) > 0");
        }
        self.qdd = self.arm.forward_dynamics(&self.q, &self.qd, &tau, Vector3::zeros()).expect("M(q) > 0").as_slice().to_vec();
        self.k += 1;
        took
    }
}

/// Excite, then time control samples of the loop.
fn bench_loop<K: Robot>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut l: Ur5Loop<K>,
) {
    let switch = (l.controller.config.excitation_time / l.dt).round() as u64;
    while l.k < switch + 10 {
        l.step();
    }
    assert!(l.controller.in_control(), "{name}: the law took over");
    group.bench_function(name, |b| b.iter_custom(|iters| (0..iters).map(|_| l.step()).sum()));
    println!("ur5 {name}: tracking error {:.2e} m after the measurement", l.out.tracking_error);
    assert!(l.out.mode == 1, "{name}: still in control after the measurement");
}

fn bench_ur5(c: &mut Criterion) {
    let mut group = c.benchmark_group("ur5");
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    let arm = || UR5.chain().expect("the UR5's URDF");
    let window = URDF_WINDOW;
    bench_loop(&mut group, "hinf_10ms", Ur5Loop::new(ur5_config::<position::Ur5>(false, 0.01, 10, window), arm()));
    bench_loop(&mut group, "hinf_10ms_refreshed", Ur5Loop::new(ur5_config::<position::Ur5>(true, 0.01, 10, window), arm()));
    bench_loop(&mut group, "pose_10ms", Ur5Loop::new(ur5_config::<pose::Ur5Pose>(false, 0.01, 10, window), PoseChain(arm())));
    bench_loop(&mut group, "hinf_1ms_h20", Ur5Loop::new(ur5_config::<position::Ur5>(false, 0.001, 20, 2000), arm()));
    let lean = |mut c: ControllerConfig| {
        c.bounds = BoundsSetup { report_gamma_min: false, warm_start: true };
        c
    };
    bench_loop(&mut group, "hinf_10ms_lean", Ur5Loop::new(lean(ur5_config::<position::Ur5>(false, 0.01, 10, window)), arm()));
    bench_loop(
        &mut group,
        "pose_10ms_lean",
        Ur5Loop::new(lean(ur5_config::<pose::Ur5Pose>(false, 0.01, 10, window)), PoseChain(arm())),
    );
    group.finish();
}

/// The `MfoscPlanar3RPR` controller on a stand-in for the 3-RPR: the platform a rigid body of
/// constant inertia diag(6 kg, 6 kg, 0.3 kg m2) driven through the legs, M Xddot = J_a^T tau
/// (the plant FMU's closed chain is not linked here: its library exports FMI symbols). The
/// controller's work does not depend on the plant's fidelity; its maps are the 3-RPR's.
struct ParallelLoop {
    controller: Controller<Planar3Rpr>,
    robot: Planar3Rpr,
    x: Vector3<f64>,
    xd: Vector3<f64>,
    xdd: Vector3<f64>,
    dt: f64,
    k: u64,
    out: SampleOutput,
}

impl ParallelLoop {
    /// The controller of `law` at `dt` and `horizon`, with `report_gamma_min` and
    /// `lanczos_warm_start` as given.
    fn new(law: i32, dt: f64, horizon: i32, (report_gamma_min, warm_start): (bool, bool)) -> Self {
        let mut v = MfoscPlanar3RPR::variables().start_values();
        v.set_i(PLANAR3RPR.law, law);
        v.set_i(PLANAR3RPR.horizon, horizon);
        v.set_r(PLANAR3RPR.sample_time, dt);
        v.set_b(PLANAR3RPR.report_gamma_min, report_gamma_min);
        v.set_b(PLANAR3RPR.lanczos_warm_start, warm_start);
        let config = read_config::<Planar3RprFmu>(&v).expect("the default parameters are valid");
        let robot = Planar3Rpr::default_robot();
        let controller = Controller::new(config, robot).expect("valid configuration");
        let x = Vector3::from(robot.home);
        ParallelLoop { controller, robot, x, xd: Vector3::zeros(), xdd: Vector3::zeros(), dt, k: 0, out: SampleOutput::default() }
    }

    fn step(&mut self) -> Duration {
        let t = self.k as f64 * self.dt;
        let t_ref = (t - self.controller.config.excitation_time).max(0.0);
        let w = 2.0 * std::f64::consts::PI / 8.0;
        let (c, s, a) = ((w * t_ref).cos(), (w * t_ref).sin(), 0.1);
        let h = self.robot.home;
        let r = [h[0] + a * (c - 1.0), h[1] + a * s, h[2], -a * w * s, a * w * c, 0.0, -a * w * w * c, -a * w * w * s, 0.0];
        let xa = [self.x[0], self.x[1], self.x[2]];
        let ja = self.robot.inverse_jacobian(&xa);
        let (qa, qd) = (self.robot.actuators(&xa), ja * self.xd);
        let qdd = ja * self.xdd + self.robot.inverse_jacobian_dot(&xa, &self.xd) * self.xd;
        let y = [qa[0], qa[1], qa[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2]];
        let inputs = Inputs { r: &r, y: &y, tau_g: &[0.0; 3], f: &[0.0; 3], tau_p: &[0.0; 6] };
        let start = Instant::now();
        self.controller.sample(&inputs, &mut self.out).expect("finite inputs");
        self.controller.commit(&inputs, &self.out).expect("commit");
        let elapsed = start.elapsed();
        let tau = Vector3::new(self.out.tau[0], self.out.tau[1], self.out.tau[2]);
        let minv = Vector3::new(1.0 / 6.0, 1.0 / 6.0, 1.0 / 0.3);
        let substeps = 10;
        let hs = self.dt / substeps as f64;
        for _ in 0..substeps {
            let xa = [self.x[0], self.x[1], self.x[2]];
            self.xdd = (self.robot.inverse_jacobian(&xa).transpose() * tau).component_mul(&minv);
            self.xd += hs * self.xdd;
            self.x += hs * self.xd;
        }
        self.k += 1;
        elapsed
    }
}

fn bench_parallel(c: &mut Criterion) {
    let mut group = c.benchmark_group("parallel");
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    const DEFAULT: (bool, bool) = (true, false);
    for (name, law, dt, horizon, bounds) in [
        ("parallel_10ms", 7, 0.01, 10, DEFAULT),
        ("parallel_1ms", 7, 0.001, 10, DEFAULT),
        ("parallel_1ms_h20", 7, 0.001, 20, DEFAULT),
        ("parallel_1ms_h20_no_gamma_min", 7, 0.001, 20, (false, false)),
        ("parallel_1ms_h20_warm", 7, 0.001, 20, (true, true)),
        ("parallel_1ms_h20_lean", 7, 0.001, 20, (false, true)),
    ] {
        let mut l = ParallelLoop::new(law, dt, horizon, bounds);
        let switch = (l.controller.config.excitation_time / dt).round() as u64;
        while l.k < switch + 10 {
            l.step();
        }
        assert!(l.controller.in_control(), "{name}: the law took over");
        group.bench_function(name, |b| b.iter_custom(|iters| (0..iters).map(|_| l.step()).sum()));
        println!("parallel {name}: tracking error {:.2e} m after the measurement", l.out.tracking_error);
        assert!(l.out.mode == 1, "{name}: still in control after the measurement");
    }
    group.finish();
}

fn main() {
    let mut c = Criterion::default().without_plots().configure_from_args();
    bench_control(&mut c);
    bench_ur5(&mut c);
    bench_parallel(&mut c);
    c.final_summary();
}
