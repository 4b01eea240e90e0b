"""The UR5 scenarios: MfoscUR5 (tip position, l = 3) and MfoscUR5Pose (tip pose, l = 6) against
UR5Arm (the default build's FMUs from the UR5's URDF), no gravity unless a case says so, through
scripts/cosim.py (Gauss-Seidel; the default one_sample_delay sampling makes Jacobi identical).
11 s of excitation, then 16 s of the 0.1 m circle of period 8 s in the y-z plane through the
start point (with its full velocity at once, as in the prototypes), a pose case holding the
start orientation; an unannounced payload at the tool after 6 s of control, where a case says
so. Metrics of |x_r - x_ee| (position): RMS over 1-6 s of control ("before"; the first second
is the start transient) and 6-16 s ("after"), the max over 6-16 s, the worst RMS over a second
of control; of a pose case the orientation error's RMS before and after; the torque peak, the
rank of the data in the window at the end, and the largest joint excursion from q_start during
the excitation.

Baselines in the same harness, from t = 0 at rest on the same circle (no excitation), the
payload at 6 s: operational-space computed torque with Pinocchio's model of the URDF (the
numpy prototype's): qdd* = J+ (xdd_r + 40 (xd_r - xd) + 400 (x_r - x) - Jdot qdot)
+ (I - J+ J)(100 (q0 - q) - 20 qdot), tau = M qdd* + C qdot (+ gravity), saturated at tau_max;
"exact" knows the payload from its time on, "nominal" never does.

Usage: .venv/bin/python scripts/ur5_scenarios.py [--write-docs | --plot]
prints the table; --write-docs also puts it into docs/robots.md (markers `ur5_scenarios`);
--plot runs only the plotted cases and writes docs/ur5_scenarios.png.
"""
import argparse
import multiprocessing
import shlex
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT / "tests"))
import cosim  # noqa: E402
from docs_tables import splice  # noqa: E402

CONTROLLER, PLANT = cosim.FMU_DIR / "MfoscUR5.fmu", cosim.FMU_DIR / "UR5Arm.fmu"
POSE_CONTROLLER = cosim.FMU_DIR / "MfoscUR5Pose.fmu"
T_EXC, T_CTRL, T_LOAD = 11.0, 16.0, 6.0
PAYLOAD = {"load_time": T_EXC + T_LOAD, "load_mass": 2.0}
BASELINE_PAYLOAD = {"load_time": T_LOAD, "load_mass": 2.0}   # the baselines start on the circle at t = 0
REFRESHED = {"refresh_in_control": True}
LIBRARY_GAIN = {"w1_position[1]": 1e4}   # the library's (and the 2R's) W1 gain, a tenth of a URDF arm's
GRAVITY = {"gravity": 9.81}
MS = {"horizon": 20, "window": 2000}   # at 1 ms: 20 ms of horizon, 2 s of data
BIAS = {"bias_removal": True}
CASES = [
    # (name, controller parameters, plant parameters, sample time[, "pose"])
    ("default (predictor of the excitation, W1 gain 1e5)", {}, {}, 0.01),
    ("default, 2 kg payload", {}, PAYLOAD, 0.01),
    ("W1 gain 1e4 (the library's), 2 kg payload", LIBRARY_GAIN, PAYLOAD, 0.01),
    ("refreshed in control (`refresh_in_control` = true)", REFRESHED, {}, 0.01),
    ("refreshed, 2 kg payload", REFRESHED, PAYLOAD, 0.01),
    ("refreshed, W1 gain 1e4 (the previous default), 2 kg payload", {**REFRESHED, **LIBRARY_GAIN}, PAYLOAD, 0.01),
    ("1 ms, `horizon` = 20, `window` = 2000", MS, {}, 0.001),
    ("1 ms, `horizon` = 20, `window` = 2000, 2 kg payload", MS, PAYLOAD, 0.001),
    ("1 ms, `window` = 1000 (`horizon` 10)", {"window": 1000}, {}, 0.001),
    ("gravity (9.81 m/s2)", {}, GRAVITY, 0.01),
    ("gravity, 2 kg payload", {}, {**GRAVITY, **PAYLOAD}, 0.01),
    ("gravity, `bias_removal`, 2 kg payload", BIAS, {**GRAVITY, **PAYLOAD}, 0.01),
    ("gravity, `bias_removal`, 1 kg payload", BIAS, {**GRAVITY, **PAYLOAD, "load_mass": 1.0}, 0.01),
    ("gravity, `bias_removal`, 0.5 kg payload", BIAS, {**GRAVITY, **PAYLOAD, "load_mass": 0.5}, 0.01),
    # MfoscUR5Pose (l = 6): the same circle, the start orientation held
    ("pose, default", {}, {}, 0.01, "pose"),
    ("pose, 2 kg payload", {}, PAYLOAD, 0.01, "pose"),
    ("pose, refreshed in control", REFRESHED, {}, 0.01, "pose"),
    ("pose, W1 gain 1e4 (the library's)", LIBRARY_GAIN, {}, 0.01, "pose"),
    ("pose, gravity, `bias_removal`", BIAS, GRAVITY, 0.01, "pose"),
    ("pose, gravity, `bias_removal`, 2 kg payload", BIAS, {**GRAVITY, **PAYLOAD}, 0.01, "pose"),
    ("pose, 1 ms, `horizon` = 20, `window` = 2000, 2 kg payload", MS, PAYLOAD, 0.001, "pose"),
]


