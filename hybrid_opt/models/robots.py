"""Arms from a URDF: the joint-space parameters of the N-DOF models of chapter 4.

An :class:`Arm` is a rigid-body tree read by pinocchio (PyPI ``pin``, the optional extra
``robots``: ``pip install -e '.[robots]'``) from a URDF file (:func:`load_urdf`) or the
Franka Panda shipped by ``example-robot-data`` (:func:`panda`). At a configuration ``q*``
it gives

* ``M(q*)`` (``crba``), the linear model's mass matrix (4.1); its damping ``C`` is the
  Coriolis matrix at rest, ``C(q*, 0) = 0``, and its stiffness ``G`` the gravity
  Jacobian ``dg/dq (q*)`` (the linearisation of (4.35) about ``(q*, 0)`` with the constant
  ``g(q*)`` compensated): both cancel from the error dynamics of (4.3), (4.5), so ``A_i``,
  ``A_a`` and ``A_dis`` depend on the arm only through ``M(q*)`` and ``k_e``;
* the environment ``k_e = J^T K J`` (4.10), (4.44) of a Cartesian stiffness
  ``K = diag(kx, ky, kz[, krx, kry, krz])`` at the end effector, ``J`` the frame Jacobian
  in ``LOCAL_WORLD_ALIGNED`` (linear rows first): ``kz`` alone is "the tool touches a
  surface of stiffness kz along z";
* for ``rigid-ndof-nonlinear`` the plant's ``M(q)``, ``C(q, qdot)``, ``g(q)`` as CasADi
  ``SX`` (:meth:`Arm.dynamics`), built here from the model's joint placements, axes and
  inertias (forward kinematics, ``M = sum_b m_b J_vb^T J_vb + J_wb^T I_b J_wb``, ``g =
  -sum_b m_b J_vb^T g_0``, ``C`` the Christoffel form of ``M``), not by pinocchio's
  algorithms, which check it. The computed-torque laws (4.37), (4.39) use the same
  functions, so M, C and g cancel from the error dynamics relative to ``r`` of (4.45).

A ``continuous`` joint (a revolute joint without limits, which pinocchio models with two
coordinates ``cos q, sin q``) is read as revolute: the joint limits play no part here.

Bad input (a file that does not parse, a joint type other than revolute, continuous or
prismatic, a
configuration of the wrong length, an end-effector frame that does not exist, ``M(q*)``
not symmetric positive definite, the optional extra missing) raises
:class:`RobotInputError` with one line naming the problem.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import math
import os
import sys
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np

from symbolic.errors import HybridOptError
from symbolic.models.flexible_ndof import LWR_JOINT_STIFFNESS

__all__ = ["ARM_MODELS", "FLEXIBLE_JOINT_STIFFNESS", "Arm", "ArmParameters", "ArmPlant",
           "PANDA_EE", "PANDA_Q", "RobotInputError",
           "arm_parameters", "load_urdf", "panda", "panda_urdf_path", "parse_numbers",
           "stiffness_matrix"]

#: how to get the optional extra (pinocchio and example-robot-data)
INSTALL_HINT = "pip install -e '.[robots]'"
#: the Panda's tool frame
PANDA_EE = "panda_hand_tcp"
#: the Panda's "default" state of example-robot-data's panda.srdf (rad): elbow up, tool down
PANDA_Q = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
_PANDA_URDF = "robots/panda_description/urdf/panda.urdf"
_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


#: the models an arm gives parameters to
ARM_MODELS = ("rigid-ndof-linear", "rigid-ndof-nonlinear", "flexible-ndof-linear",
              "flexible-ndof-nonlinear")
#: joint stiffness of the flexible models on an arm (Nm/rad, every joint), the KUKA-DLR
#: LWR's of (6.5); ``--set K_m=...`` replaces it
FLEXIBLE_JOINT_STIFFNESS = LWR_JOINT_STIFFNESS


class RobotInputError(HybridOptError):
    """A URDF, configuration, end effector or Cartesian stiffness that cannot be used."""


def _pin():
    try:
        import pinocchio
    except ImportError:
        raise RobotInputError(f"arms from a URDF need pinocchio (PyPI pin); install the "
                              f"optional extra: {INSTALL_HINT}") from None
    return pinocchio


# --------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------


def panda_urdf_path() -> Path:
    """The Panda URDF shipped (as data) by ``example-robot-data``."""
    hint = f"--robot panda needs example-robot-data; install the optional extra: {INSTALL_HINT}"
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise RobotInputError(hint) from None
    for f in files:
        if str(f).replace("\\", "/").endswith(_PANDA_URDF):
            path = Path(str(f.locate()))
            if path.is_file():
                return path
    raise RobotInputError(hint + " (its panda.urdf was not found)")


@contextlib.contextmanager
def _quiet_stderr():
    """Silence file descriptor 2 (the URDF parser's C++ messages) inside the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _continuous_as_revolute(text: str) -> str | None:
    """The URDF ``text`` with every ``continuous`` joint made ``revolute`` (limits added
    where it has none: pinocchio's parser wants them on a revolute joint); None if it has
    no continuous joint, or does not parse as XML (left to the URDF parser to report)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return None
    joints = [j for j in root.iter("joint") if j.get("type") == "continuous"]
    if not joints:
        return None
    for joint in joints:
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        limit.set("lower", limit.get("lower", "-1e10"))
        limit.set("upper", limit.get("upper", "1e10"))
        limit.set("effort", limit.get("effort", "0"))
        limit.set("velocity", limit.get("velocity", "0"))
    return ET.tostring(root, encoding="unicode")


def _read_model(path: Path, what: str):
    pin = _pin()
    if not path.is_file():
        raise RobotInputError(f"{what}: no such file {str(path)!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotInputError(f"{what}: cannot read {str(path)!r} as a URDF "
                              f"({getattr(exc, 'strerror', None) or 'not a text file'})") \
            from None
    revolute = _continuous_as_revolute(text)
    try:
        with _quiet_stderr():
            if revolute is not None:
                return pin.buildModelFromXML(revolute)
            return pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError, OSError) as exc:
        first = (str(exc).strip().splitlines() or ["not a valid URDF"])[0]
        raise RobotInputError(f"{what}: {str(path)!r} does not parse as a URDF ({first})") \
            from None


@cache
def load_urdf(path: str, ee: str | None = None) -> Arm:
    """The arm of a URDF file (every joint revolute or prismatic, one DOF each).

    ``ee`` is the end-effector frame (a link or joint name of the URDF); default: the
    last link of the tree.

    Parameters
    ----------
    path : str
        The URDF file.
    ee : str, optional
        End-effector frame name.

    Raises
    ------
    RobotInputError
        A missing or unreadable file, a joint that is not one revolute or prismatic DOF, an
        unknown ``ee``.
    """
    return Arm.build(_read_model(Path(path), "--urdf"), str(path), ee)


@cache
def panda(ee: str | None = None) -> Arm:
    """The 7-DOF Franka Panda of ``example-robot-data``, fingers locked at 0."""
    pin = _pin()
    model = _read_model(panda_urdf_path(), "--robot panda")
    lock = [model.getJointId(j) for j in _PANDA_FINGERS if model.existJointName(j)]
    model = pin.buildReducedModel(model, lock, pin.neutral(model))
    return Arm.build(model, "panda", PANDA_EE if ee is None else ee)


# --------------------------------------------------------------------------------------
# the arm
# --------------------------------------------------------------------------------------


def _skew(v) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]),
                      ca.horzcat(-v[1], v[0], 0))


def _rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues: ``exp(angle [axis]x)`` for a unit ``axis``."""
    k = ca.DM(_np_skew(axis))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def _np_skew(v) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=float)


