"""Compile a :class:`casadi.Function` to C, cache the shared library and load it.

:func:`compiled` generates C for a function (CasADi's code generator, the same
as ``Function.generate``), builds it with the system C compiler into a
temporary folder and keeps the shared library in the per-user cache
(:func:`hybrid_opt.runtime.cache.cache_dir`), keyed by a SHA-256 of
``fun.serialize()``, the compiler, its flags and the CasADi version.  A JSON
sidecar next to the library records that key and the library's own SHA-256; the
library is loaded with :func:`casadi.external` only if both match, otherwise it
is rebuilt.  Without a working compiler (or with ``HYBRID_OPT_NO_COMPILE=1``)
the original function, evaluated by the CasADi virtual machine, is returned
after a :class:`NoCompilerWarning`.

Environment
-----------
``HYBRID_OPT_NO_COMPILE``
    Set to ``1`` (any value but ``""``/``0``/``cached``) to skip compilation; ``cached``
    loads a library the cache already holds and uses the VM for the rest, never running
    the compiler for a CasADi function (the test suite's default: the libraries
    ``hybrid-opt reproduce`` built are used, a one-off function is not worth a compiler
    run; the one ρ kernel of :mod:`hybrid_opt.numerics.rho_kernel` is still built).
``CC``
    C compiler to use instead of ``cc``/``gcc``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

from hybrid_opt.runtime.cache import atomic_write_bytes, atomic_write_text, cache_dir, key

__all__ = ["NoCompilerWarning", "CFLAGS", "compiled", "find_compiler", "build_count",
           "compile_mode"]

#: Flags passed to the C compiler (part of the cache key).
CFLAGS: tuple[str, ...] = ("-O2", "-shared", "-fPIC")
_LIBS: tuple[str, ...] = ("-lm",)
_TIMEOUT_S = 600.0
_SIDECAR_FORMAT = 1

_builds = 0


class NoCompilerWarning(RuntimeWarning):
    """No usable C compiler (or compilation disabled or failed): the CasADi VM is used."""


def build_count() -> int:
    """Number of C compilations performed by :func:`compiled` in this process."""
    return _builds


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set, else ``cc``, else ``gcc``; None if absent."""
    env = os.environ.get("CC")
    candidates = [env] if env else ["cc", "gcc"]
    for cand in candidates:
        path = shutil.which(cand)
        if path:
            return path
    return None


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _entry_is_valid(lib: Path, sidecar: Path, digest: str) -> bool:
    """True if ``sidecar`` records ``digest`` and the SHA-256 of ``lib``."""
    try:
        meta = json.loads(sidecar.read_text(encoding="utf-8"))
        return (
            isinstance(meta, dict)
            and meta.get("format") == _SIDECAR_FORMAT
            and meta.get("key") == digest
            and meta.get("lib_sha256") == _sha256_file(lib)
        )
    except (OSError, ValueError):
        return False


def _build(fun: ca.Function, cc: str, lib: Path) -> None:
    """Generate C for ``fun`` and compile it into ``lib`` (written atomically).

    Everything happens in a fresh temporary folder; the current working directory
    is never touched.  Raises ``OSError``/``subprocess`` errors/``RuntimeError``.
    """
    global _builds
    name = fun.name()
    with tempfile.TemporaryDirectory(prefix="hybrid-opt-cg-") as tmp:
        gen = ca.CodeGenerator(f"{name}_gen.c", {"with_header": False, "main": False})
        gen.add(fun)
        src = gen.generate(tmp + os.sep)
        out = Path(tmp) / f"{name}.so"
        cmd = [cc, *CFLAGS, "-o", str(out), src, *_LIBS]
        _builds += 1
        proc = subprocess.run(
            cmd, cwd=tmp, capture_output=True, text=True, timeout=_TIMEOUT_S, check=False
        )
        if proc.returncode != 0 or not out.is_file():
            tail = (proc.stderr or proc.stdout).strip()[-2000:]
            raise RuntimeError(f"`{' '.join(cmd)}` failed ({proc.returncode}): {tail}")
        atomic_write_bytes(lib, out.read_bytes())


