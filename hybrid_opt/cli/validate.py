"""``hybrid-opt validate MODEL --engine mujoco``: the project's digital controller on an
independent physics engine, the measured growth rate beside rho(Phi) and rho(A_dis).

One point (``--n`` and ``--ke`` one value each) prints the run and writes its traces
(``--json``, ``--csv``, ``--plot``); a grid (either SPEC with several values) prints the
confusion table and draws the observed verdicts under the predicted boundary.
"""

from __future__ import annotations

import sys

import numpy as np

from hybrid_opt.cli._args import UsageError, check_outputs, parse_set, parse_spec
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import ROBOTS
from hybrid_opt.runtime.cache import atomic_write_text
from hybrid_opt.validate import ENGINES, INTEGRATORS, mujoco_grid, mujoco_run
from hybrid_opt.validate.engine import require_mujoco
from symbolic.models import check_model_id

__all__ = ["add_parser", "cmd_validate"]


def add_parser(sub) -> None:
    """Register ``validate`` on the sub-parsers ``sub``."""
    s = sub.add_parser("validate", help="run the digital controller on MuJoCo and compare the "
                                        "measured growth rate with rho(Phi)")
    s.add_argument("model")
    s.add_argument("--engine", choices=ENGINES, default="mujoco")
    s.add_argument("--n", default="0.5", help="SPEC of admittance fractions (2.13)")
    s.add_argument("--ke", help="SPEC of table stiffnesses (N/m; along z for an arm; default "
                                "1e3; lwr-joint: none, free space)")
    s.add_argument("--delta", type=float, default=0.05, help="switching period (s)")
    s.add_argument("--sample-time", type=float, default=0.001, help="controller period (s)")
    s.add_argument("--delay", type=float, default=0.0,
                   help="sensor delay (s, whole samples): the controller's FIFO")
    s.add_argument("--preset")
    s.add_argument("--set", action="append", metavar="NAME=VALUE")
    s.add_argument("--physics-dt", type=float,
                   help="MuJoCo's step (s; default sample-time / 10)")
    s.add_argument("--integrator", choices=INTEGRATORS, default="RK4")
    s.add_argument("--periods", type=int, default=30, help="switching periods to run")
    s.add_argument("--force", type=float,
                   help="steady contact force (N; default: a quarter of the tool radius deep)")
    s.add_argument("--workers", type=int, default=1, help="processes for a grid")
    g = s.add_argument_group("the arm (rigid-ndof-nonlinear; needs the extra 'robots')")
    src = g.add_mutually_exclusive_group()
    src.add_argument("--robot", choices=ROBOTS)
    src.add_argument("--urdf", metavar="FILE")
    g.add_argument("--q", metavar="Q1,...,QN", help="configuration q* (default: the Panda's "
                                                    "ready pose)")
    g.add_argument("--ee", metavar="LINK", help="end-effector frame (panda: panda_hand_tcp)")
    s.add_argument("--json", nargs="?", const="-", metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_validate)


def _g(v, fmt: str = ".6g") -> str:
    return "n/a" if v is None else format(v, fmt)


def cmd_validate(args) -> None:
    """``hybrid-opt validate``: one point or a grid (module doc)."""
    check_model_id(args.model)
    require_mujoco()  # the extra first: its message names the install command
    ns = parse_spec(args.n, "--n")
    if args.ke is None and args.model == "lwr-joint":
        kes = np.array([np.nan])
    else:
        kes = parse_spec("1e3" if args.ke is None else args.ke, "--ke")
    params = parse_set(args.set)
    q = None
    if args.q is not None:
        from hybrid_opt.models.robots import parse_numbers

        q = parse_numbers(args.q, "--q")
    check_outputs(args, error=UsageError)
    kw = {"delta": args.delta, "sample_time": args.sample_time, "delay": args.delay,
          "preset": args.preset, "physics_dt": args.physics_dt, "periods": args.periods,
          "integrator": args.integrator, "force": args.force, "robot": args.robot,
          "urdf": args.urdf, "q": q, "ee": args.ee}
    if ns.size == 1 and kes.size == 1:
        ke = None if np.isnan(kes[0]) else float(kes[0])
        run = mujoco_run(args.model, n=float(ns[0]), k_e=ke, **kw, **params)
        _write(args, run.to_json(), run.to_csv(), run, single=True)
        if args.json is None:
            _print_run(run)
        return
    grid = mujoco_grid(args.model, n=ns, k_e=kes, workers=args.workers,
                       progress=False if args.quiet else None, **kw, **params)
    _write(args, grid.to_json(), grid.to_csv(), grid, single=False)
    if args.json is None:
        _print_grid(grid)


def _write(args, text: str, table: str, obj, single: bool) -> None:
    fig = None
    if args.plot:
        from hybrid_opt.figures.validation import grid_figure, run_figure

        fig = run_figure(obj) if single else grid_figure(obj)
    if args.json is not None:
        emit_text(text, args.json)
    if args.csv:
        atomic_write_text(args.csv, table)
    if fig is not None:
        from hybrid_opt.figures import save_figure

        save_figure(fig, args.plot, dpi=100)


def _print_run(run) -> None:
    s = run.summary()
    cal = run.calibration
    print(f"{run.model} on MuJoCo ({run.integrator}, physics {run.physics_dt:g} s): "
          f"n = {run.n_used:.6g}, k_e = {'free space' if run.k_e is None else f'{run.k_e:g} N/m'}"
          f", delay {run.delay_samples} samples")
    if "measured" in cal:
        print(f"contact: requested {cal['requested']:g} N/m, pressed {cal['measured']:.6g} "
              f"N/m ({100 * cal['relative_error']:+.4f} %)")
    print(f"measured growth rate {_g(run.growth_rate)} over {run.fit_periods} periods; "
          f"rho(Phi) {_g(run.rho_phi)}; rho(A_dis) {_g(run.rho_adis)}")
    if run.relative_error is not None:
        print(f"rate / rho(Phi) - 1 = {100 * run.relative_error:+.3f} %")
    if run.rho_phi_note:
        print(run.rho_phi_note)
    verdict = {True: "stable", False: "UNSTABLE", None: "n/a"}
    print(f"predicted {verdict[s['predicted_stable']]}, observed "
          f"{verdict[s['observed_stable']]}"
          + (f"; {run.stop} at t = {run.stop_at:.4g} s" if run.stop else ""))


def _print_grid(grid) -> None:
    t = grid.table
    c = t["predicted_observed"]
    print(f"{grid.model} on MuJoCo: {len(grid.runs)} points in {grid.seconds:.1f} s")
    print("                      observed stable  observed unstable")
    print(f"predicted stable      {c['stable_stable']:>15}  {c['stable_unstable']:>17}")
    print(f"predicted unstable    {c['unstable_stable']:>15}  {c['unstable_unstable']:>17}")
    agree = t["agreement"]
    print(f"agreement {_g(None if agree is None else 100 * agree, '.1f')} % of {t['counted']} "
          f"points ({t['skipped_near_one']} within 3 % of rho = 1 skipped)")
    w = grid.within(0.02)
    if w["points"]:
        print(f"|rate / rho(Phi) - 1| <= 2 %: {w['within']} of {w['points']} (largest "
              f"{100 * w['max_relative_error']:.3g} %)")
    for r in grid.runs:
        if r.stop:
            print(f"note: n={r.n_used:.4g} k_e={r.k_e:g}: {r.stop} at t = {r.stop_at:.4g} s",
                  file=sys.stderr)
