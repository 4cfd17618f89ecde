"""Each cell's gains of a schedule, chosen on the sampled loop they will run in.

Why not the continuous map
    The Moore-Penrose gain ``K_h(k_e, n)`` (3.58), (3.94) makes the *continuous* one-period
    map match the desired map at the design stiffness.  On the 1 kHz loop with a sensor delay
    that ranking is wrong, and more so in a scenario: the thesis's environment has its rest
    point at ``x_0`` (2.14), a surface elsewhere gives an equilibrium ``e* != 0`` at which the
    reset ``edot_d = K_switch X_i`` kicks the reference once per period.  Measured
    (``rigid-1dof-pd`` at preset 3.26, ``delta`` = 50 ms, 2 ms delay, 0.05 N noise, a surface
    at 0.9 m approached from rest at 0): the gain designed at ``k_e = 3000`` tracks the
    desired impedance with an RMS error of 0.04-0.1 m on surfaces of 1e3-5e4 N/m, the one
    designed in free space with 0.003 m; gains designed at 1e4 N/m and n >= 0.6 diverge in
    free space.  A schedule whose cells take their own centre's design loses to a fixed gain
    by 10x (issue 20).

What is done instead (:func:`select_gains`, the default of the schedule's design)
    :func:`hybrid_opt.adaptive.schedule.design_schedule` scores its candidates by what the
    controller does: sampled runs
    (:func:`hybrid_opt.adaptive.runner.scenario_run`, fixed gains, no estimator) from rest at
    0 towards ``x_0 = 1`` with a surface at :data:`SURFACE`, :data:`DURATION` s, the
    schedule's sample time (1 ms for a continuous-map schedule), delay, the force noise
    ``noise`` (seeded) and the controller's mass estimate exact (and ``m (1 -+ mass_error)``
    when given: worst of the runs).  Two kinds of run per stiffness: an *impact* (the surface
    is there from the start) and a *kick* (it appears at :data:`KICK` s, the link already
    beyond it).  The score of a run is its RMS of ``x - x_ideal`` against the desired
    impedance (2.2) on the same surface (``inf`` when unstable), compared as a ratio to the
    best candidate's (admittance control included) at the same point.

    * Candidates: the Moore-Penrose gains of every ``n`` at the free-space cell's centre,
      each cell's best own design (an impact at its centre) and impedance (``n = 0``, no
      reset).
    * The free-space cell's gains are the ones every impact happens under: the candidate
      with the least worst ratio over impacts and kicks onto free space and
      :data:`FREE_POINTS` cell edges across the range, each run holding the candidate
      through the impact period and then impedance (a contact cell takes over there).
    * A contact cell is scored at its centre (impact and kick) with the free-space gains
      through the impact period, among the :data:`CONTACT_POOL` best free-space candidates,
      impedance and its own best design.  It keeps the free-space gains unless a candidate's
      worst ratio is better by more than ``switch`` (:data:`SWITCH`) or the free-space gains
      are unstable there (a diverged run, or with ``stable_in`` a lifted map on the cell's
      grid with rho >= 1); among the better ones (within ``margin`` of the best) the one
      accepted along the longest run of cells is taken, so changes are few.

Cost: about ``(n-grid + cells) x (2 FREE_POINTS + 1) + cells x (CONTACT_POOL + 2) x 2``
runs of :data:`DURATION` s (8 cells, five ``n``: ~150 runs, about 15 CPU-s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.runner import FixedGains, scenario_params, scenario_run
from hybrid_opt.digital.laws import model_laws

__all__ = ["Candidate", "select_gains", "score_run", "DURATION", "SURFACE", "NOISE",
           "MASS_ERROR", "impedance_candidate"]

#: length of each scoring run (s): free flight, impact at ~0.25 s, settling
DURATION = 0.6
#: surface position of the scoring runs (the link starts at 0 and moves to x_0 = 1)
SURFACE = 0.9
#: stiffnesses (cell edges) the free-space gains are scored at, besides free space
FREE_POINTS = 4
#: candidates (the best free-space ones) the contact cells choose from, with impedance and
#: their own best design
CONTACT_POOL = 4
#: time at which the surface of a "kick" scoring run appears (s; the link is then at ~0.97 m)
KICK = 0.3
#: default force noise of the scoring runs (N)
NOISE = 0.05
#: default relative error of m_hat covered (0: exact only)
MASS_ERROR = 0.0
#: a candidate within this relative RMS of the best at a cell's ends is acceptable there
MARGIN = 0.05
#: a contact cell leaves the free-space gains only for a candidate whose worst RMS ratio is
#: better by more than this
SWITCH = 0.25


@dataclass(frozen=True)
class Candidate:
    """One gain set a cell may take: ``n``, ``K_h``, ``K_switch`` (3.94), ``gamma``, and where
    it was designed (``origin``)."""

    n: float
    k_h: tuple[float, ...]
    k_switch: tuple[float, ...]
    gamma: float | None = None
    origin: str = ""

    @property
    def key(self) -> tuple:
        """The candidate's identity (n and K_switch, rounded to 12 digits) for de-duplication."""
        return (round(self.n, 12),) + tuple(round(v, 12) for v in self.k_switch)


