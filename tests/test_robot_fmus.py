"""FMUs of serial arms generated from their URDF (fmu-build --urdf; docs/robots.md): the UR5 pair
of the default build (MfoscUR5, UR5Arm), and a Panda pair built here from example-robot-data's
URDF with the command a user runs.

- the controller's variables are sized by the robot, name its joints and start with the
  defaults computed from the URDF's inertials (checked against Pinocchio's crba);
- the plant's qddot, joint-torque sensor and tip position equal Pinocchio's aba, rnea and frame
  placement (with gravity, a tip payload and a load added during the run) to 1e-9: the two
  evaluate the same rigid-body equations in double precision, so the difference is rounding
  amplified by the conditioning of M(q) (cond ~1e3 on the UR5's wrist);
- without friction the plant's energy is conserved (RK4 at 1 ms: drift ~ h^4);
- MfoscUR5 on UR5Arm tracks a circle under both couplings.
"""
import subprocess
import zipfile

import fmpy
import numpy as np
import pinocchio as pin
import pytest
from fmpy.validation import validate_fmu

import cosim
from conftest import ROOT, _require
from test_urdf import urdf_path
from ur5_scenarios import (BASELINES, MS, PAYLOAD, T_CTRL, T_EXC, circle, joint_model, metrics, run_baseline_case, run_case,
                           start_pose, start_position, with_payload)

UR5 = {"controller": cosim.FMU_DIR / "MfoscUR5.fmu", "plant": cosim.FMU_DIR / "UR5Arm.fmu",
       "urdf": ROOT / "tests" / "data" / "ur5_robot.urdf", "tip": "tool0"}
UR5_POSE = {**UR5, "controller": cosim.FMU_DIR / "MfoscUR5Pose.fmu"}
PANDA_Q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


@pytest.fixture(scope="module")
def panda():
    """MfoscPanda and PandaArm, built from example-robot-data's panda.urdf by the user's command."""
    urdf = urdf_path("panda_description/urdf/panda.urdf")
    # the binary the README's commands built (`cargo run` would wait for cargo's lock)
    cmd = [str(_require(ROOT / "target" / "release" / "fmu-build")), "--urdf", urdf, "--base", "panda_link0",
           "--tip", "panda_hand", "--name", "MfoscPanda", "--plant=PandaArm", "--q0", ",".join(map(str, PANDA_Q0))]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    return {"controller": cosim.FMU_DIR / "MfoscPanda.fmu", "plant": cosim.FMU_DIR / "PandaArm.fmu", "urdf": urdf,
            "tip": "panda_hand"}


def arms(panda_fixture):
    return {"ur5": UR5, "ur5_pose": UR5_POSE, "panda": panda_fixture}


@pytest.mark.parametrize("robot", ["ur5", "ur5_pose", "panda"])
def test_generated_fmus_pass_fmpy_validate(robot, panda):
    for path in (arms(panda)[robot]["controller"], arms(panda)[robot]["plant"]):
        assert validate_fmu(str(_require(path))) == [], path


def test_fmu_build_refuses_a_bad_arm_with_a_message():
    # the binary the README's commands built (`cargo run` would check the workspace six times)
    binary = str(_require(ROOT / "target" / "release" / "fmu-build"))

    def build(*args):
        return subprocess.run([binary, *args], cwd=ROOT, capture_output=True, text=True)
    urdf = str(UR5["urdf"])
    for args, says in [
        (["--urdf", urdf, "--tip", "nowhere"], 'no link named "nowhere"'),
        (["--urdf", urdf, "--tip", "tool0", "--q0", "0,1"], "--q0 has 2 values"),
        (["--urdf", urdf, "--tip", "tool0", "--name", "9lives"], "model identifier"),
        (["--urdf", urdf, "--tip", "forearm_link", "--space", "pose"], "a pose (l = 6) needs at least 6"),
        (["--urdf", urdf, "--tip", "tool0", "--space", "twist"], "position or pose"),
        (["--tip", "tool0"], "--urdf and --tip go together"),
    ]:
        out = build(*args)
        assert out.returncode != 0 and says in out.stderr, (args, out.stderr[-2000:])


def description_and_joints(path):
    """A generated FMU's model description and the joint names it lists in the description of y."""
    md = fmpy.read_model_description(str(_require(path)))
    y = next(v for v in md.modelVariables if v.name == "y[1]")
    return md, y.description.split("; joints: ")[1].split(", ")


