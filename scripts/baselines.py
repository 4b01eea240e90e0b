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

Usage as a script: `python scripts/baselines.py` prints the metrics of every baseline and scenario.
"""
import sys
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

    def __call__(self, t, y, r):
        m = self.model
        q, qd = np.asarray(y[:2], float), np.asarray(y[2:4], float)
        if self.q_des is None:
            self.reset(y)
        for _ in range(self.iterations):
            self.q_des = self.q_des + dls(m.jacobian(self.q_des), self.lam) @ (r[:2] - m.fk(self.q_des))
        qd_des = dls(m.jacobian(self.q_des), self.lam) @ r[2:4]
        return self.kp * (self.q_des - q) + self.kd * (qd_des - qd) - m.gravity_torque(q)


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


if __name__ == "__main__":
    main()
