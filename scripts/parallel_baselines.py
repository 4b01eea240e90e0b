"""Model-based computed-torque baselines for the 3-RPR planar parallel manipulator, on the plant
FMU Planar3RPR driven alone through FMPy, with the references and metrics of
scripts/parallel_scenarios.py, to compare the controller FMU MfoscPlanar3RPR with.

    .venv/bin/python scripts/parallel_baselines.py [--only KEY ...] [--timing] [--check]

The law: operational-space computed torque in the platform coordinates X = (p_x, p_y, phi),
    Xddot_d = Xddot_r + Kd (Xdot_r - Xdot) + Kp (X_r - X),   Kp = wn^2 = 400, Kd = 2 zeta wn = 40
(wn = 20 rad/s, zeta = 1 on all three coordinates, the serial arm's gains in scripts/baselines.py),
and the actuator forces tau that give Xddot_d in the model. The model is the independent Pinocchio
model tests/rpr_reference.py (open tree of the legs, loops closed by a KKT system). Its forward
dynamics is affine in tau,
    Xddot = a(X, Xdot) + Bm(X) tau,   Bm = M_X^-1 J_a^T = J_a^-1 M_a^-1,
with M_X the platform-space inertia, J_a = dq_a/dX and M_a = S^T M S = J_a^-T M_X J_a^-1 the
inertia in the active coordinates (M the tree's mass matrix, S = dq_c/dq_a the closure's velocity
map, both returned by the reference's forward_dynamics). One forward-dynamics evaluation at
tau = 0 gives a (every force but tau: velocity products, passive-joint torques, gravity, active
damping, the wall), M and S; then
    tau = M_a J_a (Xddot_d - a),
saturated at tau_max = 200 N per leg (the controller FMU's default). `check_model()` verifies Bm
and the law against forward-dynamics evaluations at tau = e_i and at the law's tau.

The passive-joint torques: by default (passive="model") the model computes them itself from the
measured (X, Xdot) with its own friction parameters, so the exact model reproduces the plant's
measured tau_p at t_k (the same formula at the same state) and the nominal model, whose passive
joints are frictionless, omits them. passive="measured" instead takes the plant's measured tau_p
at t_k (the model's own passive parameters are zeroed) and adds their generalized force
S_p^T tau_p on the active coordinates (S_p = dq_p/dq_a), the computed-torque counterpart of the
controller's fed tau_p.

Variants: "exact", the model with the plant's own parameters, the load change included (from
load_time on, the model's platform is load_factor times heavier, as the plant's, with the plant's
own test t >= load_time - 1e-9 at each communication point); "nominal", the model with the
default parameters whatever the plant (a plant whose platform doubles its mass at load_time, or
whose passive joints carry LOADED_JOINTS' friction and damping, against a model of the default
robot with frictionless joints).

Sampling as the controller FMU's (scripts/cosim.py): at each communication point t_k read the
plant's outputs x_ee, xdot_ee (the state the model needs; the plant reports the platform pose
itself, so no forward kinematics of the closed chain is solved), y and tau_p at t_k, compute tau_k
from r(t_k), set it, doStep(t_k, dt): the plant holds tau_k over [t_k, t_k + dt).

Timing: the plant starts from rest at HOME at t = 0 and the baseline runs from t = 0 on the very
reference of parallel_scenarios.run_case (circle(T_EXC) or turn(T_EXC), which holds HOME with zero
velocity until T_EXC), for T_EXC + T_CTRL = 23 s: before T_EXC it regulates HOME (where the plant
rests, so tau stays ~0), from T_EXC it tracks. metrics(run, dt) with its default t0 = T_EXC then
measures the same window, and the plant parameters (load_time = T_EXC + 4 s) are those of
parallel_scenarios.CASES unchanged. On the circle that window opens with the reference's velocity
step (0 to v0 = 0.1 m * 2 pi / 8 s = 79 mm/s at T_EXC): the exact model's error is then about
the critically damped response v0 t exp(-wn t), which peaks at v0 / (e wn) = 1.4 mm and makes
RMS ~ v0 / sqrt(4 wn^3 T_CTRL) = 0.13 mm over the window by itself; the tracking that follows is
micrometre-level (`metrics(run, dt, T_EXC + 2)` shows it).

`run["mode"]` is 1 on every row (the baseline has no other mode); if the model cannot be evaluated
(a singular pose) or gives a non-finite force, that row gets mode 0 and the run stops there, so
metrics' `held` is False; `plant_failure` is None or (t, the plant's messages) as in cosim.
"""
import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from cosim import Slave  # noqa: E402
from parallel_scenarios import (HOME, LOADED_JOINTS, PLANT, T_CTRL, T_EXC, circle, metrics,  # noqa: E402
                                turn)
