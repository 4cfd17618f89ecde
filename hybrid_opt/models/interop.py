"""python-control state-space objects of the derived models and one-period maps.

Requires the optional dependency python-control (the project's ``[control]`` extra); it
is imported when a function here is first called, so the rest of hybrid-opt does not
need it.

* :func:`mode_statespaces` - each mode of a model as a continuous ``control.StateSpace``:
  ``dX/dt = A_i X (+ B_i F_ext)`` (2.18), (3.61), (5.39), ... and likewise ``A_a``, or the
  one LTI system ``A`` of the convex model (3.23);
* :func:`period_statespace` - a one-period map as a discrete ``control.StateSpace`` with
  ``dt = delta``: ``X_{k+1} = A_dis X_k + B_dis edot_d`` (2.28), (3.46)-(3.47), the
  ``to_statespace()`` of :class:`~hybrid_opt.analysis.stability.PointAnalysis` and of the design
  results (:class:`~hybrid_opt.design.MoorePenroseGain`,
  :class:`~hybrid_opt.design.EigenMatchGain`; ``closed=True`` gives
  ``A_dis + B_dis K``);
* :func:`lifted_statespace` - the lifted map ``Phi`` of the digital loop (an object with
  ``phi``, ``delta`` and ``state_names``, as ``hybrid_opt.lifted_map`` returns) as a
  discrete system with ``dt = delta``;
* :func:`to_statespace` - any of the above objects.

Every system outputs its whole state (``C = I``, ``D = 0``) and carries the thesis's
state names, so ``sys.state_labels`` reads ``['e', 'edot', ...]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symbolic.errors import HybridOptError
from symbolic.numeric import numeric_model

__all__ = ["InteropError", "statespace", "mode_statespaces", "period_statespace",
           "lifted_statespace", "to_statespace"]

#: the matrices of each mode: (state matrix, input matrix of F_ext)
MODE_MATRICES = {"impedance": ("A_i", "B_i"), "admittance": ("A_a", "B_a"), "convex": ("A", None)}


class InteropError(HybridOptError):
    """python-control is missing, or an object has no state-space form."""


def _control():
    try:
        import control
    except ImportError:
        raise InteropError("python-control is not installed: pip install 'hybrid-opt[control]'"
                           ) from None
    return control


def statespace(A, B=None, *, dt: float | bool = 0, states=None, inputs=None,
               name: str | None = None) -> Any:
    """``control.StateSpace(A, B, I, 0, dt)``: the whole state as output.

    Parameters
    ----------
    A : array_like
        ``nx x nx`` state matrix.
    B : array_like, optional
        ``nx x nu`` input matrix (a vector is one input); None: no input.
    dt : float
        0 for continuous time, the sample period for discrete time.
    states, inputs : sequence of str, optional
        Signal names (outputs are named as the states).
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> sys = statespace([[0.0, 1.0], [-200.0, -14.0]], states=["e", "edot"])
    >>> sys.state_labels, sys.ninputs, sys.isctime()
    (['e', 'edot'], 0, True)
    >>> sorted(sys.poles().round(6), key=lambda p: p.imag)
    [np.complex128(-7-12.288206j), np.complex128(-7+12.288206j)]
    """
    ct = _control()
    A = np.atleast_2d(np.asarray(A, dtype=float))
    nx = A.shape[0]
    B = np.zeros((nx, 0)) if B is None else np.asarray(B, dtype=float).reshape(nx, -1)
    nu = B.shape[1]
    states = list(states) if states is not None else [f"x[{i}]" for i in range(nx)]
    kw: dict[str, Any] = {"states": states, "outputs": states}
    if nu:
        kw["inputs"] = list(inputs) if inputs is not None else [f"u[{i}]" for i in range(nu)]
    if name is not None:
        kw["name"] = name
    return ct.ss(A, B, np.eye(nx), np.zeros((nx, nu)), dt=dt, **kw)


def _force_inputs(nu: int) -> list[str]:
    return ["F_ext"] if nu == 1 else [f"F_ext_{i + 1}" for i in range(nu)]


def mode_statespaces(model: str, *, preset: str | None = None, dof: int | None = None,
                     **params) -> dict[str, Any]:
    """Each mode of ``model`` as a continuous ``control.StateSpace``.

    Parameters
    ----------
    model : str
        Model id (``hybrid-opt models``).
    preset : str, optional
        Parameter preset (``"2.33"`` ...).
    dof : int, optional
        Number of joints of the N-DOF models.
    **params
        Parameter overrides (``k_e=100`` ...).

    Returns
    -------
    dict of str to control.StateSpace
        ``"impedance"``: ``A_i`` (2.18), (5.39) ... and ``"admittance"``: ``A_a`` (2.21),
        (5.43) ..., with the input ``F_ext`` through ``B_i``/``B_a`` for the
        measured-force models (3.61)-(3.68), (5.114)-(5.137) (no input otherwise);
        ``"convex"``: ``A`` (3.23) for ``rigid-1dof-convex``. The matrices are those of
        :func:`symbolic.numeric.numeric_model` (a linearisation for ``lwr-joint``).

    Examples
    --------
    >>> sys = mode_statespaces("rigid-1dof", preset="2.33", k_e=100)["impedance"]
    >>> sys.A
    array([[   0.,    1.],
           [-200.,  -14.]])
    >>> sys.state_labels
    ['e', 'edot']
    """
    _, derived, mats = numeric_model(model, preset=preset, overrides=params or None, dof=dof)
    out = {}
    for mode in derived.states:
        a_key, b_key = MODE_MATRICES[mode]
        B = mats.get(b_key) if b_key else None
        inputs = None if B is None else _force_inputs(B.shape[1])
        out[mode] = statespace(mats[a_key], B, states=derived.state_names(mode),
                               inputs=inputs, name=f"{derived.id} {mode}")
    return out


def period_statespace(A_dis, B_dis=None, *, delta: float, states=None,
                      name: str | None = None) -> Any:
    """The one-period map ``X_{k+1} = A_dis X_k + B_dis u_k`` as a discrete system, ``dt = delta``.

    ``u`` is the free reset input ``edot_d`` (3.47), (5.84) where ``B_dis`` is given.

    Parameters
    ----------
    A_dis : array_like
        The one-period map.
    B_dis : array_like, optional
        Its reset input (a vector: one input named ``edot_d``).
    delta : float
        Period (s), the system's ``dt``.
    states : list of str, optional
        State names.
    name : str, optional
        System name.

    Examples
    --------
    >>> sys = period_statespace([[0.5, 0.1], [0.0, 0.25]], [1.0, 0.0], delta=0.05)
    >>> sys.dt, sys.input_labels
    (0.05, ['edot_d'])
    """
    if not float(delta) > 0:
        raise InteropError(f"delta must be > 0 (the switching period in s), got {delta!r}")
    B = None if B_dis is None or np.size(B_dis) == 0 else B_dis
    inputs = None if B is None else (["edot_d"] if np.ndim(B) < 2 or np.shape(B)[1] == 1
                                     else None)
    return statespace(A_dis, B, dt=float(delta), states=states, inputs=inputs, name=name)


def lifted_statespace(lifted: Any) -> Any:
    """The lifted one-period map ``Phi`` of the digital loop as a discrete system.

    ``lifted`` is what ``hybrid_opt.lifted_map`` returns (any object with attributes
    ``phi``, ``delta`` and ``state_names``); ``dt = delta``, no input.
    """
    try:
        phi, delta, names = lifted.phi, lifted.delta, lifted.state_names
    except AttributeError as exc:
        raise InteropError(f"not a lifted map (needs phi, delta, state_names): {exc}") from None
    return statespace(phi, None, dt=float(delta), states=list(names), name="Phi")


def to_statespace(obj: Any, *, closed: bool = False) -> Any:
    """A hybrid-opt result as a ``control.StateSpace``.

    Parameters
    ----------
    obj
        A lifted map (attribute ``phi``); a result with ``A_dis`` and ``delta``
        (:func:`hybrid_opt.analyse_point`, :func:`hybrid_opt.moore_penrose_gain`,
        :func:`hybrid_opt.eigen_match_gain` ...), or a model id (then
        :func:`mode_statespaces` at the defaults).
    closed : bool
        For a design result: the closed loop ``A_closed = A_dis + B_dis K`` (3.60), no
        input, instead of the open map with input ``edot_d``.

    Returns
    -------
    control.StateSpace or dict of str to control.StateSpace
    """
    if isinstance(obj, str):
        return mode_statespaces(obj)
    if hasattr(obj, "phi"):
        return lifted_statespace(obj)
    if hasattr(obj, "A_dis") and hasattr(obj, "delta"):
        label = getattr(obj, "model", None)
        if closed:
            if not hasattr(obj, "A_closed"):
                raise InteropError(f"{type(obj).__name__} has no closed loop (no gain)")
            return period_statespace(obj.A_closed, None, delta=obj.delta,
                                     name=f"{label} closed" if label else None)
        return period_statespace(obj.A_dis, getattr(obj, "B_dis", None), delta=obj.delta,
                                 name=label)
    raise InteropError(f"{type(obj).__name__} has no state-space form; pass a model id, a "
                       "lifted map, or a result with A_dis and delta")
