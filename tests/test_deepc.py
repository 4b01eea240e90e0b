"""DeePC, the data-driven peer of scripts/baselines.py (docs/deepc.md), on the controller FMU's data.

The controller FMU excites the plant FMU at 10 ms for its default excitation_time (the PRBS for
8 s, then settling); DeePC's Hankel data are the window of the FMU's last accepted predictor
refresh in the PRBS.
1. That window is the FMU's own: equal, bit for bit, to the window the FMU dumps at that refresh
   (logIdentification), and the FMU's predictor at the switch is that refresh's. From the saved
   state the FMU tracks bit for bit as scripts/cosim.py's loop has it.
2. (a) OSQP's solution of one DeePC QP whose input bounds are inactive equals the solution of
   its KKT system in numpy, to the bound OSQP's termination residuals imply (below).
   (b) With tau_max lowered so that the bounds are active, the solution respects them to
   OSQP's primal tolerance, and reaches them. (a) and (b) use moderate weights: with the tuned
   ones the KKT matrix is numerically singular (checked, and printed).
3. (c) 4 s of closed-loop tracking of the 0.1 m circle after the switch, with the tuned
   parameters, within a regression bound of the measured figure.

Run with `-s` to see the measured figures.
"""
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from baselines import DEEPC_TUNED, CoSimSession, deepc_metrics, deepc_reference  # noqa: E402
from cosim import cosimulate  # noqa: E402
from test_identification import parse_dump  # noqa: E402  (the FMU's window dump, parsed once)

DT = 0.01
TRACK = 4.0      # s of closed-loop tracking in (c)
EPS = 1e-9       # OSQP's eps_abs = eps_rel in (a) and (b)


@pytest.fixture(scope="module")
def session():
    dump = {}

    def log_last_refresh(k, controller, _plant):
        # the last sample whose commit may refresh in the PRBS (t_k < excitation_time - settle_time)
        if k == dump.setdefault("k", int(np.ceil(8.0 / DT - 1e-9)) - 1):
            controller.fmu.setDebugLogging(True, ["logIdentification"])
        elif k == dump["k"] + 1:
            controller.fmu.setDebugLogging(False, ["logIdentification"])

    s = CoSimSession(DT)
    try:
        s.ref = deepc_reference("circle", s.t_switch)
        s.excite(s.ref, before_step=log_last_refresh)
        parts = {}
        for _, category, m in s.controller.messages:
            h = re.match(r"dump (\d+) part (\d+) of (\d+): ", m) if category == "logIdentification" else None
            if h:
                parts.setdefault(int(h.group(1)), {})[int(h.group(2))] = m[h.end():]
        s.dumps = ["".join(ps[p] for p in sorted(ps)) for _, ps in sorted(parts.items())]
        yield s
    finally:
        s.close()


def test_the_hankel_data_are_the_fmus_window(session):
    s = session
    assert (s.t_switch, s.settle_time, s.window, s.horizon) == (11.0, 3.0, 200, 10)   # the FMU's defaults
    assert len(s.dumps) == 1, "one accepted refresh logged at the PRBS's last sample"
    k, rank, i, j, tau_w, y_w = parse_dump(s.dumps[0])
    assert (k, i, j) == (s.k_window + 1, s.horizon, s.window)
    np.testing.assert_array_equal(tau_w, s.u_data)
    np.testing.assert_array_equal(y_w, s.y_data)
    assert s.window_is_fmus   # and the FMU's predictor at the switch is that refresh's (predictor_age)


def test_the_session_is_cosims_loop(session):
    """From the saved state the FMU tracks exactly as scripts/cosim.py's loop runs it from t = 0."""
    s = session
    mine = s.track("mfosc", s.ref, s.t_switch + 1.0)
    ref = cosimulate(s.t_switch + 1.0, DT, reference=s.ref)
    for key in ("t", "y", "x_ee", "r", "tau"):
        np.testing.assert_array_equal(mine[key], ref[key])


def hankel(w, depth):
    """Block Hankel matrix by its definition H[r d + i, c] = w[r + c, i] (independent of baselines.block_hankel)."""
    t, d = w.shape
    cols = t - depth + 1
    return np.array([[w[r + c, i] for c in range(cols)] for r in range(depth) for i in range(d)])


def qp_instance(s, weights=None, tau_max=None, t_ref=None):
    """A DeePC at the switch (past = the excitation's last t_ini samples, the current y the switch's),
    the QP for the reference at t_ref (default: the switch), and OSQP's result (eps_abs = eps_rel = EPS)."""
    extra = {**(weights or {}), **({} if tau_max is None else {"tau_max": tau_max})}
    d = s.deepc(settings={"eps_abs": EPS, "eps_rel": EPS, "max_iter": 200000}, **extra)
    k0 = s.k_switch
    tau, y = np.asarray(s.rec["tau"]), np.asarray(s.rec["y"])
    s.plant.fmu.setFMUState(s.states[1])
    y_now = np.asarray(s.pair.plant_outputs()[0])
    d.start(tau[k0 - d.t_ini:k0], y[k0 - d.t_ini:k0])
    u_ini, y_ini = d.taus, np.vstack([d.ys[1:], y_now[:d.p]])
    y_ref = d.joint_reference(np.asarray(s.ref(t_ref if t_ref is not None else s.t_switch), float))
    u, res = d.solve(u_ini, y_ini, y_ref)
    return d, (u_ini, y_ini, y_ref), u, res