def joint_model(urdf, names):
    """Pinocchio's model of the URDF reduced to the chain's joints (a Panda's fingers locked)."""
    import pinocchio as pin
    full = pin.buildModelFromUrdf(str(urdf))
    locked = [j for j in range(1, full.njoints) if full.names[j] not in names]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    assert [model.names[j] for j in range(1, model.njoints)] == names
    return model


def with_payload(model, tip, mass):
    """The model with a point mass at the tip frame's origin (on the tip's parent joint)."""
    import pinocchio as pin
    m = model.copy()
    if mass:
        f = m.frames[m.getFrameId(tip)]
        m.inertias[f.parentJoint] += f.placement.act(pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))))
    return m


def ur5_model():
    """Pinocchio's model of the UR5 of the default build."""
    import pinocchio as pin
    model = pin.buildModelFromUrdf(str(ROOT / "tests" / "data" / "ur5_robot.urdf"))
    return model


def run_baseline(exact, plant_params, dt=0.01, duration=T_CTRL):
    """The computed-torque baseline on UR5Arm: from rest at q_start, on the circle from t = 0."""
    import pinocchio as pin
    nominal = ur5_model()
    loaded = with_payload(nominal, "tool0", plant_params.get("load_mass", 0.0))
    gravity = plant_params.get("gravity", 0.0)
    tip = nominal.getFrameId("tool0")
    plant = cosim.Slave(PLANT, "baseline", plant_params)
    try:
        plant.fmu.enterInitializationMode()
        plant.fmu.exitInitializationMode()
        vr_y, vr_x, vr_tau = plant.vrs("y"), plant.vrs("x_ee"), plant.vrs("tau")
        q0 = np.array(plant.fmu.getReal(vr_y))[:6]
        reference = circle(np.array(plant.fmu.getReal(vr_x))[:3], 0.1, 0.0)
        tau_max = nominal.effortLimit
        rows = []
        for k in range(int(round(duration / dt))):
            t = k * dt
            y = np.array(plant.fmu.getReal(vr_y))
            q, qd = y[:6], y[6:12]
            model = loaded if exact and t >= plant_params.get("load_time", np.inf) else nominal
            model.gravity.linear = np.array([0.0, 0.0, -gravity])
            data = model.createData()
            pin.forwardKinematics(model, data, q, qd, np.zeros(6))
            pin.updateFramePlacements(model, data)
            x = data.oMf[tip].translation
            jac = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:3]
            jdqd = pin.getFrameClassicalAcceleration(model, data, tip, pin.LOCAL_WORLD_ALIGNED).linear
            r = reference(t)
            a = r[6:9] + 40.0 * (r[3:6] - jac @ qd) + 400.0 * (r[:3] - x)
            jp = np.linalg.pinv(jac)
            qdd = jp @ (a - jdqd) + (np.eye(6) - jp @ jac) @ (100.0 * (q0 - q) - 20.0 * qd)
            tau = np.clip(pin.rnea(model, data, q, qd, qdd), -tau_max, tau_max)
            rows.append((t, np.linalg.norm(r[:3] - x), np.abs(tau).max()))
            plant.fmu.setReal(vr_tau, list(tau))
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        return np.array(rows)
    finally:
        plant.close()


def circle(center, radius, start, period=8.0):
    """r(t) = [x; xdot; xddot] of the circle in the y-z plane through `center`, from `start` on."""
    w = 2 * np.pi / period

    def r(t):
        if t < start:
            return np.concatenate([center, np.zeros(6)])
        s, c = np.sin(w * (t - start)), np.cos(w * (t - start))
        return np.concatenate([center + radius * np.array([0.0, c - 1.0, s]), radius * w * np.array([0.0, -s, c]),
                               -radius * w * w * np.array([0.0, c, s])])
    return r


def start_pose(plant_params, plant=PLANT):
    """The plant's tip pose [p; theta] at q_start."""
    probe = cosim.Slave(plant, "probe", plant_params)
    try:
        probe.fmu.enterInitializationMode()
        probe.fmu.exitInitializationMode()
        return np.array(probe.fmu.getReal(probe.vrs("x_ee")))
    finally:
        probe.close()


def start_position(plant_params):
    """The plant's tip position at q_start."""
    return start_pose(plant_params)[:3]


def with_orientation(reference, theta):
    """A position reference r(t) (9,) as a pose reference (18,) holding the orientation theta."""
    z = np.zeros(3)

    def r(t):
        x = reference(t)
        return np.concatenate([x[:3], theta, x[3:6], z, x[6:9], z])
    return r


def orientation_error(theta_a, theta_b):
    """The angle of the rotation between orientations given as rotation vectors (rows)."""
    import pinocchio as pin
    return np.array([np.linalg.norm(pin.log3(pin.exp3(a).T @ pin.exp3(b))) for a, b in zip(theta_a, theta_b)])


