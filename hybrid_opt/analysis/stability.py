"""Stability of the hybrid loop: spectral radius (Theorem 2), maps and boundaries in k_e.

The loop is stable iff ``rho(A_dis) < 1`` with the one-period map (2.28).  For the convex
model ``rigid-1dof-convex`` (3.23), one LTI system ``A``, the functions here return the
spectral radius of its one-period flow, ``rho(expm(A delta)) = exp(delta max Re eig A)``:
it is below one iff ``A`` is Hurwitz, so the same "stable iff rho < 1" reading holds for
every model (:func:`max_real_part` gives ``max Re eig A`` itself).

Models are 1-DOF ids (or a :class:`symbolic.model.DerivedModel`); the N-DOF models are
supported with ``k_e`` a scalar multiple of the identity, or of a given PSD matrix
``ke_shape=E`` (``k_e = s E``), through the matrix route (:mod:`hybrid_opt.models.ndof.route`,
batched numpy/scipy in :mod:`hybrid_opt.continuous.ndof_rho`; pass ``dof=N``, 1..12).
Measured-force models
without a stiffness (``lwr-joint``) take ``k_e=None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.optimize

from hybrid_opt.analysis.results import BoundaryResult, PointDetail, StabilityMap, echo_params
from hybrid_opt.continuous import kernels as ev
from hybrid_opt.continuous import ndof_rho as matrix_rho
from hybrid_opt.continuous.period_map import DES, discrete_equivalent, hurwitz_rho, period_function
from hybrid_opt.digital import lifted
from hybrid_opt.models.inputs import StabilityInputError, validate_inputs
from hybrid_opt.models.loop import Loop, loop
from hybrid_opt.runtime.codegen import compile_mode
from hybrid_opt.runtime.progress import track
from symbolic.errors import HybridOptError

__all__ = [
    "spectral_radius",
    "stable_intervals",
    "stability_map",
    "max_real_part",
    "boundary",
    "analyse_point",
    "Boundary",
    "PointAnalysis",
    "StabilityMap",
    "BoundaryResult",
    "SCAN_POINTS_PER_DECADE",
    "BYTES_PER_POINT",
]

#: default density of the k_e scan of :func:`boundary`
SCAN_POINTS_PER_DECADE = 2000
#: bytes per grid point of a continuous map held at once (parameters, A_dis of up to 4 x 4,
#: eigenvalues, JSON)
BYTES_PER_POINT = 600
#: most k_e points one boundary scan evaluates (100 decades at the default density)
MAX_SCAN_POINTS = 200_000


def _compile_wanted() -> bool:
    return compile_mode() != "never"


def _context(model, preset: str | None, params: dict) -> Loop:
    return loop(model, preset, **dict(params))


def _check(ctx: Loop, delta, n, k_e) -> None:
    ctx.check(delta, n, k_e)


def _pmat(ctx: Loop, n: np.ndarray, k_e: np.ndarray | None) -> np.ndarray:
    """Parameter columns (np x M) for points (n_m, k_e_m)."""
    return ctx.columns(n, k_e)


def _rho_points(ctx: Loop, delta: float, n: np.ndarray, k_e: np.ndarray | None) -> np.ndarray:
    """Spectral radius at points (n_m, k_e_m), chunked through the mapped kernel."""
    n = np.asarray(n, dtype=float).ravel()
    ke = None if k_e is None else np.broadcast_to(np.asarray(k_e, dtype=float), n.shape).ravel()
    if ctx.family is not None:
        return matrix_rho.rho_points(ctx.family, delta, n, ke)
    P = _pmat(ctx, n, ke)
    M = n.size
    out = np.empty(M)
    if ctx.convex:
        buf = ev.lti_kernel(ctx.mf)
        k = int(math.isqrt(buf.fun.nnz_out(0) // ev.CHUNK))
    else:
        buf, per = ev.point_kernel(ctx.mf, _compile_wanted())
        k = int(math.isqrt(per))
    C = ev.CHUNK
    for s in range(0, M, C):
        e = min(s + C, M)
        m = e - s
        pa = buf.args[0].reshape(P.shape[0], C, order="F")
        pa[:, :m] = P[:, s:e]
        pa[:, m:] = P[:, s:s + 1]
        if not ctx.convex:
            buf.args[1][:] = delta
            buf.args[2][:m] = n[s:e]
            buf.args[2][m:] = n[s]
        res = buf()[0]
        if ctx.convex:
            vecs = res.reshape(k * k, C, order="F")[:, :m]
            mats = vecs.T.reshape(-1, k, k).transpose(0, 2, 1)
            x = np.linalg.eigvals(mats).real.max(axis=1)
            out[s:e] = np.exp(np.minimum(delta * x, 700.0))
        elif k == 1:
            out[s:e] = res[:m]
        else:
            out[s:e] = ev.rho_from_vec(res.reshape(k * k, C, order="F")[:, :m], k)
    return out


def _rho_grid(ctx: Loop, delta: float, n: np.ndarray, ke: np.ndarray) -> np.ndarray:
    """(len n, len k_e) map; the uniform-n fast path of :mod:`hybrid_opt.continuous.kernels`."""
    if ctx.family is not None:
        return matrix_rho.rho_grid(ctx.family, delta, n, ke)
    uni = None if ctx.convex else matrix_rho.uniform_step(n)
    if uni is None or n.size > 1000:
        nn, kk = np.meshgrid(n, ke, indexing="ij")
        return _rho_points(ctx, delta, nn.ravel(), kk.ravel()).reshape(n.size, ke.size)
    buf, rows = ev.grid_kernel(ctx.mf, n.size, _compile_wanted())
    k = int(math.isqrt(rows))
    K, G = ke.size, ev.GRID_KCHUNK
    out = np.empty((n.size, K))
    P = _pmat(ctx, np.zeros(K), ke)
    pa = buf.args[0].reshape(P.shape[0], G, order="F")
    buf.args[1][:] = delta
    buf.args[2][:] = uni[0]
    buf.args[3][:] = uni[1]
    for s in range(0, K, G):
        e = min(s + G, K)
        m = e - s
        pa[:, :m] = P[:, s:e]
        pa[:, m:] = P[:, s:s + 1]
        res = buf()[0].reshape(rows, n.size, G, order="F")[:, :, :m]
        if k == 1:
            out[:, s:e] = res[0]
        else:
            vecs = res.reshape(rows, -1, order="F")
            out[:, s:e] = ev.rho_from_vec(vecs, k).reshape(n.size, m, order="F")
    return out


def spectral_radius(model, *, delta: float, n: float, k_e: float | None = None,
                    preset: str | None = None, sample_time: float | None = None,
                    delay: float | None = None, **params) -> float:
    """Spectral radius of the one-period map ``A_dis`` (2.28); stable iff < 1 (Theorem 2).

    Parameters
    ----------
    model : str or DerivedModel
        Model id.
    delta : float
        Period in s (> 0).
    n : float
        Admittance fraction in [0, 1] (2.13).
    k_e : float, optional
        Environment stiffness (>= 0, N/m); required where the model has one.
    preset : str, optional
        Parameter preset (``"2.33"``, ...).
    sample_time, delay : float, optional
        The digital loop: controller period ``T_s`` (s) and sensor delay (s, whole
        samples); then the result is ``rho(Phi)`` of the lifted map
        (:func:`hybrid_opt.digital.lifted.lifted_map`, nearest whole-sample n). Default: the
        continuous analysis.
    **params
        Parameter overrides (``K_p=1e4``, ...); ``dof=N`` for the N-DOF models.

    Returns
    -------
    float
        ``rho(A_dis)``; for the convex model (3.23) ``rho(expm(A delta))``.

    Examples
    --------
    The rigid mass at preset (2.33), 20 % admittance, a soft spring (Theorem 2: stable):

    >>> rho = spectral_radius("rigid-1dof", delta=0.05, n=0.2, k_e=100, preset="2.33")
    >>> round(rho, 6)
    0.705116
    """
    if sample_time is not None or delay is not None:
        return lifted.sampled_spectral_radius(model, delta=delta, n=n, k_e=k_e,
                                              sample_time=sample_time, delay=delay,
                                              preset=preset, **params)
    ctx = _context(model, preset, params)
    _check(ctx, delta, n, k_e)
    return float(_rho_points(ctx, float(delta), np.array([float(n)]),
                             None if k_e is None else np.array([float(k_e)]))[0])


def stability_map(model, *, delta: float, n, k_e, preset: str | None = None,
                  sample_time: float | None = None, delay: float | None = None,
                  **params) -> StabilityMap:
    """Spectral radius on the grid ``n x k_e`` (2.28, Theorem 2), continuous or digital.

    Parameters
    ----------
    model, delta, preset, **params
        As for :func:`spectral_radius`.
    n : array_like
        Admittance fractions in [0, 1].  An increasing uniform grid (``linspace``) uses the
        repeated-product fast path.
    k_e : array_like or None
        Stiffnesses (>= 0); None for a model without one (``lwr-joint``).
    sample_time, delay : float, optional
        The digital loop (:func:`spectral_radius`): ``rho(Phi)`` at the nearest
        whole-sample n of each row (:func:`hybrid_opt.digital.lifted.schedule` gives it).

    Returns
    -------
    StabilityMap
        The map (:class:`hybrid_opt.analysis.results.StabilityMap`): it acts as the array of
        shape ``(len(n), len(k_e))`` of ``rho(A_dis)`` (for the convex model
        ``rho(expm(A delta)) = exp(delta max Re eig A)``, below one iff (3.23) is Hurwitz;
        ``inf`` where the map overflows) and gives its rows, JSON (``to_dict``), CSV and
        text; one continuous point carries its eigenvalues and DES (2.31).

    Raises
    ------
    StabilityInputError
        An input outside its range, a missing or superfluous ``k_e``, or a grid too large
        for memory.

    Examples
    --------
    >>> rho = stability_map("rigid-1dof", delta=0.05, n=[0.2, 0.5], k_e=[100, 177828],
    ...                     preset="2.33")
    >>> rho.round(4)
    array([[0.7051, 1.454 ],
           [0.7059, 5.0624]])
    """
    params = dict(params)
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    kes = None if k_e is None else np.atleast_1d(np.asarray(k_e, dtype=float)).ravel()
    sampled = sample_time is not None or delay is not None
    if sampled:  # the digital loop, resolved once (the arms take their own keywords)
        lifted.check_sampled(sample_time, delay)
        ctx = lifted.sampled_loop(model, preset, k_h=params.pop("k_h", None),
                                  k_pa=params.pop("k_pa", 0.0), **params)
    else:
        ctx = _context(model, preset, params)
    model_id = ctx.model if sampled else ctx.model_id
    if kes is None and ctx.ke_index is not None:
        raise StabilityInputError(f"k_e is required for {model_id} (environment "
                                  "stiffness in N/m)")
    if kes is not None and ctx.ke_index is None:
        raise StabilityInputError(f"{model_id} has no environment stiffness; omit k_e")
    head = {"model": model_id, "params": echo_params(ctx.values), "delta": float(delta),
            "k_e": kes}
    if sampled:
        R, n_used, sch = lifted.loop_grid(ctx, delta=delta, n=ns, k_e=kes,
                                          sample_time=sample_time, delay=delay)
        return StabilityMap(**head, n=n_used, rho=R, sample_time=float(sample_time),
                            delay=sch.delay * sch.sample_time, n_requested=ns)
    _check(ctx, delta, ns, kes)
    _check_memory(ns.size * (1 if kes is None else kes.size))
    if ns.size == 1 and (kes is None or kes.size == 1):
        pa = analyse_point(ctx, delta=delta, n=float(ns[0]),
                           k_e=None if kes is None else float(kes[0]))
        return StabilityMap(**head, n=ns, rho=np.array([[pa.spectral_radius]]),
                            detail=PointDetail(pa.A_dis, pa.des, pa.max_real_part))
    if kes is None:
        R = _rho_points(ctx, float(delta), ns, None).reshape(-1, 1)
    else:
        R = _rho_grid(ctx, float(delta), ns, kes)
    return StabilityMap(**head, n=ns, rho=R)


def _check_memory(points: int) -> None:
    """Refuse a continuous map too large for memory (:data:`BYTES_PER_POINT` a point)."""
    need = points * BYTES_PER_POINT
    limit = lifted.memory_limit()
    if need > limit:
        raise StabilityInputError(f"grid of {points} points would need about "
                                  f"{need / 2**30:.1f} GiB; the limit is "
                                  f"{limit / 2**30:.1f} GiB")


def max_real_part(model, *, n, k_e, preset: str | None = None, **params) -> np.ndarray:
    """``max Re eig(A)`` of the convex model (3.23) on the grid ``n x k_e`` (Hurwitz test).

    Parameters
    ----------
    model : str or model object
        A convex model (``rigid-1dof-convex``).
    n, k_e : array_like
        The grid (k_e in N/m).
    preset : str, optional
        Parameter preset.
    **params
        Parameter overrides.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(n), len(k_e))``; stable where negative.
    """
    ctx = _context(model, preset, params)
    if not ctx.convex:
        raise HybridOptError(f"max_real_part is for the convex model, not {ctx.model_id}")
    rho = stability_map(model, delta=1.0, n=n, k_e=k_e, preset=preset, **params)
    with np.errstate(divide="ignore"):
        return np.log(rho)


@dataclass
class PointAnalysis:
    """One operating point: ``A_dis``, ``B_dis`` (2.28, 3.47), rho and the DES (2.31)."""

    n: float
    k_e: float | None
    delta: float
    A_dis: np.ndarray
    B_dis: np.ndarray | None
    spectral_radius: float
    stable: bool
    des: DES | None
    max_real_part: float | None = None

    def to_statespace(self):
        """``A_dis``, ``B_dis`` as a discrete ``control.StateSpace``, ``dt = delta``
        (:func:`hybrid_opt.models.interop.to_statespace`; needs python-control)."""
        from hybrid_opt.models.interop import to_statespace

        return to_statespace(self)


def analyse_point(model, *, delta: float, n: float, k_e: float | None = None,
                  preset: str | None = None, **params) -> PointAnalysis:
    """Everything about one point: ``A_dis``, ``B_dis``, rho, Theorem 2 verdict and the DES.

    For the convex model ``A_dis`` is ``expm(A delta)`` and the verdict is the Hurwitz test
    of (3.23); ``des`` is then None.  A map that overflows (``inf`` entries: a huge
    ``k_e`` or ``delta``) has ``rho = inf``, unstable, and no DES.  ``model`` may be a
    resolved :class:`hybrid_opt.models.loop.Loop`.

    of (3.23); ``des`` is then None.

    Parameters
    ----------
    model : str or model object
        Model id or object, as for :func:`spectral_radius`.
    delta, n : float
        Period (s) and admittance fraction.
    k_e : float, optional
        Environment stiffness (N/m); None for a model whose stiffness is fixed by its
        parameters (the N-DOF ``K_e``).
    preset : str, optional
        Parameter preset.
    **params
        Parameter overrides.
    """
    ctx = model if isinstance(model, Loop) else _context(model, preset, params)
    _check(ctx, delta, n, k_e)
    P = _pmat(ctx, np.array([float(n)]), None if k_e is None else np.array([float(k_e)]))
    with np.errstate(all="ignore"):
        if ctx.convex:
            A = ctx.mf.matrices(P[:, 0])["A"]
            from hybrid_opt.numerics.expm import expm

            if not np.all(np.isfinite(A)):
                return PointAnalysis(float(n), k_e, float(delta), A, None, math.inf, False,
                                     None, math.inf)
            x, rho = hurwitz_rho(A, float(delta))
            return PointAnalysis(float(n), k_e, float(delta), expm(A * float(delta)), None,
                                 rho, x < 0, None, x)
        if ctx.family is not None:
            A_dis, B = matrix_rho.a_dis(ctx.family, float(delta), float(n), float(k_e))
        else:
            per = period_function(ctx.mf)
            A_dis, B_dis = per(ca.DM(P[:, 0]), float(delta), float(n))
            A_dis = np.array(A_dis, dtype=float)
            B = np.array(B_dis, dtype=float) if ctx.mf.has("B_ai") else None
    if not np.all(np.isfinite(A_dis)):
        return PointAnalysis(float(n), k_e, float(delta), A_dis, B, math.inf, False, None)
    des = discrete_equivalent(A_dis, float(delta))
    rho = float(np.abs(des.eig_A_dis).max())
    return PointAnalysis(float(n), k_e, float(delta), A_dis, B, rho, rho < 1, des)


@dataclass
class Boundary:
    """Stability boundary in k_e at one n.

    Attributes
    ----------
    n : float
    crossings : list of float
        Every k_e in ``ke_range`` where ``rho = 1`` (sign change of ``rho - 1``), ascending.
    critical_ke : float or None
        First crossing from stable to unstable going up from ``lo``; None if none.
    stable_intervals : list of [lo, hi]
        Sub-intervals of ``ke_range`` where ``rho < 1``.
    """

    n: float
    crossings: list[float] = field(default_factory=list)
    critical_ke: float | None = None
    stable_intervals: list[list[float]] = field(default_factory=list)


def _scan_grid(lo: float, hi: float, per_decade: int) -> np.ndarray:
    if lo <= 0:
        lo_eff = max(hi * 1e-12, 1e-12) if hi > 0 else 0.0
        if hi <= 0:
            return np.array([0.0])
        decades = math.log10(hi / lo_eff)
        pts = max(int(math.ceil(per_decade * max(decades, 1.0))), 16)
        return np.concatenate([[0.0], np.geomspace(lo_eff, hi, pts)])
    decades = math.log10(hi / lo)
    pts = max(int(math.ceil(per_decade * max(decades, 1.0))), 16)
    return np.geomspace(lo, hi, pts)


def boundary(model, *, delta: float, n, ke_range: tuple[float, float] = (1.0, 1e7),
             preset: str | None = None, points_per_decade: int = SCAN_POINTS_PER_DECADE,
             band: float = 0.05, rtol: float = 1e-12, progress: bool | None = None,
             sample_time: float | None = None, delay: float | None = None,
             **params) -> BoundaryResult:
    """Every crossing of ``rho(A_dis) = 1`` in ``k_e in [lo, hi]``, per n, continuous or
    digital.

    The stable set in k_e is not an interval (docs/architecture.rst, Numerics): above the first
    critical stiffness there are re-stabilisation windows.  The search is

    1. a log-spaced scan with ``points_per_decade`` points per decade of ``[lo, hi]``
       (default 2000, i.e. neighbouring samples 0.12 % apart; at least 16 points; with
       ``lo = 0`` the scan is ``0`` plus ``[hi 1e-12, hi]``),
    2. adaptive refinement at every interior local extremum of the sampled rho (the slope
       changes sign) lying within ``band`` of 1 on the side that has no crossing: the
       extremum is located on its bracketing samples by bounded Brent minimisation of
       ``+-rho``; if it passes 1 there, a window narrower than the scan spacing exists and
       both of its edges are bracketed,
    3. each bracketed sign change of ``rho - 1`` solved by ``brentq`` to
       ``rtol`` (default 1e-12) relative in k_e.

    A window is missed only if it is narrower than the spacing and its extremum lies
    more than ``band`` beyond the neighbouring samples, which requires ``|d rho / d ln k_e|
    > band / 0.0012 ~ 40`` on both sides of it.

    Parameters
    ----------
    model, delta, preset, **params
        As for :func:`spectral_radius`.
    n : float or array_like
        Admittance fractions.
    ke_range : (float, float)
        ``(lo, hi)`` with ``0 <= lo < hi``.
    points_per_decade : int
        Density of the scan (step 1), at least 16 points in all.
    band : float
        How close to 1 an interior extremum of the sampled rho must come to be refined
        (step 2).
    rtol : float
        Relative tolerance of each crossing in ``k_e`` (step 3).
    progress : bool, optional
        A progress bar over ``n`` on stderr (:class:`hybrid_opt.runtime.progress.Progress`);
        default:
        only when stderr is a terminal.
    sample_time, delay : float, optional
        The digital loop (:func:`spectral_radius`): crossings of ``rho(Phi) = 1``;
        ``Boundary.n`` is then the whole-sample n used.

    Returns
    -------
    BoundaryResult
        A list of :class:`Boundary`, one per n in the order given, that also gives its
        rows, JSON (``to_dict``) and text (:class:`hybrid_opt.analysis.results.BoundaryResult`).
    """
    sampled = sample_time is not None or delay is not None
    lp = ctx = None
    if sampled:  # the digital loop, resolved once (the arms take their own keywords)
        lifted.check_sampled(sample_time, delay)
        lp = lifted.sampled_loop(model, preset, k_h=params.pop("k_h", None),
                                 k_pa=params.pop("k_pa", 0.0), **params)
    else:
        ctx = _context(model, preset, params)
    model_id, values = (lp.model, lp.values) if sampled else (ctx.model_id, ctx.values)
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    lo, hi = (float(v) for v in ke_range)
    if (lp or ctx).ke_index is None:
        raise StabilityInputError(f"{model_id} has no environment stiffness k_e")
    validate_inputs(delta=delta, n=ns, k_e=np.array([lo, hi]))
    if not hi > lo:
        raise StabilityInputError(f"ke_range must have lo < hi, got {lo:g}:{hi:g}")
    if points_per_decade < 10:
        raise StabilityInputError("points_per_decade must be >= 10")
    grid = _scan_grid(lo, hi, int(points_per_decade))
    if grid.size > MAX_SCAN_POINTS:
        raise StabilityInputError(
            f"ke_range {lo:g}:{hi:g} needs {grid.size} scan points ({points_per_decade} per "
            f"decade); at most {MAX_SCAN_POINTS}: narrow the range")
    out = []
    used_delay = None
    for nv in track(ns, "boundary", enabled=progress):
        rho = None
        if sampled:
            sch = lifted.schedule(delta, float(nv), sample_time,
                                  0.0 if delay is None else delay)
            nv = sch.n
            if used_delay is None:
                used_delay = sch.delay * sch.sample_time

            def rho(nn, kk, sch=sch):
                return lifted.sampled_rho_grid(lp, float(delta), nn[:1], kk, sch.sample_time,
                                               sch.delay)[0][0]
        out.append(_boundary_one(ctx, float(delta), float(nv), grid, band, rtol, rho))
    return BoundaryResult(out, model=model_id, params=echo_params(values),
                          delta=float(delta), ke_range=(lo, hi),
                          sample_time=float(sample_time) if sampled else None,
                          delay=used_delay)


def _finite(rho: np.ndarray) -> np.ndarray:
    """rho with an overflowing (inf or nan) map read as very unstable (the root finders
    need finite values)."""
    return np.where(np.isfinite(rho), np.minimum(rho, 1e300), 1e300)


def _boundary_one(ctx: Loop | None, delta: float, n: float, grid: np.ndarray, band: float,
                  rtol: float, rho_points=None) -> Boundary:
    """One n of :func:`boundary`; ``rho_points(n_array, k_e_array)`` replaces the
    continuous kernel (the digital loop)."""
    if rho_points is None:
        def rho_points(nn, kk):
            return _rho_points(ctx, delta, nn, kk)
    nn = np.full(grid.size, n)
    with np.errstate(all="ignore"):
        rho = _finite(rho_points(nn, grid))

    def f(k: float) -> float:
        with np.errstate(all="ignore"):
            return float(_finite(rho_points(np.array([n]), np.array([k])))[0]) - 1.0

    g = rho - 1.0
    brackets: list[tuple[float, float]] = []
    for j in range(grid.size - 1):
        if (g[j] < 0) != (g[j + 1] < 0):
            brackets.append((grid[j], grid[j + 1]))
    # refinement at interior extrema close to 1 (hidden windows)
    for j in range(1, grid.size - 1):
        d0, d1 = g[j] - g[j - 1], g[j + 1] - g[j]
        if d0 * d1 >= 0:
            continue
        a, b = grid[j - 1], grid[j + 1]
        is_min = d0 < 0
        if is_min and 0 <= g[j] < band and g[j - 1] >= 0 and g[j + 1] >= 0:
            sgn = 1.0
        elif not is_min and -band < g[j] < 0 and g[j - 1] < 0 and g[j + 1] < 0:
            sgn = -1.0
        else:
            continue
        res = scipy.optimize.minimize_scalar(lambda x, s=sgn: s * f(x), bounds=(a, b),
                                             method="bounded",
                                             options={"xatol": 1e-14 * b})
        x = float(res.x)
        fx = f(x)
        if (fx < 0) != (g[j] < 0):
            brackets += [(a, x), (x, b)]
    roots = []
    for a, b in sorted(brackets):
        fa, fb = f(a), f(b)
        if fa == 0:
            roots.append(a)
            continue
        if (fa < 0) == (fb < 0):
            continue
        r = scipy.optimize.brentq(f, a, b, xtol=max(a, 1e-300) * 1e-14, rtol=rtol,
                                  maxiter=500)
        roots.append(float(r))
    roots = sorted(set(roots))
    intervals, critical = stable_intervals(roots, float(grid[0]), float(grid[-1]),
                                           bool(g[0] < 0))
    return Boundary(n, roots, critical, intervals)


def stable_intervals(roots, lo: float, hi: float,
                     stable_lo: bool) -> tuple[list[list[float]], float | None]:
    """The stable intervals of ``[lo, hi]`` cut at the sorted ``rho = 1`` crossings
    ``roots`` (stable at ``lo`` iff ``stable_lo``) and the first stable-to-unstable
    crossing (None if there is none).

    Parameters
    ----------
    roots : sequence of float
        The crossings, sorted.
    lo, hi : float
        The range they cut.
    stable_lo : bool
        Whether ``lo`` itself is stable.
    """
    intervals: list[list[float]] = []
    state, start, critical = stable_lo, lo, None
    for r in roots:
        if state:
            intervals.append([start, r])
            if critical is None:
                critical = r
        else:
            start = r
        state = not state
    if state:
        intervals.append([start, hi])
    return intervals, critical
