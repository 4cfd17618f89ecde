"""Validation on an independent physics engine: the project's digital controller on MuJoCo.

Every stability claim the toolkit makes is otherwise checked against its own plant models.
This package runs the controller's own per-sample step (the one the simulator and the
lifted map ``Phi`` use) at the controller rate against MuJoCo's dynamics (its contact
model, integrator and rigid-body algorithms), fits the per-period growth rate of the error
on the period-boundary states in contact, and reports it beside ``rho(Phi)``
(:func:`hybrid_opt.digital.lifted.lifted_map`) and ``rho(A_dis)``
(:func:`hybrid_opt.analysis.stability.spectral_radius`).

* :mod:`~hybrid_opt.validate.engine`: the optional import (extra ``[mujoco]``) and errors;
* :mod:`~hybrid_opt.validate.calibration`: ``solref`` for a stiffness in N/m, the press;
* :mod:`~hybrid_opt.validate.scenes`: the 1-DOF scenes (rigid body, flexible joint);
* :mod:`~hybrid_opt.validate.arm_scene`: the Panda (or a URDF arm) on a table;
* :mod:`~hybrid_opt.validate.controller`: the project's sampled step as the controller;
* :mod:`~hybrid_opt.validate.fit`: the growth rate fitted on period-boundary states;
* :mod:`~hybrid_opt.validate.one_dof`, :mod:`~hybrid_opt.validate.arm_run`: one run;
* :mod:`~hybrid_opt.validate.outcome`: :class:`ValidationRun`, :class:`ValidationGrid`,
  the confusion table;
* :mod:`~hybrid_opt.validate.points`: :func:`mujoco_run`, :func:`mujoco_grid`;
* :mod:`~hybrid_opt.validate.render`: pictures (``MUJOCO_GL=egl``).

May import: ``symbolic``, ``runtime``, ``numerics``, ``models``, ``continuous``,
``digital``, ``analysis``, ``simulate``, ``design``, ``adaptive``, ``export``.
"""

from hybrid_opt.validate.engine import MuJoCoMissingError, ValidateInputError
from hybrid_opt.validate.outcome import ValidationGrid, ValidationRun, confusion
from hybrid_opt.validate.points import ENGINES, INTEGRATORS, MODELS, mujoco_grid, mujoco_run

__all__ = ["ENGINES", "INTEGRATORS", "MODELS", "MuJoCoMissingError", "ValidateInputError",
           "ValidationGrid", "ValidationRun", "confusion", "mujoco_grid", "mujoco_run"]
