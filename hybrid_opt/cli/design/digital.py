"""``hybrid-opt design MODEL --method moore-penrose|gamma|kpa|robust --sample-time T_S
[--delay T_D]``: the design on the digital loop's lifted map Phi
(:mod:`hybrid_opt.design.digital.moore_penrose`, ``digital_gamma``, ``digital_kpa``,
``digital_robust``), beside the continuous design applied to it (JSON: ``points``, each
with ``digital`` and ``continuous_applied``, both with ``spectral_radius`` and
``tracking``). ``rigid-ndof-linear`` and ``flexible-ndof-linear`` take ``--method
moore-penrose`` with the arm options (:func:`cmd_arm_digital`,
:mod:`hybrid_opt.design.digital.arm_gain`)."""

from __future__ import annotations

import json
from dataclasses import asdict

from hybrid_opt.cli._args import SpecError, check_delta, parse_set, parse_spec, refuse_unused
from hybrid_opt.cli._io import emit_text
from hybrid_opt.design import DesignError
from hybrid_opt.models.inputs import validate_inputs

__all__ = ["cmd_digital", "cmd_arm_digital", "MAX_POINTS", "DIGITAL_METHODS"]

#: largest number of digital design points per run
MAX_POINTS = 2000


#: the methods designed on the digital loop's Phi with --sample-time/--delay
DIGITAL_METHODS = ("moore-penrose", "gamma", "kpa", "robust")


def cmd_digital(args) -> None:
    """The design of ``--method`` on Phi beside the continuous design applied to it."""
    if args.method not in DIGITAL_METHODS:
        raise DesignError("--sample-time/--delay (design on the digital loop) are for "
                          f"--method {', '.join(DIGITAL_METHODS)} and schedule, not "
                          f"{args.method}")
    if args.sample_time is None:
        raise SpecError("--delay needs --sample-time: the delay is a whole number of "
                        "controller samples")
    if not args.sample_time > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {args.sample_time:g}")
    own = {"kpa": ("kpa_range",), "robust": ("ke_range",)}.get(args.method, ())
    refuse_unused(args, tuple(k for k in ("u_max", "ke_range", "gain", "samples", "seed",
                                          "kpa_range", "dt", "export_c", "scheduler",
                                          "workers", "cells", "ke_error", "cell_points",
                                          "certify", "objective", "n_bounds",
                                          "delta_bounds") if k not in own),
                  f"is not used by --method {args.method} on the digital loop")
    {"gamma": _cmd_gamma, "kpa": _cmd_kpa, "robust": _cmd_robust,
     "moore-penrose": _cmd_moore_penrose}[args.method](args)


def _delay(args) -> float:
    return 0.0 if args.delay is None else args.delay


def _emit(args, doc: dict, lines: list[str], x: str = "n") -> None:
    text = json.dumps(doc, indent=1, allow_nan=False)
    _plot(args, doc, x)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print("\n".join(lines))


def _compare(label: str, d: dict, c: dict) -> list[str]:
    def tr(v):
        return "diverges" if v is None else f"{v:.4g}"
    return [f"  {label:<26} rho(Phi) {d['spectral_radius']:<10.5g} tracking "
            f"{tr(d['tracking'])}",
            f"  {'continuous design on Phi':<26} rho(Phi) {c['spectral_radius']:<10.5g} "
            f"tracking {tr(c['tracking'])}"]


def _cmd_kpa(args) -> None:
    """``lwr-joint --method kpa``: K_pa on Phi and the continuous K_pa applied to it."""
    from hybrid_opt.cli.design.kpa import kpa_inputs
    from hybrid_opt.design.digital.kpa import digital_kpa

    r = digital_kpa(**kpa_inputs(args), sample_time=args.sample_time, delay=_delay(args))
    d, c = r.digital, r.continuous_applied
    doc = {"model": "lwr-joint", "method": "kpa", "analysis": "sampled", **r.to_dict(),
           "points": [{"n": r.n, "digital": d, "continuous_applied": c}]}
    _emit(args, doc, [f"lwr-joint K_pa on Phi ({r.desired}, n={r.n:g}, T_s={r.sample_time:g}"
                      f" s, delay {r.delay:g} s): K_pa = {d['k_pa']:+.5g} (continuous "
                      f"{c['k_pa']:+.5g})",
                      *_compare("designed on Phi", d, c)])


