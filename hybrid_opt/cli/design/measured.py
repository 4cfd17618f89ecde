"""``hybrid-opt design rigid-1dof-measured | flexible-1dof-measured --method moore-penrose``:
the reset ``u_h + u_p`` of a measured-force model (3.93), (5.151)-(5.154) at each ``--n``
point, and its ``--export-c``."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import check_delta, parse_set, parse_spec, refuse_unused
from hybrid_opt.cli._io import emit_text, print_exported
from hybrid_opt.design import DesignError
from hybrid_opt.export.design_reset import DEFAULT_DT, export_points_c, measured_reset_gain

__all__ = ["cmd_measured"]


def cmd_measured(args) -> None:
    """Rows of :func:`hybrid_opt.export.design_reset.measured_reset_gain` (``--ke``, if given,
    is recorded: the force is measured, the reset does not depend on it)."""
    if args.method != "moore-penrose":
        raise DesignError(f"--method {args.method}: the measured-force models "
                          f"{args.model} take --method moore-penrose (u_h + u_p) or kpa")
    refuse_unused(args, ("u_max", "ke_range", "gain", "plot"),
                  f"is not an option of --method moore-penrose on {args.model}")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = parse_spec("1" if args.n is None else args.n, "--n")
    kes = [None] if args.ke is None else [float(k) for k in parse_spec(args.ke, "--ke")]
    dt = DEFAULT_DT if args.dt is None else float(args.dt)
    params = parse_set(args.set)
    results = [measured_reset_gain(args.model, delta=delta, n=float(nv), k_e=kv,
                                   desired=args.desired, gamma=args.gamma, dt=dt,
                                   preset=args.preset, **params)
               for nv in ns for kv in kes]
    head = {"model": args.model, "method": args.method, "desired": results[0].desired,
            "params": results[0].params, "delta": float(delta)}
    rows = [{**head, **r.to_dict()} for r in results]
    doc = rows[0] if len(rows) == 1 else rows
    if args.export_c is not None:
        files = [str(f) for f in export_points_c(results, args.export_c, method=args.method)]
        for row in rows:
            row["export_c"] = args.export_c
    text = None if args.json is None else json.dumps(doc, indent=1, allow_nan=False)
    if text is not None:
        emit_text(text, args.json)
        return
    for r in results:
        k = ", ".join(f"{v:.6g}" for v in r.K_h.ravel())
        print(f"n={r.n:<8.4g} K_h=[{k}]  K_pa (6.20) {r.k_pa:.6g}  H_p {r.H_p:.6g}  "
              f"{r.weights.size} force weights (dt {r.dt:g})  rho closed "
              f"{r.spectral_radius_closed:.6g}  open {r.spectral_radius_open:.6g}")
    if args.export_c is not None:
        print_exported(files, args.export_c)
