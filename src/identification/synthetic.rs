//! Synthetic data for tests and benchmarks (drawn from [`crate::rng`]): random i.i.d. samples, a random
//! stable linear system of known order, and the 2R arm's excitation (the controller's default
//! excitation and sampling convention, docs/design.md), simulated with the same conventions as
//! the numpy prototype the defaults come from.

pub use crate::rng::Rng;

/// A recorded experiment: `tau` (`len x n`) and `y` (`len x 3n`), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Joints.
    pub n: usize,
    /// `tau[k * n + a]`.
    pub tau: Vec<f64>,
    /// `y[k * 3n + a]`.
    pub y: Vec<f64>,
}

impl Record {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.tau.len() / self.n
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.tau.is_empty()
    }

    /// `tau_k`.
    pub fn tau(&self, k: usize) -> &[f64] {
        &self.tau[k * self.n..(k + 1) * self.n]
    }

    /// `y_k`.
    pub fn y(&self, k: usize) -> &[f64] {
        &self.y[k * 3 * self.n..(k + 1) * 3 * self.n]
    }
}

/// I.i.d. standard normal torques and outputs, plus a per-signal offset `offset * normal`
/// (so that the data have non-zero means, as joint positions do).
pub fn random_record(n: usize, len: usize, offset: f64, seed: u64) -> Record {
    let mut rng = Rng::new(seed);
    let off: Vec<f64> = (0..4 * n).map(|_| offset * rng.normal()).collect();
    let mut tau = Vec::with_capacity(len * n);
    let mut y = Vec::with_capacity(len * 3 * n);
    for _ in 0..len {
        for o in &off[..n] {
            tau.push(o + rng.normal());
        }
        for o in &off[n..] {
            y.push(o + rng.normal());
        }
    }
    Record { n, tau, y }
}

/// `x_{k+1} = A x_k + B tau_k`, `y_k = C x_k + D tau_k` with `nx` states, `n` inputs and `3n`
/// outputs; row-major dense matrices.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    /// Inputs.
    pub n: usize,
    /// Order.
    pub nx: usize,
    /// nx x nx.
    pub a: Vec<f64>,
    /// nx x n.
    pub b: Vec<f64>,
    /// 3n x nx.
    pub c: Vec<f64>,
    /// 3n x n.
    pub d: Vec<f64>,
}

impl LinearSystem {
    /// A random stable system: Gaussian `A` scaled so that its spectral norm (by power
    /// iteration on `A^T A`) is `radius < 1`, Gaussian `B`, `C`, `D`.
    pub fn random_stable(n: usize, nx: usize, radius: f64, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let mut a: Vec<f64> = (0..nx * nx).map(|_| rng.normal()).collect();
        let norm = spectral_norm(&a, nx);
        if norm > 0.0 {
            for v in &mut a {
                *v *= radius / norm;
            }
        }
        let b = (0..nx * n).map(|_| rng.normal()).collect();
        let c = (0..3 * n * nx).map(|_| rng.normal()).collect();
        let d = (0..3 * n * n).map(|_| rng.normal()).collect();
        LinearSystem { n, nx, a, b, c, d }
    }

    /// Simulates `len` samples from state `x0` (zero if `None`) driven by i.i.d. normal
    /// inputs from `seed`; returns the record and the final state.
    pub fn simulate(&self, len: usize, x0: Option<&[f64]>, seed: u64) -> (Record, Vec<f64>) {
        let (n, nx) = (self.n, self.nx);
        let mut rng = Rng::new(seed);
        let mut x = x0.map_or_else(|| vec![0.0; nx], |v| v.to_vec());
        let mut xn = vec![0.0; nx];
        let mut tau = Vec::with_capacity(len * n);
        let mut y = Vec::with_capacity(len * 3 * n);
        let mut u = vec![0.0; n];
        for _ in 0..len {
            for v in &mut u {
                *v = rng.normal();
            }
            let dot = |row: &[f64], v: &[f64]| row.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
            for r in 0..3 * n {
                y.push(dot(&self.c[r * nx..(r + 1) * nx], &x) + dot(&self.d[r * n..(r + 1) * n], &u));
            }
            for (r, xr) in xn.iter_mut().enumerate() {
                *xr = dot(&self.a[r * nx..(r + 1) * nx], &x) + dot(&self.b[r * n..(r + 1) * n], &u);
            }
            std::mem::swap(&mut x, &mut xn);
            tau.extend_from_slice(&u);
        }
        (Record { n, tau, y }, x)
    }
}

fn spectral_norm(a: &[f64], nx: usize) -> f64 {
    if nx == 0 {
        return 0.0;
    }
    let mut v = vec![1.0; nx];
    let mut w = vec![0.0; nx];
    let mut lambda = 0.0;
    for _ in 0..500 {
        // w = A^T A v
        let av: Vec<f64> = (0..nx).map(|r| (0..nx).map(|c| a[r * nx + c] * v[c]).sum()).collect();
        for (c, wc) in w.iter_mut().enumerate() {
            *wc = (0..nx).map(|r| a[r * nx + c] * av[r]).sum();
        }
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return 0.0;
        }
        for (vc, wc) in v.iter_mut().zip(&w) {
            *vc = wc / norm;
        }
        lambda = norm;
    }
    lambda.sqrt()
}

