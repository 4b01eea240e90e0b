"""The main job: the default closed-loop co-simulation of MfoscPlanar2R with Planar2RArm.

Writes out/closed_loop.csv and out/closed_loop.png and prints a summary. The controller
excites the arm for 11 s (PRBS with the joint hold, then settling), identifies its predictor,
and from t = 11 s on tracks a 0.1 m circle (period 8 s) with the H-infinity law (defaults).

Usage: scripts/main.sh [--duration S] [--dt S] [--out DIR]
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cosim import ROOT, cosimulate, write_csv  # noqa: E402


def circle(x_center, radius=0.1, period=8.0, start=11.0):
    """A circle around x_center from t = start on (the controller's excitation lasts 11 s)."""
    w = 2 * np.pi / period

    def r(t):
        s = max(t - start, 0.0)
        on = 1.0 if t >= start else 0.0
        c, si = np.cos(w * s), np.sin(w * s)
        return np.array([x_center[0] + radius * (c - 1) * on, x_center[1] + radius * si * on,
                         -radius * w * si * on, radius * w * c * on,
                         -radius * w * w * c * on, -radius * w * w * si * on])
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--dt", type=float, default=0.01, help="communication step = controller sample time")
    ap.add_argument("--out", type=Path, default=ROOT / "out")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    x0 = np.array([np.cos(0.7) + np.cos(2.2), np.sin(0.7) + np.sin(2.2)])  # F(q_start) of the plant
    run = cosimulate(args.duration, args.dt, reference=circle(x0))
    csv = args.out / "closed_loop.csv"
    write_csv(csv, run)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = run["t"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for j, name in enumerate(("x", "y")):
        ax[0].plot(t, run["x_ee"][:, j], label=f"{name} end-effector")
        ax[0].plot(t, run["r"][:, j], "--", label=f"{name} reference")
    ax[0].set_ylabel("position [m]")
    ax[0].legend(ncol=2, fontsize=8)
    ax[1].plot(t, run["y"][:, :2])
    ax[1].set_ylabel("q [rad]")
    ax[1].legend(["q1", "q2"], fontsize=8)
    ax[2].plot(t, run["tau"])
    ax[2].set_ylabel("torque [N m]")
    ax[2].legend(["tau1", "tau2"], fontsize=8)
    ax[3].step(t, run["mode"], where="post", label="mode (0 excitation, 1 control, 2 fallback)")
    ax[3].set_ylabel("mode")
    ax[3].set_xlabel("time [s]")
    ax[3].legend(fontsize=8)
    fig.suptitle(f"MfoscPlanar2R + Planar2RArm, dt = {args.dt} s")
    fig.tight_layout()
    png = args.out / "closed_loop.png"
    fig.savefig(png, dpi=110)

    q = run["y"][:, :2]
    err = np.linalg.norm(run["x_ee"] - run["r"][:, :2], axis=1)
    control = run["mode"] == 1
    print(f"closed loop: {args.duration} s at dt = {args.dt} s, {len(t)} samples")
    print(f"  joint excursion from q0: {np.abs(q - q[0]).max(axis=0).round(4)} rad")
    print(f"  max |tau|: {np.abs(run['tau']).max(axis=0).round(3)} N m")
    # With the default sampling = one_sample_delay, the y_pred of a row was made one sample
    # earlier for that row's y (docs/sampling.md).
    pred, meas = run["y_pred"], run["y"]
    has = np.any(pred != 0.0, axis=1)
    if has.any():
        k0 = int(np.argmax(has))
        e = np.abs(pred - meas)[has]
        print(f"  first predictor at t = {t[k0]:.2f} s, rank {run['rank'][k0]}; rank at the end {run['rank'][-1]}")
        print(f"  one-step prediction error of q: RMS {np.sqrt(np.mean(e[:, :2] ** 2)):.2e} rad, "
              f"max {e[:, :2].max():.2e} rad")
    else:
        print("  no predictor passed the rank gate")
    print(f"  samples in control mode: {control.sum()} of {len(t)}")
    if control.any():
        print(f"  tracking error in control: RMS {1e3 * np.sqrt(np.mean(err[control] ** 2)):.3f} mm, "
              f"max {1e3 * err[control].max():.3f} mm; max |tau| {np.abs(run['tau'][control]).max():.2f} N m; "
              f"alarm flags raised: {int(np.bitwise_or.reduce(run['alarm'][control]))}")
    else:
        print(f"  no control law ran; end-effector distance from the reference at the end: {1e3 * err[-1]:.1f} mm")
    for status, category, message in run["messages"]:
        if status >= 1:
            print(f"  controller [{category}]: {message}")
    print(f"wrote {csv}\nwrote {png}")


if __name__ == "__main__":
    main()