def impedance_candidate(ni: int) -> Candidate:
    """Impedance control (2.7) as a cell: ``n = 0``, no reset."""
    return Candidate(0.0, (0.0,) * ni, (0.0,) * ni, None, "impedance")


#: first sample inside the surface of a free-gain approach, by its settings
_APPROACH: dict[tuple, int] = {}


class _AfterImpact:
    """Policy: ``first`` until the period after ``periods`` periods, then ``then``."""

    def __init__(self, first: Candidate, then: Candidate, periods: int) -> None:
        self.gains = [FixedGains(c.n, tuple(c.k_switch)) for c in (first, then)]
        self.periods, self.count = periods, 0

    def update(self, k_hat: float):
        self.count += 1
        return self.gains[self.count > self.periods].update(k_hat)


def _profile(k: float, kind: str):
    t0 = KICK if kind == "kick" else 0.0
    return parse_profile([{"t_from": t0, "t_to": 1e3, "k_e": float(k)}])


def score_run(model: str, k: float, cand: Candidate | None, p: np.ndarray, *, delta: float,
              dt: float, delay: float, noise: float, seed: int,
              free: Candidate | None = None, kind: str = "impact") -> float:
    """RMS of ``x - x_ideal`` of one scoring run (module doc); ``inf`` when unstable.

    ``kind`` ``"impact"``: the surface of stiffness ``k`` is there from the start (an
    approach and an impact); ``"kick"``: it appears at :data:`KICK` s, the link already
    beyond it (a sudden force).  ``cand`` None: admittance control alone.  With ``free``,
    that gain runs until the first period that starts in contact (the impact happens under
    the free-space cell's gains, as in a scheduled run).

    Parameters
    ----------
    model : str
        The scenario model the run simulates.
    k : float
        Surface stiffness ``k_e`` (N/m); 0 is free space.
    cand : Candidate or None
        The gains held during the run (``n``, ``K_switch`` (3.94)); None: admittance control.
    p : numpy.ndarray
        The model's parameter vector of the run (the runner's ``p``; the mass variants of
        ``mass_error`` are separate vectors).
    delta : float
        Switching period (s).
    dt : float
        Controller sample time (s).
    delay : float
        Sensor delay (s).
    noise : float
        Standard deviation of the force noise (N).
    seed : int
        Seed of the force noise.
    free : Candidate or None
        The free-space cell's gains, held until the first period starting in contact.
    kind : str
        ``"impact"`` or ``"kick"`` (above).
    """
    prof = _profile(k, kind)
    common = dict(delta=delta, duration=DURATION, dt=dt, delay=delay, noise=noise,
                  seed=seed, surface=SURFACE, p=p)
    if cand is None:  # admittance control alone
        run = scenario_run(model, prof, None, None, controller="admittance", **common)
        return float(run.metrics["rms"]) if run.metrics["stable"] else math.inf
    policy = FixedGains(cand.n, tuple(cand.k_switch))
    if free is not None and k > 0:
        if kind == "kick":
            first = round(KICK / dt)
        else:
            key = (model, free.key, tuple(np.round(p, 12)), delta, dt, delay, noise, seed)
            if key not in _APPROACH:
                approach = scenario_run(model, _profile(0.0, kind),
                                        FixedGains(free.n, tuple(free.k_switch)), None,
                                        controller="hybrid", **common)
                inside = np.flatnonzero(np.nan_to_num(approach.x, nan=np.inf) > SURFACE)
                _APPROACH[key] = int(inside[0]) if inside.size else approach.x.size
            first = _APPROACH[key]
        policy = _AfterImpact(free, cand, first // round(delta / dt) + 1)
    run = scenario_run(model, prof, policy, None, controller="hybrid", **common)
    m = run.metrics
    return float(m["rms"]) if m["stable"] else math.inf


def select_gains(model: str, params: dict, edges, own: list[list[Candidate]], *,
                 delta: float, dt: float, delay: float, noise: float = NOISE, seed: int = 0,
                 mass_error: float = MASS_ERROR, margin: float = MARGIN,
                 switch: float = SWITCH, stable_in=None) -> tuple[list[Candidate], list[dict]]:
    """Choose each cell's gains on the sampled loop (module doc).

    Parameters
    ----------
    model : str
        ``rigid-1dof-pd`` or ``flexible-1dof-pd``.
    params : dict
        The schedule's resolved parameters.
    edges : array_like
        Cell edges (``cells + 1``).
    own : list of list of Candidate
        Per cell, its centre's Moore-Penrose designs (one per ``n``).
    delta, dt, delay, noise, seed
        Period, sample time, sensor delay (s), force noise (N) and seed of the runs.
    mass_error : float
        Relative ``m_hat`` error covered, in ``[0, 1)``.
    margin : float
        Relative RMS above the best at which a candidate is still acceptable in a cell.
    switch : float
        Relative improvement of the worst ratio for which a contact cell leaves the
        free-space gains.
    stable_in : callable, optional
        ``stable_in(candidate, cell) -> bool``: whether the candidate's one-period maps are
        stable on the cell's ``k_e`` grid (the schedule's lifted maps); a candidate that is
        not counts as one unstable run there.

    Returns
    -------
    list of Candidate, list of dict
        The chosen gains per cell and, per cell, the scores (``points``, ``best`` RMS at each
        point, and per candidate its RMS at each point).
    """
    ni = model_laws(model).ni
    p = scenario_params(model, None, dict(params))
    ps = [p]
    if mass_error:
        m = float(p[model_laws(model).param_names.index("m")])
        ps += [scenario_params(model, None, dict(params), m_hat=m * (1 + f))
               for f in (-mass_error, mass_error)]
    cache: dict[tuple, float] = {}

    free: list[Candidate | None] = [None]

    def rms(c: Candidate, pt: tuple[float, str]) -> float:
        f = free[0]
        key = (c.key, pt, None if f is None else f.key)
        if key not in cache:
            cache[key] = max(score_run(model, pt[0], c, pm, delta=delta, dt=dt, delay=delay,
                                       noise=noise, seed=seed, free=f, kind=pt[1])
                             for pm in ps)
        return cache[key]

    adm_cache: dict[tuple[float, str], float] = {}

    def adm(pt: tuple[float, str]) -> float:
        """Admittance control (2.9) on the same run: a reference of the ratios (it is a row
        of the ``--compare`` table), not a candidate (it has no reset to hold per cell)."""
        if pt not in adm_cache:
            adm_cache[pt] = max(score_run(model, pt[0], None, pm, delta=delta, dt=dt,
                                          delay=delay, noise=noise, seed=seed, kind=pt[1])
                                for pm in ps)
        return adm_cache[pt]

    imp = impedance_candidate(ni)
    edges = [float(e) for e in edges]
    m = len(edges) - 1
    centres = [float(np.expm1(0.5 * (math.log1p(edges[j]) + math.log1p(edges[j + 1]))))
               for j in range(m)]
    # contact cells: scored at their centre, an impact and a kick; the free-space gains at
    # free space and at FREE_POINTS stiffnesses across the range (edges, log(1 + k) spaced)
    points = [[(centres[j], "impact"), (centres[j], "kick")] for j in range(m)]
    pick = np.unique(np.round(np.linspace(1, m, min(FREE_POINTS, m))).astype(int))
    allk = [(0.0, "impact")] + [(edges[i], kind) for i in pick for kind in ("impact", "kick")]
    if edges[0] > 0:
        allk = [(edges[0], "impact")] + allk[1:]

    def dedupe(cands) -> list[Candidate]:
        out: list[Candidate] = []
        for c in cands:
            if c.key not in {q.key for q in out}:
                out.append(c)
        return out

    def worst(c: Candidate, ks, best) -> tuple[int, float]:
        """(unstable runs, worst RMS ratio to ``best``) of ``c`` at the stiffnesses ``ks``."""
        row = [rms(c, k) for k in ks]
        bad = sum(not math.isfinite(v) for v in row)
        ratios = [v / best[k] for v, k in zip(row, ks, strict=True)
                  if math.isfinite(v) and best[k] > 0]
        return (bad, max(ratios, default=math.inf))

    # stage A: each cell's best own design (an impact at its centre)
    own_best = [min(own[j], key=lambda c, j=j: rms(c, (centres[j], "impact")))
                for j in range(m)]
    pool = dedupe([*own[0], *own_best, imp])
    # stage B: the free-space gains are the ones every impact happens under: scored by
    # impacts onto every cell's ends, against the best of the pool and of admittance
    free_cache: dict[tuple, float] = {}

    def rms_free(c: Candidate, pt: tuple[float, str]) -> float:
        """``c`` as the free-space gains: free flight, the approach and the impact period,
        then impedance (2.7) (a contact cell's gains take over in a scheduled run)."""
        key = (c.key, pt)
        if key not in free_cache:
            free_cache[key] = max(score_run(model, pt[0], imp if pt[0] > 0 else c, pm,
                                            delta=delta, dt=dt, delay=delay, noise=noise,
                                            seed=seed, free=c if pt[0] > 0 else None,
                                            kind=pt[1]) for pm in ps)
        return free_cache[key]

    def worst_free(c: Candidate) -> tuple[int, float]:
        row = [rms_free(c, k) for k in allk]
        bad = sum(not math.isfinite(v) for v in row)
        ratios = [v / best_all[k] for v, k in zip(row, allk, strict=True)
                  if math.isfinite(v) and best_all[k] > 0]
        return (bad, max(ratios, default=math.inf))

    best_all = {k: min([rms_free(c, k) for c in pool] + [adm(k)]) for k in allk}
    free_gain = min(pool, key=worst_free)
    free_report = {"points": allk, "best": [best_all[k] for k in allk],
                   "ratio": worst_free(free_gain)[1]}
    # stage C: a contact cell keeps the free-space gains unless another candidate's worst
    # ratio at the cell's ends (runs with the free gains through the impact period) is
    # better by more than ``switch`` (or the free gains are unstable there); the switching
    # cells take the candidate acceptable along the longest run of cells
    free[0] = free_gain
    top = sorted(pool, key=lambda c: worst(c, allk, best_all))[:CONTACT_POOL]
    pool = dedupe([free_gain, *top, imp])
    best_at = [{k: min([rms(c, k) for c in dedupe([*pool, own_best[j]])] + [adm(k)])
                for k in points[j]} for j in range(m)]
    pools = [dedupe([*pool, own_best[j]]) for j in range(m)]
    pool = dedupe([q for pl in pools for q in pl])
    def ranked(c: Candidate, j: int) -> tuple[int, float]:
        if c not in pools[j]:
            return (math.inf, math.inf)
        bad, r = worst(c, points[j], best_at[j])
        if stable_in is not None and not stable_in(c, j):  # unstable between the points
            bad += 1
        return (bad, r)

    ranks = [[ranked(c, j) for c in pool] for j in range(m)]
    accept: list[set[int]] = []
    for j in range(m):
        rf = ranks[j][0]
        better = [q for q, r in enumerate(ranks[j]) if r[0] < rf[0]
                  or (r[0] == rf[0] == 0 and r[1] * (1 + switch) < rf[1])]
        if j == 0 or not better:
            accept.append({0})
            continue
        top = min(ranks[j][q] for q in better)
        accept.append({q for q in better if ranks[j][q][0] == top[0]
                       and ranks[j][q][1] <= top[1] * (1 + margin)})
    chosen: list[Candidate] = [free_gain] * m
    j = 1
    while j < m:
        runs = []
        for q in accept[j]:
            r = j
            while r < m and q in accept[r]:
                r += 1
            runs.append((-(r - j), max(ranks[i][q] for i in range(j, r)), q, r))
        _, _, q, r = min(runs)
        for i in range(j, r):
            chosen[i] = pool[q]
        j = r
    report = []
    for j, c in enumerate(chosen):
        report.append({"points": list(points[j]), "best": [best_at[j][k] for k in points[j]],
                       "chosen": c.origin, "ratio": worst(c, points[j], best_at[j])[1],
                       "free_ratio": ranks[j][0][1],
                       "rms": [rms(c, k) for k in points[j]],
                       "tried": [{"origin": q.origin, "n": q.n,
                                  "rms": [rms(q, k) for k in points[j]]} for q in pools[j]]})
    report[0]["free_space"] = free_report
    return chosen, report
