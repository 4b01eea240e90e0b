"""An independent reference model of the 3-RPR planar parallel manipulator, built with Pinocchio.

The machine is the one the plant FMU `Planar3RPR` simulates (its documentation gives the
geometry, the bodies and the forces; the names and defaults of `DEFAULTS` are its parameters).
The FMU integrates the dynamics in the minimal coordinates X = (p_x, p_y, phi) of the platform.
This model does it another way: an open kinematic tree in Pinocchio and the closure of the loops
as constraints, solved as a KKT system at every evaluation.

The tree. Leg k (k = 1, 2, 3) is three joints and two bodies:
  - a revolute about z at B_k, the leg angle theta_k from the base x axis; its body is the
    cylinder (centre of mass on the leg axis at cylinder_com from B_k);
  - a prismatic joint along the leg, the active coordinate q_a,k, at cylinder_offset from B_k;
    its body is the rod (centre of mass at rod_com behind P_k, i.e. at rho_k - rod_com from B_k,
    rho_k = cylinder_offset + q_a,k + rod_offset);
  - a revolute about z at P_k (rod_offset beyond the prismatic frame), the angle psi_k of the
    platform link relative to the leg.
Each leg carries a frame `E<k>` at the platform's reference point E with the platform's
orientation: platform_radius along the platform link, rotated by -alpha_k (alpha_k = delta_k + pi,
the direction from P_k to E in the platform frame). The platform (payload included, times
load_factor once the load change has happened) is a body on leg 1's last joint. The closure of
legs 2 and 3 onto it is six constraint equations on the nine joints:
    (E, phi) of frame E2 = that of frame E1,  (E, phi) of frame E3 = that of frame E1,
whose Jacobian G (6 x 9, rows x, y, omega_z of the frame Jacobians in LOCAL_WORLD_ALIGNED) and
drift G_dot qdot (the frames' classical accelerations at qddot = 0) close the KKT system
    [M  G^T] [qddot ]   [tau_joints - nle]
    [G   0 ] [-lambda] = [-G_dot qdot      ],
M from pin.crba, nle = C qdot + g from pin.rnea(q, qdot, 0) with gravity in the model.

Forces: the actuator forces tau and the active damping on the prismatic joints; the passive joint
torques tau_p (damping, smoothed Coulomb friction, stiffness about the start pose's q_p) on the
revolutes; gravity (in the plane) on every body; a point force at E (the wall's contact force,
f = -n max(0, k d + c n . Edot) where d = n . E - offset > 0, n the unit wall normal, and any
extra force) through frame E1's Jacobian.

Sensor convention: tau_c (the plant's tau_g) is the net generalized force on the active
coordinates, the closed chain's rigid-body dynamics written in q_a. By virtual work over the
motions the closure allows, qdot_c = S qdot_a with S = dq_c/dq_a (G S = 0, the active rows of S
the identity):
    tau_c = S^T (M qddot + C qdot)       (C qdot = nle - g: the inertial forces of the tree)
          = S^T (tau_joints - g)         (G S = 0: the constraint forces do no virtual work).
With no gravity, wall or active friction this is tau - B_a^T B_p^{-T} tau_p, thesis (5.36)-(5.37)
with B = [[J_1, -J_2, 0], [J_1, 0, -J_3]] of (5.29) (J_k the Jacobian of leg k's forward
kinematics in (theta_k, q_a,k, psi_k)), computed here in closed form, separately from G.

Energy: kinetic (pin.computeKineticEnergy) + gravity (pin.computePotentialEnergy: -sum m_b g . c_b,
zero at the base frame's origin, the serial plant's convention) + passive springs
(1/2 k |q_p - q_p(start)|^2) + wall spring (1/2 k d^2 while d > 0).

`self_check()` (run it with `python tests/rpr_reference.py`) verifies the model against itself:
closure residuals, G = -B, the KKT's qddot_c against a finite-difference derivative of the
minimal-coordinate velocity map, Lagrange's equations in X with every term a finite difference of
a scalar (kinetic and potential energy, the IK) and every force on, tau_c against the (5.36)
formula, against J_a^{-T} (M_X Xddot + h_X) built from the leg Jacobians and against the Lagrange
form, and energy conservation along an RK4 integration in minimal coordinates (`rk4`).
"""
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

