"""Link dynamics for the flexible-arm simulator: ``M(q)``, ``C(q, qdot)``, ``g(q)``, ``dg/dq``.

Two arms with the methods of the URDF front end's ``Arm`` (``mass``, ``coriolis``,
``gravity``, ``gravity_jacobian``, ``dof``), so that either can be passed to
:func:`hybrid_opt.simulate.flexible_ndof.simulate_flexible_ndof`:

* :class:`TwoLinkArm`: the planar two-link arm with point masses at the link ends and
  gravity ``g`` along ``-y`` (angles from the horizontal, the second relative), in closed
  form;
* :func:`pinocchio_arm`: any URDF through pinocchio (``crba``, ``computeCoriolisMatrix``,
  ``computeGeneralizedGravity``, ``computeGeneralizedGravityDerivatives``); :func:`panda`
  is the 7-DOF Franka Panda of ``example-robot-data`` with its fingers locked. Both are the
  URDF front end's :class:`hybrid_opt.models.robots.Arm` (one loader, in the lower layer);
  :data:`ArmError` is its :class:`~hybrid_opt.models.robots.RobotInputError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_opt.models.robots import PANDA_Q, Arm, load_urdf, panda
from hybrid_opt.models.robots import RobotInputError as ArmError

__all__ = ["ArmError", "TwoLinkArm", "pinocchio_arm", "panda", "PANDA_Q"]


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
        """Number of joints (2)."""
        return 2

    def mass(self, q) -> np.ndarray:
        """Joint-space mass matrix ``M(q)`` (kg m^2)."""
        m1, m2, l1, l2 = self.m_1, self.m_2, self.l_1, self.l_2
        c2 = math.cos(q[1])
        m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
        m12 = m2 * l2**2 + m2 * l1 * l2 * c2
        return np.array([[m11, m12], [m12, m2 * l2**2]])

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis matrix ``C(q, qdot)`` with ``C qdot`` the velocity torques (N m).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s).

        Returns
        -------
        numpy.ndarray
            ``2 x 2``.
        """
        h = self.m_2 * self.l_1 * self.l_2 * math.sin(q[1])
        return np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])

    def gravity(self, q) -> np.ndarray:
        """Gravity torques ``g(q)`` (N m), angles from the horizontal."""
        m1, m2, l1, l2, g = self.m_1, self.m_2, self.l_1, self.l_2, self.g
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array([(m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12, m2 * g * l2 * c12])

    def gravity_jacobian(self, q) -> np.ndarray:
        """``dg/dq`` (N m/rad), for the linearisation about a configuration."""
        m1, m2, l1, l2, g = self.m_1, self.m_2, self.l_1, self.l_2, self.g
        s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
        a = -m2 * g * l2 * s12
        return np.array([[-(m1 + m2) * g * l1 * s1 + a, a], [a, a]])


def pinocchio_arm(path: str) -> Arm:
    """The arm of a URDF file: :func:`hybrid_opt.models.robots.load_urdf` (pinocchio's ``crba``,
    ``computeCoriolisMatrix``, ``computeGeneralizedGravity``, ...)."""
    return load_urdf(str(path))