/// Planar two-link arm, uniform rods (centre of mass at mid-length, `I = m l^2 / 12`), no
/// gravity, no friction. Same model as the prototype's `arm.py`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm2R {
    /// Link masses (kg).
    pub m1: f64,
    /// Link 2 mass (kg).
    pub m2: f64,
    /// Link lengths (m).
    pub l1: f64,
    /// Link 2 length (m).
    pub l2: f64,
}

impl Default for Arm2R {
    fn default() -> Self {
        Arm2R { m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0 }
    }
}

impl Arm2R {
    /// Joint accelerations `M(q)^-1 (tau - c(q, qdot))`.
    pub fn qdd(&self, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        let (m1, m2, l1) = (self.m1, self.m2, self.l1);
        let (lc1, lc2) = (self.l1 / 2.0, self.l2 / 2.0);
        let (i1, i2) = (m1 * self.l1 * self.l1 / 12.0, m2 * self.l2 * self.l2 / 12.0);
        let c2 = q[1].cos();
        let a = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let b = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let d = m2 * lc2 * lc2 + i2;
        let h = m2 * l1 * lc2 * q[1].sin();
        let bias = [-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0]];
        let r0 = tau[0] - bias[0];
        let r1 = tau[1] - bias[1];
        let det = a * d - b * b;
        [(d * r0 - b * r1) / det, (a * r1 - b * r0) / det]
    }

    /// One RK4 step of length `dt` with the torque held.
    pub fn step(&self, q: [f64; 2], qd: [f64; 2], tau: [f64; 2], dt: f64) -> ([f64; 2], [f64; 2]) {
        let f = |s: [f64; 4]| -> [f64; 4] {
            let a = self.qdd([s[0], s[1]], [s[2], s[3]], tau);
            [s[2], s[3], a[0], a[1]]
        };
        let s = [q[0], q[1], qd[0], qd[1]];
        let add = |s: [f64; 4], k: [f64; 4], h: f64| -> [f64; 4] {
            [s[0] + h * k[0], s[1] + h * k[1], s[2] + h * k[2], s[3] + h * k[3]]
        };
        let k1 = f(s);
        let k2 = f(add(s, k1, 0.5 * dt));
        let k3 = f(add(s, k2, 0.5 * dt));
        let k4 = f(add(s, k3, dt));
        let mut o = [0.0; 4];
        for r in 0..4 {
            o[r] = s[r] + dt / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r]);
        }
        ([o[0], o[1]], [o[2], o[3]])
    }
}

/// The 2R arm's excitation (working formulation item 6, PRBS part).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmExcitation {
    /// The arm.
    pub arm: Arm2R,
    /// Sample time (s), also the RK4 step.
    pub dt: f64,
    /// Hold point and initial position (rad).
    pub q0: [f64; 2],
    /// PRBS amplitude per joint (N m).
    pub amplitude: [f64; 2],
    /// PRBS hold in samples.
    pub hold: usize,
    /// Joint hold `kp (q0 - q) - kd qdot`.
    pub kp: f64,
    /// Damping of the hold.
    pub kd: f64,
    /// PRBS seed.
    pub seed: u64,
}

impl Default for ArmExcitation {
    /// 1 ms, `q0 = (0.7, 1.5)`, +-8 / +-3 N m, 50 ms hold, hold torque `30 (q0 - q) - 10 qdot`.
    fn default() -> Self {
        ArmExcitation {
            arm: Arm2R::default(),
            dt: 1e-3,
            q0: [0.7, 1.5],
            amplitude: [8.0, 3.0],
            hold: 50,
            kp: 30.0,
            kd: 10.0,
            seed: 1,
        }
    }
}

impl ArmExcitation {
    /// Simulates `len` samples from rest at `q0`. The recorded torque is the total torque
    /// `tau_k` held over `[t_k, t_k+1)`; `y_k = [q; qdot; qddot]` at `t_k+1`, with `qddot`
    /// from `tau_k` at that state.
    pub fn simulate(&self, len: usize) -> Record {
        let mut rng = Rng::new(self.seed);
        let mut q = self.q0;
        let mut qd = [0.0; 2];
        let mut level = [0.0; 2];
        let hold = self.hold.max(1);
        let mut tau_rec = Vec::with_capacity(2 * len);
        let mut y_rec = Vec::with_capacity(6 * len);
        for k in 0..len {
            if k % hold == 0 {
                level = [self.amplitude[0] * rng.sign(), self.amplitude[1] * rng.sign()];
            }
            let tau = [
                level[0] + self.kp * (self.q0[0] - q[0]) - self.kd * qd[0],
                level[1] + self.kp * (self.q0[1] - q[1]) - self.kd * qd[1],
            ];
            let (qn, qdn) = self.arm.step(q, qd, tau, self.dt);
            q = qn;
            qd = qdn;
            let a = self.arm.qdd(q, qd, tau);
            tau_rec.extend_from_slice(&tau);
            y_rec.extend_from_slice(&[q[0], q[1], qd[0], qd[1], a[0], a[1]]);
        }
        Record { n: 2, tau: tau_rec, y: y_rec }
    }
}
