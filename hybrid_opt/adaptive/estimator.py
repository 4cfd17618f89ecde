"""Online estimation of the environment stiffness ``k_e`` and contact point ``x_c``.

The thesis models the environment as a spring ``F_ext = -k_e x`` (2.35) with its rest point at
the origin and ``k_e`` known; its closing paragraph names "adaptive approximation of the
external stiffness" as future work.  A controller knows neither ``k_e`` nor where the surface
is, so the model estimated here is the spring of (2.35) about an unknown contact point::

    F_ext = -k_e (x - x_c)                                   (2.35) about x_c

from the samples the controller has: position ``x``, velocity ``xdot`` and force ``F``,
possibly delayed and noisy (:func:`sensor_samples` makes such samples from a true signal).

Contact detector (hysteresis, :class:`ContactDetector`)
    Contact is declared after ``n_on`` consecutive samples with ``|F| > f_on`` and released
    after ``n_off`` consecutive samples with ``|F| < f_off`` (``0 <= f_off < f_on``).  In free
    space the estimate is ``k_e = 0`` (and ``x_c`` is NaN).  At every contact onset the
    estimator restarts from its prior (a new surface may be another one), centred on the
    previous sample when that one was already a contact sample (``|F| >= f_off``; with
    ``n_on >= 2`` it always is), so the first update already sees two contact samples.

Recursive least squares with forgetting (:class:`RLSEstimator`)
    ``regressor="affine"``: ``F = phi^T theta`` with ``phi = [-(x - x_r), 1]``,
    ``theta = [k_e, k_e (x_c - x_r)]`` where ``x_r`` is the position at the contact onset
    (centring keeps the two columns of comparable size; ``theta_2`` is the force at
    ``x_r``), so ``x_c = x_r + theta_2 / theta_1``.  ``regressor="rate"``: the differences
    ``F_k - F_{k-1} = -k_e (x_k - x_{k-1})``, ``x_c`` eliminated (``theta = [k_e]``;
    ``x_c = x + F / k_e`` reported).  Update with forgetting factor ``lambda`` in (0, 1]::

        e = F - phi^T theta,  g = P phi / (lambda + phi^T P phi),
        theta <- theta + g e,  P <- (P - g phi^T P) / lambda

    i.e. (bound inactive) ``theta_N`` minimises
    ``sum_k lambda^(N-k) e_k^2 + lambda^N |theta - theta_0|^2_(P_0^-1)`` (checked against that
    batch weighted least squares in the tests).  Bounded-trace
    anti-windup: while ``trace(P) > trace_max`` the step uses ``lambda = 1`` (in steady
    contact ``x`` is constant, one direction of ``theta`` is not excited and ``P`` would grow
    as ``lambda^-k``).  Persistence-of-excitation guard: the step forgets only while
    ``|x - x_prev| >= dx_min``; in steady contact it is ordinary least squares, which does
    not drift (with forgetting the unexcited direction was forgotten and ``k_e`` drifted from
    500 to 949 N/m in 1 s of steady contact, issue 20).  Change detector: ``n_res``
    consecutive residuals above ``r_max`` reset ``P`` to ``P_0`` (``theta`` kept), so a
    stiffness step under a steady contact goes into ``k_e`` (loose in ``P_0``) rather than the
    offset (tight).  Samples with ``|F| < f_off`` inside a contact are not used (the spring
    is one-sided: near release the data leave the model).

Kalman filter (:class:`KalmanEstimator`)
    ``k_e`` and ``x_c`` are random walks (variances ``q_k``, ``q_c`` per sample); the filter
    runs on the RLS parameter ``theta`` (in which the measurement is linear, so the update is
    exact) with the random walks mapped through ``d theta / d(k_e, x_c)``, and measurement
    variance ``R = sigma_F^2 + k_e^2 sigma_x^2`` (force noise and position noise through the
    spring).  An extended filter on ``[k_e, x_c]`` itself was tried first: linearised at the
    onset (``k_e = 0``, ``x_c`` unknown) its covariance collapses and it needs ~100 samples
    where this one needs a few.

Both have a one-sample :meth:`update` (what the controller calls each sample) and an offline
:meth:`run` over a recorded signal (arrays in, arrays out).  For the RLS the offline run is
vectorised: the CasADi step of :func:`rls_step_function` (the function exported to C)
folded with ``mapaccum``, checked against the numpy :meth:`RLSEstimator.update`; for the
Kalman filter it loops over :meth:`KalmanEstimator.update`.

Entry points for the CLI (not wired here): build the estimator from the options with
``RLSEstimator(forgetting=..., regressor=..., detector=ContactDetector(...))`` or
``KalmanEstimator(...)``; a bad option (forgetting factor outside (0, 1], a negative
stiffness, thresholds without hysteresis) raises :class:`EstimatorError` (a
``HybridOptError``: one line, exit 2) before anything runs.  The scheduled controller calls
``update(x, xdot, F)`` once per control sample on the delayed, noisy measurements and uses
``.k_e``; :mod:`hybrid_opt.export.estimator` gives the same step in C.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from symbolic.errors import HybridOptError

__all__ = ["EstimatorError", "ContactDetector", "StiffnessEstimate", "EstimateTrace",
           "RLSEstimator", "KalmanEstimator", "rls_step_function", "sensor_samples",
           "RLS_STATE", "RLS_PARAMS", "REGRESSORS", "recorded_signal"]

#: names of the entries of the RLS state vector (:func:`rls_step_function`)
RLS_STATE = ("contact", "count", "x_ref", "x_prev", "f_prev", "theta_k", "theta_b", "P_kk",
             "P_kb", "P_bb", "res_count")
#: names of the entries of the RLS parameter vector (:func:`rls_step_function`)
RLS_PARAMS = ("forgetting", "f_on", "f_off", "n_on", "n_off", "k_prior", "p_k", "p_b",
              "trace_max", "dx_min", "r_max", "n_res")
#: regressors of the RLS
REGRESSORS = ("affine", "rate")
#: longest fold of the offline run (longer signals are run in chunks, the state carried)
FOLD_CHUNK = 512
#: a stiffness estimate below this counts as zero when dividing by it (N/m)
K_MIN = 1e-9


class EstimatorError(HybridOptError):
    """A bad estimator option (forgetting factor, thresholds, prior) or signal."""


def _finite(name: str, v, *, lo: float | None = None, strict: bool = False) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise EstimatorError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise EstimatorError(f"{name} must be finite, got {v!r}")
    if lo is not None and (f <= lo if strict else f < lo):
        raise EstimatorError(f"{name} must be {'>' if strict else '>='} {lo:g}, got {f:g}")
    return f


def _count(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or int(v) < 1:
        raise EstimatorError(f"{name} must be an integer >= 1, got {v!r}")
    return int(v)


def _forgetting(v) -> float:
    lam = _finite("forgetting", v)
    if not 0.0 < lam <= 1.0:
        raise EstimatorError(f"forgetting factor must lie in (0, 1], got {lam:g}")
    return lam


@dataclass(frozen=True)
class ContactDetector:
    """Contact detection with hysteresis on ``|F|`` (module doc).

    Parameters
    ----------
    f_on : float
        Force magnitude (N) above which a sample counts towards contact (> ``f_off``).
    f_off : float
        Force magnitude (N) below which a sample counts towards release (>= 0).
    n_on, n_off : int
        Consecutive samples needed to declare contact / release (>= 1).
    """

    f_on: float = 1.0
    f_off: float = 0.5
    n_on: int = 2
    n_off: int = 3

    def __post_init__(self) -> None:
        f_on = _finite("f_on", self.f_on, lo=0.0, strict=True)
        f_off = _finite("f_off", self.f_off, lo=0.0)
        if not f_off < f_on:
            raise EstimatorError(f"hysteresis needs 0 <= f_off < f_on, got f_off={f_off:g}, "
                                 f"f_on={f_on:g}")
        object.__setattr__(self, "f_on", f_on)
        object.__setattr__(self, "f_off", f_off)
        object.__setattr__(self, "n_on", _count("n_on", self.n_on))
        object.__setattr__(self, "n_off", _count("n_off", self.n_off))

    def step(self, contact: bool, count: int, f_abs: float) -> tuple[bool, int, bool]:
        """One sample: ``(contact, count, changed)`` after seeing ``|F| = f_abs``.

        Parameters
        ----------
        contact : bool
            The state before the sample.
        count : int
            Consecutive samples so far towards the other state.
        f_abs : float
            The sample's force magnitude (N).
        """
        if not contact:
            count = count + 1 if f_abs > self.f_on else 0
            if count >= self.n_on:
                return True, 0, True
            return False, count, False
        count = count + 1 if f_abs < self.f_off else 0
        if count >= self.n_off:
            return False, 0, True
        return True, count, False

    def run(self, f) -> np.ndarray:
        """Contact flags (0/1) over a recorded force signal, starting in free space."""
        f = np.abs(_signal("f", f))
        out = np.zeros(f.size)
        contact, count = False, 0
        for i, a in enumerate(f):
            contact, count, _ = self.step(contact, count, float(a))
            out[i] = contact
        return out


class StiffnessEstimate(NamedTuple):
    """One sample's estimate: ``k_e`` (0 in free space), ``x_c`` (NaN there), contact flag."""

    k_e: float
    x_c: float
    contact: bool


