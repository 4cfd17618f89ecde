"""The models of the matrix route (:mod:`hybrid_opt.models.ndof.route`) and their resolution.

``ROUTES`` maps a model id to its :class:`hybrid_opt.models.ndof.route.Route`; a plug-in module
(:mod:`hybrid_opt.models.ndof.rigid`, :mod:`hybrid_opt.models.ndof.flexible`) defines its routes and
is listed here.
:func:`matrix_model` gives a model's float matrices at resolved parameters,
:func:`ke_family` the matrices as affine functions of a stiffness scale (the input of the
batched evaluator :mod:`hybrid_opt.continuous.ndof_rho`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from hybrid_opt.models.ndof.flexible import FLEXIBLE_ROUTES
from hybrid_opt.models.ndof.rigid import RIGID_ROUTES
from hybrid_opt.models.ndof.route import DerivationError, MatrixModel, Route, derive_matrices
from symbolic.errors import HybridOptError
from symbolic.model import Law, ModelSpec, Reference, Reset
from symbolic.models import MATRIX_MAX_DOF
from symbolic.numeric import resolve

__all__ = ["ROUTES", "MAX_DOF", "KeFamily", "register", "matrix_model", "ke_family",
           "parameter_spec", "ke_matrix", "check_dof", "family_function"]

#: largest number of joints of the matrix route (issue 12)
MAX_DOF = MATRIX_MAX_DOF

#: model id -> :class:`Route`
ROUTES: dict[str, Route] = {**RIGID_ROUTES, **FLEXIBLE_ROUTES}


def register(route: Route) -> Route:
    """Add ``route`` to :data:`ROUTES` (user models; the project's are listed above)."""
    ROUTES[route.model_id] = route
    return route


def _route(model_id: str) -> Route:
    if model_id not in ROUTES:
        raise HybridOptError(f"model {model_id!r} has no matrix route; models with one: "
                             f"{', '.join(ROUTES)}")
    return ROUTES[model_id]


def check_dof(dof) -> int:
    """``dof`` as an int in 1..MAX_DOF (default 2), or a one-line error."""
    if dof is None:
        return 2
    if isinstance(dof, bool) or not float(dof).is_integer():
        raise HybridOptError(f"dof must be an integer in 1..{MAX_DOF}, got {dof!r}")
    d = int(dof)
    if not 1 <= d <= MAX_DOF:
        raise HybridOptError(f"dof must be an integer in 1..{MAX_DOF}, got {d}")
    return d


@functools.lru_cache(maxsize=64)
def _params_of(model_id: str, dof: int) -> tuple:
    return tuple(_route(model_id).params(dof))  # SymPy entry symbols: built once per N


def parameter_spec(model_id: str, dof: int) -> ModelSpec:
    """A :class:`ModelSpec` holding only the parameters (for :func:`resolve`).

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    """
    r = _route(model_id)
    return ModelSpec(id=model_id, section=r.section, title=r.title,
                     params=list(_params_of(model_id, dof)),
                     coords=[], eom=[], control=[], impedance=Law("impedance", []),
                     admittance=Law("admittance", []), reference=Reference([], []),
                     states_i=[], states_a=[], reset=Reset(()), dof=dof)


def ke_matrix(k_e, dof: int) -> np.ndarray:
    """``k_e`` (number, N diagonal values or N x N) as an N x N matrix.

    Parameters
    ----------
    k_e : float, sequence or array_like
        A number (``k_e I``), ``N`` diagonal values or an ``N x N`` matrix (N/m).
    dof : int
        ``N``.
    """
    a = np.asarray(k_e, dtype=float)
    if a.ndim == 0:
        return float(a) * np.eye(dof)
    if a.shape == (dof,):
        return np.diag(a)
    if a.shape != (dof, dof):
        raise HybridOptError(f"k_e must be a number, {dof} values or a {dof}x{dof} matrix, "
                             f"got shape {a.shape}")
    return a


def _resolved(model_id, dof, preset, overrides, k_e):
    dof = check_dof(dof)
    spec = parameter_spec(model_id, dof)
    over = dict(overrides or {})
    if k_e is not None:
        over["k_e"] = ke_matrix(k_e, dof)
    return dof, resolve(spec, preset, over)


def _derive_at(model_id: str, dof: int, values: dict) -> tuple[dict[str, np.ndarray], bool]:
    r = _route(model_id)
    if r.draws <= 1:
        return derive_matrices(r.declare(values, dof, None)), True
    runs = [derive_matrices(r.declare(values, dof, d)) for d in range(r.draws)]
    for other in runs[1:]:
        for k, v in runs[0].items():
            scale = 1.0 + float(np.abs(v).max(initial=0.0))
            if np.abs(other[k] - v).max(initial=0.0) > 1e-9 * scale:
                raise DerivationError(f"{model_id}: {k} depends on the plant's unknown "
                                      "functions, which must cancel (4.45)")
    return runs[0], True


def matrix_model(model_id: str, *, dof: int | None = None, preset: str | None = None,
                 overrides: dict | None = None, k_e=None) -> MatrixModel:
    """The model's matrices at resolved parameters (``k_e`` overrides the parameter).

    Parameters
    ----------
    model_id : str
        A model with a matrix route (``rigid-ndof-linear``, ``rigid-ndof-nonlinear`` ...).
    dof : int, optional
        Number of joints, 1..:data:`MAX_DOF` (default 2).
    preset, overrides
        As for :func:`symbolic.numeric.resolve`.
    k_e : float, sequence or array, optional
        Environment stiffness: ``k_e I``, a diagonal or an N x N PSD matrix.

    Returns
    -------
    MatrixModel
    """
    dof, values = _resolved(model_id, dof, preset, overrides, k_e)
    try:
        with np.errstate(all="ignore"):
            mats, exact = _derive_at(model_id, dof, values)
    except np.linalg.LinAlgError as exc:  # parameters near the float range's end
        raise DerivationError(f"{model_id}: the parameters overflow double precision in the "
                              f"derivation ({exc}); give smaller values") from None
    bad = [k for k, v in mats.items() if not np.all(np.isfinite(v))]
    if bad:
        raise DerivationError(f"{model_id}: {', '.join(bad)} overflow double precision (inf "
                              "or nan entries); give smaller parameter values")
    r = _route(model_id)
    spec = r.declare(values, dof, 0 if r.draws > 1 else None)
    return MatrixModel(model_id, dof, values, mats, spec.state_names, exact, list(r.notes))


@dataclass(frozen=True, eq=False)
class KeFamily:
    """A model's matrices as affine functions of a scalar stiffness: ``k_e = s E``.

    ``at(s)`` gives ``base + s slope`` for every matrix; :meth:`stack` for an array of s
    returns ``(len(s), rows, cols)`` stacks.
    """

    model_id: str
    dof: int
    values: dict[str, object]
    shape: np.ndarray
    base: dict[str, np.ndarray]
    slope: dict[str, np.ndarray]
    state_names: dict[str, list[str]]

    def has(self, name: str) -> bool:
        """Whether the family holds the matrix ``name``."""
        return name in self.base

    def at(self, s: float) -> dict[str, np.ndarray]:
        """Every matrix at stiffness scale ``s`` (``k_e = s E``): ``base + s slope``."""
        return {k: self.base[k] + float(s) * self.slope[k] for k in self.base}

    def stack(self, name: str, s: np.ndarray) -> np.ndarray:
        """The matrix ``name`` at each scale of ``s``, stacked ``(len(s), rows, cols)``.

        Parameters
        ----------
        name : str
            Matrix name (``A_i``, ...).
        s : array_like
            Stiffness scales.

        Returns
        -------
        numpy.ndarray
        """
        s = np.asarray(s, dtype=float).reshape(-1, 1, 1)
        return self.base[name][None] + s * self.slope[name][None]


def ke_family(model_id: str, *, dof: int | None = None, preset: str | None = None,
              overrides: dict | None = None, ke_shape=None) -> KeFamily:
    """The matrices as affine functions of ``s`` with ``k_e = s E`` (default ``E = I``).

    Derived at ``s = 0`` and ``s = 1e3``; the affine form is checked at ``s = 1e6``.
    A ``k_e`` entry of ``overrides`` is ignored (``s`` is the stiffness axis).

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int, optional
        Number of joints.
    preset : str, optional
        Parameter preset.
    overrides : dict, optional
        Parameter overrides (a ``k_e`` entry is ignored).
    ke_shape : array_like, optional
        ``E`` (default the identity).

    Raises
    ------
    DerivationError
        If a matrix is not affine in ``s``.
    """
    dof = check_dof(dof)
    E = np.eye(dof) if ke_shape is None else ke_matrix(ke_shape, dof)
    over = {k: v for k, v in (overrides or {}).items() if k != "k_e"}
    got = {}
    values = None
    lo, hi, far = 0.0, 1e3, 1e6
    for s in (lo, hi, far):
        _, values = _resolved(model_id, dof, preset, over, s * E)
        got[s], _ = _derive_at(model_id, dof, values)
    base = got[lo]
    slope = {k: (got[hi][k] - base[k]) / hi for k in base}
    for k in base:
        pred = base[k] + far * slope[k]
        scale = max(np.abs(got[far][k]).max(), np.abs(got[hi][k]).max(), 1.0)
        if np.abs(pred - got[far][k]).max(initial=0.0) > 1e-8 * scale:
            raise DerivationError(f"{model_id}: {k} is not affine in k_e")
    r = _route(model_id)
    names = r.declare(values, dof, 0 if r.draws > 1 else None).state_names
    values = {k: v for k, v in values.items() if k != "k_e"}
    return KeFamily(model_id, dof, values, E, base, slope, names)


def family_function(fam: KeFamily):
    """The family as a :class:`hybrid_opt.models.bridge.ModelFunction` of ``(k_e,)`` (affine DM).

    For code written against model functions (CasADi period maps, designs) at small N;
    the batched functions above are the fast path.
    """
    import casadi as ca

    from hybrid_opt.models.bridge import ModelFunction

    ke = ca.SX.sym("p", 1)
    names = tuple(fam.base)
    outs = [ca.DM(fam.base[k]) + ke[0] * ca.DM(fam.slope[k]) for k in names]
    fun = ca.Function("mats_" + fam.model_id.replace("-", "_"), [ke], outs, ["p"],
                      list(names))
    return ModelFunction(fam.model_id, fun, ("k_e",), names,
                         {k: v.shape for k, v in fam.base.items()})
