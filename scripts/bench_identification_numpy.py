#!/usr/bin/env python3
"""numpy versions of the identification benchmarks (docs/results.md, "Identification"), printed next to the
criterion medians of `cargo bench --bench identification` with their ratio.

Same cases, same algorithms and tolerances as src/identification (not the same random numbers):

* from scratch, per solver, (n, i, j) in (2,10,100) (2,10,1000) (2,100,1000) (6,10,500) (6,20,1000),
  random data and (n = 2) 2R-arm excitation data:
  - pseudo_inverse: truncated SVD of the row-scaled G, (2.13);
  - qr_svd: R of the QR of A_s^T (LAPACK), truncated SVD of [R11 0; R21 R22], (2.16)-(2.19);
  - cholesky_svd: Gram A A^T (BLAS), Cholesky with vanishing pivots left out (a Python loop
    over columns, numpy has no semidefinite Cholesky), truncated SVD, (2.20)-(2.24);
  - rank_deficient_cholesky: Gram (BLAS), pivoted Cholesky (Python loop, numpy has none),
    Courrieu's formula (2.27) by np.linalg.solve.
* per sample at (2,10,1000) (arm and random) and (6,10,600) (random): rank-2 Gram update (2.32)
  plus a refresh, with the same pivoted Cholesky + Courrieu ("numpy same algorithm") and with the
  fastest numpy route to the same truncated pseudo-inverse, a symmetric eigendecomposition of the
  scaled Gram matrix ("numpy eigh").

Single BLAS thread (set before numpy is imported). Run alone on the machine: other load inflates
both columns. Usage:

    cargo bench --bench identification            # writes target/criterion/**/estimates.json
    python3 scripts/bench_identification_numpy.py [--criterion-dir DIR] [--quick]

DIR defaults to $CARGO_TARGET_DIR/criterion, else target/criterion next to this script's repo.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

EPS = np.finfo(float).eps
RTOL = 1e-7  # IdentificationConfig::new default
SCALE_FLOOR_REL_RMS = 1e-3

CASES = [(2, 10, 100), (2, 10, 1000), (2, 100, 1000), (6, 10, 500), (6, 20, 1000)]
PER_SAMPLE = [("arm", 2, 10, 1000), ("random", 2, 10, 1000), ("random", 6, 10, 600)]
METHODS = ["pseudo_inverse", "qr_svd", "cholesky_svd", "rank_deficient_cholesky"]
# Thesis Table 2.1 (MATLAB, 2009), seconds, n = 2.
THESIS = {
    (10, 100): {"qr_svd": 0.0055, "cholesky_svd": 0.0047, "rank_deficient_cholesky": 0.00090403},
    (10, 1000): {"qr_svd": 0.0143, "cholesky_svd": 0.0062, "rank_deficient_cholesky": 0.0024},
    (100, 1000): {"qr_svd": 1.2569, "cholesky_svd": 0.9353, "rank_deficient_cholesky": 0.1983},
}


# ------------------------------------------------------------------ data
def random_record(n, length, offset=1.0, seed=2024):
    rng = np.random.default_rng(seed)
    off = offset * rng.standard_normal(4 * n)
    tau = off[:n] + rng.standard_normal((length, n))
    y = off[n:] + rng.standard_normal((length, 3 * n))
    return tau, y


class Arm2R:
    """Uniform rods 1 kg, 1 m, I = m l^2 / 12, no gravity (src/identification/synthetic.rs)."""

    m1 = m2 = l1 = l2 = 1.0

    def qdd(self, q, qd, tau):
        lc1, lc2 = self.l1 / 2, self.l2 / 2
        i1, i2 = self.m1 * self.l1 ** 2 / 12, self.m2 * self.l2 ** 2 / 12
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        a = self.m1 * lc1 ** 2 + i1 + self.m2 * (self.l1 ** 2 + lc2 ** 2 + 2 * self.l1 * lc2 * c2) + i2
        b = self.m2 * (lc2 ** 2 + self.l1 * lc2 * c2) + i2
        d = self.m2 * lc2 ** 2 + i2
        h = self.m2 * self.l1 * lc2 * s2
        r0 = tau[0] + h * (2 * qd[0] * qd[1] + qd[1] ** 2)
        r1 = tau[1] - h * qd[0] ** 2
        det = a * d - b * b
        return np.array([(d * r0 - b * r1) / det, (a * r1 - b * r0) / det])

    def step(self, q, qd, tau, dt):
        def f(s):
            return np.concatenate([s[2:], self.qdd(s[:2], s[2:], tau)])

        s = np.concatenate([q, qd])
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return s[:2], s[2:]


def arm_record(length, seed=1, dt=1e-3, hold=50):
    """PRBS +-8 / +-3 N m, 50 ms hold, plus 30 (q0 - q) - 10 qdot; y_k at the end of tau_k's hold."""
    arm, rng = Arm2R(), np.random.default_rng(seed)
    q0 = np.array([0.7, 1.5])
    q, qd = q0.copy(), np.zeros(2)
    taus, ys = np.zeros((length, 2)), np.zeros((length, 6))
    level = np.zeros(2)
    for k in range(length):
        if k % hold == 0:
            level = np.array([8.0, 3.0]) * rng.choice([-1.0, 1.0], 2)
        tau = level + 30.0 * (q0 - q) - 10.0 * qd
        q, qd = arm.step(q, qd, tau, dt)
        taus[k] = tau
        ys[k] = np.concatenate([q, qd, arm.qdd(q, qd, tau)])
    return taus, ys


