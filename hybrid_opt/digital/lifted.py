"""The lifted one-period map Phi of the digital loop: sampling, hold, sensor delay, reset.

The continuous analysis (:mod:`hybrid_opt.analysis.stability`, ``A_dis`` of (2.28)) idealises the
controller. A digital controller runs the hybrid law (2.13) at a sample time ``T_s`` with a
sensor delay of ``d`` whole samples (thesis 2.8: x, xdot and F_ext delayed by 2 ms). This
module gives the exact linear(ised) map of that loop over one switching period
``delta = P T_s``; the loop is stable iff ``rho(Phi) < 1``.

Convention (the one the simulator runs, :func:`hybrid_opt.digital.steps.sampled_step`)
----------------------------------------------------------------------------------------
Samples ``t_k = k T_s``; a period starts at a sample. Its first ``P_i = P - P_a`` samples
are impedance, its last ``P_a = round(n P)`` admittance (the whole-sample ``n`` actually
used is ``P_a / P``). At every sample ``k``:

1. **Measure.** ``y_k = [z(t_k); F_ext(t_k)]``: every plant signal (positions, then
   velocities: ``x, xdot``; ``x, y, xdot, ydot``; ``q, theta, qdot, thetadot``) and the
   contact force ``F_ext = -k_e (x - x_rest)`` (2.35). ``y_k`` enters a buffer of the last
   ``d`` measurements; the controller uses ``y_{k-d}``: position, velocity and force are
   all delayed by ``d`` samples (``d = 0``: the current ones).
2. **Reset** (only at the first admittance sample of the period, ``k mod P = P_i``,
   also at ``n = 1``): the reference ``w = (x_d, xdot_d)`` is set from ``y_{k-d}`` by the
   model's continuity conditions on its actual laws (:mod:`hybrid_opt.digital.laws`):
   the admittance command equals the impedance command at ``y_{k-d}``; for
   ``rigid-1dof`` and ``flexible-1dof`` its rate too, with the force rate
   ``dF_ext/dt = -k_e xdot_{k-d}`` (the controller's spring model with the true ``k_e``,
   as in the derived reset maps (2.22)-(2.23)); for the PD, measured and ``lwr-joint``
   models the free input is ``xdot_d = K_h X_i(y_{k-d}) + K_pa F_{k-d}`` (``k_h``,
   ``k_pa``, default 0; X_i of (2.17), (5.36) from the measured signals).
3. **Law and hold.** The sample's law (impedance (2.7), (5.5), (6.7); admittance (2.9),
   (5.24), (6.11) with the just-reset ``w``) on ``y_{k-d}`` gives ``u_k``; the controller
   holds ``u_k`` and the force reading ``F_{k-d}`` over ``[t_k, t_{k+1})`` (ZOH).
4. **Advance.** The plant moves exactly under the held ``u_k`` (ZOH, augmented-matrix
   ``expm``, :mod:`hybrid_opt.digital.discretise`); in an admittance sample the
   reference ODE (2.10), (5.28), (6.12) moves exactly under the held ``F_{k-d}``
   (``w_{k+1} = Phi_r w + Gamma_r [F_{k-d}; 1]``, what a digital admittance filter runs);
   in an impedance sample the reference is held.

The loop state at a sample (:attr:`LiftedMap.state_names`) is ``X = [z; w; u_held;
F_held; y_{k-d}, ..., y_{k-1}]`` (the buffer oldest first). One sample is an affine map
``X -> A X + c`` of three kinds, the Jacobian of the sampled step with noise, friction and
saturation off: impedance ``A_imp``, reset-then-admittance ``R``, admittance ``A_adm``;

    Phi = A_adm^(P_a - 1) R A_imp^(P_i)          (P_a >= 1),       Phi = A_imp^P (P_a = 0).

The matrices depend on ``k_e`` only through the plant block, and the powers are formed by
repeated squaring (``O(log P)`` products, the balanced order that keeps the digits a
product of many contracting and expanding maps loses, docs/architecture.rst, Numerics).
``lwr-joint``
is linearised about its free-space equilibrium ``q = q_d = q_0``, ``theta = q_0 +
g(q_0)/K_m`` (gravity compensated), as the continuous analysis is.

For the measured-force models (``-measured``) the loop closes through the spring
environment, as the simulator does (their continuous ``A_dis`` keeps ``F_ext`` an input),
so their ``Phi`` equals the PD model's and tends to its ``A_dis`` as ``T_s -> 0``.

The spectral radius is taken over the states the loop uses: the held command and force
are overwritten at every sample (zero columns of ``Phi``, eigenvalues 0), and so is the
reference at the reset; at ``n = 0`` the reference is never read and its held value
(eigenvalue 1) is left out.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cache, lru_cache

import casadi as ca
import numpy as np

from hybrid_opt.digital import arms
from hybrid_opt.digital.discretise import (
    sample_vector,
    zoh_discretisation_stack,
)
from hybrid_opt.digital.laws import GRAVITY_PARAM, SUPPORTED, ModelLaws, model_laws
from hybrid_opt.digital.steps import (
    N_ENV,
    n_sim,
    plant_linearisation,
    reference_linearisation,
    sampled_step,
)
from symbolic.errors import HybridOptError
from symbolic.numeric import resolve

__all__ = ["LiftedInputError", "LiftedMap", "Schedule", "lifted_map", "schedule",
           "sampled_rho", "sampled_rho_grid", "SampledLoop", "sampled_loop", "step_matrices",
           "period_map", "loop_rho", "MAX_STATE", "memory_limit", "whole_sample_n"]

#: longest loop state (plant + reference + 2 held + d measurement vectors) accepted
MAX_STATE = 3000
#: relative tolerance of "a whole number of samples"
WHOLE_TOL = 1e-9


class LiftedInputError(HybridOptError):
    """A sample time, delay or grid the digital-loop analysis cannot use."""


@dataclass(frozen=True)
class Schedule:
    """One period on the sample grid: ``P`` samples, ``P_i`` impedance then ``P_a``
    admittance, a delay of ``d`` samples (module doc)."""

    samples: int
    impedance: int
    admittance: int
    delay: int
    sample_time: float

    @property
    def n(self) -> float:
        """The whole-sample admittance fraction actually used, ``P_a / P``."""
        return self.admittance / self.samples


#: most samples of one period or delay (beyond, "whole number" has no meaning in doubles)
MAX_SAMPLES = 2**52


def _whole(value: float, step: float, what: str, rule: str) -> int:
    r = value / step
    if not math.isfinite(r) or abs(r) > MAX_SAMPLES:
        raise LiftedInputError(f"{what} = {value:g} s is {r:.3g} samples of sample_time = "
                               f"{step:g} s: more than {MAX_SAMPLES:.3g}")
    k = round(r)
    if abs(r - k) > WHOLE_TOL * max(1.0, abs(r)):
        raise LiftedInputError(f"{what} = {value:g} s is not a whole number of samples of "
                               f"sample_time = {step:g} s ({r:.6g}); {rule}")
    return int(k)


def _number(v, name: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise LiftedInputError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise LiftedInputError(f"{name} must be finite, got {x!r}")
    return x


def delay_samples(delay, sample_time: float) -> int:
    """``delay / sample_time`` as a whole number of samples (one-line error otherwise)."""
    d = _number(0.0 if delay is None else delay, "delay")
    if d < 0:
        raise LiftedInputError(f"delay must be >= 0 (s, a whole number of samples), got {d:g}")
    return _whole(d, sample_time, "delay", "the delay must be a whole number of samples")


def schedule(delta: float, n: float, sample_time: float, delay: float = 0.0) -> Schedule:
    """The sample grid of one period (module doc), validated.

    Parameters
    ----------
    delta : float
        Switching period (s), a whole number ``P`` of samples.
    n : float
        Requested admittance fraction in [0, 1]; the period runs ``P_a = round(n P)``
        admittance samples (:attr:`Schedule.n` is the fraction used).
    sample_time : float
        Controller sample time ``T_s`` (s), > 0.
    delay : float
        Sensor delay (s), a whole number of samples.

    Raises
    ------
    LiftedInputError
        ``sample_time <= 0``, ``delta`` not a whole multiple of it, a negative or
        fractional delay, ``n`` outside [0, 1].
    """
    ts = _number(sample_time, "sample_time")
    if ts <= 0:
        raise LiftedInputError(f"sample_time must be > 0 (s), got {ts:g}")
    dl = _number(delta, "delta")
    if dl <= 0:
        raise LiftedInputError(f"delta must be > 0 (the period in s), got {dl:g}")
    P = _whole(dl, ts, "delta", "delta must be a whole multiple of sample_time")
    if P < 1:
        raise LiftedInputError(f"delta = {dl:g} s is shorter than sample_time = {ts:g} s")
    nv = _number(n, "n")
    if not 0 <= nv <= 1:
        raise LiftedInputError(f"n must lie in [0, 1] (admittance fraction), got {nv:g}")
    pa = int(math.floor(nv * P + 0.5))
    return Schedule(P, P - pa, pa, delay_samples(delay, ts), ts)


def whole_sample_n(delta: float, n: float, sample_time: float) -> tuple[float, str | None]:
    """The rule for an ``n`` that is not a whole number of samples: the nearest whole-sample
    admittance fraction ``round(n P) / P`` (``P = delta / sample_time``; halves up), the one
    :func:`schedule` uses, and a note saying so when it differs from ``n``.

    The commands that take ``--n`` with a sample time (``stability``, ``margins``,
    ``simulate``) run at this ``n`` and print the note.

    Parameters
    ----------
    delta : float
        Switching period (s), a whole multiple of ``sample_time``.
    n : float
        Requested admittance fraction (2.13), in [0, 1].
    sample_time : float
        Controller period (s), > 0.

    Returns
    -------
    n_used : float
        ``P_a / P``.
    note : str or None
        ``"n = 0.33 is 6.6 of the 20 samples of a period; using the nearest whole-sample
        n = 0.35 (7 samples)"``; None if ``n`` is whole-sample already.

    Raises
    ------
    LiftedInputError
        As :func:`schedule` (``delta`` not a whole multiple of ``sample_time``, ``n``
        outside [0, 1], ...).

    Examples
    --------
    >>> whole_sample_n(0.02, 0.33, 0.001)[0]
    0.35
    >>> whole_sample_n(0.02, 0.35, 0.001)
    (0.35, None)
    """
    sch = schedule(delta, n, sample_time)
    nv = float(n)
    if abs(sch.admittance - nv * sch.samples) <= WHOLE_TOL * max(1.0, nv * sch.samples):
        return sch.n, None
    return sch.n, (f"n = {nv:g} is {nv * sch.samples:.6g} of the {sch.samples} samples of a "
                   f"period; using the nearest whole-sample n = {sch.n:.6g} "
                   f"({sch.admittance} sample{'s' if sch.admittance != 1 else ''})")


def state_names(laws: ModelLaws, delay: int) -> tuple[str, ...]:
    """Names of the loop state ``X`` (module doc); buffer entries ``x[k-2]`` ..."""
    meas = list(laws.coord_names) + ["F_ext"]
    buf = [f"{m}[k-{delay - i}]" for i in range(delay) for m in meas]
    return tuple(list(laws.coord_names) + list(laws.ref_names) + ["u_held", "F_held"] + buf)


def state_size(laws: ModelLaws, delay: int) -> int:
    return laws.nz + laws.nw + 2 + delay * (laws.nz + 1)


def memory_limit() -> int:
    """Bytes a computation may hold at once: half the available memory (at least 64 MiB;
    8 GiB assumed where the system does not tell)."""
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        avail = 8 << 30
    return max(int(avail) // 2, 64 << 20)


def check_size(laws, delay: int, points: int = 1) -> None:
    """Refuse a delay buffer (or a grid of ``points``) whose maps would not fit.

    Each point holds about ten ``N x N`` double matrices (``N`` the state length) while
    its map is formed; a grid keeps four numbers per point. ``laws`` is a 1-DOF model's
    :class:`ModelLaws` or an arm's :class:`hybrid_opt.digital.arms.ArmLoop`.
    """
    if isinstance(laws, arms.ArmLoop):
        N = arms.arm_state_size(laws, delay)
    else:
        N = state_size(laws, delay)
    need = 10 * 8 * N * N
    limit = memory_limit()
    if N > MAX_STATE or need > limit:
        raise LiftedInputError(
            f"delay of {delay} samples makes the loop state {N} long: its maps need about "
            f"{need / 2**20:.0f} MiB per point (limit: state <= {MAX_STATE}, memory "
            f"{limit / 2**30:.1f} GiB); use fewer delay samples (a larger sample_time)")
    total = 32 * max(int(points), 1) + 256 * 2**20  # the map and its grids, one chunk
    if points > 1 and total > limit:
        raise LiftedInputError(
            f"grid of {points} points would need about {total / 2**30:.1f} GiB (limit "
            f"{limit / 2**30:.1f} GiB); use a smaller grid")


@cache
def _map_function(model: str, delay: int) -> ca.Function:
    """``(X, p, s, e) -> (J_imp, J_reset, J_adm, F_imp, F_reset, F_adm)``: the Jacobians of
    the sampled step (one update, no noise) in each mode kind and the step's values."""
    laws = model_laws(model)
    step = sampled_step(model, 1.0, 1, "rk4", delay, True)  # dt unused by the exact step
    nm = laws.nz + 1
    X = ca.SX.sym("X", step.nnz_in(0))
    p = ca.SX.sym("p", step.nnz_in(2))
    s = ca.SX.sym("s", step.nnz_in(3))
    e = ca.SX.sym("e", step.nnz_in(4))
    jac, val = [], []
    for mode, reset in ((0, 0), (1, 1), (1, 0)):
        c = ca.DM([mode, reset, 1.0] + [0.0] * nm)
        X1, _ = step(X, c, p, s, e)
        jac.append(ca.densify(ca.jacobian(X1, X)))
        val.append(X1)
    return ca.Function("sample_maps", [X, p, s, e], jac + val)


