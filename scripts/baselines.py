"""Model-based baseline controllers for the plant FMU Planar2RArm, driven through FMPy.

Two baselines taken over from the numpy prototype the controller's defaults come from (not part
of this repository; docs/design.md), to compare the subspace H-infinity controller with:

* `osc_computed_torque(model)`: operational-space computed torque
      tau = M J^-1 (xdd_r + Kd (xd_r - xd) + Kp (x_r - x) - Jdot qdot) + C qdot - tau_grav - tau_fric,
  Kp = wn^2 = 400, Kd = 2 zeta wn = 40 (wn = 20 rad/s, zeta = 1). M, C, the gravity torque
  tau_grav = -dV/dq and the friction torque are those of `model`: the plant's own parameters
  ("exact") or the nominal arm on a heavier plant ("nominal"). The plant's default has no
  gravity and no friction, so those two terms are zero there.
* `joint_pd_dls_ik(model)`: joint PD  tau = Kp (q_des - q) + Kd (qd_des - qdot) - tau_grav,
  Kp = wn^2 diag M(Q0), Kd = 2 zeta wn diag M(Q0) at Q0 = (0.7, 1.5) of the model (nominal arm:
  (695, 133) N m/rad and (69.5, 13.3) N m s/rad), q_des from 3 damped-least-squares IK
  iterations (lambda = 0.05) warm-started from the last q_des (initially the measured q),
  qd_des = J* xd_r with J* = J^T (J J^T + lambda^2 I)^-1 at q_des. The gravity term is zero
  without gravity (the prototype had none); it is there so that the PD has no static offset
  when gravity is switched on.

Sampling as the FMU controller's (scripts/cosim.py): at communication point t_k read y_k from the
plant, compute tau_k from r(t_k) and y_k, saturate at tau_max (200 N m per joint), set it on the
plant, doStep(t_k, dt). The plant holds tau_k over [t_k, t_k + dt).

The dynamics below are plant/src/dynamics.rs in numpy (payload folded into link 2):
    M qdd + C(q, qdot) qdot = tau + tau_grav(q) + tau_fric(qdot)      (no wall modelled)
tests/test_baselines.py checks them against the FMU.

Usage as a script: `python scripts/baselines.py` prints the metrics of every baseline and scenario;
`--deepc` the DeePC peer beside the controller FMU (`--delay`: on the FMU's one-sample delay),
`--deepc-sweep` its parameter sweep,
`--deepc-solver` its sensitivity to OSQP's settings (docs/deepc.md).
"""
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cosim import PLANT_FMU, Slave  # noqa: E402

Q0 = np.array([0.7, 1.5])   # operating point = the plant's default q_start
TAU_MAX = 200.0             # N m per joint, as the FMU controller's tau_max default
DIVERGENCE_Q = 1.5          # rad: |q - q_start| beyond this counts as diverged (prototype div_q)

# The plant's parameter defaults (plant/src/variables.rs); the tests check them against the
# model description of the FMU.
PLANT_DEFAULTS = {
    "link_length[1]": 1.0, "link_length[2]": 1.0,
    "link_mass[1]": 1.0, "link_mass[2]": 1.0,
    "com_distance[1]": 0.5, "com_distance[2]": 0.5,
    "link_inertia[1]": 1.0 / 12.0, "link_inertia[2]": 1.0 / 12.0,
    "payload_mass": 0.0, "gravity": 0.0,
    "viscous_friction[1]": 0.0, "viscous_friction[2]": 0.0,
    "coulomb_friction[1]": 0.0, "coulomb_friction[2]": 0.0, "coulomb_velocity": 0.01,
    "q_start[1]": 0.7, "q_start[2]": 1.5,
    "qdot_start[1]": 0.0, "qdot_start[2]": 0.0,
}


# ---------------------------------------------------------------- the arm model
@dataclass(frozen=True)
class ArmModel:
    """Rigid planar 2R arm with a point payload at the tip, as plant/src/dynamics.rs."""
    link_length: tuple = (1.0, 1.0)
    link_mass: tuple = (1.0, 1.0)
    com_distance: tuple = (0.5, 0.5)
    link_inertia: tuple = (1.0 / 12.0, 1.0 / 12.0)
    payload_mass: float = 0.0
    gravity: float = 0.0
    viscous_friction: tuple = (0.0, 0.0)
    coulomb_friction: tuple = (0.0, 0.0)
    coulomb_velocity: float = 0.01

    @classmethod
    def from_params(cls, params=None):
        """The model of a plant with these FMU parameters (variable name -> value; the rest default)."""
        # Plant-only settings (noise, wall, max_substep, q_start, ...) do not enter the model.
        p = {**PLANT_DEFAULTS, **(params or {})}
        two = lambda name: (float(p[f"{name}[1]"]), float(p[f"{name}[2]"]))  # noqa: E731
        return cls(link_length=two("link_length"), link_mass=two("link_mass"), com_distance=two("com_distance"),
                   link_inertia=two("link_inertia"), payload_mass=float(p["payload_mass"]),
                   gravity=float(p["gravity"]), viscous_friction=two("viscous_friction"),
                   coulomb_friction=two("coulomb_friction"), coulomb_velocity=float(p["coulomb_velocity"]))

    # lumped moments with the payload folded into link 2 (dynamics.rs `moments`)
    def _moments(self):
        l1, l2 = self.link_length
        m1, m2 = self.link_mass
        c1, c2 = self.com_distance
        i1, i2 = self.link_inertia
        mp = self.payload_mass
        return dict(l1=l1, s1=m1 * c1, j1=i1 + m1 * c1 * c1, m2=m2 + mp, s2=m2 * c2 + mp * l2,
                    j2=i2 + m2 * c2 * c2 + mp * l2 * l2)

    def mass(self, q):
        """Joint-space inertia M(q)."""
        k = self._moments()
        b = k["l1"] * k["s2"] * np.cos(q[1])
        m11 = k["j1"] + k["j2"] + k["m2"] * k["l1"] ** 2 + 2.0 * b
        m12 = k["j2"] + b
        return np.array([[m11, m12], [m12, k["j2"]]])

    def coriolis_matrix(self, q, qd):
        """C(q, qdot) (Christoffel form, Mdot - 2C skew)."""
        k = self._moments()
        h = k["l1"] * k["s2"] * np.sin(q[1])
        return np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])

    def coriolis(self, q, qd):
        """C(q, qdot) qdot."""
        k = self._moments()
        h = k["l1"] * k["s2"] * np.sin(q[1])
        return np.array([-h * (2.0 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])

    def gravity_torque(self, q):
        """Generalized force of gravity ON the joints, -dV/dq (gravity along -y)."""
        k = self._moments()
        g = self.gravity
        t2 = -g * k["s2"] * np.cos(q[0] + q[1])
        return np.array([-g * (k["s1"] + k["m2"] * k["l1"]) * np.cos(q[0]) + t2, t2])

    def friction_torque(self, qd):
        """-b qdot - Fc tanh(qdot / v) per joint."""
        b, fc = np.asarray(self.viscous_friction), np.asarray(self.coulomb_friction)
        return -b * qd - fc * np.tanh(np.asarray(qd) / self.coulomb_velocity)

    def acceleration(self, q, qd, tau):
        """qdd from M qdd + C qdot = tau + tau_grav + tau_fric."""
        rhs = np.asarray(tau, float) + self.gravity_torque(q) + self.friction_torque(qd) - self.coriolis(q, qd)
        return np.linalg.solve(self.mass(q), rhs)

    def fk(self, q):
        l1, l2 = self.link_length
        return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]),
                         l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])

    def jacobian(self, q):
        l1, l2 = self.link_length
        s1, c1 = np.sin(q[0]), np.cos(q[0])
        s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])

    def jacobian_dot(self, q, qd):
        l1, l2 = self.link_length
        s1, c1 = np.sin(q[0]), np.cos(q[0])
        s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        w1, w12 = qd[0], qd[0] + qd[1]
        return np.array([[-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12],
                         [-l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12]])


