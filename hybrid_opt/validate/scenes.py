"""MuJoCo scenes of the 1-DOF models: a slide-joint body pressing on a table.

* ``rigid``: the rigid 1-DOF plant (2.1), ``m xddot = u + F_ext``, as a sphere of mass ``m``
  on a slide joint along ``-z`` above a box; the project's ``x`` is the joint coordinate
  (the penetration into the table top: ``x = 0`` touches), the command ``u`` a motor of
  gain 1 on the joint.
* ``flexible``: the flexible joint (5.1)-(5.3), ``m xddot = K_m (y - x) + F_ext``,
  ``B yddot = F_m - K_m (y - x)``: a link sphere (mass ``m``, slide ``x``) and a motor body
  (mass ``B``, slide ``y``, no contact), coupled by a fixed tendon ``x - y`` of stiffness
  ``K_m`` (rest length 0); the command ``F_m`` is a motor on ``y``; the contact is on the
  link.

Gravity is off (the 1-DOF models have none). The only contact is the explicit pair tool -
table, frictionless (``condim = 1``: the models know only the normal force), with the
calibrated ``solref`` of :mod:`hybrid_opt.validate.calibration`. The contact force is read
by a touch sensor at a site around the tool (the normal force, >= 0; the project's ``F_ext``
is its negative). :class:`Scene` maps MuJoCo's qpos/qvel/ctrl to the project's coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hybrid_opt.validate.calibration import IMPEDANCE, Contact, calibrate
from hybrid_opt.validate.engine import ValidateInputError, require_mujoco

__all__ = ["Scene", "rigid_scene", "flexible_scene", "lwr_scene", "DEFAULT_RADIUS"]

#: tool sphere radius of the 1-DOF scenes (m)
DEFAULT_RADIUS = 0.05


@dataclass(eq=False)
class Scene:
    """A compiled MuJoCo model and where the project's signals live in it.

    Attributes
    ----------
    kind : str
        ``"rigid"``, ``"flexible"``, ``"lwr"`` (free space) or ``"arm"``.
    model : mujoco.MjModel
    tool : int
        Body id of the tool (the body that touches the table).
    qadr, vadr : numpy.ndarray
        qpos / qvel addresses of the project's positions and velocities, in its order.
    actuators : numpy.ndarray
        Actuator ids of the project's commands, in its order (gain 1).
    touch : int
        ``sensordata`` address of the tool's touch sensor (normal contact force).
    radius : float
        Tool sphere radius (m).
    contact : Contact
        The contact's calibration (requested stiffness, ``solref``, ``solimp``).
    """

    kind: str
    model: object
    tool: int
    qadr: np.ndarray
    vadr: np.ndarray
    actuators: np.ndarray
    touch: int
    radius: float
    contact: Contact
    info: dict = field(default_factory=dict)

    def state(self, data) -> np.ndarray:
        """The project's plant state ``z`` (positions, then velocities) from ``data``."""
        return np.concatenate([data.qpos[self.qadr], data.qvel[self.vadr]])

    def normal_force(self, data) -> float:
        """The tool's normal contact force (N, >= 0) of the touch sensor (current if
        ``mj_forward`` ran since the last step); 0 for a scene without contact."""
        return 0.0 if self.touch < 0 else float(data.sensordata[self.touch])

    def set_command(self, data, u) -> None:
        """Write the controller's command ``u`` (force or joint torques) to the actuators.

        Parameters
        ----------
        data : mujoco.MjData
            The simulation state whose ``ctrl`` is written.
        u : float or array_like
            The command, one entry per actuator (N for a slide, N m for a hinge).
        """
        data.ctrl[self.actuators] = np.atleast_1d(u)


def _option(physics_dt: float, integrator: str) -> str:
    return (f'<option timestep="{physics_dt!r}" gravity="0 0 0" integrator="{integrator}"/>'
            "")


def _table(radius: float) -> str:
    half = max(0.25, 5 * radius)
    return (f'<geom name="table" type="box" size="{half} {half} 0.05" pos="0 0 -0.05" '
            'contype="0" conaffinity="0" rgba="0.55 0.45 0.35 1"/>')


