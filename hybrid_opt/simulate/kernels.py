"""Accumulated step functions: built once, compiled to C once, fed by numpy buffers.

A step function ``(X, [c,] *static) -> (X1, y)`` (:mod:`hybrid_opt.digital.steps`) is
accumulated over :data:`CHUNK` steps by ``mapaccum`` and wrapped so that the static inputs
(parameters ``p``, simulation vector ``s``, discretisation ``e``) are plain vectors, not
repeated per step. The wrapper is compiled by :func:`hybrid_opt.runtime.codegen.compiled` (C, kept
in the on-disk cache; the CasADi VM with a :class:`~hybrid_opt.runtime.codegen.NoCompilerWarning`
without a compiler or with ``HYBRID_OPT_NO_COMPILE=1``) and memoised per process, keyed by
the model and the parameter-independent configuration only (the step builder's arguments),
so one kernel serves every parameter value and every duration.

A run of ``N`` steps calls the kernel ``ceil(N / CHUNK)`` times through
``Function.buffer`` on slices of preallocated numpy arrays (no DM conversion); the last
chunk is padded with zero step inputs and its extra columns are discarded. Each step is
the same arithmetic as in one ``mapaccum`` over all ``N`` steps, so chunking does not
change the result.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from functools import lru_cache

import casadi as ca
import numpy as np

from hybrid_opt.digital import steps as _steps
from hybrid_opt.runtime.codegen import compile_mode, compiled

#: steps per kernel call
CHUNK = 256

#: step builders by name (their arguments are the configuration part of the key)
BUILDERS = {
    "continuous": _steps.continuous_step,
    "sampled": _steps.sampled_step,
    "ideal": _steps.ideal_step,
}


def compile_disabled() -> bool:
    """True if ``HYBRID_OPT_NO_COMPILE`` asks for the CasADi VM (``cached``: not disabled,
    :func:`hybrid_opt.runtime.codegen.compiled` loads what the cache holds)."""
    return compile_mode() == "never"


class Accumulator:
    """``n`` steps of a step function from ``X0``, run chunk by chunk (module doc).

    Parameters
    ----------
    step : casadi.Function
        ``(X, c, *static) -> (X1, y)`` if ``mapped``, else ``(X, *static) -> (X1, y)``.
    mapped : bool
        Whether input 1 is a per-step input (a column per step).
    compile_c : bool
        Compile the chunk function with :func:`hybrid_opt.runtime.codegen.compiled` (which itself
        falls back to the VM, with its warning, when it cannot compile).
    """

    def __init__(self, step: ca.Function, mapped: bool, compile_c: bool = True) -> None:
        self.step = step
        self.mapped = mapped
        self.nx = step.nnz_in(0)
        self.nc = step.nnz_in(1) if mapped else 0
        self.ny = step.nnz_out(1)
        self.n_static = step.n_in() - (2 if mapped else 1)
        acc = step.mapaccum(f"{step.name()}_acc", CHUNK)
        ins = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
        if mapped:
            ins[1] = ca.MX.sym(step.name_in(1), self.nc, CHUNK)
        outs = acc.call(ins)  # static inputs broadcast to every step
        names_in = [step.name_in(i) for i in range(step.n_in())]
        fun = ca.Function(f"{step.name()}_chunk{CHUNK}", ins, outs, names_in, ["Xs", "Ys"])
        self.fun = compiled(fun) if compile_c else fun

    def run(self, X0: np.ndarray, static: tuple[np.ndarray, ...], c: np.ndarray | None = None,
            n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States after each step and step outputs, as ``(n, nx)`` and ``(n, ny)`` arrays.

        ``static`` are the inputs after ``X`` (and ``c``) as vectors; ``c`` is ``(n, nc)``,
        a row per step, for a mapped step, else give the number of steps ``n``. Row ``k``
        of the states is ``X_{k+1}``.

        Parameters
        ----------
        X0 : numpy.ndarray
            Initial state.
        static : tuple of numpy.ndarray
            The step's other inputs, the same every step.
        c : numpy.ndarray, optional
            Per-step inputs, ``(n, nc)``.
        n : int, optional
            Number of steps when there is no ``c``.
        """
        if self.mapped:
            if c is None or c.ndim != 2 or c.shape[1] != self.nc:
                raise ValueError(f"{self.step.name()}: c must be (steps, {self.nc})")
            n = c.shape[0]
        elif n is None:
            raise ValueError(f"{self.step.name()}: give the number of steps n")
        chunks = -(-n // CHUNK)
        rows = chunks * CHUNK
        x0 = np.ascontiguousarray(X0, dtype=float).ravel()
        st = [np.ascontiguousarray(a, dtype=float).ravel() for a in static]
        if len(st) != self.n_static:
            raise ValueError(f"{self.step.name()}: {len(st)} static inputs, "
                             f"expected {self.n_static}")
        cc = None
        if self.mapped:
            cc = np.zeros((rows, self.nc))
            cc[:n] = c
        xs = np.empty((rows, self.nx))
        ys = np.empty((rows, self.ny))
        try:
            buf, trigger = self.fun.buffer()
        except (RuntimeError, NotImplementedError, TypeError, AttributeError):
            buf = trigger = None
        first = 2 if self.mapped else 1
        if buf is not None:
            for i, a in enumerate(st):
                buf.set_arg(first + i, memoryview(a))
        for k in range(chunks):
            lo, hi = k * CHUNK, (k + 1) * CHUNK
            xk = x0 if k == 0 else xs[lo - 1]
            if buf is None:  # plain call (DM conversion once per chunk)
                args = [xk] + ([cc[lo:hi].T] if self.mapped else []) + st
                out_x, out_y = self.fun(*args)
                xs[lo:hi] = np.asarray(out_x).T
                ys[lo:hi] = np.asarray(out_y).T
                continue
            buf.set_arg(0, memoryview(xk))
            if self.mapped:
                buf.set_arg(1, memoryview(cc[lo:hi]))
            buf.set_res(0, memoryview(xs[lo:hi]))
            buf.set_res(1, memoryview(ys[lo:hi]))
            trigger()
        return xs[:n], ys[:n]


@lru_cache(maxsize=128)
def _accumulator(kind: str, args: tuple, no_compile: bool) -> Accumulator:
    del no_compile  # part of the key only; compiled() reads the environment itself
    return Accumulator(BUILDERS[kind](*args), mapped=kind != "ideal")


#: a replacement of the kernels in this context (:func:`substituted`)
_SUBSTITUTE: ContextVar[Callable | None] = ContextVar("hybrid_opt_kernel_substitute",
                                                      default=None)


@contextmanager
def substituted(factory: Callable) -> Iterator[None]:
    """Within the block, ``factory(kind, args)`` may replace a kernel: it returns an object
    with :meth:`Accumulator.run`'s signature, or None to keep the built one.  ``kind`` is
    ``"sampled"``, ``"continuous"``, ``"ideal"`` or ``"ndof-<kind>"``
    (:func:`hybrid_opt.simulate.ndof_steps.kernel`), ``args`` the step builder's arguments.
    The software-in-the-loop run (:mod:`hybrid_opt.export.sil`) puts the compiled C
    controller in place of the sampled step this way."""
    token = _SUBSTITUTE.set(factory)
    try:
        yield
    finally:
        _SUBSTITUTE.reset(token)


def substitute(kind: str, args: tuple):
    """The replacement kernel of :func:`substituted` for ``kind``, or None.

    Parameters
    ----------
    kind : str
        ``"sampled"``, ``"continuous"``, ``"ideal"`` or ``"ndof-<kind>"``.
    args : tuple
        The step builder's arguments, passed on to the factory.

    Returns
    -------
    object or None
        The factory's kernel (:meth:`Accumulator.run`'s signature), None outside a
        :func:`substituted` block or when the factory keeps the built one.
    """
    factory = _SUBSTITUTE.get()
    return None if factory is None else factory(kind, tuple(args))


def accumulator(kind: str, *args) -> Accumulator:
    """The memoised, compiled kernel of ``BUILDERS[kind](*args)`` (or its replacement,
    :func:`substituted`).

    The key holds whether compilation is disabled, so a kernel built on the VM (for
    instance under ``HYBRID_OPT_NO_COMPILE=1``) is not reused once compiling is allowed.

    Parameters
    ----------
    kind : str
        A key of :data:`BUILDERS`.
    *args
        The builder's (hashable) arguments.
    """
    other = substitute(kind, args)
    if other is not None:
        return other
    return _accumulator(kind, tuple(args), compile_disabled())


def clear() -> None:
    """Forget the memoised kernels (the step functions and disk cache stay)."""
    _accumulator.cache_clear()
