"""The lifted one-period map Phi of the digital loop for the arm models (N-DOF, flexible).

Same convention as the 1-DOF models (:mod:`hybrid_opt.digital.lifted`, module doc): samples
``t_k = k T_s``, a period of ``P`` samples, ``P_i`` impedance then ``P_a`` admittance; at
every sample the controller measures every plant signal and the joint-space contact force
``tau_ext = -k_e (q - q_0)`` into a buffer and uses the measurement of ``d`` samples ago;
at the first admittance sample it resets the reference from that measurement (the
continuity conditions of the model, :mod:`hybrid_opt.digital.arm_laws`); it computes the
sample's law and holds command and force reading over the sample (ZOH); the plant moves
exactly under the held command (augmented-matrix ``expm``) and the admittance filter
exactly under the held force (in admittance; the rigid models' filter runs in impedance
too, (4.19), as their simulator does). The loop state at a sample is

    X = [z; w; u_held; F_held; y_{k-d}, ..., y_{k-1}],   y = [z; tau_ext],

``z`` the plant signals (positions, then velocities), ``w = (q_d, qdot_d)``; one sample is
linear, ``X -> A X`` (impedance ``A_imp``, reset-then-admittance ``R``, admittance
``A_adm``) and ``Phi = A_adm^(P_a - 1) R A_imp^(P_i)`` (``A_imp^P`` at ``P_a = 0``), the
spectral radius over ``z`` and the buffer (held values and the reset reference are
overwritten: eigenvalue 0).

Maps over an ``(n, k_e)`` grid (:func:`arm_rho_grid`) work on the loop's *reduced* state:
the buffer's force entries are ``-k_e`` times its positions (consistent after ``d``
samples; the rest is nilpotent), the held values are overwritten, and at a period start
(impedance) the reference is dead (overwritten at the reset before it is read), so

    Phi_Y = D A_adm,r^(P_a - 1) R_r A_imp,r^(P_i)

on ``Y = [z; z_{k-d}, ..., z_{k-1}]`` (``(d + 1) nz`` states; ``R_r`` embeds ``Y`` into the
admittance state ``[z; w; buffer]``, ``D`` drops ``w``) has the nonzero eigenvalues of
``Phi``. Per stiffness the powers ``A_imp,r^j`` and ``D A_adm,r^j R_r`` are built once for
``j = 0 .. P`` (stacked products over the stiffness values), then one product and one
eigenvalue problem per n (:data:`DELAY_REDUCED` for the buffer).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from hybrid_opt.digital.arm_laws import (
    ARM_MODELS,
    ArmInputError,
    ArmPieces,
    arm_pieces,
    arm_values,
)
from hybrid_opt.digital.discretise import zoh
from hybrid_opt.models.ndof.resolve import check_dof, ke_matrix
from hybrid_opt.models.robots import ArmPlant, arm_parameters, load_urdf, panda

__all__ = ["ARM_MODELS", "ArmLoop", "arm_loop", "arm_state_names", "arm_step_matrices",
           "arm_period_map", "arm_active", "arm_rho_grid", "arm_state_size", "zoh"]

#: bytes a grid may hold at once for its power stacks
GRID_BYTES = 256 << 20


@dataclass(frozen=True, eq=False)
class ArmLoop:
    """An arm model's digital loop at fixed parameters (everything but ``k_e``, the grid):
    :class:`~hybrid_opt.digital.arm_laws.ArmPieces` and the resolved values."""

    model: str
    pieces: ArmPieces
    values: dict
    q_star: np.ndarray | None = None

    @property
    def dof(self) -> int:
        """Number of joints."""
        return self.pieces.dof

    # the 1-DOF SampledLoop's interface used by the facade and the CLI
    @property
    def ke_index(self) -> int:
        """Index of ``k_e`` among the swept parameters: 0 (it is the only one, as the stiffness
        scale ``s`` of ``k_e = s E``)."""
        return 0

    @property
    def laws(self) -> ArmLoop:
        """The loop itself (the 1-DOF ``SampledLoop`` keeps its laws apart)."""
        return self


def _arm_source(model: str, dof, params: dict, robot, urdf, q, ee, ke_cartesian, arm):
    """The arm of ``robot``/``urdf``/``arm`` as (ArmParameters or None, q*, M(q*), dg/dq)."""
    given = [x for x in (robot, urdf, arm) if x is not None]
    if len(given) > 1:
        raise ArmInputError("give one of robot, urdf and arm")
    if not given:
        for name, v in (("q", q), ("ee", ee), ("ke_cartesian", ke_cartesian)):
            if v is not None:
                raise ArmInputError(f"{name} needs robot='panda' or urdf=FILE")
        return None
    if arm is not None:
        if not isinstance(arm, ArmPlant):
            raise ArmInputError("arm must be a hybrid_opt.models.robots.ArmPlant (an arm and "
                                "its q*)")
        a, qs = arm.arm, np.array(arm.q_star, dtype=float)
        setup = arm_parameters(model, a, qs, ke_cartesian)
    else:
        if robot is not None and robot != "panda":
            raise ArmInputError(f"robot must be 'panda', got {robot!r}")
        a = panda(ee) if robot is not None else load_urdf(str(urdf), ee)
        setup = arm_parameters(model, a, q, ke_cartesian)
        qs = setup.q
    _check_limits(a, qs)
    if dof is not None and int(dof) != a.dof:
        raise ArmInputError(f"dof {dof} contradicts the arm's {a.dof} joints ({a.name}); "
                            "omit dof")
    return setup


def _check_limits(arm, q: np.ndarray) -> None:
    """A warning naming each joint of ``q`` outside the URDF's position limits."""
    lo = np.asarray(getattr(arm.model, "lowerPositionLimit", []), dtype=float)
    hi = np.asarray(getattr(arm.model, "upperPositionLimit", []), dtype=float)
    if lo.size != q.size or hi.size != q.size:
        return
    for name, v, a, b in zip(arm.joint_names, q, lo, hi, strict=True):
        if a < b and not a <= v <= b:
            warnings.warn(f"q* of joint {name} = {v:g} is outside its limits "
                          f"[{a:g}, {b:g}]", stacklevel=4)