NOMINAL = ArmModel()        # the thesis arm: uniform 1 m, 1 kg rods, no payload, gravity or friction
XC = NOMINAL.fk(Q0)         # operational-space centre F(Q0) = (0.1763, 1.4527) m


def heavy_link2(mass):
    """Plant parameters of the arm whose second link weighs `mass` kg (uniform rod: inertia m l^2 / 12,
    centre of mass unchanged at l / 2). mass = 5 is the prototype's heavy case."""
    l2 = PLANT_DEFAULTS["link_length[2]"]
    return {"link_mass[2]": float(mass), "link_inertia[2]": float(mass) * l2 * l2 / 12.0}


def dls(J, lam):
    """Damped-least-squares inverse J* = J^T (J J^T + lam^2 I)^-1."""
    return J.T @ np.linalg.inv(J @ J.T + lam ** 2 * np.eye(J.shape[0]))


def _as_model(model):
    if isinstance(model, ArmModel):
        return model
    if model is None or isinstance(model, str) and model == "nominal":
        return NOMINAL
    if isinstance(model, dict):
        return ArmModel.from_params(model)
    raise TypeError(f"model: an ArmModel, a dict of plant parameters or 'nominal', got {model!r}")


# ---------------------------------------------------------------- the baselines
class OSCComputedTorque:
    """Operational-space computed torque on `model` (wn = 20 rad/s, zeta = 1 by default)."""

    def __init__(self, model, wn=20.0, zeta=1.0):
        self.model = _as_model(model)
        self.kp, self.kd = wn ** 2, 2.0 * zeta * wn

    def reset(self, y0):
        pass

    def __call__(self, t, y, r):
        m = self.model
        q, qd = np.asarray(y[:2], float), np.asarray(y[2:4], float)
        J = m.jacobian(q)
        x, xd = m.fk(q), J @ qd
        a = r[4:6] + self.kd * (r[2:4] - xd) + self.kp * (r[:2] - x)
        qdd = np.linalg.solve(J, a - m.jacobian_dot(q, qd) @ qd)
        return m.mass(q) @ qdd + m.coriolis(q, qd) - m.gravity_torque(q) - m.friction_torque(qd)


class JointPDDLSIK:
    """Joint PD on a damped-least-squares IK of the position reference (gains from M(Q0) of `model`)."""

    def __init__(self, model=NOMINAL, wn=20.0, zeta=1.0, lam=0.05, iterations=3, q_op=Q0):
        self.model = _as_model(model)
        md = np.diag(self.model.mass(np.asarray(q_op, float)))
        self.kp, self.kd = wn ** 2 * md, 2.0 * zeta * wn * md
        self.lam, self.iterations = lam, iterations
        self.q_des = None

    def reset(self, y0):
        self.q_des = np.array(y0[:2], float)   # warm start from the measured configuration

    def ik(self, r):
        """(q_des, qd_des) of the reference r: `iterations` DLS steps from the last q_des (reset() first),
        qd_des = J* xd_r at q_des."""
        m = self.model
        for _ in range(self.iterations):
            self.q_des = self.q_des + dls(m.jacobian(self.q_des), self.lam) @ (r[:2] - m.fk(self.q_des))
        return self.q_des, dls(m.jacobian(self.q_des), self.lam) @ r[2:4]

    def __call__(self, t, y, r):
        m = self.model
        q, qd = np.asarray(y[:2], float), np.asarray(y[2:4], float)
        if self.q_des is None:
            self.reset(y)
        q_des, qd_des = self.ik(r)
        return self.kp * (q_des - q) + self.kd * (qd_des - qd) - m.gravity_torque(q)


def osc_computed_torque(model, wn=20.0, zeta=1.0):
    """The operational-space computed-torque baseline on `model` (ArmModel, plant-parameter dict, 'nominal')."""
    return OSCComputedTorque(model, wn, zeta)


def joint_pd_dls_ik(model=NOMINAL, wn=20.0, zeta=1.0, lam=0.05, iterations=3):
    """The joint-PD + DLS-IK baseline; gains wn^2 diag M(Q0), 2 zeta wn diag M(Q0) of `model` (nominal arm)."""
    return JointPDDLSIK(model, wn, zeta, lam, iterations)


BASELINES = {"osc": osc_computed_torque, "jpd": joint_pd_dls_ik}
ALIASES = {"osc_computed_torque": "osc", "joint_pd_dls_ik": "jpd"}


# ---------------------------------------------------------------- references
def circle_reference(x_center=XC, radius=0.1, period=8.0, t_start=0.0):
    """Circle through x_center: x = x_c + A (cos(w s) - 1, sin(w s)), s = t - t_start; x_c before t_start."""
    xc = np.asarray(x_center, float)
    w = 2 * np.pi / period

    def r(t):
        if t < t_start:
            return np.concatenate([xc, np.zeros(4)])
        s = t - t_start
        c, si = np.cos(w * s), np.sin(w * s)
        return np.array([xc[0] + radius * (c - 1), xc[1] + radius * si,
                         -radius * w * si, radius * w * c,
                         -radius * w * w * c, -radius * w * w * si])
    return r


