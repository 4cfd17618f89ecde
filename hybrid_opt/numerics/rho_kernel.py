"""Spectral radii of a stack of small dense matrices by a compiled QR kernel, with a guard.

``numpy.linalg.eigvals`` on a stack of ``r x r`` matrices (``r`` = 2 .. 24 for the N-DOF
period maps of :mod:`hybrid_opt.continuous.ndof_rho`) costs far more per matrix than the
``~10 r^3`` flops of the QR algorithm (LAPACK workspace queries and per-matrix set-up).
:func:`spectral_radius` runs ``rho_kernel.c`` on the whole stack in one call: diagonal
balancing by powers of two (EISPACK ``balanc``), reduction to Hessenberg form by
stabilised elimination (``elmhes``) and the Francis double-shift QR iteration (``hqr``),
eigenvalues only,
then ``rho = max |lambda|``.  The spectral radius defines the stability of the period map
A_dis (2.28), (3.46).

Guard (a-posteriori, per matrix).  A kernel result is accepted only if

* the QR iteration converged (at most 60 iterations per eigenvalue),
* every eigenvalue is finite and their sum equals the trace (a similarity invariant) to
  ``TRACE_TOL * ||A||_F`` (a broken or diverged iteration fails this),
* no other eigenvalue lies within ``GAP * rho`` of the dominant one (``GAP = 1e-3``).
  Nearly repeated and defective dominant eigenvalues are ill-conditioned (a Jordan
  block of size ``k`` moves them by ``eps^(1/k)``), so two correct eigenvalue codes
  disagree there by far more than rounding; such matrices are recomputed with
  ``numpy.linalg.eigvals``, so the result equals the reference path where it is sensitive.

Every other rejected matrix is recomputed with ``numpy.linalg.eigvals`` as well.  The QR iteration
stops early once the eigenvalues left lie in a disc (the infinity norm of the remaining
block) of radius below ``(1 - 1e-2)`` times the largest modulus found: none of them can be
dominant or within the gap of the dominant one.  Not covered by the guard: a well separated
but ill-conditioned (strongly non-normal) dominant eigenvalue, where both codes are exact
for a matrix within rounding of the input and may differ by ``cond * eps``, as numpy and
scipy do between themselves.

Compilation: the shared library is built from the source with the system C compiler
(:func:`hybrid_opt.runtime.codegen.find_compiler`, flags :data:`CFLAGS` with :data:`NATIVE`, for
this CPU; the portable :data:`CFLAGS` alone where the compiler refuses them) once per
source/compiler/flags (and CPU, :func:`cpu_id`, for the native build), kept in the
per-user cache (:func:`hybrid_opt.runtime.cache.cache_dir`, sub-folder ``kernels``) under a
SHA-256 key of these, with a JSON sidecar recording the key and the library's own
SHA-256; it is loaded only if both match, else rebuilt.  Without a compiler, with
``HYBRID_OPT_NO_COMPILE=1`` or if the build fails, one
:class:`hybrid_opt.runtime.codegen.NoCompilerWarning` is emitted and numpy computes every rho.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import platform
import subprocess
import tempfile
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

from hybrid_opt.runtime.cache import atomic_write_bytes, atomic_write_text, cache_dir, key
from hybrid_opt.runtime.codegen import NoCompilerWarning, compile_mode, find_compiler

__all__ = ["spectral_radius", "spectral_radius_kernel", "kernel", "GAP", "TRACE_TOL",
           "FLAG_NAMES", "CFLAGS", "NATIVE", "cpu_id", "reset_kernel"]

#: relative distance of the nearest other eigenvalue below which rho goes to numpy (a
#: Jordan block of size 3 perturbed by 1e-14 splits by ~4e-5); at most the kernel's
#: early-stop margin STOP = 1e-2 (rho_kernel.c), which relies on it
GAP = 1e-3
_STOP = 1e-2
#: tolerance of the trace check, relative to ``||A||_F``
TRACE_TOL = 1e-10
#: meaning of the kernel's per-matrix flags
FLAG_NAMES = {0: "accepted", 1: "QR not converged", 2: "dominant eigenvalue clustered",
              3: "non-finite or trace mismatch"}

#: flags of the kernel build (part of the cache key); ``-fno-math-errno`` lets ``sqrt``
#: inline (results unchanged), no ``-ffast-math`` (the guard tests non-finite values)
CFLAGS = ("-O3", "-fno-math-errno", "-shared", "-fPIC")
#: tried first, for the building CPU (QR of a 14 x 14 matrix: 17.6 -> 15.6 us); the cache
#: key holds the CPU's identity (:func:`cpu_id`), so a cache shared between machines never
#: loads another CPU's build; where the compiler refuses them, the portable build
NATIVE = ("-march=native", "-funroll-loops")
_SOURCE_NAME = "rho_kernel.c"
_FORMAT = 1
_state: dict = {}


def _source() -> str:
    return resources.files("hybrid_opt.numerics").joinpath(_SOURCE_NAME).read_text(encoding="utf-8")


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load(lib: Path) -> ctypes.CDLL:
    dll = ctypes.CDLL(str(lib))
    fn = dll.rho_stack
    dbl = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.c_long, ctypes.c_int, dbl, ctypes.c_double, ctypes.c_double, dbl,
                   ctypes.POINTER(ctypes.c_int), dbl]
    fn.restype = ctypes.c_int
    return dll


def cpu_id() -> str:
    """A digest of this CPU's model and instruction-set flags (``/proc/cpuinfo``; else the
    platform's machine and processor names): part of the key of a ``-march=native`` build."""
    try:
        info = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
        lines = sorted({ln.strip() for ln in info.splitlines()
                        if ln.startswith(("model name", "flags", "Features", "CPU part"))})
        text = "\n".join(lines)
    except OSError:
        text = ""
    return key(text or f"{platform.machine()} {platform.processor()}")[:16]


