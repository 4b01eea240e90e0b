//! Frequency weights (thesis 3.32-3.36): s-domain channel weights set by the user, their Tustin
//! discretization at the controller's sample time, block-diagonal assembly into the square error
//! weight W1 (3n) and torque weight W2 (n), and the horizon matrices H (3.33), Gamma (3.35) and
//! Q = H^T H. faer matrices as in the rest of the crate (see `kinematics`).

use faer::prelude::*;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Errors in weight specifications.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// A parameter is not finite or out of its range.
    #[error("invalid weight parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The sample time is not a positive finite number.
    #[error("invalid sample time {0} s: must be positive and finite")]
    InvalidSampleTime(f64),
    /// Matrix sizes do not fit together.
    #[error("inconsistent state-space dimensions: {0}")]
    Dimensions(&'static str),
    /// I - (dt/2) A is singular, so the Tustin map is undefined (a pole at s = 2/dt).
    #[error("Tustin discretization undefined: I - (dt/2) A is singular")]
    TustinSingular,
}

/// Continuous-time LTI system xdot = A x + B u, y = C x + D u (an s-domain weight).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousStateSpace {
    /// State matrix (nx x nx).
    pub a: Mat<f64>,
    /// Input matrix (nx x nu).
    pub b: Mat<f64>,
    /// Output matrix (ny x nx).
    pub c: Mat<f64>,
    /// Feedthrough (ny x nu).
    pub d: Mat<f64>,
}

/// Discrete LTI system x_{k+1} = A x_k + B u_k, z_k = C x_k + D u_k (3.32) with sample time dt.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix (nx x nx).
    pub a: Mat<f64>,
    /// Input matrix (nx x nu).
    pub b: Mat<f64>,
    /// Output matrix (ny x nx).
    pub c: Mat<f64>,
    /// Feedthrough (ny x nu).
    pub d: Mat<f64>,
    /// Sample time in s (used by [`StateSpace::bode`]).
    pub dt: f64,
}

/// State of a [`StateSpace`] with the scratch that lets [`StateSpace::step`] run without allocating.
#[derive(Debug, Clone, PartialEq)]
pub struct SsState {
    /// The state vector x_k (nx).
    pub x: Vec<f64>,
    next: Vec<f64>,
}

impl SsState {
    /// A zero state of dimension nx.
    pub fn zeros(nx: usize) -> Self {
        Self { x: vec![0.0; nx], next: vec![0.0; nx] }
    }
}

fn check_dims(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>) -> Result<(), WeightError> {
    let nx = a.nrows();
    if a.ncols() != nx {
        return Err(WeightError::Dimensions("A must be square"));
    }
    if b.nrows() != nx || c.ncols() != nx {
        return Err(WeightError::Dimensions("B rows and C columns must equal the state dimension"));
    }
    if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
        return Err(WeightError::Dimensions("D must be ny x nu"));
    }
    Ok(())
}

fn block_diag_mats(blocks: &[&Mat<f64>]) -> Mat<f64> {
    let r: usize = blocks.iter().map(|m| m.nrows()).sum();
    let c: usize = blocks.iter().map(|m| m.ncols()).sum();
    let mut out = Mat::zeros(r, c);
    let (mut i, mut j) = (0, 0);
    for m in blocks {
        out.as_mut().submatrix_mut(i, j, m.nrows(), m.ncols()).copy_from(m.as_ref());
        i += m.nrows();
        j += m.ncols();
    }
    out
}

impl ContinuousStateSpace {
    /// A continuous system from its matrices, checking the sizes.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, WeightError> {
        check_dims(&a, &b, &c, &d)?;
        Ok(Self { a, b, c, d })
    }

    /// Bilinear (Tustin) discretization s = (2/dt)(z - 1)/(z + 1).
    ///
    /// With M = I - (dt/2) A: Ad = M^-1 (I + (dt/2) A), Bd = M^-1 B dt, Cd = C M^-1,
    /// Dd = D + (dt/2) C M^-1 B (the same realization as scipy's `cont2discrete(..., 'bilinear')`,
    /// so states compare one to one with the numpy prototype).
    pub fn tustin(&self, dt: f64) -> Result<StateSpace, WeightError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(WeightError::InvalidSampleTime(dt));
        }
        let nx = self.a.nrows();
        if nx == 0 {
            return Ok(StateSpace { a: self.a.clone(), b: self.b.clone(), c: self.c.clone(), d: self.d.clone(), dt });
        }
        let eye = Mat::<f64>::identity(nx, nx);
        let m = &eye - &self.a * (0.5 * dt);
        let lu = m.partial_piv_lu();
        let ad = lu.solve(&eye + &self.a * (0.5 * dt));
        let bd = lu.solve(&self.b * dt);
        // C M^-1 = (M^-T C^T)^T
        let cd = lu.solve_transpose(self.c.transpose().to_owned()).transpose().to_owned();
        let dd = &self.d + &self.c * &bd * 0.5;
        let ok = |x: &Mat<f64>| (0..x.ncols()).all(|j| (0..x.nrows()).all(|i| x[(i, j)].is_finite()));
        if !(ok(&ad) && ok(&bd) && ok(&cd) && ok(&dd)) {
            return Err(WeightError::TustinSingular);
        }
        Ok(StateSpace { a: ad, b: bd, c: cd, d: dd, dt })
    }
}