@dataclass
class EstimateTrace:
    """Estimates over a recorded signal (arrays of the signal's length)."""

    k_e: np.ndarray
    x_c: np.ndarray
    contact: np.ndarray


def _signal(name: str, v, size: int | None = None) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise EstimatorError(f"{name} must be an array of numbers") from None
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise EstimatorError(f"{name} must be a non-empty array of finite numbers")
    if size is not None and a.size != size:
        raise EstimatorError(f"{name} has {a.size} samples, x has {size}")
    return a


@dataclass
class RLSEstimator:
    """Recursive least squares with forgetting on ``F = -k_e (x - x_c)`` (module doc).

    Parameters
    ----------
    forgetting : float
        Forgetting factor ``lambda`` in (0, 1] (1: ordinary recursive least squares).
    regressor : {"affine", "rate"}
        ``[-(x - x_r), 1]`` with ``theta = [k_e, k_e (x_c - x_r)]``, or force / position
        differences with ``theta = [k_e]``.
    detector : ContactDetector
        Contact detection with hysteresis.
    k_prior : float
        Prior ``k_e`` (N/m, >= 0) the estimate restarts from at each contact onset.
    k_std, f_std : float
        Prior standard deviations of ``k_e`` (N/m) and of the force at ``x_r`` (N), relative
        to a unit residual: ``P_0 = diag(k_std^2, f_std^2)``.  The force at ``x_r`` is a
        measured sample, so ``f_std`` is of the order of the force noise; a loose ``f_std``
        lets the first samples' force change go into the offset instead of ``k_e``.
    trace_max : float or None
        Bounded-trace anti-windup (None: ``trace(P_0)``; ``inf``: off).
    dx_min : float
        Persistence-of-excitation guard (m per sample, >= 0): the step forgets (``lambda <
        1``) only while ``|x - x_prev| >= dx_min``; in steady contact it is ordinary least
        squares, which does not drift (0: forget at every sample).
    r_max : float or None
        Change detector (N, > 0): ``n_res`` consecutive residuals ``|F - phi^T theta| >
        r_max`` reset the covariance to ``P_0`` (``theta`` kept): after a stiffness step
        under a steady contact the new force goes into ``k_e`` (``P_0`` is loose in ``k_e``
        and tight in the force at ``x_r``), not into the offset.  None: ``6 f_std``;
        ``inf``: off.
    n_res : int
        Consecutive large residuals that count as a change (>= 1).
    """

    forgetting: float = 0.98
    regressor: str = "affine"
    detector: ContactDetector = field(default_factory=ContactDetector)
    k_prior: float = 0.0
    k_std: float = 1e4
    f_std: float = 1.0
    trace_max: float | None = None
    dx_min: float = 5e-5
    r_max: float | None = None
    n_res: int = 3

    def __post_init__(self) -> None:
        self.forgetting = _forgetting(self.forgetting)
        self.dx_min = _finite("dx_min", self.dx_min, lo=0.0)
        self.n_res = _count("n_res", self.n_res)
        if self.regressor not in REGRESSORS:
            raise EstimatorError(f"regressor must be one of {', '.join(REGRESSORS)}, got "
                                 f"{self.regressor!r}")
        if not isinstance(self.detector, ContactDetector):
            raise EstimatorError("detector must be a ContactDetector")
        self.k_prior = _finite("k_prior (stiffness)", self.k_prior, lo=0.0)
        self.k_std = _finite("k_std", self.k_std, lo=0.0, strict=True)
        self.f_std = _finite("f_std", self.f_std, lo=0.0, strict=True)
        p0 = self.k_std ** 2 + (self.f_std ** 2 if self.regressor == "affine" else 0.0)
        if self.trace_max is None:
            self.trace_max = p0
        else:
            tm = float(self.trace_max)
            if not tm > 0 or math.isnan(tm):
                raise EstimatorError(f"trace_max must be > 0 (inf: off), got {self.trace_max!r}")
            self.trace_max = tm
        if self.r_max is None:
            self.r_max = 6.0 * self.f_std
        else:
            rm = float(self.r_max)
            if not rm > 0 or math.isnan(rm):
                raise EstimatorError(f"r_max must be > 0 (N; inf: off), got {self.r_max!r}")
            self.r_max = rm
        self.reset()

    @property
    def params(self) -> np.ndarray:
        """The parameter vector of :func:`rls_step_function` (order :data:`RLS_PARAMS`)."""
        d = self.detector
        return np.array([self.forgetting, d.f_on, d.f_off, d.n_on, d.n_off, self.k_prior,
                         self.k_std ** 2, self.f_std ** 2, self.trace_max, self.dx_min,
                         self.r_max, self.n_res])

    def reset(self) -> None:
        """Back to free space (state vector of :data:`RLS_STATE`, all zero)."""
        self.state = np.zeros(len(RLS_STATE))

    def update(self, x: float, xdot: float, f: float) -> StiffnessEstimate:
        """Process one controller sample ``(x, xdot, F)``; the estimate after it.

        ``xdot`` is accepted for a uniform interface; both regressors use positions (their
        differences for ``"rate"``), consistent with the force samples.

        Parameters
        ----------
        x : float
            Measured position (m).
        xdot : float
            Measured velocity (m/s; not used, see above).
        f : float
            Measured contact force (N).
        """
        s = self.state
        d = self.detector
        contact, count = bool(s[0] > 0.5), int(round(s[1]))
        was = contact
        contact, count, changed = d.step(contact, count, abs(f))
        onset = changed and contact
        lam = self.forgetting
        prev_ok = abs(s[4]) >= d.f_off  # the previous sample is a contact sample
        if onset:  # restart from the prior at the new contact point
            s[2] = s[3] if prev_ok else x
            s[5] = self.k_prior
            s[6] = (s[4] if prev_ok else f) if self.regressor == "affine" else 0.0
            s[7], s[8] = self.k_std ** 2, 0.0
            s[9] = self.f_std ** 2 if self.regressor == "affine" else 0.0
        if onset:
            s[10] = 0.0
        use = contact and abs(f) >= d.f_off
        if self.regressor == "rate":
            use = use and (was or onset) and prev_ok
        if use:
            phi_r = np.array([-(x - s[2]), 1.0]) if self.regressor == "affine" else \
                np.array([-(x - s[3]), 0.0])
            y_r = f if self.regressor == "affine" else f - s[4]
            big = abs(y_r - phi_r @ s[5:7]) > self.r_max
            s[10] = s[10] + 1.0 if big else 0.0
            if s[10] >= self.n_res:  # a change: covariance reset (theta kept)
                s[7], s[8] = self.k_std ** 2, 0.0
                s[9] = self.f_std ** 2 if self.regressor == "affine" else 0.0
                s[10] = 0.0
            P = np.array([[s[7], s[8]], [s[8], s[9]]])
            th = s[5:7].copy()
            if self.regressor == "affine":
                phi, y = np.array([-(x - s[2]), 1.0]), f
            else:
                phi, y = np.array([-(x - s[3]), 0.0]), f - s[4]
            excited = abs(x - s[3]) >= self.dx_min
            lam_k = lam if (np.trace(P) <= self.trace_max and excited) else 1.0
            Pphi = P @ phi
            g = Pphi / (lam_k + phi @ Pphi)
            th = th + g * (y - phi @ th)
            P = (P - np.outer(g, Pphi)) / lam_k
            s[5:7] = th
            s[7], s[8], s[9] = P[0, 0], 0.5 * (P[0, 1] + P[1, 0]), P[1, 1]
        s[0], s[1], s[3], s[4] = float(contact), float(count), x, f
        return self._output(x, f)

    def _output(self, x: float, f: float) -> StiffnessEstimate:
        s = self.state
        if s[0] < 0.5:
            return StiffnessEstimate(0.0, float("nan"), False)
        k = max(float(s[5]), 0.0)
        if k <= K_MIN:
            x_c = float(s[2])
        elif self.regressor == "affine":
            x_c = float(s[2] + s[6] / k)
        else:
            x_c = float(x + f / k)
        return StiffnessEstimate(k, x_c, True)

    def run(self, x, xdot, f, *, engine: str = "casadi") -> EstimateTrace:
        """Estimates over a recorded signal, from free space (the state is reset first).

        Parameters
        ----------
        x, xdot, f : array_like
            Samples as the controller sees them (same length).
        engine : {"casadi", "numpy"}
            ``"casadi"``: :func:`rls_step_function` folded over the signal with
            ``mapaccum`` (one call per chunk of up to :data:`FOLD_CHUNK` samples);
            ``"numpy"``: :meth:`update` per sample.
        """
        x = _signal("x", x)
        xdot, f = _signal("xdot", xdot, x.size), _signal("f", f, x.size)
        self.reset()
        if engine == "numpy":
            out = [self.update(a, b, c) for a, b, c in zip(x, xdot, f, strict=True)]
            return EstimateTrace(np.array([o.k_e for o in out]), np.array([o.x_c for o in out]),
                                 np.array([float(o.contact) for o in out]))
        if engine != "casadi":
            raise EstimatorError(f"engine must be casadi or numpy, got {engine!r}")
        U = np.vstack([x, xdot, f])
        Y = np.empty((3, x.size))
        k = 0
        while k < x.size:  # folds of power-of-two lengths, built once each (module cache)
            n = min(FOLD_CHUNK, 1 << int(math.log2(x.size - k)))
            S, out = _fold(self.regressor, n)(self.state, U[:, k:k + n], self.params)
            self.state = np.array(S[:, -1], dtype=float).ravel()
            Y[:, k:k + n] = np.array(out, dtype=float)
            k += n
        return EstimateTrace(Y[0], Y[1], Y[2])