import rpr_reference as ref  # noqa: E402

TAU_MAX = 200.0   # N per leg, as the controller FMU's tau_max default
WN, ZETA = 20.0, 1.0
REFERENCES = {"circle": circle, "turn": turn}
PASSIVE_PARAMS = ("passive_damping", "passive_friction", "passive_stiffness")
_instances = itertools.count()

assert np.allclose(HOME, ref.HOME), "parallel_scenarios.HOME and the reference's home pose differ"


# ---------------------------------------------------------------- the model
def model_params(plant_params=None):
    """The reference model's parameters (rpr_reference.params) of a plant with these FMU parameters
    (FMU variable names, arrays as name[k]; the rest default). Plant-only settings (max_substep,
    noise_*) do not enter the model."""
    scalars, arrays = {}, {}
    for name, value in (plant_params or {}).items():
        base, _, index = name.partition("[")
        if base not in ref.DEFAULTS:
            continue
        if index:
            a = arrays.setdefault(base, list(np.atleast_1d(ref.DEFAULTS[base]).astype(float)))
            a[int(index.rstrip("]")) - 1] = float(value)
        else:
            scalars[base] = value
    return ref.params(**scalars, **{k: tuple(v) for k, v in arrays.items()})


def is_loaded(p, t):
    """Whether the load change has happened at t (the plant's own test at the step from t)."""
    return float(p["load_factor"]) != 1.0 and t >= float(p["load_time"]) - 1e-9


def affine_terms(p, X, Xdot, loaded=False, tau_p=None):
    """(a, M_a, J_a) of the model at (X, Xdot): Xddot = a + J_a^-1 M_a^-1 tau.

    tau_p None: the model's own passive torques are in a. Given (6, the plant's order): the model's
    passive parameters are zeroed and the generalized force S_p^T tau_p of these torques enters a."""
    if tau_p is not None:
        p = {**p, **{k: 0.0 for k in PASSIVE_PARAMS}}
    fd = ref.forward_dynamics(p, X, Xdot, np.zeros(3), loaded)
    S, M = fd["S"], fd["M"]
    Ma = S.T @ M @ S
    Ja = ref.active_jacobian(p, np.asarray(X, float))
    a = fd["Xddot"]
    if tau_p is not None:
        a = a + np.linalg.solve(Ja, np.linalg.solve(Ma, S[ref.PASSIVE].T @ np.asarray(tau_p, float)))
    return a, Ma, Ja


class ComputedTorque:
    """Operational-space computed torque on the reference model with parameters `p`."""

    def __init__(self, p, wn=WN, zeta=ZETA, passive="model"):
        if passive not in ("model", "measured"):
            raise ValueError(f"passive: 'model' or 'measured', got {passive!r}")
        self.p, self.passive = p, passive
        self.kp, self.kd = wn ** 2, 2.0 * zeta * wn

    def __call__(self, t, X, Xdot, tau_p, r):
        """tau at t from the measured pose X, velocity Xdot, passive torques tau_p and r = [X_r; Xdot_r; Xddot_r]."""
        xdd_d = r[6:9] + self.kd * (r[3:6] - Xdot) + self.kp * (r[:3] - X)
        a, Ma, Ja = affine_terms(self.p, X, Xdot, is_loaded(self.p, t),
                                 tau_p if self.passive == "measured" else None)
        return Ma @ (Ja @ (xdd_d - a))