def bang_sine_reference(x_center=XC, amplitude=0.1, period=4.0, t_start=0.0):
    """Square wave +-A on x (xd = xdd = 0; +A in the first half period), sine A sin(w s) on y, same
    period, s = t - t_start; x_center before t_start (the prototype's 'bangsine')."""
    xc = np.asarray(x_center, float)
    w = 2 * np.pi / period

    def r(t):
        if t < t_start:
            return np.concatenate([xc, np.zeros(4)])
        s = t - t_start
        sq = 1.0 if (s % period) < period / 2 else -1.0
        return np.array([xc[0] + amplitude * sq, xc[1] + amplitude * np.sin(w * s),
                         0.0, amplitude * w * np.cos(w * s),
                         0.0, -amplitude * w * w * np.sin(w * s)])
    return r


# ---------------------------------------------------------------- the harness
def _resolve_model(model_params, plant_params):
    """None or 'exact': the plant's own parameters; 'nominal': the default arm; a dict: those plant
    parameters (defaults for the rest; {} is the nominal arm); an ArmModel as is."""
    if model_params is None or isinstance(model_params, str) and model_params == "exact":
        return ArmModel.from_params(plant_params)
    return _as_model(model_params)


def run_baseline(name, reference, duration, dt=0.01, plant_params=None, model_params=None, *,
                 tau_max=TAU_MAX, plant_path=PLANT_FMU, controller=None, stop_on_divergence=True):
    """Run baseline `name` ('osc' / 'osc_computed_torque', 'jpd' / 'joint_pd_dls_ik') on the plant FMU.

    reference(t) -> [x_r; xd_r; xdd_r] (6,). plant_params: FMU parameters of the plant (dict).
    model_params: the controller's model: 'exact' (the plant's own parameters), 'nominal' (the
    default arm), a dict of plant parameters (defaults for the rest, so {} is nominal) or an ArmModel.
    Default: 'exact' for 'osc'; 'nominal' for 'jpd', whose model only sets the PD gains
    (diag M(Q0): the prototype's fixed gains), the IK kinematics and the gravity compensation.
    `controller`, if given, replaces the named baseline (an object with reset(y0) and (t, y, r) -> tau).
    Returns arrays t, y, x_ee, r, tau (one row per communication point, before the step; tau is the
    saturated torque applied over the step), q_start, dt, diverged (non-finite or |q - q_start| >
    1.5 rad seen; the run stops at that row unless stop_on_divergence=False) and t_diverged.
    """
    plant_params = dict(plant_params or {})
    if controller is None:
        key = ALIASES.get(name, name)
        if key not in BASELINES:
            raise ValueError(f"unknown baseline {name!r}: one of {sorted(BASELINES) + sorted(ALIASES)}")
        if model_params is None and key == "jpd":
            model_params = "nominal"    # the prototype's fixed gains
        controller = BASELINES[key](_resolve_model(model_params, plant_params))
    p = {**PLANT_DEFAULTS, **plant_params}
    q_start = np.array([p["q_start[1]"], p["q_start[2]"]], float)
    plant = Slave(plant_path, f"baseline_plant_{id(controller)}", plant_params)
    rec = {k: [] for k in ("t", "y", "x_ee", "r", "tau")}
    diverged, t_div = False, None
    try:
        plant.fmu.enterInitializationMode()
        vr_y, vr_xee, vr_tau = plant.vrs("y", 6), plant.vrs("x_ee", 2), plant.vrs("tau", 2)
        plant.fmu.exitInitializationMode()
        controller.reset(np.asarray(plant.fmu.getReal(vr_y)))
        n = int(round(duration / dt))
        for k in range(n):
            t = k * dt
            y = np.asarray(plant.fmu.getReal(vr_y))
            x_ee = np.asarray(plant.fmu.getReal(vr_xee))
            r = np.asarray(reference(t), float)
            tau = np.asarray(controller(t, y, r), float)
            tau = np.clip(tau, -tau_max, tau_max) if tau_max is not None else tau
            for key, v in zip(("t", "y", "x_ee", "r", "tau"), (t, y, x_ee, r, tau)):
                rec[key].append(v)
            q = y[:2]
            if not np.all(np.isfinite(y)) or not np.all(np.isfinite(tau)) \
                    or np.abs(q - q_start).max() > DIVERGENCE_Q:
                diverged, t_div = True, t
                if stop_on_divergence:
                    break
            plant.fmu.setReal(vr_tau, list(tau))
            try:
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            except Exception:   # the plant refuses a non-finite state: that is divergence
                diverged, t_div = True, t
                break
    finally:
        plant.close()
    out = {k: np.asarray(v, float) for k, v in rec.items()}
    out.update(q_start=q_start, diverged=diverged, t_diverged=t_div, dt=dt)
    return out


def metrics(run, t0=0.0, settled=None):
    """Tracking metrics of a run over t >= t0 (m, N m).

    rms, max: of the Euclidean error |x_r - x_ee|; rms_x, rms_y per axis; tau_max = max |tau|;
    diverged: non-finite or |q - q_start| > 1.5 rad anywhere (or the run stopped early), t_diverged.
    settled: the square wave's half period (2.0 s for bang-sine) -> rms_settled, max_settled over
    the prototype's window from 1.0 s after each jump to 0.15 s before the next (jumps at t0 + k settled).
    """
    t = run["t"]
    sel = t >= t0 - 1e-9
    err = run["r"][sel, :2] - run["x_ee"][sel]
    e = np.linalg.norm(err, axis=1)
    q = run["y"][:, :2]
    bad = ~np.all(np.isfinite(run["y"]), axis=1) | (np.abs(q - run.get("q_start", Q0)).max(axis=1) > DIVERGENCE_Q)
    diverged = bool(bad.any() or run.get("diverged", False))
    t_div = float(t[np.argmax(bad)]) if bad.any() else run.get("t_diverged")
    with np.errstate(invalid="ignore"):
        out = dict(rms=float(np.sqrt(np.mean(e ** 2))), max=float(e.max()),
                   rms_x=float(np.sqrt(np.mean(err[:, 0] ** 2))), rms_y=float(np.sqrt(np.mean(err[:, 1] ** 2))),
                   tau_max=float(np.abs(run["tau"][sel]).max()), diverged=diverged, t_diverged=t_div,
                   t_end=float(t[-1]))
    if settled is not None:
        phase = (t[sel] - t0) % settled
        ts = (phase > 1.0) & (phase < settled - 0.15)
        out["rms_settled"] = float(np.sqrt(np.mean(e[ts] ** 2))) if ts.any() else float("nan")
        out["max_settled"] = float(e[ts].max()) if ts.any() else float("nan")
    return out