@dataclass(frozen=True, eq=False)
class SampledLoop:
    """One model's digital loop at fixed parameters (everything but ``k_e`` and the grid).

    ``p`` and ``s`` are the sampled step's parameter and environment vectors
    (:mod:`hybrid_opt.digital.steps`); ``z_lin`` the plant's linearisation point.
    """

    model: str
    laws: ModelLaws
    values: dict
    p: np.ndarray
    s: np.ndarray
    ke_index: int | None  # entry of p holding k_e (None: no stiffness, lwr-joint)
    z_lin: np.ndarray
    u_lin: float

    def at(self, k_e: float | None) -> tuple[np.ndarray, np.ndarray]:
        """``(p, s)`` at stiffness ``k_e``."""
        p, s = self.p.copy(), self.s.copy()
        if self.ke_index is not None:
            p[self.ke_index] = k_e
            s[0] = k_e
        return p, s


def sampled_loop(model, preset: str | None = None, *, k_h=None, k_pa: float = 0.0,
                 **params) -> SampledLoop:
    """Resolve a model's parameters for the digital loop (``k_h``, ``k_pa``: reset gains of
    the free reference input, module doc).

    The arm models (:data:`hybrid_opt.digital.arms.ARM_MODELS`) give an
    :class:`hybrid_opt.digital.arms.ArmLoop` (keywords of
    :func:`hybrid_opt.digital.arms.arm_loop`: ``dof``, ``ke_shape``, ``robot``, ``urdf``,
    ``q``, ``ee``, ``ke_cartesian``, ``arm``, ``m_hat``, matrix parameters).

    Parameters
    ----------
    model : str or model object
        One of :data:`hybrid_opt.digital.laws.SUPPORTED` or an arm model.
    preset : str, optional
        Parameter preset.
    k_h : array_like, optional
        Reset gain ``K_h`` on the measured ``X_i`` (PD, measured and ``lwr-joint`` models);
        default 0.
    k_pa : float
        Measured-force reset gain ``K_pa`` (6.20); default 0.
    **params
        Parameter overrides.

    Raises
    ------
    LiftedInputError
        A model without sampled laws (the convex models).
    """
    model_id = model.id if hasattr(model, "spec") else str(model)
    if model_id in arms.ARM_MODELS:
        if k_pa:
            raise LiftedInputError(f"{model_id} has no k_pa (a 1-DOF reset gain)")
        return arms.arm_loop(model_id, preset, k_h=k_h, **params)
    if model_id not in SUPPORTED:
        raise LiftedInputError(f"the digital-loop analysis (sample_time) supports "
                               f"{', '.join(SUPPORTED + arms.ARM_MODELS)}; not {model_id}")
    for name in ("n", "k_e", "delta", "sample_time", "delay"):
        if name in params:
            raise LiftedInputError(f"{name} is an argument of its own, not a parameter")
    laws = model_laws(model_id)
    names = [p.name for p in laws.spec.params]
    values = resolve(laws.spec, preset, params)
    extra = {}
    if laws.x0_name not in values:
        extra[laws.x0_name] = 1.0  # x_0: irrelevant to the (linear) maps
    if laws.gravity is not None:
        extra[laws.gravity[1]] = values[GRAVITY_PARAM]  # gravity compensated
    p = np.array([values[nm] if nm in values else extra[nm] for nm in laws.param_names],
                 dtype=float)
    s = np.zeros(n_sim(laws))
    s[3] = 1.0
    s[6] = np.inf
    s[7] = _number(k_pa, "k_pa")
    kh = () if k_h is None else tuple(float(v) for v in np.ravel(k_h))
    if kh:
        if laws.n_free == 0:
            raise LiftedInputError(f"{model_id} has no free reset input; k_h applies to the "
                                   "PD and measured models and lwr-joint")
        if len(kh) != laws.ni:
            raise LiftedInputError(f"k_h must have {laws.ni} entries (one per impedance "
                                   f"state), got {len(kh)}")
        s[N_ENV:] = kh
    if s[7] and laws.n_free == 0:
        raise LiftedInputError(f"{model_id} has no free reset input; k_pa does not apply")
    ke_index = laws.param_names.index("k_e") if "k_e" in names else None
    z_lin = np.zeros(laws.nz)
    u_lin = 0.0
    if not laws.linear:  # lwr-joint: the free-space equilibrium (module doc)
        half = laws.nz // 2
        x0 = float(p[laws.param_names.index(laws.x0_name)])
        z_lin[:half] = [x0] + [x0 - values[GRAVITY_PARAM] * math.sin(x0) / values["K_m"]
                               ] * (half - 1)
        u_lin = float(laws.law_i(z_lin, 0.0, p))
    return SampledLoop(model_id, laws, {k: v for k, v in values.items() if k != "k_e"}, p, s,
                ke_index, z_lin, u_lin)