SQRT3 = np.sqrt(3.0)
HOME = np.array([1.0, 1.0 / SQRT3, 0.0])

# The plant's parameters: names and defaults as in its documentation.
DEFAULTS = dict(
    base_x=(0.0, 2.0, 1.0), base_y=(0.0, 0.0, SQRT3),
    platform_radius=0.4, platform_angles=(4 * np.pi / 3, 0.0, 2 * np.pi / 3),
    cylinder_offset=0.3, rod_offset=0.2,
    cylinder_mass=2.0, cylinder_com=0.15, cylinder_inertia=0.02,
    rod_mass=1.0, rod_com=0.15, rod_inertia=0.01,
    platform_mass=3.0, platform_inertia=0.08, payload_mass=0.0,
    load_time=0.0, load_factor=1.0,
    gravity=(0.0, 0.0),
    active_damping=0.0, passive_damping=0.0, passive_friction=0.0, coulomb_velocity=0.01,
    passive_stiffness=0.0,
    x_start=tuple(HOME), xdot_start=(0.0, 0.0, 0.0),
    wall_enabled=False, wall_normal=(1.0, 0.0), wall_offset=1.0, wall_stiffness=1e4, wall_damping=50.0,
)  # the wall's as on the serial plant

ACTIVE = np.array([1, 4, 7])            # q_a,k in q_c = (theta_1, q_a1, psi_1, theta_2, ...)
PASSIVE = np.array([0, 2, 3, 5, 6, 8])  # q_p = (theta_1, psi_1, theta_2, psi_2, theta_3, psi_3)
ROWS = [0, 1, 5]                        # x, y, omega_z of a 6D frame Jacobian / acceleration


def params(**overrides):
    """The defaults with `overrides` (unknown names are an error), as numpy arrays."""
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise KeyError(f"unknown parameters {sorted(unknown)}")
    p = {**DEFAULTS, **overrides}
    return {k: np.array(v, dtype=float) if isinstance(v, (tuple, list, np.ndarray)) else v for k, v in p.items()}


def wrap(a):
    """Into (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)


def _u(a):
    return np.array([np.cos(a), np.sin(a)])


def _alpha(p):
    return np.asarray(p["platform_angles"]) + np.pi


# ---------------------------------------------------------------------------------------------
# Closed-form kinematics (the plant's documentation)

def attachment_points(p, X):
    """P_k = E + R(phi) a_k, rows k."""
    c, s = np.cos(X[2]), np.sin(X[2])
    R = np.array([[c, -s], [s, c]])
    a = p["platform_radius"] * np.stack([np.cos(p["platform_angles"]), np.sin(p["platform_angles"])])
    return (np.asarray(X[:2])[:, None] + R @ a).T


def inverse_kinematics(p, X):
    """q_c (9) = per leg (theta_k, q_a,k, psi_k) of the pose X, in closed form."""
    P = attachment_points(p, X)
    B = np.stack([p["base_x"], p["base_y"]], axis=1)
    d = P - B
    rho = np.hypot(d[:, 0], d[:, 1])
    theta = np.arctan2(d[:, 1], d[:, 0])
    psi = wrap(X[2] + _alpha(p) - theta)
    q_a = rho - (p["cylinder_offset"] + p["rod_offset"])
    return np.stack([theta, q_a, psi], axis=1).reshape(9)


def leg_forward_kinematics(p, q_c):
    """(E, phi) of each leg's (5.26), rows k: E = B_k + rho_k u(theta_k) + r u(theta_k + psi_k)."""
    out = np.zeros((3, 3))
    for k in range(3):
        th, qa, ps = q_c[3 * k:3 * k + 3]
        rho = p["cylinder_offset"] + qa + p["rod_offset"]
        E = np.array([p["base_x"][k], p["base_y"][k]]) + rho * _u(th) + p["platform_radius"] * _u(th + ps)
        out[k] = [E[0], E[1], th + ps - _alpha(p)[k]]
    return out


def leg_jacobian(p, q_leg, k):
    """J_k: d(E, phi)/d(theta_k, q_a,k, psi_k) of leg k's (5.26), closed form."""
    th, qa, ps = q_leg
    rho = p["cylinder_offset"] + qa + p["rod_offset"]
    r = p["platform_radius"]
    du = lambda a: np.array([-np.sin(a), np.cos(a)])  # noqa: E731
    J = np.zeros((3, 3))
    J[:2, 0] = rho * du(th) + r * du(th + ps)
    J[:2, 1] = _u(th)
    J[:2, 2] = r * du(th + ps)
    J[2] = [1.0, 0.0, 1.0]
    return J