def prototype_alignment(run):
    """The run as the prototype samples it: x and r at t_{k+1} (after the k-th step) against the
    torque tau_k, rows k = 0..K-1. Run for duration + dt to get the prototype's K rows; the
    harness convention (rows at t_k, before the step) differs by the first and last samples, which
    matters on the bang-sine reference (a 0.1 m error at t = 0 versus a 0.2 m jump at t = 12 s)."""
    out = dict(run)
    for key in ("t", "y", "x_ee", "r"):
        out[key] = run[key][1:]
    out["tau"] = run["tau"][:-1]
    return out


def format_metrics(label, m):
    s = f"{label:55s} RMS {1e3 * m['rms']:8.3f} mm  max {1e3 * m['max']:7.1f} mm"
    if "rms_settled" in m:
        s += f"  settled RMS {1e3 * m['rms_settled']:6.3f} mm"
    s += f"  tau peak {m['tau_max']:7.1f} N m"
    if m["diverged"]:
        s += f"  DIVERGED at {m['t_diverged']:.2f} s"
    return s


# ---------------------------------------------------------------- DeePC: the data-driven peer
# Regularized DeePC (Coulson, Lygeros, Doerfler 2019) on the Hankel data the controller FMU
# learns from: the FMU excites the arm with its own PRBS (the excitation phase of the same
# co-simulation), and DeePC's Hankel matrices are built from the very window of the FMU's last
# accepted predictor refresh before the PRBS ends (docs/deepc.md). Per sample one QP, solved
# with OSQP, warm-started, only its vectors updated.

def block_hankel(w, depth):
    """Block Hankel matrix of depth `depth` of the samples w (T, d): block row r is
    w[r:r + c].T, c = T - depth + 1 columns (one per window of `depth` consecutive samples)."""
    w = np.asarray(w, float)
    c = len(w) - depth + 1
    if c < 1:
        raise ValueError(f"{len(w)} samples make no Hankel column of depth {depth}")
    return np.vstack([w[r:r + c].T for r in range(depth)])


# The DeePC parameters per sample time, from the sweep of `--deepc-sweep` (docs/deepc.md).
DEEPC_TUNED = {
    0.01: dict(outputs="q_qdot", q_weight=1e9, qd_weight=0.0, r_weight=1.0, lambda_g=1.0, lambda_y=1e11),
    0.001: dict(outputs="q_qdot", q_weight=1e12, qd_weight=0.0, r_weight=1.0, lambda_g=1e-6, lambda_y=1e11),
}
OSQP_SETTINGS = dict(verbose=False, eps_abs=1e-6, eps_rel=1e-6, warm_starting=True, polishing=False, max_iter=4000)


