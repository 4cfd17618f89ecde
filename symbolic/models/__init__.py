"""Every thesis model, by the ids of docs/architecture.rst, Conventions, and the memoised
derivations."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from ..engine import derive
from ..errors import HybridOptError
from ..model import DerivedModel, ModelSpec
from .flexible import flexible_1dof, flexible_1dof_measured, flexible_1dof_pd
from .flexible_ndof import flexible_ndof_linear, flexible_ndof_nonlinear
from .lwr import lwr_joint
from .ndof import rigid_ndof_linear, rigid_ndof_nonlinear
from .rigid import rigid_1dof, rigid_1dof_convex, rigid_1dof_measured, rigid_1dof_pd

#: model id -> factory; N-DOF factories take the number of joints ``dof``
MODELS: dict[str, Callable[..., ModelSpec]] = {
    "rigid-1dof": rigid_1dof,
    "rigid-1dof-convex": rigid_1dof_convex,
    "rigid-1dof-pd": rigid_1dof_pd,
    "rigid-1dof-measured": rigid_1dof_measured,
    "rigid-ndof-linear": rigid_ndof_linear,
    "rigid-ndof-nonlinear": rigid_ndof_nonlinear,
    "flexible-1dof": flexible_1dof,
    "flexible-1dof-pd": flexible_1dof_pd,
    "flexible-1dof-measured": flexible_1dof_measured,
    "lwr-joint": lwr_joint,
    "flexible-ndof-linear": flexible_ndof_linear,
    "flexible-ndof-nonlinear": flexible_ndof_nonlinear,
}
NDOF = {"rigid-ndof-linear", "rigid-ndof-nonlinear", "flexible-ndof-linear",
        "flexible-ndof-nonlinear"}
FLEXIBLE_NDOF = ("flexible-ndof-linear", "flexible-ndof-nonlinear")
#: largest dof of the symbolic N-DOF declarations (SymPy inverts N x N matrices of symbols:
#: about a minute at 6); the numeric matrix route (hybrid_opt.models.ndof.route) goes to 12
MAX_DOF = 6
#: largest dof of the matrix route (hybrid_opt.models.ndof.route.MAX_DOF)
MATRIX_MAX_DOF = 12


class UnknownModelError(HybridOptError):
    """A model id that is not declared."""


def check_model_id(model_id: str) -> str:
    """``model_id`` if it names a model, else :class:`UnknownModelError` listing the valid ids."""
    if model_id not in MODELS:
        raise UnknownModelError(
            f"unknown model {model_id!r}; valid models: {', '.join(MODELS)}"
        )
    return model_id


def get_spec(model_id: str, dof: int | None = None) -> ModelSpec:
    """The declaration of a model (``dof`` joints for the N-DOF models, default 2).

    Parameters
    ----------
    model_id : str
        A model id (:data:`MODELS`).
    dof : int, optional
        Joints of an N-DOF model (default 2; the symbolic derivation is limited to small N).
    """
    check_model_id(model_id)
    if model_id in NDOF:
        dof = 2 if dof is None else dof
        if not 1 <= dof <= MATRIX_MAX_DOF:
            raise HybridOptError(f"dof must be an integer in 1..{MATRIX_MAX_DOF}, got {dof}")
        if dof > MAX_DOF:
            raise HybridOptError(
                f"dof {dof}: the symbolic N-DOF derivation (derive --symbolic) is limited "
                f"to dof <= {MAX_DOF}, because SymPy inverts {dof}x{dof} matrices of symbols "
                "(about a minute already at 6); derive (numeric), stability, boundary and "
                f"design use the matrix route, and simulate numeric inverses, up to "
                f"{MATRIX_MAX_DOF}")
        return MODELS[model_id](dof)
    if dof not in (None, 1):
        raise HybridOptError(f"model {model_id} has one degree of freedom; --dof must be 1")
    return MODELS[model_id]()


@cache
def get_derived(model_id: str, dof: int | None = None) -> DerivedModel:
    """The symbolic derivation of a model, memoised for the process.

    Parameters
    ----------
    model_id : str
        A model id.
    dof : int, optional
        Joints of an N-DOF model.
    """
    return derive(get_spec(model_id, dof))
