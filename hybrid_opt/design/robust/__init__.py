"""Robust design beyond the thesis: the widest stable ``k_e`` range and minimax tracking.

The thesis designs ``K_h`` (3.58), (5.96), (5.111) at one known stiffness ``k_e`` and picks
``n`` by inspecting stability maps (Figures 3.x, 5.x).  Here ``n`` (optionally ``delta``) and
one **fixed** reset gain ``K`` (``edot_d = K X_i``, the same at every ``k_e``: the controller
does not know the environment) are chosen by IPOPT through the differentiable CasADi
one-period map (3.45)-(3.48) :func:`hybrid_opt.continuous.period_map.period_function`::

    A(K, n, delta; k_e) = A_dis + B_dis K                                    (3.60), (5.110)

Stability (Theorem 2) on a ``k_e`` grid is imposed with the smooth upper bound
``r_P(A) = |A^P|_F^(1/P) >= rho(A)`` of :mod:`hybrid_opt.design.gamma`
(``P = 2^SQUARINGS``): ``r_P <= 1 - margin`` implies ``rho <= 1 - margin``.

Widest stable range (:func:`robust_range`)
------------------------------------------
Decision variables ``K`` (models with a free reset input), ``n`` and ``delta`` when bounds
are given.  The upper end is searched over a fixed grid ``G`` of ``points`` values uniform
in ``log(1 + k_e)`` on ``[0, ke_cap]`` (linear near 0, logarithmic for large ``k_e``): for a
level ``L`` IPOPT solves::

    min J_nom(K, n, delta)
    s.t. log r_P(A(K, n, delta; k)) <= log(1 - margin)   for k in G[:L] and exchange points
         J_nom(K, n, delta) <= J_nom(thesis design) + track_tol

and level ``L`` is accepted only if the solve succeeds, the exact ``rho`` meets the bound and
``rho <= 1 - margin/2`` on a 10x finer grid of ``[0, G[L-1]]``; otherwise the local maxima
of ``rho`` on the fine grid are added as constraints and the NLP re-solved (a
semi-infinite exchange, up to :data:`EXCHANGE_ROUNDS` rounds: stable sets in ``k_e`` are
not intervals, narrow unstable windows fall between grid points).  Feasibility is monotone
in ``L`` (nested constraints), so ``L`` is found by bisection, warm-started.  ``J_nom`` is
the tracking objective of :func:`hybrid_opt.design.gamma.tracking_error` (deviation of the
sampled response over ``periods`` periods from the desired ``A_d`` (3.53), (5.92), (5.103)),
averaged over the nominal stiffnesses ``k_nominal`` (default free space): without it
``K = 0`` (no reset correction) is a trivially robust and useless answer.  The thesis
design it is compared with is the Moore-Penrose gain (3.58) at ``n = baseline_n``
recomputed at every ``k_e`` (``scheduled``: it needs the stiffness), and the same gain
fixed at ``k_nominal[0]``.  The reported ``k_max`` is the end of the chosen design's first
stable interval (``rho < 1``, bisected like the baseline's), verified on a 10x finer grid.

Between the last feasible and the first infeasible level the upper end is refined by
:data:`REFINE` bisection steps in ``log(1 + k_e)`` (stability on ``G[:L]`` and the trial end).

With ``delta`` free (``delta_bounds``) each NLP is solved first with ``delta`` pinned at its
start value, then free from that solution (the free problem alone often runs out of
iterations); if the free solve fails the pinned solution is kept (``solver['delta']`` says
which).  The range is neither monotone nor unimodal in ``delta`` (rigid-1dof, preset 2.33:
first ``rho >= 1`` at about 3.0e4, 2.2e4, 1.8e4, 2.2e4 N/m for ``delta`` = 0.01, 0.05,
0.07, 0.1 s at ``n = 0.5``) and IPOPT is local, so :func:`robust_range` starts ``delta`` at
the given value and at both bounds, and a task keeps its optimum's ``n``, ``K`` with
``delta`` at the start value if that is verified wider.

Minimax tracking (:func:`robust_minimax`)
-----------------------------------------
Epigraph form over a grid ``k_j`` of ``[k_lo, k_hi]``::

    min t   s.t.   log J(K, n, delta; k_j) <= t,   log r_P(A(K, n, delta; k_j)) <= log(1 - margin)

started from the best Moore-Penrose gain of the grid used as a fixed gain; the local maxima
of ``J`` on the 10x finer grid that exceed ``t`` are added to the grid and the NLP re-solved
(exchange, as for the range).  ``J`` of one fixed gain varies by orders of magnitude over
``k_e`` (the plant and the desired map (3.53) both change with ``k_e``; the thesis's
scheduled gain (3.58) is recomputed for each, a fixed gain cannot be).

Both are verified after the solve, never by the solver status alone: IPOPT must report
success (else :class:`RobustSolveError`), and ``rho`` (``numpy.linalg.eigvals``) and ``J``
are evaluated on a grid 10x finer (:func:`hybrid_opt.design.lyapunov.ke_grids`).  For the
range, ``k_max`` is cut back to the last fine-grid point before the first ``rho >= 1`` if
the fine grid finds one (``shrunk``); models without a reset input (``rigid-1dof``) are
verified with :func:`hybrid_opt.analysis.stability.stability_map` itself.

Sweeps (several start values of ``n``, the certificate map of
:mod:`hybrid_opt.figures.designs`) run through :func:`hybrid_opt.runtime.executor.run_map`.
"""


from hybrid_opt.design.robust.minimax import robust_minimax
from hybrid_opt.design.robust.model import SQUARINGS, RobustModel, RobustSolveError, first_crossing
from hybrid_opt.design.robust.range import robust_range
from hybrid_opt.design.robust.results import RobustMinimax, RobustRange, to_json
from hybrid_opt.design.robust.settings import RobustSettings

__all__ = ["RobustSolveError", "RobustRange", "RobustMinimax", "RobustSettings", "RobustModel",
           "robust_range", "robust_minimax", "first_crossing", "to_json", "SQUARINGS"]
