"""``hybrid-opt design MODEL
--method schedule --ke-range LO:HI --cells K [--n GRID] [--ke-error E] [--cell-points P]
[--sample-time S] [--delay S] [--choose sampled|map] [--score-noise SIGMA]
[--mass-error E] [--certify] [--json FILE]``: the gain schedule of
:mod:`hybrid_opt.adaptive.schedule` (:func:`cmd_schedule`), as JSON and a summary."""

from __future__ import annotations

import json

from hybrid_opt.adaptive.schedule import (
    CELL_POINTS,
    DEFAULT_N_GRID,
    KE_ERROR,
    GainSchedule,
    design_schedule,
)
from hybrid_opt.adaptive.tune import NOISE
from hybrid_opt.cli._args import (
    SpecError,
    check_delta,
    parse_range,
    parse_set,
    parse_spec,
    refuse_unused,
)
from hybrid_opt.cli._io import emit_text

__all__ = ["add_arguments", "refuse_schedule_options", "cmd_schedule", "summary", "OPTIONS"]

#: the options only --method schedule uses (argparse dest names)
OPTIONS = ("cells", "ke_error", "cell_points", "sample_time", "delay", "certify", "choose",
           "score_noise", "mass_error")


def add_arguments(d) -> None:
    """Register the schedule options on the ``design`` parser ``d``."""
    d.add_argument("--cells", type=int, default=None, metavar="K",
                   help="schedule: number of k_e cells over --ke-range (uniform in log(1+k_e))")
    d.add_argument("--ke-error", type=float, default=None, metavar="E",
                   help=f"schedule: estimator's relative worst-case error (default {KE_ERROR})")
    d.add_argument("--cell-points", type=int, default=None, metavar="P",
                   help=f"schedule: k_e points per cell (default {CELL_POINTS})")
    d.add_argument("--sample-time", type=float, default=None, metavar="S",
                   help="schedule: the digital loop's sample time (lifted map); default: the "
                        "continuous map")
    d.add_argument("--delay", type=float, default=None, metavar="S",
                   help="schedule: sensor delay (s, whole samples; needs --sample-time)")
    d.add_argument("--certify", action="store_true", default=None,
                   help="schedule: common quadratic certificate or dwell time")
    d.add_argument("--choose", choices=["sampled", "map"], default=None,
                   help="schedule: each cell's gains chosen by sampled impact runs (default; "
                        "hybrid_opt.adaptive.tune) or by the continuous-map tracking J")
    d.add_argument("--score-noise", type=float, default=None, metavar="SIGMA",
                   help=f"schedule: force noise of the sampled scoring runs (N, default "
                        f"{NOISE:g})")
    d.add_argument("--mass-error", type=float, default=None, metavar="E",
                   help="schedule: score each candidate by its worst run over m_hat = m, "
                        "m (1 - E), m (1 + E) (default 0: exact m_hat; 3x the runs)")


def refuse_schedule_options(args) -> None:
    """One-line error when a schedule option is given to another method."""
    refuse_unused(args, OPTIONS, f"is for --method schedule, not {args.method}")


