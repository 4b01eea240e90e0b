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

/// A planar chain of uniform rods in the horizontal plane (no gravity), joint viscous friction.
struct ChainDynamics {
    length: Vec<f64>,
    mass: Vec<f64>,
    friction: f64,
}

impl ChainDynamics {
    /// qddot = M(q)^-1 (tau - C(q, qdot) qdot - b qdot), Kane's form: the generalized inertia
    /// forces are sum_k m_k Jv_k^T a_k + I_k Jw_k^T alpha_k with a_k = Jv_k qddot + (Jv_k
    /// qdot)' at qddot = 0 (the centripetal part) and Jw_k constant in the plane.
    fn qdd(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
        let n = q.len();
        let mut m = vec![vec![0.0; n]; n];
        let mut rhs: Vec<f64> = (0..n).map(|c| tau[c] - self.friction * qd[c]).collect();
        let (mut a, mut w) = (vec![0.0; n], vec![0.0; n]);
        let (mut sa, mut sw) = (0.0, 0.0);
        for k in 0..n {
            sa += q[k];
            sw += qd[k];
            a[k] = sa;
            w[k] = sw;
        }
        for k in 0..n {
            // Jv_k (2 x n): column c moves the links c..=k (link k at half its length)
            let mut jv = vec![[0.0; 2]; n];
            let mut cen = [0.0; 2];
            for s in 0..=k {
                let len = if s == k { 0.5 * self.length[s] } else { self.length[s] };
                for jc in jv.iter_mut().take(s + 1) {
                    jc[0] -= len * a[s].sin();
                    jc[1] += len * a[s].cos();
                }
                cen[0] -= len * w[s] * w[s] * a[s].cos();
                cen[1] -= len * w[s] * w[s] * a[s].sin();
            }
            let inertia = self.mass[k] * self.length[k] * self.length[k] / 12.0;
            for r in 0..n {
                for c in 0..n {
                    m[r][c] += self.mass[k] * (jv[r][0] * jv[c][0] + jv[r][1] * jv[c][1]);
                    if r <= k && c <= k {
                        m[r][c] += inertia;
                    }
                }
                rhs[r] -= self.mass[k] * (jv[r][0] * cen[0] + jv[r][1] * cen[1]);
            }
        }
        solve(m, rhs)
    }

    /// y = [q; qdot; qddot] after `dt` at the held torque (RK4, 20 substeps).
    fn step(&self, y: &[f64], tau: &[f64], dt: f64) -> Vec<f64> {
        let n = tau.len();
        let (mut q, mut qd) = (y[..n].to_vec(), y[n..2 * n].to_vec());
        let h = dt / 20.0;
        let f = |q: &[f64], qd: &[f64]| (qd.to_vec(), self.qdd(q, qd, tau));
        let add = |x: &[f64], d: &[f64], s: f64| x.iter().zip(d).map(|(a, b)| a + s * b).collect::<Vec<_>>();
        for _ in 0..20 {
            let (k1q, k1v) = f(&q, &qd);
            let (k2q, k2v) = f(&add(&q, &k1q, h / 2.0), &add(&qd, &k1v, h / 2.0));
            let (k3q, k3v) = f(&add(&q, &k2q, h / 2.0), &add(&qd, &k2v, h / 2.0));
            let (k4q, k4v) = f(&add(&q, &k3q, h), &add(&qd, &k3v, h));
            for c in 0..n {
                q[c] += h / 6.0 * (k1q[c] + 2.0 * k2q[c] + 2.0 * k3q[c] + k4q[c]);
                qd[c] += h / 6.0 * (k1v[c] + 2.0 * k2v[c] + 2.0 * k3v[c] + k4v[c]);
            }
        }
        let qdd = self.qdd(&q, &qd, tau);
        q.into_iter().chain(qd).chain(qdd).collect()
    }
}

/// Gaussian elimination with partial pivoting (M is small and positive definite).
fn solve(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        m.swap(c, p);
        b.swap(c, p);
        let (top, below) = m.split_at_mut(c + 1);
        let pivot = &top[c];
        for (r, row) in below.iter_mut().enumerate() {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[c + 1 + r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        x[r] = (b[r] - (r + 1..n).map(|k| m[r][k] * x[k]).sum::<f64>()) / m[r][r];
    }
    x
}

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
    let mut q_switch: Option<Vec<f64>> = None;
    let steps = ((t_start + 16.0) / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let r = reference(t);
        let mut out = SampleOutput::default();
        ctrl.advance_delayed(&inputs(&r, &y), &pending, &mut out).expect("a sample");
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
    Run { rms: (sum / count.max(1) as f64).sqrt(), max, drift, control_samples: control }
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
    // Without it the self-motion runs away (measured: the joints turn by tens of radians and
    // the error reaches metres): the term is what makes a redundant arm controllable.
    assert!(without.max > 0.1 && without.drift > 1.0, "{without:?}");
}
