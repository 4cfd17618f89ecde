"""Shared set-up of the switching-gain designs: model context, desired behaviour, CasADi maps.

The one-period map of the switched loop with a free reset input ``edot_d`` is (3.45)-(3.48),
(5.82)-(5.85)::

    X_i(t_k + delta) = A_dis X_i(t_k) + B_dis edot_d

with ``A_dis``, ``B_dis`` from :func:`hybrid_opt.continuous.period_map.period_function`.  The
desired
one-period map ``A_d`` is

* ``rigid-1dof-pd``: ``A_d = expm(A_des delta)`` with ``A_des`` of (3.51), (3.53);
* ``flexible-1dof-pd``, ``desired="passive"``: ``A_d = expm(A_des_passive delta)``,
  (5.89)-(5.92);
* ``flexible-1dof-pd``, ``desired="rigid"``: ``A_d = diag(A_d1, 0)`` with
  ``A_d1 = expm(A_des_rigid_block delta)`` (5.99)-(5.103); only the rows ``C = [I 0]``
  (5.105) are matched.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import casadi as ca
import numpy as np

from hybrid_opt.continuous.period_map import period_function
from hybrid_opt.models.bridge import ModelFunction
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.loop import Loop, loop, model_id_of
from hybrid_opt.numerics.expm import expm
from symbolic.errors import HybridOptError

__all__ = ["DesignError", "SUPPORTED", "DESIRED_CHOICES", "Context", "context",
           "resolve_desired", "design_function", "point_matrices"]


class DesignError(HybridOptError):
    """An invalid design request (model, desired behaviour, gamma) or a gain that does not exist."""


#: model id -> (default desired, allowed desired behaviours)
SUPPORTED: dict[str, tuple[str, tuple[str, ...]]] = {
    "rigid-1dof-pd": ("rigid", ("rigid",)),
    "flexible-1dof-pd": ("passive", ("passive", "rigid", "combined")),
}
DESIRED_CHOICES = ("passive", "rigid", "combined")


#: the resolved model of a design (:class:`hybrid_opt.models.loop.Loop`; its ``p(k_e)`` sets
# ``k_e``)
Context = Loop


#: why the rigid N-DOF models of chapter 4 have no switching gain (one line each)
NO_RESET_INPUT = {
    "rigid-ndof-linear": "its reset (4.21)-(4.22) fixes e_d and edot_d by continuity of tau "
                         "and dtau/dt",
    "rigid-ndof-nonlinear": "its reset (4.64) sets q_d = q, qdot_d = qdot (continuity of tau "
                            "and all its derivatives)",
}
#: the design methods that apply to each of them
NO_GAIN_METHODS = {
    "rigid-ndof-linear": "moore-penrose (frees edot_d, keeping (4.21): "
                         "hybrid_opt.design.arms.rigid) or lyapunov (gain none)",
    "rigid-ndof-nonlinear": "lyapunov (gain none)",
}


def no_reset_input(model_id: str) -> str:
    """The one-line reason a model has no free reset input, naming what applies instead."""
    return (f"{model_id} has no free reset input: {NO_RESET_INPUT[model_id]}, so there is no "
            f"K_h (3.58) of this kind to design; for it use --method "
            f"{NO_GAIN_METHODS[model_id]}; the 1-DOF switching gains are for "
            f"{', '.join(SUPPORTED)}")


def _model_id(model) -> str:
    model_id = model_id_of(model)
    if model_id in NO_RESET_INPUT:
        raise DesignError(no_reset_input(model_id))
    if model_id not in SUPPORTED:
        raise DesignError(f"switching-gain design is implemented for {', '.join(SUPPORTED)}; "
                          f"not for {model_id}")
    return model_id


def context(model, preset: str | None, params: dict) -> Loop:
    """Resolve ``model`` at ``preset`` and ``params`` (``k_e``, ``n``, ``delta`` excluded).

    ``model`` may be a :class:`hybrid_opt.models.loop.Loop` already (then ``preset`` and
    ``params`` must be empty).

    Parameters
    ----------
    model : str, model object or Loop
        The model to design for.
    preset : str or None
        Parameter preset.
    params : dict
        Parameter overrides (``n``, ``k_e``, ``delta``, ``desired`` and ``gamma`` are
        arguments of the designs: a :class:`DesignError`).
    """
    model_id = _model_id(model)
    for name in ("n", "k_e", "delta", "desired", "gamma"):
        if name in params:
            raise DesignError(f"{name} is an argument of its own, not a model parameter")
    if isinstance(model, Loop):
        lp = loop(model, preset, **dict(params))
    else:
        lp = Loop.resolve(model_id, preset, dict(params))
    return replace(lp, values={k: float(v) for k, v in lp.values.items()})


def resolve_desired(model, desired: str | None) -> str:
    """The desired behaviour for ``model`` (None -> the model default), or a one-line error.

    Parameters
    ----------
    model : str or model object
        One of the models the designs support.
    desired : str or None
        ``"rigid"``, ``"passive"``, ``"combined"`` (where the model defines it) or None.
    """
    model_id = _model_id(model)
    default, allowed = SUPPORTED[model_id]
    if desired is None:
        return default
    if not isinstance(desired, str) or desired not in DESIRED_CHOICES:
        raise DesignError(f"desired must be one of {', '.join(DESIRED_CHOICES)} (or None for "
                          f"the model default), got {desired!r}")
    if desired not in allowed:
        raise DesignError(f"desired={desired!r} is not defined for {model_id}; choose "
                          f"{' or '.join(allowed)} (default {default}, A_des of (3.51))")
    return desired


@functools.lru_cache(maxsize=16)
def design_function(mf: ModelFunction, desired: str) -> ca.Function:
    """CasADi function ``(p, delta, n) -> (A_dis, B_dis, A_d, W)``.

    ``W`` selects the matched rows (``I``, or ``C`` of (5.105)), so that the design equation
    is ``W B_dis edot_d = W (A_d - A_dis) X_i`` (3.56), (5.94), (5.106); for
    ``desired="rigid"`` on the flexible model ``A_d = diag(A_d1, 0)`` (5.102) and
    ``W A_d = [A_d1 0]`` (the printed ``A_d1 - C A_dis`` of (5.109) is read this way).

    Parameters
    ----------
    mf : ModelFunction
        Matrices of ``rigid-1dof-pd`` or ``flexible-1dof-pd``.
    desired : {"rigid", "passive"}
        Desired behaviour (``"combined"`` is built from the two by the caller).

    Returns
    -------
    casadi.Function
        SX function with outputs ``A_dis, B_dis, A_d, W``.
    """
    p = ca.SX.sym("p", mf.fun.size1_in(0))
    delta = ca.SX.sym("delta")
    n = ca.SX.sym("n")
    A_dis, B_dis = period_function(mf)(p, delta, n)
    M = mf.call(p)
    nx = A_dis.size1()
    if mf.model_id == "rigid-1dof-pd":
        A_d = expm(M["A_des"] * delta)  # (3.53)
        W = ca.SX.eye(nx)
    elif desired == "passive":
        A_d = expm(M["A_des_passive"] * delta)  # (5.92)
        W = ca.SX.eye(nx)
    else:
        A_d1 = expm(M["A_des_rigid_block"] * delta)  # (5.103)
        k = A_d1.size1()
        A_d = ca.diagcat(A_d1, ca.SX.zeros(nx - k, nx - k))  # (5.102)
        W = M["C"]  # (5.105)
    name = f"design_{mf.model_id.replace('-', '_')}_{desired}"
    return ca.Function(name, [p, delta, n], [A_dis, B_dis, A_d, W],
                       ["p", "delta", "n"], ["A_dis", "B_dis", "A_d", "W"])


def point_matrices(ctx: Loop, desired: str, *, delta: float, n: float,
                   k_e: float) -> dict[str, np.ndarray]:
    """Float ``A_dis, B_dis, A_d, W`` at one point (inputs validated; a map that overflows,
    a huge ``delta`` times an unstable mode's growth rate, is a :class:`DesignError`).

    Parameters
    ----------
    ctx : hybrid_opt.models.loop.Loop
        The resolved loop (:func:`context`).
    desired : str
        Desired behaviour (:func:`resolve_desired`): selects ``A_d`` and ``W``.
    delta, n, k_e : float
        The design point (s, -, N/m), scalars.
    """
    validate_inputs(delta=delta, n=n, k_e=k_e)
    for name, v in (("delta", delta), ("n", n), ("k_e", k_e)):
        if np.ndim(v) != 0:
            raise DesignError(f"{name} must be a scalar for one design point")
    f = design_function(ctx.mf, desired)
    out = f(ca.DM(ctx.p(k_e)), float(delta), float(n))
    names = ("A_dis", "B_dis", "A_d", "W")
    mats = {k: np.array(v, dtype=float) for k, v in zip(names, out, strict=True)}
    if not all(np.isfinite(m).all() for m in mats.values()):
        raise DesignError(f"n={float(n):g}, k_e={float(k_e):g}: the one-period map is not "
                          f"finite (it overflows at delta={float(delta):g}); use a smaller "
                          "delta")
    return mats