def _pair() -> str:
    """The tool-table pair; its solref/solimp are set after compiling (:func:`calibrate`)."""
    return ('<contact><pair geom1="tool" geom2="table" condim="1" solref="-1 0" '
            f'solimp="{IMPEDANCE!r} {IMPEDANCE!r} 0.001 0.5 2"/></contact>')


def _compile(xml: str):
    mj = require_mujoco()
    return mj.MjModel.from_xml_string(xml)


def _slide_body(name: str, joint: str, pos: tuple, mass: float, radius: float,
                rgba: str, site: bool) -> str:
    site_xml = (f'<site name="{name}" type="sphere" size="{1.5 * radius!r}" rgba="0 0 0 0"/>'
                if site else "")
    x, y, z = pos
    return (f'<body name="{name}" pos="{x!r} {y!r} {z!r}">'
            f'<joint name="{joint}" type="slide" axis="0 0 -1"/>'
            f'<geom name="{name}" type="sphere" size="{radius!r}" mass="{mass!r}" '
            f'contype="0" conaffinity="0" rgba="{rgba}"/>{site_xml}</body>')


def _build(kind: str, bodies: str, extra: str, actuated: str, k_e: float, damping: float,
           physics_dt: float, integrator: str, radius: float, coords: tuple[str, ...]
           ) -> Scene:
    mj = require_mujoco()
    xml = (f'<mujoco model="hybrid-opt {kind}">{_option(physics_dt, integrator)}'
           f'<worldbody><light pos="0 -1 2" dir="0 0.5 -1"/>{_table(radius)}{bodies}'
           f'</worldbody>{extra}{_pair()}'
           f'<actuator><motor name="u" joint="{actuated}" gear="1"/></actuator>'
           '<sensor><touch name="F" site="tool"/></sensor></mujoco>')
    model = _compile(xml)
    jid = [mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, c) for c in coords]
    tool = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, "tool")
    touch = int(model.sensor_adr[mj.mj_name2id(model, mj.mjtObj.mjOBJ_SENSOR, "F")])
    contact = calibrate(model, tool, k_e, damping)
    return Scene(kind, model, tool, np.array([model.jnt_qposadr[j] for j in jid]),
                 np.array([model.jnt_dofadr[j] for j in jid]), np.array([0]), touch, radius,
                 contact, {"xml": xml})


def rigid_scene(m: float, k_e: float, *, damping: float = 0.0, physics_dt: float,
                integrator: str = "RK4",
                radius: float = DEFAULT_RADIUS) -> Scene:
    """The rigid 1-DOF plant (module doc): mass ``m`` (kg) on a slide joint, a contact of
    ``k_e`` N/m and ``damping`` N s/m.

    Parameters
    ----------
    m : float
        Tool mass (kg).
    k_e : float
        Contact stiffness (N/m), calibrated.
    damping : float
        Contact damping (N s/m).
    physics_dt : float
        MuJoCo's step (s).
    integrator : str
        MuJoCo's integrator (``"RK4"``, ``"Euler"``, ...).
    radius : float
        Tool sphere radius (m).
    """
    body = _slide_body("tool", "x", (0.0, 0.0, radius), m, radius, "0.2 0.4 0.8 1", True)
    return _build("rigid", body, "", "x", k_e, damping, physics_dt, integrator, radius, ("x",))


def flexible_scene(m: float, B: float, K_m: float, k_e: float, *, damping: float = 0.0,
                   physics_dt: float,
                   integrator: str = "RK4", radius: float = DEFAULT_RADIUS) -> Scene:
    """The flexible joint (module doc): link mass ``m``, motor mass ``B`` (kg), spring
    ``K_m`` (N/m).

    Parameters
    ----------
    m : float
        Link (tool) mass (kg).
    B : float
        Motor mass (kg).
    K_m : float
        Joint spring stiffness (N/m) between motor and link.
    k_e : float
        Contact stiffness (N/m), calibrated.
    damping : float
        Contact damping (N s/m).
    physics_dt : float
        MuJoCo's step (s).
    integrator : str
        MuJoCo's integrator (``"RK4"``, ``"Euler"``, ...).
    radius : float
        Tool sphere radius (m).
    """
    link = _slide_body("tool", "x", (0.0, 0.0, radius), m, radius, "0.2 0.4 0.8 1", True)
    motor = _slide_body("motor", "y", (3 * radius, 0.0, 3 * radius), B, 0.6 * radius,
                        "0.8 0.3 0.2 1", False)
    tendon = (f'<tendon><fixed name="K_m" stiffness="{K_m!r}" springlength="0">'
              '<joint joint="x" coef="1"/><joint joint="y" coef="-1"/></fixed></tendon>')
    return _build("flexible", link + motor, tendon, "y", k_e, damping, physics_dt, integrator,
                  radius, ("x", "y"))


