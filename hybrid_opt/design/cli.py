"""The ``hybrid-opt design`` sub-command: switching gains on an ``(n, k_e)`` grid.

All inputs are checked (method, SPECs, ranges, desired, gamma, output folder) before any
computation; the JSON file is written atomically after all points are computed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hybrid_opt.cache import emit_text
from hybrid_opt.design import schedule_cli
from hybrid_opt.design._common import DesignError, context, resolve_desired
from hybrid_opt.monodromy import validate_inputs
from hybrid_opt.spec import SpecError, parse_spec

IMPLEMENTED = ("moore-penrose", "eigen-match", "gamma", "bounded", "lyapunov", "montecarlo",
               "kpa", "robust", "schedule")
PLANNED: tuple[str, ...] = ()
#: methods with an online reset that --export-c can write as C
EXPORT_C = ("kpa",)
#: largest number of design points per run
MAX_POINTS = 100_000


def add_parser(sub) -> None:
    """Register ``design`` on the sub-parsers ``sub`` of :func:`hybrid_opt.cli.build_parser`."""
    d = sub.add_parser("design", help="switching gains K_h (Moore-Penrose) or K_ei (eigenvalues)")
    d.add_argument("model")
    d.add_argument("--method", required=True, metavar="METHOD",
                   help=f"one of {', '.join(IMPLEMENTED)}")
    d.add_argument("--delta", type=float, default=None,
                   help="period in s (default 0.05; 0.025 for gamma)")
    d.add_argument("--n", default=None,
                   help="admittance fraction SPEC (default 1; 0.1:0.9:9 for gamma)")
    d.add_argument("--ke", default=None,
                   help="environment stiffness SPEC in N/m (default 100; 0,100,1000 for gamma)")
    d.add_argument("--preset")
    d.add_argument("--set", action="append", metavar="NAME=VALUE")
    d.add_argument("--desired", help="passive, rigid or combined (default: the model's)")
    d.add_argument("--gamma", type=float, help="weight of K_h1 for --desired combined (5.111); "
                                               "default (1 - n)^2 (6.21)")
    d.add_argument("--u-max", type=float, default=None, metavar="U",
                   help="bounded: bound on |edot_d| = |K x| over the unit vectors (|K_i| <= U)")
    d.add_argument("--ke-range", default=None, metavar="LO:HI",
                   help="lyapunov: one common P over a k_e grid in [LO, HI]")
    d.add_argument("--gain", default=None, choices=("none", "moore-penrose"),
                   help="lyapunov: certify A_dis (none, default) or A_dis + B_dis K_h")
    d.add_argument("--samples", type=int, default=None, metavar="S",
                   help="montecarlo: parameter draws (default 100)")
    d.add_argument("--seed", type=int, default=None, metavar="I",
                   help="montecarlo: root seed (default 0)")
    d.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="montecarlo, gamma, robust: run on this Dask scheduler "
                        "(tcp://host:8786)")
    d.add_argument("--objective", default=None, choices=("range", "minimax"),
                   help="robust: widest stable k_e range (default) or minimax tracking")
    d.add_argument("--n-bounds", default=None, metavar="LO:HI",
                   help="robust: make n a decision variable in [LO, HI]")
    d.add_argument("--delta-bounds", default=None, metavar="LO:HI",
                   help="robust: make the period delta a decision variable in [LO, HI] s "
                        "(started at --delta and at both bounds for the range)")
    d.add_argument("--workers", type=int, default=None, metavar="N",
                   help="montecarlo: local worker processes (1: in this process)")
    d.add_argument("--kpa-range", default=None, metavar="LO:HI",
                   help="kpa: search interval of K_pa (default -0.02:0.02)")
    d.add_argument("--dt", type=float, default=None, metavar="S",
                   help="kpa: controller sample time of the exported reset (default 0.0005)")
    d.add_argument("--plot", default=None, metavar="FILE",
                   help="PNG figure. kpa: objective vs K_pa; robust: before/after; "
                        "lyapunov: certificate map over --n; moore-penrose, eigen-match, "
                        "bounded: rho and gain entries vs k_e (vs n for one k_e); gamma: "
                        "gamma(n) and J; montecarlo: stable fraction and max rho over "
                        "(n, k_e)")
    d.add_argument("--export-c", default=None, metavar="DIR",
                   help="kpa: write the online reset u_h + u_p as standalone C + harness")
    d.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE")
    schedule_cli.add_arguments(d)
    d.set_defaults(func=cmd_design)


def _mat(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def check_plot(args) -> None:
    """``--plot F``: the folder of ``F`` must exist (checked before any computation)."""
    from hybrid_opt.figures import check_plot_path

    if getattr(args, "plot", None) is not None:
        check_plot_path(args.plot)


def write_plot(args, name: str, *data) -> None:
    """``--plot F``: draw ``hybrid_opt.figures.design_figures.<name>(*data)`` and write it
    atomically (after the computation)."""
    if getattr(args, "plot", None) is None:
        return
    from hybrid_opt.figures import design_figures

    design_figures.save_figure(getattr(design_figures, name)(*data), args.plot)


def _row_mp(r) -> dict:
    return {"n": r.n, "k_e": r.k_e, "K_h": _mat(r.K_h.reshape(-1)),
            "K_switch": _mat(r.K_switch.reshape(-1)),  # (3.94): the simulator's --k-h
            "B_dis": _mat(r.B_dis.reshape(-1)), "A_dis": _mat(r.A_dis), "A_d": _mat(r.A_d),
            "spectral_radius_closed": r.spectral_radius_closed,
            "spectral_radius_desired": r.spectral_radius_desired,
            "spectral_radius_open": r.spectral_radius_open, "gamma": r.gamma, "limit": r.limit}


def _row_bd(r) -> dict:
    return {"n": r.n, "k_e": r.k_e, "u_max": r.u_max, "K_h": _mat(r.K_h.reshape(-1)),
            "K_mp": _mat(r.K_mp.reshape(-1)), "active": r.active,
            "max_command": r.max_command, "residual": r.residual,
            "residual_mp": r.residual_mp, "B_dis": _mat(r.B_dis), "A_dis": _mat(r.A_dis),
            "A_d": _mat(r.A_d), "A_closed": _mat(r.A_closed),
            "spectral_radius_closed": r.spectral_radius_closed,
            "spectral_radius_mp": r.spectral_radius_mp,
            "spectral_radius_desired": float(np.abs(np.linalg.eigvals(r.A_d)).max()),
            "spectral_radius_open": float(np.abs(np.linalg.eigvals(r.A_dis)).max()),
            "solver": r.solver,
            "status": r.status}


def _row_em(r) -> dict:
    pairs = [[float(z.real), float(z.imag)] for z in r.eig_closed]
    want = [[float(z.real), float(z.imag)] for z in r.eig_desired]
    return {"n": r.n, "k_e": r.k_e, "K_ei": _mat(r.K_ei.reshape(-1)),
            "B_dis": _mat(r.B_dis.reshape(-1)), "A_dis": _mat(r.A_dis), "A_d": _mat(r.A_d),
            "spectral_radius_closed": r.spectral_radius_closed,
            "spectral_radius_desired": r.spectral_radius_desired,
            "spectral_radius_open": r.spectral_radius_open, "solver": r.method,
            "exact": r.exact, "controllable": r.controllable, "residual": r.residual,
            "eig_closed": pairs, "eig_desired": want}


def cmd_design(args) -> None:
    """``hybrid-opt design``: K_h or K_ei at each point of the ``--n`` x ``--ke`` grid."""
    from hybrid_opt.cli import parse_set
    from hybrid_opt.design import eigen_match_gain, moore_penrose_gain

    if args.method not in IMPLEMENTED:
        planned = " (planned, not implemented)" if args.method in PLANNED else ""
        raise DesignError(f"--method {args.method!r}{planned}: implemented methods are "
                          f"{', '.join(IMPLEMENTED)}")
    if args.json not in (None, "-") and not Path(args.json).resolve().parent.is_dir():
        raise SpecError(f"--json: folder of {args.json!r} does not exist")
    check_plot(args)  # output paths first: nothing is computed for an unusable destination
    if args.method == "schedule":
        return schedule_cli.cmd_schedule(args)
    schedule_cli.refuse_unused(args)
    if getattr(args, "export_c", None) is not None and args.method not in EXPORT_C:
        raise DesignError(f"--export-c is for --method {' or '.join(EXPORT_C)} (the methods "
                          f"with an online measured-force reset), not {args.method}")
    if args.method != "robust" and (getattr(args, "objective", None) is not None
                                    or getattr(args, "n_bounds", None) is not None
                                    or getattr(args, "delta_bounds", None) is not None):
        raise DesignError("--objective, --n-bounds and --delta-bounds are for --method "
                          "robust")
    if args.method == "robust" or (args.method == "lyapunov"
                                   and getattr(args, "plot", None) is not None):
        from hybrid_opt.design.robust_cli import cmd_lyapunov_plot, cmd_robust

        return cmd_robust(args) if args.method == "robust" else cmd_lyapunov_plot(args)
    if args.method == "kpa":
        from hybrid_opt.design.kpa import cmd_kpa

        return cmd_kpa(args)
    if any(getattr(args, k, None) is not None for k in ("kpa_range", "dt")):
        raise DesignError("--kpa-range and --dt are for --method kpa")
    if args.method == "montecarlo":
        from hybrid_opt.design.montecarlo import cmd_montecarlo

        return cmd_montecarlo(args)
    if any(getattr(args, k) is not None for k in ("samples", "seed")) or (
            args.method != "gamma" and any(getattr(args, k) is not None
                                           for k in ("scheduler", "workers"))):
        raise DesignError("--samples and --seed are for --method montecarlo; --scheduler and "
                          "--workers for montecarlo, gamma and robust")
    if args.method == "lyapunov":
        from hybrid_opt.design.lyapunov import cmd_lyapunov

        return cmd_lyapunov(args)
    if args.method != "bounded" and (args.u_max is not None or args.ke_range is not None
                                     or args.gain is not None):
        raise DesignError("--u-max is for --method bounded; --ke-range and --gain for "
                          "--method lyapunov")
    if args.method == "bounded" and (args.u_max is None or not args.u_max > 0
                                     or not np.isfinite(args.u_max)):
        raise DesignError("--method bounded needs --u-max U, a finite number > 0")
    if args.method == "bounded" and (args.ke_range is not None or args.gain is not None):
        raise DesignError("--ke-range and --gain are for --method lyapunov")
    gamma = args.method == "gamma"
    defaults = ((0.025, "0.1:0.9:9", "0,100,1000") if gamma else (0.05, "1", "100"))
    for name, value in zip(("delta", "n", "ke"), defaults, strict=True):
        if getattr(args, name) is None:
            setattr(args, name, value)
    if not args.delta > 0 or not np.isfinite(args.delta):
        raise SpecError(f"--delta must be a finite number > 0 (the period in s), got "
                        f"{args.delta:g}")
    ns = parse_spec(args.n, "--n")
    kes = parse_spec(args.ke, "--ke")
    validate_inputs(delta=args.delta, n=ns, k_e=kes)
    if ns.size * kes.size > MAX_POINTS:
        raise SpecError(f"grid of {ns.size} x {kes.size} points; at most {MAX_POINTS} per run")
    desired = resolve_desired(args.model, args.desired)
    if args.gamma is not None:
        if desired != "combined":
            raise DesignError("--gamma is only used with --desired combined (5.111)")
        if not 0.0 <= args.gamma <= 1.0:
            raise DesignError(f"--gamma must lie in [0, 1] (5.111), got {args.gamma:g}")
    if args.method == "eigen-match" and desired == "combined":
        raise DesignError("--desired combined defines no A_d for eigen-match; choose passive "
                          "or rigid")
    if args.json not in (None, "-") and not Path(args.json).resolve().parent.is_dir():
        raise SpecError(f"--json: folder of {args.json!r} does not exist")
    check_plot(args)
    params = parse_set(args.set)
    ctx = context(args.model, args.preset, params)
    if gamma:
        from hybrid_opt.design.gamma import cmd_gamma

        return cmd_gamma(args, ns, kes, params)
    rows = []
    for nv in ns:
        for kv in kes:
            if args.method == "moore-penrose":
                extra = {"gamma": args.gamma} if args.gamma is not None else {}
                r = moore_penrose_gain(args.model, delta=args.delta, n=float(nv), k_e=float(kv),
                                       desired=args.desired, preset=args.preset, **extra,
                                       **params)
                rows.append(_row_mp(r))
            elif args.method == "bounded":
                from hybrid_opt.design.bounded import bounded_gain

                r = bounded_gain(args.model, delta=args.delta, n=float(nv), k_e=float(kv),
                                 u_max=args.u_max, desired=args.desired, preset=args.preset,
                                 **params)
                rows.append(_row_bd(r))
            else:
                r = eigen_match_gain(args.model, delta=args.delta, n=float(nv), k_e=float(kv),
                                     desired=args.desired, preset=args.preset, **params)
                rows.append(_row_em(r))
    head = {"model": ctx.model_id, "method": args.method, "desired": desired,
            "params": ctx.values, "delta": float(args.delta)}
    if len(rows) == 1:
        doc = {**head, **rows[0]}
    else:
        doc = [{**head, **row} for row in rows]
    text = None if args.json is None else json.dumps(doc, indent=1, allow_nan=False)
    write_plot(args, "gain_figure", rows, args.method)
    if text is not None:
        emit_text(text, args.json)
        return
    gain = "K_ei" if args.method == "eigen-match" else "K_h"
    for row in rows[:50]:
        k = ", ".join(f"{v:.6g}" for v in row[gain])
        print(f"n={row['n']:<8.4g} k_e={row['k_e']:<10.6g} {gain}=[{k}]  rho closed "
              f"{row['spectral_radius_closed']:.6g}  desired {row['spectral_radius_desired']:.6g}"
              f"  open {row['spectral_radius_open']:.6g}")
    if len(rows) > 50:
        print(f"... {len(rows)} points (use --json for all)")
