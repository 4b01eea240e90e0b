//! Shared by the Rust integration tests: a counting allocator (every test binary that includes
//! this module counts its heap allocations per thread), and the closed loop of the tests on other
//! arms: the controller of the 2R FMU's defaults re-sized for the arm, its plant integrated from
//! a URDF's rigid-body dynamics (urdf-chain), and what a run measures.
#![allow(dead_code)]

use mfosc::controller::{Controller, ControllerConfig, Inputs, SampleOutput};
use mfosc::fmu::{read_config, Planar2RFmu};
use mfosc::identification::IdentificationConfig;
use mfosc::kinematics::Robot;
use mfosc::urdf::SerialChain;
use mfosc::variables::MODE_CONTROL;
use mfosc::FmuModel;
use mfosc_fmi2::Model;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The 2R tests' reference [x_r; xdot_r; xddot_r] at t: held at `centre` until `t0`, then a
/// circle of 5 cm at 0.5 rad/s through it.
pub fn circle_5cm(t: f64, t0: f64, centre: [f64; 2]) -> [f64; 6] {
    let (s, c) = (0.5 * (t - t0).max(0.0)).sin_cos();
    let on = if t >= t0 { 1.0 } else { 0.0 };
    [centre[0] + 0.05 * (c - 1.0), centre[1] + 0.05 * s, -0.025 * s * on, 0.025 * c * on, -0.0125 * c * on, -0.0125 * s * on]
}

/// Counts the heap allocations of the current thread.
struct Counting;
std::thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
// SAFETY: forwards to the system allocator; the counter is a const-initialized thread-local Cell.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations of the current thread so far.
pub fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

/// The sample time of the runs (s).
pub const DT: f64 = 0.01;

/// The 2R FMU's default configuration, sized for n joints, l coordinates and a window of
/// `window` samples (the identification's solver, tolerance and rebuild period kept).
pub fn sized_config(n: usize, l: usize, window: usize) -> ControllerConfig {
    let mut c = read_config::<Planar2RFmu>(&FmuModel::variables().start_values()).expect("the defaults are valid");
    let defaults = c.identification.clone();
    (c.joints, c.dof, c.window) = (n, l, window);
    c.identification = IdentificationConfig::new(n, c.horizon, window);
    c.identification.method = defaults.method;
    c.identification.rank_tolerance = defaults.rank_tolerance;
    c.identification.rebuild_period = defaults.rebuild_period;
    c.f_desired = vec![0.0; l];
    c.excitation.gain_scale = vec![1.0; n];
    c
}

