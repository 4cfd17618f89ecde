"""The Panda (or another URDF arm) on a table in MuJoCo, from example-robot-data's URDF.

mujoco-menagerie and robot-descriptions fetch their models at run time; the URDF the
``[robots]`` extra installs does not. :func:`arm_scene` loads it through ``mujoco.MjSpec``:

* the ``<visual>`` elements removed (MuJoCo cannot read their ``.dae`` meshes; the STL
  collision meshes load and are what the pictures show), ``package://example-robot-data/``
  rewritten to the installed share folder, ``<compiler strippath="false"
  fusestatic="false" balanceinertia="true"/>`` added;
* the fingers welded (their joints made ``fixed``, the ``<mimic>`` dropped): pinocchio's
  arm (:func:`hybrid_opt.models.robots.panda`) locks them at 0 and keeps their mass on the
  hand, and so does this scene;
* MuJoCo's constraint solver run to its iteration limit (``tolerance = 0``): its default
  early exit leaves noise of about 1e-6 of the signal in the contact force, enough to put
  spurious modes into the growth-rate fit;
* the URDF's joint damping, friction and limits off (the model (4.35) has none), and its
  effort limits, which MuJoCo's importer turns into actuator force limits (87 Nm, 12 Nm):
  with them a table of 1e5 N/m pushing 500 N saturates the torques and the tool leaves
  the table at once, a saturation the models do not have;
* a motor of gain 1 on every joint (the joint torques of the controller), a massless tool
  sphere of radius ``radius`` centred at the end-effector frame (``panda_hand_tcp``) with a
  touch sensor, and a table whose top is ``depth`` above the sphere's lowest point at
  ``q*``.

As in the 1-DOF scenes the only contact is the frictionless pair tool - table with the
calibrated stiffness along z (:mod:`hybrid_opt.validate.calibration`); gravity is on (the
controller compensates it with its own ``g(q)``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hybrid_opt.validate.calibration import IMPEDANCE, calibrate
from hybrid_opt.validate.engine import ValidateInputError, require_mujoco
from hybrid_opt.validate.scenes import Scene

__all__ = ["ARM_RADIUS", "arm_scene", "urdf_for_mujoco", "inertia_check", "load_stiffness"]

#: the arm's tool sphere radius (m)
ARM_RADIUS = 0.02


def urdf_for_mujoco(path: Path, lock: tuple[str, ...] = ()) -> str:
    """The URDF text as MuJoCo's importer takes it (module doc); ``lock``: joints welded.

    Parameters
    ----------
    path : pathlib.Path
        The URDF file (its ``package://example-robot-data/`` meshes resolved when installed).
    lock : tuple of str
        Names of the joints made ``fixed``.
    """
    text = Path(path).read_text()
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<mimic\b[^>]*/>", "", text)
    share = _share_folder(Path(path))
    if share is not None:
        text = text.replace("package://example-robot-data/", f"{share}/")
    for j in lock:
        text = re.sub(rf'(<joint name="{re.escape(j)}" type=")[a-z]+(")', r"\1fixed\2", text)
    compiler = ('<mujoco><compiler strippath="false" fusestatic="false" '
                'balanceinertia="true" discardvisual="false"/></mujoco>')
    return re.sub(r"(<robot\b[^>]*>)", r"\1" + compiler, text, count=1)


def _share_folder(path: Path) -> Path | None:
    for parent in path.parents:
        if parent.name == "example-robot-data":
            return parent
    return None


def arm_scene(arm, q_star, k_e: float, *, physics_dt: float, integrator: str = "RK4",
              radius: float = ARM_RADIUS, damping: float = 0.0, urdf: Path | None = None,
              lock: tuple[str, ...] = (), depth: float = 0.0) -> Scene:
    """The arm (a :class:`hybrid_opt.models.robots.Arm`) at ``q_star`` on a table of
    ``k_e`` N/m (module doc), its top ``depth`` above the tool's lowest point at ``q*``.
    ``urdf`` is its file (the Panda's by default) and ``lock`` the joints pinocchio locked
    (the Panda's fingers).

    Parameters
    ----------
    arm : Arm
        The arm; ``arm.ee`` names the end-effector body the tool sphere is added to.
    q_star : array_like
        The ``N`` joint angles (rad) at which the table is placed under the tool.
    k_e : float
        Table stiffness along its normal (N/m), calibrated (:mod:`hybrid_opt.validate.calibration`).
    physics_dt : float
        MuJoCo's step (s).
    integrator : str
        MuJoCo's integrator (``"RK4"``, ``"Euler"``, ...).
    radius : float
        Tool sphere radius (m).
    damping : float
        Contact damping (N s/m).
    urdf : pathlib.Path or None
        The arm's URDF (None: the Panda's).
    lock : tuple of str
        Joints welded (default for the Panda: its two fingers).
    depth : float
        Height (m) of the table top above the tool's lowest point at ``q*``.
    """
    mj = require_mujoco()
    from hybrid_opt.models.robots import panda_urdf_path

    path = panda_urdf_path() if urdf is None else Path(urdf)
    if urdf is None and not lock:
        lock = ("panda_finger_joint1", "panda_finger_joint2")
    try:
        spec = mj.MjSpec.from_string(urdf_for_mujoco(path, lock))
    except ValueError as exc:
        raise ValidateInputError(f"MuJoCo cannot load {str(path)!r}: "
                                 f"{str(exc).splitlines()[0]}") from None
    spec.option.timestep = float(physics_dt)
    spec.option.tolerance = 0.0  # the solver to its iteration limit: no solver noise
    spec.option.integrator = getattr(mj.mjtIntegrator, f"mjINT_{integrator.upper()}")
    for g in spec.geoms:
        g.contype, g.conaffinity = 0, 0
    ee = spec.body(arm.ee)
    if ee is None:
        raise ValidateInputError(f"the MuJoCo scene has no body {arm.ee!r} for the end "
                                 "effector (give --ee a link of the URDF)")
    tool = ee.add_geom()
    tool.name, tool.type, tool.size = "tool", mj.mjtGeom.mjGEOM_SPHERE, [radius, 0, 0]
    tool.contype, tool.conaffinity, tool.mass = 0, 0, 0.0
    tool.rgba = [0.9, 0.3, 0.2, 1.0]
    site = ee.add_site()
    site.name, site.type, site.size = "tool", mj.mjtGeom.mjGEOM_SPHERE, [1.5 * radius, 0, 0]
    site.rgba = [0, 0, 0, 0]
    pos = np.asarray(arm.ee_position(q_star), dtype=float)
    top = float(pos[2]) - radius + float(depth)
    table = spec.worldbody.add_geom()
    table.name, table.type = "table", mj.mjtGeom.mjGEOM_BOX
    table.size = [0.15, 0.15, 0.02]
    table.pos = [float(pos[0]), float(pos[1]), top - 0.02]
    table.contype, table.conaffinity, table.rgba = 0, 0, [0.55, 0.45, 0.35, 1.0]
    light = spec.worldbody.add_light()
    light.pos, light.dir = [0.5, -1.0, 2.0], [-0.2, 0.4, -1.0]
    pair = spec.add_pair()
    pair.geomname1, pair.geomname2, pair.condim = "tool", "table", 1
    pair.solref = [-1.0, 0.0]
    pair.solimp = [IMPEDANCE, IMPEDANCE, 0.001, 0.5, 2.0]
    names = list(arm.joint_names)
    for name in names:
        act = spec.add_actuator()
        act.name, act.target = name, name
        act.trntype = mj.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = 1.0
    sens = spec.add_sensor()
    sens.name, sens.type, sens.objtype, sens.objname = ("F", mj.mjtSensor.mjSENS_TOUCH,
                                                        mj.mjtObj.mjOBJ_SITE, "tool")
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ValidateInputError(f"MuJoCo cannot compile the scene of {str(path)!r}: "
                                 f"{str(exc).splitlines()[0]}") from None
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.jnt_limited[:] = 0
    model.jnt_actfrclimited[:] = 0  # the URDF's effort limits (87/12 Nm): no saturation
    jid = [mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, j) for j in names]
    if min(jid) < 0:
        missing = [j for j, i in zip(names, jid, strict=True) if i < 0]
        raise ValidateInputError(f"the MuJoCo scene lacks the joints {', '.join(missing)}")
    tool_body = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, arm.ee)
    contact = calibrate(model, tool_body, k_e, damping)
    touch = int(model.sensor_adr[mj.mj_name2id(model, mj.mjtObj.mjOBJ_SENSOR, "F")])
    act = np.array([mj.mj_name2id(model, mj.mjtObj.mjOBJ_ACTUATOR, j) for j in names])
    return Scene("arm", model, tool_body, np.array([model.jnt_qposadr[j] for j in jid]),
                 np.array([model.jnt_dofadr[j] for j in jid]), act, touch, radius, contact,
                 {"q_star": np.asarray(q_star, dtype=float), "table_top": top, "arm": arm,
                  "urdf": str(path)})


def inertia_check(scene, q) -> dict:
    """MuJoCo's ``M(q)`` against pinocchio's (``crba``) at ``q``: the largest relative
    entry difference, the effective z-mass ``1/(J_z M^-1 J_z^T)`` of both, and the one
    MuJoCo's contact sees, ``1/(J_c M^-1 J_c^T)`` of the contact row ``J_c`` of its
    constraint Jacobian with the tool 1 mm in the table (``None`` without contact), beside
    pinocchio's at that configuration.

    Parameters
    ----------
    scene : Scene
        An arm scene (:func:`arm_scene`); its ``info["arm"]`` is the pinocchio arm.
    q : array_like
        The ``N`` joint angles (rad) compared at.
    """
    mj = require_mujoco()
    model = scene.model
    data = mj.MjData(model)
    data.qpos[scene.qadr] = q
    mj.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mj.mj_fullM(model, data, full)
    M_mj = full[np.ix_(scene.vadr, scene.vadr)]
    arm = scene.info["arm"]
    M_pin = arm.mass(q)
    Jz = arm.jacobian(q)[2]
    contact_mass = there = None
    pen = 1e-3
    q_in = np.asarray(q, dtype=float) - pen * Jz / (Jz @ Jz)
    data.qpos[scene.qadr] = q_in
    mj.mj_forward(model, data)
    if data.nefc:
        Jc = np.zeros((data.nefc, model.nv))
        mj.mj_forward(model, data)
        if mj.mj_isSparse(model):
            mj.mju_sparse2dense(Jc, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr,
                                data.efc_J_colind)
        else:
            Jc[:] = np.asarray(data.efc_J).reshape(data.nefc, model.nv)
        full = np.zeros((model.nv, model.nv))
        mj.mj_fullM(model, data, full)
        row = Jc[0, scene.vadr]
        contact_mass = float(1.0 / (row @ np.linalg.solve(full[np.ix_(scene.vadr,
                                                                       scene.vadr)], row)))
        J_in = arm.jacobian(q_in)[2]
        there = float(1.0 / (J_in @ np.linalg.solve(arm.mass(q_in), J_in)))
    return {"max_rel_difference": float(np.abs(M_mj - M_pin).max() / np.abs(M_pin).max()),
            "z_mass_mujoco": float(1.0 / (Jz @ np.linalg.solve(M_mj, Jz))),
            "z_mass_pinocchio": float(1.0 / (Jz @ np.linalg.solve(M_pin, Jz))),
            "z_mass_contact": contact_mass, "z_mass_pinocchio_in_contact": there}


def load_stiffness(arm, q, force: float, h: float = 1e-5) -> np.ndarray:
    """The joint-space stiffness a vertical contact force adds through the arm's geometry,
    ``-force * d^2 z_tool / dq^2`` at ``q`` (central differences of the forward kinematics,
    step ``h``).

    The joint torque of a force ``F`` up at the tool is ``J_z(q)^T F``; its derivative in
    ``q`` is ``-k_e J_z^T J_z`` (the spring (4.44) the models use) plus ``F dJ_z^T/dq``, this
    load-dependent term, which the linear joint-space spring leaves out. Where ``K_theta +
    k_e J_z^T J_z - F H_z`` has a negative eigenvalue the arm's rest under the load is a
    saddle: it diverges, whatever the controller's rate.

    Parameters
    ----------
    arm : Arm
        The arm (its ``ee_position``, forward kinematics of the tool).
    q : array_like
        The ``N`` joint angles (rad).
    force : float
        The vertical contact force (N, upwards on the tool).
    h : float
        Finite-difference step (rad).
    """
    q = np.asarray(q, dtype=float)
    n = q.size
    H = np.zeros((n, n))
    E = np.eye(n) * h

    def z(x) -> float:
        return float(arm.ee_position(x)[2])

    for i in range(n):
        for j in range(i, n):
            H[i, j] = H[j, i] = (z(q + E[i] + E[j]) - z(q + E[i] - E[j])
                                 - z(q - E[i] + E[j]) + z(q - E[i] - E[j])) / (4 * h * h)
    return float(force) * H
