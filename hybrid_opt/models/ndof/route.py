"""The matrix route: N-DOF closed-loop matrices by linear algebra on the laws
(docs/architecture.rst, Numerics).

The symbolic engine (:mod:`symbolic.engine`) derives a model's matrices in SymPy; for the
N-DOF models that means symbolic inverses of N x N matrices of symbols and SX-expanded
matrix exponentials, whose cost explodes with N.  This module derives the same matrices
*at numeric parameter values*: the laws are declared as numpy functions of signal blocks
(N-vectors ``q``, ``qdot``, ``q_d`` ...), every one of them affine in the signals, and the
engine takes their Jacobians by evaluating them on a batch of unit vectors (one column per
scalar signal, so a product ``M @ q`` costs ``N^2`` per column and a Jacobian ``O(N^3)``).
Nothing is typed in: the steps are those of :mod:`symbolic.engine` (law substituted into
the equations of motion, solved for the accelerations; time derivative of each state
re-expressed in the states; continuity of the driven accelerations, and of their rates, at
the impedance -> admittance switch solved for the reference states), each checked on the
way (affinity at a random point; the flow independent of the exogenous signals and of
signals the state vector does not hold; the origin an equilibrium).

Interface
---------
For model plug-ins: the rigid N-DOF models in :mod:`hybrid_opt.models.ndof.rigid`, the
flexible-joint arm in :mod:`hybrid_opt.models.ndof.flexible`, the URDF front end.

* This module is the engine: :class:`MatrixSpec` (a declaration at numeric values),
  :func:`derive_matrices`, :func:`mode_matrices` (one mode alone, for desired
  behaviours) and :class:`Route` (a plug-in: ``params(dof)`` gives the
  :class:`symbolic.model.Param` list, resolved by :func:`symbolic.numeric.resolve`;
  ``declare(values, dof, draw)`` the :class:`MatrixSpec` at resolved values, where
  ``values["k_e"]`` is the N x N joint stiffness matrix and ``draw`` seeds the values of
  unknown functions such as M(q) of the nonlinear model, which must cancel: the route
  derives with ``Route.draws`` draws and compares).
* :mod:`hybrid_opt.models.ndof.resolve` holds the registry ``ROUTES`` (a plug-in module defines
  its :class:`Route` s and is imported there, as ``symbolic.models`` lists the symbolic
  ones) and the resolution:
* :func:`hybrid_opt.models.ndof.resolve.matrix_model` ``(model_id, dof=, preset=, overrides=,
  k_e=)`` resolves the parameters and returns a :class:`MatrixModel`: ``matrices``
  (``A_i``, ``A_a``,
  ``S_ai``, ``S_ia``, and where they exist ``B_i``, ``B_a``, ``B_ai``, ``K_ai``, the
  desired ``A_des`` / ``B_des`` ...) as float arrays, ``values``, ``state_names(mode)``.
  ``k_e`` may be a number (``k_e I``), N diagonal values or an N x N PSD matrix (a
  URDF's ``J^T K J``).
* :func:`hybrid_opt.models.ndof.resolve.ke_family` ``(model_id, ..., ke_shape=E)``: the
  matrices as affine functions of a scalar stiffness ``s`` with ``k_e = s E`` (``E = I``
  by default): a ``KeFamily`` with ``base + s * slope`` (checked at a third value), the
  input of the batched evaluator :mod:`hybrid_opt.continuous.ndof_rho` (rho, A_dis over (n, k_e)
  grids).

Every function of a :class:`MatrixSpec` receives a :class:`dict` of blocks, each an array
``(size, K)`` (K columns evaluated at once) and returns one ``(size, K)`` array; write them
with ``@`` and ``+`` only (no in-place updates of the inputs).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from symbolic.engine import DerivationError
from symbolic.model import Param, Reset

__all__ = [
    "Block",
    "MatrixSpec",
    "MatrixModel",
    "Route",
    "DerivationError",
    "derive_matrices",
    "mode_matrices",
]

Sig = dict[str, np.ndarray]
Fun = Callable[[Sig], np.ndarray]


@dataclass(frozen=True)
class Block:
    """A coordinate block: position, velocity and acceleration names, and its size."""

    pos: str
    vel: str
    acc: str
    size: int


@dataclass(frozen=True)
class MatrixSpec:
    """A switched impedance/admittance model at numeric parameter values, in blocks.

    Attributes
    ----------
    model_id : str
    coords : tuple of Block
        Plant coordinates (``q``; ``q`` and ``theta`` for a flexible joint).
    reference : tuple of Block
        Admittance reference coordinates (``q_d``).
    control : (str, int)
        Name and size of the control input (``tau``).
    f_ext : (str, int)
        Name and size of the external force (``tau_ext``).
    eom : callable
        Residual of the equations of motion, affine in the accelerations, the control and
        the force (``M qddot + C qdot + G q - tau - tau_ext``).
    impedance, admittance : callable
        The control laws (the force block is available to them).
    reference_accel : callable
        Accelerations of the reference coordinates, stacked in the order of ``reference``.
    states_i, states_a : tuple of (str, callable)
        The state blocks of each mode with their definitions (``e = q - q_0`` ...).
    state_names : dict
        Scalar state names per mode (``impedance``, ``admittance``).
    environment : callable or None
        The force of the environment (``-k_e (q - q_0)``); None: a measured input
        (``B_i``, ``B_a``, ``K_ai`` are then derived).
    exogenous : dict
        Exogenous blocks (trajectories, constants) -> (size, rate function).
    aux : dict
        Auxiliary signals -> function, evaluated in order before anything else.
    reset : symbolic.model.Reset
        Conditions (``force``, ``force_rate``); ``free`` and ``zero`` name state blocks.
    carries_reference : bool
        The reference ODE also runs in the impedance mode (4.19).
    model_eom : callable or None
        The controller's model of the plant for the reset's rate condition (estimates).
    desired : callable or None
        ``desired(spec) -> {name: MatrixSpec-free matrices}`` extra matrices (``A_des``).
    """

    model_id: str
    coords: tuple[Block, ...]
    reference: tuple[Block, ...]
    control: tuple[str, int]
    f_ext: tuple[str, int]
    eom: Fun
    impedance: Fun
    admittance: Fun
    reference_accel: Fun
    states_i: tuple[tuple[str, Fun], ...]
    states_a: tuple[tuple[str, Fun], ...]
    state_names: dict[str, list[str]]
    environment: Fun | None = None
    exogenous: dict[str, tuple[int, Fun]] = field(default_factory=dict)
    aux: dict[str, Fun] = field(default_factory=dict)
    reset: Reset = Reset(("force",))
    carries_reference: bool = False
    model_eom: Fun | None = None
    desired: Callable[[MatrixSpec], dict[str, np.ndarray]] | None = None


@dataclass
class MatrixModel:
    """Float closed-loop matrices of a model at one parameter point (the route's output)."""

    model_id: str
    dof: int
    values: dict[str, object]
    matrices: dict[str, np.ndarray]
    names: dict[str, list[str]]
    exact: bool = True
    notes: list[str] = field(default_factory=list)

    @property
    def states(self) -> dict[str, list[str]]:
        """Mode -> scalar state names (as :attr:`symbolic.model.DerivedModel.states`)."""
        return self.names

    def state_names(self, mode: str) -> list[str]:
        """The state names of ``mode`` (``impedance``, ``admittance``)."""
        return self.names[mode]


# ------------------------------------------------------------------ affine algebra
def _tol(J: np.ndarray) -> float:
    return 1e-9 * (1.0 + float(np.abs(J).max(initial=0.0)))


class _Layout:
    """Names and sizes of stacked blocks; splits a (S, K) array into a block dict."""

    def __init__(self, blocks: list[tuple[str, int]]) -> None:
        self.blocks = list(blocks)
        self.offset: dict[str, slice] = {}
        s = 0
        for name, size in self.blocks:
            self.offset[name] = slice(s, s + size)
            s += size
        self.size = s

    def split(self, Z: np.ndarray) -> Sig:
        return {name: Z[sl] for name, sl in self.offset.items()}

    def cols(self, names) -> np.ndarray:
        return np.concatenate([np.arange(self.size)[self.offset[n]] for n in names]
                              ).astype(int) if names else np.zeros(0, dtype=int)


def _affine(fun: Callable[[np.ndarray], np.ndarray], size: int, what: str,
            seed: int = 20261217) -> tuple[np.ndarray, np.ndarray]:
    """(J, c) with ``fun(z) = J z + c``, from unit columns; affinity checked at a random z."""
    Z = np.concatenate([np.zeros((size, 1)), np.eye(size)], axis=1)
    out = np.asarray(fun(Z), dtype=float)
    c = out[:, 0].copy()
    J = out[:, 1:] - c[:, None]
    z = np.random.default_rng(seed).standard_normal((size, 1))
    got = np.asarray(fun(z), dtype=float)[:, 0]
    want = J @ z[:, 0] + c
    if np.abs(got - want).max(initial=0.0) > 1e-8 * (1.0 + np.abs(J).sum(axis=1).max()):
        raise DerivationError(f"{what} is not affine in the signals")
    return J, c


class _Engine:
    """The derivation steps of :mod:`symbolic.engine` on numeric blocks."""

    def __init__(self, spec: MatrixSpec) -> None:
        self.spec = spec
        sig = []
        for b in spec.coords:
            sig += [(b.pos, b.size), (b.vel, b.size)]
        for b in spec.reference:
            sig += [(b.pos, b.size), (b.vel, b.size)]
        sig += [(k, s) for k, (s, _) in spec.exogenous.items()]
        self.measured = spec.environment is None
        if self.measured:
            sig.append(spec.f_ext)
        self.sig = _Layout(sig)
        self.plant_names = [n for b in spec.coords for n in (b.pos, b.vel)]
        self.ref_names = [n for b in spec.reference for n in (b.pos, b.vel)]
        self.exo_names = list(spec.exogenous)
        self.acc = _Layout([(b.acc, b.size) for b in spec.coords])
        self._jacc: dict[int, np.ndarray] = {}

    # signals -> accelerations under a law
    def _signals(self, Z: np.ndarray) -> Sig:
        s = dict(self.sig.split(Z))
        for name, f in self.spec.aux.items():
            s[name] = f(s)
        if not self.measured:
            s[self.spec.f_ext[0]] = self.spec.environment(s)
        return s

    def _eom_jacobian(self, eom: Fun) -> np.ndarray:
        key = id(eom)
        if key not in self._jacc:
            A = self.acc.size
            s = self._signals(np.zeros((self.sig.size, A + 1)))
            s[self.spec.control[0]] = np.zeros((self.spec.control[1], A + 1))
            acc = np.concatenate([np.zeros((A, 1)), np.eye(A)], axis=1)
            s |= self.acc.split(acc)
            r = eom(s)
            J = r[:, 1:] - r[:, :1]
            if J.shape[0] != A:
                raise DerivationError(f"{self.spec.model_id}: {J.shape[0]} equations of "
                                      f"motion for {A} accelerations")
            self._jacc[key] = J
        return self._jacc[key]

    def accelerations(self, law: Fun, Z: np.ndarray, eom: Fun | None = None) -> np.ndarray:
        """Plant accelerations (stacked) at signal columns ``Z`` under ``law``."""
        eom = self.spec.eom if eom is None else eom
        s = self._signals(Z)
        s[self.spec.control[0]] = law(s)
        K = Z.shape[1]
        s |= self.acc.split(np.zeros((self.acc.size, K)))
        r0 = eom(s)
        return -np.linalg.solve(self._eom_jacobian(eom), r0)

    def rates(self, law: Fun, Z: np.ndarray, with_reference: bool,
              eom: Fun | None = None) -> np.ndarray:
        """Time derivative of every signal column along the flow of ``law``."""
        s = self._signals(Z)
        acc = self.acc.split(self.accelerations(law, Z, eom))
        out = np.zeros_like(Z)
        o = self.sig.offset
        for b in self.spec.coords:
            out[o[b.pos]] = s[b.vel]
            out[o[b.vel]] = acc[b.acc]
        if with_reference:
            ra = self.spec.reference_accel(s)
            i = 0
            for b in self.spec.reference:
                out[o[b.pos]] = s[b.vel]
                out[o[b.vel]] = ra[i:i + b.size]
                i += b.size
        for name, (_, rate) in self.spec.exogenous.items():
            out[o[name]] = rate(s)
        return out

    # states
    def state_map(self, states) -> tuple[_Layout, np.ndarray, list[str]]:
        """(state layout, D with X = D z, names of the signals the states solve for)."""
        lay = _Layout([(name, self._size(f)) for name, f in states])

        def defs(Z):
            s = self._signals(Z)
            return np.concatenate([f(s) for _, f in states])

        D, c = _affine(defs, self.sig.size, f"{self.spec.model_id}: the state definitions")
        if np.abs(c).max(initial=0.0) > 0:
            raise DerivationError(f"{self.spec.model_id}: state definitions with a constant")
        tol = _tol(D)
        solved = [n for n, _ in self.sig.blocks if n not in self.exo_names
                  and not (self.measured and n == self.spec.f_ext[0])
                  and np.abs(D[:, self.sig.offset[n]]).max() > tol]
        return lay, D, solved

    def _size(self, f: Fun) -> int:
        return int(np.asarray(f(self._signals(np.zeros((self.sig.size, 1))))).shape[0])

    def inverse(self, D: np.ndarray, solved: list[str]) -> Callable[[np.ndarray, np.ndarray],
                                                                     np.ndarray]:
        """Signals from (states X, the other signals R): solves ``X = D z`` for ``solved``."""
        cu = self.sig.cols(solved)
        rest = np.setdiff1d(np.arange(self.sig.size), cu)
        Du, Dr = D[:, cu], D[:, rest]
        if Du.shape[0] != Du.shape[1]:
            raise DerivationError(f"{self.spec.model_id}: {Du.shape[0]} states for "
                                  f"{Du.shape[1]} signals")
        Dinv = np.linalg.inv(Du)

        def sig_of(X: np.ndarray, R: np.ndarray) -> np.ndarray:
            Z = np.zeros((self.sig.size, X.shape[1]))
            Z[rest] = R
            Z[cu] = Dinv @ (X - Dr @ R)
            return Z

        return sig_of, rest

    def mode(self, law: Fun, states, with_reference: bool):
        """(A, B) of one mode, ``Xdot = A X + B F_ext``, with the checks of the engine."""
        lay, D, solved = self.state_map(states)
        sig_of, rest = self.inverse(D, solved)
        nx = lay.size

        def xdot(W: np.ndarray) -> np.ndarray:
            Z = sig_of(W[:nx], W[nx:])
            return D @ self.rates(law, Z, with_reference)

        J, c = _affine(xdot, nx + rest.size, f"{self.spec.model_id}: the {law.__name__} flow")
        A, R = J[:, :nx], J[:, nx:]
        tol = _tol(J)
        names = [self._name_of(i) for i in rest]
        f_name = self.spec.f_ext[0]
        B = None
        for j, nm in enumerate(names):
            if self.measured and nm == f_name:
                continue
            if np.abs(R[:, j]).max() > tol:
                kind = "exogenous signal" if nm in self.exo_names else "signal"
                raise DerivationError(f"{self.spec.model_id}: the {law.__name__} flow depends "
                                      f"on the {kind} {nm}, which the state vector does not "
                                      "hold")
        if np.abs(c).max(initial=0.0) > tol:
            raise DerivationError(f"{self.spec.model_id}: the origin of the error states is "
                                  "not an equilibrium")
        if self.measured:
            cols = [j for j, nm in enumerate(names) if nm == f_name]
            B = R[:, cols]
        return A, B, lay, D, solved

    def _name_of(self, col: int) -> str:
        for name, sl in self.sig.offset.items():
            if sl.start <= col < sl.stop:
                return name
        raise IndexError(col)

    def driven_rows(self) -> np.ndarray:
        """Acceleration rows the control input enters (continuity is imposed on them)."""
        spec = self.spec
        A = self.acc.size
        m = spec.control[1]
        s = self._signals(np.zeros((self.sig.size, m + 1)))
        s[spec.control[0]] = np.concatenate([np.zeros((m, 1)), np.eye(m)], axis=1)
        s |= self.acc.split(np.zeros((A, m + 1)))
        r = spec.eom(s)
        du = -np.linalg.solve(self._eom_jacobian(spec.eom), r[:, 1:] - r[:, :1])
        rows = np.flatnonzero(np.abs(du).max(axis=1) > _tol(du))
        if rows.size != m:
            raise DerivationError(f"{spec.model_id}: {m} inputs drive {rows.size} "
                                  "accelerations")
        return rows


def derive_matrices(spec: MatrixSpec) -> dict[str, np.ndarray]:
    """Every closed-loop matrix and reset map of ``spec`` (numeric, see the module doc).

    Returns
    -------
    dict
        ``A_i``, ``A_a``, ``S_ai``, ``S_ia`` and, where they exist, ``B_i``, ``B_a``
        (measured force), ``B_ai`` (free reset states), ``K_ai``, and ``spec.desired``'s.
    """
    eng = _Engine(spec)
    imp, adm = spec.impedance, spec.admittance
    A_i, B_i, lay_i, D_i, sol_i = eng.mode(imp, spec.states_i, spec.carries_reference)
    A_a, B_a, lay_a, D_a, sol_a = eng.mode(adm, spec.states_a, True)
    mats = {"A_i": A_i, "A_a": A_a}
    if eng.measured:
        mats["B_i"], mats["B_a"] = B_i, B_a
    mats.update(_reset(eng, lay_i, D_i, sol_i, lay_a, D_a, sol_a))
    if spec.desired is not None:
        mats.update(spec.desired(spec))
    return mats


def _reset(eng: _Engine, lay_i, D_i, sol_i, lay_a, D_a, sol_a) -> dict[str, np.ndarray]:
    """S_ai (B_ai, K_ai) from the continuity conditions (4.21)-(4.22); S_ia keeps states."""
    spec = eng.spec
    tol = _tol(D_a)
    ref_cols = eng.sig.cols(eng.ref_names)
    reset_blocks = [n for n, sl in lay_a.offset.items()
                    if ref_cols.size and np.abs(D_a[sl][:, ref_cols]).max() > tol]
    xi = [n for n, _ in lay_i.blocks]
    xa = [n for n, _ in lay_a.blocks]
    for n in xa:
        if n not in xi and n not in reset_blocks:
            raise DerivationError(f"{spec.model_id}: admittance state {n} is neither kept "
                                  "nor reset")
    free, zero = list(spec.reset.free), list(spec.reset.zero)
    unknown = [n for n in reset_blocks if n not in free and n not in zero]
    plant = [n for n in xi if n not in reset_blocks]
    inputs = [spec.f_ext] if eng.measured else []
    exo = [(k, s) for k, (s, _) in spec.exogenous.items()]
    size = dict(lay_a.blocks) | dict(lay_i.blocks)
    pre = [("pre_" + n, size[n]) for n in xi if n in reset_blocks]
    Zl = _Layout([(n, size[n]) for n in plant] + [(n, size[n]) for n in reset_blocks]
                 + inputs + exo + pre)
    si, rest_i = eng.inverse(D_i, sol_i)
    sa, rest_a = eng.inverse(D_a, sol_a)
    rest_names = [eng._name_of(i) for i in range(eng.sig.size)]
    driven = eng.driven_rows()
    model = spec.model_eom

    def others(Zs: Sig, rest: np.ndarray, K: int) -> np.ndarray:
        """The signals a state map does not solve for (exogenous, measured force; 0 else)."""
        R = np.zeros((rest.size, K))
        for j, i in enumerate(rest):
            nm = rest_names[i]
            if nm in Zs:
                R[j] = Zs[nm][i - eng.sig.offset[nm].start]
        return R

    def cond(Z: np.ndarray) -> np.ndarray:
        Zs = Zl.split(Z)
        Xi = np.concatenate([Zs[n] if n in plant else Zs["pre_" + n] for n in xi])
        Xa = np.concatenate([np.zeros_like(Zs[n]) if n in zero else Zs[n] for n in xa])
        zi = si(Xi, others(Zs, rest_i, Z.shape[1]))
        za = sa(Xa, others(Zs, rest_a, Z.shape[1]))
        out = []
        if "force" in spec.reset.conditions:
            out.append(eng.accelerations(spec.admittance, za)[driven]
                       - eng.accelerations(spec.impedance, zi)[driven])
        if "force_rate" in spec.reset.conditions:
            out.append(_acc_rate(eng, spec.admittance, za, True, model)[driven]
                       - _acc_rate(eng, spec.impedance, zi, False, model)[driven])
        return np.concatenate(out)

    J, c = _affine(cond, Zl.size, f"{spec.model_id}: the continuity conditions")
    tol = _tol(J)
    if np.abs(c).max(initial=0.0) > tol:
        raise DerivationError(f"{spec.model_id}: the continuity conditions do not hold at "
                              "the origin")
    for name, _ in exo + pre:
        if np.abs(J[:, Zl.offset[name]]).max() > tol:
            raise DerivationError(f"{spec.model_id}: the continuity conditions depend on "
                                  f"{name.removeprefix('pre_')}")
    cz = J[:, Zl.cols(unknown)]
    if cz.shape[0] != cz.shape[1]:
        raise DerivationError(f"{spec.model_id}: {cz.shape[0]} continuity conditions for "
                              f"{cz.shape[1]} reset states")
    rest = plant + free + [n for n, _ in inputs]
    sol = -np.linalg.solve(cz, J[:, Zl.cols(rest)])  # unknown = sol @ rest
    rl = _Layout([(n, size[n] if n in size else spec.f_ext[1]) for n in rest])
    ul = _Layout([(n, size[n]) for n in unknown])
    post = []  # rows of Xa in terms of rest
    for n in xa:
        rows = np.zeros((size[n], rl.size))
        if n in unknown:
            rows = sol[ul.offset[n]]
        elif n not in zero:
            rows[:, rl.offset[n]] = np.eye(size[n])
        post.append(rows)
    P = np.concatenate(post)
    out = {}
    S_ai = np.zeros((lay_a.size, lay_i.size))
    for n in plant:
        S_ai[:, lay_i.offset[n]] = P[:, rl.offset[n]]
    out["S_ai"] = S_ai
    if free:
        out["B_ai"] = P[:, rl.cols(free)]
    if inputs:
        out["K_ai"] = P[:, rl.cols([spec.f_ext[0]])]
    S_ia = np.zeros((lay_i.size, lay_a.size))
    for n in xi:
        if n not in lay_a.offset:
            raise DerivationError(f"{spec.model_id}: admittance states lack {n} for S_ia")
        S_ia[lay_i.offset[n], lay_a.offset[n]] = np.eye(size[n])
    out["S_ia"] = S_ia
    return out


def mode_matrices(spec: MatrixSpec, mode: str = "impedance") -> tuple[np.ndarray,
                                                                      np.ndarray | None]:
    """(A, B) of one mode of ``spec`` alone (a desired impedance written as a plant whose
    "impedance" law is no control, for ``A_des`` / ``B_des``).

    Parameters
    ----------
    spec : MatrixSpec
        The declared model.
    mode : {"impedance", "admittance"}
        Which mode.
    """
    eng = _Engine(spec)
    if mode == "impedance":
        A, B, *_ = eng.mode(spec.impedance, spec.states_i, spec.carries_reference)
    else:
        A, B, *_ = eng.mode(spec.admittance, spec.states_a, True)
    return A, B


def _acc_rate(eng: _Engine, law: Fun, Z: np.ndarray, with_reference: bool,
              model: Fun | None) -> np.ndarray:
    """d/dt of the accelerations (the controller's model where given) along its flow."""
    def acc(W):
        return eng.accelerations(law, W, model)

    Ja, _ = _affine(acc, eng.sig.size, f"{eng.spec.model_id}: the accelerations")
    return Ja @ eng.rates(law, Z, with_reference, model)


@dataclass(frozen=True)
class Route:
    """A model's plug-in: its parameters and its declaration at numeric values.

    ``declare(values, dof, draw)`` returns a :class:`MatrixSpec`; ``draw`` is an integer
    seeding the values of functions that must cancel (``None`` where there are none);
    ``draws`` is how many different draws the engine compares (1: none to compare).
    """

    model_id: str
    params: Callable[[int], list[Param]]
    declare: Callable[[dict, int, int | None], MatrixSpec]
    section: str = ""
    title: str = ""
    draws: int = 1
    notes: tuple[str, ...] = ()
