"""``hybrid-opt design MODEL --method robust --objective range|minimax``: the robust designs
of :mod:`hybrid_opt.design.robust`, as JSON or a summary."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import (
    SpecError,
    check_delta,
    executor_from,
    parse_pair,
    parse_spec,
    refuse_unused,
)
from hybrid_opt.cli._io import emit_text, print_exported
from hybrid_opt.cli.robot import arm_params
from hybrid_opt.design import DesignError, RobustMinimax, RobustRange
from hybrid_opt.design import robust as robust_api
from hybrid_opt.design.infeasible import describe

__all__ = ["cmd_robust", "summary"]


def cmd_robust(args) -> None:
    """``hybrid-opt design MODEL --method robust --objective range|minimax``.

    ``--n`` values are start values of a sweep (fixed, or free in ``--n-bounds``); the first
    is the ``n`` of the thesis design compared with.  ``--delta`` is the period of that
    design and the start value of ``delta`` when ``--delta-bounds LO:HI`` (``0 < LO < HI``)
    makes it free.  ``--ke-range`` is ``0:CAP`` for the range, ``LO:HI`` for minimax.
    """
    refuse_unused(args, ("gamma", "u_max", "gain", "samples", "seed", "ke", "kpa_range", "dt"),
                  "is not used by --method robust (the k_e grid is --ke-range)")
    objective = getattr(args, "objective", None) or "range"
    if objective not in ("range", "minimax"):
        raise DesignError(f"--objective must be range or minimax, got {objective!r}")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = parse_spec("0.5" if args.n is None else args.n, "--n")
    if ns.size > 64:
        raise SpecError("--n: at most 64 start values for --method robust")
    nb = getattr(args, "n_bounds", None)
    n_bounds = None if nb is None else parse_pair(nb, "--n-bounds")
    db = getattr(args, "delta_bounds", None)
    delta_bounds = None if db is None else parse_pair(db, "--delta-bounds")
    if delta_bounds is not None and delta_bounds[0] <= 0:
        raise SpecError(f"--delta-bounds: the period must be > 0, got {db!r}")
    params = arm_params(args)
    run = executor_from(args)
    # robust_api.<design> looked up at call time (tests replace it there)
    if objective == "range":
        lo, cap = (0.0, 1e6) if args.ke_range is None else parse_pair(args.ke_range,
                                                                       "--ke-range")
        if lo != 0.0:
            raise SpecError("--ke-range for --objective range is 0:CAP (the interval starts "
                            "at k_e = 0)")
        r = robust_api.robust_range(args.model, delta=delta, n=ns, preset=args.preset,
                                    n_bounds=n_bounds, delta_bounds=delta_bounds, ke_cap=cap,
                                    desired=args.desired, **run, **params)
    else:
        kr = (0.0, 1e4) if args.ke_range is None else parse_pair(args.ke_range, "--ke-range")
        r = robust_api.robust_minimax(args.model, delta=delta, n=ns, ke_range=kr,
                                      preset=args.preset, n_bounds=n_bounds,
                                      delta_bounds=delta_bounds, desired=args.desired, **run,
                                      **params)
    text = json.dumps(robust_api.to_json(r), indent=1, allow_nan=False)  # before any write
    files = None
    if getattr(args, "export_c", None) is not None:
        from hybrid_opt.export.design_reset import export_design_c

        files = export_design_c(r, args.export_c, method="robust")
    if getattr(args, "plot", None) is not None:
        from hybrid_opt.figures.designs import robust_figure, save_figure

        save_figure(robust_figure(r), args.plot)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print(summary(r))
    if files is not None:
        print_exported(files, args.export_c)


def summary(r: RobustRange | RobustMinimax) -> str:
    """A few lines of text: the design and the before/after numbers."""
    K = "none" if r.K_h is None else "[" + ", ".join(f"{v:.6g}" for v in r.K_h) + "]"
    head = f"{r.model} robust {r.objective}: n={r.n:.6g} delta={r.delta:g} K_h={K}"
    if isinstance(r, RobustRange):
        b = r.baseline
        lines = [head,
                 f"  stable k_e in [0, {r.k_max:.6g}] N/m (NLP {r.k_max_nlp:.6g}"
                 f"{', at the cap' if r.at_cap else ''}; verified on {len(r.k_e_fine)} "
                 f"points: {'yes' if r.verified else 'no'}{', cut back' if r.shrunk else ''})",
                 f"  thesis ({b['gain']}, n={b['n']:g}): [0, {b['k_max']:.6g}] -> "
                 f"widening x{r.widening:.4g}"]
        if b["k_max_fixed"] is not None:
            lines.append(f"  fixed Moore-Penrose gain at k_e={r.settings['k_nominal'][0]:g}: "
                         f"[0, {b['k_max_fixed']:.6g}] -> x{r.widening_fixed:.4g}")
        if b.get("k_max_scheduled_at_optimal_n") is not None:
            lines.append(f"  thesis gain at the robust n={r.n:.4g}: "
                         f"[0, {b['k_max_scheduled_at_optimal_n']:.6g}]")
        if r.tracking_nominal is not None:
            lines.append(f"  nominal tracking J {r.tracking_nominal:.4g} (thesis "
                         f"{b['tracking_nominal']:.4g}, bound {r.tracking_bound:.4g})")
    else:
        b = r.baseline
        lo, hi = r.settings["ke_range"]
        lines = [head,
                 f"  worst J over k_e in [{lo:g}, {hi:g}]: {r.worst_fine:.4g} (NLP {r.worst:.4g};"
                 f" verified on {len(r.k_e_fine)} points: {'yes' if r.verified else 'no'}; "
                 f"max rho {max(r.rho_fine):.6g})",
                 f"  thesis (scheduled Moore-Penrose, n={b['n']:g}): worst J "
                 f"{b['worst_fine']:.4g}, max rho {b['rho_max_fine']:.6g} -> x{r.improvement:.4g}",
                 f"  best fixed Moore-Penrose gain: worst J {b['worst_fixed_fine']:.4g} -> "
                 f"x{r.improvement_fixed:.4g}"]
    lines.append(f"  IPOPT {r.solver['return_status']} ({r.solver['iterations']} iterations)")
    lines += [f"  start n={s['n_start']:g}: {describe(s)}" for s in r.starts
              if s.get("feasible") is False]
    return "\n".join(lines)