#: lever of the lwr-joint link's gravity mass (m): ``m_p 9.81 LWR_LEVER = g_0``
LWR_LEVER = 0.25
GRAVITY = 9.81


def lwr_scene(m: float, B: float, K_m: float, D_m: float, g_0: float, *, physics_dt: float,
              integrator: str = "RK4") -> Scene:
    """The LWR joint (6.1)-(6.3) in free space: a link on a hinge (inertia ``m`` about it,
    a point mass ``g_0 / (9.81 LWR_LEVER)`` at ``LWR_LEVER`` above the axis, so that
    gravity acts as ``g_0 sin q``, ``q = 0`` upright) and a motor on its own hinge (inertia
    ``B``), coupled by a fixed tendon ``q - theta`` of stiffness ``K_m`` and damping ``D_m``;
    the command ``tau_m`` is a motor on ``theta``. No contact (``touch`` is -1).

    Parameters
    ----------
    m : float
        Link inertia about the hinge (kg m^2), above ``g_0 LWR_LEVER / 9.81``.
    B : float
        Motor inertia (kg m^2).
    K_m : float
        Joint stiffness (N m/rad).
    D_m : float
        Joint damping (N m s/rad).
    g_0 : float
        Gravity torque amplitude (N m): gravity acts as ``g_0 sin q``.
    physics_dt : float
        MuJoCo's step (s).
    integrator : str
        MuJoCo's integrator (``"RK4"``, ``"Euler"``, ...).
    """
    mj = require_mujoco()
    mp = g_0 / (GRAVITY * LWR_LEVER)
    ic = m - mp * LWR_LEVER**2
    if ic <= 0:
        raise ValidateInputError(f"lwr-joint: g_0 = {g_0:g} needs a link inertia above "
                                 f"{mp * LWR_LEVER**2:g} (m = {m:g}) for the scene's lever")
    xml = (f'<mujoco model="hybrid-opt lwr-joint"><option timestep="{physics_dt!r}" '
           f'gravity="0 0 {-GRAVITY!r}" integrator="{integrator}"/><worldbody>'
           '<light pos="0 -1 2" dir="0 0.5 -1"/>'
           '<body name="link"><joint name="q" type="hinge" axis="0 1 0"/>'
           f'<inertial pos="0 0 {LWR_LEVER!r}" mass="{mp!r}" '
           f'diaginertia="{ic!r} {ic!r} {ic!r}"/>'
           f'<geom type="capsule" fromto="0 0 0 0 0 {LWR_LEVER!r}" size="0.02" mass="0" '
           'contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1"/></body>'
           '<body name="motor" pos="0 0.1 0"><joint name="theta" type="hinge" axis="0 1 0"/>'
           f'<inertial pos="0 0 0" mass="1" diaginertia="{B!r} {B!r} {B!r}"/>'
           '<geom type="cylinder" size="0.03 0.01" euler="90 0 0" mass="0" contype="0" '
           'conaffinity="0" rgba="0.8 0.3 0.2 1"/></body></worldbody>'
           f'<tendon><fixed name="K_m" stiffness="{K_m!r}" damping="{D_m!r}" '
           'springlength="0"><joint joint="q" coef="1"/><joint joint="theta" coef="-1"/>'
           '</fixed></tendon><actuator><motor name="tau_m" joint="theta" gear="1"/>'
           '</actuator></mujoco>')
    model = _compile(xml)
    jid = [mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, c) for c in ("q", "theta")]
    link = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, "link")
    return Scene("lwr", model, link, np.array([model.jnt_qposadr[j] for j in jid]),
                 np.array([model.jnt_dofadr[j] for j in jid]), np.array([0]), -1, 0.0,
                 Contact(0.0, 0.0, float(model.body_invweight0[link, 0])), {"xml": xml})
