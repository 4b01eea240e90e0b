"""The model-based baselines (scripts/baselines.py) on the plant FMU Planar2RArm.

1. Their numpy dynamics (M, C, gravity, friction, kinematics) are the plant's: in initialization
   mode the FMU reports qddot and the joint-torque sensor for its start state under the current
   torque, and one doStep agrees with a numpy RK4 of the same substeps.
2. Closed-loop figures against the published results of the numpy prototype the baselines come
   from (not part of this repository, docs/design.md; 12 s of control at dt = 10 ms). The
   prototype samples the error after each step (x and r at t_{k+1}); the harness records rows at t_k before the step.
   Each run below lasts 12 s + dt so that both are available: the harness figure (printed, with
   a bound) and the prototype-aligned one, which must equal the prototype's table.

Run with `-s` to see the measured figures.
"""
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from baselines import (NOMINAL, PLANT_DEFAULTS, Q0, TAU_MAX, XC, ArmModel, bang_sine_reference,  # noqa: E402
                       circle_reference, format_metrics, heavy_link2, joint_pd_dls_ik, metrics,
                       prototype_alignment, run_baseline)

DT = 0.01
T_CTRL = 12.0
RUN = T_CTRL + DT   # one extra row for the prototype-aligned view


# ---------------------------------------------------------------- the model against the FMU
class InitPlant:
    """A plant instance in initialization mode with the given parameters."""

    def __init__(self, fmu, params, name):
        self.fmu_files = fmu
        self.fmu = FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.dir,
                             modelIdentifier=fmu.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in params.items():
            self.fmu.setReal([fmu.vr(k)], [float(v)])
        self.fmu.enterInitializationMode()

    def get(self, name, n):
        return np.array(self.fmu.getReal([self.fmu_files.vr(f"{name}[{k}]") for k in range(1, n + 1)]))

    def set_tau(self, tau):
        self.fmu.setReal([self.fmu_files.vr("tau[1]"), self.fmu_files.vr("tau[2]")], list(map(float, tau)))

    def close(self):
        self.fmu.freeInstance()   # allowed in every state (fmi2Terminate is not, in initialization mode)


def random_params(rng):
    l = rng.uniform(0.3, 1.5, 2)
    m = rng.uniform(0.5, 3.0, 2)
    c = rng.uniform(0.1, 0.9, 2) * l
    inertia = m * l * l * rng.uniform(0.02, 0.2, 2)
    p = {}
    for name, v in (("link_length", l), ("link_mass", m), ("com_distance", c), ("link_inertia", inertia),
                    ("viscous_friction", rng.uniform(0.0, 2.0, 2) * (rng.uniform() < 0.5)),
                    ("coulomb_friction", rng.uniform(0.0, 2.0, 2) * (rng.uniform() < 0.5))):
        p[f"{name}[1]"], p[f"{name}[2]"] = v
    p["payload_mass"] = rng.uniform(0.0, 2.0) if rng.uniform() < 0.5 else 0.0
    p["gravity"] = 9.81 if rng.uniform() < 0.5 else 0.0
    p["coulomb_velocity"] = rng.uniform(0.01, 1.0)
    return p


def test_parameter_defaults_are_the_fmus(plant_fmu):
    for name, value in PLANT_DEFAULTS.items():
        assert float(plant_fmu.vars[name].start) == pytest.approx(value, rel=1e-15), name
    # and the default model is the nominal (thesis) arm
    assert ArmModel.from_params({}) == NOMINAL