def arm_loop(model: str, preset: str | None = None, *, dof=None, ke_shape=None, k_h=None,
             robot: str | None = None, urdf: str | None = None, q=None, ee: str | None = None,
             ke_cartesian=None, arm=None, m_hat: float | None = None, **params) -> ArmLoop:
    """Resolve an arm model's digital loop.

    Parameters
    ----------
    model : str
        One of :data:`ARM_MODELS`.
    preset, **params
        Parameter preset and overrides (N x N matrices, numbers for ``x I``); for
        ``rigid-ndof-nonlinear`` also ``M``, ``G`` (plant at ``q*``), ``M_hat``, ``G_hat``
        (the controller's model) of :func:`~hybrid_opt.digital.arm_laws.arm_values`.
    dof : int, optional
        Joints, 1..12 (default 2; an arm's own number).
    ke_shape : array, optional
        ``E`` of ``k_e = s E`` (default I; ``J^T K J`` of a Cartesian stiffness).
    k_h : array, optional
        ``N x 4N`` gain of the free reset input of the flexible models
        (``qdot_d = K_h X_i``).
    robot, urdf, q, ee, ke_cartesian
        An arm (:mod:`hybrid_opt.models.robots`): ``robot="panda"`` or a URDF file, the
        configuration ``q*``, the end-effector frame, a Cartesian stiffness ``(kx, ky, kz
        [, ...])`` whose ``J^T K J`` is ``E``. ``--q`` outside the joint limits warns.
    arm : ArmPlant, optional
        The simulator's plant of ``rigid-ndof-nonlinear`` (an arm and ``q*``).
    m_hat : float, optional
        ``rigid-ndof-nonlinear``: the controller's mass matrix is ``m_hat M(q*)``.
    """
    if model not in ARM_MODELS:
        raise ArmInputError(f"{model} is not an arm model ({', '.join(ARM_MODELS)})")
    for name in ("n", "k_e", "delta", "sample_time", "delay"):
        if name in params:
            raise ArmInputError(f"{name} is an argument of its own, not a parameter")
    params = dict(params)
    setup = _arm_source(model, dof, params, robot, urdf, q, ee, ke_cartesian, arm)
    q_star = None
    if setup is not None:
        clash = sorted(set(params) & set(setup.overrides))
        if clash:
            raise ArmInputError(f"{', '.join(clash)}: given by the arm; drop it")
        params |= setup.overrides
        params |= {k: v for k, v in setup.defaults.items() if k not in params}
        if model == "rigid-ndof-nonlinear":
            for k, v in (("M", setup.arm.mass(setup.q)),
                         ("G", setup.arm.gravity_jacobian(setup.q))):
                if k in params:
                    raise ArmInputError(f"{k}: given by the arm; drop it")
                params[k] = v
        if setup.ke_shape is not None:
            if ke_shape is not None:
                raise ArmInputError("give ke_shape or ke_cartesian, not both")
            ke_shape = setup.ke_shape
        dof = setup.dof
        q_star = setup.q
    n = check_dof(dof)
    E = np.eye(n) if ke_shape is None else ke_matrix(ke_shape, n)
    if not np.all(np.isfinite(E)) or np.linalg.eigvalsh((E + E.T) / 2).min() < \
            -1e-12 * max(1.0, float(np.abs(E).max())):
        raise ArmInputError("ke_shape must be a symmetric positive semidefinite matrix")
    if "k_e" in params:
        raise ArmInputError("k_e is an argument of its own, not a parameter")
    values = arm_values(model, n, preset, params, m_hat)
    K = None
    if k_h is not None:
        K = np.asarray(k_h, dtype=float)
        if not model.startswith("flexible") or K.shape != (n, 4 * n):
            raise ArmInputError(f"k_h must be an {n} x {4 * n} matrix (qdot_d = K_h X_i of "
                                "the flexible models)")
    return ArmLoop(model, arm_pieces(model, n, values, E, K), values, q_star)