@functools.lru_cache(maxsize=32)
def _fold(regressor: str, n: int):
    """:func:`rls_step_function` folded over ``n`` samples (``mapaccum``), cached."""
    return rls_step_function(regressor).mapaccum("rls_run", n)


def rls_step_function(regressor: str = "affine", name: str = "ke_rls_step"):
    """One RLS sample (detector, restart at onset, update, output) as a CasADi function.

    ``name(state[11], sample[3], params[12]) -> (state_next[11], out[3])`` with the state
    :data:`RLS_STATE`, the sample ``[x, xdot, F]``, the parameters :data:`RLS_PARAMS`
    (:attr:`RLSEstimator.params`) and ``out = [k_e, x_c, contact]`` (``k_e = 0``,
    ``x_c = NaN`` in free space).  The same arithmetic as :meth:`RLSEstimator.update`, with
    ``if_else`` for the branches; it is what :func:`hybrid_opt.export.estimator
    .export_estimator_c` turns into C.

    Parameters
    ----------
    regressor : {"affine", "rate"}
        The RLS model (module doc).
    name : str
        Name of the CasADi function (and of the generated C).
    """
    import casadi as ca

    if regressor not in REGRESSORS:
        raise EstimatorError(f"regressor must be one of {', '.join(REGRESSORS)}, got "
                             f"{regressor!r}")
    s = ca.SX.sym("state", len(RLS_STATE))
    u = ca.SX.sym("sample", 3)
    p = ca.SX.sym("params", len(RLS_PARAMS))
    x, f = u[0], u[2]
    (lam, f_on, f_off, n_on, n_off, k_prior, p_k, p_b, trace_max, dx_min, r_max,
     n_res) = (p[i] for i in range(len(RLS_PARAMS)))
    affine = regressor == "affine"
    a = ca.fabs(f)
    was = s[0] > 0.5
    # detector (ContactDetector.step)
    cnt_free = ca.if_else(a > f_on, s[1] + 1, 0)
    cnt_cont = ca.if_else(a < f_off, s[1] + 1, 0)
    onset = ca.logic_and(ca.logic_not(was), cnt_free >= n_on)
    release = ca.logic_and(was, cnt_cont >= n_off)
    contact = ca.if_else(was, ca.if_else(release, 0, 1), ca.if_else(onset, 1, 0))
    count = ca.if_else(was, ca.if_else(release, 0, cnt_cont), ca.if_else(onset, 0, cnt_free))
    # restart at onset
    prev_ok = ca.fabs(s[4]) >= f_off
    x_ref = ca.if_else(onset, ca.if_else(prev_ok, s[3], x), s[2])
    th_k = ca.if_else(onset, k_prior, s[5])
    th_b = ca.if_else(onset, ca.if_else(prev_ok, s[4], f) if affine else 0, s[6])
    P_kk = ca.if_else(onset, p_k, s[7])
    P_kb = ca.if_else(onset, 0, s[8])
    P_bb = ca.if_else(onset, p_b if affine else 0, s[9])
    res = ca.if_else(onset, 0, s[10])
    use = ca.logic_and(contact > 0.5, a >= f_off)
    if not affine:
        use = ca.logic_and(use, ca.logic_and(ca.logic_or(was, onset), prev_ok))
    # change detector: n_res large residuals restart about x_c (RLSEstimator.update)
    if affine:
        e_r = f - (-(x - x_ref) * th_k + th_b)
    else:
        e_r = (f - s[4]) - (-(x - s[3]) * th_k)
    res = ca.if_else(use, ca.if_else(ca.fabs(e_r) > r_max, res + 1, 0), res)
    restart = ca.logic_and(use, res >= n_res)
    P_kk = ca.if_else(restart, p_k, P_kk)
    P_kb = ca.if_else(restart, 0, P_kb)
    P_bb = ca.if_else(restart, p_b if affine else 0, P_bb)
    res = ca.if_else(restart, 0, res)
    if affine:
        phi0, phi1, y = -(x - x_ref), 1.0, f
    else:
        phi0, phi1, y = -(x - s[3]), 0.0, f - s[4]
    excited = ca.fabs(x - s[3]) >= dx_min
    lam_k = ca.if_else(ca.logic_and(P_kk + P_bb <= trace_max, excited), lam, 1)
    q0 = P_kk * phi0 + P_kb * phi1
    q1 = P_kb * phi0 + P_bb * phi1
    den = lam_k + phi0 * q0 + phi1 * q1
    g0, g1 = q0 / den, q1 / den
    e = y - (phi0 * th_k + phi1 * th_b)
    n_kk = (P_kk - g0 * q0) / lam_k
    n_kb = (P_kb - 0.5 * (g0 * q1 + g1 * q0)) / lam_k
    n_bb = (P_bb - g1 * q1) / lam_k
    th_k = ca.if_else(use, th_k + g0 * e, th_k)
    th_b = ca.if_else(use, th_b + g1 * e, th_b)
    P_kk, P_kb, P_bb = (ca.if_else(use, new, old) for new, old in
                        ((n_kk, P_kk), (n_kb, P_kb), (n_bb, P_bb)))
    s_next = ca.vertcat(contact, count, x_ref, x, f, th_k, th_b, P_kk, P_kb, P_bb, res)
    k_out = ca.fmax(th_k, 0)
    xc_in = (x_ref + th_b / ca.fmax(k_out, K_MIN)) if affine else (x + f / ca.fmax(k_out, K_MIN))
    xc_in = ca.if_else(k_out <= K_MIN, x_ref, xc_in)
    on = contact > 0.5
    out = ca.vertcat(ca.if_else(on, k_out, 0), ca.if_else(on, xc_in, np.nan), contact)
    return ca.Function(name, [s, u, p], [s_next, out], ["state", "sample", "params"],
                       ["state_next", "out"])


