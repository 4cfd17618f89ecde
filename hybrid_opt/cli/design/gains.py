"""``hybrid-opt design --method moore-penrose | eigen-match | bounded`` (a gain at each point
of the ``--n`` x ``--ke`` grid) and the grid checks they share with ``--method gamma``."""

from __future__ import annotations

import json

import numpy as np

from hybrid_opt.cli._args import SpecError, check_delta, parse_spec
from hybrid_opt.cli._io import emit_text, print_exported, write_plot
from hybrid_opt.cli.robot import arm_params
from hybrid_opt.design import DesignError
from hybrid_opt.design.infeasible import describe, guarded, infeasible_row, require_feasible
from hybrid_opt.models.inputs import validate_inputs

__all__ = ["MAX_POINTS", "cmd_gains"]

#: largest number of design points per run
MAX_POINTS = 100_000


def _check_options(args) -> None:
    if args.method != "bounded" and (args.u_max is not None or args.ke_range is not None
                                     or args.gain is not None):
        raise DesignError("--u-max is for --method bounded; --ke-range and --gain for "
                          "--method lyapunov")
    if args.method == "bounded" and (args.u_max is None or not args.u_max > 0
                                     or not np.isfinite(args.u_max)):
        raise DesignError("--method bounded needs --u-max U, a finite number > 0")
    if args.method == "bounded" and (args.ke_range is not None or args.gain is not None):
        raise DesignError("--ke-range and --gain are for --method lyapunov")


def _grid(args) -> tuple[np.ndarray, np.ndarray, str]:
    """Defaults, ``--delta``, the ``--n`` x ``--ke`` grid and the desired behaviour."""
    from hybrid_opt.design.context import resolve_desired

    gamma = args.method == "gamma"
    defaults = ((0.025, "0.1:0.9:9", "0,100,1000") if gamma else (0.05, "1", "100"))
    for name, value in zip(("delta", "n", "ke"), defaults, strict=True):
        if getattr(args, name) is None:
            setattr(args, name, value)
    check_delta(args.delta)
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
    return ns, kes, desired


def _design(args, nv: float, kv: float, params: dict):
    from hybrid_opt.design import bounded_gain, eigen_match_gain, moore_penrose_gain

    if args.method == "moore-penrose":
        extra = {"gamma": args.gamma} if args.gamma is not None else {}
        return moore_penrose_gain(args.model, delta=args.delta, n=nv, k_e=kv,
                                  desired=args.desired, preset=args.preset, **extra, **params)
    if args.method == "bounded":
        return bounded_gain(args.model, delta=args.delta, n=nv, k_e=kv, u_max=args.u_max,
                            desired=args.desired, preset=args.preset, **params)
    return eigen_match_gain(args.model, delta=args.delta, n=nv, k_e=kv, desired=args.desired,
                            preset=args.preset, **params)


def cmd_gains(args) -> None:
    """``hybrid-opt design``: K_h or K_ei at each point of the ``--n`` x ``--ke`` grid
    (``--method gamma``: handed to :func:`hybrid_opt.cli.design.gamma.cmd_gamma`)."""
    from hybrid_opt.design.context import context
    from hybrid_opt.runtime.progress import track

    _check_options(args)
    ns, kes, desired = _grid(args)
    params = arm_params(args)
    ctx = context(args.model, args.preset, params)
    if args.method == "gamma":
        from hybrid_opt.cli.design.gamma import cmd_gamma

        return cmd_gamma(args, ns, kes, params)
    points = [(float(nv), float(kv)) for nv in ns for kv in kes]
    results, rows = [], []
    for nv, kv in track(points, f"design {args.method}"):
        r, why, _ = guarded(_design, args, nv, kv, params)
        if why is not None:  # one point of a grid: a row, not an abort
            rows.append({**infeasible_row(why, n=nv, k_e=kv), "spectral_radius_closed": None})
            continue
        results.append(r)
        rows.append(r.to_dict())
    require_feasible([row.get("reason") for row in rows], "point of the grid could be designed")
    files = None
    if getattr(args, "export_c", None) is not None:
        from hybrid_opt.export.design_reset import export_points_c

        files = export_points_c(results, args.export_c, method=args.method)
    head = {"model": ctx.model_id, "method": args.method, "desired": desired,
            "params": ctx.values, "delta": float(args.delta)}
    if len(rows) == 1:
        doc = {**head, **rows[0]}
    else:
        doc = [{**head, **row} for row in rows]
    text = None if args.json is None else json.dumps(doc, indent=1, allow_nan=False)
    write_plot(args, "gain_figure", [r.to_dict() for r in results], args.method)
    if text is not None:
        emit_text(text, args.json)
        return
    gain = "K_ei" if args.method == "eigen-match" else "K_h"
    for row in rows[:50]:
        if row.get("feasible") is False:
            print(f"n={row['n']:<8.4g} k_e={row['k_e']:<10.6g} {describe(row)}")
            continue
        k = ", ".join(f"{v:.6g}" for v in row[gain])
        print(f"n={row['n']:<8.4g} k_e={row['k_e']:<10.6g} {gain}=[{k}]  rho closed "
              f"{row['spectral_radius_closed']:.6g}  desired {row['spectral_radius_desired']:.6g}"
              f"  open {row['spectral_radius_open']:.6g}")
    if len(rows) > 50:
        print(f"... {len(rows)} points (use --json for all)")
    if files is not None:
        print_exported(files, args.export_c)
