"""Link dynamics for the flexible-arm simulator: ``M(q)``, ``C(q, qdot)``, ``g(q)``, ``dg/dq``.

Two arms with the methods of the URDF front end's ``Arm`` (``mass``, ``coriolis``,
``gravity``, ``gravity_jacobian``, ``dof``), so that either can be passed to
:func:`hybrid_opt.simulate.flexible_ndof.simulate_flexible_ndof`:

* :class:`TwoLinkArm`: the planar two-link arm with point masses at the link ends and
  gravity ``g`` along ``-y`` (angles from the horizontal, the second relative), in closed
  form;
* :func:`pinocchio_arm`: any URDF through pinocchio (``crba``, ``computeCoriolisMatrix``,
  ``computeGeneralizedGravity``, ``computeGeneralizedGravityDerivatives``); :func:`panda`
  is the 7-DOF Franka Panda of ``example-robot-data`` with its fingers locked. (The
  URDF front end's ``hybrid_opt.robots`` offers the same arms; this small module stands in
  where it is absent.)
"""

from __future__ import annotations

import importlib.metadata
import math
from dataclasses import dataclass, field

import numpy as np

from symbolic.errors import HybridOptError

__all__ = ["ArmError", "TwoLinkArm", "PinocchioArm", "pinocchio_arm", "panda", "PANDA_Q"]

INSTALL_HINT = "pip install -e '.[robots]'"
#: the Panda's "default" pose of example-robot-data's SRDF (rad): elbow up, tool down
PANDA_Q = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)


class ArmError(HybridOptError):
    """An arm that cannot be built (missing extra, bad URDF, wrong configuration length)."""


@dataclass(frozen=True)
class TwoLinkArm:
    """Planar two-link arm, point masses ``m_1``, ``m_2`` at the ends of links ``l_1``, ``l_2``."""

    m_1: float = 2.0
    m_2: float = 1.5
    l_1: float = 0.5
    l_2: float = 0.4
    g: float = 9.81

    @property
    def dof(self) -> int:
        return 2

    def mass(self, q) -> np.ndarray:
        m1, m2, l1, l2 = self.m_1, self.m_2, self.l_1, self.l_2
        c2 = math.cos(q[1])
        m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
        m12 = m2 * l2**2 + m2 * l1 * l2 * c2
        return np.array([[m11, m12], [m12, m2 * l2**2]])

    def coriolis(self, q, qd) -> np.ndarray:
        h = self.m_2 * self.l_1 * self.l_2 * math.sin(q[1])
        return np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])

    def gravity(self, q) -> np.ndarray:
        m1, m2, l1, l2, g = self.m_1, self.m_2, self.l_1, self.l_2, self.g
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array([(m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12, m2 * g * l2 * c12])

    def gravity_jacobian(self, q) -> np.ndarray:
        m1, m2, l1, l2, g = self.m_1, self.m_2, self.l_1, self.l_2, self.g
        s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
        a = -m2 * g * l2 * s12
        return np.array([[-(m1 + m2) * g * l1 * s1 + a, a], [a, a]])


@dataclass(frozen=True, eq=False)
class PinocchioArm:
    """A fixed-base pinocchio model (one DOF per joint)."""

    name: str
    model: object
    _data: object = field(repr=False, default=None)

    @property
    def dof(self) -> int:
        return int(self.model.nv)

    def _q(self, q) -> np.ndarray:
        a = np.asarray(q, dtype=float).ravel()
        if a.shape != (self.dof,):
            raise ArmError(f"{self.name} has {self.dof} joints, got a configuration of "
                           f"{a.size} values")
        return a

    def mass(self, q) -> np.ndarray:
        import pinocchio as pin

        m = np.array(pin.crba(self.model, self._data, self._q(q)))
        return np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle

    def coriolis(self, q, qd) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.computeCoriolisMatrix(self.model, self._data, self._q(q),
                                                  np.asarray(qd, dtype=float)))

    def gravity(self, q) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.computeGeneralizedGravity(self.model, self._data, self._q(q)))

    def gravity_jacobian(self, q) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self._data,
                                                                 self._q(q)))


def _pin():
    try:
        import pinocchio
    except ImportError:
        raise ArmError(f"arms from a URDF need pinocchio (PyPI pin); install the optional "
                       f"extra: {INSTALL_HINT}") from None
    return pinocchio


def pinocchio_arm(path: str, *, lock: tuple[str, ...] = ()) -> PinocchioArm:
    """The arm of a URDF file, with the joints named in ``lock`` fixed at 0."""
    pin = _pin()
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArmError(f"URDF {path} does not parse: {first}") from None
    ids = [model.getJointId(j) for j in lock if model.existJointName(j)]
    if ids:
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return PinocchioArm(str(path), model, model.createData())


def panda() -> PinocchioArm:
    """The 7-DOF Franka Panda shipped by ``example-robot-data`` (fingers locked at 0)."""
    hint = f"the Panda needs example-robot-data; install the optional extra: {INSTALL_HINT}"
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise ArmError(hint) from None
    for f in files:
        if str(f).endswith("robots/panda_description/urdf/panda.urdf"):
            arm = pinocchio_arm(str(f.locate()),
                                lock=("panda_finger_joint1", "panda_finger_joint2"))
            return PinocchioArm("panda", arm.model, arm._data)
    raise ArmError(hint)
