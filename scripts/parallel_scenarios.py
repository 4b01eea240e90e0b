"""Scenarios of the 3-RPR parallel manipulator: the controller FMU MfoscPlanar3RPR on the plant
FMU Planar3RPR (docs/parallel.md), through the harness of scripts/cosim.py.

    .venv/bin/python scripts/parallel_scenarios.py [--plot docs/parallel.png]

prints, per case, the RMS and the worst one-second RMS of the platform's position error (mm)
and of its orientation error (mrad) over the control phase, and the peak actuator force.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baselines import circle_reference  # noqa: E402
from cosim import FMU_DIR, cosimulate  # noqa: E402
from runs import wall_reference  # noqa: E402

CONTROLLER = FMU_DIR / "MfoscPlanar3RPR.fmu"
PLANT = FMU_DIR / "Planar3RPR.fmu"
HOME = np.array([1.0, 1.0 / np.sqrt(3.0), 0.0])   # the default robot's home pose
T_EXC = 11.0     # the controller's default excitation_time
T_CTRL = 12.0    # tracking time after it
PERIOD = 8.0

# passive joints that carry load: Coulomb friction and viscous damping in the six revolutes
LOADED_JOINTS = {"passive_friction": 0.5, "passive_damping": 0.5}


def planar(r2, phi):
    """The pose reference of a planar position reference r2(t) = [x; xdot; xddot] (6), at the
    constant orientation phi."""
    def r(t):
        x = r2(t)
        return np.array([x[0], x[1], phi, x[2], x[3], 0.0, x[4], x[5], 0.0])
    return r


def circle(t_start, radius=0.1, period=PERIOD, centre=HOME):
    """The platform's centre on the serial arm's circle of `radius` through `centre`
    (baselines.circle_reference), constant orientation."""
    return planar(circle_reference(centre[:2], radius, period, t_start), centre[2])


def turn(t_start, swing=0.3, reach=0.05, period=PERIOD, centre=HOME):
    """A pose trajectory: the orientation swings by `swing` rad (0 to 0.3 and back) while the
    centre moves `reach` m along x and back, cosine profiles of one period."""
    w = 2 * np.pi / period

    def r(t):
        s = max(t - t_start, 0.0)
        on = 1.0 if t >= t_start else 0.0
        g, gd, gdd = (1 - np.cos(w * s)) / 2, on * w * np.sin(w * s) / 2, on * w * w * np.cos(w * s) / 2
        return np.array([centre[0] + reach * g, centre[1], centre[2] + swing * g,
                         reach * gd, 0.0, swing * gd, reach * gdd, 0.0, swing * gdd])
    return r


def wall(t_start, centre=HOME):
    """Into the wall and along it, the serial arm's wall reference (runs.wall_reference: x
    a 2 s ramp of 5 cm towards +x, to 3 cm behind a wall 2 cm in front of the centre, y a sine of
    5 cm along it from t_start + 2 s), constant orientation."""
    return planar(wall_reference(centre[:2], t_start), centre[2])


REFERENCES = {"circle": circle, "turn": turn, "wall": wall}
# a wall 2 cm in front of the home pose, normal +x, 1e4 N/m (the serial arm's stiff wall)
WALL = {"wall_enabled": True, "wall_normal[1]": 1.0, "wall_normal[2]": 0.0, "wall_offset": HOME[0] + 0.02,
        "wall_stiffness": 1e4, "wall_damping": 50.0}


def run_case(kind, dt, cparams=None, pparams=None, coupling="gauss_seidel"):
    """One closed loop from rest at the home pose; returns (metrics, run). With
    reference_preview = lead (4) the master feeds the reference `horizon` samples ahead."""
    cparams = cparams or {}
    lead = cparams.get("horizon", 10) * dt if cparams.get("reference_preview") == 4 else 0.0
    run = cosimulate(T_EXC + T_CTRL, dt, controller_params=cparams, plant_params=pparams or {},
                     reference=REFERENCES[kind](T_EXC), controller_path=CONTROLLER, plant_path=PLANT,
                     coupling=coupling, reference_lead=lead)
    return metrics(run, dt), run


def metrics(run, dt, t0=T_EXC):
    """RMS and worst one-second RMS of the position (mm) and orientation (mrad) errors from t0,
    the peak actuator force (N), and whether the loop held (no plant failure, mode 1 throughout)."""
    control = run["t"] >= t0 - 1e-9
    e = run["r"][control, :3] - run["x_ee"][control, :3]
    pos = np.linalg.norm(e[:, :2], axis=1) * 1e3
    ori = np.abs(e[:, 2]) * 1e3
    win = max(int(round(1.0 / dt)), 1)

    def worst(v):
        if len(v) < win:
            return float(np.sqrt(np.mean(v ** 2)))
        c = np.cumsum(np.concatenate([[0.0], v ** 2]))
        return float(np.sqrt(np.max(c[win:] - c[:-win]) / win))
    return {
        "rms_mm": float(np.sqrt(np.mean(pos ** 2))), "worst_1s_mm": worst(pos),
        "rms_mrad": float(np.sqrt(np.mean(ori ** 2))), "worst_1s_mrad": worst(ori),
        "peak_force": float(np.max(np.abs(run["tau"][control]))),
        "held": run["plant_failure"] is None and bool(np.all(run["mode"][control] == 1)),
    }


# the settings that track the circle below exact-model computed torque (docs/parallel.md)
TUNED_10MS = {"law": 7, "w1_position[1]": 1e5, "reference_preview": 4}
TUNED_1MS = {"law": 7, "horizon": 20}

def wall_metrics(run, t0=T_EXC + 4.0, f_desired=10.0):
    """From t0 (2 s after the reference reaches its depth): the contact force's mean and
    worst deviation from f_desired (N; the force the platform exerts, -f_x), and the RMS of
    the error along the wall (y, mm)."""
    c = run["t"] >= t0 - 1e-9
    f_e = -run["f"][c, 0]
    ey = (run["r"][c, 1] - run["x_ee"][c, 1]) * 1e3
    return {"force_mean": float(np.mean(f_e)), "force_worst": float(np.max(np.abs(f_e - f_desired))),
            "along_rms_mm": float(np.sqrt(np.mean(ey ** 2)))}


CASES = [
    # (key, label, kind, dt, controller parameters, plant parameters)
    ("circle_10ms", "circle, 10 ms, law parallel", "circle", 0.01, {"law": 7}, {}),
    ("circle_10ms_tuned", "circle, 10 ms, W1 gain 1e5, reference lead", "circle", 0.01, TUNED_10MS, {}),
    ("circle_1ms", "circle, 1 ms, law parallel", "circle", 0.001, {"law": 7}, {}),
    ("circle_1ms_h20", "circle, 1 ms, horizon 20", "circle", 0.001, TUNED_1MS, {}),
    ("turn_10ms", "pose, 0.3 rad turn, 10 ms", "turn", 0.01, {"law": 7}, {}),
    ("turn_1ms", "pose, 0.3 rad turn, 1 ms", "turn", 0.001, {"law": 7}, {}),
    ("wall_hybrid_1ms", "hybrid, f_d = 10 N into a 1e4 N/m wall, 1 ms", "wall", 0.001,
     {"law": 4, "f_desired[1]": 10.0}, WALL),
    ("wall_hybrid_10ms", "hybrid, f_d = 10 N into a 1e3 N/m wall, 10 ms", "wall", 0.01,
     {"law": 4, "f_desired[1]": 10.0}, {**WALL, "wall_stiffness": 1e3}),
    ("payload_10ms", "circle, platform mass x2 at t = 15 s", "circle", 0.01, {"law": 7},
     {"load_time": T_EXC + 4.0, "load_factor": 2.0}),
    ("loaded_fed", "loaded passive joints, tau_p fed (compensation)", "circle", 0.01, {"law": 7}, LOADED_JOINTS),
    ("loaded_written", "loaded passive joints, Proposition 5.2 as written", "circle", 0.01,
     {"law": 7, "passive_compensation": False}, LOADED_JOINTS),
    ("loaded_ignored", "loaded passive joints, tau_p ignored (law hinf)", "circle", 0.01, {"law": 1}, LOADED_JOINTS),
    # the predictor refreshed in control, from data with the passive joints' friction in them
    ("refreshed_fed", "loaded, refreshed in control, tau_p fed", "circle", 0.01,
     {"law": 7, "refresh_in_control": True}, LOADED_JOINTS),
    ("refreshed_written", "loaded, refreshed in control, as written", "circle", 0.01,
     {"law": 7, "passive_compensation": False, "refresh_in_control": True}, LOADED_JOINTS),
    ("refreshed_ignored", "loaded, refreshed in control, tau_p ignored", "circle", 0.01,
     {"law": 1, "refresh_in_control": True}, LOADED_JOINTS),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", help="case keys")
    ap.add_argument("--plot", help="write a PNG of the cases run (docs/parallel.png: --only circle_10ms "
                    "circle_10ms_tuned payload_10ms refreshed_fed refreshed_ignored)")
    args = ap.parse_args()
    runs = {}
    print(f"{'case':<52} {'rms mm':>8} {'worst 1 s':>9} {'rms mrad':>9} {'worst 1 s':>9} {'peak N':>8} held")
    for key, label, kind, dt, cp, pp in CASES:
        if args.only and key not in args.only:
            continue
        try:
            m, run = run_case(kind, dt, cp, pp)
        except Exception as e:   # an FMU's error status ends the run: say so and go on
            print(f"{label:<52} failed: {e}")
            continue
        runs[key] = run
        print(f"{label:<52} {m['rms_mm']:8.3f} {m['worst_1s_mm']:9.3f} {m['rms_mrad']:9.3f} {m['worst_1s_mrad']:9.3f} "
              f"{m['peak_force']:8.1f} {m['held']}")
        if kind == "wall":
            w = wall_metrics(run)
            print(f"{'':<52} contact force {w['force_mean']:.3f} N (worst {w['force_worst']:.3f} N from f_d), "
                  f"along the wall {w['along_rms_mm']:.3f} mm RMS")
    if args.plot and runs:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for key, run in runs.items():
            c = run["t"] >= T_EXC
            err = np.linalg.norm(run["r"][c, :2] - run["x_ee"][c, :2], axis=1) * 1e3
            axes[1].semilogy(run["t"][c], np.maximum(err, 1e-6), label=key, lw=0.8)
            if key == "circle_10ms":
                axes[0].plot(run["r"][c, 0], run["r"][c, 1], "k--", lw=0.8, label="reference")
                axes[0].plot(run["x_ee"][c, 0], run["x_ee"][c, 1], lw=0.8, label="platform")
        axes[0].set_aspect("equal")
        axes[0].set_xlabel("x (m)")
        axes[0].set_ylabel("y (m)")
        axes[0].legend(fontsize=7)
        axes[1].set_xlabel("t (s)")
        axes[1].set_ylabel("position error (mm)")
        axes[1].legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
