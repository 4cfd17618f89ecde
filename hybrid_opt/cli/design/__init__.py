"""``hybrid-opt design``: switching gains and their analyses, one module per method.

:func:`cmd_design` checks what every method shares (the method, the output folders, the
options that belong to one method only), in a fixed order so that each wrong command line
gives the same one-line error, and hands over to the method's module; nothing is computed
before every input is checked, and files are written atomically after the computation.
"""

from __future__ import annotations

from hybrid_opt.cli._args import check_dof_option, check_outputs
from hybrid_opt.cli.design import schedule
from hybrid_opt.cli.robot import add_robot_arguments
from hybrid_opt.design import DesignError
from hybrid_opt.design.measured_reset import MEASURED_MODELS
from symbolic.models import FLEXIBLE_NDOF

__all__ = ["IMPLEMENTED", "EXPORT_C", "add_parser", "cmd_design"]

IMPLEMENTED = ("moore-penrose", "eigen-match", "gamma", "bounded", "lyapunov", "montecarlo",
               "kpa", "robust", "schedule")
#: methods with an online reset that --export-c can write as C
EXPORT_C = ("kpa", "moore-penrose", "eigen-match", "gamma", "bounded", "robust")


def add_parser(sub) -> None:
    """Register ``design`` on the sub-parsers ``sub`` of :func:`hybrid_opt.cli.build_parser`."""
    d = sub.add_parser("design", help="switching gains K_h (Moore-Penrose) or K_ei (eigenvalues)")
    d.add_argument("model")
    d.add_argument("--method", required=True, metavar="METHOD",
                   help=f"one of {', '.join(IMPLEMENTED)}")
    d.add_argument("--delta", type=float, default=None,
                   help="period in s (default 0.05; 0.025 for gamma)")
    d.add_argument("--n", default=None,
                   help="admittance fraction SPEC (default 1; 0.1:0.9:9 for gamma)")
    d.add_argument("--ke", default=None,
                   help="environment stiffness SPEC in N/m (default 100; 0,100,1000 for gamma)")
    d.add_argument("--preset")
    d.add_argument("--set", action="append", metavar="NAME=VALUE")
    d.add_argument("--dof", type=int, default=None,
                   help="number of joints of the N-DOF models, 1..12 (default 2)")
    d.add_argument("--desired", help="passive, rigid or combined (default: the model's)")
    d.add_argument("--gamma", type=float, help="weight of K_h1 for --desired combined (5.111); "
                                               "default (1 - n)^2 (6.21)")
    d.add_argument("--u-max", type=float, default=None, metavar="U",
                   help="bounded: bound on |edot_d| = |K x| over the unit vectors (|K_i| <= U)")
    d.add_argument("--ke-range", default=None, metavar="LO:HI",
                   help="lyapunov: one common P over a k_e grid in [LO, HI]")
    d.add_argument("--gain", default=None, choices=("none", "moore-penrose"),
                   help="lyapunov: certify A_dis (none, default) or A_dis + B_dis K_h")
    d.add_argument("--samples", type=int, default=None, metavar="S",
                   help="montecarlo: parameter draws (default 100)")
    d.add_argument("--seed", type=int, default=None, metavar="I",
                   help="montecarlo: root seed (default 0)")
    d.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="montecarlo, gamma, robust: run on this Dask scheduler "
                        "(tcp://host:8786)")
    d.add_argument("--objective", default=None, choices=("range", "minimax"),
                   help="robust: widest stable k_e range (default) or minimax tracking")
    d.add_argument("--n-bounds", default=None, metavar="LO:HI",
                   help="robust: make n a decision variable in [LO, HI]")
    d.add_argument("--delta-bounds", default=None, metavar="LO:HI",
                   help="robust: make the period delta a decision variable in [LO, HI] s "
                        "(started at --delta and at both bounds for the range)")
    d.add_argument("--workers", type=int, default=None, metavar="N",
                   help="montecarlo: local worker processes (1: in this process)")
    d.add_argument("--kpa-range", default=None, metavar="LO:HI",
                   help="kpa: search interval of K_pa (default -0.02:0.02)")
    d.add_argument("--dt", type=float, default=None, metavar="S",
                   help="kpa and the measured-force models: controller sample time of the "
                        "exported reset (default 0.0005)")
    d.add_argument("--plot", default=None, metavar="FILE",
                   help="PNG figure. kpa: objective vs K_pa; robust: before/after; "
                        "lyapunov: certificate map over --n; moore-penrose, eigen-match, "
                        "bounded: rho and gain entries vs k_e (vs n for one k_e); gamma: "
                        "gamma(n) and J; montecarlo: stable fraction and max rho over "
                        "(n, k_e)")
    d.add_argument("--export-c", default=None, metavar="DIR",
                   help="write the online reset u_h + u_p as standalone C + harness (every "
                        "method but lyapunov and montecarlo; a grid: one subfolder "
                        "n=<n>_ke=<k_e> per point)")
    d.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE")
    d.add_argument("--quiet", action="store_true",
                   help="no progress bar on stderr (grids, sweeps, multi-starts)")
    add_robot_arguments(d)
    schedule.add_arguments(d)
    d.set_defaults(func=cmd_design)