@dataclass(frozen=True, eq=False)
class Arm:
    """A fixed-base rigid-body tree of one-DOF joints (module doc).

    Attributes
    ----------
    name : str
        The URDF path or ``"panda"``.
    model : pinocchio.Model
        The tree (reduced: locked joints removed).
    ee : str
        End-effector frame name.
    joint_names : tuple of str
        Joint names in the order of ``q``.
    axes, revolute : tuple
        Each joint's axis in its own frame and whether it is revolute (else prismatic).
    """

    name: str
    model: object
    ee: str
    joint_names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    revolute: tuple[bool, ...]
    _data: object = field(repr=False, default=None)

    @classmethod
    def build(cls, model, name: str, ee: str | None) -> Arm:
        """An :class:`Arm` from a loaded Pinocchio model, its joints checked.

        Parameters
        ----------
        model : pinocchio.Model
            The kinematic model (revolute and prismatic joints only).
        name : str
            The arm's name, for messages.
        ee : str or None
            Link or frame of the end effector (None: the last body frame).

        Returns
        -------
        Arm

        Raises
        ------
        RobotInputError
            No movable joint, a joint with more than one coordinate, or no link or frame
        ``ee``.
        """
        pin = _pin()
        if model.nv == 0:
            raise RobotInputError(f"{name}: the URDF has no movable joint")
        data = model.createData()
        axes, revolute = [], []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq != 1 or joint.nv != 1:
                raise RobotInputError(
                    f"{name}: joint {model.names[j]!r} is a {joint.shortname()} "
                    f"({joint.nq} coordinates); only revolute, continuous and prismatic joints "
                    "are supported")
            # the motion subspace at q = 0 in the joint's own frame: [linear; angular]
            s = _motion_axis(pin, model, data, j)
            rev = bool(np.linalg.norm(s[3:]) > 0.5)
            axis = s[3:] if rev else s[:3]
            axes.append(axis / np.linalg.norm(axis))
            revolute.append(rev)
        if ee is None:
            bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            ee = bodies[-1] if bodies else model.frames[len(model.frames) - 1].name
        if not model.existFrame(ee):
            links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise RobotInputError(f"--ee: {name} has no link or frame {ee!r}; links: "
                                  f"{', '.join(links)}")
        return cls(name, model, ee, tuple(model.names[1:]), tuple(axes), tuple(revolute), data)

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self.model.nv)

    def _q(self, q) -> np.ndarray:
        a = np.asarray(q, dtype=float).ravel()
        if a.shape != (self.dof,):
            raise RobotInputError(f"--q: {self.name} has {self.dof} joints "
                                  f"({', '.join(self.joint_names)}), got {a.size} values")
        if not np.all(np.isfinite(a)):
            raise RobotInputError("--q must be finite")
        return a

    # --- pinocchio's algorithms (the reference) -----------------------------------------
    def mass(self, q) -> np.ndarray:
        """``M(q)`` by pinocchio's ``crba`` (symmetrised: crba fills the upper triangle)."""
        pin = _pin()
        m = np.array(pin.crba(self.model, self._data, self._q(q))).reshape(self.dof, self.dof)
        return np.triu(m) + np.triu(m, 1).T

    def coriolis(self, q, qd) -> np.ndarray:
        """``C(q, qdot)`` by pinocchio's ``computeCoriolisMatrix``.

        Parameters
        ----------
        q : array_like
            Joint positions (rad or m), ``dof``.
        qd : array_like
            Joint velocities, ``dof``.

        Returns
        -------
        numpy.ndarray
            ``dof x dof`` Coriolis matrix (``C qdot`` the Coriolis and centrifugal torques).
        """
        pin = _pin()
        return np.array(pin.computeCoriolisMatrix(self.model, self._data, self._q(q),
                                                  np.asarray(qd, dtype=float)))

    def gravity(self, q) -> np.ndarray:
        """``g(q)`` by pinocchio's ``computeGeneralizedGravity``."""
        pin = _pin()
        return np.array(pin.computeGeneralizedGravity(self.model, self._data, self._q(q)))

    def gravity_jacobian(self, q) -> np.ndarray:
        """``dg/dq (q)`` by pinocchio's ``computeGeneralizedGravityDerivatives``."""
        pin = _pin()
        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self._data,
                                                                 self._q(q)))

    def jacobian(self, q) -> np.ndarray:
        """The end effector's ``6 x N`` frame Jacobian, ``LOCAL_WORLD_ALIGNED``, linear first."""
        pin = _pin()
        qq = self._q(q)
        fid = self.model.getFrameId(self.ee)
        J = pin.computeFrameJacobian(self.model, self._data, qq, fid,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array(J).reshape(6, self.dof)  # pinocchio: a flat (6,) for one joint

    def ee_position(self, q) -> np.ndarray:
        """World position of the end-effector frame."""
        pin = _pin()
        pin.framesForwardKinematics(self.model, self._data, self._q(q))
        return np.array(self._data.oMf[self.model.getFrameId(self.ee)].translation)

    def stiffness(self, q, k) -> np.ndarray:
        """Joint-space ``k_e = J^T K J`` (4.10) of the Cartesian stiffness ``k`` at ``q``.

        Parameters
        ----------
        q : array_like
            Joint positions, ``dof``.
        k : array_like
            3 translational (N/m) or 6 (N/m, N m/rad) diagonal stiffnesses of the
            end-effector frame (:func:`stiffness_matrix`).

        Returns
        -------
        numpy.ndarray
            ``dof x dof`` joint-space stiffness, ``J`` the 6 x dof end-effector Jacobian.
        """
        J = self.jacobian(q)
        K = stiffness_matrix(k)
        return J.T @ K @ J

    # --- the model's own functions, CasADi SX --------------------------------------------
    @property
    def dynamics(self) -> ca.Function:
        """``(q, qdot, g) -> (M, C, G)``: ``M(q)``, ``C(q, qdot)`` (Christoffel), ``g(q)``
        with gravity of magnitude ``g`` along the model's gravity direction (module doc)."""
        return _dynamics(self)


@dataclass(frozen=True)
class ArmPlant:
    """The plant of ``rigid-ndof-nonlinear`` for the simulator: ``arm`` about ``q*``.

    The simulator's coordinates are offsets from ``q*`` (``q = q* + e``), so its
    ``x0``, ``x_init`` and ``env_rest`` keep their meaning for the linear and the
    nonlinear model. Hashable (the simulator's kernels are cached on it).
    """

    arm: Arm
    q_star: tuple[float, ...]

    @property
    def dof(self) -> int:
        """Number of joints of the arm."""
        return self.arm.dof

    def functions(self, q_offset, qd, g):
        """``M, C, G`` (CasADi) at ``q* + q_offset``, ``qd``, gravity ``g`` (module doc).

        Parameters
        ----------
        q_offset : casadi.SX or casadi.DM
            Joint offsets from ``q*`` (the simulator's coordinates), ``dof``.
        qd : casadi.SX or casadi.DM
            Joint velocities, ``dof``.
        g : casadi.SX or float
            Magnitude of gravity (m/s^2) along the model's gravity direction.
        """
        return self.arm.dynamics(ca.DM(self.q_star) + q_offset, qd, g)


def _motion_axis(pin, model, data, j: int) -> np.ndarray:
    """Joint ``j``'s motion subspace (6-vector) in its own frame, at ``q = 0``."""
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = np.array(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL))
    return J.reshape(6, model.nv)[:, model.joints[j].idx_v]  # a flat (6,) for one joint