def test_dynamics_match_the_plant_in_initialization_mode(plant_fmu):
    """Random arms (payload, gravity, friction), states and torques: qddot, tau_g, x_ee.

    Both sides evaluate the same closed forms in double precision, only in another order (numpy's
    LU solve versus the plant's Cramer rule for M qdd = rhs), so they agree to about
    cond(M) eps < 1e-12 relative; 1e-10 leaves room and would still catch any wrong term (a
    missing payload moment, a sign, a factor 2 in C are O(1) relative)."""
    rng = np.random.default_rng(20240611)
    worst = dict(qdd=0.0, tau_g=0.0, x=0.0)
    for case in range(60):
        p = random_params(rng)
        q, qd, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        if case < 5:   # from rest, nominal arm: qddot = M^-1 tau exactly
            p, qd = {}, np.zeros(2)
        params = {**p, "q_start[1]": q[0], "q_start[2]": q[1], "qdot_start[1]": qd[0], "qdot_start[2]": qd[1]}
        plant = InitPlant(plant_fmu, params, f"dyn{case}")
        try:
            plant.set_tau(tau)
            y, tau_g, x_ee = plant.get("y", 6), plant.get("tau_g", 2), plant.get("x_ee", 2)
        finally:
            plant.close()
        model = ArmModel.from_params(p)
        np.testing.assert_array_equal(y[:4], np.concatenate([q, qd]))
        qdd = model.acceleration(q, qd, tau)
        if case < 5:
            np.testing.assert_allclose(qdd, np.linalg.solve(model.mass(q), tau), rtol=1e-12, atol=1e-12)
        sensor = model.mass(q) @ qdd + model.coriolis(q, qd)     # = tau + tau_grav + tau_fric
        for key, ours, theirs in (("qdd", qdd, y[4:]), ("tau_g", sensor, tau_g), ("x", model.fk(q), x_ee)):
            err = np.abs(ours - theirs).max() / max(1.0, np.abs(theirs).max())
            worst[key] = max(worst[key], err)
            assert err <= 1e-10, (case, key, ours, theirs, p)
        np.testing.assert_allclose(tau + model.gravity_torque(q) + model.friction_torque(qd), tau_g,
                                   rtol=1e-10, atol=1e-10)
        # C(q, qdot) qdot from the Christoffel matrix, and Mdot - 2C skew-symmetric
        np.testing.assert_allclose(model.coriolis_matrix(q, qd) @ qd, model.coriolis(q, qd), rtol=1e-12, atol=1e-12)
        e = 1e-6
        mdot = (model.mass(q + e * qd) - model.mass(q - e * qd)) / (2 * e)
        s = mdot - 2 * model.coriolis_matrix(q, qd)
        assert np.abs(s + s.T).max() <= 1e-7 * max(1.0, np.abs(mdot).max())
        # Jdot = dJ/dt by central differences
        jd = (model.jacobian(q + e * qd) - model.jacobian(q - e * qd)) / (2 * e)
        np.testing.assert_allclose(model.jacobian_dot(q, qd), jd, rtol=1e-6, atol=1e-7)
    print(f"\nmodel vs plant FMU, 60 random arms/states: max relative difference "
          f"qddot {worst['qdd']:.1e}, tau_g {worst['tau_g']:.1e}, x_ee {worst['x']:.1e}")


def rk4(model, q, qd, tau, dt, h):
    n = int(round(dt / h))
    s = np.concatenate([q, qd])
    f = lambda s: np.concatenate([s[2:], model.acceleration(s[:2], s[2:], tau)])  # noqa: E731
    for _ in range(n):
        k1 = f(s)
        k2 = f(s + 0.5 * h * k1)
        k3 = f(s + 0.5 * h * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s[:2], s[2:]


def test_one_step_from_rest_matches_numpy_rk4(plant_fmu):
    """A known torque for one 10 ms step from rest (heavy arm with payload and gravity): the
    plant's q, qdot equal 100 numpy RK4 substeps of 0.1 ms of the model (same scheme, rounding
    only: < 1e-12 observed; 1e-9 asserted), and y's qddot is the model's acceleration at the
    new state under the held torque."""
    p = {**heavy_link2(3.0), "payload_mass": 0.5, "gravity": 9.81, "viscous_friction[1]": 0.2}
    model = ArmModel.from_params(p)
    tau = np.array([7.0, -3.0])
    plant = InitPlant(plant_fmu, p, "one_step")
    try:
        plant.set_tau(tau)
        plant.fmu.exitInitializationMode()
        plant.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=DT)
        y = plant.get("y", 6)
    finally:
        plant.close()
    q1, qd1 = rk4(model, Q0, np.zeros(2), tau, DT, 1e-4)
    np.testing.assert_allclose(y[:2], q1, rtol=0, atol=1e-9)
    np.testing.assert_allclose(y[2:4], qd1, rtol=0, atol=1e-9)
    np.testing.assert_allclose(y[4:], model.acceleration(y[:2], y[2:4], tau), rtol=1e-10, atol=1e-10)
    # to first order the step is qdd0 dt: a check of the model that does not share the integrator
    qdd0 = model.acceleration(Q0, np.zeros(2), tau)
    np.testing.assert_allclose(y[2:4], qdd0 * DT, rtol=0.05)
    print(f"\none step from rest: |q - q_rk4| = {np.abs(y[:2] - q1).max():.1e} rad")


