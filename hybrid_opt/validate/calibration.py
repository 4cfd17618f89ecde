"""The contact stiffness in N/m: MuJoCo's ``solref`` calibrated, and a press that checks it.

MuJoCo's soft contact with a negative ``solref = (-s, -b)`` and an impedance ``d``
(``solimp``) is not a spring of stiffness ``s``. Along the contact normal, with ``A`` the
contact's true inverse inertia, ``R = (1 - d)/d * Ahat`` its regularisation (``Ahat =
body_invweight0`` of the tool, fixed at ``qpos0``) and ``a_ref = -(s/d) r - (b/d) rdot`` the
reference acceleration of the penetration ``r``, the solver's force makes
``(A + R) rddot = R a_0 + A a_ref`` (``a_0`` the unconstrained acceleration): the tool moves
like ``(1/A + 1/R) rddot = F - (s/(d R)) r - (b/(d R)) rdot``. Hence

* the static stiffness is ``K = s / ((1 - d) Ahat)`` N/m, the damping ``b / ((1 - d) Ahat)``:
  to get ``k_e`` N/m ask for ``s = k_e (1 - d) Ahat`` (:func:`solref_for`);
* the contact adds a mass ``M_c = 1/R = d / ((1 - d) Ahat)`` along the normal; with the flat
  ``solimp`` of :data:`IMPEDANCE` (``d = 1e-4``, MuJoCo's smallest) it is 0.01 % of a 1-DOF
  tool's mass (:func:`contact_mass`), the one departure of the contact from the models'
  spring (2.35).

:func:`press` measures ``K``: it pushes the tool into the table with a known force (gravity
off, joint damping on, in a copy of the model) until it rests, reads the penetration from
MuJoCo's contact distance and returns ``force / penetration`` beside the request (the
static stiffness does not depend on the physics step; the press steps at ``PRESS_DT``).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from hybrid_opt.validate.engine import ValidateInputError, require_mujoco

__all__ = ["IMPEDANCE", "Contact", "Press", "solref_for", "contact_mass", "calibrate", "press"]

#: the flat contact impedance ``d`` (both ends of ``solimp``): MuJoCo's smallest, 1e-4
IMPEDANCE = 1e-4
#: relative tolerance of the press check
PRESS_TOL = 0.01
#: the press's physics step (s): it only has to come to rest
PRESS_DT = 1e-4


@dataclass(frozen=True)
class Contact:
    """A calibrated tool-table contact: the request and what MuJoCo is given."""

    k_e: float  # requested stiffness (N/m)
    damping: float  # requested damping (N s/m)
    invweight: float  # Ahat = body_invweight0 of the tool (1/kg)
    d: float = IMPEDANCE

    @property
    def solref(self) -> tuple[float, float]:
        """MuJoCo's ``solref = (-s, -b)`` that makes the contact a spring of ``k_e`` N/m."""
        return solref_for(self.k_e, self.damping, self.invweight, self.d)

    @property
    def solimp(self) -> tuple[float, ...]:
        """MuJoCo's ``solimp``: the flat impedance ``d`` at both ends (module doc)."""
        return (self.d, self.d, 0.001, 0.5, 2.0)

    @property
    def mass(self) -> float:
        """The contact's added mass along the normal (kg, module doc)."""
        return contact_mass(self.invweight, self.d)


def solref_for(k_e: float, damping: float, invweight: float, d: float = IMPEDANCE
               ) -> tuple[float, float]:
    """The negative ``solref`` that makes the contact ``k_e`` N/m and ``damping`` N s/m.

    Parameters
    ----------
    k_e : float
        Requested contact stiffness (N/m).
    damping : float
        Requested contact damping (N s/m).
    invweight : float
        ``Ahat``: the tool body's ``body_invweight0`` (1/kg).
    d : float
        The contact impedance ``d`` of ``solimp`` (:data:`IMPEDANCE`).
    """
    scale = (1.0 - d) * invweight
    return (-float(k_e) * scale, -float(damping) * scale)


def contact_mass(invweight: float, d: float = IMPEDANCE) -> float:
    """``M_c = d / ((1 - d) Ahat)`` (module doc).

    Parameters
    ----------
    invweight : float
        ``Ahat``: the tool body's ``body_invweight0`` (1/kg).
    d : float
        The contact impedance ``d`` of ``solimp`` (:data:`IMPEDANCE`).
    """
    return d / ((1.0 - d) * invweight)