# ------------------------------------------------------------------ the four methods
def hankel(tau, y, i, j):
    """Tp, Yp, Tf, Yf of the window tau[0 : 2i+j-1] (eq 2.8-2.9), contiguous copies."""
    n = tau.shape[1]
    T = np.lib.stride_tricks.sliding_window_view(tau[: 2 * i + j - 1], 2 * i, axis=0)  # (j, n, 2i)
    Y = np.lib.stride_tricks.sliding_window_view(y[: 2 * i + j - 1], 2 * i, axis=0)
    T = T.transpose(0, 2, 1)
    Y = Y.transpose(0, 2, 1)
    Tp = np.ascontiguousarray(T[:, :i].reshape(j, i * n).T)
    Tf = np.ascontiguousarray(T[:, i:].reshape(j, i * n).T)
    Yp = np.ascontiguousarray(Y[:, :i].reshape(j, 3 * i * n).T)
    Yf = np.ascontiguousarray(Y[:, i:].reshape(j, 3 * i * n).T)
    return Tp, Yp, Tf, Yf


def scales(x):
    std = x.std(axis=0)
    rms = np.sqrt((x * x).mean(axis=0))
    s = np.maximum(std, SCALE_FLOOR_REL_RMS * rms)
    s[~(s > 0)] = 1.0
    return s


def row_multipliers(tau_w, y_w, i):
    st, sy = scales(tau_w), scales(y_w)
    return 1.0 / np.concatenate([np.tile(st, i), np.tile(sy, i), np.tile(st, i)])


def finish(theta_s, d):
    return theta_s * d[None, :]


def pseudo_inverse(tau, y, i, j, rtol=RTOL):
    Tp, Yp, Tf, Yf = hankel(tau, y, i, j)
    d = row_multipliers(tau[: 2 * i + j - 1], y[: 2 * i + j - 1], i)
    G = np.vstack([Tp, Yp, Tf]) * d[:, None]
    U, s, Vt = np.linalg.svd(G, full_matrices=False)
    r = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    return finish((Yf @ Vt[:r].T / s[:r]) @ U[:, :r].T, d), r


def qr_svd(tau, y, i, j, rtol=RTOL):
    Tp, Yp, Tf, Yf = hankel(tau, y, i, j)
    d = row_multipliers(tau[: 2 * i + j - 1], y[: 2 * i + j - 1], i)
    m = d.size
    A = np.vstack([np.vstack([Tp, Yp, Tf]) * d[:, None], Yf])
    R = np.linalg.qr(A.T, mode="r")
    kk = min(R.shape[0], m)
    Rg, Ry = np.triu(R[:kk, :m]), R[:kk, m:]
    U, s, Vt = np.linalg.svd(Rg, full_matrices=False)
    r = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    return finish((Ry.T @ U[:, :r] / s[:r]) @ Vt[:r], d), r


def gram_and_scales(tau, y, i, j):
    Tp, Yp, Tf, Yf = hankel(tau, y, i, j)
    A = np.vstack([Tp, Yp, Tf, Yf])
    d = row_multipliers(tau[: 2 * i + j - 1], y[: 2 * i + j - 1], i)
    return A @ A.T, d


def gram_pivot_tolerance(rtol, m):
    return max(rtol * rtol, m * EPS)


