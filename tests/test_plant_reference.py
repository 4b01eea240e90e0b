"""The plant FMU Planar2RArm against Pinocchio (an independent rigid-body implementation).

For random arms (gravity on and off, payload, friction and wall contact sometimes) the FMU in
initialization mode must report, for its start state and input torque, the same end-effector
position, contact force, joint accelerations (Pinocchio ABA), joint-torque sensor reading and
energy as Pinocchio. A second test runs 10 s of doStep and checks energy conservation.

Conventions (plant/src/dynamics.rs): M qdd + C qdot = tau + tau_grav + tau_fric + J^T f, with
tau_grav = -g_pin (Pinocchio's generalized gravity is dV/dq, the torque that holds the arm).
The sensor output tau_g is the joint torque including gravity, as thesis (5.1) uses it
(f = tau_g - tau is the exogenous torque): tau_g = tau + tau_grav + tau_fric + J^T f
= M qdd + C qdot = M qdd + nle - g_pin, where nle = rnea(q, qdot, 0) = C qdot + g_pin.
"""
import shutil

import pytest

import fmpy
import numpy as np
import pinocchio as pin
from fmpy.fmi2 import FMU2Slave

from conftest import PLANT_FMU as FMU_PATH, _require
from planar2r_urdf import planar2r_urdf

TOL = 1e-9  # |a - b| <= TOL * max(1, |b|), componentwise with the max over the vector


@pytest.fixture(scope="module")
def fmu_files():
    _require(FMU_PATH)
    md = fmpy.read_model_description(str(FMU_PATH))
    unzipdir = fmpy.extract(str(FMU_PATH))
    yield md, unzipdir
    shutil.rmtree(unzipdir, ignore_errors=True)


class Plant:
    """One FMU instance; `params` (FMU variable name -> value) are set before initialization."""

    def __init__(self, fmu_files, params, name="plant"):
        md, unzipdir = fmu_files
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.set(params)
        self.fmu.enterInitializationMode()

    def set(self, values):
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: unexpected type {v.type}")

    def get(self, *names):
        return np.array(self.fmu.getReal([self.vars[n].valueReference for n in names]))

    def close(self):
        self.fmu.exitInitializationMode()
        self.fmu.terminate()
        self.fmu.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def vec(prefix, n):
    return [f"{prefix}[{i}]" for i in range(1, n + 1)]


def fmu_params(arm, q, qd, tau):
    """FMU variable values for an arm dict (keys as in ArmParameters), state and torque."""
    p = {"payload_mass": arm["payload_mass"], "gravity": arm["gravity"],
         "coulomb_velocity": arm["coulomb_velocity"],
         "noise_std_q": 0.0, "noise_std_qdot": 0.0, "noise_std_qddot": 0.0, "noise_seed": 1}
    for key in ("link_length", "link_mass", "com_distance", "link_inertia",
                "viscous_friction", "coulomb_friction"):
        p.update(zip(vec(key, 2), arm[key]))
    p.update(zip(vec("q_start", 2), q))
    p.update(zip(vec("qdot_start", 2), qd))
    p.update(zip(vec("tau", 2), tau))
    wall = arm["wall"]
    p["wall_enabled"] = wall is not None
    if wall is not None:
        p.update(zip(vec("wall_normal", 2), wall["normal"]))
        p.update(wall_offset=wall["offset"], wall_stiffness=wall["stiffness"],
                 wall_damping=wall["damping"])
    return p


def pinocchio_reference(arm, q, qd, tau):
    """x_ee, f, qdd, tau_g, energy computed by Pinocchio (friction and contact added by hand)."""
    model = pin.buildModelFromXML(planar2r_urdf(arm["link_length"], arm["link_mass"],
                                                arm["com_distance"], arm["link_inertia"],
                                                arm["payload_mass"]))
    model.gravity.linear = np.array([0.0, -arm["gravity"], 0.0])
    data = model.createData()
    tip = model.getFrameId("tip")
    pin.forwardKinematics(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    x_ee = data.oMf[tip].translation[:2].copy()
    J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:2]
    f, v_wall = np.zeros(2), 0.0
    if arm["wall"] is not None:  # f = -n max(0, k d + c n.xdot), d = n.x - offset > 0
        w = arm["wall"]
        n = np.asarray(w["normal"]) / np.linalg.norm(w["normal"])
        d = n @ x_ee - w["offset"]
        if d > 0:
            f = -n * max(0.0, w["stiffness"] * d + w["damping"] * (n @ (J @ qd)))
            v_wall = 0.5 * w["stiffness"] * d * d
    tau_fric = (-np.asarray(arm["viscous_friction"]) * qd
                - np.asarray(arm["coulomb_friction"]) * np.tanh(qd / arm["coulomb_velocity"]))
    tau_total = tau + tau_fric + J.T @ f
    qdd = pin.aba(model, data, q, qd, tau_total)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    nle = pin.rnea(model, data, q, qd, np.zeros(2))  # C qdot + g_pin
    g_pin = pin.computeGeneralizedGravity(model, data, q)
    assert np.allclose(M @ qdd + nle, tau_total, rtol=1e-12, atol=1e-10)  # Pinocchio self-check
    energy = (pin.computeKineticEnergy(model, data, q, qd)
              + pin.computePotentialEnergy(model, data, q) + v_wall)
    return dict(x_ee=x_ee, f=f, qdd=qdd, tau_g=M @ qdd + nle - g_pin, energy=energy)