class DeePC:
    """Regularized DeePC on data pairs (u_k, y_k) = (tau_k-1, y_k), the FMU's identification
    pairs: the torque held over the sample before y_k was measured. So at sample k, with y_k just
    read, the past is u_ini = (tau_k-t_ini .. tau_k-1), y_ini = (y_k-t_ini+1 .. y_k), and the
    future is u = (tau_k .. tau_k+N-1), y = (y_k+1 .. y_k+N): the first future input is the
    torque to apply now.

    Variables x = [g; u; y; sigma] (g: j columns; sigma: the slack on y_ini). The QP
        min  sum_s |y_s - y_ref,s|^2_Q + |u_s|^2_R + lambda_g |g|^2 + lambda_y |sigma|^2
        s.t. Up g = u_ini, Yp g = y_ini + sigma, Uf g = u, Yf g = y, |u| <= tau_max, (1^T g = 1)
    with the squared 2-norm regularizers (a QP; the paper's 1-norms are not) and, with `affine`
    (the default), the data centred on their means and the affine constraint 1^T g = 1: the
    same predictions H g, but the regularizer pulls towards the data's operating point instead
    of q = 0 rad, and OSQP converges in tens of iterations instead of thousands (docs/deepc.md).
    `outputs`: "q" (y = q) or "q_qdot" (y = [q; qdot], qd_weight on the qdot rows).
    The joint reference comes from JointPDDLSIK's IK of the operational reference at t_k
    (q_des, qd_des) and qdd_des = J* (xdd_r - Jdot qd_des), extrapolated to second order over the
    horizon (as the FMU's default reference_preview = extrapolate does in operational space).
    `delay`: compute tau_k+1 from y_k (the FMU's default one_sample_delay): the torque applied now
    is the one computed at the last sample, fixed as the first future input.
    After each call: `last` = dict(qp=seconds of the vector updates and the solve, call=seconds of
    the whole call (reference and IK included), iter, status, polish: OSQP's).
    """

    def __init__(self, u_data, y_data, t_ini, horizon, dt, *, outputs="q", q_weight=1e6, qd_weight=0.0,
                 r_weight=1e-2, lambda_g=1e-2, lambda_y=1e6, tau_max=TAU_MAX, affine=True, delay=False,
                 model=NOMINAL, settings=None):
        import osqp
        import scipy.sparse as sp

        if outputs not in ("q", "q_qdot"):
            raise ValueError(f"outputs {outputs!r}: 'q' or 'q_qdot'")
        u_data, y_data = np.asarray(u_data, float), np.asarray(y_data, float)
        self.outputs, self.dt, self.tau_max, self.delay = outputs, float(dt), float(tau_max), bool(delay)
        self.p = 2 if outputs == "q" else 4
        y_data = y_data[:, :self.p]
        self.u_data, self.y_data = u_data, y_data
        self.m = m = u_data.shape[1]
        p, ti, n = self.p, int(t_ini), int(horizon)
        self.t_ini, self.horizon = ti, n
        self.uc = u_data.mean(axis=0) if affine else np.zeros(m)
        self.yc = y_data.mean(axis=0) if affine else np.zeros(p)
        U, Y = block_hankel(u_data - self.uc, ti + n), block_hankel(y_data - self.yc, ti + n)
        self.j = j = U.shape[1]
        self.Up, self.Uf, self.Yp, self.Yf = U[:m * ti], U[m * ti:], Y[:p * ti], Y[p * ti:]
        self.q_bar = np.tile([q_weight] * 2 + [qd_weight] * (p - 2), n)       # diag of Q over the horizon
        self.weights = dict(q_weight=q_weight, qd_weight=qd_weight, r_weight=r_weight, lambda_g=lambda_g,
                            lambda_y=lambda_y, affine=affine)
        # x = [g (j); u (m n); y (p n); sigma (p ti)]
        self.iu, self.iy, self.isig = j, j + m * n, j + m * n + p * n
        nx = self.isig + p * ti
        self.P = sp.diags(2.0 * np.concatenate([np.full(j, lambda_g), np.full(m * n, r_weight), self.q_bar,
                                                np.full(p * ti, lambda_y)])).tocsc()
        eye = sp.identity
        rows = [[sp.csc_matrix(self.Up), None, None, None],
                [sp.csc_matrix(self.Yp), None, None, -eye(p * ti)],
                [sp.csc_matrix(self.Uf), -eye(m * n), None, None],
                [sp.csc_matrix(self.Yf), None, -eye(p * n), None],
                [sp.csc_matrix((m * n, j)), eye(m * n), None, None]]
        if affine:
            rows.append([sp.csc_matrix(np.ones((1, j))), None, None, None])
        self.A = sp.bmat(rows, format="csc")
        # rows: [u_ini (m ti) | y_ini (p ti) | 0 (m n + p n) | input bounds (m n) | 1 (affine)]
        self.ib = m * ti + p * ti + m * n + p * n
        u_lo, u_hi = -self.tau_max - np.tile(self.uc, n), self.tau_max - np.tile(self.uc, n)
        self.lo = np.concatenate([np.zeros(self.ib), u_lo, [1.0] if affine else []])
        self.hi = np.concatenate([np.zeros(self.ib), u_hi, [1.0] if affine else []])
        self.u_lo, self.u_hi = u_lo.copy(), u_hi.copy()
        self.qv = np.zeros(nx)
        self.solver = osqp.OSQP()
        self.settings = {**OSQP_SETTINGS, **(settings or {})}
        self.solver.setup(self.P, self.qv, self.A, self.lo, self.hi, **self.settings)
        self.ik = JointPDDLSIK(model)           # its IK only (the kinematics; its gains are not used)
        self.taus = self.ys = None
        self.next_tau = None
        self.last = {}

    def start(self, taus, ys):
        """The last t_ini samples before now: taus[s] the torque held over sample s, ys[s] the
        plant's y at s (q, qdot, ...); the IK warm-starts from the newest q."""
        self.taus = np.array(taus, float)[-self.t_ini:, :self.m]
        self.ys = np.array(ys, float)[-self.t_ini:, :self.p]
        self.ik.reset(np.asarray(ys[-1], float))
        self.next_tau = None

    def reset(self, y0):
        """Start from rest at y0 (no excitation record: the past is y0 with zero torque)."""
        y0 = np.asarray(y0, float)
        self.start(np.zeros((self.t_ini, self.m)), np.tile(y0[:max(self.p, 2)], (self.t_ini, 1)))

    def joint_reference(self, r):
        """y_ref over the horizon (n, p): the IK of r(t_k), extrapolated to t_k + s dt, s = 1..n."""
        model, lam = self.ik.model, self.ik.lam
        q_des, qd_des = self.ik.ik(r)
        qdd_des = dls(model.jacobian(q_des), lam) @ (r[4:6] - model.jacobian_dot(q_des, qd_des) @ qd_des)
        h = self.dt * np.arange(1, self.horizon + 1)[:, None]
        q = q_des + qd_des * h + 0.5 * qdd_des * h * h
        return q if self.p == 2 else np.hstack([q, qd_des + qdd_des * h])

    def solve(self, u_ini, y_ini, y_ref, first=None):
        """The QP for the past (u_ini (t_ini, m), y_ini (t_ini, p)) and y_ref (n, p); `first`: a
        first future input fixed at this value. Updates the vectors q, l, u only (warm start from
        the last solution). Returns the future inputs (n, m) and OSQP's result."""
        mt, pt = self.m * self.t_ini, self.p * self.t_ini
        b = np.concatenate([(u_ini - self.uc).ravel(), (y_ini - self.yc).ravel()])
        self.lo[:mt + pt] = b
        self.hi[:mt + pt] = b
        if first is not None:
            self.lo[self.ib:self.ib + self.m] = self.hi[self.ib:self.ib + self.m] = np.asarray(first) - self.uc
        else:
            self.lo[self.ib:self.ib + self.m] = self.u_lo[:self.m]
            self.hi[self.ib:self.ib + self.m] = self.u_hi[:self.m]
        self.qv[self.iy:self.isig] = -2.0 * self.q_bar * (np.asarray(y_ref) - self.yc).ravel()
        self.solver.update(q=self.qv, l=self.lo, u=self.hi)
        res = self.solver.solve(raise_error=False)
        u = res.x[self.iu:self.iy].reshape(self.horizon, self.m) + self.uc
        return u, res

    def __call__(self, t, y, r):
        t0 = time.perf_counter()
        if self.taus is None:
            self.reset(y)
        y = np.asarray(y, float)
        y_ini = np.vstack([self.ys[1:], y[:self.p]])
        y_ref = self.joint_reference(np.asarray(r, float))
        t1 = time.perf_counter()
        first = self.next_tau if self.delay else None
        u, res = self.solve(self.taus, y_ini, y_ref, first)
        if self.delay:
            tau = u[0] if first is None else first
            self.next_tau = np.clip(u[1], -self.tau_max, self.tau_max)
        else:
            tau = u[0]
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        t2 = time.perf_counter()
        self.taus = np.vstack([self.taus[1:], tau])
        self.ys = y_ini
        self.last = dict(qp=t2 - t1, call=t2 - t0, iter=res.info.iter, status=res.info.status_val,
                         polish=res.info.status_polish)
        return tau


