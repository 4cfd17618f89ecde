"""``hybrid-opt stability`` (spectral radius on an ``(n, k_e)`` grid) and ``hybrid-opt
boundary`` (every ``rho = 1`` crossing in ``k_e``, per ``n``).

Everything is validated (SPECs, ranges, grid size, output folders) before any computation,
and files are written atomically after it, so an error leaves nothing behind.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

from hybrid_opt.analysis.stability import analyse_point, boundary, spectral_radius, stability_map
from hybrid_opt.cli._args import (
    SpecError,
    check_delta,
    check_outputs,
    parse_range,
    parse_spec,
)
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import add_robot_arguments, arm_params
from hybrid_opt.digital.lifted import check_size, memory_limit, sampled_stability_map, schedule
from hybrid_opt.digital.lifted import sampled_loop as lifted_loop
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.loop import Loop, loop
from hybrid_opt.runtime.cache import atomic_write_text
from symbolic.errors import HybridOptError

__all__ = ["add_parsers", "cmd_stability", "cmd_boundary"]

#: bytes per grid point held at once (parameters, A_dis of up to 4 x 4, eigenvalues, JSON)
_BYTES_PER_POINT = 600


def _echo(values: dict) -> dict:
    return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else float(v))
            for k, v in values.items()}


def _pairs(z) -> list | None:
    if z is None:
        return None
    return [None if not np.isfinite(c) else [float(c.real), float(c.imag)] for c in z]


def _model_values(args, params) -> Loop:
    """The model resolved at ``--preset``/``--set`` (its values and k_e slot)."""
    return loop(args.model, args.preset, **params)


def _save_plot(fig, path: str) -> None:
    from hybrid_opt.figures import save_figure

    save_figure(fig, path, dpi=100)


def _sampled(args, ns) -> dict | None:
    """The digital-loop options (``--sample-time``, ``--delay``), validated; None for the
    continuous analysis."""
    ts, td = getattr(args, "sample_time", None), getattr(args, "delay", None)
    if ts is None and td is None:
        return None
    if ts is None:
        raise SpecError("--delay needs --sample-time: the delay is a whole number of "
                        "controller samples")
    if not ts > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {ts:g}")
    td = 0.0 if td is None else td
    try:
        sch = schedule(args.delta, float(ns[0]), ts, td)
    except HybridOptError as exc:
        raise SpecError(f"--sample-time/--delay: {exc}") from None
    return {"sample_time": float(ts), "delay": sch.delay * sch.sample_time,
            "schedule": sch}


def _analysis(sampled: dict | None) -> dict:
    if sampled is None:
        return {"analysis": "continuous", "sample_time": None, "delay": None}
    return {"analysis": "sampled", "sample_time": sampled["sample_time"],
            "delay": sampled["delay"]}


def _point_row(pa, n: float, k_e: float | None) -> dict:
    row = {"n": n, "k_e": k_e, "spectral_radius": pa.spectral_radius,
           "stable": bool(pa.stable)}
    if pa.des is not None:
        row["eig_A_dis"] = _pairs(pa.des.eig_A_dis)
        row["eig_A_eq"] = _pairs(pa.des.eig_A_eq)
        row["des_note"] = pa.des.reason
    else:
        row["eig_A_dis"] = _pairs(np.linalg.eigvals(pa.A_dis))
        row["eig_A_eq"] = None
        row["max_real_part"] = pa.max_real_part
    return row


def cmd_stability(args) -> None:
    """``hybrid-opt stability``: spectral radius on an (n, k_e) grid."""
    check_delta(args.delta, finite=False)
    ns = parse_spec(args.n, "--n")
    no_ke = args.ke is None  # models without an environment stiffness (lwr-joint)
    kes = np.array([np.nan]) if no_ke else parse_spec(args.ke, "--ke")
    validate_inputs(delta=args.delta, n=ns, k_e=None if no_ke else kes)
    sampled = _sampled(args, ns)
    if sampled is not None:
        _cmd_stability_sampled(args, ns, kes, no_ke, sampled)
        return
    if no_ke and args.plot:
        raise SpecError("--plot draws an (n, k_e) map and needs --ke")
    points = ns.size * kes.size
    need = points * _BYTES_PER_POINT
    limit = memory_limit()
    if need > limit:
        raise SpecError(f"grid of {ns.size} x {kes.size} = {points} points would need about "
                        f"{need / 2**30:.1f} GiB; the limit is {limit / 2**30:.1f} GiB")
    check_outputs(args)
    params = arm_params(args)
    ctx = _model_values(args, params)
    if no_ke and ctx.ke_index is not None:
        raise SpecError(f"--ke is required for {args.model} (SPEC of k_e values in N/m)")
    ke0 = None if no_ke else float(kes[0])
    rows = []
    if points == 1:
        pa = analyse_point(args.model, delta=args.delta, n=float(ns[0]), k_e=ke0,
                           preset=args.preset, **params)
        rows.append(_point_row(pa, float(ns[0]), ke0))
        R = np.array([[pa.spectral_radius]])
    elif no_ke:
        R = np.array([[spectral_radius(args.model, delta=args.delta, n=float(nv), k_e=None,
                                       preset=args.preset, **params)] for nv in ns])
        rows = [{"n": float(nv), "k_e": None, "spectral_radius": float(r[0]),
                 "stable": bool(r[0] < 1)} for nv, r in zip(ns, R, strict=True)]
    else:
        R = stability_map(args.model, delta=args.delta, n=ns, k_e=kes, preset=args.preset,
                          **params)
        for i, nv in enumerate(ns):
            for j, kv in enumerate(kes):
                r = float(R[i, j])  # an overflowing map is reported as null, unstable
                rows.append({"n": float(nv), "k_e": float(kv),
                             "spectral_radius": r if np.isfinite(r) else None,
                             "stable": bool(r < 1)})
    doc = {"model": args.model, "params": _echo(ctx.values), "delta": float(args.delta),
           **_analysis(None), "points": rows}
    _write_stability(args, doc, rows, ns, kes, R)


def _cmd_stability_sampled(args, ns, kes, no_ke, sampled) -> None:
    """``stability --sample-time``: rho(Phi) of the digital loop
    (:mod:`hybrid_opt.digital.lifted`)."""
    params = arm_params(args)
    lp = lifted_loop(args.model, args.preset, **params)
    if no_ke and lp.ke_index is not None:
        raise SpecError(f"--ke is required for {args.model} (SPEC of k_e values in N/m)")
    if not no_ke and lp.ke_index is None:
        raise SpecError(f"{args.model} has no environment stiffness; omit --ke")
    if no_ke and args.plot:
        raise SpecError("--plot draws an (n, k_e) map and needs --ke")
    sch = sampled["schedule"]
    check_size(lp.laws, sch.delay, ns.size * kes.size)
    check_outputs(args)
    R, n_used = sampled_stability_map(args.model, delta=args.delta, n=ns,
                                      k_e=None if no_ke else kes,
                                      sample_time=sampled["sample_time"],
                                      delay=sampled["delay"], preset=args.preset, **params)
    rows = []
    for i, nv in enumerate(n_used):
        for j, kv in enumerate(kes):
            r = float(R[i, j])  # an overflowing product is reported as null, unstable
            rows.append({"n": float(nv), "k_e": None if no_ke else float(kv),
                         "spectral_radius": r if np.isfinite(r) else None,
                         "stable": bool(r < 1)})
    doc = {"model": args.model, "params": _echo(lp.values), "delta": float(args.delta),
           **_analysis(sampled), "points": rows}
    _write_stability(args, doc, rows, n_used, kes, R)


def _write_stability(args, doc, rows, ns, kes, R) -> None:
    outputs = []
    if args.json is not None:
        outputs.append(("json", json.dumps(doc, indent=1, allow_nan=False)))
    if args.csv:
        s = io.StringIO()
        w = csv.writer(s)
        w.writerow(["n", "k_e", "spectral_radius", "stable"])
        for r in rows:
            rho = math.inf if r["spectral_radius"] is None else r["spectral_radius"]
            w.writerow([repr(r["n"]), repr(r["k_e"]), repr(rho), r["stable"]])
        outputs.append(("csv", s.getvalue()))
    fig = None
    if args.plot:
        from hybrid_opt.figures.maps import stability_map_figure

        fig = stability_map_figure(args.model, ns, kes, R, args.delta)
    for kind, text in outputs:  # all computed: now write
        if kind == "json":
            emit_text(text, args.json)
        else:
            atomic_write_text(args.csv, text)
    if fig is not None:
        _save_plot(fig, args.plot)
    if args.json is None:
        for r in rows[:50]:
            ke = "-" if r["k_e"] is None else f"{r['k_e']:.6g}"
            rho = r["spectral_radius"]
            print(f"n={r['n']:<8.4g} k_e={ke:<12} rho={math.inf if rho is None else rho:.12g} "
                  f"{'stable' if r['stable'] else 'UNSTABLE'}")
        if len(rows) > 50:
            stable = sum(r["stable"] for r in rows)
            print(f"... {len(rows)} points, {stable} stable (use --json/--csv for all)")


def cmd_boundary(args) -> None:
    """``hybrid-opt boundary``: every rho = 1 crossing in k_e, per n."""
    check_delta(args.delta, finite=False)
    ns = parse_spec(args.n, "--n")
    lo, hi = parse_range(args.ke_range)
    validate_inputs(delta=args.delta, n=ns, k_e=np.array([lo, hi]))
    if ns.size > 10000:
        raise SpecError(f"--n: {ns.size} values; at most 10000 per boundary run")
    check_outputs(args)
    params = arm_params(args)
    ctx = _model_values(args, params)
    sampled = _sampled(args, ns)
    kw = {} if sampled is None else {"sample_time": sampled["sample_time"],
                                     "delay": sampled["delay"]}
    res = boundary(args.model, delta=args.delta, n=ns, ke_range=(lo, hi), preset=args.preset,
                   progress=False if args.quiet else None, **kw, **params)
    doc = {"model": args.model, "params": _echo(ctx.values), "delta": float(args.delta),
           **_analysis(sampled), "ke_range": [lo, hi],
           "results": [{"n": b.n, "critical_ke": b.critical_ke, "crossings": b.crossings,
                        "stable_intervals": b.stable_intervals} for b in res]}
    text = json.dumps(doc, indent=1, allow_nan=False)
    fig = None
    if args.plot:
        from hybrid_opt.figures.maps import boundary_figure

        fig = boundary_figure(args.model, res, lo, hi, args.delta)
    if args.json is not None:
        emit_text(text, args.json)
    if fig is not None:
        _save_plot(fig, args.plot)
    if args.json is None:
        for b in res:
            crit = "none" if b.critical_ke is None else f"{b.critical_ke:.10g}"
            iv = ", ".join(f"[{a:.6g}, {c:.6g}]" for a, c in b.stable_intervals) or "none"
            print(f"n={b.n:<8.4g} critical k_e={crit:<16} {len(b.crossings)} crossings; "
                  f"stable: {iv}")


def _add_sampled_options(p) -> None:
    p.add_argument("--sample-time", type=float, metavar="T_S",
                   help="analyse the digital loop at this controller period (s); default: "
                        "the continuous analysis")
    p.add_argument("--delay", type=float, metavar="T_D",
                   help="sensor delay on x, xdot, F_ext (s, whole samples; needs "
                        "--sample-time)")


def _add_model_arguments(p, n_help: str, ke: tuple[str, dict]) -> None:
    """The arguments ``stability`` and ``boundary`` share, in their help order: the model,
    ``--delta``, ``--n``, the ``k_e`` option ``ke`` (name, keywords), the parameters and
    the digital-loop options."""
    p.add_argument("model")
    p.add_argument("--delta", type=float, required=True, help="period in s (> 0)")
    p.add_argument("--n", required=True, help=n_help)
    p.add_argument(ke[0], **ke[1])
    p.add_argument("--preset")
    p.add_argument("--set", action="append", metavar="NAME=VALUE")
    p.add_argument("--dof", type=int, help="number of joints of the N-DOF models, 1..12 "
                                           "(default 2)")
    _add_sampled_options(p)


def add_parsers(sub) -> None:
    """Register ``stability`` and ``boundary`` on the CLI's sub-parser group."""
    s = sub.add_parser("stability", help="spectral radius of the one-period map on an n x k_e grid")
    _add_model_arguments(s, "SPEC: x, a,b,c or start:stop:count[:log]",
                         ("--ke", {"help": "SPEC of k_e values (N/m); omit for lwr-joint"}))
    s.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    add_robot_arguments(s)
    s.set_defaults(func=cmd_stability)

    b = sub.add_parser("boundary", help="every stability crossing in k_e, per n")
    _add_model_arguments(b, "SPEC of n values",
                         ("--ke-range", {"default": "1:1e7", "help": "LO:HI (default 1:1e7)"}))
    b.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    b.add_argument("--plot", metavar="F")
    b.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_robot_arguments(b)
    b.set_defaults(func=cmd_boundary)
