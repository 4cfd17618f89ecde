"""The project's own digital controller, stepped against MuJoCo's plant.

:class:`DigitalController` runs, once per controller sample, the per-sample step the
simulator and the lifted map ``Phi`` are built from (:func:`hybrid_opt.digital.steps.
sampled_step` for the 1-DOF models, :func:`hybrid_opt.simulate.ndof_steps.sampled_step` for
the rigid N-DOF ones), unchanged: its sensor FIFO (``delay`` samples), its reset, its laws,
its ZOH of the command and of the force reading, its exact reference filter. Only its plant
output is dropped: MuJoCo moves the plant.

What the step measures is MuJoCo's: the plant state ``z`` is MuJoCo's ``qpos``/``qvel``,
and the force reading is MuJoCo's contact force. The step computes its own spring force
``F_model(z)`` (2.35) and adds a measurement-noise input; the force MuJoCo measured enters
as that input, ``noise_F = F_MuJoCo - F_model(z)``, so the controller sees exactly
``F_MuJoCo`` (and zero noise on ``z``). The step's spring model then serves only where the
laws use the environment's stiffness themselves (the force rate ``-k_e xdot`` of the reset
of ``rigid-1dof``/``flexible-1dof``, (2.22)-(2.23); ``K_e`` of (4.21)-(4.22)).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["DigitalController"]


class DigitalController:
    """One model's sampled step with its loop state ``X = [z; w; u_held; F_held; buffer]``.

    Parameters
    ----------
    step : casadi.Function
        ``(X, c, p, s, e) -> (X1, y)``, ``c = [mode, reset, update, noise (nm)]``.
    X0 : numpy.ndarray
        Initial loop state.
    p, s, e : numpy.ndarray
        The step's parameter, environment and sample vectors.
    nz, nw, nu : int
        Plant states, reference states, commands.
    f_model : callable
        ``z -> F_model(z)``: the step's own force measurement of the spring model (one
        entry per force channel).
    """

    def __init__(self, step: ca.Function, X0, p, s, e, nz: int, nw: int, nu: int,
                 f_model) -> None:
        self.X = np.asarray(X0, dtype=float).copy()
        self.nz, self.nw, self.nu = nz, nw, nu
        self.nf = step.nnz_in(1) - 3 - nz
        self.f_model = f_model
        ins = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
        self._fun = ca.Function("controller", [ins[0], ins[1]],
                                [ca.densify(step.call([ins[0], ins[1], ca.DM(p), ca.DM(s),
                                                       ca.DM(e)])[0])])
        self._buf, self._trigger = self._fun.buffer()
        self._c = np.zeros(self._fun.size1_in(1))
        self._out = np.zeros(self._fun.size1_out(0))
        self._in = np.zeros(self._fun.size1_in(0))
        self._buf.set_arg(0, memoryview(self._in))
        self._buf.set_arg(1, memoryview(self._c))
        self._buf.set_res(0, memoryview(self._out))

    @property
    def command(self) -> np.ndarray:
        """The held command ``u_held``."""
        i = self.nz + self.nw
        return self.X[i:i + self.nu]

    @property
    def reference(self) -> np.ndarray:
        return self.X[self.nz:self.nz + self.nw]

    @property
    def buffer(self) -> np.ndarray:
        """The sensor FIFO (oldest first): the delayed measurements the loop carries."""
        return self.X[self.nz + self.nw + 2 * self.nu:]

    def update(self, z, force, mode: int, reset: bool) -> np.ndarray:
        """One controller sample at MuJoCo's measured state ``z`` and force ``force``
        (the project's sign, ``F_ext``): the new held command."""
        z = np.asarray(z, dtype=float)
        self._in[:] = self.X
        self._in[:self.nz] = z
        self._c[:] = 0.0
        self._c[0], self._c[1], self._c[2] = float(mode), float(reset), 1.0
        self._c[3 + self.nz:] = np.atleast_1d(force) - np.atleast_1d(self.f_model(z))
        self._trigger()
        self.X = self._out.copy()
        self.X[:self.nz] = z  # the step's own plant output is not used (module doc)
        return self.command
