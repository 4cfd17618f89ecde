"""The constant measured-force gain ``K_pa`` of (6.20) by an NLP over soft and hard contact.

The chapter-6 reset is ``qdot_d = u_h + u_p`` (6.15) with ``u_h = K_h X_i(t_k)`` (the
Moore-Penrose gain, as in :mod:`hybrid_opt.design.lwr_experiment`) and ``u_p = K_pa
tau_ext(t_k + (1 - n) delta)`` (6.20).  The thesis picks ``K_pa`` by hand from the sweeps
of Figs 6.5, 6.7 (passive desired) and 6.12, 6.14 (combined desired), all at ``n = 1``,
``delta = 25 ms``: ``K_pa in {0.005, 0, -0.001, ..., -0.005}`` (:data:`THESIS_KPA`).

Objective (stated, the same for every ``K_pa``)
    The experiment of :mod:`hybrid_opt.design.lwr_experiment`: ``lwr-joint`` at preset
    ``6.5`` at rest on a unilateral surface at ``q = 0`` (no force), setpoint ``q_0 = 10
    deg``, one run of ``T = 3 s`` (sampled controller, ``dt = 0.5 ms``) for each of a soft
    and a hard contact (default ``k_e`` = 500 and 5e4 Nm/rad), ``K_h`` the Moore-Penrose
    gain of the figures.  Per environment ``r_env = RMS_t(q - q_ideal) / S_env`` with
    ``q_ideal`` the desired impedance (5.4), (6.12) in the same environment and ``S_env =
    q_0 K_theta / (K_theta + k_e)`` its static penetration (so soft and hard count alike);
    ``J(K_pa) = sqrt(mean_env r_env^2)`` (dimensionless, a diverged run is ``inf``).  The
    RMS in degrees of each environment is reported as well.

Why a bounded scalar search on the simulation (and not IPOPT on a linear model)
    The linear flexible joint at the LWR parameters with a *bilateral* contact is unstable
    in hard contact for every thesis ``K_pa`` (``rho`` of the one-period map 1.04 at
    ``K_pa = 0``, 1.33 at -0.005: :func:`linear_rho`): the nonlinear run stays bounded
    only because the link leaves the unilateral surface, the "high-frequency vibration" of
    Figs 6.7 and 6.14.  A linear surrogate would so optimise the wrong thing, and the
    simulated ``J`` is not smooth in ``K_pa`` (the bouncing is chaotic), which rules out a
    gradient NLP.  A run costs ~5 ms, so ``J`` is minimised on the simulation itself: a
    brute-force scan of the bounds (``scan_points``) brackets the minimum, bounded Brent
    (:func:`scipy.optimize.minimize_scalar`) refines it inside the bracket, a solve that
    reports failure is refused (:class:`KpaSolveError`), and a refinement that ends above
    the scan's best point is replaced by that point (reported in ``solver``).  The
    kernel-based constant-force gain (:func:`hybrid_opt.design.measured_reset.constant_kpa`,
    the limit (6.19)-(6.20) of (5.151)-(5.154) on ``flexible-1dof-measured``) and the thesis
    values are evaluated on the same ``J``.

``u_h = K_h X_i(t_k)`` in the design; the simulator's ``k_h`` acts on ``X_i`` at the switch,
so the runs get the thesis's switch form (3.94), (6.16) ``K_switch = K_h expm(-A_i (1 - n)
delta)`` (``A_i`` of the linear design model; ``K_switch = K_h`` at the thesis's ``n = 1``,
the default), and :func:`linear_rho` models that same reset.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize

import hybrid_opt.simulate as sim
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.lwr_experiment import DT, STEP
from hybrid_opt.design.measured_reset import (
    ResetKernels,
    constant_kpa,
    homogeneous_gain,
    reset_kernels,
)
from hybrid_opt.design.moore_penrose import to_switch_gain

__all__ = ["THESIS_KPA", "KpaSolveError", "KpaDesign", "KpaObjective", "optimal_kpa",
           "linear_rho", "linear_matrices", "switch_kh", "to_json", "refine_scan",
           "LINEAR_MODEL", "DEFAULT_BOUNDS", "DEFAULT_ENVIRONMENTS"]

#: hand-picked values of the K_pa sweeps, Figs 6.5, 6.7, 6.12, 6.14 (n = 1, delta = 25 ms)
THESIS_KPA = (0.005, 0.0, -0.001, -0.002, -0.003, -0.004, -0.005)
THESIS_FIGURES = {"passive": ("6.5", "6.7"), "combined": ("6.12", "6.14"), "rigid": ()}
LINEAR_MODEL = "flexible-1dof-measured"
SIM_MODEL = "lwr-joint"
DEFAULT_BOUNDS = (-0.02, 0.02)
DEFAULT_ENVIRONMENTS = {"soft": 500.0, "hard": 5.0e4}
SCAN_POINTS = 41


class KpaSolveError(DesignError):
    """The K_pa search did not solve (solver failure, or every run in the range diverges)."""


@dataclass
class KpaDesign:
    """Result of :func:`optimal_kpa`.

    ``objective`` values are the dimensionless ``J`` of the module docstring; ``rms_deg``
    the per-environment RMS of ``q - q_ideal`` in degrees; ``rho_linear`` the spectral
    radius of the bilateral linear one-period map per environment (:func:`linear_rho`).
    """

    desired: str
    gamma: float | None
    n: float
    delta: float
    duration: float
    preset: str
    environments: dict
    bounds: tuple[float, float]
    K_h: list
    k_pa: float
    objective: float
    rms_deg: dict
    rho_linear: dict
    k_pa_model: float
    model: dict
    thesis: list
    solver: dict
    scan: dict
    params: dict = field(default_factory=dict)
    #: ``K_h expm(-A_i (1 - n) delta)`` (3.94): the gain on the state at the switch that the
    #: simulated runs use (``K_h`` at ``n = 1``); ``K_h`` is the design's, on ``X_i(t_k)``
    K_switch: list = field(default_factory=list)


def linear_matrices(desired: str, gamma: float | None, n: float, delta: float,
                     preset: str, params: dict) -> tuple[ResetKernels, np.ndarray]:
    """The reset kernels of the linear LWR joint at one design point and their
    homogeneous gain, for the linear analysis of a ``K_pa`` design.

    Parameters
    ----------
    desired : {"passive", "rigid", "combined"}
        Desired behaviour of the reset (5.89), (5.102), (5.111).
    gamma : float or None
        Weight of the passive gain in (5.111); used only with ``desired="combined"``.
    n, delta : float
        Admittance fraction and period (s).
    preset : str
        Parameter preset (6.5).
    params : dict
        Parameter overrides.

    Returns
    -------
    tuple
        ``(kernels, K_h)``: :class:`hybrid_opt.design.measured_reset.ResetKernels` and the
        gain on ``X_i(t_k)`` its homogeneous part gives.
    """
    kern = reset_kernels(LINEAR_MODEL, delta=delta, n=n, desired=desired,
                         gamma=gamma if desired == "combined" else None, preset=preset,
                         **params)
    return kern, homogeneous_gain(kern)


def switch_kh(kern: ResetKernels, K_h: np.ndarray) -> np.ndarray:
    """``K_switch = K_h expm(-A_i T_i)`` (3.94), (6.16): ``K_h`` on the state at the switch,
    the simulator's ``k_h`` (``A_i`` of the linear model, force-free; ``K_h`` at ``n = 1``).

    Parameters
    ----------
    kern : ResetKernels
        The linear model's matrices at the design point (``delta``, ``n``).
    K_h : numpy.ndarray
        Gain on ``X_i(t_k)``.
    """
    return to_switch_gain(K_h, kern.matrices["A_i"], delta=kern.delta, n=kern.n)


def linear_rho(kern: ResetKernels, K_h: np.ndarray, k_e: float, k_pa: float) -> float:
    """``rho`` of the one-period map of the linear model with a bilateral contact ``k_e``
    and the reset the simulator applies, ``u = K_switch X_i(t_k + T_i) + K_pa F(t_k + T_i)``
    with ``K_switch = K_h expm(-A_i T_i)`` (3.94), (6.15), (6.20) (:func:`switch_kh`; at
    ``k_e = 0`` this is ``u = K_h X_i(t_k)`` (3.88), and at ``n = 1`` for every ``k_e``).

    Parameters
    ----------
    kern : ResetKernels
        The linear model's matrices at the design point.
    K_h : numpy.ndarray
        Gain on ``X_i(t_k)`` (applied in its switch form).
    k_e : float
        Bilateral contact stiffness (Nm/rad).
    k_pa : float
        Measured-force reset gain ``K_pa``.
    """
    M = kern.matrices
    nx = M["A_i"].shape[0]
    c_i, c_a = np.eye(1, nx), np.eye(1, M["A_a"].shape[0])
    Ei = scipy.linalg.expm((M["A_i"] - k_e * M["B_i"] @ c_i) * kern.T_i)
    Ea = scipy.linalg.expm((M["A_a"] - k_e * M["B_a"] @ c_a) * kern.n * kern.delta)
    f = -k_e * c_i @ Ei
    reset = M["S_ai"] @ Ei + M["B_ai"] @ switch_kh(kern, K_h) @ Ei + (
        M["B_ai"] * k_pa + M["K_ai"]) @ f
    return float(np.abs(np.linalg.eigvals(M["S_ia"] @ Ea @ reset)).max())


class KpaObjective:
    """``J(K_pa)`` of the module docstring on the nonlinear ``lwr-joint`` simulation.

    The runs are those of :func:`hybrid_opt.design.lwr_experiment.run` (unilateral surface at
    ``q = 0``, step to 10 deg, sampled controller ``dt = 0.5 ms``) with ``K_h`` and
    ``u_p = K_pa tau_ext`` (6.20); the ideal runs are computed once.  ``K_h`` is passed to
    the simulator as is, so it must be the switch-time gain (:func:`switch_kh`; equal to
    the design's ``K_h`` at ``n = 1``).  ``sample_time`` and ``delay`` set the controller's
    sampling and sensor delay (default the design's ``dt``, no delay).
    """

    def __init__(self, *, n: float, delta: float, environments: dict, K_h, duration: float,
                 preset: str, overrides: dict | None = None, sample_time: float = DT,
                 delay: float = 0.0) -> None:
        self.K_h = tuple(float(v) for v in np.ravel(K_h))
        self.environments = dict(environments)
        self.calls = 0
        self._common = {}
        self._ideal = {}
        for name, k_e in self.environments.items():
            c = dict(n=n, delta=delta, k_e=float(k_e), duration=duration, dt=DT,
                     sample_time=sample_time, delay=delay, preset=preset,
                     overrides=overrides or None,
                     x0=STEP, x_init=0.0, on_diverge="truncate", metrics=False,
                     environment="surface", surface=0.0)
            self._common[name] = c
            ideal = self._run("ideal", c)
            self._ideal[name] = ideal.states["q"]

    @staticmethod
    def _run(controller: str, common: dict, **extra: object) -> object:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sim.simulate(SIM_MODEL, controller=controller, **common, **extra)

    def scale(self, params: dict) -> dict:
        """``S_env = q_0 K_theta / (K_theta + k_e)`` (rad): the ideal's static penetration."""
        kt = params["K_theta"]
        return {k: STEP * kt / (kt + float(v)) for k, v in self.environments.items()}

    def __call__(self, k_pa: float, scale: dict) -> tuple[float, dict]:
        """``(J, rms_deg)`` at ``k_pa``; ``J = inf`` if a run diverges."""
        self.calls += 1
        ms = {}
        for name, c in self._common.items():
            r = self._run("hybrid", c, k_h=self.K_h, k_pa=float(k_pa))
            q = r.states["q"]
            if r.diverged_at is not None or not np.all(np.isfinite(q)):
                ms[name] = math.inf
                continue
            d = q - self._ideal[name]
            ms[name] = float(np.trapezoid(d * d, r.t) / (r.t[-1] - r.t[0]))
        rms = {k: math.sqrt(v) if math.isfinite(v) else math.inf for k, v in ms.items()}
        if not all(math.isfinite(v) for v in rms.values()):
            J = math.inf
        else:
            J = math.sqrt(float(np.mean([(rms[k] / scale[k]) ** 2 for k in rms])))
        return J, {k: math.degrees(v) for k, v in rms.items()}


def _bracket(grid: np.ndarray, vals: np.ndarray) -> tuple[int, float, float]:
    finite = np.where(np.isfinite(vals), vals, np.inf)
    i = int(np.argmin(finite))
    return i, float(grid[max(i - 1, 0)]), float(grid[min(i + 1, grid.size - 1)])


def refine_scan(J: Callable[[float], float], grid: np.ndarray, vals: np.ndarray,
                points: int) -> tuple[float, float, dict, dict]:
    """A dense scan of the coarse bracket, then bounded Brent in the dense bracket; the
    best point seen wins (the objective is jagged at small scales: module docstring).

    Parameters
    ----------
    J : callable
        The objective of ``K_pa`` (one simulation batch per call).
    grid, vals : numpy.ndarray
        The coarse scan and its objective values.
    points : int
        Size of the dense scan of the best coarse bracket.
    """
    i, a, b = _bracket(grid, vals)
    dense = np.linspace(a, b, points)
    dvals = np.array([J(float(v)) for v in dense])
    j, a2, b2 = _bracket(dense, dvals)
    res = scipy.optimize.minimize_scalar(lambda v: min(J(float(v)), 1e300), bounds=(a2, b2),
                                         method="bounded", options={"xatol": 1e-8})
    info = {"name": "scan + dense scan + bounded Brent (scipy minimize_scalar)",
            "success": bool(res.success), "status": str(res.message),
            "evaluations": int(res.nfev), "bracket": [a2, b2],
            "scan_best": {"k_pa": float(grid[i]), "objective": float(vals[i])},
            "dense_best": {"k_pa": float(dense[j]), "objective": float(dvals[j])}}
    if not res.success:
        raise KpaSolveError(f"the bounded K_pa search did not converge: {res.message}")
    info["refined"] = bool(float(res.fun) <= float(dvals[j]))
    dense_scan = {"k_pa": dense.tolist(), "objective": dvals.tolist()}
    if info["refined"]:
        return float(res.x), float(res.fun), info, dense_scan
    return float(dense[j]), float(dvals[j]), info, dense_scan


def optimal_kpa(*, desired: str = "passive", gamma: float | None = None, n: float = 1.0,
                delta: float = 0.025, environments: dict | None = None,
                bounds: tuple[float, float] = DEFAULT_BOUNDS, duration: float = 3.0,
                preset: str = "6.5", scan_points: int = SCAN_POINTS,
                **params) -> KpaDesign:
    """``K_pa`` (6.20) minimising the soft/hard tracking objective (module docstring).

    Parameters
    ----------
    desired : {"passive", "combined", "rigid"}
        Desired behaviour of ``K_h`` (5.89), (5.111) and of the kernel gain;
        ``"combined"`` uses ``gamma`` (default ``(1 - n)^2`` (6.21)).
    n, delta : float
        Admittance fraction in ``(0, 1]`` and period (default: the thesis's 1 and 25 ms).
    environments : dict, optional
        Name -> ``k_e`` (Nm/rad); default ``{"soft": 500, "hard": 5e4}`` (lwr_figures).
    bounds : (float, float)
        Search interval of ``K_pa`` (rad/s per Nm).
    duration : float
        Run length (s).
    preset : str
        Parameter preset of the simulated and the linear model (``6.5``).
    scan_points : int
        Points of the brute-force scan that brackets the minimum.
    **params
        Parameter overrides shared by both models.

    Returns
    -------
    KpaDesign

    Raises
    ------
    DesignError
        Invalid input.
    KpaSolveError
        The refinement fails, or every scanned ``K_pa`` diverges.
    """
    environments = dict(DEFAULT_ENVIRONMENTS if environments is None else environments)
    if not environments:
        raise DesignError("at least one environment (k_e) is needed")
    for name, k in environments.items():
        if isinstance(k, bool) or not (isinstance(k, int | float) and math.isfinite(k)
                                       and k >= 0):
            raise DesignError(f"k_e of {name!r} must be a finite number >= 0, got {k!r}")
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise DesignError(f"K_pa bounds must be two numbers, got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise DesignError(f"K_pa bounds must be finite with LO < HI, got {lo:g}:{hi:g}")
    if desired not in ("passive", "combined", "rigid"):
        raise DesignError(f"desired must be passive, combined or rigid, got {desired!r}")
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
        raise DesignError(f"duration must be a finite number > 0, got {duration!r}")
    if not isinstance(scan_points, int) or scan_points < 3:
        raise DesignError("scan_points must be an integer >= 3")
    kern, K_h = linear_matrices(desired, gamma, n, delta, preset, params)
    obj = KpaObjective(n=n, delta=delta, environments=environments,
                       K_h=switch_kh(kern, K_h), duration=duration, preset=preset,
                       overrides=params)
    scale = obj.scale(kern.params)
    grid = np.linspace(lo, hi, scan_points)
    vals = np.array([obj(float(v), scale)[0] for v in grid])
    if not np.any(np.isfinite(vals)):
        raise KpaSolveError(f"every K_pa in [{lo:g}, {hi:g}] diverges in simulation")
    k_opt, J_opt, info, dense = refine_scan(lambda v: obj(v, scale)[0], grid, vals, scan_points)
    info["simulations"] = obj.calls * len(environments)

    def entry(v: float) -> dict:
        J, rms = obj(v, scale)
        return {"k_pa": float(v), "objective": J, "rms_deg": rms,
                "rho_linear": {k: linear_rho(kern, K_h, e, v) for k, e in environments.items()}}

    best = entry(k_opt)
    k_model = constant_kpa(kern)
    return KpaDesign(desired=desired, gamma=kern.gamma, n=float(n), delta=float(delta),
                     duration=float(duration), preset=preset,
                     environments={k: float(v) for k, v in environments.items()},
                     bounds=(lo, hi), K_h=[float(v) for v in K_h.ravel()], k_pa=k_opt,
                     objective=J_opt, rms_deg=best["rms_deg"], rho_linear=best["rho_linear"],
                     k_pa_model=k_model, model=entry(k_model),
                     thesis=[entry(v) for v in THESIS_KPA], solver=info,
                     scan={"k_pa": grid.tolist(), "objective": vals.tolist(), "dense": dense},
                     params=dict(kern.params),
                     K_switch=[float(v) for v in switch_kh(kern, K_h).ravel()])


# ---------------------------------------------------------------- results: JSON, C export


def _finite_or_none(v: object) -> object:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite_or_none(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite_or_none(x) for x in v]
    return v


def to_json(r: KpaDesign) -> dict:
    """The JSON document of ``hybrid-opt design lwr-joint --method kpa`` (inf -> null)."""
    d = asdict(r)
    d["bounds"] = list(r.bounds)
    d["thesis_figures"] = list(THESIS_FIGURES.get(r.desired, ()))
    d["objective_definition"] = ("sqrt(mean over environments of (RMS(q - q_ideal) / "
                                 "(q_0 K_theta / (K_theta + k_e)))^2), lwr-joint simulation")
    return _finite_or_none(d)