def calibrate(model, tool: int, k_e: float, damping: float = 0.0, d: float = IMPEDANCE
              ) -> Contact:
    """Set the compiled ``model``'s (one) contact pair to ``k_e`` N/m, ``damping`` N s/m.

    Parameters
    ----------
    model : mujoco.MjModel
        The compiled model, changed in place (its first contact pair).
    tool : int
        Body id of the tool (its ``body_invweight0`` is ``Ahat``).
    k_e : float
        Contact stiffness (N/m), finite and > 0.
    damping : float
        Contact damping (N s/m).
    d : float
        The contact impedance ``d`` of ``solimp`` (:data:`IMPEDANCE`).
    """
    if not (math.isfinite(k_e) and k_e > 0):
        raise ValidateInputError(f"k_e must be > 0 for a contact (N/m), got {k_e:g}")
    c = Contact(float(k_e), float(damping), float(model.body_invweight0[tool, 0]), d)
    model.pair_solref[0] = c.solref
    model.pair_solimp[0] = c.solimp
    return c


@dataclass(frozen=True)
class Press:
    """One press: force pushed (N), penetration read (m), stiffness measured and asked (N/m),
    the touch sensor's reading (N)."""

    force: float
    penetration: float
    measured: float
    requested: float
    sensor: float

    @property
    def error(self) -> float:
        """Relative error of the measured stiffness."""
        return self.measured / self.requested - 1.0

    @property
    def ok(self) -> bool:
        """Whether the pressed stiffness is within :data:`PRESS_TOL` of the request."""
        return abs(self.error) <= PRESS_TOL


def press(scene, force: float | None = None, *, seconds: float = 30.0) -> Press:
    """Push ``scene``'s tool into the table with ``force`` N (default: a quarter of the tool
    radius deep at the requested stiffness) and measure the stiffness (module doc).

    The push is ``xfrc_applied`` at the tool body's centre of mass, straight down; on a
    sphere over a flat table it and the contact force pass through the centre, so the arm's
    joints feel no net torque and rest wherever they are damped.

    Parameters
    ----------
    scene : Scene
        A scene with a calibrated contact (:mod:`hybrid_opt.validate.scenes`); left unchanged
        (the press runs on a copy of its model).
    force : float or None
        The push (N); None: ``k_e radius / 4``.
    seconds : float
        The longest simulated time (s) to wait for rest.
    """
    mj = require_mujoco()
    k = scene.contact.k_e
    f = k * scene.radius / 4 if force is None else float(force)
    model = copy.copy(scene.model)
    model.opt.gravity[:] = 0.0
    model.opt.integrator = mj.mjtIntegrator.mjINT_EULER  # implicit in the joint damping
    model.opt.timestep = PRESS_DT
    data = mj.MjData(model)
    data.qpos[scene.qadr] = scene.info.get("q_star", 0.0)  # at or in the table
    inv = np.diag(_mass_inverse(mj, model, data))
    # damping of each joint from its own inertia: overdamped against the contact spring
    model.dof_damping[:] = 4.0 * np.sqrt(k / np.maximum(inv, 1e-12))
    data.xfrc_applied[scene.tool, 2] = -f
    prev = math.inf
    steps = max(1, int(round(0.05 / model.opt.timestep)))
    for _ in range(int(seconds / 0.05)):
        mj.mj_step(model, data, steps)
        pen = _penetration(data)
        if pen > 0 and abs(pen - prev) <= 1e-12 * pen and np.abs(data.qvel).max() < 1e-9:
            break
        prev = pen
    mj.mj_forward(model, data)
    pen = _penetration(data)
    if not pen > 0:
        raise ValidateInputError(f"press: the tool did not touch the table under {f:g} N")
    return Press(f, pen, f / pen, k, scene.normal_force(data))


def _penetration(data) -> float:
    if data.ncon == 0:
        return 0.0
    return float(-min(data.contact[i].dist for i in range(data.ncon)))


def _mass_inverse(mj, model, data) -> np.ndarray:
    mj.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mj.mj_fullM(model, data, full)
    return np.linalg.inv(full)
