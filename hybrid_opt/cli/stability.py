"""``hybrid-opt stability`` (spectral radius on an ``(n, k_e)`` grid) and ``hybrid-opt
boundary`` (every ``rho = 1`` crossing in ``k_e``, per ``n``), continuous or digital.

Each command parses its options, checks the output paths, makes one call
(:func:`hybrid_opt.analysis.stability.stability_map` or ``boundary``, which validate and
compute) and writes what the result gives; files are written after the computation, so an
error leaves nothing behind.
"""

from __future__ import annotations

import json
import sys

from hybrid_opt.analysis.stability import boundary, stability_map
from hybrid_opt.cli._args import (
    SpecError,
    check_delta,
    check_outputs,
    parse_range,
    parse_spec,
    sampled_options,
    stiffness_values,
)
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import add_robot_arguments, arm_params
from hybrid_opt.models.inputs import validate_inputs

__all__ = ["add_parsers", "cmd_stability", "cmd_boundary"]


def _save_plot(fig, path: str) -> None:
    from hybrid_opt.figures import save_figure

    save_figure(fig, path, dpi=100)


def cmd_stability(args) -> None:
    """``hybrid-opt stability``: spectral radius on an (n, k_e) grid."""
    check_delta(args.delta, finite=False)
    ns = parse_spec(args.n, "--n")
    kes = stiffness_values(args)
    validate_inputs(delta=args.delta, n=ns, k_e=kes)
    sampled = sampled_options(args, ns[0])
    check_outputs(args)
    res = stability_map(args.model, delta=args.delta, n=ns, k_e=kes, preset=args.preset,
                        **sampled, **arm_params(args))
    note = res.rounding_note()
    if note:
        print(f"hybrid-opt: note: {note}", file=sys.stderr)
    fig = None
    if args.plot:
        from hybrid_opt.figures.maps import stability_map_figure

        fig = stability_map_figure(args.model, res.n, kes, res.rho, args.delta)
    if args.json is not None:
        emit_text(json.dumps(res.to_dict(), indent=1, allow_nan=False), args.json)
    if args.csv:
        emit_text(res.csv(), args.csv, newline=False)
    if fig is not None:
        _save_plot(fig, args.plot)
    if args.json is None:
        print("\n".join(res.lines(limit=50)))


def cmd_boundary(args) -> None:
    """``hybrid-opt boundary``: every rho = 1 crossing in k_e, per n."""
    check_delta(args.delta, finite=False)
    ns = parse_spec(args.n, "--n")
    lo, hi = parse_range(args.ke_range)
    validate_inputs(delta=args.delta, n=ns, k_e=[lo, hi])
    if ns.size > 10000:
        raise SpecError(f"--n: {ns.size} values; at most 10000 per boundary run")
    sampled = sampled_options(args, ns[0])
    check_outputs(args)
    res = boundary(args.model, delta=args.delta, n=ns, ke_range=(lo, hi), preset=args.preset,
                   progress=False if args.quiet else None, **sampled, **arm_params(args))
    fig = None
    if args.plot:
        from hybrid_opt.figures.maps import boundary_figure

        fig = boundary_figure(args.model, res, lo, hi, args.delta)
    if args.json is not None:
        emit_text(json.dumps(res.to_dict(), indent=1, allow_nan=False), args.json)
    if fig is not None:
        _save_plot(fig, args.plot)
    if args.json is None:
        print("\n".join(res.lines()))


def _add_sampled_options(p) -> None:
    p.add_argument("--sample-time", type=float, metavar="T_S",
                   help="analyse the digital loop at this controller period (s); default: "
                        "the continuous analysis")
    p.add_argument("--delay", type=float, metavar="T_D",
                   help="sensor delay on x, xdot, F_ext (s, whole samples; needs "
                        "--sample-time)")


def _add_model_arguments(p, n_help: str, ke: tuple[str, dict]) -> None:
    """The arguments ``stability`` and ``boundary`` share, in their help order: the model,
    ``--delta``, ``--n``, the ``k_e`` option ``ke`` (name, keywords), the parameters and
    the digital-loop options."""
    p.add_argument("model")
    p.add_argument("--delta", type=float, required=True, help="period in s (> 0)")
    p.add_argument("--n", required=True, help=n_help)
    p.add_argument(ke[0], **ke[1])
    p.add_argument("--preset")
    p.add_argument("--set", action="append", metavar="NAME=VALUE")
    p.add_argument("--dof", type=int, help="number of joints of the N-DOF models, 1..12 "
                                           "(default 2)")
    _add_sampled_options(p)


def add_parsers(sub) -> None:
    """Register ``stability`` and ``boundary`` on the CLI's sub-parser group."""
    s = sub.add_parser("stability", help="spectral radius of the one-period map on an n x k_e grid")
    _add_model_arguments(s, "SPEC: x, a,b,c or start:stop:count[:log]",
                         ("--ke", {"help": "SPEC of k_e values (N/m); omit for lwr-joint"}))
    s.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    add_robot_arguments(s)
    s.set_defaults(func=cmd_stability)

    b = sub.add_parser("boundary", help="every stability crossing in k_e, per n")
    _add_model_arguments(b, "SPEC of n values",
                         ("--ke-range", {"default": "1:1e7", "help": "LO:HI (default 1:1e7)"}))
    b.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    b.add_argument("--plot", metavar="F")
    b.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_robot_arguments(b)
    b.set_defaults(func=cmd_boundary)
