"""``hybrid-opt design MODEL --method gamma``: the optimal ``gamma(n)`` of (5.111)."""

from __future__ import annotations

import json

from hybrid_opt.cli._args import executor_from
from hybrid_opt.cli._io import emit_text, print_exported, write_plot
from hybrid_opt.design import DesignError, optimal_gamma
from hybrid_opt.design.gamma import to_json

__all__ = ["cmd_gamma"]


def cmd_gamma(args, ns, kes, params) -> None:
    """The table or ``--json`` of :func:`hybrid_opt.design.optimal_gamma` on the checked grid
    ``ns`` x ``kes`` (:func:`hybrid_opt.cli.design.gains.cmd_gains`).

    Parameters
    ----------
    args : argparse.Namespace
        The ``design --method gamma`` options (``model``, ``delta``, ``preset``, ``json``,
        ``plot``, ``export_c`` ...).
    ns, kes : numpy.ndarray
        The checked grid of admittance fractions and stiffnesses (N/m).
    params : dict
        Model parameter values (``--set``).
    """
    if args.gamma is not None or args.desired not in (None, "combined"):
        raise DesignError("--method gamma optimises gamma of --desired combined (5.111); "
                          "drop --gamma/--desired")
    r = optimal_gamma(args.model, delta=args.delta, n=ns, k_e=kes, preset=args.preset,
                      **executor_from(args), **params)
    text = None if args.json is None else json.dumps(to_json(r), indent=1, allow_nan=False)
    write_plot(args, "gamma_figure", r)  # --plot's folder: checked in cmd_design
    files = None
    if getattr(args, "export_c", None) is not None:
        from hybrid_opt.export.design_reset import export_points_c, gamma_gains

        files = export_points_c(gamma_gains(r, preset=args.preset), args.export_c,
                                method="gamma")
    if text is not None:
        emit_text(text, args.json)
        return
    print(f"{'n':>6} {'gamma':>8} {'J':>10} {'rho':>8} {'|K_h|':>10}   {'(1-n)^2':>8} "
          f"{'J':>10} {'rho':>8} {'|K_h|':>10}")
    for i, nv in enumerate(r.n):
        why = r.reason[i] if i < len(r.reason) else None
        flag = "" if r.feasible[i] else f"  infeasible: {why}" if why else "  rho > 1 - margin"
        print(f"{nv:6.3g} {r.gamma[i]:8.4f} {r.objective[i]:10.4g} {r.spectral_radius[i]:8.5f} "
              f"{r.gain_norm[i]:10.5g}   {r.gamma_thesis[i]:8.4f} "
              f"{r.objective_thesis_gamma[i]:10.4g} {r.spectral_radius_thesis[i]:8.5f} "
              f"{r.gain_norm_thesis[i]:10.5g}{flag}")
    c = ", ".join(f"{v:.6g}" for v in r.fit_coefficients)
    print(f"smooth fit gamma(n) = (1 - n)(1 + sum c_k n^k), c = [{c}]")
    if files is not None:
        print_exported(files, args.export_c)