@pytest.mark.parametrize("robot", ["ur5", "ur5_pose", "panda"])
def test_controller_is_sized_by_the_robot_and_starts_from_its_inertials(robot, panda):
    arm = arms(panda)[robot]
    md, names = description_and_joints(arm["controller"])
    n = len(names)
    assert n == (7 if robot == "panda" else 6)
    l = 6 if robot == "ur5_pose" else 3   # the tip's pose or its position
    sizes = {}
    for v in md.modelVariables:
        base = v.name.split("[")[0]
        sizes[base] = sizes.get(base, 0) + 1
    assert {k: sizes[k] for k in ("r", "y", "tau_g", "f", "tau_opt", "x", "y_pred", "tau_max", "hold_gain_scale")} == \
        {"r": 3 * l, "y": 3 * n, "tau_g": n, "f": l, "tau_opt": n, "x": 3 * l, "y_pred": 3 * n, "tau_max": n,
         "hold_gain_scale": n}
    assert "link_length" not in sizes, "the kinematics are the URDF's, fixed at build time"
    with zipfile.ZipFile(arm["controller"]) as z:
        assert z.read("resources/robot.urdf") == open(arm["urdf"], "rb").read()
    # the defaults: M_jj(q0) from Pinocchio at the plant's q_start, 5 M_jj, the URDF's effort limits
    plant = fmpy.read_model_description(str(arm["plant"]))
    start = {v.name: float(v.start) for v in md.modelVariables + plant.modelVariables if v.start is not None
             and v.type == "Real"}
    q0 = np.array([start[f"q_start[{k}]"] for k in range(1, n + 1)])
    model = joint_model(arm["urdf"], names)
    m_diag = np.diag(pin.crba(model, model.createData(), q0))
    scale = np.array([start[f"hold_gain_scale[{k}]"] for k in range(1, n + 1)])
    amplitude = np.array([start[f"excitation_amplitude[{k}]"] for k in range(1, n + 1)])
    tau_max = np.array([start[f"tau_max[{k}]"] for k in range(1, n + 1)])
    assert np.allclose(scale, m_diag, rtol=1e-12, atol=0), (scale, m_diag)
    assert np.allclose(amplitude, 5.0 * m_diag, rtol=1e-12, atol=0)
    assert np.array_equal(tau_max, model.effortLimit)


def plant_outputs(path, params, steps=0, dt=1e-3):
    """Initialize the plant with `params`, take `steps` steps of dt, return (y, tau_g, x_ee, energy)."""
    s = cosim.Slave(path, "plant-test", params)
    try:
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        energy = [s.fmu.getReal([s.vr["energy"]])[0]]
        for k in range(steps):
            s.fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            energy.append(s.fmu.getReal([s.vr["energy"]])[0])
        return (np.array(s.fmu.getReal(s.vrs("y"))), np.array(s.fmu.getReal(s.vrs("tau_g"))),
                np.array(s.fmu.getReal(s.vrs("x_ee"))), np.array(energy))
    finally:
        s.close()


def state_params(q, qd, tau=None):
    p = {f"q_start[{k + 1}]": v for k, v in enumerate(q)}
    p.update({f"qdot_start[{k + 1}]": v for k, v in enumerate(qd)})
    p.update({f"tau[{k + 1}]": v for k, v in enumerate(tau if tau is not None else np.zeros(len(q)))})
    return p


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_plant_dynamics_equal_pinocchio_aba_and_rnea(robot, panda):
    arm = arms(panda)[robot]
    _, names = description_and_joints(arm["plant"])
    n = len(names)
    model = joint_model(arm["urdf"], names)
    rng = np.random.default_rng(11)
    worst = 0.0
    for case in range(6):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-1.5, 1.5, n)
        q = np.clip(q, model.lowerPositionLimit, model.upperPositionLimit)
        tau = rng.uniform(-0.5, 0.5, n) * np.minimum(model.effortLimit, 20.0)
        gravity, payload = (9.81, 2.0) if case % 2 else (0.0, 0.0)
        y, tau_g, x_ee, _ = plant_outputs(arm["plant"], {**state_params(q, qd, tau), "gravity": gravity,
                                                          "payload_mass": payload})
        m = with_payload(model, arm["tip"], payload)
        m.gravity.linear = np.array([0.0, 0.0, -gravity])
        d = m.createData()
        qdd = pin.aba(m, d, q, qd, tau)
        m.gravity.linear = np.zeros(3)
        sensed = pin.rnea(m, m.createData(), q, qd, qdd)
        pin.framesForwardKinematics(m, d, q)
        tip = d.oMf[m.getFrameId(arm["tip"])]
        assert np.array_equal(y[:2 * n], np.concatenate([q, qd]))
        # x_ee = [p; theta]: the orientation compared as a rotation (exp(theta), pinocchio's exp3)
        assert np.linalg.norm(x_ee[3:]) <= np.pi + 1e-15
        err = max(np.abs(y[2 * n:] - qdd).max() / max(1.0, np.abs(qdd).max()),
                  np.abs(tau_g - sensed).max() / max(1.0, np.abs(sensed).max()), np.abs(x_ee[:3] - tip.translation).max(),
                  np.abs(pin.exp3(x_ee[3:]) - tip.rotation).max())
        worst = max(worst, err)
    print(f"{robot}: worst relative difference from Pinocchio {worst:.1e}")
    assert worst < 1e-9, worst


