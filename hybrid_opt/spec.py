"""Parsing of the CLI's value SPECs (DESIGN.md section 4) and of ``LO:HI`` ranges.

A SPEC is a number (``0.5``), a comma list (``0,0.5,1``) or ``start:stop:count``
(``count`` points including both ends) with an optional ``:log`` for log spacing
(``1:1e7:200:log``).  Values are parsed with :func:`float`, never evaluated.
"""

from __future__ import annotations

import math

import numpy as np

from symbolic.errors import HybridOptError

__all__ = ["SpecError", "parse_spec", "parse_range", "MAX_COUNT"]

#: largest ``count`` of a ``start:stop:count`` SPEC
MAX_COUNT = 10_000_000


class SpecError(HybridOptError):
    """A malformed SPEC or range."""


def _num(text: str, what: str) -> float:
    try:
        v = float(text.strip())
    except ValueError:
        raise SpecError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise SpecError(f"{what}: {text.strip()!r} is not a finite number")
    return v


def parse_spec(text: str, what: str = "SPEC") -> np.ndarray:
    """Values of a SPEC: ``x``, ``a,b,c`` or ``start:stop:count[:log]``.

    Parameters
    ----------
    text : str
        The SPEC.
    what : str
        Name used in error messages (``--n``, ``--ke``).

    Returns
    -------
    numpy.ndarray
        1-D float array (not empty).

    Raises
    ------
    SpecError
        Empty or malformed SPEC, ``count < 1`` or above :data:`MAX_COUNT`, log spacing
        with a non-positive end.
    """
    s = (text or "").strip()
    if not s:
        raise SpecError(f"{what}: empty SPEC (give a number, a comma list or start:stop:count)")
    if ":" in s:
        parts = s.split(":")
        log = parts[-1].strip().lower() == "log"
        if log:
            parts = parts[:-1]
        if len(parts) != 3:
            raise SpecError(f"{what}: {s!r} is not start:stop:count[:log]")
        a, b = _num(parts[0], what), _num(parts[1], what)
        try:
            count = int(parts[2].strip())
        except ValueError:
            raise SpecError(f"{what}: count {parts[2].strip()!r} is not an integer") from None
        if not 1 <= count <= MAX_COUNT:
            raise SpecError(f"{what}: count must be in 1..{MAX_COUNT}, got {count}")
        if log:
            if a <= 0 or b <= 0:
                raise SpecError(f"{what}: log spacing needs start and stop > 0, got {s!r}")
            return np.geomspace(a, b, count)
        return np.linspace(a, b, count)
    items = s.split(",")
    if any(not it.strip() for it in items):
        raise SpecError(f"{what}: {s!r} has an empty item")
    return np.array([_num(it, what) for it in items], dtype=float)


def parse_range(text: str, what: str = "--ke-range") -> tuple[float, float]:
    """``LO:HI`` with ``0 <= LO < HI``."""
    s = (text or "").strip()
    parts = s.split(":")
    if len(parts) != 2:
        raise SpecError(f"{what}: expected LO:HI, got {s!r}")
    lo, hi = _num(parts[0], what), _num(parts[1], what)
    if lo < 0 or not hi > lo:
        raise SpecError(f"{what}: need 0 <= LO < HI, got {s!r}")
    return lo, hi
