"""What a validation run reports: :class:`ValidationRun` (one point) and
:class:`ValidationGrid` (a grid with its confusion table), with JSON and CSV output."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = ["NEAR_ONE", "ValidationRun", "ValidationGrid", "confusion"]

#: points whose predicted rho lies within this fraction of 1 are left out of the verdicts
NEAR_ONE = 0.03


def _num(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass
class ValidationRun:
    """One point: the measured growth rate beside the predictions (module doc of
    :mod:`hybrid_opt.validate`). Traces: ``t`` (s), ``position`` (the tool's penetration
    into the table, m), ``force`` (the measured ``F_ext``, N: minus the normal contact
    force), ``command`` (the held command; joint torques for an arm)."""

    model: str
    engine: str
    n: float
    n_used: float
    delta: float
    k_e: float | None
    sample_time: float
    delay: float
    delay_samples: int
    physics_dt: float
    integrator: str
    growth_rate: float | None
    growth_rate_norm: float | None
    fit_periods: int
    fit_eigenvalues: list
    rho_phi: float | None
    rho_phi_note: str | None
    rho_adis: float | None
    stop: str | None
    stop_at: float | None
    calibration: dict
    setup: dict
    t: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)
    force: np.ndarray = field(repr=False)
    command: np.ndarray = field(repr=False)
    #: the plant states ``z`` at the samples (positions, velocities; offsets from ``q*``)
    states: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

    @property
    def rho_predicted(self) -> float | None:
        """``rho(Phi)`` where it is available, else ``rho(A_dis)``."""
        return self.rho_phi if self.rho_phi is not None else self.rho_adis

    @property
    def predicted_stable(self) -> bool | None:
        """``rho < 1`` of the prediction (rho(Phi), else rho(A_dis)); None without one."""
        r = self.rho_predicted
        return None if r is None else bool(r < 1)

    @property
    def observed_stable(self) -> bool:
        """The measured rate below 1; without a fit (fewer than 3 periods in contact), stable
        iff the tool stayed on the table for the whole run."""
        if self.growth_rate is not None:
            return bool(self.growth_rate < 1)
        return self.stop is None

    @property
    def relative_error(self) -> float | None:
        """``growth_rate / rho(Phi) - 1`` (None without either)."""
        if self.growth_rate is None or self.rho_phi is None:
            return None
        return self.growth_rate / self.rho_phi - 1.0

    @property
    def near_one(self) -> bool:
        """Whether the predicted rho is within :data:`NEAR_ONE` of 1 (left out of the table)."""
        r = self.rho_predicted
        return r is not None and abs(r - 1.0) < NEAR_ONE

    def summary(self) -> dict:
        """Every scalar of the run and the verdicts (JSON-ready, no traces)."""
        d = {k: v for k, v in asdict(self).items() if k not in ("t", "position", "force",
                                                               "command", "states")}
        for k in ("growth_rate", "growth_rate_norm", "rho_phi", "rho_adis"):
            d[k] = _num(d[k])
        d |= {"rho_predicted": _num(self.rho_predicted),
              "predicted_stable": self.predicted_stable,
              "observed_stable": self.observed_stable,
              "agree": (None if self.predicted_stable is None
                        else self.predicted_stable == self.observed_stable),
              "relative_error": _num(self.relative_error), "near_one": self.near_one}
        return _clean(d)

    def to_json(self) -> str:
        """The run as a JSON document: its summary and its traces."""
        d = self.summary()
        d["traces"] = {"t": _floats(self.t), "position": _floats(self.position),
                       "force": _floats(self.force),
                       "command": np.asarray(self.command, dtype=float).tolist()}
        return json.dumps(d, indent=1, allow_nan=False)

    def to_csv(self) -> str:
        """The run's traces as CSV: time, position, force and the command per sample."""
        s = io.StringIO()
        w = csv.writer(s)
        cmd = np.asarray(self.command, dtype=float)
        cmd = cmd.reshape(len(self.t), -1) if len(self.t) else cmd.reshape(0, 1)
        w.writerow(["t", "position", "force"] + [f"command_{i + 1}" for i in
                                                 range(cmd.shape[1])])
        for i in range(len(self.t)):
            w.writerow([repr(float(self.t[i])), repr(float(self.position[i])),
                        repr(float(self.force[i]))] + [repr(float(v)) for v in cmd[i]])
        return s.getvalue()


def _floats(a) -> list:
    return [float(v) for v in np.asarray(a, dtype=float).ravel()]


def _clean(v):
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if isinstance(v, (np.floating, float)):
        return _num(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def confusion(runs) -> dict:
    """Predicted stable/unstable x observed, over the runs whose predicted rho is not
    within :data:`NEAR_ONE` of 1; ``agreement`` the fraction on the diagonal."""
    table = {"stable_stable": 0, "stable_unstable": 0, "unstable_stable": 0,
             "unstable_unstable": 0}
    skipped = 0
    for r in runs:
        if r.predicted_stable is None or r.near_one:
            skipped += 1
            continue
        key = (f"{'stable' if r.predicted_stable else 'unstable'}_"
               f"{'stable' if r.observed_stable else 'unstable'}")
        table[key] += 1
    counted = sum(table.values())
    agree = table["stable_stable"] + table["unstable_unstable"]
    return {"predicted_observed": table, "counted": counted, "skipped_near_one": skipped,
            "agreement": agree / counted if counted else None}


@dataclass
class ValidationGrid:
    """A grid of runs (``n`` rows x ``k_e`` columns) and its confusion table."""

    model: str
    n: np.ndarray
    k_e: np.ndarray
    runs: list
    seconds: float

    @property
    def table(self) -> dict:
        """The confusion table of the grid (predicted x observed stable, points near 1 out)."""
        return confusion(self.runs)

    def within(self, tol: float) -> dict:
        """How many runs with ``rho(Phi)`` (not near 1) have ``|rate / rho - 1| <= tol``."""
        errs = [abs(r.relative_error) for r in self.runs
                if r.relative_error is not None and not r.near_one]
        return {"points": len(errs), "within": sum(e <= tol for e in errs),
                "max_relative_error": max(errs) if errs else None}

    def to_json(self) -> str:
        """The grid as a JSON document: the confusion table, the 2 % count and every point."""
        d = {"model": self.model, "n": _floats(self.n), "k_e": _floats(self.k_e),
             "seconds": self.seconds, "confusion": self.table,
             "within_2_percent": self.within(0.02),
             "points": [r.summary() for r in self.runs]}
        return json.dumps(_clean(d), indent=1, allow_nan=False)

    def to_csv(self) -> str:
        """The grid as CSV: one row a point (rates, predictions, verdicts, stop)."""
        s = io.StringIO()
        w = csv.writer(s)
        cols = ["n", "n_used", "k_e", "growth_rate", "rho_phi", "rho_adis",
                "predicted_stable", "observed_stable", "relative_error", "stop"]
        w.writerow(cols)
        for r in self.runs:
            d = r.summary()
            w.writerow(["" if d[c] is None else (repr(d[c]) if isinstance(d[c], float)
                                                  else d[c]) for c in cols])
        return s.getvalue()