def cmd_schedule(args) -> None:
    """``hybrid-opt design MODEL --method schedule``: the table, and with ``--certify`` which
    of (a) a common certificate / (b) a dwell time holds."""
    refuse_unused(args, ("u_max", "gain", "samples", "ke", "kpa_range", "dt", "objective",
                         "n_bounds", "delta_bounds", "plot", "export_c", "scheduler",
                         "workers"), "is not used by --method schedule")
    if args.ke_range is None:
        raise SpecError("--method schedule needs --ke-range LO:HI (N/m, 0 <= LO < HI)")
    if args.cells is None:
        raise SpecError("--method schedule needs --cells K (an integer >= 1)")
    ke_range = parse_range(args.ke_range, "--ke-range")
    delta = check_delta(0.05 if args.delta is None else args.delta)
    ns = DEFAULT_N_GRID if args.n is None else tuple(parse_spec(args.n, "--n"))
    params = parse_set(args.set)
    kw = {}
    if args.ke_error is not None:
        kw["ke_error"] = args.ke_error
    if args.cell_points is not None:
        kw["cell_points"] = args.cell_points
    if args.gamma is not None:
        kw["gamma"] = args.gamma
    if args.choose is not None:
        kw["choose"] = args.choose
    if args.score_noise is not None:
        if args.choose == "map":
            raise SpecError("--score-noise is for --choose sampled (the scoring runs)")
        if not args.score_noise >= 0:
            raise SpecError(f"--score-noise must be a force noise >= 0 (N), got "
                            f"{args.score_noise:g}")
        kw["noise"] = args.score_noise
    if args.mass_error is not None:
        if args.choose == "map":
            raise SpecError("--mass-error is for --choose sampled (the scoring runs)")
        if not 0 <= args.mass_error < 1:
            raise SpecError(f"--mass-error must lie in [0, 1), got {args.mass_error:g}")
        kw["mass_error"] = args.mass_error
    seed = 0 if args.seed is None else args.seed
    s = design_schedule(args.model, ke_range=ke_range, cells=args.cells, delta=delta,
                        n_grid=ns, desired=args.desired, sample_time=args.sample_time,
                        delay=0.0 if args.delay is None else args.delay,
                        certify=bool(args.certify), seed=seed,
                        preset=args.preset, **kw, **params)
    text = json.dumps(s.to_dict(), indent=1, allow_nan=False)  # fails before writing
    if args.json == "-":
        emit_text(text, "-")
        return
    if args.json is not None:
        emit_text(text, args.json)
    print(summary(s))


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def summary(s: GainSchedule) -> str:
    """The table and the certificate in a few lines."""
    loop = ("continuous map" if s.sample_time is None else
            f"sampled T_s={s.sample_time:g} s, delay {s.delay:g} s (lifted map)")
    lines = [f"{s.model} schedule: {len(s.cells)} cells, k_e in [{s.ke_range[0]:g}, "
             f"{s.ke_range[1]:g}] N/m, delta={s.delta:g} s, {loop}, estimator error "
             f"{100 * s.ke_error:g} %, lookup piecewise constant",
             f"  {'k_e from':>10} {'to':>10} {'n':>6}  {'K_switch':<28} {'rho max':>8} "
             f"{'w/ error':>8} {'J worst':>10}"]
    for c in s.cells:
        K = "[" + ", ".join(f"{v:.5g}" for v in c.k_switch) + "]"
        lines.append(f"  {c.ke_lo:>10.4g} {c.ke_hi:>10.4g} {c.n:>6.3g}  {K:<28} "
                     f"{_fmt(c.rho_max):>8} {_fmt(c.rho_max_error):>8} {_fmt(c.tracking):>10}")
    cert = s.certificate
    if cert is None:
        lines.append("  not certified (run with --certify)")
        return "\n".join(lines)
    what = "with the estimator's error" if cert["with_estimator_error"] else "nominal"
    if cert["kind"] == "common":
        lines.append(f"certificate ({what}): common quadratic Lyapunov function over "
                     f"{cert['maps']} maps (margin {cert['margin']:.3g}, contraction "
                     f"{cert['contraction']:.4g}); stable under arbitrary switching; no "
                     "dwell time needed")
    elif cert["kind"] == "dwell":
        v = cert["verification"]
        check = "" if v is None else (
            f"; brute force: {v['sequences']} random sequences, growth rate "
            f"{v['growth_rate']:.3g}/period, periodic radius {v['periodic_radius']:.4g}: "
            f"{'stable' if v['stable'] else 'NOT stable'}")
        lines.append(f"certificate ({what}): no common quadratic certificate; dwell time "
                     f"{s.dwell_periods} periods ({s.dwell_periods * s.delta:g} s) between "
                     f"gain changes{check}")
    else:
        lines.append(f"certificate ({what}): NONE - no common certificate and no dwell time "
                     "(a cell has no certificate of its own, or no dwell time up to "
                     "the search cap)")
    nom = cert["nominal"]
    if cert["with_estimator_error"]:
        if nom["certified"]:
            held = "common certificate"
        elif nom["dwell_periods"] is not None:
            held = f"dwell time {nom['dwell_periods']} periods"
        else:
            held = "none"
        lines.append(f"  nominal (exact k_e): {held}")
    return "\n".join(lines)