def b_matrices(p, X):
    """B (6 x 9) of thesis (5.29), B_a = B S_a^T (6 x 3), B_p = B S_p^T (6 x 6, the order of q_p)."""
    q = inverse_kinematics(p, X)
    J = [leg_jacobian(p, q[3 * k:3 * k + 3], k) for k in range(3)]
    Z = np.zeros((3, 3))
    B = np.block([[J[0], -J[1], Z], [J[0], Z, -J[2]]])
    return B, B[:, ACTIVE], B[:, PASSIVE]


def active_jacobian(p, X):
    """J_a = dq_a/dX (3 x 3) from the closed-form IK: row k is d rho_k / dX."""
    P = attachment_points(p, X)
    B = np.stack([p["base_x"], p["base_y"]], axis=1)
    Ja = np.zeros((3, 3))
    c, s = np.cos(X[2]), np.sin(X[2])
    a = p["platform_radius"] * np.stack([np.cos(p["platform_angles"]), np.sin(p["platform_angles"])], axis=1)
    for k in range(3):
        d = P[k] - B[k]
        e = d / np.linalg.norm(d)
        dP_dphi = np.array([-s * a[k, 0] - c * a[k, 1], c * a[k, 0] - s * a[k, 1]])
        Ja[k] = [e[0], e[1], e @ dP_dphi]
    return Ja


# ---------------------------------------------------------------------------------------------
# The Pinocchio tree

@dataclass
class Tree:
    model: pin.Model
    data: pin.Data
    frames: tuple  # frame ids of E1, E2, E3
    model0: pin.Model  # the same tree without gravity (for C qdot and the kinetic energy)
    data0: pin.Data


_KEYS = ("base_x", "base_y", "platform_radius", "platform_angles", "cylinder_offset", "rod_offset",
         "cylinder_mass", "cylinder_com", "cylinder_inertia", "rod_mass", "rod_com", "rod_inertia",
         "platform_mass", "platform_inertia", "payload_mass", "load_factor", "gravity")


def _key(p, loaded):
    return tuple(tuple(np.atleast_1d(p[k]).astype(float).tolist()) for k in _KEYS) + (bool(loaded),)


def _unkey(key):
    return {name: (np.array(v) if len(v) > 1 else v[0]) for name, v in zip(_KEYS, key[:-1])}


def _inertia(mass, com_x, izz):
    # planar motion: only m, the centre of mass in the plane and I_zz matter; I_xx = I_yy = I_zz
    # keeps the 3D inertia physical
    return pin.Inertia(float(mass), np.array([float(com_x), 0.0, 0.0]), float(izz) * np.eye(3))


@lru_cache(maxsize=64)
def _tree_cached(key):
    p = _unkey(key)
    loaded = key[-1]
    factor = p["load_factor"] if loaded else 1.0
    trees = []
    for g in (p["gravity"], (0.0, 0.0)):
        model = pin.Model()
        frames = []
        for k in range(3):
            base = pin.SE3(np.eye(3), np.array([p["base_x"][k], p["base_y"][k], 0.0]))
            jb = model.addJoint(0, pin.JointModelRZ(), base, f"base_{k + 1}")
            model.appendBodyToJoint(jb, _inertia(p["cylinder_mass"], p["cylinder_com"], p["cylinder_inertia"]),
                                    pin.SE3.Identity())
            jp = model.addJoint(jb, pin.JointModelPX(), pin.SE3(np.eye(3), np.array([p["cylinder_offset"], 0, 0.0])),
                                f"slide_{k + 1}")
            model.appendBodyToJoint(jp, _inertia(p["rod_mass"], p["rod_offset"] - p["rod_com"], p["rod_inertia"]),
                                    pin.SE3.Identity())
            jr = model.addJoint(jp, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([p["rod_offset"], 0, 0.0])),
                                f"platform_{k + 1}")
            r = p["platform_radius"]
            if k == 0:  # the platform and the payload, centre of mass at E, inertia about E
                mass = (p["platform_mass"] + p["payload_mass"]) * factor
                model.appendBodyToJoint(jr, _inertia(mass, r, p["platform_inertia"] * factor), pin.SE3.Identity())
            placement = pin.SE3(pin.utils.rotate("z", -(p["platform_angles"][k] + np.pi)), np.array([r, 0, 0.0]))
            frames.append(model.addFrame(pin.Frame(f"E{k + 1}", jr, placement, pin.FrameType.OP_FRAME)))
        model.gravity.linear = np.array([g[0], g[1], 0.0])
        trees.append((model, model.createData(), tuple(frames)))
    (m, d, fr), (m0, d0, _) = trees
    return Tree(m, d, fr, m0, d0)


