"""The actual control laws and plant of a model as CasADi functions (not the reduced matrices).

From a :class:`~symbolic.model.ModelSpec` this module builds, with the derivation
engine's own substitutions (:func:`symbolic.engine.signal_expr`, :func:`~symbolic.engine.rates`)
and the bridge, the following SX functions of the plant state ``z`` (positions then
velocities of ``spec.coords``), the reference state ``w`` (``x_d, xdot_d``), the measured
external force ``f`` and the parameter vector ``p``:

* ``plant(z, u, f_tot, p)``: the equations of motion (2.1), (5.1)-(5.3), (6.1)-(6.3)
  solved for the accelerations with the control input ``u`` left free and the total
  generalised force ``f_tot`` (environment + friction) on the link; true parameters;
* ``law_i(z, f, p)`` and ``law_a(z, w, f, p)``: the impedance law (2.7), (5.5), (6.7) and
  the admittance law (2.9), (3.28), (5.24), (5.60), (6.11) as the controller computes
  them (``m_hat``), ``qbar_l`` of (6.8) by Newton iteration;
* ``reference(w, f, p)``: the admittance ODE (2.10), (5.28), (6.12);
* ``reset(z, f, v, k, p)``: the reference state after an impedance -> admittance switch,
  solving the model's continuity conditions on the actual laws (continuity of the
  command, and of its rate where the model asks, (2.22)-(2.23)) by Newton steps, with the
  free reference signals (``xdot_d`` of 3.5, 5.2, (6.15)) set to ``v`` and the
  environment's local stiffness ``k`` used for ``dF_ext/dt = -k xdot`` (the controller's
  model of its environment, as in the derived reset maps);
* ``states_i(z, p)``: the impedance-mode state X_i (2.17), (5.36) of the plant signals.

``p`` is ``spec``'s scalar parameters in order, then ``x_0`` where the equilibrium is not
a model parameter, then, for a model with gravity (the parameter :data:`GRAVITY_PARAM`,
``g(q) = -g_0 sin q`` of (6.5)), the controller's own gravity amplitude
:data:`CONTROLLER_GRAVITY`. The plant uses the true ``g_0``; every controller function
(``law_i``, ``law_a``, ``reset``, ``states_i``) uses the controller's one, in all its gravity
terms: ``g(qbar_l)`` of (6.7), ``g`` inside ``l(q)`` and so inside ``qbar_l`` (6.8)-(6.10),
``g(q_d)`` of (6.11), hence also the reset (6.14), and the equilibrium motor angle
``theta* = q_0 + g(q_0)/K_m`` of X_i. The simulator sets it to ``g_0`` (gravity
compensation, the default) or to 0: the gravity-free control applied to the plant with
gravity, "ignoring gravity" of Figs 6.4 and 6.11.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache

import casadi as ca
import sympy as sp

from hybrid_opt.digital.inverses import convert
from symbolic.engine import rates, signal_expr, time_derivative
from symbolic.errors import HybridOptError
from symbolic.model import ModelSpec
from symbolic.models import get_spec

#: 1-DOF models whose laws this module builds; the N-DOF ones (chapter 4) are simulated
#: by :mod:`hybrid_opt.simulate.ndof`
NDOF_SIMULATED = ("rigid-ndof-linear", "rigid-ndof-nonlinear")
SUPPORTED = ("rigid-1dof", "rigid-1dof-pd", "rigid-1dof-measured", "flexible-1dof",
             "flexible-1dof-pd", "flexible-1dof-measured", "lwr-joint")


#: name of the plant's gravity amplitude; a model with this parameter has gravity terms
GRAVITY_PARAM = "g_0"
#: entry of ``p`` for the controller's gravity amplitude (module doc)
CONTROLLER_GRAVITY = "g_0_controller"


class UnsupportedModelError(HybridOptError):
    """A model the simulator does not handle."""


@dataclass(frozen=True, eq=False)
class ModelLaws:
    """CasADi functions of one model's plant, laws, reference ODE and reset (module doc)."""

    model_id: str
    spec: ModelSpec
    param_names: tuple[str, ...]
    x0_name: str  # name of the equilibrium in ``param_names``
    coord_names: tuple[str, ...]  # plant state names, positions then velocities
    ref_names: tuple[str, ...]
    plant: ca.Function
    law_i: ca.Function
    law_a: ca.Function
    reference: ca.Function
    reset: ca.Function
    states_i: ca.Function
    n_free: int
    linear: bool  # plant accelerations affine in (z, u, f_tot)
    #: (plant, controller) names of the gravity amplitude in ``param_names``; None: no gravity
    gravity: tuple[str, str] | None = None

    @property
    def nz(self) -> int:
        """Number of plant coordinates ``z``."""
        return len(self.coord_names)

    @property
    def nw(self) -> int:
        """Number of admittance reference states ``w``."""
        return len(self.ref_names)

    @property
    def ni(self) -> int:
        """Number of impedance-mode states ``X_i`` (the length of a reset gain)."""
        return self.states_i.size1_out(0)


