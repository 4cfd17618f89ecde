"""N-DOF rigid-joint models of chapter 4; N is a parameter (``dof``).

Matrices are explicit N x N SymPy matrices of entry symbols: symmetric where the
thesis says symmetric (``M``, ``C``, ``M_theta``, ``D_theta``, ``K_theta``, ``K_p``,
``K_d``, ``k_e``; positive definite is a rule checked on numbers), general for ``G``.
The generalised external force ``J^T F_ext`` is one N-vector, ``tau_ext``.

* ``rigid-ndof-linear`` (4.1): ``M qddot + C qdot + G q = tau + tau_ext`` (4.1),
  impedance (4.3), admittance (4.5)-(4.6), spring (4.10), states
  ``(e, edot, e_d, edot_d)`` in both modes (4.16), reset by tau and dtau/dt (4.21)-(4.22).
* ``rigid-ndof-nonlinear`` (4.2): ``M(q) qddot + C(q, qdot) qdot + G(q) = tau + tau_ext``
  with M, C, G undefined functions; computed-torque impedance (4.37) and admittance
  (4.39), spring (4.44); errors relative to the solution ``r`` of (4.45):
  ``e = q - r``, ``e_d = q_d - r`` (the thesis's ``e_d = qdot - rdot`` is a typo).
  The derivation shows M(q), C, G and r drop out of the error dynamics.
"""

from __future__ import annotations

import sympy as sp

from ..model import Coord, Law, ModelSpec, Param, Reference, Reset


def geometric_mean(a, b):
    """The SPD geometric mean a # b = a^1/2 (a^-1/2 b a^-1/2)^1/2 a^1/2 (numpy arrays).

    For multiples of I it is sqrt(a b) I: the 1-DOF rule K_d = 1.4 sqrt(K_p m) of
    (2.33) generalises to K_d = 1.4 (M # K_p), symmetric positive definite.

    Parameters
    ----------
    a, b : numpy.ndarray
        Symmetric positive definite matrices of one size.
    """
    import numpy as np

    def power(m, p):
        w, v = np.linalg.eigh((m + m.T) / 2)
        return (v * w**p) @ v.T

    # (s a) # (t b) = sqrt(s t) (a # b): scaled to entries of 1, so that K_p = 1e308
    # does not overflow on the way
    sa = float(np.abs(a).max()) or 1.0
    sb = float(np.abs(b).max()) or 1.0
    a, b = np.asarray(a, dtype=float) / sa, np.asarray(b, dtype=float) / sb
    ah, aih = power(a, 0.5), power(a, -0.5)
    return (np.sqrt(sa) * np.sqrt(sb)) * (ah @ power(aih @ b @ aih, 0.5) @ ah)


MATRIX_DOC = {
    "M": ("kg", "spd", "mass matrix (4.1)", 1.0),
    "C": ("N s/m", "symmetric", "linear damping matrix of the plant (4.1)", 0.0),
    "G": ("N/m", "real", "linear stiffness matrix of the plant (4.1)", 0.0),
    "M_theta": ("kg", "spd", "desired inertia (4.2)", 1.0),
    "D_theta": ("N s/m", "spd", "desired damping (4.2), default 1.4 (M_theta # K_theta)",
                None),
    "K_theta": ("N/m", "spd", "desired stiffness (4.2)", 100.0),
    "K_p": ("N/m", "spd", "position gain (4.5)", 1e6),
    "K_d": ("N s/m", "spd", "velocity gain (4.5), default 1.4 (M # K_p) (4.1: M_d # K_p)",
            None),
    "M_d": ("kg", "spd", "inertia of the tracking-error dynamics (4.40)", 1.0),
    "k_e": ("N/m", "psd", "environment stiffness matrix (4.10)", 100.0),
}


def sym_matrix(name: str, n: int, *, symmetric: bool = True) -> sp.Matrix:
    """An N x N matrix of real entry symbols ``name_ij`` (``name_ij = name_ji`` if symmetric).

    Parameters
    ----------
    name : str
        Stem of the entry symbols.
    n : int
        Size.
    symmetric : bool
        One symbol per pair ``ij``/``ji``.
    """

    def entry(i: int, j: int) -> sp.Symbol:
        a, b = (min(i, j), max(i, j)) if symmetric else (i, j)
        return sp.Symbol(f"{name}_{a + 1}{b + 1}", real=True)

    return sp.Matrix(n, n, entry)


def vec(name: str, n: int) -> sp.Matrix:
    """The column of real symbols ``name_1 .. name_n``.

    Parameters
    ----------
    name : str
        Stem of the symbols.
    n : int
        Length.
    """
    return sp.Matrix([sp.Symbol(f"{name}_{i + 1}", real=True) for i in range(n)])


DERIVED = {
    "D_theta": lambda p: 1.4 * geometric_mean(p["M_theta"], p["K_theta"]),
    "K_d": lambda p: 1.4 * geometric_mean(p["M_d"] if "M_d" in p else p["M"], p["K_p"]),
}