def tree(p, loaded=False):
    return _tree_cached(_key(p, loaded))


def _frame_kinematics(t, q, v, a=None):
    """Per frame E_k: (pose (x, y, phi), J (3 x 9), classical acceleration (3)) at (q, v, a)."""
    a = np.zeros(9) if a is None else a
    pin.forwardKinematics(t.model, t.data, q, v, a)
    pin.computeJointJacobians(t.model, t.data, q)
    pin.updateFramePlacements(t.model, t.data)
    out = []
    for fid in t.frames:
        M = t.data.oMf[fid]
        pose = np.array([M.translation[0], M.translation[1], np.arctan2(M.rotation[1, 0], M.rotation[0, 0])])
        J = pin.getFrameJacobian(t.model, t.data, fid, pin.LOCAL_WORLD_ALIGNED)[ROWS]
        acc = pin.getFrameClassicalAcceleration(t.model, t.data, fid, pin.LOCAL_WORLD_ALIGNED)
        out.append((pose, J, np.array([acc.linear[0], acc.linear[1], acc.angular[2]])))
    return out


def joint_state(p, X, Xdot):
    """(q_c, qdot_c) of the pose and its velocity: q_c by the closed-form IK, qdot_c leg by leg
    from Pinocchio's frame Jacobian of E_k (qdot_k = J_k^{-1} Xdot)."""
    q = inverse_kinematics(p, np.asarray(X, float))
    t = tree(p)
    qd = np.zeros(9)
    for k, (_, J, _) in enumerate(_frame_kinematics(t, q, np.zeros(9))):
        s = slice(3 * k, 3 * k + 3)
        qd[s] = np.linalg.solve(J[:, s], np.asarray(Xdot, float))
    return q, qd


def passive_torques(p, q_p, qdot_p):
    q_p0 = inverse_kinematics(p, np.asarray(p["x_start"]))[PASSIVE]
    return (-p["passive_damping"] * qdot_p
            - p["passive_friction"] * np.tanh(qdot_p / p["coulomb_velocity"])
            - p["passive_stiffness"] * wrap(q_p - q_p0))


def wall_force(p, X, Xdot):
    """The contact force at E (f_x, f_y) and the wall's spring energy."""
    if not p["wall_enabled"]:
        return np.zeros(2), 0.0
    n = np.asarray(p["wall_normal"], float)
    n = n / np.linalg.norm(n)
    d = n @ X[:2] - p["wall_offset"]
    if d <= 0.0:
        return np.zeros(2), 0.0
    f = -n * max(0.0, p["wall_stiffness"] * d + p["wall_damping"] * (n @ Xdot[:2]))
    return f, 0.5 * p["wall_stiffness"] * d * d