def arm_state_names(lp: ArmLoop, delay: int) -> tuple[str, ...]:
    """Names of the loop state ``X`` (module doc).

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop.
    delay : int
        Measurement delay ``d`` in samples (the buffer holds ``d`` measurements).

    Returns
    -------
    tuple of str
        ``z``, ``w``, ``u_held``, ``F_held``, then the buffer ``y[k-d] ... y[k-1]``.
    """
    pc = lp.pieces
    n = pc.dof
    meas = list(pc.coord_names) + [f"tau_ext_{i + 1}" for i in range(n)]
    buf = [f"{m}[k-{delay - i}]" for i in range(delay) for m in meas]
    return tuple(list(pc.coord_names) + list(pc.ref_names)
                 + [f"u_held_{i + 1}" for i in range(n)]
                 + [f"F_held_{i + 1}" for i in range(n)] + buf)


def arm_state_size(lp: ArmLoop, delay: int) -> int:
    """Length of the loop state ``X`` (module doc): ``nz + nw + 2 dof + d (nz + dof)``.

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop.
    delay : int
        Measurement delay ``d`` in samples.
    """
    pc = lp.pieces
    return pc.nz + pc.nw + 2 * pc.dof + delay * (pc.nz + pc.dof)


def arm_step_matrices(lp: ArmLoop, s: float, sample_time: float, delay: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The per-sample maps ``(A_imp, R, A_adm)`` on the full state ``X`` (module doc) at
    ``k_e = s E``.

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop.
    s : float
        Stiffness scale: the environment is ``k_e = s E``.
    sample_time : float
        Sample time ``T_s`` in seconds.
    delay : int
        Measurement delay ``d`` in samples.

    Returns
    -------
    tuple of numpy.ndarray
        ``A_imp`` (an impedance sample), ``R`` (the reset then the first admittance sample)
        and ``A_adm`` (an admittance sample), each ``N x N`` with ``N``
        :func:`arm_state_size`.
    """
    pc = lp.pieces
    n, nz, nw = pc.dof, pc.nz, pc.nw
    nm = nz + n
    N = arm_state_size(lp, delay)
    iz, iw = slice(0, nz), slice(nz, nz + nw)
    iu, if_ = slice(nz + nw, nz + nw + n), slice(nz + nw + n, nz + nw + 2 * n)
    b0 = nz + nw + 2 * n
    Fz = float(s) * pc.F_z
    # the measurement used: rows giving (z_m, f_m) from X
    Mz, Mf = np.zeros((nz, N)), np.zeros((n, N))
    if delay:
        Mz[:, b0:b0 + nz] = np.eye(nz)
        Mf[:, b0 + nz:b0 + nm] = np.eye(n)
    else:
        Mz[:, iz] = np.eye(nz)
        Mf[:, iz] = Fz
    Phi, Gam = zoh(*pc.plant(s), sample_time)
    Phi_r, Gam_r = zoh(pc.A_r, pc.B_r, sample_time)
    Rw = pc.reset(s)
    out = []
    for kind in ("imp", "reset", "adm"):
        W = np.zeros((nw, N))  # the reference the law sees
        if kind == "reset":
            W = Rw @ Mz
        else:
            W[:, iw] = np.eye(nw)
        if kind == "imp":
            U = pc.L_i[0] @ Mz + pc.L_i[1] @ Mf
        else:
            U = pc.L_a[0] @ Mz + pc.L_a[1] @ W + pc.L_a[2] @ Mf
        A = np.zeros((N, N))
        A[iz] = Gam @ U
        A[iz, iz] += Phi
        A[iw] = Phi_r @ W + Gam_r @ Mf if (kind != "imp" or pc.carries_reference) else W
        A[iu] = U
        A[if_] = Mf
        if delay:
            A[b0:N - nm, b0 + nm:N] = np.eye((delay - 1) * nm)
            A[N - nm:N - n, iz] = np.eye(nz)
            A[N - n:N, iz] = Fz
        out.append(A)
    return tuple(out)


def _power(a: np.ndarray, k: int) -> np.ndarray:
    if k == 0:
        return np.eye(a.shape[-1])
    return np.linalg.matrix_power(a, k)


def arm_period_map(A_imp, R, A_adm, sch) -> np.ndarray:
    """``Phi`` of one period (module doc), by repeated squaring.

    Parameters
    ----------
    A_imp, R, A_adm : numpy.ndarray
        The per-sample maps of :func:`arm_step_matrices`.
    sch : Schedule
        The period's :class:`~hybrid_opt.digital.lifted.Schedule`: ``samples`` ``P``,
        ``impedance`` ``P_i`` and ``admittance`` ``P_a``.

    Returns
    -------
    numpy.ndarray
        ``A_adm^(P_a - 1) R A_imp^(P_i)``, or ``A_imp^P`` when ``P_a = 0``.
    """
    if sch.admittance == 0:
        return _power(A_imp, sch.samples)
    return _power(A_adm, sch.admittance - 1) @ R @ _power(A_imp, sch.impedance)


def arm_active(lp: ArmLoop, delay: int) -> np.ndarray:
    """Indices of ``z`` and the buffer (the states the spectral radius is taken over).

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop.
    delay : int
        Measurement delay ``d`` in samples.

    Returns
    -------
    numpy.ndarray
        Integer indices into the loop state ``X``.
    """
    pc = lp.pieces
    b0 = pc.nz + pc.nw + 2 * pc.dof
    return np.concatenate([np.arange(pc.nz), np.arange(b0, arm_state_size(lp, delay))])


# --------------------------------------------------------------------------------------
# grids on the reduced state
# --------------------------------------------------------------------------------------


def _reduced(lp: ArmLoop, ss: np.ndarray, sample_time: float, delay: int):
    """Stacks over the stiffness scales ``ss``: the reduced impedance step ``(K, m, m)``,
    the reset embedding ``(K, m + nw, m)`` and the admittance step ``(K, m + nw, m + nw)``
    (module doc; ``m = (d + 1) nz``, admittance state ``[z; w; buffer]``)."""
    pc = lp.pieces
    nz, nw, n = pc.nz, pc.nw, pc.dof
    K = ss.size
    m = (delay + 1) * nz
    ma = m + nw
    A = pc.A[None] + ss[:, None, None] * (pc.B_f @ pc.F_z)[None]
    Phi, Gam = zoh(A, np.broadcast_to(pc.B_u, (K, nz, n)), sample_time)
    Phi_r, Gam_r = zoh(pc.A_r, pc.B_r, sample_time)
    Fz = ss[:, None, None] * pc.F_z[None]  # (K, n, nz)
    Lz_i = pc.L_i[0][None] + pc.L_i[1][None] @ Fz  # u = Lz z_m
    Lz_a = pc.L_a[0][None] + pc.L_a[2][None] @ Fz
    Lw = pc.L_a[1]
    Rw = pc.R_0[None] + ss[:, None, None] * pc.R_1[None]  # w = Rw z_m
    GrF = Gam_r[None] @ Fz  # reference input from z_m

    def shift(T: np.ndarray, b0: int) -> None:  # the buffer: oldest first, z enters last
        for j in range(delay - 1):
            T[:, b0 + j * nz:b0 + (j + 1) * nz, b0 + (j + 1) * nz:b0 + (j + 2) * nz] = \
                np.eye(nz)
        if delay:
            T[:, b0 + (delay - 1) * nz:b0 + delay * nz, :nz] = np.eye(nz)

    def zm_cols(b0: int) -> slice:
        return slice(b0, b0 + nz) if delay else slice(0, nz)

    # impedance on Y = [z; buffer]
    Ti = np.zeros((K, m, m))
    c = zm_cols(nz)
    Ti[:, :nz, :nz] = Phi
    Ti[:, :nz, c] += Gam @ Lz_i
    shift(Ti, nz)
    # reset-then-admittance from Y to X = [z; w; buffer]
    Tr = np.zeros((K, ma, m))
    Tr[:, :nz, :nz] = Phi
    Tr[:, :nz, c] += Gam @ (Lz_a + Lw[None] @ Rw)
    Tr[:, nz:nz + nw, c] = Phi_r[None] @ Rw + GrF
    for j in range(delay - 1):
        Tr[:, nz + nw + j * nz:nz + nw + (j + 1) * nz,
           nz + (j + 1) * nz:nz + (j + 2) * nz] = np.eye(nz)
    if delay:
        Tr[:, nz + nw + (delay - 1) * nz:ma, :nz] = np.eye(nz)
    # admittance on X
    Ta = np.zeros((K, ma, ma))
    ca = zm_cols(nz + nw)
    Ta[:, :nz, :nz] = Phi
    Ta[:, :nz, ca] += Gam @ Lz_a
    Ta[:, :nz, nz:nz + nw] += Gam @ Lw[None]
    Ta[:, nz:nz + nw, nz:nz + nw] = Phi_r
    Ta[:, nz:nz + nw, ca] += GrF
    shift(Ta, nz + nw)
    return Ti, Tr, Ta


def _rho(stack: np.ndarray) -> np.ndarray:
    ok = np.isfinite(stack).all(axis=(-1, -2))
    out = np.full(stack.shape[:-2], np.inf)
    if np.any(ok):
        out[ok] = np.abs(np.linalg.eigvals(stack[ok])).max(axis=-1)
    return out


def arm_rho_grid(lp: ArmLoop, schs: list, ss: np.ndarray, sample_time: float, delay: int
                 ) -> np.ndarray:
    """``rho(Phi)`` at every schedule of ``schs`` (one per n, the same ``P``) and stiffness
    scale of ``ss``: ``(len(schs), len(ss))`` (module doc).

    Parameters
    ----------
    lp : ArmLoop
        The arm's digital loop.
    schs : list of Schedule
        The schedules, all of the same period ``P`` samples (one per switching index n).
    ss : numpy.ndarray
        1-D stiffness scales ``s`` (``k_e = s E``).
    sample_time : float
        Sample time ``T_s`` in seconds.
    delay : int
        Measurement delay ``d`` in samples.

    Returns
    -------
    numpy.ndarray
        Spectral radii of the reduced period map ``Phi_Y`` (module doc), computed in chunks
        of at most :data:`GRID_BYTES`.
    """
    pc = lp.pieces
    P = schs[0].samples
    m = (delay + 1) * pc.nz
    ma = m + pc.nw
    pas = sorted({s.admittance for s in schs})
    out = np.empty((len(schs), ss.size))
    per_k = 8 * (P + 1) * (m * m + m * m) + 8 * 4 * ma * ma
    chunk = max(1, min(ss.size, GRID_BYTES // max(per_k, 1)))
    keep = np.r_[0:pc.nz, pc.nz + pc.nw:ma]  # D: drop w
    for lo in range(0, ss.size, chunk):
        part = ss[lo:lo + chunk]
        K = part.size
        Ti, Tr, Ta = _reduced(lp, part, sample_time, delay)
        need_i = {P - pa for pa in pas}
        top_i = max(need_i)
        pow_i = {0: np.broadcast_to(np.eye(m), (K, m, m))}
        cur = pow_i[0]
        for j in range(1, top_i + 1):
            cur = Ti @ cur if j > 1 else Ti
            if j in need_i:
                pow_i[j] = cur
        # left factors D A_adm^(pa-1) Tr, for pa >= 1
        left = {}
        if any(pa >= 1 for pa in pas):
            top_a = max(pas)
            lefts = {1: Tr[:, keep]}
            Dj = None
            for j in range(1, top_a):
                Dj = Ta[:, keep] if j == 1 else Dj @ Ta
                if j + 1 in pas:
                    lefts[j + 1] = Dj @ Tr
            left = lefts
        done = {}
        for i, sch in enumerate(schs):
            pa = sch.admittance
            if pa not in done:
                if pa == 0:
                    phi = pow_i[P] if P in pow_i else np.linalg.matrix_power(Ti, P)
                else:
                    phi = left[pa] @ pow_i[P - pa]
                done[pa] = _rho(np.asarray(phi))
            out[i, lo:lo + K] = done[pa]
    return out