def _lin_point(lp: SampledLoop, delay: int) -> np.ndarray:
    laws = lp.laws
    meas = np.concatenate([lp.z_lin, [0.0]])
    w = np.zeros(laws.nw)
    w[0] = lp.z_lin[0]
    return np.concatenate([lp.z_lin, w, [lp.u_lin, 0.0], np.tile(meas, delay)])


class _Dense:
    """A CasADi function called through its buffer API on numpy arrays, dense outputs
    (no DM conversion: that costs more than the evaluation on large maps)."""

    def __init__(self, fun: ca.Function) -> None:
        ins = [ca.MX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]
        outs = [ca.densify(o) for o in fun.call(ins)]
        self.fun = ca.Function(f"{fun.name()}_dense", ins, outs)
        self.shapes = [self.fun.size_out(i) for i in range(self.fun.n_out())]
        self.buf, self.trigger = self.fun.buffer()

    def __call__(self, *args) -> list[np.ndarray]:
        keep = [np.asfortranarray(np.broadcast_to(np.asarray(a, dtype=float),
                                                  self.fun.size_in(i)))
                for i, a in enumerate(args)]
        for i, a in enumerate(keep):
            self.buf.set_arg(i, memoryview(a.ravel(order="K")))
        outs = [np.empty(sh, order="F") for sh in self.shapes]
        for i, o in enumerate(outs):
            self.buf.set_res(i, memoryview(o.reshape(-1, order="F")))
        self.trigger()
        return outs


