"""The arm options shared by the commands that take an N-DOF model (derive, stability,
boundary, design, simulate): ``--urdf FILE`` or ``--robot panda``, ``--q``, ``--ee``,
``--ke-cartesian``. The model parameters come from :func:`hybrid_opt.models.robots.arm_parameters`.
"""

from __future__ import annotations

import argparse

import numpy as np

from hybrid_opt.cli._args import check_dof_option, parse_set
from hybrid_opt.models.robots import (
    ARM_MODELS,
    FLEXIBLE_JOINT_STIFFNESS,
    PANDA_EE,
    ArmParameters,
    RobotInputError,
    arm_parameters,
    load_urdf,
    panda,
    parse_numbers,
)

ROBOTS = ("panda",)


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--urdf``, ``--robot``, ``--q``, ``--ee``, ``--ke-cartesian`` to ``parser``."""
    g = parser.add_argument_group("arm from a URDF (N-DOF models; needs the extra 'robots')")
    src = g.add_mutually_exclusive_group()
    src.add_argument("--urdf", metavar="FILE",
                     help="joint-space model of this URDF at --q (pinocchio): M(q*) for "
                          "rigid-ndof-linear, M(q), C(q, qdot), g(q) as the simulated plant "
                          "of rigid-ndof-nonlinear; M(q*) (and dg/dq for -nonlinear) for "
                          "flexible-ndof-*, joint stiffness K_m = "
                          f"{FLEXIBLE_JOINT_STIFFNESS:g} Nm/rad I (the LWR's, (6.5); "
                          "--set K_m=... to change)")
    src.add_argument("--robot", choices=ROBOTS,
                     help="a shipped arm: panda (example-robot-data, 7 joints, fingers locked)")
    g.add_argument("--q", metavar="Q1,...,QN",
                   help="configuration q* (rad or m; default 0, for panda its 'default' pose "
                        "0,-pi/4,0,-3pi/4,0,pi/2,pi/4); simulate's --x0/--x-init/--env-rest "
                        "are offsets from it")
    g.add_argument("--ee", metavar="LINK",
                   help=f"end-effector link or frame (default: the last link; panda: "
                        f"{PANDA_EE})")
    g.add_argument("--ke-cartesian", metavar="KX,KY,KZ[,KRX,KRY,KRZ]",
                   help="environment as a Cartesian stiffness at --ee (N/m, N m/rad), "
                        "k_e = J^T K J at q*; where the command takes --ke it multiplies "
                        "this (0,0,1: --ke is the stiffness along z; without --ke it is "
                        "the stiffness itself)")


def cartesian_ke_default(args) -> None:
    """``--ke-cartesian`` without ``--ke`` (stability, design): the Cartesian stiffness is
    the environment itself, ``--ke 1`` (``simulate`` fills in its own defaults)."""
    if (getattr(args, "ke_cartesian", None) is not None and hasattr(args, "ke")
            and args.ke is None and getattr(args, "command", None) != "simulate"):
        args.ke = "1"


def robot_setup(args, model_id: str) -> ArmParameters | None:
    """The arm's parameters of the options in ``args`` (None without ``--urdf``/``--robot``).

    Parameters
    ----------
    args : argparse.Namespace
        The command's options: ``urdf``, ``robot``, ``ee``, ``q`` (the configuration
        ``q*``), ``ke_cartesian``, ``dof``, ``symbolic``.
    model_id : str
        The command's model; must be one of the arm models.

    Raises
    ------
    RobotInputError
        Arm options without an arm, ``--symbolic``, a model that takes no arm, or a
        ``--dof`` other than the arm's.
    """
    urdf, robot = getattr(args, "urdf", None), getattr(args, "robot", None)
    if urdf is None and robot is None:
        for flag in ("q", "ee", "ke_cartesian"):
            if getattr(args, flag, None) is not None:
                raise RobotInputError(f"--{flag.replace('_', '-')} needs --urdf FILE or "
                                      f"--robot {'|'.join(ROBOTS)}")
        return None
    if getattr(args, "symbolic", False):
        raise RobotInputError("--urdf/--robot give numbers at q*; drop --symbolic")
    if model_id not in ARM_MODELS:  # before pinocchio reads anything
        raise RobotInputError(f"--urdf/--robot apply to {', '.join(ARM_MODELS)}, not "
                              f"{model_id}")
    dof = getattr(args, "dof", None)
    arm = load_urdf(urdf, args.ee) if urdf is not None else panda(args.ee)
    if dof is not None and dof != arm.dof:
        raise RobotInputError(f"--dof {dof} contradicts the arm's {arm.dof} joints "
                              f"({arm.name}); omit --dof")
    return arm_parameters(model_id, arm, parse_numbers(args.q, "--q"),
                          parse_numbers(args.ke_cartesian, "--ke-cartesian"))


def merge(setup: ArmParameters | None, params: dict, *, ke: str) -> dict:
    """``params`` (of ``--set``) with the arm's: its matrices, ``dof``, and the stiffness.

    ``ke="value"``: ``k_e = J^T K J`` itself (derive); ``ke="shape"``: ``ke_shape`` that
    the command's ``--ke`` multiplies (stability, boundary, design, simulate).

    Parameters
    ----------
    setup : ArmParameters or None
        The arm's parameters (:func:`robot_setup`); None returns ``params`` unchanged.
    params : dict
        The ``--set`` values; naming one the arm gives is an error.
    ke : {"value", "shape"}
        Where the Cartesian stiffness goes: ``k_e`` or ``ke_shape``.
    """
    if setup is None:
        return params
    out = dict(params)
    clash = sorted(set(out) & (set(setup.overrides) | {"dof"}
                               | ({"k_e"} if setup.ke_shape is not None else set())))
    if clash:
        raise RobotInputError(f"--set {', '.join(clash)}: given by the arm (--urdf/--robot, "
                              "--ke-cartesian); drop it from --set")
    out |= {k: np.asarray(v) for k, v in setup.overrides.items()}
    out |= {k: np.asarray(v) for k, v in setup.defaults.items() if k not in params}
    if setup.ke_shape is not None:
        out["k_e" if ke == "value" else "ke_shape"] = setup.ke_shape
    return out


def arm_params(args) -> dict:
    """``--set`` with ``--dof`` and the arm's parameters, ``dof`` and ``ke_shape`` (stability,
    boundary, design: the commands whose ``--ke`` multiplies ``--ke-cartesian``)."""
    check_dof_option(args)
    arm = robot_setup(args, args.model)  # --dof, if given, equals the arm's joints
    params = parse_set(args.set)
    dof = getattr(args, "dof", None)
    if dof is not None:
        params.pop("dof", None)  # design passes --dof on as --set dof=N
    params = merge(arm, params, ke="shape")
    if arm is not None:
        if args.model == "rigid-ndof-nonlinear" and getattr(args, "sample_time", None):
            # the digital loop does not cancel M(q), g(q): it needs the arm at q*
            params["arm"] = arm.plant
        return params | {"dof": arm.dof}
    return params if dof is None else params | {"dof": dof}


__all__ = ["ROBOTS", "add_robot_arguments", "arm_params", "cartesian_ke_default", "merge",
           "robot_setup"]
