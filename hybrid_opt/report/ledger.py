"""The errata ledger of :mod:`symbolic.errata`, cached on disk (used by ``check`` and the
report)."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import sympy

import symbolic
from hybrid_opt.runtime.cache import atomic_write_text, cache_dir, key
from symbolic.errata import LedgerRow, ledger

__all__ = ["cached_ledger"]


def cached_ledger(models: tuple[str, ...] | None) -> list[LedgerRow]:
    """The ledger, cached on disk under a hash of every source file of ``symbolic`` and
    the SymPy version (the verdicts are SymPy's simplifications).

    The cache holds plain JSON (parsed, never evaluated); a corrupt entry is rebuilt; a
    cache that cannot be made or written (a read-only file system) is skipped: the ledger
    is derived and not stored.

    Parameters
    ----------
    models : tuple of str, optional
        Model ids; None: every model.

    Returns
    -------
    list of LedgerRow
        One row per printed entry compared with its derivation.
    """
    sources = sorted(Path(symbolic.__file__).parent.rglob("*.py"))
    digest = key(*(p.read_bytes() for p in sources), repr(models), sympy.__version__)
    try:
        path = cache_dir("ledger") / f"{digest}.json"
    except OSError:  # no usable cache folder: derive, store nothing
        return list(ledger(models))
    try:
        return [LedgerRow(**row) for row in json.loads(path.read_text())]
    except (OSError, ValueError, TypeError):
        rows = list(ledger(models))
        with contextlib.suppress(OSError):  # a read-only cache: the rows are still right
            atomic_write_text(path, json.dumps([r.as_dict() for r in rows]))
        return rows