@lru_cache(maxsize=64)
def _mapped(model: str, delay: int, K: int) -> tuple[_Dense, ...]:
    return (_Dense(_map_function(model, delay).map(K)),
            _Dense(plant_linearisation(model).map(K)),
            _Dense(reference_linearisation(model).map(K)))


def _blocks(a: np.ndarray, K: int) -> np.ndarray:
    """``(rows, K cols)`` horizontally concatenated blocks as a ``(K, rows, cols)`` stack."""
    return a.reshape(a.shape[0], -1, K, order="F").transpose(2, 0, 1)


def step_stack(lp: SampledLoop, kes: list, sample_time: float, delay: int):
    """The per-sample maps ``(A_imp, R, A_adm)`` (module doc) at each stiffness of ``kes``
    as stacks ``(K, N, N)``."""
    K = len(kes)
    P = np.empty((lp.p.size, K))
    S = np.empty((lp.s.size, K))
    for j, kv in enumerate(kes):
        P[:, j], S[:, j] = lp.at(kv)
    return step_stack_columns(lp, P, S, sample_time, delay)


def step_stack_columns(lp: SampledLoop, P: np.ndarray, S: np.ndarray, sample_time: float,
                       delay: int):
    """:func:`step_stack` at parameter columns ``P`` and environment columns ``S`` (one
    per point): the plant's and the reference's ZOH in batched ``expm`` calls, the
    Jacobians of the sampled step in one mapped call."""
    K = P.shape[1]
    fmap, lin, rlin = _mapped(lp.model, delay, K)
    Z = np.repeat(lp.z_lin[:, None], K, axis=1)
    a, b, c0 = (_blocks(m, K) for m in lin(Z, 0.0, P, S))
    plant = zoh_discretisation_stack(a, b, c0, float(sample_time))
    ar, br, cr = (_blocks(m, K) for m in rlin(P))
    ref = zoh_discretisation_stack(ar, br, cr, float(sample_time))
    E = np.concatenate([plant, ref], axis=1).T
    X = np.repeat(_lin_point(lp, delay)[:, None], K, axis=1)
    out = fmap(X, P, S, E)
    return tuple(_blocks(m, K) for m in out[:3])