def random_case(seed):
    """Deterministic draw: arm, state, torque. Gravity on for odd seeds, payload for seeds
    divisible by 3, friction for seeds = 1 mod 4, a wall in contact for seeds = 2 mod 5."""
    rng = np.random.default_rng([20250611, seed])
    l = rng.uniform(0.3, 1.5, 2)
    m = rng.uniform(0.5, 3.0, 2)
    arm = dict(
        link_length=l, link_mass=m, com_distance=rng.uniform(0.1, 0.9, 2) * l,
        link_inertia=m * l**2 * rng.uniform(0.02, 0.2, 2),
        payload_mass=rng.uniform(0.1, 2.0) if seed % 3 == 0 else 0.0,
        gravity=9.81 if seed % 2 else 0.0,
        viscous_friction=rng.uniform(0.0, 2.0, 2) if seed % 4 == 1 else np.zeros(2),
        coulomb_friction=rng.uniform(0.0, 2.0, 2) if seed % 4 == 1 else np.zeros(2),
        coulomb_velocity=rng.uniform(0.01, 1.0), wall=None)
    q, qd, tau = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
    if seed % 5 == 2:  # wall plane through a point 0..5 cm behind the tip, random direction
        a = rng.uniform(0, 2 * np.pi)
        n = 2.0 * np.array([np.cos(a), np.sin(a)])  # not unit: the FMU must normalise it
        x = np.array([l[0] * np.cos(q[0]) + l[1] * np.cos(q.sum()),
                      l[0] * np.sin(q[0]) + l[1] * np.sin(q.sum())])
        arm["wall"] = dict(normal=n, offset=n @ x / 2.0 - rng.uniform(0.0, 0.05),
                           stiffness=rng.uniform(1e2, 1e4), damping=rng.uniform(0.0, 50.0))
    return arm, q, qd, tau


def assert_close(name, got, want):
    got, want = np.atleast_1d(got), np.atleast_1d(want)
    err = np.max(np.abs(got - want))
    assert err <= TOL * max(1.0, np.max(np.abs(want))), f"{name}: FMU {got} vs Pinocchio {want}"


@pytest.mark.parametrize("seed", range(50))
def test_initial_outputs_match_pinocchio(fmu_files, seed):
    arm, q, qd, tau = random_case(seed)
    ref = pinocchio_reference(arm, q, qd, tau)
    with Plant(fmu_files, fmu_params(arm, q, qd, tau), name=f"plant{seed}") as plant:
        y = plant.get(*vec("y", 6))
        out = {k: plant.get(*vec(k, 2)) for k in ("x_ee", "f", "tau_g")}
        energy = plant.get("energy")[0]
    assert np.array_equal(y[:4], np.concatenate([q, qd])), f"y[1..4] = {y[:4]} is not the start state"
    assert_close("x_ee", out["x_ee"], ref["x_ee"])
    assert_close("f", out["f"], ref["f"])
    assert_close("qddot", y[4:], ref["qdd"])
    assert_close("tau_g", out["tau_g"], ref["tau_g"])
    assert_close("energy", energy, ref["energy"])


@pytest.mark.parametrize("gravity", [0.0, 9.81])
def test_energy_conserved_over_10_s(fmu_files, gravity):
    """No torque, friction or wall: 10 s of 1 ms doSteps at the FMU's default max_substep."""
    arm = dict(link_length=[1, 1], link_mass=[1, 1], com_distance=[0.5, 0.5],
               link_inertia=[1 / 12, 1 / 12], payload_mass=0.0, gravity=gravity,
               viscous_friction=[0, 0], coulomb_friction=[0, 0], coulomb_velocity=0.01, wall=None)
    q0, qd0 = np.array([0.3, 0.8]), np.array([1.0, -2.0])
    params = fmu_params(arm, q0, qd0, [0.0, 0.0])
    md, _ = fmu_files
    default_substep = next((v.start for v in md.modelVariables if v.name == "max_substep"), None)
    plant = Plant(fmu_files, params)
    plant.fmu.exitInitializationMode()
    e0 = plant.get("energy")[0]
    assert np.isclose(e0, pinocchio_reference(arm, q0, qd0, np.zeros(2))["energy"], rtol=1e-12)
    dt, worst, t = 1e-3, 0.0, 0.0
    for k in range(10_000):
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        t = (k + 1) * dt
        worst = max(worst, abs(plant.get("energy")[0] - e0) / abs(e0))
    q_end = plant.get("y[1]", "y[2]")
    plant.fmu.terminate()
    plant.fmu.freeInstance()
    assert np.all(np.isfinite(q_end)) and np.any(q_end != q0)
    assert worst <= 1e-8, f"relative energy drift {worst:.3e} (max_substep default {default_substep})"


def test_the_wall_is_there_from_wall_time_on(fmu_files):
    """The end-effector starts 5 cm inside the wall's half-space (1e4 N/m: 500 N at rest): with
    wall_time = 0 the force is there at once; with 0.05 s the arm rests, without force, until the
    step that starts at 0.05 s, which throws it out of the wall."""
    x_start = 1.0 * np.cos(0.7) + 1.0 * np.cos(2.2)   # F(q_start) of the default arm, x

    def run(wall_time):
        plant = Plant(fmu_files, {"wall_enabled": True, "wall_offset": x_start - 0.05, "wall_time": wall_time})
        plant.fmu.exitInitializationMode()
        rows = []
        for k in range(8):
            rows.append(plant.get("f[1]", "x_ee[1]"))
            plant.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        plant.fmu.terminate()
        plant.fmu.freeInstance()
        return np.array(rows)

    assert np.isclose(run(0.0)[0, 0], -500.0)
    late = run(0.05)
    assert np.all(late[:6, 0] == 0.0) and np.allclose(late[:6, 1], x_start, atol=1e-12), late
    assert late[7, 1] < x_start - 0.01, late