def test_a_load_added_during_the_run_is_the_payload_from_then_on():
    # the arm held at rest under gravity: before load_time its qddot is that of the bare arm, after
    # it that of the arm with load_mass at the tip
    _, names = description_and_joints(UR5["plant"])
    model = joint_model(UR5["urdf"], names)
    q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    for steps, mass in ((49, 0.0), (60, 2.0)):
        y, _, _, _ = plant_outputs(UR5["plant"], {**state_params(q, np.zeros(6)), "gravity": 9.81, "load_time": 0.05,
                                                  "load_mass": 2.0}, steps=steps)
        m = with_payload(model, UR5["tip"], mass)
        m.gravity.linear = np.array([0.0, 0.0, -9.81])
        qdd = pin.aba(m, m.createData(), y[:6], y[6:12], np.zeros(6))
        assert np.abs(y[12:] - qdd).max() < 1e-9 * np.abs(qdd).max(), (steps, y[12:], qdd)


@pytest.mark.parametrize("gravity", [0.0, 9.81])
def test_plant_conserves_energy_without_friction(gravity):
    # 2 s of free motion at 1 ms steps: RK4's drift is ~ (h w)^4 per unit time, far below 1e-6
    q = np.array([0.3, -1.0, 1.2, -1.5, -1.2, 0.4])
    _, _, _, energy = plant_outputs(UR5["plant"], {**state_params(q, [0.8, -0.5, 0.7, 1.0, -1.2, 2.0]),
                                                   "gravity": gravity}, steps=2000)
    drift = np.abs(energy - energy[0]).max() / max(abs(energy[0]), np.ptp(energy), 1.0)
    print(f"gravity {gravity}: energy {energy[0]:.6f} J, largest relative drift {drift:.1e}")
    assert drift < 1e-6, drift


@pytest.mark.parametrize("coupling", cosim.COUPLINGS)
def test_mfosc_ur5_tracks_a_circle_on_the_ur5_plant(coupling):
    # 5 s of the 5 cm circle after the 11 s of excitation; figures measured with this run: max
    # 0.66 mm in the first second (the circle starts with its full velocity), 0.006 mm from the
    # third on (0.089 mm RMS); bounds at 2-9 times those
    start = 11.0
    run = cosim.cosimulate(16.0, 0.01, reference=circle(start_position({}), 0.05, start), controller_path=_require(UR5["controller"]),
                           plant_path=UR5["plant"], coupling=coupling)
    t = run["t"]
    control = t >= start
    assert (run["mode"][control] == 1).all(), "the law ran from the end of the excitation on"
    error = np.linalg.norm(run["x_ee"][:, :3] - run["r"][:, :3], axis=1)
    first, settled = error[control & (t < start + 1.0)], error[t >= start + 2.0]
    rms = np.sqrt(np.mean(error[control] ** 2))
    print(f"{coupling}: RMS {rms * 1e3:.3f} mm, first second max {first.max() * 1e3:.2f} mm, "
          f"from 2 s on max {settled.max() * 1e3:.3f} mm, torque peak {np.abs(run['tau'][control]).max():.2f} N m")
    # not moving at all would leave 55 mm RMS on this circle
    assert rms < 0.3e-3 and first.max() < 1.5e-3 and settled.max() < 0.05e-3, (rms, first.max(), settled.max())
    assert np.abs(run["tau"][control]).max() < 10.0