def check_model(trials=5, seed=3):
    """The law against the reference's forward dynamics: Bm = J_a^-1 M_a^-1 against
    Xddot(e_i) - Xddot(0), and Xddot(tau) = Xddot_d at the law's tau, on the loaded plant (payload
    change and loaded passive joints on); the passive='measured' law with the model's own tau_p
    against the passive='model' one. Returns the largest relative differences."""
    rng = np.random.default_rng(seed)
    p = model_params({"load_time": 1.0, "load_factor": 2.0, **LOADED_JOINTS})
    worst = dict(Bm=0.0, law=0.0, measured=0.0)
    for _ in range(trials):
        X = HOME + rng.uniform([-0.1, -0.1, -0.2], [0.1, 0.1, 0.2])
        Xd = rng.uniform(-0.3, 0.3, 3)
        r = np.concatenate([HOME, np.zeros(6)])
        for loaded in (False, True):
            a, Ma, Ja = affine_terms(p, X, Xd, loaded)
            Bm = np.linalg.solve(Ja, np.linalg.inv(Ma))
            fd = np.column_stack([ref.xddot(p, X, Xd, e, loaded) for e in np.eye(3)]) - a[:, None]
            worst["Bm"] = max(worst["Bm"], np.abs(Bm - fd).max() / np.abs(fd).max())
            ctl = ComputedTorque(p)
            t = 2.0 if loaded else 0.0
            tau = ctl(t, X, Xd, None, r)
            want = r[6:9] + ctl.kd * (r[3:6] - Xd) + ctl.kp * (r[:3] - X)
            got = ref.xddot(p, X, Xd, tau, loaded)
            worst["law"] = max(worst["law"], np.abs(got - want).max() / max(1.0, np.abs(want).max()))
            tau_p = ref.forward_dynamics(p, X, Xd, np.zeros(3), loaded)["tau_p"]
            tau_m = ComputedTorque(p, passive="measured")(t, X, Xd, tau_p, r)
            worst["measured"] = max(worst["measured"], np.abs(tau_m - tau).max() / max(1.0, np.abs(tau).max()))
    return worst


# ---------------------------------------------------------------- the harness
def run_baseline(reference, duration, dt, plant_params=None, model="exact", *, passive="model", wn=WN,
                 zeta=ZETA, tau_max=TAU_MAX, plant_path=PLANT):
    """Computed torque on the plant FMU from rest at its start pose (HOME by default).

    reference(t) -> [X_r; Xdot_r; Xddot_r] (9,). plant_params: FMU parameters of the plant.
    model: 'exact' (the plant's own parameters), 'nominal' (the defaults) or a dict of FMU
    parameters (defaults for the rest). Returns a dict of arrays, one row per communication point
    t_k before its step: t, y, x_ee, xdot_ee, tau_p (the plant at t_k), r = reference(t_k), tau (the
    saturated force held over [t_k, t_k + dt)), mode; plant_failure (None or (t, messages)),
    model_failure (None or (t, message)), dt."""
    plant_params = dict(plant_params or {})
    if isinstance(model, str) and model == "exact":
        p = model_params(plant_params)
    elif isinstance(model, str) and model == "nominal":
        p = model_params({})
    elif isinstance(model, dict):
        p = model_params(model)
    else:
        raise ValueError(f"model: 'exact', 'nominal' or a dict of plant parameters, got {model!r}")
    law = ComputedTorque(p, wn, zeta, passive)
    plant = Slave(plant_path, f"parallel_baseline_{next(_instances)}", plant_params)
    keys = ("t", "y", "x_ee", "xdot_ee", "tau_p", "r", "tau", "mode")
    rec = {k: [] for k in keys}
    plant_failure = model_failure = None
    try:
        plant.fmu.enterInitializationMode()
        vrs = [plant.vrs("x_ee", 3), plant.vrs("xdot_ee", 3), plant.vrs("y", 9), plant.vrs("tau_p", 6)]
        vr_tau = plant.vrs("tau", 3)
        plant.fmu.exitInitializationMode()
        for k in range(int(round(duration / dt))):
            t = k * dt
            X, Xd, y, tp = (np.asarray(plant.fmu.getReal(vr), float) for vr in vrs)
            r = np.asarray(reference(t), float)
            mode = 1
            try:
                tau = np.asarray(law(t, X, Xd, tp, r), float)
                if not np.all(np.isfinite(tau)):
                    raise FloatingPointError(f"non-finite force {tau}")
            except (np.linalg.LinAlgError, FloatingPointError, ValueError) as e:
                tau, mode, model_failure = np.zeros(3), 0, (t, str(e))
            tau = np.clip(tau, -tau_max, tau_max) if tau_max is not None else tau
            for key, v in zip(keys, (t, y, X, Xd, tp, r, tau, mode)):
                rec[key].append(v)
            if model_failure is not None:
                break
            plant.fmu.setReal(vr_tau, list(tau))
            try:
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            except FMICallException:   # the plant refuses to continue (non-finite or singular state)
                plant_failure = (t, list(plant.messages))
                break
    finally:
        plant.close()
    out = {k: np.asarray(v, float) for k, v in rec.items()}
    out["mode"] = np.asarray(rec["mode"], int)
    out.update(plant_failure=plant_failure, model_failure=model_failure, dt=dt)
    return out