impl StateSpace {
    /// A discrete system from its matrices and sample time, checking the sizes.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>, dt: f64) -> Result<Self, WeightError> {
        check_dims(&a, &b, &c, &d)?;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(WeightError::InvalidSampleTime(dt));
        }
        Ok(Self { a, b, c, d, dt })
    }

    /// State dimension nx.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension nu.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Output dimension ny.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// A zero state for this system.
    pub fn zero_state(&self) -> SsState {
        SsState::zeros(self.states())
    }

    /// One sample of (3.32): z = C x + D u into `z`, then x <- A x + B u; no allocation.
    pub fn step(&self, state: &mut SsState, u: &[f64], z: &mut [f64]) {
        let (nx, nu, ny) = (self.states(), self.inputs(), self.outputs());
        assert_eq!(state.x.len(), nx, "state dimension");
        assert_eq!(u.len(), nu, "input dimension");
        assert_eq!(z.len(), ny, "output dimension");
        for (r, zr) in z.iter_mut().enumerate() {
            let mut v = 0.0;
            for k in 0..nx {
                v += self.c[(r, k)] * state.x[k];
            }
            for (k, uk) in u.iter().enumerate().take(nu) {
                v += self.d[(r, k)] * uk;
            }
            *zr = v;
        }
        for r in 0..nx {
            let mut v = 0.0;
            for k in 0..nx {
                v += self.a[(r, k)] * state.x[k];
            }
            for (k, uk) in u.iter().enumerate().take(nu) {
                v += self.b[(r, k)] * uk;
            }
            state.next[r] = v;
        }
        std::mem::swap(&mut state.x, &mut state.next);
    }

    /// Block-diagonal connection of systems with the same sample time (inputs, outputs and states stacked in order).
    pub fn block_diag(systems: &[StateSpace]) -> Result<StateSpace, WeightError> {
        let first = systems.first().ok_or(WeightError::Dimensions("no systems to connect"))?;
        if systems.iter().any(|s| s.dt != first.dt) {
            return Err(WeightError::Dimensions("block_diag needs one sample time"));
        }
        let pick = |f: fn(&StateSpace) -> &Mat<f64>| block_diag_mats(&systems.iter().map(f).collect::<Vec<_>>());
        Ok(StateSpace { a: pick(|s| &s.a), b: pick(|s| &s.b), c: pick(|s| &s.c), d: pick(|s| &s.d), dt: first.dt })
    }

    /// Markov parameters D, CB, CAB, ..., C A^{i-2} B (the first i impulse-response samples).
    pub fn markov_parameters(&self, i: usize) -> Vec<Mat<f64>> {
        let mut out = Vec::with_capacity(i);
        if i == 0 {
            return out;
        }
        out.push(self.d.clone());
        let mut ca = self.c.clone(); // C A^m
        for _ in 1..i {
            out.push(&ca * &self.b);
            ca = &ca * &self.a;
        }
        out
    }

    /// Lower block-triangular Toeplitz matrix of the Markov parameters over horizon i (3.33), (ny i) x (nu i).
    pub fn markov_toeplitz(&self, i: usize) -> Mat<f64> {
        let (ny, nu) = (self.outputs(), self.inputs());
        let mk = self.markov_parameters(i);
        let mut h = Mat::zeros(ny * i, nu * i);
        for r in 0..i {
            for c in 0..=r {
                h.as_mut().submatrix_mut(r * ny, c * nu, ny, nu).copy_from(mk[r - c].as_ref());
            }
        }
        h
    }

    /// Extended observability matrix [C; CA; ...; C A^{i-1}] (3.35), (ny i) x nx.
    pub fn observability(&self, i: usize) -> Mat<f64> {
        let (ny, nx) = (self.outputs(), self.states());
        let mut g = Mat::zeros(ny * i, nx);
        let mut ca = self.c.clone();
        for r in 0..i {
            g.as_mut().submatrix_mut(r * ny, 0, ny, nx).copy_from(ca.as_ref());
            if r + 1 < i {
                ca = &ca * &self.a;
            }
        }
        g
    }

    /// Frequency response G(e^{j w dt}) = C (zI - A)^-1 B + D at one angular frequency w (rad/s), as (re, im) ny x nu.
    pub fn frequency_response(&self, omega: f64) -> (Mat<f64>, Mat<f64>) {
        let (nx, nu, ny) = (self.states(), self.inputs(), self.outputs());
        let (zr, zi) = ((omega * self.dt).cos(), (omega * self.dt).sin());
        if nx == 0 {
            return (self.d.clone(), Mat::zeros(ny, nu));
        }
        // (zI - A) X = B with z = zr + j zi, as the real system [zr I - A, -zi I; zi I, zr I - A]
        let mut m = Mat::<f64>::zeros(2 * nx, 2 * nx);
        for r in 0..nx {
            for c in 0..nx {
                let v = if r == c { zr } else { 0.0 } - self.a[(r, c)];
                m[(r, c)] = v;
                m[(nx + r, nx + c)] = v;
            }
            m[(r, nx + r)] = -zi;
            m[(nx + r, r)] = zi;
        }
        let mut rhs = Mat::<f64>::zeros(2 * nx, nu);
        rhs.as_mut().submatrix_mut(0, 0, nx, nu).copy_from(self.b.as_ref());
        let x = m.partial_piv_lu().solve(rhs);
        let re = &self.c * x.submatrix(0, 0, nx, nu) + &self.d;
        let im = &self.c * x.submatrix(nx, 0, nx, nu);
        (re, im)
    }

    /// Bode data of the discrete weight: per frequency (rad/s), the ny x nu magnitudes (absolute, not dB) and phases (rad, in (-pi, pi]).
    ///
    /// For the diagonal weights built here, entry (k, k) is channel k. Frequencies above the
    /// Nyquist frequency pi/dt alias, as for any discrete system.
    pub fn bode(&self, omegas: &[f64]) -> (Vec<Mat<f64>>, Vec<Mat<f64>>) {
        let mut mags = Vec::with_capacity(omegas.len());
        let mut phases = Vec::with_capacity(omegas.len());
        for &w in omegas {
            let (re, im) = self.frequency_response(w);
            mags.push(Mat::from_fn(re.nrows(), re.ncols(), |r, c| re[(r, c)].hypot(im[(r, c)])));
            phases.push(Mat::from_fn(re.nrows(), re.ncols(), |r, c| im[(r, c)].atan2(re[(r, c)])));
        }
        (mags, phases)
    }
}

