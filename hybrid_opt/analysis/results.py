"""Result objects of the stability questions: they know their rows, their JSON and their text.

:func:`hybrid_opt.analysis.stability.stability_map` returns a :class:`StabilityMap` and
:func:`hybrid_opt.analysis.stability.boundary` a :class:`BoundaryResult`, for the continuous
loop (``A_dis`` of (2.28)) and the digital loop (``Phi`` of :mod:`hybrid_opt.digital.lifted`)
alike; the command line only prints what these objects give.

A :class:`StabilityMap` behaves as the array of spectral radii it holds (indexing, numpy
functions and operators act on ``rho``), so code written for the array keeps working.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field

import numpy as np

from hybrid_opt.continuous.period_map import DES

__all__ = ["StabilityMap", "BoundaryResult", "PointDetail", "echo_params"]


def echo_params(values: dict) -> dict:
    """Resolved parameter values as plain JSON values (arrays as nested lists)."""
    return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else float(v))
            for k, v in values.items()}


def _pairs(z) -> list | None:
    if z is None:
        return None
    return [None if not np.isfinite(c) else [float(c.real), float(c.imag)] for c in z]


def _finite_or_none(r: float) -> float | None:
    return r if math.isfinite(r) else None


@dataclass(frozen=True)
class PointDetail:
    """What one continuous point adds to its row: the eigenvalues of ``A_dis`` and of the
    DES (2.31)-(2.32), or the Hurwitz test of the convex model (3.23)."""

    A_dis: np.ndarray
    des: DES | None
    max_real_part: float | None

    def fields(self) -> dict:
        """The row's entries: ``eig_A_dis``, ``eig_A_eq`` (None without a DES) and
        ``des_note`` (why the DES exists or not), or ``max_real_part`` of the convex model;
        eigenvalues as ``[re, im]`` pairs (None for a non-finite ``A_dis``)."""
        if self.des is not None:
            return {"eig_A_dis": _pairs(self.des.eig_A_dis),
                    "eig_A_eq": _pairs(self.des.eig_A_eq), "des_note": self.des.reason}
        eig = (np.linalg.eigvals(self.A_dis) if np.all(np.isfinite(self.A_dis)) else None)
        return {"eig_A_dis": _pairs(eig), "eig_A_eq": None,
                "max_real_part": self.max_real_part}


def _analysis(sample_time: float | None, delay: float | None) -> dict:
    if sample_time is None:
        return {"analysis": "continuous", "sample_time": None, "delay": None}
    return {"analysis": "sampled", "sample_time": float(sample_time),
            "delay": float(delay or 0.0)}


@dataclass(frozen=True, eq=False)
class StabilityMap(np.lib.mixins.NDArrayOperatorsMixin):
    """Spectral radius over a grid ``n x k_e`` of one loop (Theorem 2: stable iff < 1).

    Attributes
    ----------
    model : str
        Model id.
    params : dict
        The resolved parameter values (plain JSON values).
    delta : float
        Period in s.
    n : numpy.ndarray
        The rows' admittance fractions; for the digital loop the whole-sample ``n`` used.
    k_e : numpy.ndarray or None
        The columns' stiffnesses (N/m); None for a model without one (``lwr-joint``).
    rho : numpy.ndarray
        ``(len(n), len(k_e) or 1)`` spectral radii; ``inf`` where the map overflows.
    sample_time, delay : float or None
        The digital loop's controller period and sensor delay (s); None: continuous.
    detail : PointDetail or None
        The eigenvalues of a one-point continuous map.
    n_requested : numpy.ndarray or None
        The ``n`` asked for, where the digital loop used the nearest whole-sample ``n``.
    """

    model: str
    params: dict
    delta: float
    n: np.ndarray
    k_e: np.ndarray | None
    rho: np.ndarray
    sample_time: float | None = None
    delay: float | None = None
    detail: PointDetail | None = field(default=None, repr=False)
    n_requested: np.ndarray | None = field(default=None, repr=False)

    # --- the array it holds
    def __array__(self, dtype=None, copy=None):
        return self.rho if dtype is None else self.rho.astype(dtype)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        args = [x.rho if isinstance(x, StabilityMap) else x for x in inputs]
        return getattr(ufunc, method)(*args, **kwargs)

    def __getitem__(self, key):
        return self.rho[key]

    def __len__(self) -> int:
        return len(self.rho)

    def __iter__(self):
        return iter(self.rho)

    def __getattr__(self, name: str):
        if name.startswith("__") or "rho" not in self.__dict__:
            raise AttributeError(name)
        return getattr(self.rho, name)  # shape, max, round, ravel, ...

    # --- what it tells
    @property
    def stable(self) -> np.ndarray:
        """``rho < 1`` per point (overflowing points are unstable)."""
        return self.rho < 1

    def rounding_note(self) -> str | None:
        """Where the digital loop used another ``n`` than asked for, the note of
        :func:`hybrid_opt.digital.lifted.whole_sample_n` (one per moved ``n``, joined by
        semicolons); None where it did not."""
        if self.n_requested is None or self.sample_time is None:
            return None
        from hybrid_opt.digital.lifted import whole_sample_n

        notes = [whole_sample_n(self.delta, float(a), self.sample_time)[1]
                 for a in self.n_requested]
        notes = [x for x in notes if x]
        if not notes:
            return None
        more = f" (and {len(notes) - 3} more)" if len(notes) > 3 else ""
        return "; ".join(notes[:3]) + more

    def rows(self) -> list[dict]:
        """One dict per point, row-major: ``n``, ``k_e``, ``spectral_radius`` (None where
        it overflows), ``stable`` and, for one continuous point, its eigenvalues."""
        kes = [None] if self.k_e is None else [float(k) for k in self.k_e]
        out = []
        for i, nv in enumerate(self.n):
            for j, kv in enumerate(kes):
                r = float(self.rho[i, j])
                row = {"n": float(nv), "k_e": kv, "spectral_radius": _finite_or_none(r),
                       "stable": bool(r < 1)}
                if self.detail is not None:
                    row.update(self.detail.fields())
                out.append(row)
        return out

    def to_dict(self) -> dict:
        """The JSON document of ``hybrid-opt stability``."""
        return {"model": self.model, "params": self.params, "delta": float(self.delta),
                **_analysis(self.sample_time, self.delay), "points": self.rows()}

    def csv(self) -> str:
        """The CSV table: ``n, k_e, spectral_radius, stable`` (``inf`` where it overflows)."""
        s = io.StringIO()
        w = csv.writer(s)
        w.writerow(["n", "k_e", "spectral_radius", "stable"])
        for r in self.rows():
            rho = math.inf if r["spectral_radius"] is None else r["spectral_radius"]
            w.writerow([repr(r["n"]), repr(r["k_e"]), repr(rho), r["stable"]])
        return s.getvalue()

    def lines(self, limit: int = 50) -> list[str]:
        """The text output: one line per point, the first ``limit`` points, then a count."""
        rows = self.rows()
        out = []
        for r in rows[:limit]:
            ke = "-" if r["k_e"] is None else f"{r['k_e']:.6g}"
            rho = r["spectral_radius"]
            out.append(f"n={r['n']:<8.4g} k_e={ke:<12} "
                       f"rho={math.inf if rho is None else rho:.12g} "
                       f"{'stable' if r['stable'] else 'UNSTABLE'}")
        if len(rows) > limit:
            stable = sum(r["stable"] for r in rows)
            out.append(f"... {len(rows)} points, {stable} stable (use --json/--csv for all)")
        return out


class BoundaryResult(list):
    """Every ``rho = 1`` crossing in ``k_e`` per n: a list of
    :class:`hybrid_opt.analysis.stability.Boundary`, one per n, with the loop it belongs
    to (``model``, ``params``, ``delta``, ``ke_range``, ``sample_time``, ``delay``)."""

    def __init__(self, items, *, model: str, params: dict, delta: float,
                 ke_range: tuple[float, float], sample_time: float | None = None,
                 delay: float | None = None) -> None:
        super().__init__(items)
        self.model, self.params, self.delta = model, params, float(delta)
        self.ke_range = (float(ke_range[0]), float(ke_range[1]))
        self.sample_time, self.delay = sample_time, delay

    def rows(self) -> list[dict]:
        """One dict per n: ``n``, ``critical_ke``, ``crossings``, ``stable_intervals``."""
        return [{"n": b.n, "critical_ke": b.critical_ke, "crossings": b.crossings,
                 "stable_intervals": b.stable_intervals} for b in self]

    def to_dict(self) -> dict:
        """The JSON document of ``hybrid-opt boundary``."""
        return {"model": self.model, "params": self.params, "delta": self.delta,
                **_analysis(self.sample_time, self.delay), "ke_range": list(self.ke_range),
                "results": self.rows()}

    def lines(self) -> list[str]:
        """The text output: one line per n."""
        out = []
        for b in self:
            crit = "none" if b.critical_ke is None else f"{b.critical_ke:.10g}"
            iv = ", ".join(f"[{a:.6g}, {c:.6g}]" for a, c in b.stable_intervals) or "none"
            out.append(f"n={b.n:<8.4g} critical k_e={crit:<16} {len(b.crossings)} crossings; "
                       f"stable: {iv}")
        return out