# ---------------------------------------------------------------- references and harness
def test_references_are_consistent():
    e = 1e-6
    for ref in (circle_reference(t_start=1.0), bang_sine_reference(t_start=1.0)):
        np.testing.assert_array_equal(ref(0.5), np.concatenate([XC, np.zeros(4)]))   # holds x_c before t_start
        for t in np.linspace(1.3, 9.7, 23):   # none within 1e-2 s of a square-wave jump (1, 3, 5, ... s)
            d = (ref(t + e) - ref(t - e)) / (2 * e)
            np.testing.assert_allclose(d[:4], ref(t)[2:], atol=1e-6)
    c = circle_reference()
    np.testing.assert_allclose(c(0.0)[:2], XC, atol=1e-15)                 # starts at the centre point
    np.testing.assert_allclose(c(4.0)[:2], XC + [-0.2, 0.0], atol=1e-12)    # half a period: 2 A away
    b = bang_sine_reference()
    assert b(0.5)[0] == pytest.approx(XC[0] + 0.1) and b(2.5)[0] == pytest.approx(XC[0] - 0.1)
    np.testing.assert_allclose(XC, [0.1763, 1.4527], atol=1e-4)            # the prototype's centre point


def test_joint_pd_gains_are_the_prototypes():
    c = joint_pd_dls_ik()
    np.testing.assert_allclose(c.kp, [695, 133], atol=0.5)      # the prototype's (695, 133) N m/rad
    np.testing.assert_allclose(c.kd, [69.5, 13.3], atol=0.05)   # (69.5, 13.3) N m s/rad


def test_harness_rows_and_saturation():
    hold = circle_reference(t_start=1e9)
    run = run_baseline("osc", hold, 0.5, DT, {})
    assert run["t"].shape == (50,) and run["y"].shape == (50, 6) and run["tau"].shape == (50, 2)
    np.testing.assert_allclose(run["t"], np.arange(50) * DT)
    np.testing.assert_array_equal(run["y"][0, :2], Q0)
    np.testing.assert_array_equal(run["r"][0], hold(0.0))
    m = metrics(run)
    assert m["rms"] < 1e-12 and m["tau_max"] < 1e-9 and not m["diverged"]   # at rest on the reference
    # a 1 m jump saturates both joints at tau_max at the first step
    far = lambda t: np.concatenate([XC + [0.5, -0.8], np.zeros(4)])  # noqa: E731
    run = run_baseline("osc", far, 0.05, DT, {})
    assert np.abs(run["tau"]).max() == TAU_MAX
    # metrics flags divergence from q_start
    fake = dict(t=np.arange(3) * DT, y=np.zeros((3, 6)), x_ee=np.zeros((3, 2)), r=np.zeros((3, 6)),
                tau=np.zeros((3, 2)), q_start=Q0)
    fake["y"][:, :2] = Q0
    assert not metrics(fake)["diverged"]
    fake["y"][2, 1] = Q0[1] + 1.6
    m = metrics(fake)
    assert m["diverged"] and m["t_diverged"] == pytest.approx(2 * DT)
    fake["y"][2, 1] = np.nan
    assert metrics(fake)["diverged"]


def test_reference_start_time_holds_then_tracks():
    run = run_baseline("osc", circle_reference(t_start=1.0), 3.0, DT, {})
    before = metrics(run)
    m = metrics(run, t0=1.0)
    assert np.linalg.norm(run["x_ee"][run["t"] < 1.0] - XC, axis=1).max() < 1e-12
    # the circle starts with a velocity step (A w = 79 mm/s) from rest: a short transient, over 2 s
    assert m["rms"] < 0.5e-3 and before["rms"] < m["rms"]