@dataclass
class KalmanEstimator:
    """Kalman filter with ``k_e`` and ``x_c`` as random walks (module doc).

    The filter state is the RLS parameter ``theta = [k_e, f_r]`` with ``f_r = k_e (x_c -
    x_r)`` the force at the onset position ``x_r``, in which the measurement ``F = -k_e (x -
    x_r) + f_r + v`` is linear (so the update is exact, not a linearisation).  The random
    walks of ``k_e`` and ``x_c`` enter through the Jacobian ``J = d theta / d(k_e, x_c) =
    [[1, 0], [x_c - x_r, k_e]]`` at the current estimate: ``Q_theta = J diag(q_k, q_c) J^T``
    per sample.  Measurement variance ``R = sigma_f^2 + k_e^2 sigma_x^2``.  The onset
    position ``x_r`` is the previous sample's when that was already a contact sample (as for
    :class:`RLSEstimator`).

    Parameters
    ----------
    q_k, q_c : float
        Random-walk variances per sample of ``k_e`` ((N/m)^2) and ``x_c`` (m^2), >= 0.
    sigma_f, sigma_x : float
        Standard deviations of the force (N, > 0) and position (m, >= 0) noise.
    detector : ContactDetector
        Contact detection with hysteresis.
    k_prior, k_std : float
        Prior ``k_e`` (N/m, >= 0) and its standard deviation (> 0) at each contact onset.
    f_std : float or None
        Prior standard deviation (N, > 0) of ``f_r`` about the force measured at ``x_r``
        (None: ``sigma_f``, the noise of that sample).
    r_max : float or None
        Change detector (N, > 0), as :class:`RLSEstimator`: ``n_res`` consecutive
        innovations ``|F - H theta| > r_max`` reset the covariance to the prior (``theta``
        kept).  Without it a stiffness step
        under a steady contact goes partly into ``f_r`` and stays there (a 3000 -> 9000 N/m
        step left ``k_e`` 8 % low for good).  None: ``6 sigma_f``; ``inf``: off.
    n_res : int
        Consecutive large innovations that count as a change (>= 1; default 1: the
        filter's first update after a step already explains most of it, wrongly split).
    """

    q_k: float = 1e2
    q_c: float = 1e-10
    sigma_f: float = 0.1
    sigma_x: float = 0.0
    detector: ContactDetector = field(default_factory=ContactDetector)
    k_prior: float = 0.0
    k_std: float = 1e4
    f_std: float | None = None
    r_max: float | None = None
    n_res: int = 1

    def __post_init__(self) -> None:
        self.n_res = _count("n_res", self.n_res)
        if self.r_max is None:
            self.r_max = 6.0 * _finite("sigma_f", self.sigma_f, lo=0.0, strict=True)
        elif not float(self.r_max) > 0 or math.isnan(float(self.r_max)):
            raise EstimatorError(f"r_max must be > 0 (N; inf: off), got {self.r_max!r}")
        self.r_max = float(self.r_max)
        for name in ("q_k", "q_c", "sigma_x"):
            setattr(self, name, _finite(name, getattr(self, name), lo=0.0))
        if self.f_std is None:
            self.f_std = _finite("sigma_f", self.sigma_f, lo=0.0, strict=True)
        for name in ("sigma_f", "k_std", "f_std"):
            setattr(self, name, _finite(name, getattr(self, name), lo=0.0, strict=True))
        self.k_prior = _finite("k_prior (stiffness)", self.k_prior, lo=0.0)
        if not isinstance(self.detector, ContactDetector):
            raise EstimatorError("detector must be a ContactDetector")
        self.reset()

    def reset(self) -> None:
        """Back to free space."""
        self.contact, self.count = False, 0
        self.x_ref, self.x_prev, self.f_prev = 0.0, 0.0, 0.0
        self.theta = np.zeros(2)
        self.P = np.zeros((2, 2))
        self.res_count = 0

    def update(self, x: float, xdot: float, f: float) -> StiffnessEstimate:
        """Process one controller sample ``(x, xdot, F)``; the estimate after it.

        Parameters
        ----------
        x : float
            Measured position (m).
        xdot : float
            Measured velocity (m/s).
        f : float
            Measured contact force (N).
        """
        d = self.detector
        self.contact, self.count, changed = d.step(self.contact, self.count, abs(f))
        prev_ok = abs(self.f_prev) >= d.f_off
        if changed and self.contact:
            self.x_ref = self.x_prev if prev_ok else x
            self.theta = np.array([self.k_prior, self.f_prev if prev_ok else f])
            self.P = np.diag([self.k_std ** 2, self.f_std ** 2])
            self.res_count = 0
        self.x_prev, self.f_prev = x, f
        if not self.contact:
            return StiffnessEstimate(0.0, float("nan"), False)
        k, fr = self.theta
        dc = fr / k if k > K_MIN else 0.0  # x_c - x_r
        J = np.array([[1.0, 0.0], [dc, k]])
        self.P = self.P + J @ np.diag([self.q_k, self.q_c]) @ J.T  # random walk (prediction)
        if abs(f) >= d.f_off:
            H = np.array([-(x - self.x_ref), 1.0])
            big = abs(f - H @ self.theta) > self.r_max
            self.res_count = self.res_count + 1 if big else 0
            if self.res_count >= self.n_res:  # a change: covariance reset (theta kept)
                self.P = np.diag([self.k_std ** 2, self.f_std ** 2])
                self.res_count = 0
            R = self.sigma_f ** 2 + (k * self.sigma_x) ** 2
            PH = self.P @ H
            G = PH / (H @ PH + R)
            self.theta = self.theta + G * (f - H @ self.theta)
            IGH = np.eye(2) - np.outer(G, H)
            self.P = IGH @ self.P @ IGH.T + R * np.outer(G, G)  # Joseph form
            self.P = 0.5 * (self.P + self.P.T)
        k = max(float(self.theta[0]), 0.0)
        x_c = self.x_ref + float(self.theta[1]) / k if k > K_MIN else self.x_ref
        return StiffnessEstimate(k, x_c, True)

    def run(self, x, xdot, f) -> EstimateTrace:
        """Estimates over a recorded signal, from free space (the state is reset first).

        Parameters
        ----------
        x, xdot, f : array_like
            The recorded position (m), velocity (m/s) and force (N), one entry per sample.
        """
        x = _signal("x", x)
        xdot, f = _signal("xdot", xdot, x.size), _signal("f", f, x.size)
        self.reset()
        out = [self.update(a, b, c) for a, b, c in zip(x, xdot, f, strict=True)]
        return EstimateTrace(np.array([o.k_e for o in out]), np.array([o.x_c for o in out]),
                             np.array([float(o.contact) for o in out]))