@cache
def _dynamics(arm: Arm) -> ca.Function:
    model = arm.model
    n = arm.dof
    q, qd, g = ca.SX.sym("q", n), ca.SX.sym("qdot", n), ca.SX.sym("g")
    gl = np.array(model.gravity.linear, dtype=float)
    gdir = gl / np.linalg.norm(gl) if np.linalg.norm(gl) > 0 else np.zeros(3)
    R = [ca.DM.eye(3)] + [None] * n
    P = [ca.DM.zeros(3)] + [None] * n
    z, o = [None] * (n + 1), [None] * (n + 1)
    M = ca.SX.zeros(n, n)
    grav = ca.SX.zeros(n)
    chains: list[list[int]] = [[]] + [None] * n
    for j in range(1, model.njoints):
        par = model.parents[j]
        pl = model.jointPlacements[j]
        Rj = R[par] @ ca.DM(np.array(pl.rotation))
        pj = P[par] + R[par] @ ca.DM(np.array(pl.translation))
        a = arm.axes[j - 1]
        z[j], o[j] = Rj @ ca.DM(a), pj
        qi = q[model.joints[j].idx_q]
        if arm.revolute[j - 1]:
            R[j], P[j] = Rj @ _rotation(a, qi), pj
        else:
            R[j], P[j] = Rj, pj + z[j] * qi
        chains[j] = chains[par] + [j]
    for b in range(1, model.njoints):
        inertia = model.inertias[b]
        m = float(inertia.mass)
        if m == 0.0:
            continue
        c = P[b] + R[b] @ ca.DM(np.array(inertia.lever))
        Jv, Jw = ca.SX.zeros(3, n), ca.SX.zeros(3, n)
        for j in chains[b]:
            col = model.joints[j].idx_v
            if arm.revolute[j - 1]:
                Jv[:, col] = _skew(z[j]) @ (c - o[j])
                Jw[:, col] = z[j]
            else:
                Jv[:, col] = z[j]
        Iw = R[b] @ ca.DM(np.array(inertia.inertia)) @ R[b].T
        M += m * (Jv.T @ Jv) + Jw.T @ Iw @ Jw
        grav -= m * (Jv.T @ (g * ca.DM(gdir)))
    Mq = ca.jacobian(M @ qd, q)  # d(M qdot)/dq, qdot held
    Mdot = ca.reshape(ca.jtimes(ca.vec(M), q, qd), n, n)
    C = 0.5 * (Mdot + Mq - Mq.T)  # C_ij = 1/2 sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k
    return ca.Function("arm_dynamics", [q, qd, g], [M, C, grav], ["q", "qdot", "g"],
                       ["M", "C", "G"])


