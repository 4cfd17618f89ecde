"""Gain schedule over the environment stiffness and the stability of the scheduled loop.

The thesis designs the switching gain ``K_h`` (3.58), (5.96), (5.111) at a *known* ``k_e``;
its closing paragraph leaves "adaptive approximation of the external stiffness" as future
work.  With an online estimate ``k_hat`` (:mod:`hybrid_opt.adaptive.estimator`) the design is
tabulated offline over ``k_e`` and looked up online.

Cells
    ``[ke_lo, ke_hi]`` is split into ``cells`` intervals with edges uniform in
    ``log(1 + k_e)`` (linear near free space, logarithmic for hard contacts, as the robust
    design's grid, :mod:`hybrid_opt.design.robust`).  Cell ``j`` is designed at its centre
    ``k_j`` (midpoint in ``log(1 + k_e)``).

Design per cell (``choose="sampled"``, the default)
    Each cell's gains are chosen on the sampled loop they run in
    (:func:`hybrid_opt.adaptive.tune.select_gains`: scored impacts and kicks, the
    free-space gains held in contact unless another gain is clearly better or they are
    unstable there).  The rule below (``choose="map"``) was issue 13's; on the digital loop
    its ranking lost to a fixed gain by up to 12x (issue 20).

Design per cell (``choose="map"``)
    For each ``n`` of a small grid (``n_grid``; with ``sample_time`` rounded to a whole
    number of samples, the ``n`` the digital loop runs, :func:`hybrid_opt.digital.lifted.schedule`)
    the Moore-Penrose gain ``K_h(k_j, n)`` (3.58), (5.96), (5.109), (5.111)
    (:func:`~hybrid_opt.design.moore_penrose.moore_penrose_gain`; for the flexible joint
    ``desired="combined"`` with ``gamma`` = (1 - n)^2 (6.21) unless given) and its switch
    form ``K_switch = K_h expm(-A_i(k_j) (1 - n) delta)`` (3.94) - the gain the controller
    applies to the state at the switch.  ``n`` is chosen to minimise the worst tracking
    ``J`` over the cell's ``k_e`` grid (:func:`hybrid_opt.design.gamma.tracking_error`,
    ``periods`` periods, the desired map (3.53), (5.92), (5.103) at each ``k_e``) among the
    ``n`` whose applied maps are stable (``rho < 1``) on the cell's grid *and* at the
    estimator's error points; if no ``n`` is, the least worst ``rho`` is kept (and the
    schedule will not certify).  ``J`` is taken on the grid only; it has narrow peaks where
    the period aliases the contact frequency (``rigid-1dof-pd`` at preset 3.26, ``delta =
    0.05``: ``J`` 0.2 near ``k_e = 3.9e3`` N/m against 1e-3 at the cell's grid points), so
    more ``cell_points`` see more of them.  The flexible joint's reset has no ``K_pa`` (``"k_pa":
    null``: the measured-force gain belongs to the ``-measured`` models and ``lwr-joint``).

The map a cell applies (what the certificate is about)
    Between gain changes the controller holds ``n`` and ``K_switch``; the true stiffness
    ``k_e`` is whatever the environment is.  The one-period map is, continuous (2.28),
    (3.46), (3.60) with the reset input ``edot_d = K_switch X_i(t_k + (1 - n) delta)`` and
    ``X_i(t_k + (1 - n) delta) = expm(A_i(k_e) (1 - n) delta) X_i(t_k)``::

        Phi_j(k_e) = A_dis(k_e, n_j) + B_dis(k_e, n_j) K_switch_j expm(A_i(k_e) (1 - n_j) delta)

    (``= A_dis + B_dis K_h`` at ``k_e = k_j``: checked in the tests), or with ``sample_time``
    the lifted map of the sampled, delayed loop with the same ``K_switch`` applied at the
    reset sample (:func:`hybrid_opt.digital.lifted.lifted_map`, ``k_h=``), restricted to the states
    the loop reads (:func:`hybrid_opt.digital.lifted.active_states`: the held command and force and
    the reference are overwritten before they are read, so their columns vanish in the
    active rows - checked - and the restricted map is the exact map of the rest).

Online lookup: piecewise constant (:meth:`GainSchedule.gains_at`)
    ``k_hat`` in cell ``j`` gives exactly cell ``j``'s ``(n_j, K_switch_j)``; below the range
    the first cell, above it the last.  Not linear interpolation between cell centres: the
    certificate is a statement about a finite set of maps, and an interpolated gain is a
    gain no certificate covered (nor is a blend of two ``n`` a whole number of samples).
    The lookup is made once per period, at its first sample, and held for the period (the
    product of period maps below assumes it).

Certification (:func:`certify_schedule`)
    Cell ``j``'s maps are ``Phi_j(k)`` for ``k`` on ``cell_points`` values across
    ``[ke_lo_j, ke_hi_j]`` (uniform in ``log(1 + k)``, both ends included) and, for the
    estimator's relative worst-case error ``e`` (``ke_error``; the ``p99`` of
    :mod:`hybrid_opt.adaptive.estimator_study`), at ``k (1 - e)`` and ``k (1 + e)`` (the true
    stiffness while ``k_hat`` lies in the cell).
    :func:`hybrid_opt.adaptive.switching.certify_switching` then gives (a) one common
    quadratic certificate ``P`` for all of them (stability under arbitrary switching of
    ``k_e`` and of the cells) or else (b) a dwell time: gain changes at least
    ``dwell_periods`` periods apart keep the loop stable (the controller must
    stays in a cell at least that long; :class:`GainSelector` can enforce a dwell on the gains,
    ``--dwell N``, but does not by default).  The certificate found is then re-checked on cell
    grids :data:`FINE` times finer (``"fine_grid"``): the common ``P`` by eigenvalues, each
    cell's ``P_j`` of the dwell bound by its rate; where that fails, nothing is claimed
    (``certified`` false, ``dwell_periods`` null).  ``"certified"`` and ``"dwell_periods"`` of the
    schedule are those *with* the estimator's error (nominal ones under ``"certificate"``
    ``"nominal"``); ``dwell_periods`` is null where a common certificate makes it
    unnecessary or where none was found.  Not covered: the detection delay (``k_hat = 0``
    for a few samples after impact while ``k_e > 0``) beyond the relative error, and true
    stiffness outside ``[ke_lo (1 - e), ke_hi (1 + e)]``.

JSON (:meth:`GainSchedule.to_dict`, :func:`save_schedule`, :func:`load_schedule`)::

    {"format": "hybrid-opt-schedule/1", "model", "params", "desired", "delta",
     "sample_time", "delay", "ke_range": [lo, hi], "ke_error", "n_grid", "cell_points",
     "interpolation": "piecewise-constant",
     "cells": [{"ke_lo", "ke_hi", "ke_design", "n", "k_h": [...], "k_switch": [...],
                "k_pa": null, "gamma", "rho_max", "rho_max_error", "tracking"}, ...],
     "certified": bool, "dwell_periods": int | null,
     "certificate": {"kind": "common" | "dwell" | "none", "margin", "contraction", "P",
                     "maps", "nominal": {"certified", "dwell_periods"}, "verification"}}

A file for another model, with missing cells (a gap or overlap between ``ke_lo``/``ke_hi``
of neighbours, or not covering ``ke_range``), or with a gain of the wrong length is refused
with one line (:class:`ScheduleError`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hybrid_opt.adaptive.switching import (
    balance,
    balancing,
    certify_switching,
    induced_norm,
    rerated_dwell,
    verify_dwell,
)
from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.design.gamma import DEFAULT_X0
from hybrid_opt.design.lyapunov import verify_certificate
from hybrid_opt.design.moore_penrose import UnboundedGainError, moore_penrose_gain
from hybrid_opt.numerics.expm import expm
from hybrid_opt.runtime.cache import atomic_write_text

__all__ = ["ScheduleError", "ScheduleCell", "Gains", "GainSchedule", "GainSelector",
           "design_schedule", "certify_schedule", "schedule_maps", "applied_maps", "cell_edges",
           "cell_grid", "tracking", "save_schedule", "load_schedule", "schedule_from_dict",
           "SCHEDULE_MODELS", "DEFAULT_N_GRID", "FORMAT"]

#: models with a free reset input and a Moore-Penrose design
SCHEDULE_MODELS = ("rigid-1dof-pd", "flexible-1dof-pd")
#: admittance fractions tried per cell
DEFAULT_N_GRID = (0.2, 0.4, 0.6, 0.8, 1.0)
#: k_e points per cell for the design score and the certificate (ends included)
CELL_POINTS = 5
#: default relative worst-case estimator error
KE_ERROR = 0.1
#: periods of the tracking objective
PERIODS = 20
#: refinement of the cell grids on which a certificate is re-checked
FINE = 4
#: file format tag
FORMAT = "hybrid-opt-schedule/1"
#: how a cell's gains are chosen (:func:`design_schedule`)
CHOOSE = ("sampled", "map")
#: largest ``|Phi[active, inactive]|`` accepted as "the inactive states are not read"
LEAK_TOL = 1e-12


class ScheduleError(DesignError):
    """An invalid schedule request or schedule file."""


@dataclass(frozen=True)
class ScheduleCell:
    """One ``k_e`` cell of a schedule and its gains (module doc)."""

    ke_lo: float
    ke_hi: float
    ke_design: float
    n: float
    k_h: tuple[float, ...]
    k_switch: tuple[float, ...]
    k_pa: float | None = None
    gamma: float | None = None
    rho_max: float | None = None
    rho_max_error: float | None = None
    tracking: float | None = None
    origin: str | None = None


class Gains(tuple):
    """``(n, K_switch)`` of one lookup, with ``k_h``, ``k_pa``, ``gamma``, ``cell``."""

    def __new__(cls, n: float, k_switch: np.ndarray, **info):
        obj = super().__new__(cls, (n, k_switch))
        obj.__dict__.update(info)
        return obj

    @property
    def n(self) -> float:
        """Admittance fraction of the cell."""
        return self[0]

    @property
    def k_switch(self) -> np.ndarray:
        """The cell's reset gain on the state at the switch (3.94)."""
        return self[1]


