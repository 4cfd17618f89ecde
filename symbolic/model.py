"""How a model is declared: its ingredients, never its closed-loop matrices.

A :class:`ModelSpec` holds what a control engineer writes down on paper:

* the parameters (symbols with a sign rule and a unit),
* the plant's equations of motion (implicit, ``expr == 0``, in the accelerations),
* the impedance law and the admittance law (inner position controller) for the
  control input, and the admittance ODE that generates the reference,
* the environment (a spring, or a measured external force),
* the state vector of each mode, in the thesis's order, as definitions in terms of
  the plant's signals (``e = x - x_0``),
* the reset conditions (continuity of the control force, and of its time derivative
  where the thesis asks for it), and the free reset input where there is one.

:func:`symbolic.engine.derive` turns a spec into a :class:`DerivedModel` by
substitution, Jacobians and linear solves.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sp

#: sign rules a parameter can carry; the CLI enforces them on ``--set``
RULES = {
    "positive": "must be > 0",
    "nonnegative": "must be >= 0",
    "real": "any real number",
    "spd": "must be a symmetric positive-definite matrix",
    "psd": "must be a symmetric positive-semidefinite matrix",
    "symmetric": "must be a symmetric matrix",
    "unit": "must lie in [0, 1]",
}


@dataclass(frozen=True)
class Param:
    """One model parameter.

    ``symbol`` is a SymPy symbol (scalar models) or a SymPy matrix of entry
    symbols (N-DOF models); ``default`` is a float, or ``None`` when the value
    is derived from other parameters (``derived`` gives it then).
    """

    name: str
    symbol: sp.Basic
    unit: str
    rule: str
    description: str
    default: float | None = None
    derived: Callable[[dict[str, float]], float] | None = None

    @property
    def is_matrix(self) -> bool:
        """Whether the parameter is a matrix (the N-DOF models)."""
        return isinstance(self.symbol, sp.MatrixBase)


@dataclass(frozen=True)
class Coord:
    """A plant coordinate with the symbols of its velocity and acceleration."""

    pos: sp.Symbol
    vel: sp.Symbol
    acc: sp.Symbol


@dataclass(frozen=True)
class Reference:
    """The admittance reference: coordinates ``x_d`` and the ODE for their acceleration."""

    coords: list[Coord]
    accel: list[sp.Expr]  # acceleration of each coordinate, in signals


@dataclass(frozen=True)
class Law:
    """A control law: an expression of the control input in the plant's signals."""

    name: str
    expr: list[sp.Expr]
    carries_reference: bool = False  # the reference ODE also runs in this mode


@dataclass(frozen=True)
class Reset:
    """What must be continuous at the impedance -> admittance switch.

    ``conditions`` is ``("force",)`` or ``("force", "force_rate")``; ``free`` lists
    reference states left free for a designer (the ``edot_d`` of 3.5, 5.2).
    """

    conditions: tuple[str, ...]
    free: tuple[sp.Symbol, ...] = ()
    zero: tuple[sp.Symbol, ...] = ()  # controller states cleared at the switch (integrators)


@dataclass
class ModelSpec:
    """Everything that defines a switched impedance/admittance model."""

    id: str
    section: str
    title: str
    params: list[Param]
    coords: list[Coord]
    eom: list[sp.Expr]
    control: list[sp.Symbol]
    impedance: Law
    admittance: Law
    reference: Reference
    states_i: list[tuple[sp.Symbol, sp.Expr]]
    states_a: list[tuple[sp.Symbol, sp.Expr]]
    reset: Reset
    environment: sp.Expr | list[sp.Expr] | None = None
    f_ext: list[sp.Symbol] = field(default_factory=list)
    aux: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    exogenous: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    integrators: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)  # z -> zdot (admittance)
    estimates: dict[sp.Symbol, sp.Symbol] = field(default_factory=dict)
    constants: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    linearise: dict[sp.Basic, sp.Expr] = field(default_factory=dict)
    extras: dict[str, Callable[[DerivedModel], dict[str, sp.Matrix]]] = field(
        default_factory=dict
    )
    convex: bool = False
    state_names: dict[str, list[str]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    presets: tuple[str, ...] = ()
    dof: int = 1

    def param(self, name: str) -> Param:
        """The parameter called ``name`` (KeyError if none)."""
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def dof_matrices(self) -> bool:
        """True where the parameters are N x N matrices (the chapter-4 models)."""
        return any(p.is_matrix for p in self.params)

    @property
    def measured(self) -> bool:
        """True where F_ext is a measured input (B_i, B_a, K_ai exist)."""
        return self.environment is None


@dataclass
class DerivedModel:
    """The closed-loop matrices of a model, derived from its spec.

    ``matrices`` maps names (``A_i``, ``A_a``, ``B_i``, ``B_a``, ``S_ai``, ``S_ia``,
    ``B_ai``, ``K_ai``, desired-behaviour matrices ...) to SymPy matrices in the
    model's parameter symbols. ``exact`` is False where the model is nonlinear and
    the matrices are its linearisation about the equilibrium.
    """

    spec: ModelSpec
    states: dict[str, list[sp.Symbol]]
    matrices: dict[str, sp.Matrix]
    exact: bool
    checks: dict[str, str] = field(default_factory=dict)
    digest: str = ""

    @property
    def id(self) -> str:
        """The model's id."""
        return self.spec.id

    def state_names(self, mode: str) -> list[str]:
        """Names of the states of ``mode`` (``"impedance"`` or ``"admittance"``): the
        spec's if it names them, else the state symbols.
        """
        names = self.spec.state_names.get(mode)
        return names if names else [str(s) for s in self.states[mode]]