# ---------------------------------------------------------------- closed loop vs the prototype
def _run(name, ref, plant=None, model=None, tau_max=TAU_MAX):
    return run_baseline(name, ref, RUN, DT, plant or {}, model, tau_max=tau_max)


def _report(label, run, settled=None):
    """Harness metrics over t in [0, 12 s) and the prototype-aligned ones over (0, 12 s]."""
    rows = ("t", "y", "x_ee", "r", "tau")
    harness = metrics({**run, **{k: run[k][:-1] for k in rows}}, settled=settled)
    proto = metrics(prototype_alignment(run), settled=settled)
    print("\n" + format_metrics(label + " [harness]", harness) + "\n" + format_metrics(label + " [prototype-aligned]", proto))
    return harness, proto


def _proto(value_mm, table_mm, rel=1e-3):
    """The prototype's table rounds to 0.01 mm; it integrates with one RK4 step per 10 ms, the
    plant with 100 substeps (a relative difference measured below 2e-5 here): allow half a unit
    of the last digit plus 1e-3 relative."""
    return abs(value_mm - table_mm) <= 0.005 + rel * table_mm + 1e-9


def test_osc_exact_model_tracks_the_circle():
    h, p = _report("circle | OSC exact model", _run("osc", circle_reference()))
    # prototype: 0.10 mm RMS, 1.2 mm max, tau peak 2.8 N m. The error is the sampled-data lag of
    # a 10 ms zero-order hold under wn = 20 rad/s; 0.2 mm is twice the prototype's figure.
    assert not h["diverged"] and h["rms"] <= 0.2e-3
    assert _proto(1e3 * p["rms"], 0.10) and abs(1e3 * p["max"] - 1.2) <= 0.05 + 1e-3
    assert abs(p["tau_max"] - 2.8) <= 0.05 + 1e-3


def test_joint_pd_dls_ik_tracks_the_circle():
    h, p = _report("circle | joint PD + DLS IK", _run("jpd", circle_reference(), model="nominal"))
    # prototype: 0.19 mm RMS, 0.5 mm max, tau peak 4.4 N m; bound: twice the prototype's figure
    assert not h["diverged"] and h["rms"] <= 0.4e-3
    assert _proto(1e3 * p["rms"], 0.19)
    assert abs(p["tau_max"] - 4.4) <= 0.05 + 1e-3


def test_bang_sine_with_exact_osc_and_joint_pd():
    h, p = _report("bangsine | OSC exact model", _run("osc", bang_sine_reference()), settled=2.0)
    # prototype: 33.62 mm RMS (its results table), max 200 mm (the 0.2 m jumps), settled 0.00,
    # tau peak 91.7 N m. The harness figure lacks the prototype's last sample (a fresh 0.2 m jump
    # at t = 12 s) and has its t = 0 sample (0.1 m): 33.2 mm.
    assert not h["diverged"] and 32e-3 <= h["rms"] <= 35e-3 and h["rms_settled"] < 0.01e-3
    assert _proto(1e3 * p["rms"], 33.62) and abs(p["tau_max"] - 91.7) <= 0.1
    h, p = _report("bangsine | joint PD + DLS IK", _run("jpd", bang_sine_reference(), model="nominal"), settled=2.0)
    # prototype: 35.71 mm RMS, settled 0.33 mm, tau peak 82.9 N m
    assert not h["diverged"] and 34e-3 <= h["rms"] <= 37e-3
    assert _proto(1e3 * p["rms"], 35.71) and _proto(1e3 * p["rms_settled"], 0.33)