class CoSimSession:
    """The controller FMU MfoscPlanar2R and the plant FMU in scripts/cosim.py's Gauss-Seidel loop
    (its _Pair: the same exchange, rows at t_k before the step), driven here so that a peer can
    take over from the FMU at the switch to control and the FMU's fmi2DoStep can be timed.

    excite(reference) runs the excitation phase (t < excitation_time) and saves both FMUs' states
    at the switch; track(...) restores them and runs the control phase with the FMU itself
    ("mfosc") or DeePC ("deepc") on the data of the excitation, so that several tracking runs
    share one excitation (the FMU states restore bit for bit)."""

    def __init__(self, dt, controller_params=None, plant_params=None, controller_path=None, plant_path=PLANT_FMU):
        from cosim import CONTROLLER_FMU, _Pair
        self.dt = float(dt)
        cparams = {"sample_time": self.dt, **(controller_params or {})}
        tag = f"{id(self)}"
        self.controller = Slave(controller_path or CONTROLLER_FMU, f"deepc_controller_{tag}", cparams)
        try:
            self.plant = Slave(plant_path, f"deepc_plant_{tag}", plant_params or {})
        except BaseException:
            self.controller.close()
            raise
        start = {v.name: v.start for v in self.controller.md.modelVariables}
        par = lambda name, conv=float: conv(cparams.get(name, start[name]))  # noqa: E731
        # the FMU's own defaults, from its model description
        self.t_switch, self.settle_time = par("excitation_time"), par("settle_time")
        self.window, self.horizon = par("window", int), par("horizon", int)
        self.tau_max = min(par("tau_max[1]"), par("tau_max[2]"))
        p = {**PLANT_DEFAULTS, **(plant_params or {})}
        self.q_start = np.array([p["q_start[1]"], p["q_start[2]"]], float)
        for s in (self.controller, self.plant):
            s.fmu.enterInitializationMode()
        self.pair = _Pair(self.controller, self.plant)
        self.k_switch = int(np.ceil(self.t_switch / self.dt - 1e-9))
        self.rec = None
        self.states = None

    def close(self):
        for s in (self.plant, self.controller):
            if self.states is not None:
                try:
                    s.fmu.freeFMUState(self.states[s is self.plant])
                except Exception:
                    pass
            s.close()
        self.states = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _row(self, rec, t, r, outputs, tau, fmu_step=np.nan, peer=None):
        for key, v in (("t", t), ("y", outputs[0]), ("x_ee", outputs[3]), ("r", r), ("tau", tau),
                       ("fmu_step", fmu_step)):
            rec[key].append(v)
        last = peer.last if peer is not None else {}
        for key in ("qp", "call", "iter", "status", "polish"):
            rec[f"deepc_{key}"].append(last.get(key, np.nan))

    @staticmethod
    def _new():
        return {k: [] for k in ("t", "y", "x_ee", "r", "tau", "fmu_step", "deepc_qp", "deepc_call", "deepc_iter",
                                "deepc_status", "deepc_polish")}

    def _fmu_sample(self, rec, k, reference, before_step=None):
        """Row k with the controller FMU: the exchange, then its doStep (timed) and the plant's;
        `before_step(k, controller, plant)` between the two, as in cosim.cosimulate."""
        t = k * self.dt
        r = np.asarray(reference(t), float)
        outputs, tau = self.pair.gauss_seidel_exchange(r)
        if before_step is not None:
            before_step(k, self.controller, self.plant)
        c = self.controller.fmu
        t0 = time.perf_counter()
        c.fmi2DoStep(c.component, t, self.dt, 1)
        step = time.perf_counter() - t0
        self._row(rec, t, r, outputs, tau, step)
        return self._plant_step(t)

    def _plant_step(self, t):
        try:
            self.plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=self.dt)
        except Exception:   # the plant refuses a non-finite state: the loop diverged
            return False
        return True

    def excite(self, reference, before_step=None):
        """The excitation phase, rows 0 .. k_switch - 1, with `reference` fed to the FMU as cosim feeds
        it (`before_step` as cosim's); then the data window and both FMUs' states at the switch."""
        self.pair.gauss_seidel_exchange(np.asarray(reference(0.0), float))
        for s in (self.controller, self.plant):
            s.fmu.exitInitializationMode()
        self.rec = self._new()
        for k in range(self.k_switch):
            if not self._fmu_sample(self.rec, k, reference, before_step):
                raise RuntimeError(f"the plant failed in the excitation at t = {k * self.dt:g} s")
        self.states = (self.controller.fmu.getFMUState(), self.plant.fmu.getFMUState())
        # the window of the FMU's last accepted refresh in the PRBS: the pairs (tau_k-1, y_k),
        # k = K - T + 1 .. K, T = 2i + j - 1, K the last sample before the PRBS ends
        # (docs/design.md, Identification; tests/test_deepc.py compares it with the FMU's dump)
        prbs_end = self.t_switch - self.settle_time
        self.k_window = int(np.ceil(prbs_end / self.dt - 1e-9)) - 1
        t_len = 2 * self.horizon + self.window - 1
        ks = np.arange(self.k_window - t_len + 1, self.k_window + 1)
        tau, y = np.asarray(self.rec["tau"]), np.asarray(self.rec["y"])
        self.u_data, self.y_data = tau[ks - 1], y[ks]
        # that window is the FMU's predictor at the switch: its age is the time since sample K + 1
        age = self.controller.fmu.getReal([self.controller.vr["predictor_age"]])[0]
        self.window_is_fmus = abs(age - (self.k_switch - self.k_window - 1) * self.dt) < 0.5 * self.dt
        return self

    def deepc(self, **params):
        """A DeePC on the excitation's window: t_ini = N = the FMU's horizon, tau_max the FMU's;
        `params`: DeePC's keywords (default DEEPC_TUNED of this dt)."""
        p = {"tau_max": self.tau_max, **DEEPC_TUNED.get(self.dt, DEEPC_TUNED[0.01]), **params}
        return DeePC(self.u_data, self.y_data, self.horizon, self.horizon, self.dt, **p)

    def track(self, peer, reference, duration, stop_on_divergence=True):
        """The control phase from the saved states, rows k_switch .. round(duration / dt) - 1: the
        FMU itself (peer "mfosc") or a DeePC (peer: a DeePC object, started on the excitation's
        last t_ini samples). Returns the whole run (the excitation's rows first) as arrays: t, y,
        x_ee, r, tau, fmu_step (s of the FMU's doStep, NaN where it did not step), deepc_qp,
        deepc_call (s), deepc_iter, deepc_status; q_start, dt, diverged, t_diverged, t_switch."""
        self.controller.fmu.setFMUState(self.states[0])
        self.plant.fmu.setFMUState(self.states[1])
        rec = self._new()
        n = int(round(duration / self.dt))
        diverged, t_div = False, None
        tau_x, y_x = np.asarray(self.rec["tau"]), np.asarray(self.rec["y"])
        if peer != "mfosc":
            k0 = self.k_switch
            peer.start(tau_x[k0 - peer.t_ini:k0], y_x[k0 - peer.t_ini:k0])
        for k in range(self.k_switch, n):
            t = k * self.dt
            if peer == "mfosc":
                ok = self._fmu_sample(rec, k, reference)
            else:
                r = np.asarray(reference(t), float)
                outputs = self.pair.plant_outputs()
                y = np.asarray(outputs[0], float)
                tau = np.clip(peer(t, y, r), -self.tau_max, self.tau_max)
                self._row(rec, t, r, outputs, tau, peer=peer)
                if not np.all(np.isfinite(y)) or not np.all(np.isfinite(tau)) \
                        or np.abs(y[:2] - self.q_start).max() > DIVERGENCE_Q:
                    diverged, t_div = True, t
                    if stop_on_divergence:
                        break
                self.pair.feed_plant(list(tau))
                ok = self._plant_step(t)
            if not ok:
                diverged, t_div = True, t
                break
        out = {}
        for key in rec:
            out[key] = np.asarray(self.rec[key] + rec[key], float)
        out.update(q_start=self.q_start, dt=self.dt, diverged=diverged, t_diverged=t_div, t_switch=self.t_switch)
        return out