def forward_dynamics(p, X, Xdot, tau, loaded=False, force=(0.0, 0.0)):
    """Everything at (X, Xdot) under the actuator forces tau (and an extra point force at E).

    Returns a dict: Xddot, q_c, qdot_c, qddot_c, q_a, qdot_a, qddot_a, q_p, tau_p, f (3: the
    wall's contact wrench about E, the plant's f), tau_c (the plant's tau_g, from the inertial
    forces of the KKT solution), tau_c_applied (the same from the applied forces), energy and its
    parts kinetic and v_gravity, lam (the closure forces), residual (the closure's pose residual
    of the IK joint state), M, G, S (the tree's mass matrix, closure Jacobian, dq_c/dq_a).
    """
    X, Xdot, tau = (np.asarray(v, dtype=float) for v in (X, Xdot, tau))
    t = tree(p, loaded)
    q, v = joint_state(p, X, Xdot)
    fk = _frame_kinematics(t, q, v)
    (E1, J1, a1), (E2, J2, a2), (E3, J3, a3) = fk
    G = np.vstack([J2 - J1, J3 - J1])
    gamma = -np.concatenate([a2 - a1, a3 - a1])
    residual = np.concatenate([E2 - E1, E3 - E1, E1 - X])
    residual[[2, 5, 8]] = wrap(residual[[2, 5, 8]])

    f_wall, v_wall = wall_force(p, X, Xdot)
    f_E = f_wall + np.asarray(force, dtype=float)
    tau_p = passive_torques(p, q[PASSIVE], v[PASSIVE])
    tau_j = np.zeros(9)
    tau_j[ACTIVE] = tau - p["active_damping"] * v[ACTIVE]
    tau_j[PASSIVE] = tau_p
    tau_j += J1[:2].T @ f_E

    M = pin.crba(t.model, t.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    nle = pin.rnea(t.model, t.data, q, v, np.zeros(9))            # C qdot + g
    g = pin.computeGeneralizedGravity(t.model, t.data, q)
    K = np.block([[M, G.T], [G, np.zeros((6, 6))]])
    sol = np.linalg.solve(K, np.concatenate([tau_j - nle, gamma]))
    qdd, lam = sol[:9], -sol[9:]
    Xddot = J1 @ qdd + a1

    # tau_c by virtual work: S = dq_c/dq_a spans the closure's null space, S[ACTIVE] = I
    S = np.zeros((9, 3))
    S[ACTIVE] = np.eye(3)
    S[PASSIVE] = -np.linalg.solve(G[:, PASSIVE], G[:, ACTIVE])
    inertial = M @ qdd + (nle - g)                                  # M qddot + C qdot
    tau_c = S.T @ inertial

    q_p0 = inverse_kinematics(p, np.asarray(p["x_start"]))[PASSIVE]
    kinetic = pin.computeKineticEnergy(t.model0, t.data0, q, v)
    v_gravity = pin.computePotentialEnergy(t.model, t.data, q)
    v_springs = 0.5 * p["passive_stiffness"] * np.sum(wrap(q[PASSIVE] - q_p0) ** 2)
    energy = kinetic + v_gravity + v_springs + v_wall
    return dict(Xddot=Xddot, q_c=q, qdot_c=v, qddot_c=qdd, q_a=q[ACTIVE], qdot_a=v[ACTIVE], qddot_a=qdd[ACTIVE],
                q_p=q[PASSIVE], tau_p=tau_p, f=np.array([f_wall[0], f_wall[1], 0.0]), tau_c=tau_c,
                tau_c_applied=S.T @ (tau_j - g), energy=energy, kinetic=kinetic, v_gravity=v_gravity, lam=lam,
                residual=residual, M=M, G=G, S=S)


def xddot(p, X, Xdot, tau, loaded=False):
    return forward_dynamics(p, X, Xdot, tau, loaded)["Xddot"]


def tau_c(p, X, Xdot, tau, loaded=False):
    """The net generalized force on the active coordinates (the plant's tau_g)."""
    return forward_dynamics(p, X, Xdot, tau, loaded)["tau_c"]


def energy(p, X, Xdot, loaded=False):
    """Kinetic + gravity + passive springs + wall spring."""
    return forward_dynamics(p, X, Xdot, np.zeros(3), loaded)["energy"]


def rk4(p, X, Xdot, tau, h, n, loaded=False):
    """n classical RK4 steps of length h in the minimal coordinates (X, Xdot), tau held."""
    X, Xd = np.asarray(X, float).copy(), np.asarray(Xdot, float).copy()
    for _ in range(n):
        k1x, k1v = Xd, xddot(p, X, Xd, tau, loaded)
        k2x, k2v = Xd + 0.5 * h * k1v, xddot(p, X + 0.5 * h * k1x, Xd + 0.5 * h * k1v, tau, loaded)
        k3x, k3v = Xd + 0.5 * h * k2v, xddot(p, X + 0.5 * h * k2x, Xd + 0.5 * h * k2v, tau, loaded)
        k4x, k4v = Xd + h * k3v, xddot(p, X + h * k3x, Xd + h * k3v, tau, loaded)
        X = X + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        Xd = Xd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return X, Xd


def tau_c_from_b(p, X, tau, tau_p):
    """tau - B_a^T B_p^{-T} tau_p, thesis (5.36)-(5.37)."""
    _, Ba, Bp = b_matrices(p, X)
    return np.asarray(tau) - Ba.T @ np.linalg.solve(Bp.T, np.asarray(tau_p))


# ---------------------------------------------------------------------------------------------
# Self-check

def self_check(verbose=True):
    """The model against itself; returns the worst figures (and asserts them)."""
    rng = np.random.default_rng(7)
    worst = dict(residual=0.0, G_vs_B=0.0, Ja=0.0, fd_qddot_c=0.0, tau_c_b=0.0, tau_c_virtual=0.0, tau_c_mx=0.0)
    for trial in range(20):
        p = params(gravity=(0.0, 0.0), passive_damping=0.3, passive_friction=0.2, passive_stiffness=5.0,
                   payload_mass=0.5, x_start=tuple(HOME + rng.uniform(-0.05, 0.05, 3)))
        X = HOME + rng.uniform([-0.15, -0.15, -0.3], [0.15, 0.15, 0.3])
        Xd = rng.uniform(-0.5, 0.5, 3)
        tau = rng.uniform(-20, 20, 3)
        r = forward_dynamics(p, X, Xd, tau)
        worst["residual"] = max(worst["residual"], np.abs(r["residual"]).max())
        B, Ba, Bp = b_matrices(p, X)
        worst["G_vs_B"] = max(worst["G_vs_B"], np.abs(r["G"] + B).max())
        worst["Ja"] = max(worst["Ja"], np.abs(active_jacobian(p, X) @ Xd - r["qdot_a"]).max())
        # the KKT's qddot_c against a central difference of the velocity map along the motion
        # (the kinematics of Xddot -> qddot_c: the closure's drift term G_dot qdot)
        h = 1e-6
        qp, vp = joint_state(p, X + h * Xd + 0.5 * h * h * r["Xddot"], Xd + h * r["Xddot"])
        qm, vm = joint_state(p, X - h * Xd + 0.5 * h * h * r["Xddot"], Xd - h * r["Xddot"])
        fd = (vp - vm) / (2 * h)
        worst["fd_qddot_c"] = max(worst["fd_qddot_c"],
                                  np.abs(fd - r["qddot_c"]).max() / max(1, np.abs(r["qddot_c"]).max()))
        # tau_c: (5.36) with B, virtual work of the applied forces, J_a^{-T} (M_X Xddot + h_X)
        want = tau_c_from_b(p, X, tau, r["tau_p"])
        scale = max(1.0, np.abs(want).max())
        worst["tau_c_b"] = max(worst["tau_c_b"], np.abs(r["tau_c"] - want).max() / scale)
        worst["tau_c_virtual"] = max(worst["tau_c_virtual"], np.abs(r["tau_c_applied"] - want).max() / scale)
        W = np.zeros((9, 3))  # dq_c/dX from the leg Jacobians
        q = r["q_c"]
        for k in range(3):
            W[3 * k:3 * k + 3] = np.linalg.inv(leg_jacobian(p, q[3 * k:3 * k + 3], k))
        MX = W.T @ r["M"] @ W
        Wd_Xd = r["qddot_c"] - W @ r["Xddot"]                     # Wdot Xdot
        t = tree(p)
        Cv = pin.rnea(t.model0, t.data0, q, r["qdot_c"], np.zeros(9))
        hX = W.T @ (r["M"] @ Wd_Xd + Cv)
        tau_mx = np.linalg.solve(active_jacobian(p, X).T, MX @ r["Xddot"] + hX)
        worst["tau_c_mx"] = max(worst["tau_c_mx"], np.abs(tau_mx - want).max() / scale)

    # Lagrange's equations in the minimal coordinates, every term by finite differences of
    # scalar functions (T, V_gravity, the IK) at the KKT's Xddot:
    #   d/dt dT/dXdot - dT/dX + dV/dX = J_a^T (tau - c qdot_a) + G_p^T tau_p + (f_x, f_y, 0) + (F, 0)
    # (f the wall's force, F an extra point force at E)
    for trial in range(10):
        p = params(gravity=tuple(rng.uniform(-10, 10, 2)), active_damping=1.5, passive_damping=0.3,
                   passive_friction=0.2, passive_stiffness=5.0, payload_mass=0.7, load_factor=2.5,
                   x_start=tuple(HOME + rng.uniform(-0.05, 0.05, 3)), wall_enabled=True,
                   wall_normal=tuple(rng.normal(size=2)), wall_stiffness=300.0, wall_damping=4.0)
        X = HOME + rng.uniform([-0.15, -0.15, -0.3], [0.15, 0.15, 0.3])
        n = p["wall_normal"] / np.linalg.norm(p["wall_normal"])
        p["wall_offset"] = n @ X[:2] - 0.05      # 5 cm into the wall
        Xd, tau, F = rng.uniform(-0.5, 0.5, 3), rng.uniform(-20, 20, 3), rng.uniform(-10, 10, 2)
        r = forward_dynamics(p, X, Xd, tau, loaded=True, force=F)
        T = lambda X, Xd: forward_dynamics(p, X, Xd, np.zeros(3), loaded=True)["kinetic"]  # noqa: E731
        V = lambda X: forward_dynamics(p, X, np.zeros(3), np.zeros(3), loaded=True)["v_gravity"]  # noqa: E731
        E3 = np.eye(3)
        # dT/dXdot, exact by a unit central difference: T is quadratic in Xdot
        mom = lambda X, Xd: np.array([(T(X, Xd + e) - T(X, Xd - e)) / 2 for e in E3])  # noqa: E731
        h = 1e-5
        dmom = (mom(X + h * Xd + h * h / 2 * r["Xddot"], Xd + h * r["Xddot"])
                - mom(X - h * Xd + h * h / 2 * r["Xddot"], Xd - h * r["Xddot"])) / (2 * h)
        h = 1e-6
        dT = np.array([(T(X + h * e, Xd) - T(X - h * e, Xd)) / (2 * h) for e in E3])
        dV = np.array([(V(X + h * e) - V(X - h * e)) / (2 * h) for e in E3])
        dq = np.array([wrap(inverse_kinematics(p, X + h * e) - inverse_kinematics(p, X - h * e)) / (2 * h)
                       for e in E3]).T
        Q = dq[ACTIVE].T @ (tau - p["active_damping"] * r["qdot_a"]) + dq[PASSIVE].T @ r["tau_p"] + r["f"]
        Q[:2] += F
        lhs = dmom - dT + dV
        worst["lagrange"] = max(worst.get("lagrange", 0.0), np.abs(lhs - Q).max() / max(1.0, np.abs(Q).max()))
        # tau_c = J_a^{-T} (M_X Xddot + h_X) = J_a^{-T} (Q - dV/dX) with everything on
        worst["tau_c_lagrange"] = max(worst.get("tau_c_lagrange", 0.0),
                                      np.abs(np.linalg.solve(dq[ACTIVE].T, Q - dV) - r["tau_c"]).max()
                                      / max(1.0, np.abs(r["tau_c"]).max()))

    # energy: no dissipation; gravity, springs (stiff enough to hold the platform near its start
    # under its weight) and payload on; 0.25 s (about a period) of RK4 at 0.5 ms; the drift
    # relative to the kinetic energy at the start (the springs start relaxed; the potential's
    # origin is arbitrary)
    X, Xd = HOME + [0.02, -0.03, 0.05], np.array([0.2, -0.1, 0.4])
    p = params(gravity=(1.5, -9.81), passive_stiffness=500.0, payload_mass=1.0, x_start=tuple(X))
    r0 = forward_dynamics(p, X, Xd, np.zeros(3))
    drift = 0.0
    for _ in range(50):
        X, Xd = rk4(p, X, Xd, np.zeros(3), 5e-4, 10)
        drift = max(drift, abs(forward_dynamics(p, X, Xd, np.zeros(3))["energy"] - r0["energy"]) / r0["kinetic"])
    worst["energy_drift"] = drift
    if verbose:
        for k, v in worst.items():
            print(f"{k:>14}: {v:.2e}")
    limits = dict(residual=1e-13, G_vs_B=1e-13, Ja=1e-13, fd_qddot_c=1e-6, tau_c_b=1e-12, tau_c_virtual=1e-12,
                  tau_c_mx=1e-12, lagrange=1e-6, tau_c_lagrange=1e-6, energy_drift=1e-8)
    for k, lim in limits.items():
        assert worst[k] <= lim, (k, worst[k], lim)
    return worst


if __name__ == "__main__":
    self_check()
