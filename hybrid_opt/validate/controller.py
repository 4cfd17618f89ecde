"""The project's own digital controller, stepped against MuJoCo's plant.

:class:`DigitalController` runs, once per controller sample, the per-sample step the
simulator and the lifted map ``Phi`` are built from (:func:`hybrid_opt.digital.steps.
sampled_step` for the 1-DOF models, :func:`hybrid_opt.simulate.ndof_steps.sampled_step` for
the rigid N-DOF ones), unchanged: its sensor FIFO (``delay`` samples), its reset, its laws,
its ZOH of the command and of the force reading, its reference filter. Only its plant
output is dropped: MuJoCo moves the plant.

What the step measures is MuJoCo's: the plant state ``z`` is MuJoCo's ``qpos``/``qvel``,
and the force reading is MuJoCo's contact force. The step computes its own spring force
``F_model(z)`` (2.35) and adds a measurement-noise input; the force MuJoCo measured enters
as that input, ``noise_F = F_MuJoCo - F_model(z)``, so the controller sees exactly
``F_MuJoCo`` (and zero noise on ``z``). The step's spring model then serves only where the
laws use the environment's stiffness themselves (the force rate ``-k_e xdot`` of the reset
of ``rigid-1dof``/``flexible-1dof``, (2.22)-(2.23); ``K_e`` of (4.21)-(4.22)).

The step is evaluated in three specialisations, as :mod:`hybrid_opt.digital.lifted` does:
its ``c = [mode, reset, update = 1, noise]`` with the sample kind fixed (impedance,
reset-then-admittance, admittance), so that CasADi drops the branches a sample does not
take (the reset of an arm's law is ten times the rest). They run in CasADi's VM: the
Panda's impedance sample is about 3e4 nodes (2.4 ms here), which gcc takes many minutes to
compile, for at most a halving of the run's time (MuJoCo's ten RK4 steps cost as much).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["DigitalController", "specialised"]

KINDS = ((0, 0), (1, 1), (1, 0))  # impedance, reset-then-admittance, admittance


@lru_cache(maxsize=16)
def specialised(step: ca.Function) -> tuple[ca.Function, ...]:
    """``(X, noise, p, s, e) -> X1`` of ``step`` for each sample kind of :data:`KINDS`."""
    X = ca.SX.sym("X", step.nnz_in(0))
    noise = ca.SX.sym("noise", step.nnz_in(1) - 3)
    p, s, e = (ca.SX.sym(nm, step.nnz_in(i)) for i, nm in ((2, "p"), (3, "s"), (4, "e")))
    out = []
    for mode, reset in KINDS:
        X1, _ = step(X, ca.vertcat(mode, reset, 1.0, noise), p, s, e)
        f = ca.Function(f"controller_{mode}{reset}", [X, noise, p, s, e], [ca.densify(X1)])
        out.append(f)
    return tuple(out)


class _Call:
    """A function called through its buffer API on fixed numpy arrays."""

    def __init__(self, fun: ca.Function, X: np.ndarray, noise: np.ndarray, p, s, e) -> None:
        self.keep = [np.ascontiguousarray(a, dtype=float) for a in (p, s, e)]
        self.out = np.zeros(fun.size1_out(0))
        self.buf, self.trigger = fun.buffer()
        for i, a in enumerate((X, noise, *self.keep)):
            self.buf.set_arg(i, memoryview(a))
        self.buf.set_res(0, memoryview(self.out))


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
        self.f_model = f_model
        self._in = np.zeros(step.nnz_in(0))
        self._noise = np.zeros(step.nnz_in(1) - 3)
        self._calls = [_Call(f, self._in, self._noise, p, s, e)
                       for f in specialised(step)]

    @property
    def command(self) -> np.ndarray:
        """The held command ``u_held``."""
        i = self.nz + self.nw
        return self.X[i:i + self.nu]

    @property
    def reference(self) -> np.ndarray:
        """The controller's reference state ``w`` (the admittance filter's ``x_d, xdot_d``)."""
        return self.X[self.nz:self.nz + self.nw]

    @property
    def buffer(self) -> np.ndarray:
        """The sensor FIFO (oldest first): the delayed measurements the loop carries."""
        return self.X[self.nz + self.nw + 2 * self.nu:]

    def update(self, z, force, mode: int, reset: bool) -> np.ndarray:
        """One controller sample at MuJoCo's measured state ``z`` and force ``force``
        (the project's sign, ``F_ext``): the new held command.

        Parameters
        ----------
        z : array_like
            The measured plant state (``nz`` entries, the step's order).
        force : float or array_like
            The measured external force per force channel (N, or N m for joints).
        mode : int
            0 in the impedance phase, 1 in the admittance phase of the period.
        reset : bool
            True at the admittance phase's first sample (the reset is applied).
        """
        z = np.asarray(z, dtype=float)
        self._in[:] = self.X
        self._in[:self.nz] = z
        self._noise[:self.nz] = 0.0
        self._noise[self.nz:] = np.atleast_1d(force) - np.atleast_1d(self.f_model(z))
        call = self._calls[0 if not mode else (1 if reset else 2)]
        call.trigger()
        self.X = call.out.copy()
        self.X[:self.nz] = z  # the step's own plant output is not used (module doc)
        return self.command
