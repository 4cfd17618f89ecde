"""``hybrid-opt design MODEL --method montecarlo``: ``rho`` under seeded parameter spread."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import check_delta, executor_from, parse_spec, refuse_unused
from hybrid_opt.cli._io import emit_text, write_plot
from hybrid_opt.cli.robot import arm_params
from hybrid_opt.design import montecarlo_robustness
from hybrid_opt.design.infeasible import describe

__all__ = ["cmd_montecarlo"]


def cmd_montecarlo(args) -> None:
    """The table or JSON of :func:`hybrid_opt.design.montecarlo_robustness`."""
    refuse_unused(args, ("desired", "gamma", "u_max", "ke_range", "gain"),
                  "is not used by --method montecarlo")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = parse_spec("1" if args.n is None else args.n, "--n")
    kes = parse_spec("100" if args.ke is None else args.ke, "--ke")
    r = montecarlo_robustness(args.model, delta=delta, n=ns, k_e=kes,
                              samples=100 if args.samples is None else args.samples,
                              seed=0 if args.seed is None else args.seed, preset=args.preset,
                              **executor_from(args), **arm_params(args))
    text = None if args.json is None else json.dumps(r.to_dict(), indent=1, allow_nan=False)
    write_plot(args, "montecarlo_figure", r)
    if text is not None:
        emit_text(text, args.json)
        return
    spread = ", ".join(f"{k} +-{100 * w:g} %" for k, w in r.spread.items())
    print(f"{r.model}  delta={r.delta:g}  {r.samples} samples, seed {r.seed}  ({spread})")
    lines = [(nv, kv, i, j) for i, nv in enumerate(r.n) for j, kv in enumerate(r.k_e)]
    bad = {(row["n"], row["k_e"]): row for row in r.infeasible}
    for nv, kv, i, j in lines[:50]:
        if (float(nv), float(kv)) in bad:
            print(f"n={nv:<8.4g} k_e={kv:<10.6g} {describe(bad[float(nv), float(kv)])}")
            continue
        print(f"n={nv:<8.4g} k_e={kv:<10.6g} stable {r.stable_fraction[i, j]:6.1%}  "
              f"rho mean {r.rho_mean[i, j]:.6g}  max {r.rho_max[i, j]:.6g}")
    if len(lines) > 50:
        print(f"... {len(lines)} points (use --json for all)")
