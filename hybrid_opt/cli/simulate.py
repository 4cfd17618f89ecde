"""``hybrid-opt simulate``: time simulation of the actual control laws on the plant."""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np

from hybrid_opt.cli import scenario
from hybrid_opt.cli._args import UsageError, check_outputs, number_or_list, numbers, parse_set
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import add_robot_arguments, merge, robot_setup
from hybrid_opt.runtime.outputs import is_stdout
from symbolic.models import FLEXIBLE_NDOF, NDOF, check_model_id

__all__ = ["add_parser", "cmd_simulate"]


def add_parser(sub) -> None:
    """Register ``simulate`` on the sub-parsers ``sub``."""
    s = sub.add_parser("simulate", help="time simulation of the actual control laws on the plant")
    s.add_argument("model")
    s.add_argument("--controller", default="hybrid",
                   choices=["hybrid", "impedance", "admittance", "ideal", "all", "scheduled"])
    s.add_argument("--n", type=float, help="admittance fraction (2.13), hybrid only (default "
                                            "0.5; sampled: the nearest whole-sample n)")
    s.add_argument("--delta", type=float, help="switching period (s), hybrid only (default "
                                               "0.05)")
    s.add_argument("--ke", type=float, help="environment stiffness (default 100; with "
                                            "--ke-cartesian: 1, the Cartesian stiffness "
                                            "itself)")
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
    s.add_argument("--plant", choices=["auto", "exact", "rk"],
                   help="sampled plant: exact ZOH discretisation (linear plants; auto, the "
                        "default: where possible) or Runge-Kutta substeps")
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
    s.add_argument("--controller-impl", choices=["python", "c"], default="python",
                   help="c: the exported C controller (hybrid-opt export) compiled and run "
                        "in the loop in place of the Python step (needs --dt = --sample-time)")
    s.add_argument("--json", nargs="?", const="-", metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    add_robot_arguments(s)
    scenario.add_arguments(s)
    s.set_defaults(func=cmd_simulate)


#: options of the scheduled scenario only (:mod:`hybrid_opt.cli.scenario`)
SCENARIO_ONLY = ("estimator", "forgetting", "dwell", "compare")
#: options of the switching controller only (--controller hybrid, all)
HYBRID_ONLY = ("n", "delta", "k_h")
#: options the scheduled scenario has no use for, and why
NOT_SCENARIO = {
    "n": "the schedule gives n and delta", "delta": "the schedule gives n and delta",
    "k_h": "the gains come from the schedule", "ke": "the profile gives k_e",
    "friction": "the 1-DOF scenario plant has none", "saturation": "no saturation there",
    "dof": "a 1-DOF scenario", "set": "the gains come from the schedule",
    "x0": "the profile gives the surface", "env_rest": "the profile gives the environment",
    "free": "the profile gives the environment", "plant": "the scenario samples at every step",
    "no_gravity_compensation": "a 1-DOF model without gravity", "urdf": "a 1-DOF scenario",
    "robot": "a 1-DOF scenario", "q": "a 1-DOF scenario", "ee": "a 1-DOF scenario",
    "ke_cartesian": "the profile gives k_e", "csv": "it writes --json only",
    "plot": "it writes --json only"}
#: defaults of the options whose absence is checked (None in the parser)
DEFAULTS = {"n": 0.5, "delta": 0.05, "ke": 100.0, "estimator": "rls", "forgetting": 0.98,
            "noise_states": 0.0, "plant": "auto"}


def _given(args, name: str) -> bool:
    return getattr(args, name, None) not in (None, False)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def refuse_ignored(args) -> None:
    """Refuse every option the chosen mode would ignore (one line, exit 2), then fill in
    the defaults of :data:`DEFAULTS` (``--ke`` is 1 with ``--ke-cartesian``: the Cartesian
    stiffness itself)."""
    if scenario.wants_scenario(args):
        if args.controller == "scheduled":
            for name, why in NOT_SCENARIO.items():
                if _given(args, name):
                    raise UsageError(f"{_flag(name)} does not apply to --controller scheduled "
                                     f"({why})")
            if args.estimator == "kalman" and _given(args, "forgetting"):
                raise UsageError("--forgetting is the RLS estimator's; --estimator kalman "
                                 "has none")
    else:
        for name in SCENARIO_ONLY:
            if _given(args, name):
                raise UsageError(f"{_flag(name)} is for --controller scheduled (with "
                                 "--schedule and --profile), not --controller "
                                 f"{args.controller}")
        if args.controller not in ("hybrid", "all"):
            for name in HYBRID_ONLY:
                if _given(args, name):
                    raise UsageError(f"{_flag(name)} is for the switching controller "
                                     f"(--controller hybrid or all); {args.controller} does "
                                     "not switch")
        if args.free and (_given(args, "ke") or _given(args, "ke_cartesian")):
            raise UsageError(f"{'--ke' if _given(args, 'ke') else '--ke-cartesian'} with "
                             "--free: there is no environment; drop one")
        if args.sample_time == 0 and _given(args, "plant"):
            raise UsageError("--plant is for the sampled mode (--sample-time > 0); "
                             "--sample-time 0 integrates the laws with the plant")
    for name, value in DEFAULTS.items():
        if getattr(args, name, None) is None:
            setattr(args, name, 1.0 if name == "ke" and _given(args, "ke_cartesian")
                    else value)


def whole_sample_rule(args) -> None:
    """``--n`` of a sampled switching run: the nearest whole-sample n
    (:func:`hybrid_opt.digital.lifted.whole_sample_n`, the rule of ``stability`` too),
    with a note on stderr when it differs from the one given."""
    from hybrid_opt.digital.lifted import whole_sample_n
    from symbolic.errors import HybridOptError

    if args.controller not in ("hybrid", "all"):
        return
    step = args.sample_time if args.sample_time > 0 else args.dt
    try:
        n, note = whole_sample_n(args.delta, args.n, step)
    except HybridOptError:  # delta not a whole number of steps, n outside [0, 1], ...:
        return  # the simulator's own one-line error names it
    if note is not None:
        print(f"hybrid-opt: note: {note}", file=sys.stderr)
        args.n = n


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
    refuse_ignored(args)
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
    if args.noise_states:
        options["noise_states"] = args.noise_states
    check_outputs(args, error=UsageError)
    whole_sample_rule(args)
    controllers = (["hybrid", "impedance", "admittance", "ideal"] if args.controller == "all"
                   else [args.controller])
    if args.controller_impl == "c":  # the C controller in the loop (hybrid_opt.export.sil)
        from hybrid_opt.export.sil import simulate_c as simulate
    runs = []
    for c in controllers:  # every run first: nothing is written on an error
        runs.append(simulate(args.model, controller=c, n=args.n, delta=args.delta, k_e=ke,
                             duration=args.duration, dt=args.dt, preset=args.preset,
                             overrides=overrides,
                             on_diverge="truncate" if len(controllers) > 1 else "raise",
                             **options))
    runs = [_joint_positions(args, arm, r) for r in runs]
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
    if args.json is None and not is_stdout(args.csv):  # the table, unless stdout has data
        for r in runs:
            m = r.metrics
            print(f"{r.controller:<11} final {m['final_position']:.6g}  ss error vs ideal "
                  f"{m['steady_state_error']:.3g}  overshoot "
                  f"{_value(m['overshoot_percent'], '.3g', ' %')}  settling "
                  f"{_value(m['settling_time'], '.4g', ' s')}  rms vs ideal "
                  f"{m['rms_vs_ideal']:.3g}  "
                  f"peak force {m['peak_force']:.4g}  max switch jump "
                  f"{m['max_switch_jump']:.4g}")
        notes: dict[str, list[str]] = {}
        for r in runs:
            for key, note in r.metrics.get("metric_notes", {}).items():
                if key not in notes.setdefault(note, []):
                    notes[note].append(key)
        for note, keys in notes.items():
            print(f"note: {', '.join(keys)}: {note}")


def _joint_positions(args, arm, run):
    """One convention for the N-DOF runs' joint positions, stated in the JSON: offsets from
    ``q*`` with an arm (``--urdf``/``--robot``; as ``--x0``, ``--x-init``, ``--env-rest``
    are given), absolute otherwise."""
    from hybrid_opt.simulate.result import ABSOLUTE, OFFSETS, offsets_from

    if args.model not in NDOF:
        return run
    if arm is None:
        return replace(run, joint_positions={"convention": ABSOLUTE})
    if args.model in FLEXIBLE_NDOF:  # its simulator runs in absolute angles
        return offsets_from(run, arm.q)
    return replace(run, joint_positions={"convention": OFFSETS,
                                         "q_star": np.asarray(arm.q, float).tolist()})


def _value(v, fmt: str, unit: str) -> str:
    """A metric of the table: the number with its unit, ``-`` where it is undefined."""
    return "-" if v is None else f"{format(v, fmt)}{unit}"