def deepc_reference(kind, t_start):
    """The scenario reference `kind` (circle, bang) through F(q_start) from t_start, as
    scripts/runs.py builds it for the hinf rows of scripts/campaigns/scenarios.toml."""
    if kind == "circle":
        return circle_reference(XC, radius=0.1, period=8.0, t_start=t_start)
    if kind == "bang":
        return bang_sine_reference(XC, amplitude=0.1, t_start=t_start)
    raise ValueError(f"reference {kind!r}: circle or bang")


def cost_stats(seconds):
    """(median, p99) in ms of per-sample times (NaN excluded)."""
    s = np.asarray(seconds, float)
    s = s[np.isfinite(s)]
    return (float(1e3 * np.median(s)), float(1e3 * np.percentile(s, 99))) if s.size else (np.nan, np.nan)


def deepc_metrics(run, kind):
    """baselines.metrics from the switch (settled windows on the bang-bang), the per-sample costs
    in control (ms: DeePC's QP and call, the FMU's doStep) and OSQP's iterations."""
    t0 = run["t_switch"]
    m = metrics(run, t0=t0, settled=2.0 if kind == "bang" else None)
    control = run["t"] >= t0 - 1e-9
    m["qp_ms"] = cost_stats(run["deepc_qp"][control])
    m["call_ms"] = cost_stats(run["deepc_call"][control])
    m["fmu_ms"] = cost_stats(run["fmu_step"][control])
    it = run["deepc_iter"][control]
    it = it[np.isfinite(it)]
    m["iter"] = (float(np.median(it)), float(it.max())) if it.size else (np.nan, np.nan)
    st = run["deepc_status"][control]
    m["unsolved"] = int(np.sum(np.isfinite(st) & (st != 1)))
    return m


def run_deepc(kind, dt, track_time=12.0, deepc_params=None, controller_params=None, plant_params=None):
    """(deepc run, mfosc run, session facts): the FMU excites the arm for its excitation_time, then
    DeePC (on that excitation's window) and, from the same saved state, the FMU itself track the
    reference `kind` for `track_time` s."""
    with CoSimSession(dt, controller_params, plant_params) as s:
        ref = deepc_reference(kind, s.t_switch)
        s.excite(ref)
        duration = s.t_switch + track_time
        mine = s.track(s.deepc(**(deepc_params or {})), ref, duration)
        fmu = s.track("mfosc", ref, duration)
        facts = dict(window_is_fmus=s.window_is_fmus, window=s.window, horizon=s.horizon, k_window=s.k_window,
                     t_switch=s.t_switch)
    return mine, fmu, facts


def _ms(pair):
    return f"{pair[0]:.3g} / {pair[1]:.3g}"


def deepc_table(dts=(0.01, 0.001), kinds=("circle", "bang"), track_time=12.0, deepc_params=None):
    """The side-by-side table: for each reference and dt, DeePC (`deepc_params`: DeePC's keywords
    over the tuned ones) and the FMU from the same excitation."""
    lines = ["| reference | dt [ms] | controller | RMS [mm] | max [mm] | settled RMS [mm] | max torque [N m] "
             "| QP + updates, median / p99 [ms] | whole call [ms] | OSQP iterations, median / max "
             "| FMU doStep, median / p99 [ms] |", "|" + "---|" * 11]
    print("\n".join(lines), flush=True)
    for dt in dts:
        for kind in kinds:
            t0 = time.time()
            mine, fmu, facts = run_deepc(kind, dt, track_time, deepc_params)
            for label, run in (("DeePC", mine), ("mfosc hinf", fmu)):
                m = deepc_metrics(run, kind)
                div = f" (diverged at {m['t_diverged']:.2f} s)" if m["diverged"] else ""
                settled = f"{1e3 * m['rms_settled']:.3g}" if "rms_settled" in m else ""
                if label == "DeePC":
                    costs = [_ms(m["qp_ms"]), _ms(m["call_ms"]), "%.0f / %.0f" % m["iter"], ""]
                else:
                    costs = ["", "", "", _ms(m["fmu_ms"])]
                lines.append(f"| {kind} | {1e3 * dt:g} | {label}{div} | {1e3 * m['rms']:.3g} | {1e3 * m['max']:.3g} "
                             f"| {settled} | {m['tau_max']:.3g} | " + " | ".join(costs) + " |")
                print(lines[-1], flush=True)
            if not facts["window_is_fmus"]:
                print(f"  NOTE: {kind} at {dt} s: the FMU's predictor at the switch is not the window's", flush=True)
            print(f"  ({kind}, dt {dt}: {time.time() - t0:.0f} s wall)", file=sys.stderr, flush=True)
    return "\n".join(lines) + "\n"


# The documented DeePC sweep (`--deepc-sweep`, docs/deepc.md): R = 1 (N m)^-2 fixed (only the
# ratios matter); from one excitation per dt, the circle and the bang-bang reference tracked for
# DEEPC_SWEEP_TIME s each; OSQP capped at DEEPC_SWEEP_MAX_ITER iterations (the table's runs keep
# OSQP_SETTINGS' cap).
DEEPC_SWEEP = {
    0.01: dict(outputs=["q", "q_qdot"], q_weight=[1e8, 1e9, 1e10], lambda_g=[1, 10], lambda_y=[1e9, 1e11]),
    0.001: dict(outputs=["q", "q_qdot"], q_weight=[1e10, 1e12], lambda_g=[1e-6, 1e-4], lambda_y=[1e9, 1e11]),
}
DEEPC_SWEEP_TIME = {0.01: 8.0, 0.001: 2.0}
DEEPC_SWEEP_MAX_ITER = 1000


