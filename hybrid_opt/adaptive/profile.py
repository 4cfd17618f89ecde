"""Stiffness profiles: an environment whose ``k_e`` changes along ``x`` or in time.

A PROFILE is a JSON list of segments, all of one kind::

    [{"x_from": 0.50, "x_to": 0.52, "k_e": 500}, {"x_from": 0.52, "x_to": 0.60, "k_e": 5000}]
    [{"t_from": 0.0,  "t_to": 0.4,  "k_e": 0},   {"t_from": 0.4,  "t_to": 1.0,  "k_e": 2000}]

Segments are half-open ``[from, to)``, sorted by ``from``, non-overlapping (``to`` of one
``<=`` ``from`` of the next; touching is allowed), ``from < to``, ``k_e >= 0`` (N/m).
Outside every segment (gaps, before the first, after the last) ``k_e = 0``.

* An ``x`` profile is a layered surface, the spring (2.35) with a position-dependent
  stiffness: ``F_ext(x) = -int_{x_s}^{x} k_e(s) ds`` for ``x > x_s = x_from`` of the first
  segment, ``0`` before it (the force is continuous and its slope is ``-k_e(x)``), approached
  from below (:meth:`Profile.force`).
* A ``t`` profile is a surface whose stiffness steps in time: ``F_ext(t, x) = -k_e(t)
  max(x - x_s, 0)`` with the surface ``x_s`` given by the caller (:meth:`Profile.force`).

:func:`parse_profile` (JSON text or an already decoded list) and :func:`load_profile` (a
file) are what ``hybrid-opt simulate ... --profile PROFILE`` calls; they raise
:class:`ProfileError` with a one-line message (the CLI prints it and exits with 2).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.errors import HybridOptError

__all__ = ["ProfileError", "Profile", "parse_profile", "load_profile", "KINDS"]

#: the two kinds of segment and their keys
KINDS = {"x": ("x_from", "x_to", "k_e"), "t": ("t_from", "t_to", "k_e")}


class ProfileError(HybridOptError):
    """A PROFILE that is not a sorted, non-overlapping list of segments with ``k_e >= 0``."""


@dataclass(frozen=True)
class Profile:
    """A validated stiffness profile (module doc).

    Attributes
    ----------
    kind : {"x", "t"}
        Segments along the position or in time.
    lo, hi, k_e : numpy.ndarray
        Segment starts, ends and stiffnesses (sorted, non-overlapping).
    """

    kind: str
    lo: np.ndarray
    hi: np.ndarray
    k_e: np.ndarray

    def stiffness(self, v) -> np.ndarray | float:
        """``k_e`` at positions (``x`` profile) or times (``t`` profile) ``v``; 0 outside."""
        a = np.asarray(v, dtype=float)
        i = np.searchsorted(self.lo, a, side="right") - 1
        ok = (i >= 0) & (a < self.hi[np.clip(i, 0, None)])
        out = np.where(ok, self.k_e[np.clip(i, 0, None)], 0.0)
        return float(out) if out.ndim == 0 else out

    def force(self, x, t=None, surface: float | None = None) -> np.ndarray | float:
        """External force ``F_ext`` at position ``x`` (and time ``t``) (module doc).

        Parameters
        ----------
        x : array_like
            Positions (m).
        t : array_like, optional
            Times (s), needed by a ``t`` profile (broadcast with ``x``).
        surface : float, optional
            The surface position ``x_s`` of a ``t`` profile (required there; unused for an
            ``x`` profile, whose surface is the first ``x_from``).
        """
        x = np.asarray(x, dtype=float)
        if self.kind == "x":
            # cumulative integral of k_e from the first segment start, piecewise linear in x
            edges_f = np.concatenate([[0.0], np.cumsum(self.k_e * (self.hi - self.lo))])
            i = np.clip(np.searchsorted(self.lo, x, side="right") - 1, 0, None)
            inside = np.minimum(np.maximum(x - self.lo[i], 0.0), self.hi[i] - self.lo[i])
            out = -(edges_f[i] + self.k_e[i] * inside)
            out = np.where(x <= self.lo[0], 0.0, out)
        else:
            if t is None or surface is None:
                raise ProfileError("a t profile needs the time t and the surface position")
            out = -np.asarray(self.stiffness(t)) * np.maximum(x - float(surface), 0.0)
        return float(out) if np.ndim(out) == 0 else out

    def to_list(self) -> list[dict]:
        """The JSON list of segments (the inverse of :func:`parse_profile`)."""
        a, b, k = KINDS[self.kind]
        return [{a: float(lo), b: float(hi), k: float(ke)}
                for lo, hi, ke in zip(self.lo, self.hi, self.k_e, strict=True)]


def _number(v, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ProfileError(f"profile: {where} must be a number, got {v!r}")
    f = float(v)
    if not math.isfinite(f):
        raise ProfileError(f"profile: {where} must be finite, got {v!r}")
    return f


def parse_profile(data) -> Profile:
    """Validate a PROFILE (JSON text, or the decoded list) into a :class:`Profile`.

    Raises
    ------
    ProfileError
        Not JSON, not a non-empty list of segments, segments of both kinds or with other
        keys, a non-number, ``from >= to``, unsorted or overlapping segments, ``k_e < 0``.
    """
    if isinstance(data, str | bytes):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise ProfileError(f"profile: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(data, list) or not data:
        raise ProfileError("profile: must be a non-empty JSON list of segments "
                           '{"x_from", "x_to", "k_e"} or {"t_from", "t_to", "k_e"}')
    kind = None
    rows = []
    for j, seg in enumerate(data):
        if not isinstance(seg, dict):
            raise ProfileError(f"profile: segment {j} is not an object, got {seg!r}")
        found = [kk for kk, keys in KINDS.items() if set(seg) == set(keys)]
        if not found:
            raise ProfileError(f"profile: segment {j} has keys {sorted(seg)}; expected "
                               '{"x_from", "x_to", "k_e"} or {"t_from", "t_to", "k_e"}')
        if kind is None:
            kind = found[0]
        elif found[0] != kind:
            raise ProfileError(f"profile: segment {j} is a {found[0]} segment in a {kind} "
                               "profile (use one kind)")
        a, b, k = KINDS[kind]
        lo, hi = _number(seg[a], f"segment {j} {a}"), _number(seg[b], f"segment {j} {b}")
        ke = _number(seg[k], f"segment {j} k_e")
        if not lo < hi:
            raise ProfileError(f"profile: segment {j} needs {a} < {b}, got {lo:g}, {hi:g}")
        if ke < 0:
            raise ProfileError(f"profile: segment {j} has a negative stiffness k_e={ke:g}")
        if rows:
            plo, phi, _ = rows[-1]
            if lo < plo:
                raise ProfileError(f"profile: segments are not sorted ({a} of segment {j} = "
                                   f"{lo:g} < {plo:g} of segment {j - 1})")
            if lo < phi:
                raise ProfileError(f"profile: segment {j} overlaps segment {j - 1} ({a} "
                                   f"{lo:g} < {b} {phi:g})")
        rows.append((lo, hi, ke))
    arr = np.array(rows, dtype=float)
    return Profile(kind=kind, lo=arr[:, 0].copy(), hi=arr[:, 1].copy(), k_e=arr[:, 2].copy())


def load_profile(path) -> Profile:
    """Read and validate a PROFILE file (:func:`parse_profile`); a missing file is an error."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ProfileError(f"--profile: cannot read {str(p)!r}: "
                           f"{getattr(exc, 'strerror', None) or exc}") from None
    return parse_profile(text)
