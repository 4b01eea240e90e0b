"""Identification in the controller FMU, coupled to the plant FMU through FMPy:
the predictor it identifies during the excitation phase, its rank, its one-step predictions,
and an independent numpy recomputation of eq 2.13 on the window the FMU saw.

Setting: the 2R arm at 1 ms with the default excitation (PRBS 8 / 3 N m, 50 ms hold, joint
hold 30 / 10), i = 10, j = 1000, the default solver (rank-deficient Cholesky, rtol 1e-7), and
sampling = direct_feedthrough: there the published y_pred is the predictor's own one-step
prediction (2.14) of the next y with the torque applied now, which these tests examine. (With
the default one_sample_delay, y_pred is the prediction of y_k+1 the law is synthesized at,
anchored to y_k: docs/sampling.md.)
"""
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from cosim import cosimulate  # noqa: E402

DT, I, J, N = 1e-3, 10, 1000, 2
PRBS_END = 8000  # samples: excitation_time 11 s - settle_time 3 s
EXCITATION_END = 11000
DUMP_AT = 6000   # the sample whose accepted refresh is dumped for the numpy check


@pytest.fixture(scope="module")
def run():
    def dump_window(k, controller, _plant):
        # Log the identification window only around one sample: each dump is ~200 kB.
        if k == DUMP_AT:
            controller.fmu.setDebugLogging(True, ["logIdentification"])
        elif k == DUMP_AT + 1:
            controller.fmu.setDebugLogging(False, ["logIdentification"])

    r = cosimulate(12.0, DT, controller_params={"window": J, "horizon": I, "sampling": 1}, before_step=dump_window)
    parts = {}
    for _, category, m in r["messages"]:
        h = re.match(r"dump (\d+) part (\d+) of (\d+): ", m) if category == "logIdentification" else None
        if h:
            parts.setdefault(int(h.group(1)), {})[int(h.group(2))] = (int(h.group(3)), m[h.end():])
    r["dumps"] = []
    for k, ps in sorted(parts.items()):
        total = next(iter(ps.values()))[0]
        assert sorted(ps) == list(range(1, total + 1)), f"dump {k} is missing parts"
        r["dumps"].append("".join(ps[p][1] for p in range(1, total + 1)))
    return r


def one_step(run):
    """(published prediction of y_{k+1} made at k, measured y_{k+1}, mask of k with a prediction)."""
    pred, meas = run["y_pred"][:-1], run["y"][1:]
    has = np.any(pred != 0.0, axis=1)
    return pred, meas, has


def test_a_predictor_passes_the_rank_gate_once_the_window_is_full(run):
    rank = run["rank"]
    full = 2 * I + J - 1 + 1  # samples pushed: the first sample pushes nothing
    assert np.all(rank[:full] == 0)
    min_rank = 2 * I * N + 2 * N  # the default gate, 2in + 2n (Section 6.1)
    # The arm's data is rank deficient: about 65 of the 5in = 100 rows of G, with the rows
    # scaled and rtol 1e-7 (docs/design.md, "Identification"; docs/results.md).
    assert np.all((rank[full + 1:PRBS_END] >= min_rank) & (rank[full + 1:PRBS_END] < 5 * I * N))
    _, _, has = one_step(run)
    assert has[full + 1] and not has[:full - 1].any()


def test_one_step_predictions_on_the_excitation_data(run):
    """Measured here: q error median 1.6e-9, RMS 3.0e-8, max 1.2e-6 rad; qddot RMS error 0.8 %
    of RMS qddot. The maxima sit at the PRBS switches, where qddot = M(q)^-1 (tau - ...) jumps
    by M^-1 x 16 N m and M(q) varies over the window: a linear predictor is off by ~1 rad/s2
    there (a least-squares fit of qddot on tau, q, qdot over the window leaves the same). The
    targets aimed for, a 1e-7 rad maximum and 1e-4 relative qddot, are not reached
    (docs/results.md, "Identification")."""
    pred, meas, has = one_step(run)
    sel = has & (np.arange(len(has)) < PRBS_END)
    e = np.abs(pred - meas)[sel]
    q_err, qddot_err = e[:, :2], e[:, 4:]
    assert np.median(q_err) < 1e-8
    assert np.sqrt(np.mean(q_err ** 2)) < 1e-7
    assert q_err.max() < 1e-5
    rms_qddot = np.sqrt(np.mean(meas[sel][:, 4:] ** 2))
    assert np.sqrt(np.mean(qddot_err ** 2)) < 0.02 * rms_qddot
    # Better than kinematic extrapolation q + dt qdot + dt^2/2 qddot (which ignores tau).
    y = run["y"]
    kin = y[:-1, :2] + DT * y[:-1, 2:4] + 0.5 * DT ** 2 * y[:-1, 4:]
    kin_err = np.abs(kin - meas[:, :2])[sel]
    assert np.sqrt(np.mean(q_err ** 2)) < 0.1 * np.sqrt(np.mean(kin_err ** 2))


def test_prediction_error_output_is_the_error_of_the_last_prediction(run):
    pred, meas, has = one_step(run)
    k = np.nonzero(has)[0]
    expected = np.linalg.norm(pred[k] - meas[k], axis=1)
    np.testing.assert_allclose(run["prediction_error"][k + 1], expected, rtol=1e-12, atol=1e-15)