def step_matrices(lp: SampledLoop, k_e: float | None, sample_time: float, delay: int,
                  affine: bool = False):
    """The per-sample maps ``(A_imp, R, A_adm)`` at ``k_e`` (module doc); with ``affine``
    also their offsets ``(c_imp, c_R, c_adm)`` (``X -> A X + c`` about the linearisation
    point) and that point, from the same ``e`` the simulator uses
    (:func:`hybrid_opt.digital.discretise.sample_vector`).

    Parameters
    ----------
    lp : SampledLoop
        The resolved loop (:func:`sampled_loop`).
    k_e : float or None
        Environment stiffness (N/m).
    sample_time : float
        ``T_s`` (s).
    delay : int
        Sensor delay in samples.
    affine : bool
        Also return the offsets and the linearisation point.
    """
    if not affine:
        return tuple(m[0] for m in step_stack(lp, [k_e], sample_time, delay))
    p, s = lp.at(k_e)
    e = sample_vector(lp.model, lp.z_lin, p, s, float(sample_time), True)
    X = _lin_point(lp, delay)
    out = _map_function(lp.model, delay)(X, p, s, e)
    A = tuple(np.array(m, dtype=float) for m in out[:3])
    c = tuple(np.array(v, dtype=float).ravel() - a @ X for a, v in zip(A, out[3:], strict=True))
    return A, c, X


