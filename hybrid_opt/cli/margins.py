"""The ``margins`` sub-command: critical delay, critical gain and largest sample time of the
digital loop per (n, k_e) (:mod:`hybrid_opt.analysis.margins`), for the 1-DOF models and
the arms (``--dof``, ``--urdf``/``--robot``, ``--q``, ``--ee``, ``--ke-cartesian``; there
``--ke`` multiplies the stiffness shape and the gain search is over a scale of ``K_p``).

Everything is validated before any computation; the JSON is written once, at the end.
"""

from __future__ import annotations

import json

import numpy as np

from hybrid_opt.analysis.margins import (
    ARM_KP_SCALE_RANGE,
    ARM_POINTS_PER_DECADE,
    DELAY_CAP,
    KP_RANGE,
    margins,
)
from hybrid_opt.analysis.results import echo_params
from hybrid_opt.cli._args import SpecError, check_outputs, parse_range, parse_spec
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import add_robot_arguments, arm_params
from hybrid_opt.digital.arms import ARM_MODELS
from hybrid_opt.digital.lifted import check_size, delay_samples, sampled_loop, schedule
from hybrid_opt.runtime.jsonable import finite_or_none
from symbolic.errors import HybridOptError

#: most (n, k_e) points of one run (about a second each; an arm's about ten)
MAX_POINTS = 2000


def cmd_margins(args) -> None:
    """``hybrid-opt margins``: one line (or one JSON point) per (n, k_e)."""
    if not args.delta > 0:
        raise SpecError(f"--delta must be > 0 (the period in s), got {args.delta:g}")
    if not args.sample_time > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {args.sample_time:g}")
    ns = parse_spec(args.n, "--n")
    kes = [None] if args.ke is None else list(parse_spec(args.ke, "--ke"))
    if ns.size * len(kes) > MAX_POINTS:
        raise SpecError(f"{ns.size} x {len(kes)} points; margins takes about a second per "
                        f"point: at most {MAX_POINTS} per run")
    params = arm_params(args)
    if np.any((ns < 0) | (ns > 1)):
        raise SpecError("--n: n must lie in [0, 1] (admittance fraction)")
    try:
        sch = schedule(args.delta, float(ns[0]), args.sample_time, args.delay)
    except HybridOptError as exc:
        raise SpecError(f"--delta/--sample-time/--delay: {exc}") from None
    try:
        cap = None if args.max_delay is None else delay_samples(args.max_delay,
                                                                sch.sample_time)
    except HybridOptError as exc:
        raise SpecError(f"--max-delay: {exc}".replace("delay must", "it must")) from None
    kp = None if args.kp_range is None else parse_range(args.kp_range, "--kp-range")
    if kp is not None and kp[0] <= 0:
        raise SpecError(f"--kp-range: need 0 < LO < HI, got {args.kp_range!r}")
    check_outputs(args)
    lp = sampled_loop(args.model, args.preset, **params)
    if args.ke is None and lp.ke_index is not None:
        raise SpecError(f"--ke is required for {args.model} (SPEC of k_e values in N/m)")
    if args.ke is not None and lp.ke_index is None:
        raise SpecError(f"{args.model} has no environment stiffness; omit --ke")
    check_size(lp.laws, max(sch.delay, cap or DELAY_CAP))
    points = []
    for nv in ns:
        for kv in kes:
            with np.errstate(all="ignore"):  # an overflowing point: rho = inf, unstable
                m = margins(args.model, delta=args.delta, n=float(nv),
                            k_e=None if kv is None else float(kv),
                            sample_time=args.sample_time, delay=args.delay,
                            preset=args.preset,
                            max_delay=None if cap is None else cap * sch.sample_time,
                            kp_range=kp, **params)
            points.append({k: finite_or_none(v) for k, v in m.as_dict().items()})
    doc = {"model": args.model,
           "params": echo_params({k: v for k, v in lp.values.items() if k != "k_e"}),
           "delta": float(args.delta), "sample_time": float(sch.sample_time),
           "delay": sch.delay * sch.sample_time, "points": points}
    if args.json is not None:
        emit_text(json.dumps(doc, indent=1, allow_nan=False), args.json)
        return
    gain = "K_p scale" if args.model in ARM_MODELS else "K_p"
    for p in points:
        ke = "-" if p["k_e"] is None else f"{p['k_e']:.6g}"
        print(f"n={p['n']:<6.4g} k_e={ke:<10} rho sampled="
              f"{_g(p['sampled_spectral_radius'], 'inf')} "
              f"continuous={_g(p['continuous_spectral_radius'], 'inf')}  critical delay="
              f"{_g(p['critical_delay'])} s{' (cap)' if p['delay_capped'] else ''}  "
              f"critical {gain}={_g(p['critical_gain'])}  max T_s={_g(p['max_sample_time'])} s")


def _g(v, missing: str = "none") -> str:
    """A number of the JSON points for the table; ``missing`` for null (a spectral radius
    is null when it overflows: inf, unstable)."""
    return missing if v is None else f"{v:.6g}"


def add_parser(sub) -> None:
    """Register ``margins`` on the CLI's sub-parser group."""
    m = sub.add_parser("margins", help="critical delay, critical gain and largest sample "
                                       "time of the digital loop")
    m.add_argument("model")
    m.add_argument("--preset")
    m.add_argument("--set", action="append", metavar="NAME=VALUE")
    m.add_argument("--dof", type=int, help="number of joints of the N-DOF models, 1..12 "
                                           "(default 2)")
    m.add_argument("--delta", type=float, required=True, help="period in s (> 0)")
    m.add_argument("--n", required=True, help="SPEC of n values")
    m.add_argument("--ke", help="SPEC of k_e values (N/m); omit for lwr-joint")
    m.add_argument("--sample-time", type=float, required=True, metavar="T_S",
                   help="controller period (s)")
    m.add_argument("--delay", type=float, default=0.0, metavar="T_D",
                   help="sensor delay (s, whole samples; default 0)")
    m.add_argument("--max-delay", type=float, metavar="T",
                   help=f"cap of the critical-delay search (s; default {DELAY_CAP} samples)")
    m.add_argument("--kp-range", metavar="LO:HI",
                   help=f"K_p range of the critical-gain search (default "
                        f"{KP_RANGE[0]:g}:{KP_RANGE[1]:g}); for the arms a range of the "
                        f"scale c of K_p -> c K_p (default {ARM_KP_SCALE_RANGE[0]:g}:"
                        f"{ARM_KP_SCALE_RANGE[1]:g}, {ARM_POINTS_PER_DECADE} per decade)")
    m.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    add_robot_arguments(m)
    m.set_defaults(func=cmd_margins)