def test_predictor_is_frozen_while_settling_and_predicts_the_calm_arm(run):
    """During the settle phase the predictor from the PRBS data is kept (no refresh)."""
    pred, meas, has = one_step(run)
    rank = run["rank"]
    assert np.all(rank[PRBS_END + 1:EXCITATION_END + 1] == rank[PRBS_END])
    sel = has & (np.arange(len(has)) >= PRBS_END + 500) & (np.arange(len(has)) < EXCITATION_END)
    assert np.abs(pred - meas)[sel][:, :2].max() < 1e-8


def test_after_the_excitation_the_gate_rejects_calm_data_and_keeps_the_predictor(run):
    """Refreshes resume after excitation_time on the held, motionless arm: its data has rank 3
    (measured), far below 2in + 2n = 44, so every candidate is rejected, `rank` shows it, and
    the predictor from the PRBS keeps predicting (q to 1e-9 rad measured)."""
    pred, meas, has = one_step(run)
    after = np.arange(len(has)) >= EXCITATION_END + 100
    assert np.all(run["rank"][EXCITATION_END + 100:] < 2 * I * N + 2 * N)
    assert np.all(has[after])
    assert np.abs(pred - meas)[after][:, :2].max() < 1e-8


def parse_dump(message):
    m = re.search(r"sample (\d+): predictor accepted, rank (\d+); window n=(\d+) i=(\d+) j=(\d+) "
                  r"tau=\[(.*?)\] y=\[(.*?)\]", message)
    assert m, message[:200]
    k, rank, n, i, j = map(int, m.groups()[:5])
    tau = np.array([float(x) for x in m.group(6).split(",")]).reshape(-1, n)
    y = np.array([float(x) for x in m.group(7).split(",")]).reshape(-1, 3 * n)
    return k, rank, i, j, tau, y


def numpy_predictor(tau, y, i, j, rtol=1e-7):
    """Eq 2.13 from scratch: [Lw Ltau] = Yf G^+, G = [Tp; Yp; Tf] from (2.8)-(2.9), the rows
    scaled by their signal's standard deviation for the rank decision (docs/design.md),
    truncated at rtol x the largest singular value."""
    n = tau.shape[1]

    def block_hankel(x, first):
        return np.vstack([x[first + r:first + r + j].T for r in range(i)])

    tp, tf = block_hankel(tau, 0), block_hankel(tau, i)
    yp, yf = block_hankel(y, 0), block_hankel(y, i)
    g = np.vstack([tp, yp, tf])
    s_tau, s_y = tau.std(axis=0), y.std(axis=0)
    d = 1.0 / np.concatenate([np.tile(s_tau, i), np.tile(s_y, i), np.tile(s_tau, i)])
    u, s, vt = np.linalg.svd(g * d[:, None], full_matrices=False)
    r = int(np.sum(s > rtol * s[0]))
    theta = (yf @ vt[:r].T / s[:r]) @ u[:, :r].T * d[None, :]
    ni = n * i
    return theta[:, :4 * ni], theta[:, 4 * ni:], r


def test_numpy_recomputation_of_eq_2_13_on_the_fmu_window(run):
    assert len(run["dumps"]) == 1, "one accepted refresh is logged around DUMP_AT"
    k, rank, i, j, tau_w, y_w = parse_dump(run["dumps"][0])
    assert (k, i, j) == (DUMP_AT + 1, I, J) and tau_w.shape == (2 * I + J - 1, N)
    # The window's newest pair is (tau_{K-1}, y_K) with K = DUMP_AT: check it against the run.
    np.testing.assert_array_equal(tau_w[-1], run["tau"][DUMP_AT - 1])
    np.testing.assert_array_equal(y_w[-1], run["y"][DUMP_AT])
    lw, ltau, r = numpy_predictor(tau_w, y_w, I, J)
    assert abs(r - rank) <= 5, (r, rank)
    # The FMU's prediction published at K + 1: w_p = the window's newest i - 1 pairs and
    # (tau_K, y_{K+1}); the torque tau_{K+1} applied now and held over the horizon.
    kk = DUMP_AT + 1
    taus = np.vstack([tau_w[-(I - 1):], run["tau"][kk - 1]])
    ys = np.vstack([y_w[-(I - 1):], run["y"][kk]])
    w_p = np.concatenate([taus.ravel(), ys.ravel()])
    tau_f = np.tile(run["tau"][kk], I)
    numpy_pred = (lw @ w_p + ltau @ tau_f)[:3 * N]
    fmu_pred = run["y_pred"][kk]
    actual = run["y"][kk + 1]
    # The two solvers truncate a spectrum without a gap at ranks a few apart, so their Lw differ
    # in ill-determined directions, and the predictions by a fraction of their own error (17 %
    # on qddot measured here): q must agree to 1e-9 rad; qdot and qddot to 30 % of the numpy
    # prediction's error (+ 1e-6 for rounding), and the FMU must predict no worse than 1.5x numpy.
    np.testing.assert_allclose(fmu_pred[:2], numpy_pred[:2], rtol=0, atol=1e-9)
    numpy_err = np.abs(actual - numpy_pred)[2:]
    assert np.all(np.abs(fmu_pred[2:] - numpy_pred[2:]) <= 0.3 * numpy_err + 1e-6), (fmu_pred, numpy_pred, actual)
    assert np.all(np.abs(actual - fmu_pred)[2:] <= 1.5 * numpy_err + 1e-6)