/// One channel's s-domain weight (a scalar transfer function), as the user sets it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ChannelWeight {
    /// A constant gain (no state).
    Constant {
        /// The gain.
        gain: f64,
    },
    /// gain (s + zero)/(s + pole), zero and pole in rad/s; without a zero, gain / (s + pole).
    ///
    /// Without a zero the weight is strictly proper in s (the thesis asks for relative degree 0);
    /// Tustin still gives it a feedthrough gain dt / (2 + pole dt), small at small dt.
    FirstOrder {
        /// Gain (the high-frequency gain when the zero is present).
        gain: f64,
        /// Zero in rad/s (>= 0), or none.
        zero: Option<f64>,
        /// Pole in rad/s (>= 0; 0 is an integrator).
        pole: f64,
    },
    /// The mixed-sensitivity form (s/M + w_B)/(s + w_B A): high-frequency gain 1/M, low-frequency gain 1/A, crossover near w_B.
    MixedSensitivity {
        /// M > 0 (the inverse of the high-frequency gain).
        m: f64,
        /// Bandwidth w_B > 0 in rad/s.
        w_b: f64,
        /// A >= 0 (the inverse of the low-frequency gain; 0 is an integrator).
        a: f64,
    },
}

fn param(name: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), WeightError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(WeightError::InvalidParameter { name, value, reason })
    }
}

impl ChannelWeight {
    /// The weight as gain, optional zero, pole of gain (s + zero)/(s + pole) (`None` pole for a constant).
    pub fn gain_zero_pole(&self) -> (f64, Option<f64>, Option<f64>) {
        match *self {
            ChannelWeight::Constant { gain } => (gain, None, None),
            ChannelWeight::FirstOrder { gain, zero, pole } => (gain, zero, Some(pole)),
            // (s/M + w_B)/(s + w_B A) = (1/M)(s + M w_B)/(s + w_B A)
            ChannelWeight::MixedSensitivity { m, w_b, a } => (1.0 / m, Some(m * w_b), Some(w_b * a)),
        }
    }