CASES = [
    # (key, label, reference kind, dt, plant parameters, model), mirroring parallel_scenarios.CASES
    ("circle_10ms", "circle, 10 ms, computed torque (exact = nominal)", "circle", 0.01, {}, "exact"),
    ("circle_1ms", "circle, 1 ms, computed torque (exact = nominal)", "circle", 0.001, {}, "exact"),
    ("turn_10ms", "pose, 0.3 rad turn, 10 ms, CT (exact = nominal)", "turn", 0.01, {}, "exact"),
    ("payload_10ms_exact", "circle, platform mass x2 at t = 15 s, CT exact", "circle", 0.01,
     {"load_time": T_EXC + 4.0, "load_factor": 2.0}, "exact"),
    ("payload_10ms_nominal", "circle, platform mass x2 at t = 15 s, CT nominal", "circle", 0.01,
     {"load_time": T_EXC + 4.0, "load_factor": 2.0}, "nominal"),
    ("loaded_exact", "loaded passive joints, CT exact (models tau_p)", "circle", 0.01, LOADED_JOINTS, "exact"),
    ("loaded_nominal", "loaded passive joints, CT nominal (frictionless)", "circle", 0.01, LOADED_JOINTS,
     "nominal"),
]
CASE_KEYS = [c[0] for c in CASES]


def run_baseline_case(key, **kwargs):
    """One case of CASES by key: (metrics, run), the metrics of parallel_scenarios.metrics(run, dt)
    over t >= T_EXC. kwargs go to run_baseline (passive, wn, zeta, tau_max, ...)."""
    for k, _, kind, dt, pp, model in CASES:
        if k == key:
            run = run_baseline(REFERENCES[kind](T_EXC), T_EXC + T_CTRL, dt, pp, model, **kwargs)
            return metrics(run, dt), run
    raise KeyError(f"unknown case {key!r}: one of {CASE_KEYS}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", choices=CASE_KEYS, help="case keys")
    ap.add_argument("--timing", action="store_true", help="also print each case's wall time")
    ap.add_argument("--check", action="store_true", help="first check the law against the reference model")
    args = ap.parse_args()
    if args.check:
        for name, v in check_model().items():
            print(f"check {name:>8}: {v:.1e}")
    print(f"{'case':<52} {'rms mm':>8} {'worst 1 s':>9} {'rms mrad':>9} {'worst 1 s':>9} {'peak N':>8} held"
          + ("   wall s" if args.timing else ""))
    for key, label, *_ in CASES:
        if args.only and key not in args.only:
            continue
        start = time.perf_counter()
        m, _ = run_baseline_case(key)
        wall = time.perf_counter() - start
        print(f"{label:<52} {m['rms_mm']:8.3f} {m['worst_1s_mm']:9.3f} {m['rms_mrad']:9.3f} {m['worst_1s_mrad']:9.3f} "
              f"{m['peak_force']:8.1f} {m['held']}" + (f" {wall:8.1f}" if args.timing else ""), flush=True)


if __name__ == "__main__":
    main()
