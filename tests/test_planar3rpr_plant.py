"""The plant FMU Planar3RPR (a 3-RPR planar parallel manipulator) against an independent reference.

The reference (tests/rpr_reference.py) builds the machine in Pinocchio as an open tree of the
three legs with the closure of legs 2 and 3 onto the platform as constraints, and solves the KKT
system at every evaluation; the FMU integrates the same machine in the platform's minimal
coordinates X = (p_x, p_y, phi). The two share nothing but the plant's documentation.

Sampling (the plant's convention, as on the serial plant): in initialization mode the outputs
are evaluated at the start state (x_start, xdot_start) under the input tau set then; after a
doStep they are the state at the end of the step, with qddot, tau_g, f and tau_p under the tau
held during the step, not under one set afterwards. Both are exact functions of the state the
FMU reports, so every comparison evaluates the reference at the FMU's own (x_ee, xdot_ee) and
the torque it held: no integration error enters them. Only `test_trajectory_follows_*` compares
integrated motion, with a tolerance from the reference integrator's own error.

Tolerances: |FMU - reference| <= tol * max(1, max |reference|), componentwise over a vector.
qddot agrees to 1e-6, everything else to 1e-9 (two double-precision evaluations of the same
equations on a well-conditioned machine: the measured differences are ~1e-13).
"""
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

import cosim
import rpr_reference as ref
from conftest import Unzipped

FMU_PATH = cosim.FMU_DIR / "Planar3RPR.fmu"
TOL_QDD = 1e-6
TOL = 1e-9
WORST = {}  # the largest relative differences measured, by quantity (printed with pytest -s)


@pytest.fixture(scope="module")
def rpr():
    u = Unzipped(FMU_PATH)
    yield u
    u.close()
    print("\nPlanar3RPR against the reference, largest relative differences:")
    for name, err in sorted(WORST.items()):
        print(f"  {name:>22}: {err:.1e}")


def vec(name, n):
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def fmu_values(p, tau=(0.0, 0.0, 0.0)):
    """The FMU's variable values of a reference parameter dict (every name is a plant parameter)."""
    values = {"noise_std_q": 0.0, "noise_std_qdot": 0.0, "noise_std_qddot": 0.0}
    for name, v in p.items():
        if np.ndim(v):
            values.update(zip(vec(name, len(v)), np.asarray(v, float)))
        else:
            values[name] = v
    values.update(zip(vec("tau", 3), tau))
    return values