def _power(a: np.ndarray, k: int) -> np.ndarray:
    if k == 0:
        return np.broadcast_to(np.eye(a.shape[-1]), a.shape).copy()
    return np.linalg.matrix_power(a, k)


def period_map(A_imp: np.ndarray, R: np.ndarray, A_adm: np.ndarray, sch: Schedule
               ) -> np.ndarray:
    """``Phi = A_adm^(P_a-1) R A_imp^(P_i)`` (``A_imp^P`` at ``P_a = 0``), by repeated
    squaring; stacks ``(..., N, N)`` work elementwise.

    Parameters
    ----------
    A_imp, R, A_adm : numpy.ndarray
        The per-sample maps (:func:`step_matrices`), or stacks of them.
    sch : Schedule
        The period's sample grid (:func:`schedule`).
    """
    if sch.admittance == 0:
        return _power(A_imp, sch.samples)
    return _power(A_adm, sch.admittance - 1) @ R @ _power(A_imp, sch.impedance)


def active_states(laws: ModelLaws, delay: int, sch: Schedule) -> np.ndarray:
    """Indices of the states the spectral radius is taken over (module doc)."""
    nz, nw = laws.nz, laws.nw
    keep = list(range(nz))
    keep += list(range(nz + nw + 2, state_size(laws, delay)))
    return np.array(keep, dtype=int)


def loop_rho(phi: np.ndarray, laws: ModelLaws, delay: int, sch: Schedule) -> np.ndarray:
    """``rho(Phi)`` over the active states (module doc); stacks give an array.

    Parameters
    ----------
    phi : numpy.ndarray
        ``Phi`` or a stack of them (:func:`period_map`).
    laws : ModelLaws
        The model's digital laws (which states are active).
    delay : int
        Sensor delay in samples (the buffer's size).
    sch : Schedule
        The period's sample grid.
    """
    idx = active_states(laws, delay, sch)
    sub = phi[..., idx[:, None], idx[None, :]]
    if not np.all(np.isfinite(sub)):
        finite = np.isfinite(sub).all(axis=(-1, -2))
        out = np.full(sub.shape[:-2], np.inf)
        if np.any(finite):
            out[finite] = np.abs(np.linalg.eigvals(sub[finite])).max(axis=-1)
        return out
    return np.abs(np.linalg.eigvals(sub)).max(axis=-1)