@dataclass(frozen=True)
class GainSchedule:
    """A gain schedule over ``k_e`` (module doc); :meth:`to_dict` is the JSON table."""

    model: str
    params: dict
    desired: str
    delta: float
    sample_time: float | None
    delay: float
    ke_range: tuple[float, float]
    ke_error: float
    cells: tuple[ScheduleCell, ...]
    certified: bool | None = None
    dwell_periods: int | None = None
    certificate: dict | None = None
    n_grid: tuple[float, ...] = DEFAULT_N_GRID
    cell_points: int = CELL_POINTS
    extra: dict = field(default_factory=dict)

    @property
    def edges(self) -> np.ndarray:
        """Cell edges ``[ke_lo_0, ke_hi_0 = ke_lo_1, ..., ke_hi_last]``."""
        return np.array([c.ke_lo for c in self.cells] + [self.cells[-1].ke_hi])

    def cell_index(self, k_hat: float) -> int:
        """Index of the cell holding ``k_hat`` (``[lo, hi)``, the last one closed; clamped
        to the first/last cell outside the range)."""
        try:
            k = float(k_hat)
        except (TypeError, ValueError):
            raise ScheduleError(f"k_hat must be a number, got {k_hat!r}") from None
        if not math.isfinite(k) or k < 0:
            raise ScheduleError(f"k_hat must be a finite stiffness >= 0, got {k!r}")
        j = int(np.searchsorted(self.edges, k, side="right")) - 1
        return min(max(j, 0), len(self.cells) - 1)

    def gains_at(self, k_hat: float) -> Gains:
        """The gains the controller applies for the estimate ``k_hat``: piecewise constant
        per cell (module doc).  Unpacks as ``n, K_switch``."""
        j = self.cell_index(k_hat)
        c = self.cells[j]
        return Gains(c.n, np.array([c.k_switch]), k_h=np.array([c.k_h]), k_pa=c.k_pa,
                     gamma=c.gamma, cell=j)

    def to_dict(self) -> dict:
        """The JSON table (module doc)."""
        cells = []
        for c in self.cells:
            cells.append({"ke_lo": c.ke_lo, "ke_hi": c.ke_hi, "ke_design": c.ke_design,
                          "n": c.n, "k_h": list(c.k_h), "k_switch": list(c.k_switch),
                          "k_pa": c.k_pa, "gamma": c.gamma, "rho_max": c.rho_max,
                          "rho_max_error": c.rho_max_error, "tracking": c.tracking,
                          "origin": c.origin})
        out = {"format": FORMAT, "model": self.model, "params": dict(self.params),
               "desired": self.desired, "delta": self.delta, "sample_time": self.sample_time,
               "delay": self.delay, "ke_range": list(self.ke_range), "ke_error": self.ke_error,
               "n_grid": list(self.n_grid), "cell_points": self.cell_points,
               "interpolation": "piecewise-constant", "cells": cells,
               "certified": self.certified, "dwell_periods": self.dwell_periods,
               "certificate": self.certificate}
        out.update(self.extra)
        return out