def kkt(d, u_ini, y_ini, y_ref):
    """The QP with its input bounds dropped, in numpy: the KKT system of
    min |y - y_ref|^2_Q + |u|^2_R + lambda_g |g|^2 + lambda_y |sigma|^2 over x = [g; u; y; sigma]
    s.t. Up g = u_ini, Yp g - sigma = y_ini, Uf g = u, Yf g = y, 1^T g = 1 (data centred on their means).
    Returns K, its right-hand side and the solution x."""
    w = d.weights
    m, p, ti, n = d.m, d.p, d.t_ini, d.horizon
    uc, yc = d.uc, d.yc
    s_u = hankel(d.u_data - uc, ti + n)
    s_y = hankel(d.y_data - yc, ti + n)
    j = s_u.shape[1]
    up, uf, yp, yf = s_u[:m * ti], s_u[m * ti:], s_y[:p * ti], s_y[p * ti:]
    qd = np.tile([w["q_weight"]] * 2 + [w["qd_weight"]] * (p - 2), n)
    nx = j + m * n + p * n + p * ti
    hess = 2.0 * np.diag(np.concatenate([np.full(j, w["lambda_g"]), np.full(m * n, w["r_weight"]), qd,
                                         np.full(p * ti, w["lambda_y"])]))
    lin = np.zeros(nx)
    lin[j + m * n:j + m * n + p * n] = -2.0 * qd * (y_ref - yc).ravel()
    z = np.zeros
    a = np.vstack([np.hstack([up, z((m * ti, m * n + p * n + p * ti))]),
                   np.hstack([yp, z((p * ti, m * n + p * n)), -np.eye(p * ti)]),
                   np.hstack([uf, -np.eye(m * n), z((m * n, p * n + p * ti))]),
                   np.hstack([yf, z((p * n, m * n)), -np.eye(p * n), z((p * n, p * ti))]),
                   np.hstack([np.ones((1, j)), z((1, nx - j))])])
    b = np.concatenate([(u_ini - uc).ravel(), (y_ini - yc).ravel(), z(m * n + p * n), [1.0]])
    k = np.block([[hess, a.T], [a, z((len(b), len(b)))]])
    rhs = np.concatenate([-lin, b])
    return k, rhs, np.linalg.solve(k, rhs)


# (a) and (b) use moderate weights: the bound below needs K^-1 in double precision, and with the
# tuned weights (Q 1e9, lambda_y 1e11) cond(K) is ~4e22 (docs/deepc.md); here it is ~4e8.
CHECK_WEIGHTS = dict(q_weight=1e4, qd_weight=0.0, r_weight=1.0, lambda_g=1.0, lambda_y=1e4)
T_REF = 1.0      # s after the switch: the reference the arm, still at rest, is asked to follow


def tolerances(d, res):
    """OSQP's termination tolerances (unscaled; scaled_termination is off) at its solution:
    eps_p = eps_abs + eps_rel max(|A x|, |z|), eps_d = eps_abs + eps_rel max(|P x|, |A^T y|, |q|)."""
    x, y = res.x, res.y
    ax = d.A @ x
    z = np.clip(ax, d.lo, d.hi)
    px = d.P @ x       # P is diagonal
    eps_p = EPS + EPS * max(np.abs(ax).max(), np.abs(z).max())
    eps_d = EPS + EPS * max(np.abs(px).max(), np.abs(d.A.T @ y).max(), np.abs(d.qv).max())
    return eps_p, eps_d


