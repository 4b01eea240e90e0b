"""The identification figures of docs/results.md: the predictor the controller FMU identifies
during its excitation phase on the plant FMU, in the setting of tests/test_identification.py.

Setting: the 2R arm at 1 ms, the default excitation (PRBS 8 / 3 N m held 50 ms, joint hold
30 / 10, 8 s, then 3 s settling), i = 10, j = 1000, the default solver (rank-deficient Cholesky,
rank tolerance 1e-7), sampling = direct_feedthrough (so that the published y_pred is the
predictor's own one-step prediction (2.14) of the next y with the torque applied now). The
errors are those of the one-step predictions made during the PRBS once the window is full.

Usage: .venv/bin/python scripts/identification_figures.py [--write-docs]
prints the table; --write-docs also puts it into docs/results.md (markers `identification`).
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cosim import cosimulate  # noqa: E402

DT, I, J, N = 1e-3, 10, 1000, 2
PRBS_END = 8000   # samples: excitation_time 11 s - settle_time 3 s


def figures():
    run = cosimulate(12.0, DT, controller_params={"window": J, "horizon": I, "sampling": 1})
    pred, meas = run["y_pred"][:-1], run["y"][1:]
    has = np.any(pred != 0.0, axis=1)
    sel = has & (np.arange(len(has)) < PRBS_END)
    full = 2 * I + J                       # samples until the first window is full
    rank = run["rank"][full + 1:PRBS_END]
    e = np.abs(pred - meas)[sel]
    q_err, qddot_err = e[:, :2], e[:, 4:]
    rms_qddot = np.sqrt(np.mean(meas[sel][:, 4:] ** 2))
    y = run["y"]
    kin = y[:-1, :2] + DT * y[:-1, 2:4] + 0.5 * DT ** 2 * y[:-1, 4:]
    kin_err = np.abs(kin - meas[:, :2])[sel]
    rows = [
        ("numerical rank of G during the PRBS (of 5in = 100 rows)", f"{rank.min()} to {rank.max()}"),
        ("one-step error of q: median", f"{np.median(q_err):.1e} rad"),
        ("one-step error of q: RMS", f"{np.sqrt(np.mean(q_err ** 2)):.1e} rad"),
        ("one-step error of q: max", f"{q_err.max():.1e} rad"),
        ("kinematic extrapolation q + dt qdot + dt^2/2 qddot: RMS, max", f"{np.sqrt(np.mean(kin_err ** 2)):.1e}, "
                                                                      f"{kin_err.max():.1e} rad"),
        ("one-step error of qddot: RMS, relative to the RMS qddot", f"{100 * np.sqrt(np.mean(qddot_err ** 2)) / rms_qddot:.2g} %"),
        ("one-step error of qddot: max", f"{qddot_err.max():.2g} rad/s2"),
    ]
    return "| figure | value |\n|---|---|\n" + "".join(f"| {a} | {b} |\n" for a, b in rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write-docs", action="store_true", help="also put the table into docs/results.md")
    args = ap.parse_args()
    text = figures()
    print(text)
    if args.write_docs:
        from docs_tables import ROOT, splice
        command = ".venv/bin/python scripts/identification_figures.py --write-docs"
        splice(ROOT / "docs" / "results.md", "identification", f"Measured with `{command}`:\n\n{text}")


if __name__ == "__main__":
    main()