class GainSelector:
    """Online cell selection with the dwell time enforced (module doc).

    :meth:`update` is called once per period with the current estimate; the cell changes
    only if the last change is at least ``dwell_periods`` periods ago (default 1: every
    period).  Not the certificate's dwell time by default: its maps pair each cell's gains
    with the stiffnesses of that cell, so it is a condition on how often the *environment*
    (seen through the estimate) changes cell; holding the old gains after the estimate has
    moved gives a map (old gains, new stiffness) that no certificate covers, and held the
    free-space gains through the first contacts (issue 20: 21 periods).  The first lookup is not
    a change: the first change (the first contact) is allowed at once, not ``dwell``
    periods after the start (issue 20: counted from ``t = 0`` it held the free-space gains
    into the first contact).
    """

    def __init__(self, schedule: GainSchedule, dwell_periods: int | None = None) -> None:
        self.schedule = schedule
        self.dwell = 1 if dwell_periods is None else max(int(dwell_periods), 1)
        self.cell: int | None = None
        self.since = 0

    def update(self, k_hat: float) -> Gains:
        """Gains for this period (held for the whole period)."""
        want = self.schedule.cell_index(k_hat)
        self.since += 1
        if self.cell is None:  # the first lookup is no change: the dwell starts full
            self.cell, self.since = want, self.dwell
        elif want != self.cell and self.since >= self.dwell:
            self.cell, self.since = want, 0
        c = self.schedule.cells[self.cell]
        return Gains(c.n, np.array([c.k_switch]), k_h=np.array([c.k_h]), k_pa=c.k_pa,
                     gamma=c.gamma, cell=self.cell)


# ----------------------------------------------------------------------------- grids

def _log1p_space(lo: float, hi: float, num: int) -> np.ndarray:
    return np.expm1(np.linspace(math.log1p(lo), math.log1p(hi), num))


def cell_edges(ke_range, cells: int) -> np.ndarray:
    """``cells + 1`` edges uniform in ``log(1 + k_e)`` over ``ke_range`` (validated).

    Parameters
    ----------
    ke_range : (float, float)
        ``(lo, hi)`` (N/m), ``0 <= lo < hi``.
    cells : int
        Number of cells, >= 1.
    """
    lo, hi = _ke_range(ke_range)
    if isinstance(cells, bool) or not isinstance(cells, int | np.integer) or cells < 1:
        raise ScheduleError(f"cells must be an integer >= 1, got {cells!r}")
    e = _log1p_space(lo, hi, int(cells) + 1)
    e[0], e[-1] = lo, hi
    return e


def cell_grid(lo: float, hi: float, points: int) -> np.ndarray:
    """``points`` values across ``[lo, hi]`` uniform in ``log(1 + k)``, both ends.

    Parameters
    ----------
    lo, hi : float
        The cell's stiffness range (N/m).
    points : int
        Number of values.
    """
    g = _log1p_space(lo, hi, points)
    g[0], g[-1] = lo, hi
    return g


def _error_points(grid: np.ndarray, err: float) -> np.ndarray:
    """``k (1 -+ err)`` for the grid (free space ``k = 0`` has no neighbours)."""
    if err <= 0:
        return np.zeros(0)
    pts = np.concatenate([grid * (1 - err), grid * (1 + err)])
    pts = pts[pts > 0]
    return np.unique(np.maximum(pts, 0.0))


