"""The UR5 scenarios: MfoscUR5 against UR5Arm (the default build's FMUs from the UR5's URDF),
tip position (l = 3), no gravity, through scripts/cosim.py (Gauss-Seidel; the default
one_sample_delay sampling makes Jacobi identical). 11 s of excitation, then 16 s of the 0.1 m
circle of period 8 s in the y-z plane through the start point (with its full velocity at once,
as in the prototypes); an unannounced 2 kg payload at the tool after 6 s of control, where a
case says so. Metrics of |x_r - x_ee|: RMS over 1-6 s of control ("before"; the first second
is the start transient) and 6-16 s ("after"), the max over 6-16 s, the worst RMS over a second
of control, the torque peak, the rank of the data in the window at the end, and the largest
joint excursion from q_start during the excitation.

Baselines in the same harness, from t = 0 at rest on the same circle (no excitation), the
payload at 6 s: operational-space computed torque with Pinocchio's model of the URDF (the
numpy prototype's): qdd* = J+ (xdd_r + 40 (xd_r - xd) + 400 (x_r - x) - Jdot qdot)
+ (I - J+ J)(100 (q0 - q) - 20 qdot), tau = M qdd* + C qdot (+ gravity), saturated at tau_max;
"exact" knows the payload from its time on, "nominal" never does.

Usage: .venv/bin/python scripts/ur5_scenarios.py [--write-docs]
prints the table; --write-docs also puts it into docs/robots.md (markers `ur5_scenarios`).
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
T_EXC, T_CTRL, T_LOAD = 11.0, 16.0, 6.0
PAYLOAD = {"load_time": T_EXC + T_LOAD, "load_mass": 2.0}
BASELINE_PAYLOAD = {"load_time": T_LOAD, "load_mass": 2.0}   # the baselines start on the circle at t = 0
FROZEN = {"refresh_in_control": False}
STIFF_POSTURE = {"posture_gains[1]": 1e4, "posture_gains[2]": 1e3}
CASES = [
    # (name, controller parameters, plant parameters, sample time)
    ("refreshed in control (default)", {}, {}, 0.01),
    ("refreshed in control, 2 kg payload", {}, PAYLOAD, 0.01),
    ("frozen after the excitation (`refresh_in_control` = false)", FROZEN, {}, 0.01),
    ("frozen, 2 kg payload", FROZEN, PAYLOAD, 0.01),
    ("frozen, 2 kg payload, `posture_gains` = (1e4, 1e3)", {**FROZEN, **STIFF_POSTURE}, PAYLOAD, 0.01),
    ("1 ms, refreshed, `window` = 1000 (1 s at 1 ms)", {"window": 1000}, {}, 0.001),
    ("gravity (9.81 m/s2), refreshed", {}, {"gravity": 9.81}, 0.01),
    ("gravity, refreshed, `posture_gains` = (1e4, 1e3)", STIFF_POSTURE, {"gravity": 9.81}, 0.01),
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
        reference = circle(np.array(plant.fmu.getReal(vr_x)), 0.1, 0.0)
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


def start_position(plant_params):
    """The plant's tip position at q_start."""
    probe = cosim.Slave(PLANT, "probe", plant_params)
    try:
        probe.fmu.enterInitializationMode()
        probe.fmu.exitInitializationMode()
        return np.array(probe.fmu.getReal(probe.vrs("x_ee")))
    finally:
        probe.close()


def metrics(name, t, e, tau_peak):
    """The table's error metrics of |x_r - x_ee| = e at times t (from the start of control)."""
    def rms(a, b):
        m = (t >= a) & (t < b)
        return float(np.sqrt(np.mean(e[m] ** 2)))
    after = (t >= T_LOAD) & (t < T_CTRL)
    return {"name": name, "before": rms(1.0, T_LOAD), "after": rms(T_LOAD, T_CTRL), "after_max": float(e[after].max()),
            "worst_second": max(rms(k, k + 1.0) for k in range(int(T_CTRL))), "tau_peak": tau_peak}


def run_case(case):
    name, cparams, pparams, dt = case
    run = cosim.cosimulate(T_EXC + T_CTRL, dt, reference=circle(start_position(pparams), 0.1, T_EXC),
                           controller_params=cparams, plant_params=pparams, controller_path=CONTROLLER,
                           plant_path=PLANT)
    t = run["t"] - T_EXC
    e = np.linalg.norm(run["x_ee"] - run["r"][:, :3], axis=1)
    q = run["y"][:, :6]
    return {**metrics(name, t, e, float(np.abs(run["tau"][t >= 0]).max())), "mode": int(run["mode"][-1]),
            "rank": int(run["rank"][-1]), "excursion": float(np.abs(q[t < 0] - q[0]).max())}


def run_baseline_case(case):
    name, exact, pparams = case
    rows = run_baseline(exact, pparams)
    return {**metrics(name, rows[:, 0], rows[:, 1], float(rows[:, 2].max())), "rank": "-", "excursion": None}


BASELINES = [
    ("computed torque, exact model, 2 kg payload", True, BASELINE_PAYLOAD),
    ("computed torque, nominal model, 2 kg payload", False, BASELINE_PAYLOAD),
]


def table(results):
    lines = ["| case | before RMS (1-6 s) | after RMS (6-16 s) | after max | worst 1-s RMS | torque peak [N m] | rank at the end | joint excursion in the excitation [rad] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['name']} | {r['before'] * 1e3:.3f} mm | {r['after'] * 1e3:.3f} mm | "
                     f"{r['after_max'] * 1e3:.3f} mm | {r['worst_second'] * 1e3:.3f} mm | {r['tau_peak']:.1f} | {r['rank']} | "
                     f"{'-' if r['excursion'] is None else format(r['excursion'], '.2f')} |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--write-docs", action="store_true")
    args = p.parse_args()
    with multiprocessing.Pool(2) as pool:
        results = pool.map(run_case, CASES) + pool.map(run_baseline_case, BASELINES)
    text = table(results)
    print(text)
    if args.write_docs:
        command = "    .venv/bin/python " + " ".join(shlex.quote(a) for a in ["scripts/ur5_scenarios.py", *sys.argv[1:]])
        splice(ROOT / "docs" / "robots.md", "ur5_scenarios", f"Measured with\n\n{command}\n\n{text}\n")


if __name__ == "__main__":
    main()
