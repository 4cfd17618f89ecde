"""``hybrid-opt scenarios MODEL``: the scenario library (:mod:`hybrid_opt.adaptive.scenarios`)
run with one gain schedule - scheduled RMS, the best fixed controller of the same
``--compare`` table (impedance and admittance included), their ratio, impedance's RMS.

The schedule is ``--schedule FILE`` or designed here with the defaults of ``design --method
schedule`` (``--ke-range``, default 0:50000 for the stiff wall; ``--cells``, default 8;
``--sample-time``, default 1 ms; ``--delay``: the delay the schedule is designed for,
default each scenario's own - one schedule per delay of the library, since the delay is a
design input).  Everything is validated before any run.
"""

from __future__ import annotations

import json

from hybrid_opt.cli._args import SpecError, parse_range, parse_set
from hybrid_opt.cli._io import emit_text, jsonable
from hybrid_opt.runtime.jsonable import finite_or_none

__all__ = ["add_parser", "cmd_scenarios"]


def cmd_scenarios(args) -> None:
    """Run the library and print the table (or ``--json``)."""
    from hybrid_opt.adaptive.scenarios import KE_RANGE, get_scenario, run_library, scenario_names
    from hybrid_opt.adaptive.schedule import design_schedule, load_schedule

    if args.list:
        for name in scenario_names():
            sc = get_scenario(name)
            print(f"{name:<10} {sc.description}; noise {sc.noise:g} N, delay "
                  f"{sc.delay * 1e3:g} ms, m_hat {sc.m_hat:g} m")
        return
    names = scenario_names() if args.only is None else [v.strip() for v in
                                                        args.only.split(",") if v.strip()]
    for name in names:
        get_scenario(name)  # one-line error naming the valid ones
    schedules = {}
    if args.schedule is not None:
        given = [f for f in ("ke_range", "cells", "sample_time", "delay", "set")
                 if getattr(args, f) is not None]
        if given:
            raise SpecError(f"--{given[0].replace('_', '-')} designs a schedule; it does not "
                            "apply with --schedule FILE")
        one = load_schedule(args.schedule, model=None)
    else:
        ke = KE_RANGE if args.ke_range is None else parse_range(args.ke_range, "--ke-range")
        cells = 8 if args.cells is None else args.cells
        if cells < 1:
            raise SpecError(f"--cells must be an integer >= 1, got {cells}")
        ts = 0.001 if args.sample_time is None else args.sample_time
        params = parse_set(args.set)
        # the sensor delay is a design input: one schedule per delay (each scenario's own,
        # or --delay for all)
        delays = sorted({get_scenario(n).delay if args.delay is None else args.delay
                         for n in names})
        for d in delays:
            schedules[d] = design_schedule(args.model, ke_range=ke, cells=cells,
                                           delta=args.delta, sample_time=ts, delay=d,
                                           certify=False, preset=args.preset, **params)
    table = []
    for name in names:
        sch = one if args.schedule is not None else schedules[
            get_scenario(name).delay if args.delay is None else args.delay]
        (row, _), = run_library(args.model, sch, [name], estimator=args.estimator,
                                seed=args.seed)
        row["designed_delay"] = sch.delay
        table.append(row)
    if args.json is not None:
        doc = {"model": args.model, "rows": table,
               "schedules": ([one.to_dict()] if args.schedule is not None else
                             [s.to_dict() for s in schedules.values()])}
        emit_text(json.dumps(finite_or_none(jsonable(doc))), args.json)
        return
    sch = one if args.schedule is not None else next(iter(schedules.values()))
    how = ("the given schedule" if args.schedule is not None else
           "a schedule designed for each scenario's delay")
    print(f"{args.model} scenarios, {len(sch.cells)}-cell schedule over "
          f"[{sch.ke_range[0]:g}, {sch.ke_range[1]:g}] N/m, delta {sch.delta:g} s ({how}), "
          f"{args.estimator} estimator")
    print(f"{'scenario':<10} {'scheduled':>10} {'best fixed':>10} {'ratio':>7} "
          f"{'impedance':>10}  best fixed controller")
    for r in table:
        print(f"{r['scenario']:<10} {r['scheduled']:>10.4g} {r['best_fixed']:>10.4g} "
              f"{r['ratio']:>7.3f} {r['impedance']:>10.4g}  {r['best_label']}")
    wins = sum(r["ratio"] <= 1.05 and r["scheduled"] <= r["impedance"] for r in table)
    print(f"scheduled <= 1.05 x best fixed and <= impedance in {wins} of {len(table)}")


def add_parser(sub) -> None:
    """Register ``scenarios`` on the CLI's sub-parser group."""
    s = sub.add_parser("scenarios", help="the scenario library: scheduled against the best "
                                         "fixed controller on each profile")
    s.add_argument("model", choices=["rigid-1dof-pd", "flexible-1dof-pd", "lwr-joint"])
    s.add_argument("--preset")
    s.add_argument("--set", action="append", metavar="NAME=VALUE")
    s.add_argument("--schedule", metavar="FILE", help="schedule JSON (default: design one)")
    s.add_argument("--ke-range", metavar="LO:HI", help="designed schedule: k_e range "
                                                       "(default 0:50000)")
    s.add_argument("--cells", type=int, help="designed schedule: cells (default 8)")
    s.add_argument("--sample-time", type=float, metavar="S",
                   help="designed schedule: sample time (default 0.001)")
    s.add_argument("--delay", type=float, metavar="S",
                   help="designed schedule: sensor delay it is designed for (default: each "
                        "scenario's own)")
    s.add_argument("--delta", type=float, default=0.05, help="period (s; default 0.05)")
    s.add_argument("--only", metavar="NAMES", help="comma-separated scenario names")
    s.add_argument("--list", action="store_true", help="list the scenarios and exit")
    s.add_argument("--estimator", choices=["rls", "kalman"], default="rls")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--json", nargs="?", const="-", default=None, metavar="F")
    s.set_defaults(func=cmd_scenarios)