class LiftedMap(tuple):
    """``(phi, state_names)`` of the lifted period map, with the schedule attached.

    Unpacks as ``phi, names = lifted_map(...)``. Attributes: ``phi``, ``state_names``,
    ``n`` (whole-sample n used), ``n_requested``, ``samples`` (P), ``impedance_samples``,
    ``admittance_samples``, ``delay_samples``, ``sample_time``, ``delay``, ``delta``,
    ``spectral_radius`` (over the active states), ``active`` (their indices).
    """

    def __new__(cls, phi: np.ndarray, names: tuple[str, ...], **info):
        obj = super().__new__(cls, (phi, names))
        obj.__dict__.update(info)
        return obj

    @property
    def phi(self) -> np.ndarray:
        """The one-period map ``Phi`` of the loop state."""
        return self[0]

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the loop-state entries (rows of ``phi``)."""
        return self[1]

    @property
    def stable(self) -> bool:
        """Whether ``rho(Phi) < 1``."""
        return bool(self.spectral_radius < 1)

    def to_statespace(self):
        """Φ as a discrete ``control.StateSpace`` with ``dt = delta`` (python-control extra;
        :func:`hybrid_opt.models.interop.lifted_statespace`)."""
        from hybrid_opt.models.interop import lifted_statespace

        return lifted_statespace(self)


def stiffness_arg(lp: SampledLoop, k_e) -> float | None:
    """``k_e`` checked against the model: a number >= 0, or None for ``lwr-joint``."""
    if lp.ke_index is None:
        if k_e is not None:
            raise LiftedInputError(f"{lp.model} has no environment stiffness; omit k_e")
        return None
    if k_e is None:
        raise LiftedInputError(f"{lp.model} needs k_e (>= 0, N/m)")
    v = _number(k_e, "k_e")
    if v < 0:
        raise LiftedInputError(f"k_e must be >= 0 (environment stiffness in N/m), got {v:g}")
    return v


def lifted_map(model, *, delta: float, n: float, k_e: float | None = None, sample_time: float,
               delay: float = 0.0, preset: str | None = None, k_h=None, k_pa: float = 0.0,
               **params) -> LiftedMap:
    """The lifted one-period map ``Phi`` of the digital loop and its state names.

    Parameters
    ----------
    model : str
        A 1-DOF model id (``rigid-1dof``, ``-pd``, ``-measured``, ``flexible-1dof``,
        ``-pd``, ``-measured``, ``lwr-joint``).
    delta : float
        Switching period (s), a whole multiple of ``sample_time``.
    n : float
        Admittance fraction (2.13); the nearest whole-sample value ``round(n P) / P`` is
        used (attribute ``n``).
    k_e : float or None
        Environment stiffness (2.35); None for ``lwr-joint`` (free space).
    sample_time : float
        Controller period ``T_s`` (s, > 0).
    delay : float
        Sensor delay on position, velocity and force (s), a whole number of samples.
    preset : str, optional
        Parameter preset (``"2.34"`` ...).
    k_h, k_pa : optional
        Reset gains of the free reference input (module doc), default 0.
    **params
        Parameter overrides (``K_p=1e4`` ...).

    Returns
    -------
    LiftedMap
        ``(phi, state_names)`` with the schedule and ``spectral_radius`` attached.
    """
    sch = schedule(delta, n, sample_time, delay)
    lp = sampled_loop(model, preset, k_h=k_h, k_pa=k_pa, **params)
    ke = stiffness_arg(lp, k_e)
    check_size(lp.laws, sch.delay)
    if isinstance(lp, arms.ArmLoop):
        return _arm_lifted(lp, ke, sch, n, delta)
    A = step_matrices(lp, ke, sch.sample_time, sch.delay)
    phi = period_map(*A, sch)
    rho = float(loop_rho(phi, lp.laws, sch.delay, sch))
    return LiftedMap(phi, state_names(lp.laws, sch.delay), n=sch.n, n_requested=float(n),
                     samples=sch.samples, impedance_samples=sch.impedance,
                     admittance_samples=sch.admittance, delay_samples=sch.delay,
                     sample_time=sch.sample_time, delay=sch.delay * sch.sample_time,
                     delta=float(delta), spectral_radius=rho,
                     active=active_states(lp.laws, sch.delay, sch))


def _arm_lifted(lp, ke: float, sch: Schedule, n, delta) -> LiftedMap:
    A = arms.arm_step_matrices(lp, ke, sch.sample_time, sch.delay)
    phi = arms.arm_period_map(*A, sch)
    act = arms.arm_active(lp, sch.delay)
    sub = phi[np.ix_(act, act)]
    rho = float(np.abs(np.linalg.eigvals(sub)).max()) if np.all(np.isfinite(sub)) \
        else math.inf
    return LiftedMap(phi, arms.arm_state_names(lp, sch.delay), n=sch.n,
                     n_requested=float(n), samples=sch.samples,
                     impedance_samples=sch.impedance, admittance_samples=sch.admittance,
                     delay_samples=sch.delay, sample_time=sch.sample_time,
                     delay=sch.delay * sch.sample_time, delta=float(delta),
                     spectral_radius=rho, active=act, model=lp.model, dof=lp.dof,
                     k_e=ke, ke_shape=lp.pieces.E, q_star=lp.q_star)


def sampled_rho(lp: SampledLoop, delta: float, n: float, k_e: float | None, sample_time: float,
                delay: int) -> float:
    """``rho(Phi)`` at one point of a resolved loop (delay in samples).

    Parameters
    ----------
    lp : SampledLoop
        The resolved loop (:func:`sampled_loop`).
    delta, n : float
        Period (s) and admittance fraction (rounded to whole samples).
    k_e : float or None
        Environment stiffness (N/m).
    sample_time : float
        ``T_s`` (s).
    delay : int
        Sensor delay in samples.
    """
    sch = schedule(delta, n, sample_time, delay * sample_time)
    if isinstance(lp, arms.ArmLoop):
        return float(arms.arm_rho_grid(lp, [sch], np.array([float(k_e)]), sample_time,
                                       delay)[0, 0])
    phi = period_map(*step_matrices(lp, k_e, sample_time, delay), sch)
    return float(loop_rho(phi, lp.laws, delay, sch))


def sampled_rho_grid(lp: SampledLoop, delta: float, n, k_e, sample_time: float, delay: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``rho(Phi)`` on the grid ``n x k_e`` and the whole-sample n used per row.

    The per-sample maps are built once per ``k_e`` (they do not depend on n), the period
    maps once per distinct whole-sample n, batched over ``k_e``.

    Parameters
    ----------
    lp : SampledLoop
        The resolved loop (:func:`sampled_loop`).
    delta : float
        Period (s).
    n, k_e : array_like
        The grid (``k_e`` None for a model without one).
    sample_time : float
        ``T_s`` (s).
    delay : int
        Sensor delay in samples.
    """
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    kes = [None] if k_e is None else list(np.atleast_1d(np.asarray(k_e, float)).ravel())
    check_size(lp.laws, delay, ns.size * len(kes))
    schs = [schedule(delta, nv, sample_time, delay * sample_time) for nv in ns]
    if isinstance(lp, arms.ArmLoop):
        return (arms.arm_rho_grid(lp, schs, np.asarray(kes, dtype=float), sample_time, delay),
                np.array([s.n for s in schs]))
    N = state_size(lp.laws, delay)
    chunk = max(1, min(len(kes), (256 << 20) // (10 * 8 * N * N)))
    out = np.empty((ns.size, len(kes)))
    for lo in range(0, len(kes), chunk):
        part = kes[lo:lo + chunk]
        Ai, R, Aa = step_stack(lp, part, sample_time, delay)
        done: dict[int, np.ndarray] = {}
        for i, sch in enumerate(schs):
            if sch.admittance not in done:
                done[sch.admittance] = loop_rho(period_map(Ai, R, Aa, sch), lp.laws, delay,
                                                sch)
            out[i, lo:lo + len(part)] = done[sch.admittance]
    return out, np.array([s.n for s in schs])


def check_sampled(sample_time, delay) -> None:
    """Refuse a ``delay`` without a ``sample_time`` (the delay is whole samples)."""
    if sample_time is None and delay is not None:
        raise LiftedInputError("delay needs sample_time: the sensor delay is a whole number "
                               "of controller samples (give sample_time > 0)")


def sampled_spectral_radius(model, *, delta: float, n: float, k_e: float | None,
                            sample_time: float, delay: float | None = None,
                            preset: str | None = None, **params) -> float:
    """``rho(Phi)`` of the digital loop at one point (:func:`lifted_map`)."""
    check_sampled(sample_time, delay)
    return lifted_map(model, delta=delta, n=n, k_e=k_e, sample_time=sample_time,
                      delay=0.0 if delay is None else delay, preset=preset,
                      **params).spectral_radius


def sampled_stability_map(model, *, delta: float, n, k_e, sample_time: float,
                          delay: float | None = None, preset: str | None = None,
                          **params) -> tuple[np.ndarray, np.ndarray]:
    """``rho(Phi)`` on the grid ``n x k_e`` (``k_e=None`` for ``lwr-joint``) and the
    whole-sample n used per row."""
    check_sampled(sample_time, delay)
    k_h, k_pa = params.pop("k_h", None), params.pop("k_pa", 0.0)
    lp = sampled_loop(model, preset, k_h=k_h, k_pa=k_pa, **params)
    R, n_used, _ = loop_grid(lp, delta=delta, n=n, k_e=k_e, sample_time=sample_time,
                             delay=delay)
    return R, n_used


def loop_grid(lp, *, delta: float, n, k_e, sample_time: float, delay: float | None = None
              ) -> tuple[np.ndarray, np.ndarray, Schedule]:
    """``rho(Phi)`` of a resolved loop (:func:`sampled_loop`) on the grid ``n x k_e``, the
    whole-sample n used per row and the schedule of the first row (its ``delay`` in
    samples)."""
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    sch = schedule(delta, float(ns[0]) if ns.size else 0.0, sample_time,
                   0.0 if delay is None else delay)
    if k_e is None:
        stiffness_arg(lp, None)
        kes = None
    else:
        kes = np.atleast_1d(np.asarray(k_e, dtype=float)).ravel()
        for kv in kes[:1]:
            stiffness_arg(lp, kv)
        if np.any(~np.isfinite(kes)) or np.any(kes < 0):
            raise LiftedInputError("k_e must be >= 0 (environment stiffness in N/m)")
    R, n_used = sampled_rho_grid(lp, delta, ns, kes, sch.sample_time, sch.delay)
    return R, n_used, sch
