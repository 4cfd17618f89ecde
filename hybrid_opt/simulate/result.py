"""The result of one simulation run (:class:`SimulationResult`)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["SimulationResult", "ABSOLUTE", "OFFSETS", "offsets_from"]

#: the joint-position conventions a result states (``joint_positions`` of its JSON)
ABSOLUTE = "absolute"
OFFSETS = "offsets from q_star"
#: N-DOF state names that are joint positions (link, motor, reference)
_POSITION = re.compile(r"^(q|theta|q_d)_\d+$")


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
    joint_positions : dict or None
        N-DOF: how the joint positions (states ``q_j``, ``theta_j``, ``q_d_j``, the
        ``x0``, ``x_init``, ``env_rest`` of ``params``, ``final_position``) are given:
        ``{"convention": "absolute"}`` or ``{"convention": "offsets from q_star",
        "q_star": [...]}`` (an arm at ``--q``, :func:`offsets_from`); None: not stated.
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
    joint_positions: dict | None = None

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
            "metrics": {k: v if v is None or isinstance(v, dict) else float(v)
                        for k, v in self.metrics.items()},
            "diverged_at": self.diverged_at,
        } | ({} if self.joint_positions is None else {"joint_positions": self.joint_positions})


def offsets_from(result: SimulationResult, q_star) -> SimulationResult:
    """``result`` with its joint positions as offsets from ``q_star`` (its metrics too:
    only ``final_position`` depends on the origin), stated in ``joint_positions``.

    Parameters
    ----------
    result : SimulationResult
        An N-DOF run whose joint positions are absolute.
    q_star : array_like
        The configuration to measure from, one value per joint.
    """
    q = np.asarray(q_star, dtype=float).ravel()
    states = {k: (v - q[int(k.rsplit("_", 1)[1]) - 1] if _POSITION.match(k) else v)
              for k, v in result.states.items()}
    params = dict(result.params)
    for key in ("x0", "x_init", "env_rest"):
        if params.get(key) is not None and np.size(params[key]) == q.size:
            params[key] = (np.asarray(params[key], dtype=float) - q).tolist()
    metrics = dict(result.metrics)
    finals = []
    for j in range(q.size):
        key = f"final_position_q_{j + 1}"
        if key in metrics:
            metrics[key] = float(metrics[key]) - q[j]
            finals.append(metrics[key])
    if len(finals) == q.size and "final_position" in metrics:
        metrics["final_position"] = float(np.linalg.norm(finals))
    return replace(result, states=states, params=params, metrics=metrics,
                   joint_positions={"convention": OFFSETS, "q_star": q.tolist()})


def _plain(v):
    if isinstance(v, bool | str) or v is None:
        return v
    if isinstance(v, tuple | list | np.ndarray):  # vectors and (N-DOF) matrices
        return np.asarray(v, dtype=float).tolist()
    return float(v)
