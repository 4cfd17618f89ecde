"""``hybrid-opt simulate``: time simulation of the actual control laws on the plant."""

from __future__ import annotations

import sys

import numpy as np

from hybrid_opt.cli import scenario
from hybrid_opt.cli._args import UsageError, check_outputs, number_or_list, numbers, parse_set
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import add_robot_arguments, merge, robot_setup
from symbolic.models import FLEXIBLE_NDOF, NDOF, check_model_id

__all__ = ["add_parser", "cmd_simulate"]


def add_parser(sub) -> None:
    """Register ``simulate`` on the sub-parsers ``sub``."""
    s = sub.add_parser("simulate", help="time simulation of the actual control laws on the plant")
    s.add_argument("model")
    s.add_argument("--controller", default="hybrid",
                   choices=["hybrid", "impedance", "admittance", "ideal", "all", "scheduled"])
    s.add_argument("--n", type=float, default=0.5, help="admittance fraction (2.13)")
    s.add_argument("--delta", type=float, default=0.05, help="switching period (s)")
    s.add_argument("--ke", type=float, default=100.0, help="environment stiffness")
    s.add_argument("--duration", type=float, default=1.0)
    s.add_argument("--dt", type=float, default=0.001, help="output / integration step (s)")
    s.add_argument("--sample-time", type=float, default=0.001,
                   help="controller period with ZOH (s); 0: laws inside the integrator")
    s.add_argument("--preset")
    s.add_argument("--set", action="append", metavar="NAME=VALUE")
    s.add_argument("--m-hat", type=float, help="controller's mass estimate")
    s.add_argument("--delay", type=float, default=0.0, help="sensor delay (s)")
    s.add_argument("--noise", type=float, default=0.0, help="sigma of the F_ext noise")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--friction", metavar="VISCOUS,COULOMB")
    s.add_argument("--saturation", type=float, help="bound on |command|")
    s.add_argument("--k-h", metavar="G1,G2,...",
                   help="reset gain on the state AT THE SWITCH t_k + (1-n) delta: edot_d = "
                        "k_h X_i(t_k + (1-n) delta) + K_pa F_ext, the (3.94) form; a K_h of "
                        "(3.59)/(5.96) on X_i(t_k) must be passed as K_switch = K_h "
                        "expm(-A_i (1-n) delta) (design moore-penrose result K_switch, "
                        "hybrid_opt.design.switch_gain); equal at n = 1")
    s.add_argument("--plant", choices=["auto", "exact", "rk"], default="auto",
                   help="sampled plant: exact ZOH discretisation (linear plants; auto: "
                        "where possible) or Runge-Kutta substeps")
    s.add_argument("--dof", type=int, help="number of joints of the N-DOF models, 1..12 "
                                           "(default 2)")
    s.add_argument("--x0", type=number_or_list,
                   help="equilibrium x_0 (default 1); N-DOF: one value or one per joint")
    s.add_argument("--x-init", type=number_or_list, default=0.0)
    s.add_argument("--no-gravity-compensation", action="store_true",
                   help="controller ignores gravity, plant keeps it (lwr-joint; Figs 6.4, 6.11)")
    env = s.add_mutually_exclusive_group()
    env.add_argument("--env-rest", type=number_or_list,
                     help="spring F_ext = -k_e (x - REST) (default 0)")
    env.add_argument("--surface", type=float, help="unilateral spring surface at Q")
    env.add_argument("--free", action="store_true", help="no environment")
    s.add_argument("--json", nargs="?", const="-", metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    add_robot_arguments(s)
    scenario.add_arguments(s)
    s.set_defaults(func=cmd_simulate)


def _options(args) -> dict[str, object]:
    """The keyword options of :func:`hybrid_opt.simulate.simulate` given on the command line."""
    options: dict[str, object] = {
        "sample_time": args.sample_time, "delay": args.delay, "noise": args.noise,
        "seed": args.seed, "x0": args.x0, "x_init": args.x_init, "m_hat": args.m_hat,
        "gravity_compensation": not args.no_gravity_compensation, "plant": args.plant,
    }
    if args.dof is not None:
        if args.model not in NDOF:
            raise UsageError(f"--dof applies to the N-DOF models only, not {args.model}")
        options["dof"] = args.dof
    if args.friction is not None:
        options["friction"] = numbers(args.friction, "--friction", 2)
    if args.saturation is not None:
        options["saturation"] = args.saturation
    if args.k_h is not None:
        options["k_h"] = numbers(args.k_h, "--k-h")
    if args.free:
        options["environment"] = "free"
    elif args.surface is not None:
        options |= {"environment": "surface", "surface": args.surface}
    elif args.env_rest is not None:
        options["env_rest"] = args.env_rest
    return options


def _flexible_arm(args, arm, overrides: dict, options: dict) -> tuple[dict, object]:
    """The flexible arm on a URDF: ``q*`` plus the offsets ``--x0``/``--x-init``/
    ``--env-rest`` (absolute positions for this simulator), the arm's links as the plant of
    ``flexible-ndof-nonlinear``, ``k_e = --ke J^T K J`` with ``--ke-cartesian``."""
    q = np.asarray(arm.q, dtype=float)
    out = dict(options)
    out["dof"] = arm.dof
    out["x0"] = q + (0.0 if args.x0 is None else np.asarray(args.x0, dtype=float))
    out["x_init"] = q + np.asarray(args.x_init, dtype=float)
    if out.get("env_rest") is not None:
        out["env_rest"] = q + np.asarray(out["env_rest"], dtype=float)
    if args.model == "flexible-ndof-nonlinear":
        out["arm"] = arm.arm  # M(q), C, g along the run; M, M_hat, G at q* from it
    shape = overrides.pop("ke_shape", None)
    ke = args.ke if shape is None else float(args.ke) * np.asarray(shape, dtype=float)
    return out, ke


def cmd_simulate(args) -> None:
    """``hybrid-opt simulate MODEL``: metrics per controller, or ``--json``/``--csv``/``--plot``."""
    from hybrid_opt.figures.runs import plot_runs
    from hybrid_opt.simulate import simulate
    from hybrid_opt.simulate.output import to_csv, to_json

    check_model_id(args.model)
    if scenario.wants_scenario(args):
        return scenario.cmd_scenario(args)
    arm = robot_setup(args, args.model)
    overrides = merge(arm, parse_set(args.set), ke="shape")
    options = _options(args)
    ke = args.ke
    if arm is not None and args.model in FLEXIBLE_NDOF:
        options, ke = _flexible_arm(args, arm, overrides, options)
    elif arm is not None:  # --urdf/--robot: dof, K_e = k_e J^T K J, the arm as the plant
        options |= {"dof": arm.dof, "ke_shape": overrides.pop("ke_shape", None)}
        if args.model == "rigid-ndof-nonlinear":
            options["arm"] = arm.plant
    check_outputs(args, error=UsageError)
    controllers = (["hybrid", "impedance", "admittance", "ideal"] if args.controller == "all"
                   else [args.controller])
    runs = []
    for c in controllers:  # every run first: nothing is written on an error
        runs.append(simulate(args.model, controller=c, n=args.n, delta=args.delta, k_e=ke,
                             duration=args.duration, dt=args.dt, preset=args.preset,
                             overrides=overrides,
                             on_diverge="truncate" if len(controllers) > 1 else "raise",
                             **options))
    for r in runs:
        if r.diverged_at is not None:
            print(f"hybrid-opt: note: {r.controller} diverged at t = {r.diverged_at:.6g} s; "
                  "its run is truncated there", file=sys.stderr)
    if args.json is not None:
        emit_text(to_json(runs, single=len(runs) == 1), args.json)
    if args.csv:
        emit_text(to_csv(runs), args.csv, newline=False)
    if args.plot:
        plot_runs(runs, args.plot)
    if args.json is None:
        for r in runs:
            m = r.metrics
            print(f"{r.controller:<11} final {m['final_position']:.6g}  ss error vs ideal "
                  f"{m['steady_state_error']:.3g}  overshoot {m['overshoot_percent']:.3g} %  "
                  f"settling {m['settling_time']:.4g} s  rms vs ideal {m['rms_vs_ideal']:.3g}  "
                  f"peak force {m['peak_force']:.4g}  max switch jump "
                  f"{m['max_switch_jump']:.4g}")