def cholesky_svd_from_gram(gram, d, rtol=RTOL):
    m = d.size
    dd = np.concatenate([d, np.ones(gram.shape[0] - m)])
    ca = gram[:, :m] * dd[:, None] * d[None, :]
    dmax = max(np.max(np.diag(ca[:m])), 0.0)
    thr = gram_pivot_tolerance(rtol, m) * dmax
    L = np.zeros_like(ca)
    for k in range(m):
        col = ca[k:, k] - L[k:, :k] @ L[k, :k]
        if not col[0] > thr:
            continue
        L[k:, k] = col / np.sqrt(col[0])
    U, s, Vt = np.linalg.svd(L[:m], full_matrices=False)
    tol = np.sqrt(gram_pivot_tolerance(rtol, m))
    r = int(np.sum(s > tol * s[0])) if s[0] > 0 else 0
    return finish((L[m:] @ Vt[:r].T / s[:r]) @ U[:, :r].T, d), r


def pivoted_cholesky(M, rel_tol):
    """P^T M P = C C^T, C (m x r); left-looking with the Schur diagonal kept in a vector."""
    m = M.shape[0]
    perm = np.arange(m)
    C = np.zeros((m, m))
    dg = np.maximum(np.diag(M).copy(), 0.0)
    thr = rel_tol * dg.max() if m else 0.0
    r = 0
    for k in range(m):
        p = k + int(np.argmax(dg[k:]))
        if not dg[p] > thr:
            break
        if p != k:
            perm[[k, p]] = perm[[p, k]]
            dg[[k, p]] = dg[[p, k]]
            C[[k, p], :k] = C[[p, k], :k]
        col = M[perm[k:], perm[k]] - C[k:, :k] @ C[k, :k]
        col /= np.sqrt(dg[k])
        C[k:, k] = col
        dg[k + 1:] -= col[1:] ** 2
        r = k + 1
    return C[:, :r], perm, r


def rank_deficient_cholesky_from_gram(gram, d, rtol=RTOL):
    m = d.size
    gs = gram[:m, :m] * d[:, None] * d[None, :]
    xt = gram[m:, :m] * d[None, :]  # (Yf G_s^T), p x m
    C, perm, r = pivoted_cholesky(gs, gram_pivot_tolerance(rtol, m))
    X = xt[:, perm].T  # P^T G_s Yf^T
    if r == 0:
        return np.zeros_like(xt), 0
    N = C.T @ C  # L L^T
    V = np.linalg.solve(N, np.linalg.solve(N, C.T @ X))
    theta_p = (C @ V).T
    theta = np.empty_like(theta_p)
    theta[:, perm] = theta_p
    return finish(theta, d), r


def eigh_from_gram(gram, d, rtol=RTOL):
    """The same truncated (G_s G_s^T)^+ by LAPACK's symmetric eigendecomposition."""
    m = d.size
    gs = gram[:m, :m] * d[:, None] * d[None, :]
    xt = gram[m:, :m] * d[None, :]
    w, V = np.linalg.eigh(gs)
    keep = w > gram_pivot_tolerance(rtol, m) * w[-1]
    Vk = V[:, keep]
    return finish(((xt @ Vk) / w[keep]) @ Vk.T, d), int(keep.sum())


def cholesky_svd(tau, y, i, j):
    g, d = gram_and_scales(tau, y, i, j)
    return cholesky_svd_from_gram(g, d)


def rank_deficient_cholesky(tau, y, i, j):
    g, d = gram_and_scales(tau, y, i, j)
    return rank_deficient_cholesky_from_gram(g, d)


FROM_SCRATCH = {
    "pseudo_inverse": pseudo_inverse,
    "qr_svd": qr_svd,
    "cholesky_svd": cholesky_svd,
    "rank_deficient_cholesky": rank_deficient_cholesky,
}


# ------------------------------------------------------------------ per sample
class NumpyWindow:
    """Ring buffer + Gram kept by the rank-2 update (2.32), as in src/identification/window.rs."""

    def __init__(self, tau, y, i, j):
        self.i, self.j, self.n = i, j, tau.shape[1]
        self.cap = 2 * i + j - 1
        self.tau, self.y = tau[: self.cap].copy(), y[: self.cap].copy()
        self.gram, _ = gram_and_scales(self.tau, self.y, i, j)

    def column(self, c):
        i = self.i
        t = self.tau[c: c + 2 * i].reshape(-1)
        yy = self.y[c: c + 2 * i].reshape(-1)
        ni = i * self.n
        return np.concatenate([t[:ni], yy[: 3 * ni], t[ni:], yy[3 * ni:]])

    def push(self, tau_k, y_k):
        old = self.column(0)
        self.tau = np.roll(self.tau, -1, axis=0)  # the thesis' circshift
        self.y = np.roll(self.y, -1, axis=0)
        self.tau[-1], self.y[-1] = tau_k, y_k
        new = self.column(self.j - 1)
        ab = np.stack([new, old], axis=1)
        self.gram += ab @ (ab * np.array([1.0, -1.0])).T

    def refresh(self, solver):
        d = row_multipliers(self.tau, self.y, self.i)
        return solver(self.gram, d)