# --------------------------------------------------------------------------------------
# the models' parameters
# --------------------------------------------------------------------------------------


def parse_numbers(text: str | None, flag: str) -> tuple[float, ...] | None:
    """Comma-separated numbers of a command-line option (None if not given).

    Parameters
    ----------
    text : str or None
        The option's value, e.g. ``"0.1,-0.5,0"``.
    flag : str
        The option's name, for the error message.

    Raises
    ------
    RobotInputError
        A value that is not a number, or not finite.
    """
    if text is None:
        return None
    try:
        vals = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        raise RobotInputError(f"{flag} expects comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise RobotInputError(f"{flag} must be finite, got {text!r}")
    return vals


def stiffness_matrix(k) -> np.ndarray:
    """``diag(kx, ky, kz, krx, kry, krz)`` of 3 (translations only) or 6 values, each >= 0."""
    k = np.asarray(k, dtype=float).ravel()
    if k.size not in (3, 6):
        raise RobotInputError(f"--ke-cartesian expects 3 values kx,ky,kz (N/m) or 6 "
                              f"kx,ky,kz,krx,kry,krz (N/m, N m/rad), got {k.size}")
    if not np.all(np.isfinite(k)) or np.any(k < 0):
        raise RobotInputError(f"--ke-cartesian values must be finite and >= 0, got "
                              f"{', '.join(f'{v:g}' for v in k)}")
    return np.diag(np.concatenate([k, np.zeros(6 - k.size)]))


@dataclass(frozen=True, eq=False)
class ArmParameters:
    """An arm's contribution to an N-DOF model's parameters at ``q*`` (module doc).

    Attributes
    ----------
    arm : Arm
    q : numpy.ndarray
        The configuration ``q*``.
    dof : int
    overrides : dict
        Model parameters: ``M = M(q*)``, ``C = 0``, ``G = dg/dq (q*)`` for
        ``rigid-ndof-linear``; nothing for ``rigid-ndof-nonlinear`` (its M, C, g are the
        arm's functions, which cancel); ``M = M(q*)`` for ``flexible-ndof-linear``, and
        ``G = dg/dq (q*)`` (symmetrised) too for ``flexible-ndof-nonlinear``.
    ke_shape : numpy.ndarray or None
        ``J^T K J`` of ``--ke-cartesian`` (None: not given, ``k_e`` stays ``k_e I``);
        the environment is ``k_e * ke_shape`` where a command takes ``--ke``, and
        ``ke_shape`` itself where it does not (``derive``).
    """

    arm: Arm
    q: np.ndarray
    dof: int
    overrides: dict
    ke_shape: np.ndarray | None
    #: parameters the arm sets unless ``--set`` gives them (the flexible models' joint
    #: stiffness ``K_m``, :data:`FLEXIBLE_JOINT_STIFFNESS` I)
    defaults: dict = field(default_factory=dict)

    def k_e(self, scale: float = 1.0) -> np.ndarray | None:
        """The joint-space stiffness ``scale * J^T K J`` (N m/rad), None without a
        Cartesian contact.
        """
        return None if self.ke_shape is None else float(scale) * self.ke_shape

    @property
    def plant(self) -> ArmPlant:
        """The simulator's plant of ``rigid-ndof-nonlinear`` (:class:`ArmPlant`)."""
        return ArmPlant(self.arm, tuple(float(v) for v in self.q))


def _check_spd(name: str, a: np.ndarray, where: str) -> None:
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise RobotInputError(f"{name} is not symmetric at {where}")
    low = float(np.linalg.eigvalsh((a + a.T) / 2).min())
    if not low > 1e-12 * max(1.0, float(np.abs(a).max())):
        raise RobotInputError(f"{name} is not symmetric positive definite at {where} "
                              f"(smallest eigenvalue {low:.3g}; a link without mass or "
                              "inertia?)")


def arm_parameters(model_id: str, arm: Arm, q=None, ke_cartesian=None) -> ArmParameters:
    """The N-DOF model parameters of ``arm`` at ``q`` (default: 0, the Panda's ready pose).

    Parameters
    ----------
    model_id : str
        One of :data:`ARM_MODELS`.
    arm : Arm
    q : sequence of float, optional
        ``q*``, one value per joint (rad or m).
    ke_cartesian : sequence of 3 or 6 floats, optional
        Cartesian stiffness at the end effector; mapped to joint space as ``J^T K J``.
    """
    if model_id not in ARM_MODELS:
        raise RobotInputError(f"--urdf/--robot apply to {', '.join(ARM_MODELS)}, not "
                              f"{model_id}")
    if q is None:
        q = PANDA_Q if arm.name == "panda" else np.zeros(arm.dof)
    qs = arm._q(q)
    where = f"q* = ({', '.join(f'{v:g}' for v in qs)})"
    mass = arm.mass(qs)
    _check_spd("M(q*)", mass, where)
    over: dict[str, np.ndarray] = {}
    defaults: dict[str, np.ndarray] = {}
    if model_id == "rigid-ndof-linear":
        over = {"M": mass, "C": np.zeros((arm.dof, arm.dof)), "G": arm.gravity_jacobian(qs)}
    elif model_id.startswith("flexible-ndof"):  # M(q*) (and dg/dq) of the linearisation
        over = {"M": mass}
        if model_id == "flexible-ndof-nonlinear":
            G = arm.gravity_jacobian(qs)
            over["G"] = (G + G.T) / 2  # a Hessian of the potential: symmetric
        defaults = {"K_m": FLEXIBLE_JOINT_STIFFNESS * np.eye(arm.dof)}
    shape = None
    if ke_cartesian is not None:
        shape = arm.stiffness(qs, ke_cartesian)
        shape = (shape + shape.T) / 2
    return ArmParameters(arm, qs, arm.dof, over, shape, defaults)