@pytest.mark.parametrize("space", ["position", "pose"])
def test_the_ur5_holds_the_0_1_m_circle_through_a_2_kg_payload(space):
    # the defaults on the 0.1 m circle, 16 s of control, 2 kg at the tool after 6 s. Measured
    # (scripts/ur5_scenarios.py, docs/robots.md): position 0.009 / 0.009 mm RMS before / after
    # (0.031 mm max after); pose 0.023 / 0.024 mm (0.074 mm max) and 0.015 / 0.017 mrad. The
    # targets are 0.1 mm for the position, 0.5 mm and 1 mrad for the pose; the bounds here are
    # 4-8 times the measured figures (the orientation's max after 6 s, printed here: 0.05 mrad),
    # under the targets. With the library's W1 gain (1e4) the position loses the payload (54 mm)
    # and the pose tracks to 4.8 mm and 0.38 mrad.
    case = ("payload", {}, PAYLOAD, 0.01) + (("pose",) if space == "pose" else ())
    r = run_case(case)
    print({k: v for k, v in r.items() if k != "series"})
    assert r["mode"] == 1, r["mode"]
    if space == "position":
        assert r["before"] < 0.05e-3 and r["after"] < 0.05e-3 and r["after_max"] < 0.2e-3, r
    else:
        o = r["orientation"]
        assert r["before"] < 0.1e-3 and r["after"] < 0.1e-3 and r["after_max"] < 0.4e-3, r
        assert o["before"] < 0.1e-3 and o["after"] < 0.1e-3 and o["after_max"] < 0.4e-3, o


def test_at_1_ms_a_horizon_of_20_and_a_window_of_2000_track_the_circle():
    # 1 ms, the settings of docs/robots.md (`horizon` 20: 20 ms ahead; `window` 2000: 2 s of
    # data), 2 s of the 0.1 m circle. With the default horizon 10 it diverges
    # (scripts/ur5_scenarios.py). The predictor is refreshed every 50 samples here, not every
    # sample, which cuts the run from 204 s to 37 s (the PRBS' refreshes at 6 joints x 20 dominate):
    # measured 0.86 um RMS (0.96 um max) in the second second, 0.34 mm max in the first (the
    # velocity step); every sample gives 0.83 um (0.94 um), 0.34 mm.
    run = cosim.cosimulate(T_EXC + 2.0, 0.001, reference=circle(start_position({}), 0.1, T_EXC),
                           controller_params={**MS, "predictor_period": 50},
                           controller_path=_require(UR5["controller"]), plant_path=UR5["plant"])
    t = run["t"] - T_EXC
    e = np.linalg.norm(run["x_ee"][:, :3] - run["r"][:, :3], axis=1)
    late = t >= 1.0
    print(f"1 ms: RMS {np.sqrt(np.mean(e[late] ** 2)) * 1e6:.2f} um from 1 s on, first second max {e[t >= 0].max() * 1e3:.2f} mm")
    assert (run["mode"][t >= 0] == 1).all()
    assert e[late].max() < 0.01e-3 and e[t >= 0].max() < 1e-3


def test_the_panda_tracks_the_0_1_m_circle_with_the_same_defaults(panda):
    # a second arm, 7 joints, built by the user's command: the URDF arm defaults, no retuning.
    # Measured 0.045 / 0.034 mm RMS before / after 6 s (max 0.06 mm)
    x0 = start_pose({}, panda["plant"])
    run = cosim.cosimulate(T_EXC + T_CTRL, 0.01, reference=circle(x0[:3], 0.1, T_EXC), controller_path=panda["controller"],
                           plant_path=panda["plant"])
    t = run["t"] - T_EXC
    m = metrics("panda", t, np.linalg.norm(run["x_ee"][:, :3] - run["r"][:, :3], axis=1), 0.0)
    print(m)
    assert (run["mode"][t >= 0] == 1).all() and m["before"] < 0.1e-3 and m["after"] < 0.1e-3 and m["after_max"] < 0.2e-3, m


def test_computed_torque_baselines_on_the_ur5_plant():
    # the model-based references of the same harness (scripts/ur5_scenarios.py): the exact model
    # tracks to the integration error, the nominal one is off by the unmodelled payload's
    # inertia after 6 s (the numpy prototype: 0.0006 mm and 0.085 mm)
    exact, nominal = (run_baseline_case(b) for b in BASELINES)
    print(exact, nominal, sep="\n")
    assert exact["before"] < 1e-5 and exact["after"] < 1e-5
    assert nominal["before"] < 1e-5 and 0.05e-3 < nominal["after"] < 0.15e-3
