//! Shared by the Rust integration tests: a counting allocator (every test binary that includes
//! this module counts its heap allocations per thread) and the rigid-body dynamics of a planar
//! chain, the plant of the tests on redundant arms.
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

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

/// A planar chain of uniform rods in the horizontal plane (no gravity), joint viscous friction.
pub struct ChainDynamics {
    pub length: Vec<f64>,
    pub mass: Vec<f64>,
    pub friction: f64,
}

impl ChainDynamics {
    /// qddot = M(q)^-1 (tau - C(q, qdot) qdot - b qdot), Kane's form: the generalized inertia
    /// forces are sum_k m_k Jv_k^T a_k + I_k Jw_k^T alpha_k with a_k = Jv_k qddot + (Jv_k
    /// qdot)' at qddot = 0 (the centripetal part) and Jw_k constant in the plane.
    pub fn qdd(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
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
    pub fn step(&self, y: &[f64], tau: &[f64], dt: f64) -> Vec<f64> {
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