class Plant:
    """One FMU instance in initialization mode; `values` (name -> value) set before it."""

    def __init__(self, unzipped, values, name="rpr"):
        self.vars = unzipped.vars
        self.fmu = FMU2Slave(guid=unzipped.md.guid, unzipDirectory=unzipped.dir,
                             modelIdentifier=unzipped.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.set(values)
        self.fmu.enterInitializationMode()
        self.t = 0.0
        self._outs = {n: [self.vars[v].valueReference for v in vec(n, k)]
                      for n, k in (("y", 9), ("x_ee", 3), ("xdot_ee", 3), ("tau_g", 3), ("f", 3), ("tau_p", 6),
                                   ("q_p", 6))}
        self._outs["energy"] = [self.vars["energy"].valueReference]
        self._tau = [self.vars[v].valueReference for v in vec("tau", 3)]

    def set(self, values):
        for name, value in values.items():
            v = self.vars[name]  # a KeyError names a parameter the FMU lacks
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: unexpected type {v.type}")

    def set_tau(self, tau):
        self.fmu.setReal(self._tau, [float(x) for x in tau])

    def outputs(self):
        refs = [r for n in self._outs for r in self._outs[n]]
        values = np.array(self.fmu.getReal(refs))
        out, i = {}, 0
        for n, r in self._outs.items():
            out[n] = values[i:i + len(r)]
            i += len(r)
        out["energy"] = out["energy"][0]
        return out

    def start(self):
        self.fmu.exitInitializationMode()

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def rel(got, want):
    got, want = np.atleast_1d(got), np.atleast_1d(want)
    return float(np.max(np.abs(got - want)) / max(1.0, np.max(np.abs(want))))


def check(name, got, want, tol=TOL, what=""):
    err = rel(got, want)
    WORST[name] = max(WORST.get(name, 0.0), err)
    assert err <= tol, f"{name}{what}: FMU {np.atleast_1d(got)} vs reference {np.atleast_1d(want)} (relative {err:.1e})"


def compare(out, r, what=""):
    """Every output of the FMU against the reference's evaluation `r` at the same state and tau."""
    check("q_a", out["y"][:3], r["q_a"], what=what)
    check("qdot_a", out["y"][3:6], r["qdot_a"], what=what)
    check("qddot_a", out["y"][6:], r["qddot_a"], TOL_QDD, what=what)
    check("tau_g", out["tau_g"], r["tau_c"], what=what)
    check("f", out["f"], r["f"], what=what)
    check("q_p", out["q_p"], r["q_p"], what=what)
    check("tau_p", out["tau_p"], r["tau_p"], what=what)
    check("energy", out["energy"], r["energy"], what=what)


def random_case(seed):
    """A pose within 0.1 m and 0.2 rad of home, a velocity, actuator forces, and the machine with
    gravity in the plane, a payload, active damping and passive damping, friction and stiffness;
    its inertial parameters perturbed for odd seeds, the wall in contact at E for seeds = 2 mod 3."""
    rng = np.random.default_rng([3, 2025, seed])
    X = ref.HOME + rng.uniform([-0.1, -0.1, -0.2], [0.1, 0.1, 0.2])
    Xd = rng.uniform(-0.5, 0.5, 3) * [1, 1, 2]
    tau = rng.uniform(-30, 30, 3)
    g = rng.uniform(5, 12) * ref._u(rng.uniform(0, 2 * np.pi))
    p = dict(gravity=tuple(g), payload_mass=rng.uniform(0.2, 2.0), active_damping=rng.uniform(0.5, 5.0),
             passive_damping=rng.uniform(0.05, 0.5), passive_friction=rng.uniform(0.05, 0.5),
             coulomb_velocity=rng.uniform(0.005, 0.5), passive_stiffness=rng.uniform(1.0, 30.0))
    if seed % 2:
        for name in ("cylinder_mass", "cylinder_com", "cylinder_inertia", "rod_mass", "rod_com", "rod_inertia",
                     "platform_mass", "platform_inertia"):
            p[name] = ref.DEFAULTS[name] * rng.uniform(0.5, 1.5)
    if seed % 3 == 2:
        n = 3.0 * ref._u(rng.uniform(0, 2 * np.pi))  # not unit: the FMU must normalise it
        p.update(wall_enabled=True, wall_normal=tuple(n), wall_offset=n @ X[:2] / 3.0 - rng.uniform(0.001, 0.02),
                 wall_stiffness=rng.uniform(1e2, 1e4), wall_damping=rng.uniform(0.0, 50.0))
    return ref.params(**p), X, Xd, tau


# ---------------------------------------------------------------------------------------------
# (a) accelerations and every output at the start state, in initialization mode

@pytest.mark.parametrize("seed", range(12))
def test_initial_outputs_match_the_reference(rpr, seed):
    p, X, Xd, tau = random_case(seed)
    p.update(x_start=X, xdot_start=Xd)
    plant = Plant(rpr, fmu_values(p, tau), name=f"rpr_init{seed}")
    out = plant.outputs()
    tau2 = -0.5 * tau[::-1]
    plant.set_tau(tau2)        # in initialization mode the outputs follow the current input
    out2 = plant.outputs()
    plant.start()
    plant.close()
    r = ref.forward_dynamics(p, X, Xd, tau)
    assert np.abs(r["residual"]).max() < 1e-12
    assert np.array_equal(out["x_ee"], X) and np.array_equal(out["xdot_ee"], Xd), (out["x_ee"], out["xdot_ee"])
    if p["wall_enabled"]:
        assert np.abs(r["f"]).max() > 0.1, "the case is meant to be in contact"
    compare(out, r, f" (seed {seed})")
    compare(out2, ref.forward_dynamics(p, X, Xd, tau2), f" (seed {seed}, tau set in initialization mode)")


def test_parameters_and_defaults_are_the_documented_ones(rpr):
    """Every parameter of the reference is the FMU's, with the same default."""
    for name, value in ref.DEFAULTS.items():
        names = vec(name, len(value)) if np.ndim(value) else [name]
        for n, want in zip(names, np.atleast_1d(value)):
            v = rpr.vars.get(n)
            assert v is not None and v.causality == "parameter", f"the FMU has no parameter {n}"
            got = {"true": True, "false": False}.get(str(v.start).lower(), v.start)
            assert float(got) == pytest.approx(float(want), rel=1e-15, abs=1e-15), \
                f"{n}: default {v.start}, documented {want}"


# ---------------------------------------------------------------------------------------------
# (b) along a run: the passive joints (stiffness acts away from the start pose) and the rest

def test_passive_joints_along_a_run_match_the_reference(rpr):
    """1 s of a driven run at 10 ms with gravity, payload and every friction on; after every step
    the outputs against the reference at the FMU's reported state under the torque it held."""
    p, X, Xd, _ = random_case(0)
    p.update(x_start=X, xdot_start=Xd, passive_stiffness=40.0)
    plant = Plant(rpr, fmu_values(p), name="rpr_run")
    plant.start()
    dt, moved = 0.01, 0.0
    q_p0 = plant.outputs()["q_p"]
    for k in range(100):
        tau = 40.0 * np.sin(2 * np.pi * np.array([1.3, 2.1, 0.7]) * plant.t + [0.0, 1.0, 2.0])
        plant.set_tau(tau)
        plant.step(dt)
        out = plant.outputs()
        r = ref.forward_dynamics(p, out["x_ee"], out["xdot_ee"], tau)
        compare(out, r, f" at t = {plant.t:.2f}")
        moved = max(moved, np.abs(out["q_p"] - q_p0).max())
    plant.close()
    assert moved > 0.05, f"the passive joints moved only {moved} rad: the stiffness was not exercised"


# ---------------------------------------------------------------------------------------------
# (c) energy

@pytest.mark.parametrize("gravity, stiffness", [((0.0, 0.0), 20.0), ((2.0, -9.81), 500.0)])
def test_energy_is_conserved_over_20_s(rpr, gravity, stiffness):
    """No force, damping, friction or wall; the passive springs, a payload and (in one case)
    gravity in the plane: 20 s of 10 ms steps at the FMU's default max_substep.

    The springs keep the motion within a few cm of the start (without them, or with weak ones
    under gravity, the platform falls away through large motions). The energy changes by less
    than 1e-8 of the energy of the motion, its kinetic energy at the start (the springs start
    relaxed), a stricter measure than 1e-8 of the energy itself, which under gravity is mostly
    the potential measured from the base origin (46 J against 0.15 J). Measured: 5e-13 and 1e-10;
    with gravity the drift is RK4's truncation (it falls ~h^5 with the substep)."""
    X0, Xd0 = ref.HOME + [0.03, -0.02, 0.05], np.array([0.15, -0.1, 0.4])
    p = ref.params(gravity=gravity, passive_stiffness=stiffness, payload_mass=1.0, x_start=X0, xdot_start=Xd0)
    r0 = ref.forward_dynamics(p, X0, Xd0, np.zeros(3))
    plant = Plant(rpr, fmu_values(p), name=f"rpr_energy{int(gravity[1] != 0)}")
    plant.start()
    e0 = plant.outputs()["energy"]
    check("energy", e0, r0["energy"])
    worst, span = 0.0, np.zeros(3)
    vr_e = plant._outs["energy"]
    for k in range(2000):
        plant.step(0.01)
        worst = max(worst, abs(plant.fmu.getReal(vr_e)[0] - e0))
        if k % 10 == 9:
            span = np.maximum(span, np.abs(plant.outputs()["x_ee"] - X0))
    plant.close()
    assert 0.01 < span.max() < 0.2, f"the platform's excursion {span} is not the small oscillation meant"
    drift = worst / r0["kinetic"]
    WORST[f"energy drift g={gravity[1]}"] = drift
    assert r0["kinetic"] <= abs(e0) + 1e-12
    assert drift < 1e-8, f"energy changed by {worst:.3e} J, {drift:.2e} of the kinetic energy {r0['kinetic']:.3f} J"


# ---------------------------------------------------------------------------------------------
# (d) the sensor tau_g against thesis (5.36)-(5.37)

def test_tau_g_is_tau_minus_ba_t_bp_inv_t_tau_p_along_a_run(rpr):
    """No gravity, wall or active friction; passive damping, friction and stiffness on: the
    sensed tau_g = tau - B_a^T B_p^{-T} tau_p with the reference's B of (5.29) at the FMU's pose,
    the torque held and the FMU's tau_p. The outputs do not change when the next torque is set
    (no direct feedthrough outside initialization mode)."""
    X0 = ref.HOME + [-0.02, 0.03, -0.05]
    p = ref.params(passive_damping=0.4, passive_friction=0.3, coulomb_velocity=0.05, passive_stiffness=25.0,
                   payload_mass=0.5, x_start=X0, xdot_start=(0.1, 0.05, -0.2))
    plant = Plant(rpr, fmu_values(p), name="rpr_tau_g")
    plant.start()
    tau_p_max = 0.0
    for k in range(200):
        tau = 30.0 * np.sin(2 * np.pi * np.array([0.9, 1.7, 1.1]) * plant.t + [0.5, 0.0, 2.5])
        plant.set_tau(tau)
        plant.step(0.01)
        out = plant.outputs()
        check("tau_g (5.36)", out["tau_g"], ref.tau_c_from_b(p, out["x_ee"], tau, out["tau_p"]),
              what=f" at t = {plant.t:.2f}")
        tau_p_max = max(tau_p_max, np.abs(out["tau_p"]).max())
        plant.set_tau(-tau)
        again = plant.outputs()
        assert all(np.array_equal(again[n], out[n]) for n in out), "an output changed when tau was set after the step"
    plant.close()
    assert tau_p_max > 1.0, f"tau_p stayed below {tau_p_max} N m: (5.36)'s passive term was not exercised"


# ---------------------------------------------------------------------------------------------
# (e) the load change

def test_the_load_change_takes_effect_at_load_time(rpr):
    """load_time 0.3 s, load_factor 2.5, under gravity with a payload: qddot after every 10 ms step
    is that of the machine as it was before load_time (steps ending by then) and of the loaded one
    (platform and payload 2.5 times heavier) from the step starting at load_time on; the two differ."""
    X0 = ref.HOME + [0.02, 0.01, 0.03]
    p = ref.params(gravity=(0.0, -9.81), payload_mass=1.0, load_time=0.3, load_factor=2.5, x_start=X0)
    tau = np.array([20.0, 25.0, 30.0])
    plant = Plant(rpr, fmu_values(p, tau), name="rpr_load")
    plant.start()
    gap = np.inf
    for k in range(50):
        plant.step(0.01)
        out = plant.outputs()
        before = ref.forward_dynamics(p, out["x_ee"], out["xdot_ee"], tau, loaded=False)
        after = ref.forward_dynamics(p, out["x_ee"], out["xdot_ee"], tau, loaded=True)
        loaded = plant.t - 0.01 >= p["load_time"] - 1e-9   # the step started at or after load_time
        want, other = (after, before) if loaded else (before, after)
        what = f" at t = {plant.t:.2f} ({'after' if loaded else 'before'} the load change)"
        check("qddot_a (load)", out["y"][6:], want["qddot_a"], TOL_QDD, what=what)
        check("tau_g (load)", out["tau_g"], want["tau_c"], what=what)
        gap = min(gap, rel(want["qddot_a"], other["qddot_a"]))
    plant.close()
    assert gap > 1e-3, f"the load change hardly changes qddot ({gap:.1e}): the test cannot see it"


# ---------------------------------------------------------------------------------------------
# the motion itself, and the reference's own consistency

def test_trajectory_follows_the_reference_integration(rpr):
    """0.3 s of a driven run (forces held over 10 ms steps; gravity, payload, every friction and
    the springs on) integrated by the reference (RK4 at 1 ms on the KKT dynamics in minimal
    coordinates; its own error estimated from the same run at 2 ms, err(h) ~ |x(2h) - x(h)| / 15)
    and by the FMU at its default max_substep."""
    p, X, Xd, _ = random_case(0)
    p.update(x_start=X, xdot_start=Xd)
    plant = Plant(rpr, fmu_values(p), name="rpr_traj")
    plant.start()
    Xr, Xdr, X2, Xd2, worst, own = X.copy(), Xd.copy(), X.copy(), Xd.copy(), 0.0, 0.0
    for k in range(30):
        tau = 20.0 * np.sin(2 * np.pi * np.array([2.0, 3.0, 1.5]) * plant.t + [0, 1, 2])
        plant.set_tau(tau)
        plant.step(0.01)
        Xr, Xdr = ref.rk4(p, Xr, Xdr, tau, 1e-3, 10)
        X2, Xd2 = ref.rk4(p, X2, Xd2, tau, 2e-3, 5)
        out = plant.outputs()
        worst = max(worst, rel(np.concatenate([out["x_ee"], out["xdot_ee"]]), np.concatenate([Xr, Xdr])))
        own = max(own, rel(np.concatenate([X2, Xd2]), np.concatenate([Xr, Xdr])) / 15)
    plant.close()
    assert np.abs(Xr - X).max() > 0.01, "the platform hardly moved"
    WORST["trajectory (x, xdot)"] = worst
    WORST["trajectory, reference's own"] = own
    assert own < 1e-8, f"the reference's integration error {own:.1e} is too large for the comparison"
    assert worst <= 2 * own + 1e-10, \
        f"FMU and reference trajectories differ by {worst:.1e}: more than the reference's own error ~{own:.0e}"


def test_reference_is_self_consistent():
    """Closure, G = -B of (5.29), finite-difference Lagrange equations, tau_c three ways, energy."""
    ref.self_check(verbose=False)