    /// Check the parameters: finite, zero and pole >= 0 (minimum phase, stable or integrating), M, w_B > 0, A >= 0.
    pub fn validate(&self) -> Result<(), WeightError> {
        match *self {
            ChannelWeight::Constant { gain } => param("gain", gain, true, "must be finite"),
            ChannelWeight::FirstOrder { gain, zero, pole } => {
                param("gain", gain, true, "must be finite")?;
                if let Some(z) = zero {
                    param("zero", z, z >= 0.0, "must be finite and >= 0 rad/s (minimum phase)")?;
                }
                param("pole", pole, pole >= 0.0, "must be finite and >= 0 rad/s (stable or integrator)")
            }
            ChannelWeight::MixedSensitivity { m, w_b, a } => {
                param("M", m, m > 0.0, "must be finite and > 0")?;
                param("w_B", w_b, w_b > 0.0, "must be finite and > 0 rad/s")?;
                param("A", a, a >= 0.0, "must be finite and >= 0")
            }
        }
    }

    /// Continuous realization: A = -pole, B = 1, C = gain (zero - pole), D = gain (C = gain, D = 0 without a zero).
    pub fn continuous(&self) -> Result<ContinuousStateSpace, WeightError> {
        self.validate()?;
        let s = |v: f64| Mat::from_fn(1, 1, |_, _| v);
        Ok(match self.gain_zero_pole() {
            (g, _, None) => ContinuousStateSpace { a: Mat::zeros(0, 0), b: Mat::zeros(0, 1), c: Mat::zeros(1, 0), d: s(g) },
            (g, Some(z), Some(p)) => ContinuousStateSpace { a: s(-p), b: s(1.0), c: s(g * (z - p)), d: s(g) },
            (g, None, Some(p)) => ContinuousStateSpace { a: s(-p), b: s(1.0), c: s(g), d: s(0.0) },
        })
    }

    /// Tustin discretization at sample time dt (a 1-input, 1-output [`StateSpace`]).
    pub fn tustin(&self, dt: f64) -> Result<StateSpace, WeightError> {
        self.continuous()?.tustin(dt)
    }

    /// The s-domain response W(j w) as (re, im), for comparing with the discrete weight.
    pub fn frequency_response_s(&self, omega: f64) -> (f64, f64) {
        let (g, z, p) = self.gain_zero_pole();
        let Some(p) = p else { return (g, 0.0) };
        // numerator (z + j w) or 1, denominator (p + j w)
        let (nr, ni) = match z {
            Some(z) => (z, omega),
            None => (1.0, 0.0),
        };
        let den = p * p + omega * omega;
        (g * (nr * p + ni * omega) / den, g * (ni * p - nr * omega) / den)
    }
}

/// Square diagonal weight from one s-domain weight per channel, Tustin at dt, channel k on input/output k.
pub fn diagonal_weight(channels: &[ChannelWeight], dt: f64) -> Result<StateSpace, WeightError> {
    if channels.is_empty() {
        return Err(WeightError::Dimensions("a weight needs at least one channel"));
    }
    let sys = channels.iter().map(|c| c.tustin(dt)).collect::<Result<Vec<_>, _>>()?;
    StateSpace::block_diag(&sys)
}

/// The error weight W1 (3n x 3n) acting on e = [dq; dqdot; dqddot]: rows 0..n position, n..2n velocity, 2n..3n acceleration.
pub fn error_weight(
    n: usize,
    position: ChannelWeight,
    velocity: ChannelWeight,
    acceleration: ChannelWeight,
    dt: f64,
) -> Result<StateSpace, WeightError> {
    let ch: Vec<ChannelWeight> = [position, velocity, acceleration].iter().flat_map(|c| std::iter::repeat_n(*c, n)).collect();
    diagonal_weight(&ch, dt)
}

/// The weights of the robust law (Theorem 3.3): W3 on the torque (n x n) and W4 from the
/// uncertainty s to y = [q; qdot; qddot] (3n x 3n, one channel weight per block of y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyDesign {
    /// W3, every joint torque.
    pub w3: ChannelWeight,
    /// W4 on the q, qdot and qddot rows.
    pub w4: [ChannelWeight; 3],
}

impl Default for UncertaintyDesign {
    fn default() -> Self {
        Self {
            w3: ChannelWeight::Constant { gain: 0.1 },
            w4: [
                ChannelWeight::Constant { gain: 1e-5 },
                ChannelWeight::Constant { gain: 1e-3 },
                ChannelWeight::Constant { gain: 1e-1 },
            ],
        }
    }
}

