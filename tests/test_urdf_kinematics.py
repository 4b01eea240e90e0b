"""The kinematics of serial arms from their URDF (src/urdf.rs) against Pinocchio's, on the UR5
and the Panda of example-robot-data: the tip's position, its position Jacobian and Jdot qdot
(Pinocchio's classical acceleration of the tip frame at qddot = 0) at random configurations and
velocities, to 1e-12 (the two compute the same products of a few rigid transforms in double
precision: their difference is rounding, ~1e-15)."""
import os
import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROOT

ROBOTS = {
    # name: (URDF under example-robot-data's robots/, base link, tip link)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
}


def urdf_path(relative):
    """A URDF of the example-robot-data wheel (data only, under its cmeel prefix)."""
    from importlib.metadata import distribution
    return str(distribution("example-robot-data").locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}"))


@pytest.fixture(scope="module")
def runner():
    subprocess.run(["cargo", "build", "-q", "--release", "--example", "urdf_kinematics"], cwd=ROOT, check=True)
    return os.path.join(ROOT, "target", "release", "examples", "urdf_kinematics")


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
        x, jac, jdqd = values[:3], values[3:3 + 3 * n].reshape(3, n), values[3 + 3 * n:]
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
        j_ref = pin.computeFrameJacobian(model, data, qp, frame, pin.LOCAL_WORLD_ALIGNED)[:3, idx_v]
        a_ref = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
        err = max(np.abs(x - x_ref).max(), np.abs(jac - j_ref).max(), np.abs(jdqd - a_ref).max())
        worst = max(worst, err)
    print(f"{robot}: n = {n}, worst difference from Pinocchio {worst:.1e}")
    assert worst < 1e-12, worst