def matrix_params(names: list[str], n: int, table: dict, derived: dict
                  ) -> tuple[list[Param], dict[str, sp.Matrix]]:
    """N x N matrix parameters ``names`` (symmetric unless the rule is ``"real"``).

    ``table[name] = (unit, rule, description, default)``; ``derived[name]`` computes a
    default from the other values. Returns the :class:`Param` list and the matrices.

    Parameters
    ----------
    names : list of str
        Parameter names.
    n : int
        Matrix size.
    table : dict
        Name -> ``(unit, rule, description, default)``.
    derived : dict
        Name -> the rule computing its default from the other values.
    """
    mats, params = {}, []
    for name in names:
        unit, rule, doc, default = table[name]
        mats[name] = sym_matrix(name, n, symmetric=rule != "real")
        params.append(Param(name, mats[name], unit, rule, doc + " (scalar = multiple of I)",
                            default, derived.get(name)))
    return params, mats


def _params(names: list[str], n: int) -> tuple[list[Param], dict[str, sp.Matrix]]:
    return matrix_params(names, n, MATRIX_DOC, DERIVED)


#: parameter names of each N-DOF model, in declaration order
PARAM_NAMES = {
    "rigid-ndof-linear": ["M", "C", "G", "M_theta", "D_theta", "K_theta", "K_p", "K_d", "k_e"],
    "rigid-ndof-nonlinear": ["M_theta", "D_theta", "K_theta", "K_p", "K_d", "M_d", "k_e"],
}


def ndof_params(model_id: str, dof: int) -> list[Param]:
    """The parameters of an N-DOF model (N x N matrices of entry symbols), without its laws.

    Cheap at any ``dof`` (the matrix route of :mod:`hybrid_opt.models.ndof.route` resolves them);
    the laws of :func:`rigid_ndof_linear` need symbolic inverses and are not built.

    Parameters
    ----------
    model_id : str
        ``rigid-ndof-linear`` or ``rigid-ndof-nonlinear``.
    dof : int
        Number of joints.
    """
    return _params(PARAM_NAMES[model_id], dof)[0]


def _coords(name: str, n: int, sub: str = "") -> list[Coord]:
    """Coordinates ``q_i`` (or ``q_d_i``) with velocities ``qdot_i`` (``qdot_d_i``) ..."""
    q, qd, qdd = vec(name + sub, n), vec(f"{name}dot{sub}", n), vec(f"{name}ddot{sub}", n)
    return [Coord(q[i], qd[i], qdd[i]) for i in range(n)]


def _states(n: int, plant: list[Coord], ref: list[Coord], origin: sp.Matrix,
            origin_rate: sp.Matrix) -> tuple[list, list[str]]:
    e, ed = vec("e", n), vec("edot", n)
    e_d, ed_d = vec("e_d", n), vec("edot_d", n)
    states = [(e[i], plant[i].pos - origin[i]) for i in range(n)]
    states += [(ed[i], plant[i].vel - origin_rate[i]) for i in range(n)]
    states += [(e_d[i], ref[i].pos - origin[i]) for i in range(n)]
    states += [(ed_d[i], ref[i].vel - origin_rate[i]) for i in range(n)]
    return states, [str(s) for s, _ in states]


def inverse_of(m: sp.Matrix, name: str) -> sp.Matrix:
    """``m^-1`` by SymPy (the default of the builders' ``inverse``).

    Parameters
    ----------
    m : sympy.Matrix
        Square matrix.
    name : str
        Its name (unused here; a replacement uses it to name its symbols).
    """
    return m.inv()


def rigid_ndof_linear(dof: int = 2, inverse=inverse_of) -> ModelSpec:
    """Linear N-DOF rigid joints (4.1)-(4.30).

    ``inverse(matrix, name)`` gives ``M_theta^-1``: by default SymPy's inverse; the
    simulator passes a matrix of new symbols that it binds to a numeric inverse (no
    symbolic inverse of N x N symbols, which is slow beyond N = 4).

    Parameters
    ----------
    dof : int
        Number of joints.
    inverse : callable
        ``inverse(matrix, name) -> matrix``.
    """
    n = dof
    params, P = _params(PARAM_NAMES["rigid-ndof-linear"], n)
    plant, ref = _coords("q", n), _coords("q", n, "_d")
    q = sp.Matrix([c.pos for c in plant])
    qd = sp.Matrix([c.vel for c in plant])
    qdd = sp.Matrix([c.acc for c in plant])
    q_d = sp.Matrix([c.pos for c in ref])
    qd_d = sp.Matrix([c.vel for c in ref])
    tau, tau_ext, q0 = vec("tau", n), vec("tau_ext", n), vec("q_0", n)
    M, C, G = P["M"], P["C"], P["G"]
    Mt_inv = inverse(P["M_theta"], "M_theta")
    eye = sp.eye(n)
    # (4.3) with q0 constant (4.11)
    tau_i = C * qd + G * q + M * Mt_inv * (-P["K_theta"] * (q - q0) - P["D_theta"] * qd) \
        + (M * Mt_inv - eye) * tau_ext
    tau_a = -P["K_p"] * (q - q_d) - P["K_d"] * qd + C * qd + G * q  # (4.5)
    ref_acc = Mt_inv * (tau_ext - P["D_theta"] * qd_d - P["K_theta"] * (q_d - q0))  # (4.6)
    states, names = _states(n, plant, ref, q0, sp.zeros(n, 1))
    return ModelSpec(
        id="rigid-ndof-linear",
        section="4.1",
        title=f"linear {n}-DOF rigid joints",
        params=params,
        coords=plant,
        eom=list(M * qdd + C * qd + G * q - tau - tau_ext),
        control=list(tau),
        impedance=Law("impedance", list(tau_i), carries_reference=True),  # (4.19) rows 3-4
        admittance=Law("admittance", list(tau_a)),
        reference=Reference(ref, list(ref_acc)),
        states_i=states,
        states_a=states,
        reset=Reset(("force", "force_rate")),
        environment=list(-P["k_e"] * (q - q0)),  # (4.10)
        f_ext=list(tau_ext),
        state_names={"impedance": names, "admittance": names},
        presets=("2.33", "2.34", "3.26"),
        dof=n,
    )