@pytest.mark.parametrize("kind", ["circle", "bangsine"])
def test_heavy_second_link(kind):
    """Nominal-model OSC and joint PD on plants whose second link is 2, 3 and 5 times heavier
    (uniform rod: inertia m l^2 / 12). m2 = 5 is the prototype's heavy case; 2 and 3 are new and
    are only reported, with the error growing with the model mismatch."""
    ref = circle_reference() if kind == "circle" else bang_sine_reference()
    settled = 2.0 if kind == "bangsine" else None
    rms = {}
    for m2 in (1.0, 2.0, 3.0, 5.0):
        plant = heavy_link2(m2)
        h, p = _report(f"{kind} | OSC nominal model, plant m2 = {m2:g}", _run("osc", ref, plant, "nominal"), settled)
        hj, pj = _report(f"{kind} | joint PD + DLS IK, plant m2 = {m2:g}", _run("jpd", ref, plant, "nominal"), settled)
        assert not h["diverged"] and not hj["diverged"]
        rms[m2] = (h["rms"], hj["rms"], p, pj)
    for j in (0, 1):
        assert rms[1.0][j] < rms[2.0][j] < rms[3.0][j] < rms[5.0][j]
    p, pj = rms[5.0][2], rms[5.0][3]
    if kind == "circle":   # prototype: OSC nominal on heavy 0.76 mm, joint PD heavy 0.89 mm
        assert _proto(1e3 * p["rms"], 0.76) and _proto(1e3 * pj["rms"], 0.89)
    else:                  # 44.55 (settled 2.10) and 51.96 (settled 4.54) mm
        assert _proto(1e3 * p["rms"], 44.55) and _proto(1e3 * p["rms_settled"], 2.10)
        assert _proto(1e3 * pj["rms"], 51.96) and _proto(1e3 * pj["rms_settled"], 4.54)


def test_nominal_osc_with_a_payload():
    """A point payload at the end-effector (the plant's payload_mass), nominal-model OSC: reported."""
    prev = 0.0
    for mp in (0.0, 0.5, 1.0):
        for kind, ref, settled in (("circle", circle_reference(), None), ("bangsine", bang_sine_reference(), 2.0)):
            h, _ = _report(f"{kind} | OSC nominal model, payload {mp:g} kg",
                           _run("osc", ref, {"payload_mass": mp}, "nominal"), settled)
            assert not h["diverged"]
            if kind == "circle":
                assert h["rms"] > prev
                prev = h["rms"]


def test_exact_osc_compensates_gravity_payload_and_friction():
    """Not in the prototype (no gravity or friction there): the exact model's gravity and friction
    terms make the OSC track as on the bare arm; the nominal model leaves a static offset."""
    plant = {"gravity": 9.81, "payload_mass": 0.5, "viscous_friction[1]": 0.3, "coulomb_friction[2]": 0.5}
    h, _ = _report("circle | OSC exact model, gravity + payload + friction", _run("osc", circle_reference(), plant))
    hn, _ = _report("circle | OSC nominal model, gravity + payload + friction",
                    _run("osc", circle_reference(), plant, "nominal"))
    assert h["rms"] <= 0.2e-3 and hn["rms"] > 10e-3 and not hn["diverged"]


def test_exact_osc_on_the_heavy_plant():
    """With its own (heavy) model the OSC tracks exactly as on the nominal arm: the prototype's
    33.62 mm and 389 N m peak without a torque limit; at tau_max = 200 N m the peaks of the 0.2 m
    jumps saturate (reported)."""
    plant = heavy_link2(5.0)
    _, p = _report("bangsine | OSC exact model, m2 = 5, no torque limit",
                   _run("osc", bang_sine_reference(), plant, None, tau_max=None), 2.0)
    assert _proto(1e3 * p["rms"], 33.62) and abs(p["tau_max"] - 389) <= 1.0
    for m2 in (2.0, 3.0, 5.0):
        h, _ = _report(f"bangsine | OSC exact model, m2 = {m2:g}, tau_max 200",
                       _run("osc", bang_sine_reference(), heavy_link2(m2)), 2.0)
        assert not h["diverged"] and h["rms"] <= 36e-3 and h["tau_max"] <= TAU_MAX
    h, _ = _report("circle | OSC exact model, m2 = 5", _run("osc", circle_reference(), plant), None)
    assert h["rms"] <= 0.2e-3   # prototype: 0.10 mm, tau peak 10 N m
