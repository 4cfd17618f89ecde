"""The cvxpy solve of the convex designs (the Lyapunov and dwell-time SDPs, the bounded QP):
the installed solvers in a fixed order, the first one that settles the problem kept."""

from __future__ import annotations

__all__ = ["SETTLED", "solve_first"]

#: statuses that end the search in the SDPs (an infeasible verdict is an answer too)
SETTLED = ("optimal", "optimal_inaccurate", "infeasible")


def solve_first(prob, solvers=("CLARABEL", "SCS"), settled=SETTLED) -> tuple[str, str]:
    """Solve the cvxpy problem ``prob`` with each installed solver of ``solvers`` in turn
    until its status is one of ``settled``.

    Parameters
    ----------
    prob : cvxpy.Problem
        The problem.
    solvers : sequence of str
        Solver names in order of preference.
    settled : collection of str
        Statuses that end the search.

    Returns
    -------
    (str, str)
        The last solver tried and its status (``"none"``, ``"not solved"`` if none is
        installed; ``"solver error: ..."`` for a solver that raised).  The caller checks
        the status and the variables' values (and verifies the result independently).
    """
    import cvxpy as cp

    solver, status = "none", "not solved"
    for name in solvers:
        if name not in cp.installed_solvers():
            continue
        try:
            prob.solve(solver=name)
        except cp.error.SolverError as exc:
            solver, status = name, f"solver error: {str(exc).splitlines()[0][:80]}"
            continue
        solver, status = name, str(prob.status)
        if status in settled:
            break
    return solver, status
