"""``hybrid-opt design MODEL --method moore-penrose --sample-time T_S [--delay T_D]``: the
Moore-Penrose K_h designed on the digital loop's lifted map Phi
(:mod:`hybrid_opt.design.digital_gain`), beside the continuous design applied to it."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import SpecError, check_delta, parse_set, parse_spec
from hybrid_opt.cli._io import emit_text
from hybrid_opt.design import DesignError
from hybrid_opt.monodromy import validate_inputs

__all__ = ["cmd_digital", "MAX_POINTS"]

#: largest number of digital design points per run
MAX_POINTS = 2000


def cmd_digital(args) -> None:
    """K_h on Phi at each point of the ``--n`` x ``--ke`` grid (JSON: one object per point)."""
    from hybrid_opt.design.digital_gain import digital_moore_penrose_gain
    from hybrid_opt.progress import track

    if args.method != "moore-penrose":
        raise DesignError("--sample-time/--delay (design on the digital loop) are for "
                          f"--method moore-penrose, not {args.method}")
    if args.sample_time is None:
        raise SpecError("--delay needs --sample-time: the delay is a whole number of "
                        "controller samples")
    if not args.sample_time > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {args.sample_time:g}")
    if getattr(args, "plot", None) is not None:
        raise DesignError("--plot is not drawn for the digital design; use --json")
    delta = 0.05 if args.delta is None else args.delta
    check_delta(delta)
    ns = parse_spec("0.5" if args.n is None else args.n, "--n")
    kes = parse_spec("100" if args.ke is None else args.ke, "--ke")
    validate_inputs(delta=delta, n=ns, k_e=kes)
    if ns.size * kes.size > MAX_POINTS:
        raise SpecError(f"grid of {ns.size} x {kes.size} points; at most {MAX_POINTS} per run")
    params = parse_set(args.set)
    extra = {"gamma": args.gamma} if args.gamma is not None else {}
    points = [(float(nv), float(kv)) for nv in ns for kv in kes]
    rows = [digital_moore_penrose_gain(args.model, delta=delta, n=nv, k_e=kv,
                                       sample_time=args.sample_time,
                                       delay=0.0 if args.delay is None else args.delay,
                                       desired=args.desired, preset=args.preset, **extra,
                                       **params).to_dict()
            for nv, kv in track(points, "design digital moore-penrose")]
    head = {"method": "moore-penrose", "analysis": "sampled"}
    doc = {**head, **rows[0]} if len(rows) == 1 else [{**head, **r} for r in rows]
    if args.json is not None:
        emit_text(json.dumps(doc, indent=1, allow_nan=False), args.json)
        return
    for r in rows[:50]:
        k = ", ".join(f"{v:.6g}" for v in r["K_h"])
        kc = ", ".join(f"{v:.6g}" for v in r["K_continuous"])
        print(f"n={r['n']:<8.4g} k_e={r['k_e']:<10.6g} K_h(Phi)=[{k}] rho {r['rho_digital']:.6g}"
              f" tracking {r['tracking_digital']:.3g} | continuous K_switch=[{kc}] rho "
              f"{r['rho_continuous_design']:.6g} tracking "
              f"{r['tracking_continuous_design']:.3g} | open rho {r['rho_open']:.6g}")
    if len(rows) > 50:
        print(f"... {len(rows)} points (use --json for all)")