# ------------------------------------------------------------------ timing
def median_time(f, min_reps, budget_s):
    ts = []
    t_start = time.perf_counter()
    while len(ts) < min_reps or (time.perf_counter() - t_start < budget_s and len(ts) < 1000):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def criterion_median(cdir, group, function):
    safe = lambda s: "".join("_" if c in '?"/\\*<>:|^' else c for c in s)  # noqa: E731
    path = Path(cdir) / safe(group) / safe(function) / "new" / "estimates.json"
    try:
        est = json.loads(path.read_text())
        return est["median"]["point_estimate"] * 1e-9
    except (OSError, KeyError, ValueError):
        return None


def fmt(t):
    if t is None:
        return "-"
    if t >= 1.0:
        return f"{t:.3f} s"
    if t >= 1e-3:
        return f"{t * 1e3:.3f} ms"
    return f"{t * 1e6:.1f} us"


def data_for(kind, n, length, skip):
    if kind == "arm":
        tau, y = arm_record(skip + length)
        return tau[skip:], y[skip:]
    return random_record(n, length)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    default_dir = Path(os.environ.get("CARGO_TARGET_DIR", Path(__file__).resolve().parent.parent / "target")) / "criterion"
    ap.add_argument("--criterion-dir", default=str(default_dir))
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    budget = 0.3 if args.quick else 1.0

    print(f"numpy {np.__version__}, OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; "
          f"criterion medians from {args.criterion_dir}\n")
    print("### Predictor from scratch (median per call)\n")
    print("| data | n | i | j | method | rank | Rust (faer) | numpy | numpy / Rust | thesis Table 2.1 (MATLAB 2009) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, i, j in CASES:
        for kind in (["random", "arm"] if n == 2 else ["random"]):
            tau, y = data_for(kind, n, 2 * i + j - 1, 1000)
            for method in METHODS:
                f = FROM_SCRATCH[method]
                _, rank = f(tau, y, i, j)
                big = 8 * i * n >= 480
                t_np = median_time(lambda: f(tau, y, i, j), 3 if big else 5, budget)
                t_rs = criterion_median(args.criterion_dir, f"from_scratch/{kind}_n{n}_i{i}_j{j}", method)
                ratio = f"{t_np / t_rs:.1f}" if t_rs else "-"
                thesis = THESIS.get((i, j), {}).get(method) if n == 2 else None
                print(f"| {kind} | {n} | {i} | {j} | {method} | {rank}/{5 * i * n} | {fmt(t_rs)} | {fmt(t_np)} | "
                      f"{ratio} | {fmt(thesis) if thesis else '-'} |", flush=True)

    print("\n### Per sample: window update (2.32) + predictor refresh, default method (median per sample)\n")
    print("| data | n | i | j | rank | Rust (faer) | numpy same algorithm | numpy eigh | best numpy / Rust |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kind, n, i, j in PER_SAMPLE:
        cap = 2 * i + j - 1
        steps = 400 if n == 2 else 60
        tau, y = data_for(kind, n, cap + steps + 10, 1000)
        results = {}
        for name, solver in [("same", rank_deficient_cholesky_from_gram), ("eigh", eigh_from_gram)]:
            win = NumpyWindow(tau, y, i, j)
            k = [cap]
            ranks = []

            def step():
                win.push(tau[k[0]], y[k[0]])
                k[0] += 1
                ranks.append(win.refresh(solver)[1])

            ts = []
            for _ in range(steps):
                t0 = time.perf_counter()
                step()
                ts.append(time.perf_counter() - t0)
            results[name] = (float(np.median(ts)), ranks[-1])
        t_rs = criterion_median(args.criterion_dir, "per_sample", f"{kind}_n{n}_i{i}_j{j}")
        best = min(results["same"][0], results["eigh"][0])
        ratio = f"{best / t_rs:.1f}" if t_rs else "-"
        print(f"| {kind} | {n} | {i} | {j} | {results['same'][1]}/{5 * i * n} | {fmt(t_rs)} | "
              f"{fmt(results['same'][0])} | {fmt(results['eigh'][0])} | {ratio} |", flush=True)


if __name__ == "__main__":
    main()