def test_a_osqp_equals_the_kkt_solve_with_inactive_bounds(session):
    """With every input bound inactive, OSQP's x, y satisfy the bounds-free KKT system K [x; y_eq] =
    rhs up to rho = [dual residual; primal residual of the equality rows] (its bound rows'
    multipliers are exactly zero: ADMM's y update zeroes the multiplier of a constraint its
    projection leaves inactive). So x - x* = K^-1 rho, and the first N inputs u = S x obey
    |u - u*| <= |S K^-1|_inf (max(eps_p, eps_d) + |numpy's own residual|)."""
    s = session
    d, (u_ini, y_ini, y_ref), u, res = qp_instance(s, weights=CHECK_WEIGHTS, t_ref=s.t_switch + T_REF)
    assert res.info.status == "solved"
    nb = d.m * d.horizon
    assert np.all(res.y[d.ib:d.ib + nb] == 0.0) and np.abs(u).max() < 0.5 * d.tau_max   # bounds inactive
    k, rhs, x_np = kkt(d, u_ini, y_ini, y_ref)
    eps_p, eps_d = tolerances(d, res)
    assert res.info.prim_res <= eps_p and res.info.dual_res <= eps_d
    y_eq = np.concatenate([res.y[:d.ib], res.y[d.ib + nb:]])
    rho = np.abs(k @ np.concatenate([res.x, y_eq]) - rhs).max()
    assert rho <= 1.01 * max(res.info.prim_res, res.info.dual_res)   # the same residuals, evaluated twice
    rows = slice(d.j, d.j + nb)
    gain = np.abs(np.linalg.inv(k)[rows]).sum(axis=1).max()
    own = np.abs(k @ x_np - rhs).max()
    tol_eps = gain * (max(eps_p, eps_d) + own)   # what the eps settings guarantee
    tol = gain * (rho + own)                     # what this solve's residuals guarantee
    u_np = x_np[rows].reshape(d.horizon, d.m) + d.uc
    err = np.abs(u - u_np).max()
    print(f"\n(a) |u - u_kkt| = {err:.2e} N m <= {tol:.2e} (residual {rho:.1e}) <= {tol_eps:.2e} (eps_p {eps_p:.1e}, "
          f"eps_d {eps_d:.1e}); |S K^-1| {gain:.3g}, cond K {np.linalg.cond(k):.2e}, |u| up to {np.abs(u_np).max():.3g} N m, "
          f"{res.info.iter} iterations")
    assert err <= tol <= tol_eps
    assert tol_eps < 1e-4 * np.abs(u_np).max()   # and the eps bound says something: 0.01 % of the torque


def test_the_tuned_qp_is_numerically_singular(session):
    """Why (a) does not use the tuned weights: their KKT matrix has no double-precision inverse."""
    s = session
    d, (u_ini, y_ini, y_ref), _, _ = qp_instance(s, weights=DEEPC_TUNED[DT], t_ref=s.t_switch + T_REF)
    k, _, _ = kkt(d, u_ini, y_ini, y_ref)
    cond = np.linalg.cond(k)
    print(f"\ncond(K) with the tuned weights {cond:.1e}")
    assert cond > 1e16


def test_b_active_bounds_are_respected(session):
    s = session
    _, _, u_free, _ = qp_instance(s, weights=CHECK_WEIGHTS, t_ref=s.t_switch + T_REF)
    tau_max = 0.5 * np.abs(u_free).max()
    d, _, u, res = qp_instance(s, weights=CHECK_WEIGHTS, t_ref=s.t_switch + T_REF, tau_max=tau_max)
    assert res.info.status == "solved"
    eps_p, _ = tolerances(d, res)
    nb = d.m * d.horizon
    at_bound = np.abs(np.abs(u.ravel()) - tau_max) <= eps_p
    y_b = res.y[d.ib:d.ib + nb]
    print(f"\n(b) tau_max {tau_max:.3g} N m: max |u| = {np.abs(u).max():.6g}, {at_bound.sum()} of {nb} inputs at the bound "
          f"(eps_p {eps_p:.1e}); unconstrained max |u| {np.abs(u_free).max():.3g}")
    assert np.abs(u).max() <= tau_max + eps_p                 # respected, to OSQP's primal tolerance
    assert at_bound.any()                                      # and reached
    assert np.all(y_b[~at_bound] == 0.0) and np.all(y_b[at_bound] != 0.0)   # multipliers only where active
    assert np.all(np.sign(y_b[at_bound]) == np.sign(u.ravel()[at_bound]))  # pushing against the bound
    assert np.abs(u - np.clip(u_free, -tau_max, tau_max)).max() > 10 * eps_p  # not a clipped unconstrained solution


# (c) measured 0.0226 mm RMS and 0.260 mm max over these 4 s (OSQP 1.1.3, eps 1e-6). Where OSQP
# stops moves the tuned figures by up to 4 % (check_termination 5 or 10, eps 3e-6: 0.0174-0.0183
# against 0.0181 mm over 8 s, `scripts/baselines.py --deepc-solver`, docs/deepc.md); the bounds
# are the measured figures + 25 %.
RMS_BOUND, MAX_BOUND = 1.25 * 0.0226e-3, 1.25 * 0.260e-3


def test_c_closed_loop_tracks_the_circle(session):
    s = session
    run = s.track(s.deepc(), s.ref, s.t_switch + TRACK)
    m = deepc_metrics(run, "circle")
    print(f"\n(c) DeePC {DEEPC_TUNED[DT]}, {TRACK:g} s of the circle at {1e3 * DT:g} ms: RMS {1e3 * m['rms']:.4f} mm, "
          f"max {1e3 * m['max']:.4f} mm, peak torque {m['tau_max']:.3g} N m, QP {m['qp_ms'][0]:.2f} / {m['qp_ms'][1]:.2f} ms, "
          f"{m['unsolved']} QPs unsolved")
    assert not m["diverged"] and m["unsolved"] == 0
    assert m["rms"] <= RMS_BOUND and m["max"] <= MAX_BOUND
