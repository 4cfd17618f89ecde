"""The simulator's entry point: :func:`simulate` dispatches to the 1-DOF simulator
(:mod:`hybrid_opt.simulate.run`) or the N-DOF one (:mod:`hybrid_opt.simulate.ndof`)."""

from __future__ import annotations

from hybrid_opt.simulate.ndof import simulate_ndof
from hybrid_opt.simulate.result import SimulationResult
from hybrid_opt.simulate.run import simulate_1dof
from symbolic.models import FLEXIBLE_NDOF, NDOF

__all__ = ["simulate"]


def simulate(model: str, *, controller: str = "hybrid", n: float = 0.5, delta: float = 0.05,
             k_e: float = 100.0, duration: float = 1.0, dt: float = 0.001,
             preset: str | None = None, overrides: dict | None = None,
             metrics: bool = True, **options) -> SimulationResult:
    """Simulate ``controller`` on ``model``'s plant (thesis 2.8, 3.4, 5.1.6, chapter 6).

    Parameters
    ----------
    model : str
        Model id: rigid-1dof, rigid-1dof-pd, flexible-1dof, flexible-1dof-pd, lwr-joint
        (and the -measured variants, simulated with the same laws); rigid-ndof-linear and
        rigid-ndof-nonlinear (chapter 4, option ``dof``) by
        :func:`hybrid_opt.simulate.ndof.simulate_ndof`.
    controller : {"hybrid", "impedance", "admittance", "ideal"}
        The switched controller (2.13) with admittance fraction ``n`` and period ``delta``;
        either law alone; or the desired impedance (2.2), (5.4), (6.12) itself.
    n, delta : float
        Admittance fraction and switching period (s) of the hybrid controller.
    k_e : float
        Environment stiffness (2.35).
    duration, dt : float
        Length of the run and the output / integration step (s).
    preset : str, optional
        Parameter preset (``2.33``, ``2.34``, ``5.58``, ``6.5`` ...).
    overrides : dict, optional
        Parameter values (``--set``).
    metrics : bool, optional
        Compute :attr:`SimulationResult.metrics`, which needs the ideal run; with
        ``False`` the ideal run is skipped (unless it is the controller) and ``metrics``
        is empty.
    **options
        See :class:`hybrid_opt.simulate.options.Options`; also ``m_hat`` (the controller's
        mass estimate, a model parameter) accepted directly.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationInputError
        Bad options (one-line message naming the option).
    SimulationDivergedError
        The run blew up (with ``on_diverge="raise"``, the default); the message gives the
        time.
    """
    if model in FLEXIBLE_NDOF:  # the N-DOF flexible arm (hybrid_opt.simulate.flexible_ndof)
        from hybrid_opt.simulate.flexible_ndof_result import simulate_flexible_result

        run = simulate_flexible_result
    else:
        run = simulate_ndof if model in NDOF else simulate_1dof
    return run(model, controller=controller, n=n, delta=delta, k_e=k_e, duration=duration,
               dt=dt, preset=preset, overrides=overrides, metrics=metrics, **options)
