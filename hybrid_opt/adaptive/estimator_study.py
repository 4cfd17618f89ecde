"""Convergence time and bias of the online ``k_e`` estimators against noise and delay.

:func:`contact_signal` makes a true contact signal ``(x, xdot, F)``:

* ``source="simulate"``: the existing simulator, ``rigid-1dof`` under impedance control
  (stable at every ``k_e``, so the signal is the same contact for every estimator) moving
  from ``x_init = 0`` to ``x_0 = 1`` through a unilateral surface at ``x_c = 0.5``
  (``environment="surface"``): free space, impact, a damped transient into the spring
  (2.35) about ``x_c``, steady contact.  The simulator's own noise/delay options act on the
  controller's measurements but are not returned, so the signal is taken noise-free and the
  controller-side samples are made by :func:`hybrid_opt.adaptive.estimator.sensor_samples`.
* ``source="synthetic"``: plant-free (:func:`hybrid_opt.adaptive.estimator.recorded_signal`
  without noise): approach, contact ``sin^2`` in and out, release.

:func:`convergence_table` runs each estimator on seeded sensor samples of that signal for
every noise level and delay and reports, per row (medians / means over the seeds):

* ``detect_s``: time from the true onset (first sample with ``F != 0``) to the detection;
* ``converge_s``: time from the true onset until ``|k_hat - k_e| <= tol k_e`` for the rest of
  the first contact episode (up to the first true sample after it with ``|F| < f_on``: a
  bounce off the surface, or the tail of a release below the detector's threshold, which
  cannot be seen), ``inf`` if never; the median over seeds;
* ``bias``: mean of ``(k_hat - k_e) / k_e`` over the second half of the time in contact
  (samples with true ``|F| >= f_on`` where the detector reports contact), averaged over
  seeds; ``rms``: its root mean square over that window and the seeds; ``p99``: the 99th
  percentile of ``|k_hat - k_e| / k_e`` there (the estimator's error to certify against,
  :func:`hybrid_opt.adaptive.switching.certify_switching` ``neighbours=``);
* ``converged``: fraction of seeds that converged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_opt.adaptive.estimator import (
    ContactDetector,
    EstimatorError,
    KalmanEstimator,
    RLSEstimator,
    sensor_samples,
)

__all__ = ["ContactSignal", "contact_signal", "make_estimator", "convergence_table",
           "format_table", "METHODS", "NOISE_LEVELS", "DELAYS"]

#: estimator variants of the table
METHODS = ("rls-affine", "rls-rate", "kalman")
#: default (force noise N, position noise m) levels
NOISE_LEVELS = ((0.0, 0.0), (0.1, 1e-5), (0.5, 1e-4), (2.0, 5e-4))
#: default (position/velocity delay, force delay) in samples
DELAYS = ((0, 0), (2, 2), (5, 5), (0, 2))


@dataclass
class ContactSignal:
    """A true contact signal: time, position, velocity, force, true ``k_e`` and ``x_c``."""

    t: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    f: np.ndarray
    k_e: float
    x_c: float
    source: str

    @property
    def onset(self) -> int:
        """Index of the first sample in contact (``F != 0``)."""
        nz = np.flatnonzero(self.f != 0)
        if nz.size == 0:
            raise EstimatorError("the signal never touches the surface")
        return int(nz[0])

    @property
    def contact_end(self) -> int:
        """Index one past the last sample in contact."""
        return int(np.flatnonzero(self.f != 0)[-1]) + 1


def contact_signal(k_e: float, *, source: str = "simulate", duration: float = 0.6,
                   dt: float = 1e-3, surface: float = 0.5) -> ContactSignal:
    """True contact signal at stiffness ``k_e`` (module doc).

    Parameters
    ----------
    k_e : float
        Contact stiffness (N/m), > 0.
    source : {"simulate", "synthetic"}
        A simulated impact of the plant or the plant-free signal of
        :func:`hybrid_opt.adaptive.estimator.recorded_signal` (module doc).
    duration : float
        Length (s).
    dt : float
        Sample time (s).
    surface : float
        Contact point (m).

    Raises
    ------
    EstimatorError
        ``k_e <= 0`` or an unknown source.
    """
    if not (isinstance(k_e, int | float) and math.isfinite(k_e) and k_e > 0):
        raise EstimatorError(f"k_e must be a finite stiffness > 0, got {k_e!r}")
    if source == "simulate":
        from hybrid_opt.simulate import simulate

        r = simulate("rigid-1dof", controller="impedance", k_e=float(k_e), duration=duration,
                     dt=dt, environment="surface", surface=surface, metrics=False)
        return ContactSignal(r.t, r.states["x"], r.states["xdot"], r.force, float(k_e),
                             float(surface), source)
    if source == "synthetic":
        from hybrid_opt.adaptive.estimator import recorded_signal

        n = int(round(duration / dt)) + 1
        sig = recorded_signal(n, k_e=float(k_e), x_c=surface, dt=dt, noise_f=0.0)
        return ContactSignal(np.arange(n) * dt, sig[:, 0], sig[:, 1], sig[:, 2], float(k_e),
                             float(surface), source)
    raise EstimatorError(f"source must be simulate or synthetic, got {source!r}")


def make_estimator(method: str, noise_f: float, noise_x: float, *, forgetting: float = 0.995):
    """The estimator of a table row, its detector thresholds above the force noise.

    ``f_on = max(1 N, 5 sigma_F)``, ``f_off = f_on / 2``, two samples to declare contact and
    three to release; the Kalman filter is told the noise levels
    (``sigma_f = max(sigma_F, 0.05 N)``, ``sigma_x = sigma_x``).

    Parameters
    ----------
    method : str
        ``"rls-affine"``, ``"rls-rate"`` or ``"kalman"``.
    noise_f : float
        Force noise (N).
    noise_x : float
        Position noise (m).
    forgetting : float
        RLS forgetting factor in (0, 1].
    """
    f_on = max(1.0, 5.0 * float(noise_f))
    det = ContactDetector(f_on=f_on, f_off=0.5 * f_on, n_on=2, n_off=3)
    if method == "rls-affine":
        return RLSEstimator(forgetting=forgetting, regressor="affine", detector=det)
    if method == "rls-rate":
        return RLSEstimator(forgetting=forgetting, regressor="rate", detector=det)
    if method == "kalman":
        return KalmanEstimator(sigma_f=max(float(noise_f), 0.05), sigma_x=float(noise_x),
                               detector=det)
    raise EstimatorError(f"method must be one of {', '.join(METHODS)}, got {method!r}")


def _metrics(sig: ContactSignal, k_hat: np.ndarray, contact: np.ndarray, tol: float,
             f_on: float) -> tuple[float, float, float, np.ndarray]:
    on = sig.onset
    dt = float(sig.t[1] - sig.t[0])
    seen = np.abs(sig.f) >= f_on  # detectable contact
    after = np.flatnonzero(~seen[on:] & (np.arange(sig.f.size - on) > 0)
                           & (np.abs(sig.f[on:]) < f_on))
    first = np.flatnonzero(seen[on:])
    # the first contact episode: from the onset to the first drop below f_on after it
    start = on + (int(first[0]) if first.size else 0)
    drop = after[after > start - on]
    end = on + int(drop[0]) if drop.size else sig.f.size
    det = np.flatnonzero(contact[on:] > 0.5)
    detect = det[0] * dt if det.size else math.inf
    rel = (k_hat[on:end] - sig.k_e) / sig.k_e
    bad = np.flatnonzero(np.abs(rel) > tol)
    if bad.size == 0:
        conv = 0.0
    elif bad[-1] == rel.size - 1:
        conv = math.inf
    else:
        conv = (bad[-1] + 1) * dt
    last = int(np.flatnonzero(seen)[-1]) + 1
    idx = np.arange(on, last)
    idx = idx[idx >= (on + last) // 2]
    idx = idx[seen[idx] & (contact[idx] > 0.5)]
    half = (k_hat[idx] - sig.k_e) / sig.k_e
    return detect, conv, float(half.mean()) if half.size else math.nan, half


def convergence_table(*, k_e=(1000.0, 5000.0), source: str = "simulate",
                      methods=METHODS, noise=NOISE_LEVELS, delays=DELAYS, seeds: int = 5,
                      tol: float = 0.1, forgetting: float = 0.995, duration: float = 0.6,
                      dt: float = 1e-3) -> list[dict]:
    """Convergence time and bias per estimator, stiffness, noise level and delay (module doc).

    Parameters
    ----------
    k_e : sequence of float
        True stiffnesses (N/m, > 0), one contact signal each.
    source : {"simulate", "synthetic"}
        Where the true signal comes from (:func:`contact_signal`).
    methods : sequence of str
        Among :data:`METHODS`.
    noise : sequence of (float, float)
        ``(sigma_F, sigma_x)`` white-noise levels (N, m) of the force and the position (the
        velocity gets ``sigma_x / dt``-free noise ``sigma_x / (10 dt)``; it is not used by
        the estimators).
    delays : sequence of (int, int)
        ``(delay_x, delay_f)`` in samples (position/velocity, force).
    seeds : int
        Noise realisations per row (seeds ``0 .. seeds-1``).
    tol : float
        Relative band of the convergence time.
    forgetting : float
        Forgetting factor of the RLS rows.
    duration : float
        Length (s) of each contact signal (:func:`contact_signal`).

    Returns
    -------
    list of dict
        One row per (method, k_e, noise, delay): ``method``, ``k_e``, ``noise_f``,
        ``noise_x``, ``delay_x``, ``delay_f``, ``detect_s``, ``converge_s``, ``bias``,
        ``rms``, ``p99``, ``converged``, ``source``, ``seeds``.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise EstimatorError(f"seeds must be an integer >= 1, got {seeds!r}")
    if not (isinstance(tol, int | float) and 0 < tol < 1):
        raise EstimatorError(f"tol must lie in (0, 1), got {tol!r}")
    RLSEstimator(forgetting=forgetting)  # validates the forgetting factor before any work
    for m in methods:
        if m not in METHODS:
            raise EstimatorError(f"method must be one of {', '.join(METHODS)}, got {m!r}")
    rows = []
    for ke in k_e:
        sig = contact_signal(float(ke), source=source, duration=duration, dt=dt)
        for method in methods:
            for nf, nx in noise:
                for dx, df in delays:
                    est = make_estimator(method, nf, nx, forgetting=forgetting)
                    det, conv, bias, window = [], [], [], []
                    for seed in range(seeds):
                        xs, vs, fs = sensor_samples(sig.x, sig.xdot, sig.f, delay_x=int(dx),
                                                    delay_f=int(df), noise_x=nx,
                                                    noise_v=nx / (10 * dt), noise_f=nf,
                                                    seed=seed)
                        tr = est.run(xs, vs, fs)
                        d, c, b, w = _metrics(sig, tr.k_e, tr.contact, tol,
                                              est.detector.f_on)
                        det.append(d)
                        conv.append(c)
                        bias.append(b)
                        window.append(w)
                    allw = np.concatenate(window)
                    rows.append({"method": method, "k_e": float(ke), "noise_f": float(nf),
                                 "noise_x": float(nx), "delay_x": int(dx), "delay_f": int(df),
                                 "detect_s": float(np.median(det)),
                                 "converge_s": float(np.median(conv)),
                                 "bias": float(np.mean(bias)),
                                 "rms": float(np.sqrt(np.mean(allw ** 2))),
                                 "p99": float(np.percentile(np.abs(allw), 99)),
                                 "converged": float(np.mean(np.isfinite(conv))),
                                 "source": sig.source, "seeds": int(seeds)})
    return rows


def format_table(rows: list[dict]) -> str:
    """The rows of :func:`convergence_table` as a fixed-width text table."""
    head = (f"{'method':<11}{'k_e':>7}{'sigF':>6}{'sigx':>8}{'dx':>4}{'df':>4}"
            f"{'detect ms':>11}{'conv ms':>9}{'bias %':>9}{'rms %':>8}{'p99 %':>8}{'conv':>6}")
    lines = [head]
    for r in rows:
        conv = "inf" if math.isinf(r["converge_s"]) else f"{1e3 * r['converge_s']:.0f}"
        lines.append(f"{r['method']:<11}{r['k_e']:>7g}{r['noise_f']:>6g}{r['noise_x']:>8g}"
                     f"{r['delay_x']:>4d}{r['delay_f']:>4d}{1e3 * r['detect_s']:>11.0f}"
                     f"{conv:>9}{100 * r['bias']:>9.2f}{100 * r['rms']:>8.2f}{100 * r['p99']:>8.2f}"
                     f"{r['converged']:>6.2f}")
    return "\n".join(lines)
