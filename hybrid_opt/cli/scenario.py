"""``hybrid-opt simulate MODEL --controller scheduled --schedule S.json --profile P``: the
scheduled hybrid with online stiffness estimation on a stiffness profile
(:mod:`hybrid_opt.adaptive.compare`), optionally side by side with impedance, admittance and
every fixed-n hybrid of the schedule (``--compare``)."""

from __future__ import annotations

import json
from pathlib import Path

from hybrid_opt.cli._args import UsageError
from hybrid_opt.cli._io import emit_text, jsonable
from hybrid_opt.runtime.jsonable import finite_or_none

__all__ = ["add_arguments", "cmd_scenario", "wants_scenario", "read_profile"]


def add_arguments(s) -> None:
    """The scenario options of ``simulate``."""
    g = s.add_argument_group("scheduled controller on a stiffness profile")
    g.add_argument("--schedule", metavar="FILE",
                   help="gain schedule JSON (design --method schedule --json FILE)")
    g.add_argument("--profile", metavar="PROFILE",
                   help='JSON file or inline JSON list of {"x_from","x_to","k_e"} or '
                        '{"t_from","t_to","k_e"} segments')
    g.add_argument("--estimator", choices=["rls", "kalman"],
                   help="stiffness estimator (default rls)")
    g.add_argument("--forgetting", type=float,
                   help="RLS forgetting factor in (0, 1] (default 0.98; not an option of "
                        "--estimator kalman)")
    g.add_argument("--dwell", type=int, help="periods between gain changes (default 1; the "
                                             "certificate's dwell_periods is a condition on "
                                             "the environment, not enforced)")
    g.add_argument("--compare", action="store_true",
                   help="also impedance, admittance and each fixed-n hybrid of the schedule")
    g.add_argument("--noise-states", type=float,
                   help="sigma of the position / velocity measurement noise (default 0; "
                        "sampled runs)")


def wants_scenario(args) -> bool:
    """Whether ``simulate`` runs a scenario (``--controller scheduled`` or a profile)."""
    return args.controller == "scheduled" or args.profile is not None \
        or args.schedule is not None


def read_profile(text: str):
    """``--profile``: inline JSON (starting with ``[`` or ``{``) or a file."""
    from hybrid_opt.adaptive.profile import load_profile, parse_profile

    if text.lstrip().startswith(("[", "{")):
        return parse_profile(text)
    return load_profile(Path(text))


def cmd_scenario(args) -> None:
    """Run the scenario and print the metrics table (or ``--json``)."""
    from hybrid_opt.adaptive.compare import SURFACE, compare_scenario, summary_lines
    from hybrid_opt.adaptive.schedule import load_schedule

    if args.controller != "scheduled":
        raise UsageError("--schedule/--profile run the scheduled controller: use "
                         "--controller scheduled (and --compare for the others)")
    if args.schedule is None or args.profile is None:
        raise UsageError("--controller scheduled needs --schedule FILE and --profile PROFILE")
    # the options this mode ignores were refused by hybrid_opt.cli.simulate.refuse_ignored
    if args.sample_time != args.dt:
        raise UsageError(f"--controller scheduled samples at every step: --sample-time "
                         f"{args.sample_time:g} must equal --dt {args.dt:g}")
    profile = read_profile(args.profile)
    from hybrid_opt.adaptive.estimator import RLSEstimator

    if args.forgetting is not None and args.estimator != "rls":
        raise UsageError("--forgetting is an option of --estimator rls; the Kalman filter "
                         "has none")
    if args.forgetting is not None:
        RLSEstimator(forgetting=args.forgetting)  # the forgetting factor, before any run
    schedule = load_schedule(args.schedule, model=None)
    controllers = (("impedance", "admittance", "fixed", "scheduled") if args.compare
                   else ("scheduled",))
    surface = SURFACE if args.surface is None else args.surface
    x_init = args.x_init if isinstance(args.x_init, float | int) else None
    if x_init is None:
        raise UsageError("--x-init must be one number for the 1-DOF scenario")
    cmp = compare_scenario(args.model, profile, schedule, controllers=controllers,
                           estimator=args.estimator, forgetting=args.forgetting,
                           duration=args.duration, dt=args.dt, delay=args.delay,
                           noise=args.noise, noise_states=args.noise_states, m_hat=args.m_hat,
                           seed=args.seed, x_init=float(x_init), surface=surface,
                           dwell=args.dwell, preset=args.preset)
    if args.json is not None:
        doc = {"model": cmp.model, "profile": cmp.profile.to_list(), "settings": cmp.settings,
               "schedule": {"certified": cmp.schedule.certified,
                            "dwell_periods": cmp.schedule.dwell_periods},
               "rows": cmp.rows(),
               "runs": [{"label": r.label, "t": r.t, "x": r.x, "x_ideal": r.x_ideal,
                         "force": r.force, "k_hat": r.k_hat, "n": r.n, "cell": r.cell,
                         "diverged_at": r.diverged_at} for r in cmp.runs]}
        emit_text(json.dumps(finite_or_none(jsonable(doc))) + "\n", args.json)
        return
    print(f"{cmp.model} scenario: {cmp.profile.kind} profile, {args.estimator} estimator, "
          f"delta {cmp.schedule.delta:g} s, dwell {cmp.settings['dwell']} period(s), "
          f"delay {args.delay:g} s, noise {args.noise:g} N")
    print("\n".join(summary_lines(cmp)))