def _fallback(fun: ca.Function, why: str) -> ca.Function:
    warnings.warn(
        f"{why}; using the CasADi virtual machine for {fun.name()!r}",
        NoCompilerWarning,
        stacklevel=3,
    )
    return fun


def compile_mode() -> str:
    """``"always"``, ``"cached"`` or ``"never"`` from ``HYBRID_OPT_NO_COMPILE`` (module doc)."""
    value = os.environ.get("HYBRID_OPT_NO_COMPILE", "")
    return "always" if value in ("", "0") else "cached" if value == "cached" else "never"


def compiled(fun: ca.Function, *, cache: bool = True) -> ca.Function:
    """Return ``fun`` compiled to native code, or ``fun`` itself if that is impossible.

    Parameters
    ----------
    fun : casadi.Function
        Function to compile (SX or MX, anything CasADi can code-generate).
    cache : bool, optional
        Keep the library in the per-user cache and reuse it on later calls (in
        this or another process).  With ``False`` the library is built in a
        temporary folder that is removed once the library is loaded.

    Returns
    -------
    casadi.Function
        A :func:`casadi.external` function with the same name, inputs and
        outputs as ``fun`` (evaluation only: the generated code contains no
        derivatives, differentiate ``fun`` and compile the derivative instead),
        or ``fun`` itself if no C compiler is found, compilation fails or
        ``HYBRID_OPT_NO_COMPILE=1``; in these cases a
        :class:`NoCompilerWarning` is emitted.  Never raises for these reasons.

    Notes
    -----
    The cache entry ``<name>-<key>.so`` is accompanied by ``<name>-<key>.json``
    recording the key and the library's SHA-256; an entry whose sidecar is
    missing, unreadable or does not match is rebuilt.  Files are replaced
    atomically, never modified in place, so libraries already loaded stay valid.
    """
    mode = compile_mode()
    if mode == "never":
        return _fallback(fun, "compilation disabled by HYBRID_OPT_NO_COMPILE")
    cc = find_compiler()
    if cc is None:
        return _fallback(fun, "no C compiler found (set CC or install cc/gcc)")
    name = fun.name()
    digest = key(fun.serialize(), cc, *CFLAGS, *_LIBS, ca.__version__)
    folder = None
    if cache:
        try:
            folder = cache_dir("codegen")
        except (OSError, ValueError) as exc:
            warnings.warn(
                f"cache unusable ({exc}); compiling without cache", RuntimeWarning, stacklevel=2
            )
    if folder is None and mode == "cached":
        return _fallback(fun, "HYBRID_OPT_NO_COMPILE=cached and no cache")
    try:
        if folder is None:
            with tempfile.TemporaryDirectory(prefix="hybrid-opt-lib-") as tmp:
                lib = Path(tmp) / f"{name}.so"
                _build(fun, cc, lib)
                return ca.external(name, str(lib))
        lib = folder / f"{name}-{digest[:24]}.so"
        sidecar = lib.with_suffix(".json")
        if lib.is_file() and _entry_is_valid(lib, sidecar, digest):
            try:
                return ca.external(name, str(lib))
            except RuntimeError:
                pass  # unloadable despite a matching sidecar: rebuild below
        if mode == "cached":
            return _fallback(fun, f"HYBRID_OPT_NO_COMPILE=cached and {name!r} is not in the "
                                  "cache")
        _build(fun, cc, lib)
        meta = {
            "format": _SIDECAR_FORMAT,
            "key": digest,
            "lib_sha256": _sha256_file(lib),
            "name": name,
            "compiler": cc,
            "cflags": list(CFLAGS),
            "casadi": ca.__version__,
        }
        atomic_write_text(sidecar, json.dumps(meta, indent=1) + "\n")
        return ca.external(name, str(lib))
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        return _fallback(fun, f"compilation of {name!r} failed: {exc}")
