"""URDF of the planar 2R arm (thesis Section 6.2) for the Pinocchio reference test.

Same parametrisation as `plant/src/dynamics.rs` (`ArmParameters`): both joints revolute about
z, link i along its own x axis, centre of mass at `com_distance[i]` on that axis, `link_inertia[i]`
about the centre of mass (izz; ixx = iyy = izz only keep the tensor physical, planar motion
never sees them). The payload is a point mass on a fixed child body `tip` at the end of link 2,
so the frame `tip` is the end-effector. Gravity is not in the URDF: set
`model.gravity.linear = (0, -g, 0)` on the Pinocchio model.
"""


def _inertial(mass, com_x, izz):
    return (
        f'<inertial><origin xyz="{com_x!r} 0 0" rpy="0 0 0"/><mass value="{mass!r}"/>'
        f'<inertia ixx="{izz!r}" ixy="0" ixz="0" iyy="{izz!r}" iyz="0" izz="{izz!r}"/></inertial>'
    )


def _revolute(name, parent, child, x):
    # urdfdom insists on <limit> for revolute joints; these never bind.
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{x!r} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        f'<limit lower="-1e6" upper="1e6" effort="1e9" velocity="1e9"/></joint>'
    )


def planar2r_urdf(link_length, link_mass, com_distance, link_inertia, payload_mass=0.0):
    """URDF string; every argument but `payload_mass` is a pair (link 1, link 2), SI units."""
    (l1, l2), (m1, m2), (c1, c2), (i1, i2) = link_length, link_mass, com_distance, link_inertia
    l1, l2, m1, m2, c1, c2, i1, i2 = map(float, (l1, l2, m1, m2, c1, c2, i1, i2))
    payload = _inertial(float(payload_mass), 0.0, 0.0) if payload_mass > 0 else ""
    return "\n".join([
        '<?xml version="1.0"?>',
        '<robot name="planar2r">',
        '<link name="base"/>',
        _revolute("joint1", "base", "link1", 0.0),
        f'<link name="link1">{_inertial(m1, c1, i1)}</link>',
        _revolute("joint2", "link1", "link2", l1),
        f'<link name="link2">{_inertial(m2, c2, i2)}</link>',
        f'<joint name="tip_joint" type="fixed"><parent link="link2"/><child link="tip"/>'
        f'<origin xyz="{l2!r} 0 0" rpy="0 0 0"/></joint>',
        f'<link name="tip">{payload}</link>',
        '</robot>',
    ])