def deepc_sweep(dts=(0.01, 0.001)):
    """Each point of DEEPC_SWEEP on the circle and the bang-bang reference; prints the rows and
    the pick: the lowest sum of the circle's RMS and the bang-bang's settled RMS among the points
    that diverged on neither and left at most 1 % of the circle's QPs unsolved (the bang-bang's
    saturated QPs may hit the cap). Returns the markdown table."""
    import itertools
    lines = ["| dt [ms] | outputs | Q | lambda_g | lambda_y | circle RMS [mm] | circle max [mm] "
             "| bang settled RMS [mm] | bang RMS [mm] | circle QP median / p99 [ms] | unsolved QPs circle / bang |",
             "|" + "---|" * 11]
    print("\n".join(lines), flush=True)
    for dt in dts:
        grid, best = DEEPC_SWEEP[dt], None
        with CoSimSession(dt) as s:
            refs = {kind: deepc_reference(kind, s.t_switch) for kind in ("circle", "bang")}
            s.excite(refs["circle"])     # both references hold the centre until the switch
            for values in itertools.product(*grid.values()):
                p = dict(zip(grid, values), r_weight=1.0, settings=dict(max_iter=DEEPC_SWEEP_MAX_ITER))
                m, n = {}, {}
                for kind, ref in refs.items():
                    run = s.track(s.deepc(**p), ref, s.t_switch + DEEPC_SWEEP_TIME[dt])
                    m[kind] = deepc_metrics(run, kind)
                    n[kind] = int(np.sum(run["t"] >= s.t_switch - 1e-9))
                c, b = m["circle"], m["bang"]
                div = " (diverged)"
                lines.append(f"| {1e3 * dt:g} | {p['outputs']} | {p['q_weight']:g} | {p['lambda_g']:g} "
                             f"| {p['lambda_y']:g} | {1e3 * c['rms']:.3g}{div if c['diverged'] else ''} "
                             f"| {1e3 * c['max']:.3g} | {1e3 * b['rms_settled']:.3g}{div if b['diverged'] else ''} "
                             f"| {1e3 * b['rms']:.3g} | {_ms(c['qp_ms'])} | {c['unsolved']} / {b['unsolved']} |")
                print(lines[-1], flush=True)
                score = c["rms"] + b["rms_settled"]
                if not (c["diverged"] or b["diverged"]) and c["unsolved"] <= 0.01 * n["circle"] \
                        and np.isfinite(score) and (best is None or score < best[0]):
                    best = (score, {k: p[k] for k in grid})
        pick = f"pick at {1e3 * dt:g} ms: {best[1] if best else None}"
        print(pick, flush=True)
        lines.append(f"\n{pick}\n")
    return "\n".join(lines) + "\n"


DEEPC_SOLVER_VARIANTS = ({}, dict(check_termination=5), dict(check_termination=10), dict(eps_abs=3e-6, eps_rel=3e-6),
                         dict(eps_abs=1e-7, eps_rel=1e-7))


def deepc_solver_sensitivity(dts=(0.01, 0.001)):
    """The tuned DeePC on the circle (DEEPC_SWEEP_TIME s) with OSQP_SETTINGS changed as in
    DEEPC_SOLVER_VARIANTS: how much the figures hang on where OSQP stops."""
    lines = ["| dt [ms] | OSQP settings changed | RMS [mm] | max [mm] | QP median / p99 [ms] | iterations median / max |",
             "|" + "---|" * 6]
    print("\n".join(lines), flush=True)
    for dt in dts:
        with CoSimSession(dt) as s:
            ref = deepc_reference("circle", s.t_switch)
            s.excite(ref)
            for st in DEEPC_SOLVER_VARIANTS:
                m = deepc_metrics(s.track(s.deepc(settings=st), ref, s.t_switch + DEEPC_SWEEP_TIME[dt]), "circle")
                lines.append(f"| {1e3 * dt:g} | {st or 'none'} | {1e3 * m['rms']:.3g} | {1e3 * m['max']:.3g} "
                             f"| {_ms(m['qp_ms'])} | %.0f / %.0f |" % m["iter"])
                print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


def scenarios():
    """(label, name, reference kind, plant_params, model_params) of the comparison table."""
    rows = []
    for ref in ("circle", "bangsine"):
        rows.append((f"{ref} | OSC exact model, nominal plant", "osc", ref, {}, None))
        rows.append((f"{ref} | joint PD + DLS IK, nominal plant", "jpd", ref, {}, "nominal"))
        for m2 in (2.0, 3.0, 5.0):
            heavy = heavy_link2(m2)
            rows.append((f"{ref} | OSC exact model, plant m2 = {m2:g}", "osc", ref, heavy, None))
            rows.append((f"{ref} | OSC nominal model, plant m2 = {m2:g}", "osc", ref, heavy, "nominal"))
            rows.append((f"{ref} | joint PD + DLS IK, plant m2 = {m2:g}", "jpd", ref, heavy, "nominal"))
        rows.append((f"{ref} | OSC nominal model, payload 1 kg", "osc", ref, {"payload_mass": 1.0}, "nominal"))
    return rows


def main(duration=12.0, dt=0.01):
    refs = {"circle": circle_reference(), "bangsine": bang_sine_reference()}
    print(f"baselines on Planar2RArm, {duration} s at dt = {dt} s, tau_max = {TAU_MAX} N m")
    for label, name, ref, plant, model in scenarios():
        run = run_baseline(name, refs[ref], duration, dt, plant, model)
        print(format_metrics(label, metrics(run, settled=2.0 if ref == "bangsine" else None)))


def cli():
    import argparse
    ap = argparse.ArgumentParser(description="The model-based baselines (no option), or the DeePC peer.")
    ap.add_argument("--deepc", action="store_true", help="DeePC beside the controller FMU: the table of docs/deepc.md")
    ap.add_argument("--deepc-sweep", action="store_true", help="the DeePC parameter sweep of docs/deepc.md")
    ap.add_argument("--deepc-solver", action="store_true", help="the tuned DeePC with OSQP's settings varied")
    ap.add_argument("--dt", default="0.01,0.001", help="sample times for --deepc / --deepc-sweep (comma-separated, s)")
    ap.add_argument("--kinds", default="circle,bang", help="references for --deepc (circle, bang)")
    ap.add_argument("--track-time", type=float, default=12.0, help="s of tracking after the switch (--deepc)")
    ap.add_argument("--delay", action="store_true",
                    help="--deepc with DeePC on the FMU's one-sample delay (tau_k+1 from y_k), the tuned weights")
    args = ap.parse_args()
    dts = tuple(float(x) for x in args.dt.split(","))
    if args.deepc_sweep:
        deepc_sweep(dts)
    elif args.deepc_solver:
        deepc_solver_sensitivity(dts)
    elif args.deepc:
        deepc_table(dts, tuple(args.kinds.split(",")), args.track_time, {"delay": True} if args.delay else None)
    else:
        main()


if __name__ == "__main__":
    cli()
