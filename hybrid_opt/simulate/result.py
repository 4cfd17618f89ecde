"""The result of one simulation run (:class:`SimulationResult`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SimulationResult"]


@dataclass
class SimulationResult:
    """One run: time grid, states by name, contact force, command and metrics.

    Attributes
    ----------
    model, controller : str
    params : dict
        Model parameters (resolved) and run options, echoed in full.
    t : numpy.ndarray
        Times t_0 .. t_N (s).
    states : dict of str to numpy.ndarray
        Plant signals (``x, xdot`` / ``x, y, xdot, ydot`` / ``q, theta, qdot, thetadot``)
        and, for the admittance and hybrid controllers, the reference ``x_d, xdot_d``
        (``q_d, qdot_d``); the ideal run has the link signals only.
    force : numpy.ndarray
        True external (contact) force F_ext at each time; ``(N, steps + 1)`` for the N-DOF
        models (tau_ext per joint).
    control : numpy.ndarray
        Command applied from each time on (the last value repeated at t_N); ``(N, ...)``
        for the N-DOF models.
    mode : numpy.ndarray
        1 where the admittance law acts, 0 for impedance.
    metrics : dict
        See :func:`hybrid_opt.simulate.metrics.run_metrics`.
    diverged_at : float or None
        Time of blow-up of a truncated run (``on_diverge="truncate"``).
    """

    model: str
    controller: str
    params: dict
    t: np.ndarray
    states: dict[str, np.ndarray]
    force: np.ndarray
    control: np.ndarray
    mode: np.ndarray
    metrics: dict = field(default_factory=dict)
    diverged_at: float | None = None

    def as_dict(self) -> dict:
        """The JSON document of the CLI (docs/architecture.rst, Interface: snake_case keys,
        floats)."""
        return {
            "model": self.model,
            "params": {k: _plain(v) for k, v in self.params.items()},
            "controller": self.controller,
            "t": self.t.tolist(),
            "states": {k: v.tolist() for k, v in self.states.items()},
            "force": self.force.tolist(),
            "control": self.control.tolist(),
            "metrics": {k: float(v) for k, v in self.metrics.items()},
            "diverged_at": self.diverged_at,
        }


def _plain(v):
    if isinstance(v, bool | str) or v is None:
        return v
    if isinstance(v, tuple | list | np.ndarray):  # vectors and (N-DOF) matrices
        return np.asarray(v, dtype=float).tolist()
    return float(v)
