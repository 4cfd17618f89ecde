"""``hybrid-opt design MODEL --method lyapunov``: a Lyapunov certificate at a point or common
over ``k_e`` (:func:`cmd_lyapunov`), and with ``--plot`` the certificate map over ``--n``
(:func:`cmd_certificate_map`)."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import (
    SpecError,
    check_delta,
    executor_from,
    parse_ke_count,
    parse_pair,
    parse_spec,
    refuse_unused,
)
from hybrid_opt.cli._io import emit_text, jsonable
from hybrid_opt.cli.robot import arm_params
from hybrid_opt.design import lyapunov_certificate
from hybrid_opt.design.infeasible import describe
from hybrid_opt.design.lyapunov import KE_POINTS

__all__ = ["cmd_lyapunov", "cmd_certificate_map"]


def cmd_lyapunov(args) -> None:
    """``hybrid-opt design MODEL --method lyapunov``: one point or a common ``P`` over ``k_e``."""
    refuse_unused(args, ("desired", "gamma", "u_max"), "is not used by --method lyapunov")
    if args.ke is not None and args.ke_range is not None:
        raise SpecError("give --ke SPEC or --ke-range LO:HI, not both")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = parse_spec("1" if args.n is None else args.n, "--n")
    if ns.size != 1:
        raise SpecError("--n: --method lyapunov takes one admittance fraction")
    points = KE_POINTS
    if args.ke_range is not None:
        k_e, points = parse_ke_count(args.ke_range, KE_POINTS)
    else:
        kes = parse_spec("100" if args.ke is None else args.ke, "--ke")
        k_e = float(kes[0]) if kes.size == 1 else kes.tolist()
    if isinstance(k_e, list) and len(k_e) > 500:
        raise SpecError("--ke: at most 500 values for a common P")
    gain = "none" if args.gain is None else args.gain
    res = lyapunov_certificate(args.model, delta=delta, n=float(ns[0]), k_e=k_e,
                               preset=args.preset, gain=gain, ke_points=points,
                               **arm_params(args))
    doc = jsonable({"method": "lyapunov", **res})
    if args.json is not None:
        text = json.dumps(doc, indent=1, allow_nan=False)
        emit_text(text, args.json)
        return
    where = (f"k_e={doc['k_e']:g}" if not isinstance(doc["k_e"], list) else
             f"k_e in [{doc['k_e'][0]:g}, {doc['k_e'][-1]:g}] ({len(doc['k_e'])} grid points, "
             f"{doc['k_e_fine_count']} checked)")
    rho = doc.get("spectral_radius_max", doc["spectral_radius"])
    print(f"{doc['model']} n={doc['n']:g} delta={doc['delta']:g} {where} gain={doc['gain']}: "
          f"certified={'yes' if doc['certified'] else 'no'} (solver {doc['solver']} "
          f"{doc['status']}; max rho {rho:.6g})")
    if doc["P"] is not None:
        m = doc.get("margin_fine", doc["margin"])
        print(f"  worst margin -lambda_max(A^T P A - P)/lambda_max(P) = {m:.3g}; "
              f"P = {doc['P']}")


def cmd_certificate_map(args) -> None:
    """``hybrid-opt design MODEL --method lyapunov --plot F``: the certificate map over
    ``--n`` (default ``0.05:1:20``) and upper ends ``k`` in ``--ke-range LO:HI`` (default
    ``10:1e6``) against the spectral radius (``certificate_map``); ``--json`` writes its
    numbers."""
    from hybrid_opt.design.certificate_map import certificate_map
    from hybrid_opt.figures.designs import certificate_figure, save_figure

    refuse_unused(args, ("desired", "gamma", "u_max", "ke", "samples", "seed", "kpa_range",
                         "dt"),
                  "is not used by --method lyapunov --plot (the k_e axis is --ke-range LO:HI)")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = parse_spec("0.05:1:20" if args.n is None else args.n, "--n")
    if ns.size > 200:
        raise SpecError("--n: at most 200 values for the certificate map")
    lo, hi = (10.0, 1e6) if args.ke_range is None else parse_pair(args.ke_range, "--ke-range")
    if lo <= 0:
        raise SpecError("--ke-range: LO must be > 0 for the certificate map (log axis)")
    cm = certificate_map(args.model, delta=delta, n=ns, ke_range=(lo, hi), preset=args.preset,
                         gain="none" if args.gain is None else args.gain,
                         **executor_from(args), **arm_params(args))
    text = json.dumps({"method": "lyapunov", **cm.to_dict()}, indent=1, allow_nan=False)
    save_figure(certificate_figure(cm), args.plot)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print(f"{cm.model} delta={cm.delta:g} gain={cm.gain}: common certificate on [0, k] / "
          f"first rho >= 1 (N/m)")
    bad = {row["n"]: row for row in cm.infeasible}
    for nv, kc, kr in zip(cm.n, cm.k_cert, cm.k_rho, strict=True):
        if float(nv) in bad:
            print(f"  n={nv:<6.3g} {describe(bad[float(nv)])}")
            continue
        print(f"  n={nv:<6.3g} k_cert={kc:<12.6g} k_rho={kr:.6g}")
    print(f"figure: {args.plot}")
