"""``hybrid-opt derive``: a model's closed-loop matrices and reset maps, numeric or symbolic."""

from __future__ import annotations

import json

import numpy as np
import sympy as sp

from hybrid_opt.cli._args import UsageError, check_dof_option, parse_set
from hybrid_opt.cli._io import plain_number
from hybrid_opt.cli.robot import add_robot_arguments, merge, robot_setup
from symbolic.models import NDOF, check_model_id, get_derived
from symbolic.numeric import mode_stability, numeric_model

__all__ = ["add_parser", "cmd_derive"]


def add_parser(sub) -> None:
    """Register ``derive`` on the sub-parsers ``sub``."""
    d = sub.add_parser("derive", help="derive a model's closed-loop matrices and reset maps")
    d.add_argument("model")
    d.add_argument("--preset", choices=None)
    d.add_argument("--set", action="append", metavar="NAME=VALUE")
    d.add_argument("--dof", type=int, help="number of joints of the N-DOF models, 1..12 "
                                           "(default 2; --symbolic: 1..6)")
    d.add_argument("--format", choices=["text", "latex", "json"], default="text")
    d.add_argument("--symbolic", action="store_true",
                   help="SymPy expressions instead of numbers (slow for N-DOF with dof > 2)")
    add_robot_arguments(d)
    d.set_defaults(func=cmd_derive)


def _symbolic_output(model_id: str, dof: int | None, fmt: str) -> str:
    derived = get_derived(model_id, dof)
    mats = derived.matrices
    if fmt == "json":
        return json.dumps({
            "model": model_id,
            "params": {p.name: str(p.symbol) for p in derived.spec.params},
            "states": {k: [str(s) for s in v] for k, v in derived.states.items()},
            "matrices": {k: [[str(e) for e in row] for row in v.tolist()]
                         for k, v in mats.items()},
            "exact": derived.exact,
        }, indent=2)
    if fmt == "latex":
        return "\n\n".join(f"{_latex_name(k)} = {sp.latex(v)}" for k, v in mats.items())
    return "\n\n".join(f"{k} =\n{sp.pretty(v, wrap_line=False, use_unicode=False)}"
                       for k, v in mats.items())


def _latex_name(name: str) -> str:
    head, _, tail = name.partition("_")
    return f"{head}_{{\\mathrm{{{tail}}}}}" if tail else head


def cmd_derive(args) -> None:
    """``hybrid-opt derive MODEL``: text, LaTeX or JSON; ``--symbolic`` for expressions."""
    check_model_id(args.model)
    check_dof_option(args)
    arm = robot_setup(args, args.model)
    overrides = merge(arm, parse_set(args.set), ke="value")
    dof = args.dof if arm is None else arm.dof
    if args.symbolic and (args.preset or overrides):
        raise UsageError("--symbolic cannot be combined with --preset or --set")
    if args.symbolic:
        print(_symbolic_output(args.model, dof, args.format))
        return
    if args.model in NDOF:  # the matrix route: numeric linear algebra on the laws, N <= 12
        from hybrid_opt.models.ndof.resolve import matrix_model

        derived = matrix_model(args.model, dof=dof, preset=args.preset, overrides=overrides)
        values, mats = derived.values, derived.matrices
    else:
        values, derived, mats = numeric_model(args.model, preset=args.preset,
                                              overrides=overrides, dof=dof)
    stability = mode_stability(mats)
    if args.format == "json":
        print(json.dumps({
            "model": args.model,
            "params": {k: plain_number(v) for k, v in values.items()},
            "states": {k: derived.state_names(k) for k in derived.states},
            "matrices": {k: v.tolist() for k, v in mats.items()},
            "mode_stability": stability,
            "exact": derived.exact,
        }, indent=2))
        return
    if args.format == "latex":
        print("\n\n".join(f"{_latex_name(k)} = {sp.latex(sp.Matrix(v).evalf(6))}"
                          for k, v in mats.items()))
        return
    print(f"{args.model} at " + ", ".join(
        f"{k}={v:g}" if not isinstance(v, np.ndarray) else f"{k}={v.tolist()}"
        for k, v in values.items()))
    for k in derived.states:
        print(f"states ({k}): {', '.join(derived.state_names(k))}")
    with np.printoptions(precision=6, suppress=False, linewidth=150):
        for k, v in mats.items():
            print(f"\n{k} =\n{v}")
    print()
    for mode, s in stability.items():
        slow, fast = s["slowest_eigenvalue"], s["fastest_eigenvalue"]
        print(f"{mode:<10} alone: {'stable' if s['stable'] else 'UNSTABLE'}; slowest eigenvalue "
              f"{slow[0]:.6g}{slow[1]:+.6g}j, fastest {fast[0]:.6g}{fast[1]:+.6g}j")
