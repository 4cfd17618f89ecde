"""Run independent tasks serially, in a process pool or on a Dask cluster (docs/architecture.rst,
Packages).

:func:`run_map` applies a picklable top-level function to a list of tasks and returns the
results in task order, whichever executor runs them.  Nothing here draws random numbers:
a task that needs randomness carries its own seed (a :class:`numpy.random.SeedSequence`),
so the results do not depend on the executor, the number of workers or the scheduling.

* ``"serial"`` - a plain loop in this process;
* ``"pool"`` - :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start
  method (the default: IPOPT and the CasADi kernels are not thread-safe; ``func`` must be
  importable by the workers);
* ``"dask"`` - :class:`distributed.Client` on ``scheduler`` (an address such as
  ``"tcp://10.0.0.5:8786"`` or a client object); without one, a temporary local cluster
  of ``workers`` processes.  Needs the optional extra ``hybrid-opt[dask]``.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from itertools import repeat

from hybrid_opt.runtime.progress import Progress
from symbolic.errors import HybridOptError

__all__ = ["EXECUTORS", "ExecutorError", "run_map"]

EXECUTORS = ("serial", "pool", "dask")
#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 5.0


class ExecutorError(HybridOptError):
    """An unknown executor, a missing Dask installation or an unreachable scheduler."""


def _apply(func: Callable, task):
    if isinstance(task, dict):
        return func(**task)
    if isinstance(task, tuple):
        return func(*task)
    return func(task)


@contextlib.contextmanager
def _script_not_rerun(func: Callable):
    """Start spawn workers without re-running the user's ``__main__`` script.

    A spawned worker imports the parent's main script (``__file__`` / ``__spec__`` of
    ``__main__``) before it runs a task, so a plain script that calls a sweep at top level,
    without an ``if __name__ == "__main__":`` guard, would start the sweep again in every
    worker and fail.  The package's task functions do not live in ``__main__``, so while
    the workers start the script is hidden from :mod:`multiprocessing`; a ``func`` defined
    in ``__main__`` keeps the standard behaviour.
    """
    main = sys.modules.get("__main__")
    if main is None or getattr(func, "__module__", None) == "__main__":
        yield
        return
    saved = {a: main.__dict__[a] for a in ("__file__", "__spec__") if a in main.__dict__}
    main.__dict__.pop("__file__", None)
    main.__spec__ = None
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)


def _dask_client(scheduler, workers: int | None, timeout: float):
    """``(client, owned)``: a client on ``scheduler``; ``owned`` if this call made it."""
    try:
        import distributed
    except ImportError:
        raise ExecutorError("executor 'dask' needs dask[distributed]: "
                            "pip install 'hybrid-opt[dask]'") from None
    if scheduler is not None and not isinstance(scheduler, str):
        return scheduler, False  # a Client (or anything with map/gather) passed in
    if scheduler is None:
        cluster = distributed.LocalCluster(n_workers=workers or 1, processes=True,
                                           threads_per_worker=1, dashboard_address=None)
        return distributed.Client(cluster), True
    try:
        return distributed.Client(scheduler, timeout=timeout), True
    except Exception as exc:  # OSError, TimeoutError, ValueError (malformed address)
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ExecutorError(f"cannot reach the Dask scheduler {scheduler!r} within "
                            f"{timeout:g} s: {msg}") from None


def run_map(func: Callable, tasks: Sequence, *, executor: str = "pool", scheduler=None,
            workers: int | None = None, timeout: float = CONNECT_TIMEOUT,
            desc: str | None = None, progress: bool | None = None) -> list:
    """``[func(*task) for task in tasks]`` (``func(**task)`` for dicts), in task order.

    Parameters
    ----------
    func : callable
        A top-level (picklable, importable) function.
    tasks : sequence
        Tuples (positional arguments), dicts (keyword arguments) or single arguments.
    executor : {"pool", "serial", "dask"}
        Where the tasks run; ``scheduler`` implies nothing, choose ``"dask"`` for it.
    scheduler : str or distributed.Client, optional
        Dask scheduler address or client (``executor="dask"`` only).
    workers : int, optional
        Pool size (default: the CPU count) or the size of a temporary local Dask cluster.
    timeout : float
        Seconds to wait for the Dask scheduler.
    desc : str, optional
        Name of the computation on the progress bar (default: the function's name).
    progress : bool, optional
        A bar of finished tasks on stderr (:class:`hybrid_opt.runtime.progress.Progress`); default:
        only when stderr is a terminal (and not inside :func:`hybrid_opt.runtime.progress.quiet`).

    Returns
    -------
    list
        One result per task, in the order of ``tasks``; a task's exception is re-raised.
    """
    if executor not in EXECUTORS:
        raise ExecutorError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or workers < 1):
        raise ExecutorError(f"workers must be an integer >= 1, got {workers!r}")
    if scheduler is not None and executor != "dask":
        raise ExecutorError("a scheduler is for executor='dask'")
    tasks = list(tasks)
    name = desc or getattr(func, "__name__", "tasks").strip("_")
    with Progress(len(tasks), name, enabled=progress, min_total=2) as bar:
        return _run(func, tasks, executor, scheduler, workers, timeout, bar)


def _run(func: Callable, tasks: list, executor: str, scheduler, workers: int | None,
         timeout: float, bar: Progress) -> list:
    if executor == "serial" or not tasks:
        out = []
        for t in tasks:
            out.append(_apply(func, t))
            bar.step()
        return out
    if executor == "pool":
        size = min(workers or multiprocessing.cpu_count(), len(tasks))
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=size, mp_context=ctx) as pool:
            with _script_not_rerun(func):  # every worker starts during the submission
                results = pool.map(_apply, repeat(func), tasks)
            out = []
            for r in results:  # in task order, as they finish
                out.append(r)
                bar.step()
            return out
    client, owned = _dask_client(scheduler, workers, timeout)
    try:
        futures = client.map(_apply, [func] * len(tasks), tasks, pure=False)
        if bar.enabled:
            from distributed import as_completed

            for _ in as_completed(futures):
                bar.step()
        return client.gather(futures)
    finally:
        if owned:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