def cmd_design(args) -> None:
    """``hybrid-opt design MODEL --method METHOD``: shared checks, then the method's module."""
    from hybrid_opt.runtime.progress import quiet

    if args.method not in IMPLEMENTED:
        raise DesignError(f"--method {args.method!r}: implemented methods are "
                          f"{', '.join(IMPLEMENTED)}")
    check_dof_option(args)
    if args.dof is not None:  # a model parameter of the N-DOF models, as --set dof=N
        args.set = [*(args.set or []), f"dof={args.dof}"]
    check_outputs(args, ("json", "plot"))  # nothing is computed for an unusable destination
    if getattr(args, "export_c", None) is not None and args.method not in EXPORT_C:
        raise DesignError(f"--export-c is for --method {', '.join(EXPORT_C)} (the methods "
                          f"with a reset), not {args.method}")
    if args.method != "robust" and (getattr(args, "objective", None) is not None
                                    or getattr(args, "n_bounds", None) is not None
                                    or getattr(args, "delta_bounds", None) is not None):
        raise DesignError("--objective, --n-bounds and --delta-bounds are for --method "
                          "robust")
    with quiet(getattr(args, "quiet", False)):
        _dispatch(args)


def _dispatch(args) -> None:
    if args.model in FLEXIBLE_NDOF or (args.model == "rigid-ndof-linear"
                                       and args.method == "moore-penrose"):
        # the N-DOF matrix-route Moore-Penrose designs (flexible arm; rigid, edot_d freed)
        from hybrid_opt.cli.design.flexible import cmd_flexible_design

        return cmd_flexible_design(args)
    if args.method == "schedule":
        return schedule.cmd_schedule(args)
    if args.sample_time is not None or args.delay is not None:
        from hybrid_opt.cli.design.digital import cmd_digital

        return cmd_digital(args)  # designed on the digital loop's Phi (issue 11)
    schedule.refuse_schedule_options(args)
    if args.method == "robust":
        from hybrid_opt.cli.design.robust import cmd_robust

        return cmd_robust(args)
    if args.method == "lyapunov" and getattr(args, "plot", None) is not None:
        from hybrid_opt.cli.design.lyapunov import cmd_certificate_map

        return cmd_certificate_map(args)
    if args.method == "kpa":
        from hybrid_opt.cli.design.kpa import cmd_kpa

        return cmd_kpa(args)
    if getattr(args, "kpa_range", None) is not None:
        raise DesignError("--kpa-range and --dt are for --method kpa")
    if getattr(args, "dt", None) is not None and args.model not in MEASURED_MODELS:
        raise DesignError("--dt is for --method kpa and the measured-force models "
                          f"({', '.join(MEASURED_MODELS)})")
    if args.method == "montecarlo":
        from hybrid_opt.cli.design.montecarlo import cmd_montecarlo

        return cmd_montecarlo(args)
    if any(getattr(args, k) is not None for k in ("samples", "seed")) or (
            args.method != "gamma" and any(getattr(args, k) is not None
                                           for k in ("scheduler", "workers"))):
        raise DesignError("--samples and --seed are for --method montecarlo; --scheduler and "
                          "--workers for montecarlo, gamma and robust")
    if args.method == "lyapunov":
        from hybrid_opt.cli.design.lyapunov import cmd_lyapunov

        return cmd_lyapunov(args)
    if args.model in MEASURED_MODELS:
        from hybrid_opt.cli.design.measured import cmd_measured

        return cmd_measured(args)
    from hybrid_opt.cli.design.gains import cmd_gains

    return cmd_gains(args)