def _cmd_robust(args) -> None:
    """``--method robust``: the widest stable k_e range on Phi and the continuous robust
    gain applied to it."""
    from hybrid_opt.cli._args import parse_pair
    from hybrid_opt.design.digital.robust import digital_robust_range

    delta = 0.05 if args.delta is None else args.delta
    check_delta(delta)
    ns = parse_spec("0.5" if args.n is None else args.n, "--n")
    if ns.size != 1:
        raise SpecError("--method robust on the digital loop takes one --n value")
    lo, cap = (0.0, 1e6) if args.ke_range is None else parse_pair(args.ke_range, "--ke-range")
    if lo != 0.0:
        raise SpecError("--ke-range for --method robust is 0:CAP (the interval starts at "
                        "k_e = 0)")
    ke = parse_spec("0" if args.ke is None else args.ke, "--ke")
    if ke.size != 1:
        raise SpecError("--ke: one nominal stiffness for --method robust on the digital loop")
    validate_inputs(delta=delta, n=ns, k_e=ke)
    r = digital_robust_range(args.model, delta=delta, n=float(ns[0]),
                             sample_time=args.sample_time, delay=_delay(args),
                             preset=args.preset, ke_cap=cap, desired=args.desired,
                             k_nominal=float(ke[0]), **parse_set(args.set))
    row = asdict(r)
    d = {"K_h": r.K_h, "k_max": r.k_max_digital, "spectral_radius": r.rho_digital,
         "tracking": r.tracking_digital}
    c = {"K_h": r.K_continuous, "k_max": r.k_max_continuous_design,
         "spectral_radius": r.rho_continuous_design, "tracking": r.tracking_continuous_design,
         "k_max_continuous_switch_loop": r.k_max_continuous_switch_loop,
         "k_max_continuous_loop": r.k_max_continuous_loop}
    doc = {"method": "robust", "analysis": "sampled", **row,
           "points": [{"n": r.n, "digital": d, "continuous_applied": c}]}
    _emit(args, doc, [f"{r.model} robust range on Phi (n={r.n:g}, T_s={r.sample_time:g} s, "
                      f"delay {r.delay:g} s): stable k_e in [0, {r.k_max_digital:.6g}] N/m; "
                      "continuous design's gain in its switch form (3.94), as applied: on Phi "
                      f"[0, {r.k_max_continuous_design:.6g}], on A_dis "
                      f"[0, {r.k_max_continuous_switch_loop:.6g}] (as designed, on X_i(t_k), "
                      f"on A_dis [0, {r.k_max_continuous_loop:.6g}])",
                      *_compare("designed on Phi", d, c),
                      "  (rho: the largest rho(Phi) on [0, k_max of the digital design])"])


def _cmd_gamma(args) -> None:
    """``--method gamma``: gamma(n) on Phi and the continuous gamma(n) applied to it."""
    from hybrid_opt.design.digital.gamma import digital_optimal_gamma, to_json

    if args.gamma is not None or args.desired not in (None, "combined"):
        raise DesignError("--method gamma optimises gamma of --desired combined (5.111); "
                          "drop --gamma/--desired")
    delta = 0.025 if args.delta is None else args.delta
    check_delta(delta)
    ns = parse_spec("0.1:0.9:9" if args.n is None else args.n, "--n")
    kes = parse_spec("0,100,1000" if args.ke is None else args.ke, "--ke")
    validate_inputs(delta=delta, n=ns, k_e=kes)
    if ns.size > 64 or kes.size > 16:
        raise SpecError("--method gamma on the digital loop: at most 64 --n and 16 --ke values")
    r = digital_optimal_gamma(args.model, delta=delta, n=ns, k_e=kes,
                              sample_time=args.sample_time,
                              delay=0.0 if args.delay is None else args.delay,
                              preset=args.preset, **parse_set(args.set))
    doc = to_json(r)
    text = json.dumps(doc, indent=1, allow_nan=False)
    _plot(args, doc)
    if args.json is not None:
        emit_text(text, args.json)
        return
    print(f"T_s={r.sample_time:g} s delay={r.delay:g} s delta={r.delta:g} s; rho(Phi) max "
          f"over k_e {', '.join(f'{k:g}' for k in r.k_e)}")
    print("J: the design's objective on Phi (tracking + gain penalty); family: the line of "
          "gains the optimum lies on (digital: Moore-Penrose on Phi, continuous: the "
          "continuous gains at the reset sample)")
    print(f"{'n':>6} | {'gamma':>8} {'family':>10} {'J':>10} {'rho':>9} {'tracking':>10} | "
          f"continuous applied: {'gamma':>8} {'J':>10} {'rho':>9} {'tracking':>10}")
    for p in doc["points"]:
        d, c = p["digital"], p["continuous_applied"]
        flag = "" if d["feasible"] else "  (no gamma meets rho <= 1 - margin)"
        print(f"{p['n']:6.3g} | {_f(d['gamma'], '8.4f')} {d['family']:>10} "
              f"{_f(d['objective'], '10.4g')} {_f(d['spectral_radius'], '9.5g')} "
              f"{_f(d['tracking'], '10.4g')} | {'':20}{_f(c['gamma'], '8.4f')} "
              f"{_f(c['objective'], '10.4g')} {_f(c['spectral_radius'], '9.5g')} "
              f"{_f(c['tracking'], '10.4g')}{flag}")