def rigid_ndof_nonlinear(dof: int = 2, inverse=inverse_of) -> ModelSpec:
    """Nonlinear N-DOF rigid joints with computed-torque laws (4.35)-(4.66); ``inverse`` as
    for :func:`rigid_ndof_linear`.

    Parameters
    ----------
    dof : int
        Number of joints.
    inverse : callable
        ``inverse(matrix, name) -> matrix``, as for :func:`rigid_ndof_linear`.
    """
    n = dof
    params, P = _params(PARAM_NAMES["rigid-ndof-nonlinear"], n)
    plant, ref = _coords("q", n), _coords("q", n, "_d")
    q = sp.Matrix([c.pos for c in plant])
    qd = sp.Matrix([c.vel for c in plant])
    qdd = sp.Matrix([c.acc for c in plant])
    q_d = sp.Matrix([c.pos for c in ref])
    qd_d = sp.Matrix([c.vel for c in ref])
    tau, tau_ext = vec("tau", n), vec("tau_ext", n)
    q0, q0d, q0dd, q0ddd = vec("q_0", n), vec("qdot_0", n), vec("qddot_0", n), vec("qdddot_0", n)
    r, rd, q_ext = vec("r", n), vec("rdot", n), vec("q_ext", n)
    args_q, args_qd = list(q), list(q) + list(qd)

    def fmat(name: str, args: list, symmetric: bool = True) -> sp.Matrix:
        def entry(i: int, j: int):
            a, b = (min(i, j), max(i, j)) if symmetric else (i, j)
            return sp.Function(f"{name}_{a + 1}{b + 1}")(*args)
        return sp.Matrix(n, n, entry)

    M = fmat("M", args_q)
    C = fmat("C", args_qd, symmetric=False)
    G = sp.Matrix([sp.Function(f"G_{i + 1}")(*args_q) for i in range(n)])
    Mt_inv, Md_inv = inverse(P["M_theta"], "M_theta"), inverse(P["M_d"], "M_d")
    K_t, D_t, k_e = P["K_theta"], P["D_theta"], P["k_e"]
    eye = sp.eye(n)
    ref_acc = q0dd + Mt_inv * (tau_ext - D_t * (qd_d - q0d) - K_t * (q_d - q0))  # (4.41)
    tau_i = C * qd + G + M * q0dd - M * Mt_inv * (K_t * (q - q0) + D_t * (qd - q0d)) \
        + (M * Mt_inv - eye) * tau_ext  # (4.37)
    tau_a = C * qd + G + M * ref_acc - tau_ext \
        + M * Md_inv * (-P["K_p"] * (q - q_d) - P["K_d"] * (qd - qd_d))  # (4.39)
    r_acc = q0dd + Mt_inv * (-D_t * (rd - q0d) - K_t * (r - q0) - k_e * (r - q_ext))  # (4.45)
    exo = {}
    for i in range(n):
        exo[r[i]], exo[rd[i]] = rd[i], r_acc[i]
        exo[q0[i]], exo[q0d[i]], exo[q0dd[i]] = q0d[i], q0dd[i], q0ddd[i]
    states, names = _states(n, plant, ref, r, rd)
    return ModelSpec(
        id="rigid-ndof-nonlinear",
        section="4.2",
        title=f"nonlinear {n}-DOF rigid joints, computed-torque laws",
        params=params,
        coords=plant,
        eom=list(M * qdd + C * qd + G - tau - tau_ext),  # (4.35)
        control=list(tau),
        impedance=Law("impedance", list(tau_i), carries_reference=True),  # (4.49) rows 3-4
        admittance=Law("admittance", list(tau_a)),
        reference=Reference(ref, list(ref_acc)),
        states_i=states,
        states_a=states,
        reset=Reset(("force", "force_rate")),
        environment=list(-k_e * (q - q_ext)),  # (4.44)
        f_ext=list(tau_ext),
        exogenous=exo,
        state_names={"impedance": names, "admittance": names},
        presets=("2.33", "2.34", "3.26"),
        dof=n,
        notes=["M(q), C(q, qdot), G(q), r, q_0 and q_ext cancel from the error dynamics"],
    )
