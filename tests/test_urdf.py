"""Serial arms from their URDF against Pinocchio, on the UR5 and the Panda of
example-robot-data: the kinematics of src/urdf.rs (the tip's position, or its pose with the
orientation as a rotation vector (Pinocchio's log3), the geometric Jacobian in the base frame
(LOCAL_WORLD_ALIGNED) and Jdot qdot (Pinocchio's classical acceleration of the tip frame at
qddot = 0)) at random configurations and velocities, to 1e-12 (the two compute the same products of a few rigid
transforms in double precision: their difference is rounding, ~1e-15); and the dynamics of
urdf-chain."""
import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROOT, _require

ROBOTS = {
    # name: (URDF under example-robot-data's robots/, base link, tip link)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
}


def urdf_path(relative):
    """A URDF of the example-robot-data wheel (data only, under its cmeel prefix)."""
    from importlib.metadata import distribution
    return str(distribution("example-robot-data").locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}"))


def example(name):
    """An example binary as the test command's `cargo test --release --workspace` built it (a
    `cargo build --example` here would select one package, unify its features otherwise and
    rebuild the crates under it)."""
    return str(_require(ROOT / "target" / "release" / "examples" / name))


@pytest.fixture(scope="module")
def runner():
    return example("urdf_kinematics")


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_urdf_kinematics_match_pinocchio(runner, robot):
    relative, base, tip = ROBOTS[robot]
    path = urdf_path(relative)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    rng = np.random.default_rng(7)
    configs = []
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6 if robot == "ur5" else 7)
        qd = rng.uniform(-2.0, 2.0, q.size)
        configs.append((q, qd))
    stdin = "\n".join(" ".join(f"{v:.17e}" for v in np.concatenate(c)) for c in configs) + "\n"
    out = subprocess.run([runner, path, base, tip], input=stdin, capture_output=True, text=True, check=True).stdout.splitlines()
    names = out[0].split()
    n = len(names)
    assert n == configs[0][0].size, names
    frame = model.getFrameId(tip)
    worst = 0.0
    for (q, qd), line in zip(configs, out[1:]):
        values = np.array([float(v) for v in line.split()])
        x, jac, jdqd = values[:3], values[3:3 + 3 * n].reshape(3, n), values[3 + 3 * n:6 + 3 * n]
        pose = values[6 + 3 * n:]
        xp, jp, jdp = pose[:6], pose[6:6 + 6 * n].reshape(6, n), pose[6 + 6 * n:]
        # the chain's joints in Pinocchio's configuration (the Panda's fingers stay at zero)
        qp, vp = pin.neutral(model), np.zeros(model.nv)
        idx_v = []
        for name, qk, vk in zip(names, q, qd):
            joint = model.joints[model.getJointId(name)]
            qp[joint.idx_q], vp[joint.idx_v] = qk, vk
            idx_v.append(joint.idx_v)
        pin.forwardKinematics(model, data, qp, vp, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        x_ref = data.oMf[frame].translation
        j_ref = pin.computeFrameJacobian(model, data, qp, frame, pin.LOCAL_WORLD_ALIGNED)[:, idx_v]
        acc = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        a_ref = np.concatenate([acc.linear, acc.angular])
        # position task: the first three rows; pose task: [p; theta], [J_p; J_w], [a; alpha]. The
        # orientation is compared as a rotation, exp(theta) against the frame's: near an angle of
        # pi the log map is ill-conditioned (a rounding of the matrix moves theta by eps / (pi - |theta|))
        assert np.linalg.norm(xp[3:]) <= np.pi + 1e-15
        err = max(np.abs(x - x_ref).max(), np.abs(jac - j_ref[:3]).max(), np.abs(jdqd - a_ref[:3]).max(),
                  np.abs(xp[:3] - x_ref).max(), np.abs(pin.exp3(xp[3:]) - data.oMf[frame].rotation).max(),
                  np.abs(jp - j_ref).max(), np.abs(jdp - a_ref).max())
        worst = max(worst, err)
    print(f"{robot}: n = {n}, worst difference from Pinocchio {worst:.1e}")
    assert worst < 1e-12, worst


@pytest.fixture(scope="module")
def dynamics_runner():
    return example("urdf_dynamics")


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_urdf_dynamics_match_pinocchio(dynamics_runner, robot):
    """The chain's rigid-body dynamics (urdf-chain: RNEA, M(q) by its columns, forward dynamics
    by Cholesky) against Pinocchio's rnea, crba and aba, gravity on, at random states, to 1e-9
    relative to the largest torque (the bodies merge fixed links by the parallel-axis theorem, as
    Pinocchio does; the Panda's fingers, off the chain, are held at zero: Pinocchio's model of
    the same is the reduced one with the finger joints locked)."""
    relative, base, tip = ROBOTS[robot]
    path = urdf_path(relative)
    full = pin.buildModelFromUrdf(path)
    chain_names = subprocess.run([dynamics_runner, path, base, tip], input="", capture_output=True, text=True,
                                 check=True).stdout.split()
    lock = [full.getJointId(name) for name in full.names[1:] if name not in chain_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    data = model.createData()
    n = model.nv
    assert n == len(chain_names) and list(model.names[1:]) == chain_names, (model.names, chain_names)
    rng = np.random.default_rng(11)
    states = [[rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)]
              for _ in range(30)]
    stdin = "\n".join(" ".join(f"{v:.17e}" for v in np.concatenate(s)) for s in states) + "\n"
    out = subprocess.run([dynamics_runner, path, base, tip], input=stdin, capture_output=True, text=True,
                         check=True).stdout.splitlines()[1:]
    worst = 0.0
    for (q, qd, qdd, tau), line in zip(states, out):
        v = np.array([float(x) for x in line.split()])
        rnea, aba, m = v[:n], v[n:2 * n], v[2 * n:].reshape(n, n)
        rnea_ref = pin.rnea(model, data, q, qd, qdd)
        aba_ref = pin.aba(model, data, q, qd, tau)
        m_ref = pin.crba(model, data, q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        scale = max(1.0, np.abs(rnea_ref).max())
        worst = max(worst, np.abs(rnea - rnea_ref).max() / scale, np.abs(m - m_ref).max() / max(1.0, np.abs(m_ref).max()),
                    np.abs(aba - aba_ref).max() / max(1.0, np.abs(aba_ref).max()))
    print(f"{robot}: n = {n}, worst relative difference from Pinocchio's rnea, crba, aba {worst:.1e}")
    assert worst < 1e-9, worst