def _build(src: str, cc: str, lib: Path, flags: tuple[str, ...] = CFLAGS) -> None:
    with tempfile.TemporaryDirectory(prefix="hybrid-opt-rho-") as tmp:
        c = Path(tmp) / _SOURCE_NAME
        c.write_text(src, encoding="utf-8")
        out = Path(tmp) / "rho_kernel.so"
        cmd = [cc, *flags, "-o", str(out), str(c), "-lm"]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=300,
                              check=False)
        if proc.returncode != 0 or not out.is_file():
            tail = (proc.stderr or proc.stdout).strip()[-1000:]
            raise RuntimeError(f"`{' '.join(cmd)}` failed ({proc.returncode}): {tail}")
        atomic_write_bytes(lib, out.read_bytes())


def _compile() -> ctypes.CDLL:
    """Build or load the cached kernel; raises ``RuntimeError`` with the reason if not."""
    if compile_mode() == "never":  # "cached" builds it: one small library per cache
        raise RuntimeError("compilation disabled by HYBRID_OPT_NO_COMPILE")
    cc = find_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (set CC or install cc/gcc)")
    src = _source()
    native = (*CFLAGS[:2], *NATIVE, *CFLAGS[2:])
    builds = ((native, key(src, cc, *native, "-lm", cpu_id())),
              (CFLAGS, key(src, cc, *CFLAGS, "-lm")))
    failure = None
    try:
        folder = cache_dir("kernels")
        for flags, digest in builds:
            lib = folder / f"rho_kernel-{digest[:24]}.so"
            sidecar = lib.with_suffix(".json")
            try:
                meta = json.loads(sidecar.read_text(encoding="utf-8"))
                if (lib.is_file() and meta.get("format") == _FORMAT
                        and meta.get("key") == digest and meta.get("lib_sha256") == _sha(lib)):
                    return _load(lib)
            except (OSError, ValueError, AttributeError):
                pass
            try:
                _build(src, cc, lib, flags)
            except RuntimeError as exc:  # e.g. a compiler without -march=native
                failure = exc
                continue
            atomic_write_text(sidecar, json.dumps({"format": _FORMAT, "key": digest,
                                                   "lib_sha256": _sha(lib), "compiler": cc,
                                                   "cflags": list(flags)}, indent=1) + "\n")
            return _load(lib)
    except (OSError, subprocess.SubprocessError) as exc:
        raise RuntimeError(f"rho kernel build failed: {exc}") from exc
    raise RuntimeError(f"rho kernel build failed: {failure}")


def kernel() -> ctypes.CDLL | None:
    """The loaded kernel library, or None (after one :class:`NoCompilerWarning`).

    The outcome is remembered per process and per ``HYBRID_OPT_NO_COMPILE`` setting.
    """
    mode = os.environ.get("HYBRID_OPT_NO_COMPILE", "")
    if mode not in _state:
        try:
            _state[mode] = _compile()
        except RuntimeError as exc:
            warnings.warn(f"{exc}; spectral radii by numpy.linalg.eigvals",
                          NoCompilerWarning, stacklevel=3)
            _state[mode] = None
    return _state[mode]


def reset_kernel() -> None:
    """Forget the loaded (or failed) kernel: the next call builds or loads it again."""
    _state.clear()


def spectral_radius_kernel(M: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Kernel only: ``(rho, flag)`` for a stack ``(..., r, r)``, or None without kernel.

    ``flag`` is 0 where the guard accepted rho (see :data:`FLAG_NAMES`); other entries of
    ``rho`` are the kernel's unchecked values (or -1 where QR did not converge).
    """
    dll = kernel()
    if dll is None:
        return None
    M = np.asarray(M, dtype=float)
    r = M.shape[-1]
    flat = np.ascontiguousarray(M.reshape((-1, r, r)))
    count = flat.shape[0]
    rho = np.empty(count)
    flag = np.empty(count, dtype=np.intc)
    work = np.empty(r * r + 3 * r)
    dp = ctypes.POINTER(ctypes.c_double)
    dll.rho_stack(count, r, flat.ctypes.data_as(dp), min(GAP, _STOP), TRACE_TOL,
                  rho.ctypes.data_as(dp), flag.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                  work.ctypes.data_as(dp))
    shape = M.shape[:-2]
    return rho.reshape(shape), flag.reshape(shape)


def spectral_radius(M: np.ndarray) -> np.ndarray:
    """Spectral radius of every matrix of a stack ``(..., r, r)`` (guarded kernel).

    Parameters
    ----------
    M : numpy.ndarray
        Real square matrices, shape ``(..., r, r)``.

    Returns
    -------
    numpy.ndarray
        ``max |eig|`` per matrix, shape ``M.shape[:-2]``: the kernel's value where the
        guard accepts it, ``numpy.linalg.eigvals`` elsewhere and without a compiler.
    """
    M = np.asarray(M, dtype=float)
    if M.shape[-1] == 1:
        return np.abs(M[..., 0, 0])
    res = spectral_radius_kernel(M) if M.shape[-1] >= 2 and M.size else None
    if res is None:
        return np.abs(np.linalg.eigvals(M)).max(axis=-1)
    rho, flag = res
    bad = flag != 0
    if np.any(bad):
        rho[bad] = np.abs(np.linalg.eigvals(M[bad])).max(axis=-1)
    return rho
