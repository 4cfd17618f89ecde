"""Monte Carlo robustness: ``rho(A_dis)`` (Theorem 2) under relative parameter errors.

Each sample draws, for every name in ``spread`` (name -> relative half-width ``w``), a
factor ``1 + u`` with ``u ~ U(-w, w)`` and multiplies that parameter's nominal value by it;
all other parameters, the derived ones included (``K_d``, ``D_theta``, ...), keep their
nominal values.  The default spread is an estimate error ``m_hat / m ~ U(0.8, 1.2)``
(``m_hat`` perturbed, ``m`` nominal), ``K_p`` +-10 % and, for the flexible models, ``K_m``
+-10 %.  The same parameter draw is evaluated on the whole ``n x k_e`` grid.

Sample ``i`` uses the stream ``Generator(PCG64(SeedSequence(seed).spawn(S)[i]))``, so the
numbers depend only on ``seed`` and ``i``: not on the executor, the number of workers or
how the samples are grouped into tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.design.context import DesignError
from hybrid_opt.design.infeasible import finite_or_none, infeasible_row, require_feasible
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.runtime.executor import run_map
from symbolic.models import NDOF, check_model_id, get_derived
from symbolic.numeric import resolve

__all__ = ["DEFAULT_SPREAD", "MonteCarloResult", "montecarlo_robustness"]

#: parameter -> relative half-width; only the names a model has are used
DEFAULT_SPREAD = {"m_hat": 0.2, "K_p": 0.1, "K_m": 0.1}
#: samples evaluated by one task
SAMPLES_PER_TASK = 8
#: largest number of samples x grid points per run
MAX_EVALUATIONS = 10_000_000


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Per ``(n, k_e)``: fraction of samples with ``rho < 1``, mean and max ``rho``."""

    model: str
    params: dict
    delta: float
    n: np.ndarray
    k_e: np.ndarray
    samples: int
    seed: int
    spread: dict
    errors: np.ndarray  # (samples, len(spread)) relative errors u, names sorted
    rho: np.ndarray  # (samples, len(n), len(k_e))
    stable_fraction: np.ndarray
    rho_mean: np.ndarray
    rho_max: np.ndarray
    infeasible: tuple = ()  # rows of the points where some sample's rho is not finite

    def to_dict(self) -> dict:
        """JSON document; a non-finite ``rho_mean``/``rho_max`` is ``null`` and the
        ``infeasible`` rows are listed when there are any."""
        def grid(a):
            return [[finite_or_none(v) for v in row] for row in np.asarray(a)]

        doc = {"model": self.model, "params": self.params, "delta": self.delta,
               "n": self.n.tolist(), "k_e": self.k_e.tolist(),
               "stable_fraction": self.stable_fraction.tolist(),
               "rho_mean": grid(self.rho_mean), "rho_max": grid(self.rho_max),
               "samples": self.samples, "seed": self.seed, "spread": self.spread}
        if self.infeasible:
            doc["infeasible"] = [dict(r) for r in self.infeasible]
        return doc


def _samples(model_id: str, values: dict, delta: float, n: tuple, k_e: tuple,
             spread: tuple, seeds: tuple) -> list:
    """Worker task: ``(errors, rho grid)`` for each seed (a spawned SeedSequence)."""
    from hybrid_opt.analysis.stability import stability_map

    out = []
    for ss in seeds:
        rng = np.random.Generator(np.random.PCG64(ss))
        u = np.array([rng.uniform(-w, w) for _, w in spread])
        vals = dict(values)
        for (name, _), ui in zip(spread, u, strict=True):
            vals[name] = values[name] * (1.0 + ui)
        rho = stability_map(model_id, delta=delta, n=np.array(n), k_e=np.array(k_e), **vals)
        out.append((u, np.asarray(rho, dtype=float)))
    return out


def _nominal(model_id: str, preset: str | None, params: dict) -> dict:
    if model_id in NDOF:
        raise DesignError(f"montecarlo supports the 1-DOF models, not {model_id}")
    for name in ("n", "k_e", "delta"):
        if name in params:
            raise DesignError(f"{name} is an argument of its own, not a parameter")
    spec = get_derived(model_id).spec
    if "k_e" not in [p.name for p in spec.params]:
        raise DesignError(f"{model_id} has no environment stiffness k_e to sweep")
    values = resolve(spec, preset, params)
    return {k: float(v) for k, v in values.items() if k not in ("n", "k_e")}