/// A planar chain of uniform rods in the horizontal plane as a URDF: joint k turns about z at
/// the end of link k - 1, link k of `length[k]` m and `mass[k]` kg along its x axis; the tip
/// link `tool` at the end of the last one.
pub fn planar_urdf(length: &[f64], mass: &[f64]) -> String {
    let mut xml = String::from(r#"<robot name="planar"><link name="base"/>"#);
    let mut parent = ("base".to_string(), 0.0);
    for (k, (l, m)) in length.iter().zip(mass).enumerate() {
        let i = m * l * l / 12.0;
        xml += &format!(
            r#"<link name="l{k}"><inertial><mass value="{m}"/><origin xyz="{c} 0 0"/>
               <inertia ixx="{t}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial></link>
               <joint name="j{k}" type="continuous"><parent link="{p}"/><child link="l{k}"/>
               <origin xyz="{o} 0 0"/><axis xyz="0 0 1"/></joint>"#,
            c = l / 2.0,
            t = 1e-6 * i,
            p = parent.0,
            o = parent.1
        );
        parent = (format!("l{k}"), *l);
    }
    xml + &format!(
        r#"<link name="tool"/><joint name="tool" type="fixed"><parent link="{}"/><child link="tool"/><origin xyz="{} 0 0"/></joint></robot>"#,
        parent.0, parent.1
    )
}

/// y = [q; qdot; qddot] of `arm` after `DT` at the held torque, no gravity, joint viscous
/// friction `friction` (N m s/rad): RK4 at 1 ms, qddot at the end of the step.
pub fn step(arm: &SerialChain, friction: f64, y: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = tau.len();
    let (mut q, mut v) = (y[..n].to_vec(), y[n..2 * n].to_vec());
    let applied = |v: &[f64]| -> Vec<f64> { tau.iter().zip(v).map(|(t, w)| t - friction * w).collect() };
    for _ in 0..10 {
        (q, v) = arm.rk4_step(&q, &v, applied, Vector3::zeros(), DT / 10.0).expect("M(q) > 0");
    }
    let a = arm.forward_dynamics(&q, &v, &applied(&v), Vector3::zeros()).expect("M(q) > 0");
    q.into_iter().chain(v).chain(a.iter().copied()).collect()
}

/// What a run measured after the law took over.
#[derive(Debug)]
pub struct Run {
    /// RMS and max of |x_r - x| after the first second of control (m).
    pub rms: f64,
    pub max: f64,
    /// Largest joint excursion from the posture at the switch to control (rad).
    pub drift: f64,
    /// Largest |tau| in control (N m).
    pub tau_peak: f64,
    pub control_samples: usize,
    /// Heap allocations of the controller over its 100th to 200th control samples.
    pub allocated: usize,
}

/// The closed loop under the FMU's one-sample-delay sampling, from rest at `q0`, for
/// `excitation_time + seconds`: `reference(t)` = [x_r; xdot_r; xddot_r], `plant(y, tau)` the
/// y one sample later. Panics if the arm's state turns non-finite.
pub fn closed_loop<K: Robot>(
    ctrl: &mut Controller<K>,
    q0: &[f64],
    reference: impl Fn(f64) -> Vec<f64>,
    mut plant: impl FnMut(&[f64], &[f64]) -> Vec<f64>,
    seconds: f64,
) -> Run {
    let (n, l) = (q0.len(), ctrl.config.dof);
    let t_start = ctrl.config.excitation_time;
    let (tau_g, f) = (vec![0.0; n], vec![0.0; l]);
    let mut y: Vec<f64> = q0.iter().copied().chain(vec![0.0; 2 * n]).collect();
    let mut pending = SampleOutput::default();
    let r0 = reference(0.0);
    ctrl.sample(&Inputs { r: &r0, y: &y, tau_g: &tau_g, f: &f, tau_p: &[] }, &mut pending).expect("first sample");
    let mut run = Run { rms: 0.0, max: 0.0, drift: 0.0, tau_peak: 0.0, control_samples: 0, allocated: 0 };
    let (mut sum, mut count, mut q_switch) = (0.0, 0usize, None);
    for k in 0..((t_start + seconds) / DT).round() as usize {
        let t = k as f64 * DT;
        let r = reference(t);
        let mut out = SampleOutput::default();
        let before = allocations();
        ctrl.advance_delayed(&Inputs { r: &r, y: &y, tau_g: &tau_g, f: &f, tau_p: &[] }, &pending, &mut out).expect("a sample");
        if (100..200).contains(&run.control_samples) {
            run.allocated += allocations() - before;
        }
        if pending.mode == MODE_CONTROL {
            run.control_samples += 1;
            let qs: &Vec<f64> = q_switch.get_or_insert_with(|| y[..n].to_vec());
            run.drift = run.drift.max(y[..n].iter().zip(qs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max));
            run.tau_peak = run.tau_peak.max(pending.tau.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
            if t >= t_start + 1.0 {
                sum += out.tracking_error * out.tracking_error;
                run.max = run.max.max(out.tracking_error);
                count += 1;
            }
        }
        y = plant(&y, &pending.tau);
        assert!(y.iter().all(|v| v.is_finite()), "the arm diverged at t = {t}");
        pending = out;
    }
    run.rms = (sum / count.max(1) as f64).sqrt();
    run
}
