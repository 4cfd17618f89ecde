"""``hybrid-opt design lwr-joint --method kpa``: the constant measured-force gain ``K_pa`` of
(6.20), its JSON and plot, and ``--export-c`` of the online reset."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hybrid_opt.cli._args import check_delta, parse_bounds, parse_set, parse_spec, refuse_unused
from hybrid_opt.cli._io import emit_text
from hybrid_opt.design import DesignError, optimal_kpa
from hybrid_opt.design.kpa import (
    DEFAULT_BOUNDS,
    LINEAR_MODEL,
    SIM_MODEL,
    to_json,
)
from hybrid_opt.export.design_reset import export_kpa_reset
from hybrid_opt.figures.designs import plot_kpa

__all__ = ["cmd_kpa", "kpa_inputs"]


def _line(label: str, e: dict) -> str:
    rms = "  ".join(f"{k} {v:.3g} deg" for k, v in e["rms_deg"].items())
    rho = "  ".join(f"{v:.3g}" for v in e["rho_linear"].values())
    return (f"{label:<22} K_pa = {e['k_pa']:<+10.4g} J = {e['objective']:<8.4g} RMS {rms}"
            f"  rho_linear {rho}")


def kpa_inputs(args) -> dict:
    """The checked keywords of :func:`hybrid_opt.design.optimal_kpa` from the command line
    (shared with the design on the digital loop)."""
    if args.model != SIM_MODEL:
        raise DesignError(f"--method kpa designs K_pa (6.20) for {SIM_MODEL} (chapter 6); "
                          f"got {args.model}")
    refuse_unused(args, ("u_max", "ke_range", "gain", "samples", "seed", "scheduler",
                         "workers"), "is not an option of --method kpa")
    delta = check_delta(0.025 if args.delta is None else float(args.delta), unit=False,
                        error=DesignError)
    ns = parse_spec(args.n if args.n is not None else "1", "--n")
    if ns.size != 1:
        raise DesignError("--method kpa takes one --n value")
    n = float(ns[0])
    kes = parse_spec(args.ke, "--ke") if args.ke is not None else np.array([500.0, 5.0e4])
    if kes.size < 1 or np.any(~np.isfinite(kes)) or np.any(kes < 0):
        raise DesignError("--ke must be k_e values >= 0 (default 500,50000: soft, hard)")
    names = ["soft", "hard"] if kes.size == 2 else [f"k_e={k:g}" for k in kes]
    envs = dict(zip(names, (float(k) for k in kes), strict=True))
    desired = args.desired or "passive"
    if args.gamma is not None and desired != "combined":
        raise DesignError("--gamma is only used with --desired combined (5.111)")
    kpa_range = getattr(args, "kpa_range", None)
    bounds = DEFAULT_BOUNDS if kpa_range is None else parse_bounds(kpa_range, "--kpa-range",
                                                                   DesignError)
    params = parse_set(args.set)
    for k in params:
        if k in ("D_m", "g_0", "q_0"):
            raise DesignError(f"--set {k}: not a parameter of the linear design model "
                              f"{LINEAR_MODEL}")
    return dict(desired=desired, gamma=args.gamma, n=n, delta=delta, environments=envs,
                bounds=bounds, preset=args.preset or "6.5", **params)


def cmd_kpa(args) -> None:
    """``hybrid-opt design lwr-joint --method kpa``: the NLP, JSON, plot and C export."""
    kw = kpa_inputs(args)
    params = {k: v for k, v in kw.items() if k not in (
        "desired", "gamma", "n", "delta", "environments", "bounds", "preset")}
    export = getattr(args, "export_c", None)
    if export is not None:
        ex = Path(export)
        if (ex.exists() and not ex.is_dir()) or not ex.resolve().parent.is_dir():
            raise DesignError(f"--export-c: {export!r} must be a folder whose parent exists")
    dt = getattr(args, "dt", None)
    dt = 0.0005 if dt is None else float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise DesignError(f"--dt must be a finite number > 0, got {dt:g}")
    r = optimal_kpa(**kw)
    doc = to_json(r)
    if export is not None:
        files = export_kpa_reset(r, export, dt=dt, **params)
        doc["export_c"] = [str(f) for f in files]
    if getattr(args, "plot", None):
        plot_kpa(r, args.plot)
        doc["plot"] = str(args.plot)
    if args.json is not None:
        emit_text(json.dumps(doc, indent=1, allow_nan=False), args.json)
        return
    print(_line("optimum (simulation)", {"k_pa": r.k_pa, "objective": r.objective,
                                         "rms_deg": r.rms_deg, "rho_linear": r.rho_linear}))
    print(_line("kernel (6.20)", r.model))
    for t in r.thesis:
        print(_line("thesis", t))
    if export is not None:
        print("C files: " + ", ".join(doc["export_c"]))