def sensor_samples(x, xdot, f, *, delay_x: int = 0, delay_f: int = 0, noise_x: float = 0.0,
                   noise_v: float = 0.0, noise_f: float = 0.0,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What a controller measures of a true signal: delayed by whole samples, seeded noise.

    Sample ``k`` of the output is the true value at ``k - delay`` (the first value held
    before the start) plus white noise from ``numpy.random.default_rng(seed)`` (position,
    velocity, force, in that order).  Position and velocity share ``delay_x``; a force delay
    ``delay_f`` different from it makes the two inconsistent (a bias, unlike an equal delay
    which only shifts the data).

    Parameters
    ----------
    x, xdot, f : array_like
        The true position, velocity and force per sample.
    delay_x, delay_f : int
        Delays (samples) of position/velocity and of force.
    noise_x, noise_v, noise_f : float
        Standard deviations of the white noise (m, m/s, N).
    seed : int
        Seed of the noise.

    Raises
    ------
    EstimatorError
        Negative delay or noise, or signals of different lengths.
    """
    x = _signal("x", x)
    xdot, f = _signal("xdot", xdot, x.size), _signal("f", f, x.size)
    for name, v in (("delay_x", delay_x), ("delay_f", delay_f)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
            raise EstimatorError(f"{name} must be a whole number of samples >= 0, got {v!r}")
    sig = [_finite(name, v, lo=0.0) for name, v in
           (("noise_x", noise_x), ("noise_v", noise_v), ("noise_f", noise_f))]

    def late(a: np.ndarray, d: int) -> np.ndarray:
        return a.copy() if d == 0 else np.concatenate([np.full(d, a[0]), a[:-d]])[:a.size]

    rng = np.random.default_rng(seed)
    e = rng.standard_normal((3, x.size))
    return (late(x, int(delay_x)) + sig[0] * e[0], late(xdot, int(delay_x)) + sig[1] * e[1],
            late(f, int(delay_f)) + sig[2] * e[2])


def recorded_signal(samples: int = 400, *, k_e: float = 2000.0, x_c: float = 0.5,
                dt: float = 1e-3, noise_f: float = 0.2, seed: int = 0) -> np.ndarray:
    """A deterministic ``(samples, 3)`` signal ``[x, xdot, F]``: approach, contact, release.

    Plant-free: ``x`` rises through the contact point ``x_c`` into the spring (2.35) about
    ``x_c``, settles, and withdraws; ``F = -k_e max(x - x_c, 0)`` plus seeded white noise.

    Parameters
    ----------
    samples : int
        Length of the signal.
    k_e : float
        Contact stiffness (N/m).
    x_c : float
        Contact point (m).
    dt : float
        Sample time (s).
    noise_f : float
        Standard deviation of the force noise (N).
    seed : int
        Seed of the noise.
    """
    n = int(samples)
    t = np.arange(n) * dt
    T = t[-1] if n > 1 else 1.0
    depth = 0.02
    x = x_c - 0.01 + (0.01 + depth) * np.sin(np.pi * t / T) ** 2
    xdot = np.gradient(x, dt) if n > 1 else np.zeros(n)
    f = -k_e * np.maximum(x - x_c, 0.0)
    f = f + noise_f * np.random.default_rng(seed).standard_normal(n)
    return np.column_stack([x, xdot, f])
