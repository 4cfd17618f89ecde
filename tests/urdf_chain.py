"""A small serial-chain URDF the tests write themselves (revolute, revolute, prismatic,
skewed inertias, a ``tool`` frame), shared by the URDF front end's test modules."""

_INERTIAL = ('<inertial><origin xyz="{c}" rpy="{r}"/><mass value="{m}"/><inertia ixx="{i[0]}" '
             'ixy="{i[3]}" ixz="{i[4]}" iyy="{i[1]}" iyz="{i[5]}" izz="{i[2]}"/></inertial>')
_LINKS = [  # (mass, com, com rpy, inertia xx yy zz xy xz yz), skewed on purpose
    (2.0, "0 0.02 0.2", "0 0 0", (0.03, 0.025, 0.01, 0.001, 0.0, 0.002)),
    (1.5, "0.15 0 0", "0.1 0.2 0.3", (0.01, 0.02, 0.02, 0.0, 0.0, 0.0)),
    (0.8, "0.1 0.02 0", "0 0 0", (0.004, 0.006, 0.005, 0.0, 0.0005, 0.0)),
]
_JOINTS = [  # (type, origin xyz, origin rpy, axis)
    ("revolute", "0 0 0.1", "0 0 0", "0 1 0"),
    ("revolute", "0 0 0.4", "0.3 0 0", "0 1 1"),
    ("prismatic", "0.3 0 0", "0 0.2 0", "1 0 0"),
]


def write_urdf(path, dof: int, masses=None) -> str:
    """A serial chain of ``dof`` joints (revolute, revolute, prismatic) ending in ``tool``."""
    links = ['<link name="base"/>']
    joints = []
    for k in range(dof):
        m, c, r, i = _LINKS[k]
        m = m if masses is None else masses[k]
        inertial = _INERTIAL.format(c=c, r=r, m=m, i=i) if m > 0 else ""
        links.append(f'<link name="l{k + 1}">{inertial}</link>')
        kind, xyz, rpy, axis = _JOINTS[k]
        parent = "base" if k == 0 else f"l{k}"
        joints.append(f'<joint name="j{k + 1}" type="{kind}"><parent link="{parent}"/>'
                      f'<child link="l{k + 1}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
                      f'<axis xyz="{axis}"/><limit lower="-3" upper="3" effort="100" '
                      'velocity="2"/></joint>')
    links.append('<link name="tool"/>')
    joints.append(f'<joint name="tool_joint" type="fixed"><parent link="l{dof}"/>'
                  '<child link="tool"/><origin xyz="0.2 0 0.05" rpy="0 0 0"/></joint>')
    text = '<?xml version="1.0"?>\n<robot name="chain">' + "".join(links + joints) + "</robot>"
    path.write_text(text)
    return str(path)