/// W3, W4 discretized, with their horizon matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyWeights {
    pub w3: StateSpace,
    pub w4: StateSpace,
    pub hw3: HorizonWeight,
    pub hw4: HorizonWeight,
}

impl UncertaintyDesign {
    /// Discretize for n joints at dt and build the horizon-i matrices.
    pub fn build(&self, n: usize, dt: f64, horizon: usize) -> Result<UncertaintyWeights, WeightError> {
        let w3 = torque_weight(n, self.w3, dt)?;
        let w4 = error_weight(n, self.w4[0], self.w4[1], self.w4[2], dt)?;
        let hw3 = HorizonWeight::new(&w3, horizon);
        let hw4 = HorizonWeight::new(&w4, horizon);
        Ok(UncertaintyWeights { w3, w4, hw3, hw4 })
    }
}

/// The torque weight W2 (n x n), the same channel weight on every joint.
pub fn torque_weight(n: usize, channel: ChannelWeight, dt: f64) -> Result<StateSpace, WeightError> {
    diagonal_weight(&vec![channel; n], dt)
}

/// A weight's horizon matrices: H (3.33), Gamma (3.35), Q = H^T H, and H^T Gamma (used by the laws).
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonWeight {
    /// Horizon i.
    pub horizon: usize,
    /// Markov Toeplitz H (3.33)/(3.34), (ny i) x (nu i).
    pub h: Mat<f64>,
    /// Extended observability Gamma (3.35)/(3.36), (ny i) x nx.
    pub gamma: Mat<f64>,
    /// Q = H^T H (below (3.34)), (nu i) x (nu i).
    pub q: Mat<f64>,
    /// H^T Gamma, (nu i) x nx.
    pub h_t_gamma: Mat<f64>,
}

impl HorizonWeight {
    /// H, Gamma, Q and H^T Gamma of `w` over horizon i, so that z over the horizon = H u + Gamma x_k.
    pub fn new(w: &StateSpace, horizon: usize) -> Self {
        let h = w.markov_toeplitz(horizon);
        let gamma = w.observability(horizon);
        let q = h.transpose() * &h;
        let h_t_gamma = h.transpose() * &gamma;
        Self { horizon, h, gamma, q, h_t_gamma }
    }
}

/// The default W1 on the position rows, [gain, zero (rad/s), pole (rad/s)] of gain (s + zero)/(s + pole).
pub const DEFAULT_W1_POSITION: [f64; 3] = [1e4, 4.0 * std::f64::consts::PI, 0.5];

/// The user's s-domain design of W1 (per block of rows) and W2; the defaults are the prototype's dt = 10 ms design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WeightDesign {
    /// W1 on the position rows (default 1e4 (s + 4 pi)/(s + 0.5)).
    pub w1_position: ChannelWeight,
    /// W1 on the velocity rows (default 300).
    pub w1_velocity: ChannelWeight,
    /// W1 on the acceleration rows (default 1).
    pub w1_acceleration: ChannelWeight,
    /// W2 on every joint torque (default (s + 2 pi)/(s + 40 pi)).
    pub w2: ChannelWeight,
}

impl Default for WeightDesign {
    fn default() -> Self {
        use std::f64::consts::PI;
        Self {
            w1_position: ChannelWeight::FirstOrder {
                gain: DEFAULT_W1_POSITION[0],
                zero: Some(DEFAULT_W1_POSITION[1]),
                pole: DEFAULT_W1_POSITION[2],
            },
            w1_velocity: ChannelWeight::Constant { gain: 300.0 },
            w1_acceleration: ChannelWeight::Constant { gain: 1.0 },
            w2: ChannelWeight::FirstOrder { gain: 1.0, zero: Some(2.0 * PI), pole: 40.0 * PI },
        }
    }
}

/// W1, W2 discretized at dt with their horizon matrices (H1, Gamma1, Q1, H2, Gamma2, Q2).
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Error weight W1 (3n x 3n).
    pub w1: StateSpace,
    /// Torque weight W2 (n x n).
    pub w2: StateSpace,
    /// H1, Gamma1, Q1 over the horizon.
    pub hw1: HorizonWeight,
    /// H2, Gamma2, Q2 over the horizon.
    pub hw2: HorizonWeight,
}