def _linear_solve(eqs: list[sp.Expr], unknowns: list[sp.Symbol]) -> list[sp.Expr]:
    mat, rhs = sp.linear_eq_to_matrix([sp.expand(e) for e in eqs], unknowns)
    return [sp.cancel(v) for v in mat.LUsolve(rhs)]


def _is_affine(exprs: list[sp.Expr], syms: list[sp.Symbol]) -> bool:
    for e in exprs:
        for s in syms:
            d = sp.diff(e, s)
            if any(sp.diff(d, t) != 0 for t in syms):
                return False
    return True


@cache
def model_laws(model_id: str) -> ModelLaws:
    """Build (once per process) the CasADi functions of a 1-DOF model (module doc)."""
    if model_id not in SUPPORTED:
        raise UnsupportedModelError(
            f"simulate does not support {model_id!r} yet; supported: "
            f"{', '.join(SUPPORTED + NDOF_SIMULATED)}"
        )
    spec = replace(get_spec(model_id), environment=None)  # the simulator applies F_ext
    f_sym = spec.f_ext[0]
    pos = [c.pos for c in spec.coords]
    vel = [c.vel for c in spec.coords]
    acc = [c.acc for c in spec.coords]
    rpos = [c.pos for c in spec.reference.coords]
    rvel = [c.vel for c in spec.reference.coords]
    signals = pos + vel
    ref = rpos + rvel

    params = [p for p in spec.params if not p.is_matrix]
    x0_syms = sp.sympify(spec.states_i[0][1]).free_symbols - set(signals)
    (x0_sym,) = x0_syms
    names = [p.name for p in params]
    syms = [p.symbol for p in params]
    if x0_sym not in syms:
        names.append(str(x0_sym))
        syms.append(x0_sym)
    x0_name = names[syms.index(x0_sym)]
    g_plant = next((sm for nm, sm in zip(names, syms, strict=True) if nm == GRAVITY_PARAM),
                   None)
    if g_plant is not None:  # the controller's gravity amplitude, its own entry of p
        names.append(CONTROLLER_GRAVITY)
        syms.append(sp.Symbol(CONTROLLER_GRAVITY, nonnegative=True))

    z = ca.SX.sym("z", len(signals))
    w = ca.SX.sym("w", len(ref))
    u = ca.SX.sym("u")
    f = ca.SX.sym("f")
    k = ca.SX.sym("k")
    p = ca.SX.sym("p", len(syms))
    u_sym = spec.control[0]
    k_sym = sp.Dummy("k_loc", nonnegative=True)
    table = {s: z[i] for i, s in enumerate(signals)} | {s: w[i] for i, s in enumerate(ref)}
    table |= {s: p[i] for i, s in enumerate(syms)} | {f_sym: f, u_sym: u, k_sym: k}
    # the controller's view: its own gravity amplitude in place of the plant's (module doc)
    ctable = table if g_plant is None else table | {g_plant: p[len(syms) - 1]}

    # plant: EOM (true parameters) solved for the accelerations, u free
    eqs = [signal_expr(spec, eq) for eq in spec.eom]
    accel = _linear_solve(eqs, acc)
    linear = _is_affine(accel, signals + [u_sym, f_sym])
    (acc_ca,) = [ca.vertcat(*convert(accel, table))]
    plant = ca.Function("plant", [z, u, f, p], [ca.vertcat(z[len(pos):], acc_ca)],
                        ["z", "u", "f", "p"], ["zdot"])

    law_i_expr = signal_expr(spec, spec.impedance.expr[0])
    law_a_expr = signal_expr(spec, spec.admittance.expr[0])
    ui, ua = convert([law_i_expr, law_a_expr], ctable)
    law_i = ca.Function("law_i", [z, f, p], [ui], ["z", "f", "p"], ["u"])
    law_a = ca.Function("law_a", [z, w, f, p], [ua], ["z", "w", "f", "p"], ["u"])

    ref_acc = [signal_expr(spec, a) for a in spec.reference.accel]
    (racc,) = [ca.vertcat(*convert(ref_acc, table))]
    reference = ca.Function("reference", [w, f, p], [ca.vertcat(w[len(rpos):], racc)],
                            ["w", "f", "p"], ["wdot"])

    # reset: continuity conditions on the actual laws, solved by Newton
    defs_a = dict(spec.states_a)
    free_sig = [sp.sympify(defs_a[s]) for s in spec.reset.free]
    unknown = [s for s in ref if s not in free_sig]
    conds = [law_a_expr - law_i_expr]
    if "force_rate" in spec.reset.conditions:
        est = spec.estimates
        f_rate = {f_sym: -k_sym * vel[0]}  # the controller's spring model, dF/dt = -k xdot
        rate_i = {a: b.xreplace(est) for a, b in
                  rates(spec, spec.impedance, with_reference=False).items()} | f_rate
        rate_a = {a: b.xreplace(est) for a, b in
                  rates(spec, spec.admittance, with_reference=True).items()} | f_rate
        conds.append(time_derivative(law_a_expr, rate_a) - time_derivative(law_i_expr, rate_i))
    if len(conds) != len(unknown):
        raise UnsupportedModelError(
            f"{model_id}: {len(conds)} continuity conditions for {len(unknown)} reset states"
        )
    v = ca.SX.sym("v", len(free_sig))
    wu = ca.SX.sym("wu", len(unknown))
    rtable = dict(ctable) | {s: wu[i] for i, s in enumerate(unknown)}
    rtable |= {s: v[i] for i, s in enumerate(free_sig)}
    resid = ca.vertcat(*convert(conds, rtable))
    jac = ca.jacobian(resid, wu)
    if len(unknown) == 1:
        update = wu - resid / jac
    elif len(unknown) == 2:
        det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        inv = ca.vertcat(ca.horzcat(jac[1, 1], -jac[0, 1]), ca.horzcat(-jac[1, 0], jac[0, 0]))
        update = wu - (inv @ resid) / det
    else:
        raise UnsupportedModelError(f"{model_id}: reset with {len(unknown)} unknowns")
    conds_linear = _is_affine(conds, unknown)
    # start from the plant's own position and velocity (the reference coincides at rest)
    start = [z[signals.index(pos[0])] if s in rpos else z[signals.index(vel[0])]
             for s in unknown]
    guess = ca.vertcat(*start)
    for _ in range(2 if conds_linear else 10):
        guess = ca.substitute(update, wu, guess)
    full = []
    for s in ref:
        full.append(v[free_sig.index(s)] if s in free_sig else guess[unknown.index(s)])
    reset = ca.Function("reset", [z, f, v, k, p], [ca.vertcat(*full)],
                        ["z", "f", "v", "k", "p"], ["w"])

    xi = [signal_expr(spec, d) for _, d in spec.states_i]
    states_i = ca.Function("states_i", [z, p], [ca.vertcat(*convert(xi, ctable))])
    return ModelLaws(
        model_id=model_id, spec=spec, param_names=tuple(names), x0_name=x0_name,
        coord_names=tuple(str(s) for s in signals), ref_names=tuple(str(s) for s in ref),
        plant=plant, law_i=law_i, law_a=law_a, reference=reference, reset=reset,
        states_i=states_i, n_free=len(free_sig), linear=linear,
        gravity=None if g_plant is None else (GRAVITY_PARAM, CONTROLLER_GRAVITY),
    )
