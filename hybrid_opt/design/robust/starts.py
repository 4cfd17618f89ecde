"""Multi-start driver of the robust designs: one task per start over the executor."""

from __future__ import annotations

from hybrid_opt.design.infeasible import guarded, infeasible_row
from hybrid_opt.design.robust.model import RobustSolveError
from hybrid_opt.runtime.executor import run_map

__all__ = ["run_starts"]


def run_starts(func, tasks, executor, scheduler, workers, ns) -> tuple[list, list]:
    """Run the start tasks; a failed start is a row (``feasible`` false, the ``reason``, the
    best ``rho`` reached; ``error`` repeats the reason), refused only if all fail.

    Parameters
    ----------
    func : callable
        The start task (``range_task``, ``minimax_task``).
    tasks : list of tuple
        Its arguments per start.
    executor, scheduler, workers
        As for :func:`hybrid_opt.runtime.executor.run_map` (serial for one start).
    ns : sequence of float
        The start ``n`` of each task (rows of the failed starts).
    """
    if len(tasks) == 1 and scheduler is None:
        executor = "serial"
    out = run_map(guarded, [(func, *t) for t in tasks], executor=executor,
                  scheduler=scheduler, workers=workers, desc="robust starts")
    ok = [r for r, _, _ in out if r is not None]
    if not ok:
        raise RobustSolveError(out[0][1] if len(out) == 1 else
                               f"every start failed; first: {out[0][1]}")
    failed = [{"n_start": float(v), "error": e, **infeasible_row(e, best)}
              for v, (_, e, best) in zip(ns, out, strict=True) if e is not None]
    return ok, failed
