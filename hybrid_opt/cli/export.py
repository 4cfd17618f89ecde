"""``hybrid-opt export``: the whole digital controller as a self-contained C99 library."""

from __future__ import annotations

import json
import math

from hybrid_opt.cli._args import UsageError, number_or_list, numbers, parse_set
from symbolic.models import check_model_id

__all__ = ["add_parser", "cmd_export"]


def add_parser(sub) -> None:
    """Register ``export`` on the sub-parsers ``sub``."""
    s = sub.add_parser("export", help="the whole digital controller as C99 "
                                      "(hybrid_controller.h/.c): hc_init, hc_step, hc_reset")
    s.add_argument("model")
    s.add_argument("--sample-time", type=float, required=True,
                   help="controller period T_s (s); delta must be a whole multiple of it")
    s.add_argument("--delay", type=float, default=0.0,
                   help="sensor delay the design assumes (s, whole samples): recorded with "
                        "its rho(Phi); the C adds no delay")
    s.add_argument("--n", type=float, required=True, help="admittance fraction (2.13)")
    s.add_argument("--delta", type=float, required=True, help="switching period (s)")
    s.add_argument("--ke", type=float, default=100.0,
                   help="environment stiffness of the controller's spring model and design")
    s.add_argument("--preset")
    s.add_argument("--set", action="append", metavar="NAME=VALUE")
    s.add_argument("--dof", type=int, help="joints of rigid-ndof-linear (1..12)")
    s.add_argument("--x0", type=number_or_list, help="equilibrium x_0 (default 1)")
    s.add_argument("--design", choices=["moore-penrose"],
                   help="reset gain K_h = the design's K_switch (3.94) (PD, measured models)")
    s.add_argument("--k-h", metavar="G1,G2,...",
                   help="reset gain on X_i at the switch (3.94), as simulate --k-h")
    s.add_argument("--k-pa", type=float, default=0.0, help="force gain of the reset (6.20)")
    s.add_argument("--saturation", type=float, default=math.inf,
                   help="default bound on |command| (a run-time parameter of the C)")
    s.add_argument("--force-offset", metavar="F1,...",
                   help="default force-sensor offset (a run-time parameter of the C)")
    s.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (new or empty; --force to write into a used one)")
    s.add_argument("--force", action="store_true")
    s.set_defaults(func=cmd_export)


def cmd_export(args) -> None:
    """``hybrid-opt export MODEL ...``: write the library, print what was written."""
    from hybrid_opt.export.controller import controller_c

    check_model_id(args.model)
    if args.k_h is not None and args.design is not None:
        raise UsageError("give --design or --k-h, not both")
    offset = numbers(args.force_offset, "--force-offset") if args.force_offset else (0.0,)
    files = controller_c(
        args.model, args.out, force=args.force, sample_time=args.sample_time,
        delta=args.delta, n=args.n, delay=args.delay, k_e=args.ke, preset=args.preset,
        k_h=numbers(args.k_h, "--k-h") if args.k_h is not None else None, k_pa=args.k_pa,
        design=args.design, dof=args.dof, x0=args.x0, saturation=args.saturation,
        force_offset=offset, params=parse_set(args.set))
    meta = json.loads(files[-1].read_text(encoding="utf-8"))
    rho = meta.get("rho_phi")
    print(f"{args.model}: T_s = {meta['sample_time']:g} s, period {meta['samples_per_period']} "
          f"samples ({meta['impedance_samples']} impedance, {meta['admittance_samples']} "
          f"admittance, n = {meta['n']:g}), delay {meta['delay_samples']} samples"
          + ("" if rho is None else f", rho(Phi) = {rho:.6g}"))
    print(f"C files: {len(files)} in {args.out} ({', '.join(f.name for f in files)})")
