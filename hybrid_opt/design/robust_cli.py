"""The command-line front ends of :mod:`hybrid_opt.design.robust`: ``hybrid-opt design MODEL
--method robust`` (:func:`cmd_robust`, :func:`summary`) and the certificate map of ``--method
lyapunov --plot`` (:func:`cmd_lyapunov_plot`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hybrid_opt.design import robust  # robust.robust_range at call time: patchable there
from hybrid_opt.design._common import DesignError
from hybrid_opt.design.robust import RobustMinimax, RobustRange, to_json

__all__ = ["cmd_robust", "summary", "cmd_lyapunov_plot"]


def _pair(text: str, flag: str) -> tuple[float, float]:
    from hybrid_opt.spec import SpecError

    parts = (text or "").split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SpecError(f"{flag}: {text!r} is not LO:HI") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise SpecError(f"{flag}: need finite 0 <= LO < HI, got {text!r}")
    return lo, hi


def _refuse(args, names: tuple[str, ...], what: str) -> None:
    """One-line error for the first of the options ``names`` given but unused by ``what``."""
    for name in names:
        if getattr(args, name, None) is not None:
            flag = "--" + name.replace("_", "-")
            raise DesignError(f"{flag} is not used by {what}")


def _delta(args) -> float:
    """``--delta`` (default 0.05 s), a finite number > 0."""
    from hybrid_opt.spec import SpecError

    delta = 0.05 if args.delta is None else args.delta
    if not (np.isfinite(delta) and delta > 0):
        raise SpecError(f"--delta must be a finite number > 0 (the period in s), got {delta:g}")
    return delta


def cmd_robust(args) -> None:
    """``hybrid-opt design MODEL --method robust --objective range|minimax``.

    ``--n`` values are start values of a sweep (fixed, or free in ``--n-bounds``); the first
    is the ``n`` of the thesis design compared with.  ``--delta`` is the period of that
    design and the start value of ``delta`` when ``--delta-bounds LO:HI`` (``0 < LO < HI``)
    makes it free.  ``--ke-range`` is ``0:CAP`` for the
    range, ``LO:HI`` for minimax.
    """
    from hybrid_opt.cache import emit_text
    from hybrid_opt.cli import parse_set
    from hybrid_opt.spec import SpecError, parse_spec

    _refuse(args, ("gamma", "u_max", "gain", "samples", "seed", "ke", "kpa_range", "dt"),
            "--method robust (the k_e grid is --ke-range)")
    objective = getattr(args, "objective", None) or "range"
    if objective not in ("range", "minimax"):
        raise DesignError(f"--objective must be range or minimax, got {objective!r}")
    delta = _delta(args)
    ns = parse_spec("0.5" if args.n is None else args.n, "--n")
    if ns.size > 64:
        raise SpecError("--n: at most 64 start values for --method robust")
    nb = getattr(args, "n_bounds", None)
    n_bounds = None if nb is None else _pair(nb, "--n-bounds")
    db = getattr(args, "delta_bounds", None)
    delta_bounds = None if db is None else _pair(db, "--delta-bounds")
    if delta_bounds is not None and delta_bounds[0] <= 0:
        raise SpecError(f"--delta-bounds: the period must be > 0, got {db!r}")
    for path in (args.json, getattr(args, "plot", None)):
        if path not in (None, "-") and not Path(path).resolve().parent.is_dir():
            raise SpecError(f"folder of {path!r} does not exist")
    params = parse_set(args.set)
    executor = "dask" if args.scheduler is not None else (
        "serial" if args.workers == 1 else "pool")
    run = {"executor": executor, "scheduler": args.scheduler, "workers": args.workers}
    if objective == "range":
        lo, cap = (0.0, 1e6) if args.ke_range is None else _pair(args.ke_range, "--ke-range")
        if lo != 0.0:
            raise SpecError("--ke-range for --objective range is 0:CAP (the interval starts "
                            "at k_e = 0)")
        r = robust.robust_range(args.model, delta=delta, n=ns, preset=args.preset,
                                n_bounds=n_bounds, delta_bounds=delta_bounds, ke_cap=cap,
                                desired=args.desired, **run, **params)
    else:
        kr = (0.0, 1e4) if args.ke_range is None else _pair(args.ke_range, "--ke-range")
        r = robust.robust_minimax(args.model, delta=delta, n=ns, ke_range=kr,
                                  preset=args.preset, n_bounds=n_bounds,
                                  delta_bounds=delta_bounds, desired=args.desired, **run,
                                  **params)
    doc = to_json(r)
    text = json.dumps(doc, indent=1, allow_nan=False)  # fails before anything is written
    if getattr(args, "plot", None) is not None:
        from hybrid_opt.figures.design_figures import robust_figure, save_figure

        save_figure(robust_figure(r), args.plot)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print(summary(r))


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
    return "\n".join(lines)


def cmd_lyapunov_plot(args) -> None:
    """``hybrid-opt design MODEL --method lyapunov --plot F``: the certificate map over
    ``--n`` (default ``0.05:1:20``) and upper ends ``k`` in ``--ke-range LO:HI`` (default
    ``10:1e6``) against the spectral radius (:func:`hybrid_opt.figures.design_figures.
    certificate_map`); ``--json`` writes its numbers."""
    from hybrid_opt.cache import emit_text
    from hybrid_opt.cli import parse_set
    from hybrid_opt.figures.design_figures import (
        certificate_figure,
        certificate_map,
        save_figure,
    )
    from hybrid_opt.spec import SpecError, parse_spec

    _refuse(args, ("desired", "gamma", "u_max", "ke", "samples", "seed", "kpa_range", "dt"),
            "--method lyapunov --plot (the k_e axis is --ke-range LO:HI)")
    delta = _delta(args)
    ns = parse_spec("0.05:1:20" if args.n is None else args.n, "--n")
    if ns.size > 200:
        raise SpecError("--n: at most 200 values for the certificate map")
    lo, hi = (10.0, 1e6) if args.ke_range is None else _pair(args.ke_range, "--ke-range")
    if lo <= 0:
        raise SpecError("--ke-range: LO must be > 0 for the certificate map (log axis)")
    for path in (args.json, args.plot):
        if path not in (None, "-") and not Path(path).resolve().parent.is_dir():
            raise SpecError(f"folder of {path!r} does not exist")
    executor = "dask" if args.scheduler is not None else (
        "serial" if args.workers == 1 else "pool")
    cm = certificate_map(args.model, delta=delta, n=ns, ke_range=(lo, hi), preset=args.preset,
                         gain="none" if args.gain is None else args.gain, executor=executor,
                         scheduler=args.scheduler, workers=args.workers,
                         **parse_set(args.set))
    doc = {"method": "lyapunov", "model": cm.model, "delta": cm.delta, "gain": cm.gain,
           "params": cm.params, "n": cm.n.tolist(), "k_cert": cm.k_cert.tolist(),
           "k_rho": cm.k_rho.tolist(), "k_e": cm.k_e.tolist(), "rho": cm.rho.tolist()}
    text = json.dumps(doc, indent=1, allow_nan=False)
    save_figure(certificate_figure(cm), args.plot)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print(f"{cm.model} delta={cm.delta:g} gain={cm.gain}: common certificate on [0, k] / "
          f"first rho >= 1 (N/m)")
    for nv, kc, kr in zip(cm.n, cm.k_cert, cm.k_rho, strict=True):
        print(f"  n={nv:<6.3g} k_cert={kc:<12.6g} k_rho={kr:.6g}")
    print(f"figure: {args.plot}")