def _spread(spread: dict | None, values: dict, model_id: str) -> dict:
    if spread is None:
        return {k: w for k, w in DEFAULT_SPREAD.items() if k in values}
    out = {}
    for name, w in spread.items():
        if name not in values:
            raise DesignError(f"spread: {name!r} is not a parameter of {model_id}; "
                              f"parameters: {', '.join(values)}")
        w = float(w)
        if not 0.0 <= w < 1.0:
            raise DesignError(f"spread: relative half-width of {name} must lie in [0, 1), "
                              f"got {w:g}")
        out[name] = w
    return out


def montecarlo_robustness(model, *, delta: float, n, k_e, samples: int = 100,
                          spread: dict | None = None, seed: int = 0,
                          preset: str | None = None, executor: str = "pool",
                          scheduler=None, workers: int | None = None,
                          **params) -> MonteCarloResult:
    """Robust stability of ``rho(A_dis) < 1`` over random relative parameter errors.

    Parameters
    ----------
    model : str or DerivedModel
        A 1-DOF model id with an environment stiffness.
    delta : float
        Period in s.
    n, k_e : float or array_like
        The grid of admittance fractions and stiffnesses.
    samples : int
        Number of parameter draws ``S``.
    spread : dict, optional
        Parameter name -> relative half-width (default :data:`DEFAULT_SPREAD`).
    seed : int
        Root of the :class:`numpy.random.SeedSequence`; sample ``i`` uses child ``i``.
    preset, **params
        Nominal parameters, as for :func:`hybrid_opt.spectral_radius`.
    executor, scheduler, workers
        As for :func:`hybrid_opt.runtime.executor.run_map`; results do not depend on them.

    Returns
    -------
    MonteCarloResult
        ``stable_fraction``, ``rho_mean``, ``rho_max`` of shape ``(len(n), len(k_e))``; a
        point where some sample's map overflows (``rho`` not finite) is counted unstable
        and listed in ``infeasible`` (a row with ``feasible`` false, the reason and the best
        ``rho`` reached).

    Raises
    ------
    DesignError
        Invalid input, or no point of the grid could be evaluated.
    """
    model_id = model.id if hasattr(model, "spec") else str(model)
    check_model_id(model_id)
    if isinstance(samples, bool) or int(samples) != samples or samples < 1:
        raise DesignError(f"samples must be an integer >= 1, got {samples!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise DesignError(f"seed must be an integer >= 0, got {seed!r}")
    samples, seed = int(samples), int(seed)
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    kes = np.atleast_1d(np.asarray(k_e, dtype=float)).ravel()
    validate_inputs(delta=delta, n=ns, k_e=kes)
    if samples * ns.size * kes.size > MAX_EVALUATIONS:
        raise DesignError(f"{samples} samples x {ns.size * kes.size} points; at most "
                          f"{MAX_EVALUATIONS} evaluations per run")
    values = _nominal(model_id, preset, params)
    spr = _spread(spread, values, model_id)
    items = tuple(sorted(spr.items()))
    seeds = np.random.SeedSequence(seed).spawn(samples)
    tasks = [(model_id, values, float(delta), tuple(ns.tolist()), tuple(kes.tolist()), items,
              tuple(seeds[s:s + SAMPLES_PER_TASK]))
             for s in range(0, samples, SAMPLES_PER_TASK)]
    parts = run_map(_samples, tasks, executor=executor, scheduler=scheduler, workers=workers,
                    desc="montecarlo samples")
    flat = [r for part in parts for r in part]
    errors = np.array([u for u, _ in flat]).reshape(samples, len(items))
    rho = np.stack([r for _, r in flat])
    rows = _infeasible_rows(rho, ns, kes)
    require_feasible([r["reason"] for r in rows] + [None] * (ns.size * kes.size - len(rows)),
                     "point of the Monte Carlo grid could be evaluated")
    return MonteCarloResult(model_id, values, float(delta), ns, kes, samples, seed,
                            dict(items), errors, rho, (rho < 1.0).mean(axis=0),
                            rho.mean(axis=0), rho.max(axis=0), tuple(rows))


def _infeasible_rows(rho: np.ndarray, ns: np.ndarray, kes: np.ndarray) -> list[dict]:
    """The points where the one-period map of some sample overflowed (``rho`` not finite):
    a row each, with the smallest finite ``rho`` of the samples (or ``None``)."""
    rows = []
    bad = ~np.isfinite(rho)
    for i, j in zip(*np.nonzero(bad.any(axis=0)), strict=True):
        col = rho[:, i, j]
        ok = col[np.isfinite(col)]
        rows.append(infeasible_row(
            f"n={ns[i]:g}, k_e={kes[j]:g}: the one-period map overflows (rho not finite) in "
            f"{int(bad[:, i, j].sum())} of {col.size} samples; use a smaller delta",
            float(ok.min()) if ok.size else None, n=float(ns[i]), k_e=float(kes[j])))
    return rows