def metrics(name, t, e, tau_peak):
    """The table's error metrics of |x_r - x_ee| = e at times t (from the start of control)."""
    def rms(a, b):
        m = (t >= a) & (t < b)
        return float(np.sqrt(np.mean(e[m] ** 2)))
    after = (t >= T_LOAD) & (t < T_CTRL)
    return {"name": name, "before": rms(1.0, T_LOAD), "after": rms(T_LOAD, T_CTRL), "after_max": float(e[after].max()),
            "worst_second": max(rms(k, k + 1.0) for k in range(int(T_CTRL))), "tau_peak": tau_peak}


def run_case(case):
    """One case of CASES; a pose case's error metrics are the position's, and the orientation's
    (the angle of the rotation between the tool's and the reference's) under "orientation"."""
    name, cparams, pparams, dt, *space = case
    pose = space == ["pose"]
    x0 = start_pose(pparams)
    reference = circle(x0[:3], 0.1, T_EXC)
    if pose:
        reference = with_orientation(reference, x0[3:])
    run = cosim.cosimulate(T_EXC + T_CTRL, dt, reference=reference, controller_params=cparams, plant_params=pparams,
                           controller_path=POSE_CONTROLLER if pose else CONTROLLER, plant_path=PLANT)
    t = run["t"] - T_EXC
    e = np.linalg.norm(run["x_ee"][:, :3] - run["r"][:, :3], axis=1)
    q = run["y"][:, :6]
    out = {**metrics(name, t, e, float(np.abs(run["tau"][t >= 0]).max())), "mode": int(run["mode"][-1]),
           "rank": int(run["rank"][-1]), "excursion": float(np.abs(q[t < 0] - q[0]).max()), "series": (t, e)}
    if pose:
        w = metrics(name, t, orientation_error(run["x_ee"][:, 3:], run["r"][:, 3:6]), 0.0)
        out["orientation"] = {k: w[k] for k in ("before", "after", "after_max", "worst_second")}
    return out


def run_baseline_case(case):
    name, exact, pparams = case
    rows = run_baseline(exact, pparams)
    return {**metrics(name, rows[:, 0], rows[:, 1], float(rows[:, 2].max())), "rank": "-", "excursion": None}


BASELINES = [
    ("computed torque, exact model, 2 kg payload", True, BASELINE_PAYLOAD),
    ("computed torque, nominal model, 2 kg payload", False, BASELINE_PAYLOAD),
]


def table(results):
    lines = ["| case | before RMS (1-6 s) | after RMS (6-16 s) | after max | worst 1-s RMS | orientation RMS before / after [mrad] | torque peak [N m] | rank at the end | joint excursion in the excitation [rad] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        o = r.get("orientation")
        rot = f"{o['before'] * 1e3:.3f} / {o['after'] * 1e3:.3f}" if o else "-"
        lines.append(f"| {r['name']} | {r['before'] * 1e3:.3f} mm | {r['after'] * 1e3:.3f} mm | "
                     f"{r['after_max'] * 1e3:.3f} mm | {r['worst_second'] * 1e3:.3f} mm | {rot} | {r['tau_peak']:.1f} | {r['rank']} | "
                     f"{'-' if r['excursion'] is None else format(r['excursion'], '.2f')} |")
    return "\n".join(lines)


PLOTTED = ["default, 2 kg payload", "W1 gain 1e4 (the library's), 2 kg payload", "pose, 2 kg payload",
           "gravity, `bias_removal`, 2 kg payload"]


def plot(path):
    """The position error over time of the PLOTTED cases (10 ms) into `path` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = [c for c in CASES if c[0] in PLOTTED]
    with multiprocessing.Pool(2) as pool:
        results = pool.map(run_case, cases, chunksize=1)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for r in results:
        t, e = r["series"]
        ax.semilogy(t[t >= 0], np.maximum(e[t >= 0], 1e-7) * 1e3, label=r["name"].replace("`", ""), lw=1)
    ax.axvline(T_LOAD, color="k", ls=":", lw=1)
    ax.set(xlabel="time from the start of control [s] (payload at 6 s)", ylabel="|x_r - x_ee| [mm]",
           title="UR5, 0.1 m circle at 10 ms (scripts/ur5_scenarios.py --plot)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--write-docs", action="store_true")
    p.add_argument("--plot", action="store_true", help="only the plot of a few cases, docs/ur5_scenarios.png")
    args = p.parse_args()
    if args.plot:
        plot(ROOT / "docs" / "ur5_scenarios.png")
        return
    with multiprocessing.Pool(2) as pool:
        # one case at a time per worker: the 1 ms cases take minutes each
        results = pool.map(run_case, CASES, chunksize=1) + pool.map(run_baseline_case, BASELINES)
    text = table(results)
    print(text)
    if args.write_docs:
        command = "    .venv/bin/python " + " ".join(shlex.quote(a) for a in ["scripts/ur5_scenarios.py", *sys.argv[1:]])
        splice(ROOT / "docs" / "robots.md", "ur5_scenarios", f"Measured with\n\n{command}\n\n{text}\n")


if __name__ == "__main__":
    main()