impl WeightDesign {
    /// Discretize the design for n joints at sample time dt and build the horizon-i matrices.
    pub fn build(&self, n: usize, dt: f64, horizon: usize) -> Result<Weights, WeightError> {
        let w1 = error_weight(n, self.w1_position, self.w1_velocity, self.w1_acceleration, dt)?;
        let w2 = torque_weight(n, self.w2, dt)?;
        let hw1 = HorizonWeight::new(&w1, horizon);
        let hw2 = HorizonWeight::new(&w2, horizon);
        Ok(Weights { w1, w2, hw1, hw2 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// (b0 z + b1)/(z - p) of a first-order discrete SISO system: b0 = D, b1 = CB - D A, p = A.
    fn tf1(s: &StateSpace) -> (f64, f64, f64) {
        let (a, b, c, d) = (s.a[(0, 0)], s.b[(0, 0)], s.c[(0, 0)], s.d[(0, 0)]);
        (d, c * b - d * a, a)
    }

    #[test]
    fn tustin_matches_the_prototype_numbers() {
        // The prototype prints 7 significant digits; the closed form of Tustin for g (s + z)/(s + p)
        // is g [(2/T + z) z' - (2/T - z)] / [(2/T + p) z' - (2/T - p)], checked to rounding.
        let dt = 0.01;
        let w1 = ChannelWeight::FirstOrder { gain: 1e4, zero: Some(4.0 * PI), pole: 0.5 }.tustin(dt).unwrap();
        let (b0, b1, p) = tf1(&w1);
        assert!((b0 - 10601.81).abs() < 0.005, "{b0}");
        assert!((b1 + 9348.31).abs() < 0.005, "{b1}");
        assert!((p - 0.995012).abs() < 5e-7, "{p}");
        let k = 2.0 / dt;
        assert!((b0 - 1e4 * (k + 4.0 * PI) / (k + 0.5)).abs() < 1e-10 * b0);
        assert!((b1 + 1e4 * (k - 4.0 * PI) / (k + 0.5)).abs() < 1e-10 * b0);
        assert!((p - (k - 0.5) / (k + 0.5)).abs() < 1e-15);

        let w2 = ChannelWeight::FirstOrder { gain: 1.0, zero: Some(2.0 * PI), pole: 40.0 * PI }.tustin(dt).unwrap();
        let (b0, b1, p) = tf1(&w2);
        assert!((b0 - 0.633424).abs() < 5e-7, "{b0}");
        assert!((b1 + 0.594837).abs() < 5e-7, "{b1}");
        assert!((p - 0.228261).abs() < 5e-7, "{p}");
    }

    #[test]
    fn tustin_is_the_frequency_warped_continuous_weight() {
        // Tustin maps exactly: W_d(e^{j w T}) = W_c(j (2/T) tan(w T / 2)), to rounding.
        let dt = 0.01;
        let chans = [
            ChannelWeight::FirstOrder { gain: 1e4, zero: Some(4.0 * PI), pole: 0.5 },
            ChannelWeight::FirstOrder { gain: 3.0, zero: None, pole: 7.0 },
            ChannelWeight::FirstOrder { gain: 2.0, zero: Some(1.0), pole: 0.0 },
            ChannelWeight::MixedSensitivity { m: 2.0, w_b: 10.0, a: 1e-3 },
            ChannelWeight::Constant { gain: 300.0 },
        ];
        for ch in chans {
            let sys = ch.tustin(dt).unwrap();
            for &w in &[0.01, 0.3, 1.0, 10.0, 100.0, 300.0] {
                let (re, im) = sys.frequency_response(w);
                let wc = 2.0 / dt * (w * dt / 2.0).tan();
                let (cr, ci) = ch.frequency_response_s(wc);
                let scale = cr.hypot(ci);
                assert!(
                    (re[(0, 0)] - cr).abs() < 1e-9 * scale && (im[(0, 0)] - ci).abs() < 1e-9 * scale,
                    "{ch:?} at {w}: ({}, {}) vs ({cr}, {ci})",
                    re[(0, 0)],
                    im[(0, 0)]
                );
            }
        }
    }

    #[test]
    fn mixed_sensitivity_is_the_first_order_it_stands_for() {
        let (m, w_b, a) = (1.5, 8.0, 0.01);
        let ms = ChannelWeight::MixedSensitivity { m, w_b, a };
        for &w in &[0.0, 0.5, 8.0, 1e3] {
            // direct evaluation of (j w / M + w_B)/(j w + w_B A)
            let (nr, ni, dr, di) = (w_b, w / m, w_b * a, w);
            let den = dr * dr + di * di;
            let (er, ei) = ((nr * dr + ni * di) / den, (ni * dr - nr * di) / den);
            let (r, i) = ms.frequency_response_s(w);
            assert!((r - er).abs() < 1e-12 * er.hypot(ei) && (i - ei).abs() < 1e-12 * er.hypot(ei));
        }
        // high-frequency gain 1/M, low-frequency gain 1/A
        assert!((ms.frequency_response_s(1e12).0 - 1.0 / m).abs() < 1e-9);
        assert!((ms.frequency_response_s(0.0).0 - 1.0 / a).abs() < 1e-9);
    }

    #[test]
    fn invalid_parameters_are_refused() {
        assert!(ChannelWeight::FirstOrder { gain: 1.0, zero: Some(-1.0), pole: 1.0 }.tustin(0.01).is_err());
        assert!(ChannelWeight::FirstOrder { gain: 1.0, zero: None, pole: -1.0 }.tustin(0.01).is_err());
        assert!(ChannelWeight::FirstOrder { gain: f64::NAN, zero: None, pole: 1.0 }.tustin(0.01).is_err());
        assert!(ChannelWeight::MixedSensitivity { m: 0.0, w_b: 1.0, a: 0.1 }.tustin(0.01).is_err());
        assert!(ChannelWeight::Constant { gain: 1.0 }.tustin(0.0).is_err());
        assert!(ChannelWeight::Constant { gain: 1.0 }.tustin(f64::INFINITY).is_err());
    }

    #[test]
    fn assembled_weights_are_block_diagonal_in_the_documented_order() {
        let d = WeightDesign::default();
        let w = d.build(2, 0.01, 10).unwrap();
        assert_eq!((w.w1.inputs(), w.w1.outputs(), w.w1.states()), (6, 6, 2));
        assert_eq!((w.w2.inputs(), w.w2.outputs(), w.w2.states()), (2, 2, 2));
        assert_eq!((w.hw1.h.nrows(), w.hw1.h.ncols(), w.hw1.gamma.ncols()), (60, 60, 2));
        assert_eq!((w.hw2.h.nrows(), w.hw2.gamma.nrows(), w.hw2.gamma.ncols()), (20, 20, 2));
        let pos = d.w1_position.tustin(0.01).unwrap();
        let (mags, _) = w.w1.bode(&[1.0]);
        let (pm, _) = pos.bode(&[1.0]);
        for r in 0..6 {
            for c in 0..6 {
                let want = match (r == c, r) {
                    (false, _) => 0.0,
                    (true, 0 | 1) => pm[0][(0, 0)],
                    (true, 2 | 3) => 300.0,
                    _ => 1.0,
                };
                assert!((mags[0][(r, c)] - want).abs() < 1e-9 * want.max(1.0), "({r},{c})");
            }
        }
    }

    #[test]
    fn bode_gives_the_dc_and_nyquist_gains() {
        // DC (z = 1): g z0 / p; Nyquist (z = -1, w = pi/T): the continuous gain at s -> infinity = g
        // (Tustin maps w = pi/T to infinity). W1 position: 1e4 * 4 pi / 0.5 = 251327.4.
        let ch = ChannelWeight::FirstOrder { gain: 1e4, zero: Some(4.0 * PI), pole: 0.5 };
        let sys = ch.tustin(0.01).unwrap();
        let (m, p) = sys.bode(&[0.0, PI / 0.01]);
        assert!((m[0][(0, 0)] - 1e4 * 4.0 * PI / 0.5).abs() < 1e-8 * m[0][(0, 0)]);
        assert!(p[0][(0, 0)].abs() < 1e-12);
        assert!((m[1][(0, 0)] - 1e4).abs() < 1e-6);
        // W2 is a lead: phase positive between its zero (2 pi) and pole (40 pi); max near sqrt(2pi 40pi)
        let w2 = ChannelWeight::FirstOrder { gain: 1.0, zero: Some(2.0 * PI), pole: 40.0 * PI }.tustin(0.01).unwrap();
        let (_, ph) = w2.bode(&[(2.0 * PI * 40.0 * PI).sqrt()]);
        assert!(ph[0][(0, 0)] > 0.5 && ph[0][(0, 0)] < PI / 2.0);
    }

    /// A dense (non-diagonal) stable 3-state, 2-input, 2-output system to exercise general A.
    fn dense_system() -> StateSpace {
        let a = Mat::from_fn(3, 3, |r, c| [[0.5, 0.2, -0.1], [0.1, 0.3, 0.25], [-0.2, 0.05, 0.6]][r][c]);
        let b = Mat::from_fn(3, 2, |r, c| [[1.0, 0.0], [0.5, -1.0], [0.0, 2.0]][r][c]);
        let c = Mat::from_fn(2, 3, |r, c| [[1.0, -0.5, 0.3], [0.0, 2.0, 1.0]][r][c]);
        let d = Mat::from_fn(2, 2, |r, c| [[0.7, 0.1], [0.0, 1.3]][r][c]);
        StateSpace::new(a, b, c, d, 0.01).unwrap()
    }

    #[test]
    fn h_and_gamma_reproduce_simulation_over_the_horizon() {
        // z over the horizon = H u + Gamma x0: the same sums in another order, so agreement to
        // rounding relative to the largest term (|z| up to ~3e5 for W1's position gain).
        let i = 10;
        let design = WeightDesign::default();
        let systems = [design.build(2, 0.01, i).unwrap().w1, design.build(2, 0.01, i).unwrap().w2, dense_system()];
        for sys in systems {
            let (nu, ny, nx) = (sys.inputs(), sys.outputs(), sys.states());
            let hw = HorizonWeight::new(&sys, i);
            let x0: Vec<f64> = (0..nx).map(|k| 0.3 * k as f64 - 0.2).collect();
            let u: Vec<f64> = (0..nu * i).map(|k| ((k * 37 % 17) as f64 - 8.0) / 8.0).collect();
            let mut st = sys.zero_state();
            st.x.copy_from_slice(&x0);
            let mut z = vec![0.0; ny * i];
            for k in 0..i {
                let (zk, uk) = (&mut z[k * ny..(k + 1) * ny], &u[k * nu..(k + 1) * nu]);
                sys.step(&mut st, uk, zk);
            }
            let pred =
                &hw.h * MatRef::from_column_major_slice(&u, nu * i, 1) + &hw.gamma * MatRef::from_column_major_slice(&x0, nx, 1);
            let scale = z.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for r in 0..ny * i {
                assert!((pred[(r, 0)] - z[r]).abs() < 1e-12 * scale, "row {r}: {} vs {}", pred[(r, 0)], z[r]);
            }
            // Q = H^T H, symmetric; H lower block-triangular with D on the diagonal
            assert!((&hw.q - hw.q.transpose()).norm_max() == 0.0);
            assert!((&hw.h_t_gamma - hw.h.transpose() * &hw.gamma).norm_max() <= 1e-12 * hw.h_t_gamma.norm_max());
            assert_eq!(hw.h.submatrix((i - 1) * ny, (i - 1) * nu, ny, nu), sys.d.as_ref());
            assert_eq!(hw.h.submatrix(0, nu, ny, nu).norm_max(), 0.0);
        }
    }

    #[test]
    fn step_is_the_state_update_of_3_32() {
        let sys = dense_system();
        let mut st = sys.zero_state();
        st.x.copy_from_slice(&[1.0, -1.0, 0.5]);
        let u = [0.3, -0.7];
        let mut z = [0.0; 2];
        let x0 = MatRef::from_column_major_slice(&[1.0, -1.0, 0.5], 3, 1).to_owned();
        let um = MatRef::from_column_major_slice(&u, 2, 1).to_owned();
        sys.step(&mut st, &u, &mut z);
        let zx = &sys.c * &x0 + &sys.d * &um;
        let xx = &sys.a * &x0 + &sys.b * &um;
        for r in 0..2 {
            assert!((z[r] - zx[(r, 0)]).abs() < 1e-15);
        }
        for r in 0..3 {
            assert!((st.x[r] - xx[(r, 0)]).abs() < 1e-15);
        }
    }

    #[test]
    fn general_tustin_agrees_with_the_channel_form_on_a_block_diagonal_system() {
        // discretizing the assembled continuous system equals assembling the discretized channels
        let chs = [
            ChannelWeight::FirstOrder { gain: 2.0, zero: Some(3.0), pole: 0.5 },
            ChannelWeight::MixedSensitivity { m: 2.0, w_b: 5.0, a: 0.1 },
        ];
        let dt = 0.002;
        let c: Vec<ContinuousStateSpace> = chs.iter().map(|c| c.continuous().unwrap()).collect();
        let cont = ContinuousStateSpace::new(
            block_diag_mats(&[&c[0].a, &c[1].a]),
            block_diag_mats(&[&c[0].b, &c[1].b]),
            block_diag_mats(&[&c[0].c, &c[1].c]),
            block_diag_mats(&[&c[0].d, &c[1].d]),
        )
        .unwrap();
        let a = cont.tustin(dt).unwrap();
        let b = diagonal_weight(&chs, dt).unwrap();
        for (x, y) in [(&a.a, &b.a), (&a.b, &b.b), (&a.c, &b.c), (&a.d, &b.d)] {
            assert!((x - y).norm_max() <= 1e-13 * y.norm_max().max(1.0));
        }
    }
}