def _ke_range(ke_range) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in ke_range)
    except (TypeError, ValueError):
        raise ScheduleError(f"ke_range must be two numbers (lo, hi), got {ke_range!r}"
                            ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or not hi > lo:
        raise ScheduleError(f"ke_range must satisfy 0 <= lo < hi (finite, N/m), got "
                            f"{lo:g}:{hi:g}")
    return lo, hi


# ----------------------------------------------------------------------------- maps

class _MapBuilder:
    """The applied one-period maps ``Phi_j(k_e)`` of the module doc, continuous or lifted."""

    def __init__(self, model: str, desired: str, delta: float, sample_time: float | None,
                 delay: float, preset: str | None, params: dict) -> None:
        self.ctx = context(model, preset, params)
        self.model, self.desired, self.delta = self.ctx.model_id, desired, float(delta)
        self.preset, self.params = preset, dict(params)
        self.sample_time = sample_time
        self.delay = float(delay)
        self.map_desired = "rigid" if desired == "combined" else desired
        if sample_time is not None:
            from hybrid_opt.digital import lifted

            self.lifted = lifted
            sch = lifted.schedule(delta, 1.0, sample_time, delay)
            self.delay_samples = sch.delay
        else:
            if delay:
                raise ScheduleError("delay needs sample_time: the sensor delay is a whole "
                                    "number of controller samples")
            self.lifted = None

    def n_used(self, n: float) -> float:
        """The admittance fraction the loop runs (whole samples with ``sample_time``)."""
        if self.lifted is None:
            return float(n)
        return float(self.lifted.schedule(self.delta, n, self.sample_time, self.delay).n)

    def A_i(self, k_e: float) -> np.ndarray:
        return np.asarray(self.ctx.mf.matrices(self.ctx.p(k_e))["A_i"], dtype=float)

    def continuous(self, k_e: float, n: float, k_switch: np.ndarray) -> np.ndarray:
        """``A_dis + B_dis K_switch expm(A_i (1 - n) delta)`` at ``k_e``."""
        m = point_matrices(self.ctx, self.map_desired, delta=self.delta, n=n, k_e=k_e)
        E = np.asarray(expm(self.A_i(k_e) * (1.0 - n) * self.delta), dtype=float)
        K = np.asarray(k_switch, dtype=float).reshape(1, -1)
        return m["A_dis"] + np.outer(m["B_dis"].reshape(-1), (K @ E).ravel())

    def maps(self, kes, n: float, k_switch: np.ndarray) -> list[np.ndarray]:
        """Applied maps at every ``k_e`` of ``kes`` with one cell's gains."""
        kes = [float(k) for k in kes]
        if not kes:
            return []
        if self.lifted is None:
            return [self.continuous(k, n, k_switch) for k in kes]
        lf = self.lifted
        lp = lf.sampled_loop(self.model, self.preset, k_h=np.ravel(k_switch), **self.params)
        d = self.delay_samples
        sch = lf.schedule(self.delta, n, self.sample_time, d * self.sample_time)
        phi = lf.period_map(*lf.step_stack(lp, kes, self.sample_time, d), sch)
        act = lf.active_states(lp.laws, d, sch)
        inact = np.setdiff1d(np.arange(phi.shape[-1]), act)
        if inact.size:
            leak = float(np.abs(phi[:, act[:, None], inact[None, :]]).max())
            if not leak <= LEAK_TOL * max(1.0, float(np.abs(phi).max())):
                raise ScheduleError(f"the lifted map of {self.model} reads a state outside "
                                    f"the active ones (|Phi| = {leak:g}); cannot reduce it")
        return [np.array(p[np.ix_(act, act)]) for p in phi]

    def tracking(self, kes, n: float, k_switch: np.ndarray) -> float:
        """Worst tracking ``J`` over ``kes`` (continuous design maps, module doc)."""
        worst = 0.0
        for k in kes:
            A = self.continuous(k, n, k_switch)
            m = point_matrices(self.ctx, self.map_desired, delta=self.delta, n=n, k_e=k)
            r = m["W"].shape[0]
            A_d1 = (m["W"] @ m["A_d"])[:, :r]
            nx = A.shape[0]
            x0 = np.eye(2) if nx == 2 else np.array(DEFAULT_X0, dtype=float).T[:nx]
            J = tracking(A, A_d1, x0, PERIODS) / x0.shape[1]
            worst = max(worst, J if math.isfinite(J) else math.inf)
        return worst


def tracking(A: np.ndarray, A_d1: np.ndarray, x0: np.ndarray, periods: int) -> float:
    """``sum_x0 sum_k |C A^k x0 - A_d1^k C x0|^2 / sum_k |A_d1^k C x0|^2`` for numbers: the
    formula of :func:`hybrid_opt.design.gamma.tracking_error` (CasADi, for the NLPs) in
    numpy (the tests check the two agree); ``inf`` where the response overflows.

    Parameters
    ----------
    A : numpy.ndarray
        The closed one-period map.
    A_d1 : numpy.ndarray
        The desired map of ``(e, edot)`` (5.103).
    x0 : numpy.ndarray
        Initial states, one column each.
    periods : int
        ``K``.
    """
    r = A_d1.shape[0]
    total = 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        for x0c in np.asarray(x0, dtype=float).T:
            x, y = x0c.copy(), x0c[:r].copy()
            num = den = 0.0
            for _ in range(periods):
                x, y = A @ x, A_d1 @ y
                num += float((x[:r] - y) @ (x[:r] - y))
                den += float(y @ y)
            total += num / den
    return total if math.isfinite(total) else math.inf


def _rho(maps) -> float:
    if not maps:
        return 0.0
    out = 0.0
    for A in maps:
        if not np.all(np.isfinite(A)):
            return math.inf
        out = max(out, float(np.abs(np.linalg.eigvals(A)).max()))
    return out


def _design_cell(mb: _MapBuilder, lo: float, hi: float, n_grid, gamma, points: int,
                 err: float) -> ScheduleCell:
    k_c = float(np.expm1(0.5 * (math.log1p(lo) + math.log1p(hi))))
    grid = cell_grid(lo, hi, points)
    errs = _error_points(grid, err)
    best, best_key = None, None
    for n_req in n_grid:
        n = mb.n_used(n_req)
        try:
            g = moore_penrose_gain(mb.model, delta=mb.delta, n=n, k_e=k_c, desired=mb.desired,
                                   gamma=gamma, preset=mb.preset, **mb.params)
        except UnboundedGainError:
            continue
        K = g.K_switch
        rho = _rho(mb.maps(grid, n, K))
        rho_e = _rho(mb.maps(errs, n, K))
        stable = max(rho, rho_e) < 1
        J = mb.tracking(grid, n, K) if stable else math.inf
        key = (0, J) if stable else (1, max(rho, rho_e))
        if best_key is None or key < best_key:
            best_key = key
            best = ScheduleCell(
                ke_lo=float(lo), ke_hi=float(hi), ke_design=k_c, n=float(n),
                k_h=tuple(float(v) for v in g.K_h.ravel()),
                k_switch=tuple(float(v) for v in K.ravel()), k_pa=None, gamma=g.gamma,
                rho_max=rho, rho_max_error=rho_e if errs.size else None,
                tracking=J if math.isfinite(J) else None)
    if best is None:
        raise ScheduleError(f"no n of n_grid {list(n_grid)} gives a bounded Moore-Penrose "
                            f"gain in the cell [{lo:g}, {hi:g}]; use n > 0")
    return best


def _builder(s: GainSchedule, preset: str | None = None) -> _MapBuilder:
    params = {} if preset is not None else dict(s.params)
    return _MapBuilder(s.model, s.desired, s.delta, s.sample_time, s.delay, preset, params)


def schedule_maps(s: GainSchedule, *, preset: str | None = None
                  ) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
    """Per cell the applied maps on the cell grid and at the estimator's error points.

    Parameters
    ----------
    s : GainSchedule
    preset : str, optional
        Recompute at a preset instead of the stored ``params`` (the stored ones are the
        resolved values, so the default reproduces the design).

    Returns
    -------
    cells, neighbours : list of list of numpy.ndarray
    """
    mb = _builder(s, preset)
    cells, nbs = [], []
    for c in s.cells:
        grid = cell_grid(c.ke_lo, c.ke_hi, s.cell_points)
        cells.append(mb.maps(grid, c.n, np.array([c.k_switch])))
        nbs.append(mb.maps(_error_points(grid, s.ke_error), c.n, np.array([c.k_switch])))
    return cells, nbs


def applied_maps(s: GainSchedule, cell: int, kes, *, preset: str | None = None
                 ) -> list[np.ndarray]:
    """The maps ``Phi_j(k_e)`` (module doc) of cell ``cell``'s gains at each ``k_e`` of
    ``kes`` (any stiffness, inside the cell or not).

    Parameters
    ----------
    s : GainSchedule
        The schedule.
    cell : int
        Index of the cell whose gains are applied.
    kes : array_like
        Stiffnesses (N/m).
    preset : str, optional
        Parameter preset of the model.
    """
    if isinstance(cell, bool) or not isinstance(cell, int) or not 0 <= cell < len(s.cells):
        raise ScheduleError(f"cell must be an index in 0..{len(s.cells) - 1}, got {cell!r}")
    c = s.cells[cell]
    return _builder(s, preset).maps(kes, c.n, np.array([c.k_switch]))


def _fine_maps(s: GainSchedule, mb: _MapBuilder, j: int) -> list[np.ndarray]:
    """Cell ``j``'s maps on a grid :data:`FINE` times finer, with its error points."""
    c = s.cells[j]
    grid = cell_grid(c.ke_lo, c.ke_hi, FINE * (s.cell_points - 1) + 1)
    K = np.array([c.k_switch])
    return mb.maps(grid, c.n, K) + mb.maps(_error_points(grid, s.ke_error), c.n, K)


def _fine_check(s: GainSchedule, final: dict, preset: str | None, *, tau_max: int,
                seed: int, scale: np.ndarray) -> tuple[dict, dict]:
    """The certificate found on the cell grids, re-checked on grids :data:`FINE` times
    finer (the maps between the grid points): the common ``P`` by eigenvalues
    (:func:`~hybrid_opt.design.lyapunov.verify_certificate`), or each cell's ``P_j`` of the
    dwell bound by its rate ``lambda_j`` (the bound holds if no finer map contracts less).
    Where a finer map contracts less, the dwell bound is recomputed with the rates measured
    on the finer grid (:func:`~hybrid_opt.adaptive.switching.rerated_dwell`) and checked by
    brute force on those maps. Returns the ``"fine_grid"`` summary and ``final`` (replaced
    by the re-rated bound where that holds)."""
    mb = _builder(s, preset)
    fine = [balance(_fine_maps(s, mb, j), scale) for j in range(len(s.cells))]
    out = {"factor": FINE, "maps": sum(len(f) for f in fine), "verified": None}
    if final["certified"]:
        out["verified"] = bool(verify_certificate(final["common"]["P"],
                                                  [A for f in fine for A in f])["certified"])
    elif final["dwell_periods"] is not None:
        certs = final["dwell"]["certificates"]
        out["verified"] = all(
            max(induced_norm(A, certs[j]["P"]) for A in f) <= certs[j]["rate"] * (1 + 1e-9)
            for j, f in enumerate(fine))
        if not out["verified"]:
            rerated = rerated_dwell(fine, certs, tau_max=tau_max)
            tau = rerated["dwell_periods"]
            if tau is not None:
                final = {**final, "dwell_periods": tau, "dwell": rerated,
                         "verification": verify_dwell(fine, tau, seed=seed)}
                out["verified"], out["rerated"] = True, True
    out["_maps"] = fine
    return out, final


def certify_schedule(s: GainSchedule, *, seed: int = 0, tau_max: int = 10_000,
                     preset: str | None = None) -> GainSchedule:
    """Certify ``s`` (module doc): a copy with ``certified``, ``dwell_periods`` and
    ``certificate`` set.

    Parameters
    ----------
    s : GainSchedule
        A schedule (e.g. loaded from JSON, possibly edited).
    seed : int
        Seed of the brute-force dwell check (:func:`~hybrid_opt.adaptive.switching.verify_dwell`).
    tau_max : int
        Largest dwell time searched.
    preset : str, optional
        See :func:`schedule_maps`.
    """
    cells, nbs = schedule_maps(s, preset=preset)
    # one exact power-of-two scaling of every map (switching.balancing): P, P_j, rates and
    # mu are all in these coordinates, as are the maps the JSON holds
    t = balancing([A for c in cells + nbs for A in c])
    cells = [balance(c, t) for c in cells]
    nbs = [balance(c, t) if c else [] for c in nbs]
    with_err = s.ke_error > 0 and any(nbs)
    res = certify_switching(cells, neighbours=nbs if with_err else None, seed=seed,
                            tau_max=tau_max, lmi_tau_max=16)
    final = res["with_error"] if with_err else res
    fine, final = _fine_check(s, final, preset, tau_max=tau_max, seed=seed, scale=t)
    fine_maps = fine.pop("_maps")
    used = fine_maps if fine.get("rerated") else [c + n for c, n in zip(cells, nbs,
                                                                          strict=True)]
    proven = fine["verified"] is not False
    certified = bool(final["certified"]) and proven
    dwell = final["dwell_periods"] if proven else None
    kind = "common" if certified else "dwell" if dwell is not None else "none"
    common = final["common"]
    ver = final["verification"]
    cert = {"kind": kind,
            "margin": common["margin"], "contraction": common["contraction"],
            "P": None if common["P"] is None or not certified
            else np.asarray(common["P"]).tolist(),
            "solver": common["solver"], "maps": common["maps"],
            "with_estimator_error": bool(with_err), "fine_grid": fine,
            "nominal": {"certified": bool(res["certified"]),
                        "dwell_periods": res["dwell_periods"]},
            "verification": None if ver is None else
            {k: ver[k] for k in ("tau", "periodic_radius", "growth_rate", "stable",
                                 "sequences", "length", "seed")}}
    if final["dwell"] is not None:
        d = final["dwell"]
        certs = d["certificates"]
        cert["dwell"] = {"rates": d["rates"], "mu": d["mu"], "closed_form": d["closed_form"],
                         "per_cell": d["per_cell"], "mu_ij": d["mu_ij"],
                         "P": [None if c["P"] is None else np.asarray(c["P"]).tolist()
                               for c in certs]}
    # the maps the certificate is about (per cell; the finer grid's where the rates were
    # re-measured there): with P / P_j, rates and mu a reader checks it with numpy alone
    cert["cell_maps"] = [[np.asarray(A).tolist() for A in maps] for maps in used]
    cert["scaling"] = np.asarray(t).tolist()  # cell_maps = T^-1 Phi T, T = diag(scaling)
    fields = {k: getattr(s, k) for k in s.__dataclass_fields__}
    fields.update(certified=certified, dwell_periods=dwell, certificate=cert)
    return GainSchedule(**fields)


def _candidates(mb: _MapBuilder, k_c: float, ns, gamma) -> list:
    """The Moore-Penrose designs (3.58), (3.94) at ``k_c`` for every ``n`` of ``ns``."""
    from hybrid_opt.adaptive.tune import Candidate

    out = []
    for n_req in ns:
        n = mb.n_used(n_req)
        if n <= 0:
            continue
        try:
            g = moore_penrose_gain(mb.model, delta=mb.delta, n=n, k_e=k_c, desired=mb.desired,
                                   gamma=gamma, preset=mb.preset, **mb.params)
        except UnboundedGainError:
            continue
        out.append(Candidate(float(n), tuple(float(v) for v in g.K_h.ravel()),
                             tuple(float(v) for v in g.K_switch.ravel()), g.gamma,
                             f"n={n:g} at k_e={k_c:.4g}"))
    return out


def design_schedule(model, *, ke_range, cells: int, delta: float, n_grid=DEFAULT_N_GRID,
                    desired: str | None = None, gamma: float | None = None,
                    ke_error: float = KE_ERROR, cell_points: int = CELL_POINTS,
                    sample_time: float | None = None, delay: float = 0.0,
                    certify: bool = True, seed: int = 0, preset: str | None = None,
                    choose: str = "sampled", noise: float | None = None,
                    mass_error: float | None = None, **params) -> GainSchedule:
    """Tabulate the switching design over ``k_e`` cells and certify the scheduled loop.

    Parameters
    ----------
    model : str
        ``"rigid-1dof-pd"`` (3.51)-(3.60) or ``"flexible-1dof-pd"`` (5.82)-(5.111).
    ke_range : (float, float)
        ``0 <= lo < hi`` (N/m); free space is ``k_hat = 0``, so ``lo = 0`` covers it.
    cells : int
        Number of cells (edges uniform in ``log(1 + k_e)``).
    delta : float
        Switching period (s).
    n_grid : sequence of float
        Admittance fractions tried per cell (module doc).
    desired, gamma : optional
        As :func:`~hybrid_opt.design.moore_penrose.moore_penrose_gain`; for
        ``flexible-1dof-pd`` the default is ``"combined"`` with ``gamma = (1 - n)^2`` (6.21).
    ke_error : float
        Estimator's relative worst-case error ``e`` in ``[0, 1)``.
    cell_points : int
        ``k_e`` points per cell (>= 2, both ends).
    sample_time, delay : float, optional
        The digital loop (:mod:`hybrid_opt.digital.lifted`); None: the continuous map.
    certify : bool
        Run :func:`certify_schedule` (else ``certified`` and ``dwell_periods`` are None).
    seed : int
        Seed of the dwell-time check and of the scoring runs' noise.
    preset : str, optional
        Parameter preset.
    choose : {"sampled", "map"}
        How a cell's gains are chosen: ``"sampled"`` (default) by sampled runs onto the
        cell's stiffnesses (:func:`hybrid_opt.adaptive.tune.select_gains`: the Moore-Penrose
        designs of the cell and of free space, the previous cell's gains and impedance);
        ``"map"``: the cell's own design with the least continuous tracking ``J`` among
        the ones whose maps are stable (module doc; issue 13's rule).
    noise, mass_error : float, optional
        Force noise (N) and ``m_hat`` error of the scoring runs (``"sampled"``; defaults
        :data:`hybrid_opt.adaptive.tune.NOISE`, :data:`~hybrid_opt.adaptive.tune.MASS_ERROR`).
    **params
        Model parameter overrides.

    Returns
    -------
    GainSchedule
    """
    from hybrid_opt.adaptive import tune

    model_id = model.id if hasattr(model, "spec") else str(model)
    if model_id not in SCHEDULE_MODELS:
        raise ScheduleError(f"the gain schedule is implemented for {', '.join(SCHEDULE_MODELS)}"
                            f" (a Moore-Penrose design with a free reset input); not "
                            f"{model_id}")
    if choose not in CHOOSE:
        raise ScheduleError(f"choose must be one of {', '.join(CHOOSE)}, got {choose!r}")
    if desired is None and model_id == "flexible-1dof-pd":
        desired = "combined"
    desired = resolve_desired(model_id, desired)
    edges = cell_edges(ke_range, cells)
    try:
        err = float(ke_error)
    except (TypeError, ValueError):
        raise ScheduleError(f"ke_error must be a number in [0, 1), got {ke_error!r}") from None
    if not 0 <= err < 1:
        raise ScheduleError(f"ke_error must lie in [0, 1) (relative estimator error), got "
                            f"{err:g}")
    if isinstance(cell_points, bool) or not isinstance(cell_points, int) or cell_points < 2:
        raise ScheduleError(f"cell_points must be an integer >= 2, got {cell_points!r}")
    try:
        ns = tuple(float(v) for v in np.atleast_1d(n_grid))
    except (TypeError, ValueError):
        raise ScheduleError(f"n_grid must be numbers in [0, 1], got {n_grid!r}") from None
    if not ns or not all(0 <= v <= 1 for v in ns):
        raise ScheduleError(f"n_grid must be a non-empty list of numbers in [0, 1], got "
                            f"{list(ns)}")
    if not (isinstance(delta, int | float) and math.isfinite(delta) and delta > 0):
        raise ScheduleError(f"delta must be a finite number > 0 (the period in s), got "
                            f"{delta!r}")
    noise = tune.NOISE if noise is None else noise
    mass_error = tune.MASS_ERROR if mass_error is None else mass_error
    for name, v, hi in (("noise", noise, math.inf), ("mass_error", mass_error, 1.0)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v < hi:
            raise ScheduleError(f"{name} must be a number in [0, {hi:g}), got {v!r}")
    mb = _MapBuilder(model_id, desired, delta, sample_time, delay, preset, params)
    extra: dict = {}
    if choose == "map":
        out = tuple(_design_cell(mb, float(edges[j]), float(edges[j + 1]), ns, gamma,
                                 cell_points, err) for j in range(len(edges) - 1))
    else:
        centres = [float(np.expm1(0.5 * (math.log1p(edges[j]) + math.log1p(edges[j + 1]))))
                   for j in range(len(edges) - 1)]
        own = [_candidates(mb, k_c, ns, gamma) for k_c in centres]
        if not all(own):
            j = next(i for i, o in enumerate(own) if not o)
            raise ScheduleError(f"no n of n_grid {list(ns)} gives a bounded Moore-Penrose "
                                f"gain in the cell [{edges[j]:g}, {edges[j + 1]:g}]; use n > 0")
        dt = 0.001 if sample_time is None else float(sample_time)
        grids = [cell_grid(float(edges[j]), float(edges[j + 1]), cell_points)
                 for j in range(len(edges) - 1)]
        rho_memo: dict[tuple, bool] = {}

        def stable_in(c, j: int) -> bool:
            """The candidate's lifted maps on cell ``j``'s grid all have rho < 1 (only with
            ``sample_time``: the continuous map is not the loop the runs score)."""
            key = (c.key, j)
            if key not in rho_memo:
                rho_memo[key] = _rho(mb.maps(grids[j], c.n, np.array([c.k_switch]))) < 1
            return rho_memo[key]

        chosen, rep = tune.select_gains(model_id, dict(mb.ctx.values), edges, own,
                                        delta=float(delta), dt=dt, delay=float(delay),
                                        noise=float(noise), seed=seed,
                                        mass_error=float(mass_error),
                                        stable_in=None if sample_time is None else stable_in)
        cells_out = []
        for j, c in enumerate(chosen):
            grid = cell_grid(float(edges[j]), float(edges[j + 1]), cell_points)
            errs = _error_points(grid, err)
            K = np.array([c.k_switch])
            cells_out.append(ScheduleCell(
                ke_lo=float(edges[j]), ke_hi=float(edges[j + 1]), ke_design=centres[j],
                n=c.n, k_h=c.k_h, k_switch=c.k_switch, k_pa=None, gamma=c.gamma,
                rho_max=_rho(mb.maps(grid, c.n, K)),
                rho_max_error=_rho(mb.maps(errs, c.n, K)) if errs.size else None,
                tracking=max(rep[j]["rms"]),
                origin=c.origin))
        out = tuple(cells_out)
        extra["selection"] = {"rule": "sampled", "dt": dt, "delay": float(delay),
                              "noise": float(noise), "mass_error": float(mass_error),
                              "duration": tune.DURATION, "surface": tune.SURFACE,
                              "ratio": [r["ratio"] for r in rep],
                              "free_ratio": [r["free_ratio"] for r in rep],
                              "free_space_ratio": rep[0]["free_space"]["ratio"]}
    s = GainSchedule(model=mb.model, params=dict(mb.ctx.values), desired=desired,
                     delta=float(delta),
                     sample_time=None if sample_time is None else float(sample_time),
                     delay=float(delay), ke_range=(float(edges[0]), float(edges[-1])),
                     ke_error=err, cells=out, n_grid=ns, cell_points=int(cell_points),
                     extra=extra)
    return certify_schedule(s, seed=seed) if certify else s


# ----------------------------------------------------------------------------- JSON

def _num(v, where: str, *, lo: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ScheduleError(f"schedule: {where} must be a finite number, got {v!r}")
    if lo is not None and v < lo:
        raise ScheduleError(f"schedule: {where} must be >= {lo:g}, got {v!r}")
    return float(v)


REQUIRED = ("model", "params", "delta", "sample_time", "delay", "ke_range", "cells",
            "certified", "dwell_periods")
CELL_KEYS = ("ke_lo", "ke_hi", "n", "k_h", "k_switch")


def schedule_from_dict(d, *, model: str | None = None) -> GainSchedule:
    """A :class:`GainSchedule` from its JSON table, validated (module doc).

    Parameters
    ----------
    d : dict
        Decoded JSON.
    model : str, optional
        The model the caller runs; a table for another model is refused.
    """
    if not isinstance(d, dict):
        raise ScheduleError("schedule: the file must hold a JSON object (the schedule table)")
    missing = [k for k in REQUIRED if k not in d]
    if missing:
        raise ScheduleError(f"schedule: missing key(s) {', '.join(missing)}")
    if d.get("format", FORMAT) != FORMAT:
        raise ScheduleError(f"schedule: format {d.get('format')!r} is not {FORMAT!r}")
    mid = d["model"]
    if mid not in SCHEDULE_MODELS:
        raise ScheduleError(f"schedule: model {mid!r} is not one of "
                            f"{', '.join(SCHEDULE_MODELS)}")
    if model is not None and str(model) != mid:
        raise ScheduleError(f"schedule file is for model {mid}, not {model}")
    if not isinstance(d["params"], dict):
        raise ScheduleError("schedule: params must be an object of parameter values")
    params = {str(k): _num(v, f"params.{k}") for k, v in d["params"].items()}
    delta = _num(d["delta"], "delta", lo=0.0)
    if not delta > 0:
        raise ScheduleError("schedule: delta must be > 0")
    ts = None if d["sample_time"] is None else _num(d["sample_time"], "sample_time")
    if ts is not None and not ts > 0:
        raise ScheduleError("schedule: sample_time must be > 0 or null")
    delay = _num(d["delay"], "delay", lo=0.0)
    kr = d["ke_range"]
    if not isinstance(kr, list) or len(kr) != 2:
        raise ScheduleError("schedule: ke_range must be [lo, hi]")
    lo, hi = _ke_range([_num(v, "ke_range") for v in kr])
    cells_in = d["cells"]
    if not isinstance(cells_in, list) or not cells_in:
        raise ScheduleError("schedule: cells must be a non-empty list")
    nx = 2 if mid == "rigid-1dof-pd" else 4
    cells = []
    for j, c in enumerate(cells_in):
        if not isinstance(c, dict) or any(k not in c for k in CELL_KEYS):
            raise ScheduleError(f"schedule: cell {j} needs keys {', '.join(CELL_KEYS)}")
        a = _num(c["ke_lo"], f"cells[{j}].ke_lo", lo=0.0)
        b = _num(c["ke_hi"], f"cells[{j}].ke_hi", lo=0.0)
        if not b > a:
            raise ScheduleError(f"schedule: cell {j} has ke_hi {b:g} <= ke_lo {a:g}")
        n = _num(c["n"], f"cells[{j}].n", lo=0.0)
        if n > 1:
            raise ScheduleError(f"schedule: cells[{j}].n must lie in [0, 1], got {n:g}")
        gains = {}
        for key in ("k_h", "k_switch"):
            v = c[key]
            if not isinstance(v, list) or len(v) != nx:
                raise ScheduleError(f"schedule: cells[{j}].{key} must be a list of {nx} "
                                    f"numbers for {mid}")
            gains[key] = tuple(_num(x, f"cells[{j}].{key}") for x in v)
        opt = {}
        for key in ("ke_design", "k_pa", "gamma", "rho_max", "rho_max_error", "tracking"):
            v = c.get(key)
            opt[key] = None if v is None else _num(v, f"cells[{j}].{key}")
        origin = c.get("origin")
        if origin is not None and not isinstance(origin, str):
            raise ScheduleError(f"schedule: cells[{j}].origin must be a string or null")
        cells.append(ScheduleCell(ke_lo=a, ke_hi=b, n=n, **gains,
                                  ke_design=opt.pop("ke_design") or 0.5 * (a + b), **opt,
                                  origin=origin))
    tol = 1e-9 * max(1.0, hi)
    if abs(cells[0].ke_lo - lo) > tol or abs(cells[-1].ke_hi - hi) > tol:
        raise ScheduleError(f"schedule: missing cells: the cells cover [{cells[0].ke_lo:g}, "
                            f"{cells[-1].ke_hi:g}], ke_range is [{lo:g}, {hi:g}]")
    for j in range(len(cells) - 1):
        if abs(cells[j].ke_hi - cells[j + 1].ke_lo) > tol:
            raise ScheduleError(f"schedule: missing cells: cell {j} ends at "
                                f"{cells[j].ke_hi:g}, cell {j + 1} starts at "
                                f"{cells[j + 1].ke_lo:g}")
    cert = d["certified"]
    if cert is not None and not isinstance(cert, bool):
        raise ScheduleError("schedule: certified must be true, false or null")
    dw = d["dwell_periods"]
    if dw is not None and (isinstance(dw, bool) or not isinstance(dw, int) or dw < 1):
        raise ScheduleError("schedule: dwell_periods must be an integer >= 1 or null")
    err = _num(d.get("ke_error", 0.0), "ke_error", lo=0.0)
    if err >= 1:
        raise ScheduleError("schedule: ke_error must lie in [0, 1)")
    desired = d.get("desired") or ("combined" if mid == "flexible-1dof-pd" else "rigid")
    resolve_desired(mid, desired)
    ng = d.get("n_grid", list(DEFAULT_N_GRID))
    cp = d.get("cell_points", CELL_POINTS)
    if isinstance(cp, bool) or not isinstance(cp, int) or cp < 2:
        raise ScheduleError("schedule: cell_points must be an integer >= 2")
    return GainSchedule(model=mid, params=params, desired=desired, delta=delta,
                        sample_time=ts, delay=delay, ke_range=(lo, hi), ke_error=err,
                        cells=tuple(cells), certified=cert, dwell_periods=dw,
                        certificate=d.get("certificate"),
                        n_grid=tuple(_num(v, "n_grid") for v in ng), cell_points=cp)


def save_schedule(s: GainSchedule, path) -> None:
    """Write the JSON table atomically (a reader sees the old file or the whole new one).

    Parameters
    ----------
    s : GainSchedule
        The schedule.
    path : str or path-like
        Destination (JSON).
    """
    atomic_write_text(Path(path), json.dumps(s.to_dict(), indent=1) + "\n")


def load_schedule(path, *, model: str | None = None) -> GainSchedule:
    """Read and validate a schedule file (:func:`schedule_from_dict`).

    Parameters
    ----------
    path : str or pathlib.Path
        A JSON schedule file (as written by ``design --method schedule --json FILE``).
    model : str or None
        If given, the model the schedule must be for (checked by
        :func:`schedule_from_dict`); None accepts any.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScheduleError(f"schedule: cannot read {p}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScheduleError(f"schedule: {p} is not a text file (a JSON schedule of design "
                            "--method schedule --json FILE)") from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScheduleError(f"schedule: {p} is not JSON ({exc.msg}, line {exc.lineno})"
                            ) from None
    return schedule_from_dict(d, model=model)
