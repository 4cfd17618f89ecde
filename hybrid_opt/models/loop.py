"""The hybrid loop resolved at a preset and parameters: one object for every algorithm.

A :class:`Loop` is a model id with its compiled CasADi matrices
(:class:`hybrid_opt.models.bridge.ModelFunction`) and the parameter vector ``p0`` of the
declaration's parameters at a preset and overrides, with the two slots an algorithm sweeps
(the environment stiffness ``k_e`` of (2.1) and, for the convex model (3.23), the duty cycle
``n`` of (2.13)) known by index.  It is what :mod:`hybrid_opt.analysis.stability`, the designs in
:mod:`hybrid_opt.design` and the certificate maps evaluate the one-period map (2.28) on.

Build one with :func:`loop` (or :meth:`Loop.resolve`); the algorithms accept a model id or a
:class:`Loop` (a :class:`Loop` is already resolved: give it no preset or parameters again).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.models.bridge import ModelFunction, model_function
from hybrid_opt.models.inputs import StabilityInputError, validate_inputs
from hybrid_opt.models.ndof.resolve import KeFamily, family_function, ke_family
from symbolic.errors import HybridOptError
from symbolic.models import NDOF, check_model_id, get_derived, get_spec
from symbolic.numeric import resolve

__all__ = ["Loop", "loop", "as_loop", "model_id_of", "has_stiffness"]


def model_id_of(model) -> str:
    """The model id of ``model`` (an id, a :class:`Loop` or a derived model), checked."""
    if isinstance(model, Loop):
        return model.id
    model_id = model.id if hasattr(model, "spec") else str(model)
    check_model_id(model_id)
    return model_id


@dataclass(frozen=True, eq=False)
class Loop:
    """A model resolved at a preset and parameter overrides.

    Attributes
    ----------
    id : str
        Model id (``rigid-1dof-pd``, ...).
    mf : ModelFunction
        The model's CasADi matrices (``ModelFunction.call(p)``).
    p0 : numpy.ndarray
        Parameter vector in the order of ``mf.param_names`` (for the N-DOF models the
        single ``k_e`` slot, the rest bound in ``mf``).
    values : dict
        Resolved parameter values by name, ``k_e`` and ``n`` excluded.
    ke_index, n_index : int or None
        Index of ``k_e`` / ``n`` in ``p0`` (None: the model has no such parameter; ``n`` is
        a parameter only of the convex model (3.23)).
    family : hybrid_opt.models.ndof.resolve.KeFamily or None
        N-DOF models: the matrices as affine functions of the stiffness scale ``s``
        (``k_e = s E``), the batched fast path of :mod:`hybrid_opt.continuous.ndof_rho`; None for
        the 1-DOF models.
    """

    id: str
    mf: ModelFunction
    p0: np.ndarray
    values: dict
    ke_index: int | None
    n_index: int | None
    family: KeFamily | None = None

    @property
    def model_id(self) -> str:
        """The model id (same as :attr:`id`)."""
        return self.id

    @property
    def convex(self) -> bool:
        """True for the convex model (3.23): one LTI system with ``n`` a parameter."""
        return self.n_index is not None

    @classmethod
    def resolve(cls, model, preset: str | None = None, params: dict | None = None, *,
                dof: int | None = None, ke_shape=None) -> Loop:
        """Resolve ``model`` at ``preset`` and ``params`` (values by parameter name).

        ``dof`` is the number of joints of the N-DOF models (one-line error for a 1-DOF
        model unless 1), 1..12 through the matrix route (:mod:`hybrid_opt.models.ndof.route`).
        ``ke_shape`` (N-DOF only) makes the stiffness ``k_e ke_shape`` instead of
        ``k_e I`` (``J^T K J`` of a Cartesian stiffness, :mod:`hybrid_opt.models.robots`).
        Unknown parameter names are a one-line error of :func:`symbolic.numeric.resolve`.

        Parameters
        ----------
        model : str or model object
            Model id or object (:func:`model_id_of`).
        preset : str, optional
            Parameter preset.
        params : dict, optional
            Parameter overrides by name (``ke_shape`` may be passed here too).
        dof : int, optional
            Joints of an N-DOF model.
        ke_shape : array_like, optional
            The stiffness's shape ``E`` of an N-DOF model (``k_e E``).
        """
        model_id = model_id_of(model)
        params = dict(params or {})
        if ke_shape is None:
            ke_shape = params.pop("ke_shape", None)
        if model_id in NDOF:  # the matrix route, k_e = s ke_shape
            fam = ke_family(model_id, dof=dof, preset=preset, overrides=params,
                            ke_shape=ke_shape)
            return cls(model_id, family_function(fam), np.zeros(1), fam.values, 0, None, fam)
        if dof not in (None, 1):
            raise HybridOptError(f"model {model_id} has one degree of freedom; dof must be 1")
        if ke_shape is not None:
            raise HybridOptError(f"ke_shape is for the N-DOF models, not {model_id}")
        mf = model_function(model_id)
        spec = get_derived(model_id).spec
        values = resolve(spec, preset, params)
        p0 = np.array([float(values[p.name]) for p in spec.params])
        names = list(mf.param_names)
        ke = names.index("k_e") if "k_e" in names else None
        nn = names.index("n") if "n" in names else None
        values = {k: v for k, v in values.items() if k not in ("k_e", "n")}
        return cls(model_id, mf, p0, values, ke, nn)

    def p(self, k_e: float | None = None, n: float | None = None) -> np.ndarray:
        """A copy of ``p0`` with ``k_e`` (and, for the convex model, ``n``) set.

        Parameters
        ----------
        k_e : float, optional
            Environment stiffness (N/m); ignored for a model without one.
        n : float, optional
            Admittance fraction, a parameter of the convex model only.
        """
        out = self.p0.copy()
        if k_e is not None and self.ke_index is not None:
            out[self.ke_index] = float(k_e)
        if n is not None and self.n_index is not None:
            out[self.n_index] = float(n)
        return out

    def columns(self, n: np.ndarray, k_e: np.ndarray | None) -> np.ndarray:
        """Parameter columns (``np x M``) for the points ``(n_m, k_e_m)``.

        Parameters
        ----------
        n : numpy.ndarray
            The points' admittance fractions (used by the convex model).
        k_e : numpy.ndarray or None
            The points' stiffnesses (N/m), same length.
        """
        P = np.repeat(self.p0[:, None], n.size, axis=1)
        if self.ke_index is not None and k_e is not None:
            P[self.ke_index] = k_e
        if self.n_index is not None:
            P[self.n_index] = n
        return P

    def check(self, delta, n, k_e) -> None:
        """Validate ``delta``, ``n``, ``k_e`` (scalars or arrays) for this loop.

        Parameters
        ----------
        delta : float or array_like
            Period(s) (s), > 0.
        n : float or array_like
            Admittance fraction(s) in [0, 1].
        k_e : float or array_like or None
            Stiffness(es) (N/m), >= 0; None for a model without one.

        Raises
        ------
        hybrid_opt.continuous.period_map.StabilityInputError
            Out of range, or ``k_e`` given for a model without a stiffness (``lwr-joint``)
            or missing for one with it.
        """
        validate_inputs(delta=delta, n=n, k_e=k_e)
        if self.ke_index is None and k_e is not None:
            raise StabilityInputError(f"{self.id} has no environment stiffness; omit k_e")
        if self.ke_index is not None and k_e is None:
            raise StabilityInputError(f"{self.id} needs k_e (>= 0, N/m)")


def has_stiffness(model) -> bool:
    """Whether ``model`` has an environment stiffness ``k_e`` (every model but the
    measured-force ``lwr-joint``), read from its declaration without deriving it."""
    model_id = model_id_of(model)
    return model_id in NDOF or any(p.name == "k_e" for p in get_spec(model_id).params)


def loop(model, preset: str | None = None, **params) -> Loop:
    """The :class:`Loop` of ``model`` at ``preset`` and parameter overrides.

    ``dof=N`` selects the joints of an N-DOF model, ``ke_shape=E`` its stiffness
    ``k_e E`` (default ``E = I``); ``n``, ``k_e`` and ``delta`` are
    arguments of the algorithms, not parameters (one-line error).

    Parameters
    ----------
    model : str, model object or Loop
        Model id, :class:`symbolic.model.ModelSpec` / derived model, or a :class:`Loop`
        (returned as it is; a preset or override with one is an error).
    preset : str, optional
        Parameter preset.
    **params
        Parameter overrides by name, ``dof`` and ``ke_shape``.

    Examples
    --------
    >>> lp = loop("rigid-1dof-pd", preset="3.26")
    >>> lp.id, float(lp.p(k_e=100.0)[lp.ke_index]), lp.n_index is None
    ('rigid-1dof-pd', 100.0, True)
    """
    if isinstance(model, Loop):
        if preset is not None or params:
            raise HybridOptError(f"{model.id} is already resolved (a Loop): give the preset "
                                 "and parameters to loop() once")
        return model
    dof = params.pop("dof", None)
    ke_shape = params.pop("ke_shape", None)
    for name in ("n", "k_e", "delta"):
        if name in params:
            raise StabilityInputError(f"{name} is an argument of its own, not a parameter")
    return Loop.resolve(model, preset, params, dof=dof, ke_shape=ke_shape)


def as_loop(model, preset: str | None, params: dict) -> Loop:
    """``model`` as a :class:`Loop` (the algorithms' ``model: str | Loop`` argument).

    Parameters
    ----------
    model : str, model object or Loop
        As for :func:`loop`.
    preset : str or None
        Parameter preset.
    params : dict
        Parameter overrides.
    """
    return loop(model, preset, **dict(params))