def _f(v, fmt: str) -> str:
    """A number of the JSON document for the table; null (not finite) as ``inf``."""
    return format(float("inf") if v is None else v, fmt)


def _plot(args, doc: dict, x: str = "n") -> None:
    """``--plot FILE``: :func:`hybrid_opt.figures.digital_designs.digital_design_figure`
    (its folder checked in cmd_design), written after the computation."""
    if getattr(args, "plot", None) is None:
        return
    from hybrid_opt.figures import save_figure
    from hybrid_opt.figures.digital_designs import digital_design_figure

    save_figure(digital_design_figure(doc, x), args.plot)


def _cmd_moore_penrose(args) -> None:
    """``--method moore-penrose``: K_h on Phi at each point of the grid."""
    from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain
    from hybrid_opt.runtime.progress import track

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
    text = json.dumps(doc, indent=1, allow_nan=False)
    _plot(args, {"model": rows[0]["model"], "method": "moore-penrose", "delta": delta,
                 "sample_time": rows[0]["sample_time"], "delay": rows[0]["delay"],
                 "points": [{"n": r["n"], "k_e": r["k_e"],
                             "digital": {"spectral_radius": r["rho_digital"],
                                         "tracking": r["tracking_digital"]},
                             "continuous_applied": {
                                 "spectral_radius": r["rho_continuous_design"],
                                 "tracking": r["tracking_continuous_design"]}}
                            for r in rows]}, "k_e" if kes.size > 1 else "n")
    if args.json is not None:
        emit_text(text, args.json)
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


def cmd_arm_digital(args) -> None:
    """``design rigid-ndof-linear|flexible-ndof-linear --method moore-penrose --sample-time
    T_S [--delay T_D]``: the N x 4N gain on the arm's Phi beside the continuous gain applied
    to it, per (n, k_e) (``--ke`` multiplies ``--ke-cartesian``'s shape)."""
    from hybrid_opt.cli.robot import arm_params
    from hybrid_opt.design.digital.arm_gain import ARM_DIGITAL_MODELS, arm_digital_gain

    if args.model not in ARM_DIGITAL_MODELS:
        raise DesignError(f"--sample-time/--delay (the digital loop) of the arms are for "
                          f"{', '.join(ARM_DIGITAL_MODELS)} --method moore-penrose, not "
                          f"{args.model}")
    if args.sample_time is None:
        raise SpecError("--delay needs --sample-time: the delay is a whole number of "
                        "controller samples")
    if not args.sample_time > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {args.sample_time:g}")
    delta = 0.05 if args.delta is None else args.delta
    check_delta(delta)
    ns = parse_spec("0.5" if args.n is None else args.n, "--n")
    kes = parse_spec("100" if args.ke is None else args.ke, "--ke")
    validate_inputs(delta=delta, n=ns, k_e=kes)
    if ns.size * kes.size > MAX_POINTS:
        raise SpecError(f"grid of {ns.size} x {kes.size} points; at most {MAX_POINTS} per run")
    params = arm_params(args)
    rows = [arm_digital_gain(args.model, delta=delta, n=float(nv), k_e=float(kv),
                             sample_time=args.sample_time, delay=_delay(args),
                             desired=args.desired, gamma=args.gamma, preset=args.preset,
                             **params).to_dict()
            for nv in ns for kv in kes]
    head = {"method": "moore-penrose", "analysis": "sampled"}
    doc = {**head, **rows[0]} if len(rows) == 1 else [{**head, **r} for r in rows]
    if args.json is not None:
        emit_text(json.dumps(doc, indent=1, allow_nan=False), args.json)
        return
    for r in rows[:50]:
        print(f"n={r['n']:<8.4g} k_e={r['k_e']:<10.6g} K_h(Phi) {r['dof']}x{4 * r['dof']} rho "
              f"{r['rho_digital']:.6g} tracking {r['tracking_digital']:.3g} | continuous "
              f"K_switch rho {r['rho_continuous_design']:.6g} tracking "
              f"{r['tracking_continuous_design']:.3g} | open rho {r['rho_open']:.6g}")
    if len(rows) > 50:
        print(f"... {len(rows)} points (use --json for all)")
