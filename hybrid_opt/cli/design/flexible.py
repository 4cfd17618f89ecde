"""``hybrid-opt design MODEL --method moore-penrose`` for the N-DOF flexible arm.

Each point of the ``--n`` x ``--ke`` grid (``k_e I``) gets
:func:`hybrid_opt.design.arms.flexible.flexible_ndof_gain`; ``--dof`` (default 2),
``--desired passive|rigid|combined`` (default passive), ``--gamma``; ``--urdf``/``--robot``
(``M(q*)``, ``G``, ``K_m``, ``--ke-cartesian`` as ``k_e = --ke J^T K J``, ``--dof`` the
arm's). The JSON rows hold ``K_h`` and ``K_switch`` as ``N x 4N`` matrices (``K_switch``
row-major is the simulator's ``--k-h``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hybrid_opt.cli._args import parse_spec
from hybrid_opt.cli._io import emit_text
from hybrid_opt.cli.robot import arm_params
from hybrid_opt.design import DesignError
from hybrid_opt.design.arms.flexible import flexible_ndof_gain
from hybrid_opt.design.arms.rigid import MODEL as RIGID_MODEL
from hybrid_opt.design.arms.rigid import rigid_ndof_gain

__all__ = ["cmd_flexible_design"]


def _mat(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _rigid_point(args, delta, nv, ke, dof, params) -> tuple[dict, dict]:
    r = rigid_ndof_gain(args.model, delta=delta, n=nv, k_e=ke, dof=dof, preset=args.preset,
                        overrides=params)
    return r.values, {"n": r.n, "dof": r.dof, "K_h": _mat(r.K_h), "K_switch": _mat(r.K_switch),
                      "spectral_radius_closed": r.spectral_radius_closed,
                      "spectral_radius_desired": r.spectral_radius_desired,
                      "spectral_radius_open": r.spectral_radius_open,
                      "spectral_radius_thesis": r.spectral_radius_thesis}


def _flexible_point(args, delta, nv, ke, dof, params, desired) -> tuple[dict, dict]:
    r = flexible_ndof_gain(args.model, delta=delta, n=nv, k_e=ke, desired=desired,
                           gamma=args.gamma, dof=dof, preset=args.preset, overrides=params)
    return r.values, {"n": r.n, "dof": r.dof, "K_h": _mat(r.K_h), "K_switch": _mat(r.K_switch),
                      "gamma": r.gamma, "spectral_radius_closed": r.spectral_radius_closed,
                      "spectral_radius_desired": r.spectral_radius_desired,
                      "spectral_radius_open": r.spectral_radius_open}


def cmd_flexible_design(args) -> None:
    """The design command for ``flexible-ndof-linear`` / ``flexible-ndof-nonlinear`` and the
    Moore-Penrose gain of ``rigid-ndof-linear`` (:mod:`hybrid_opt.design.arms.rigid`)."""
    if args.method != "moore-penrose":
        raise DesignError(f"--method {args.method} is not available for {args.model}; use "
                          "moore-penrose")
    if getattr(args, "sample_time", None) is not None or getattr(args, "delay", None) \
            is not None:
        from hybrid_opt.cli.design.digital import cmd_arm_digital

        return cmd_arm_digital(args)  # the gain on the arm's Phi
    for flag in ("export_c", "plot"):
        if getattr(args, flag, None) is not None:
            raise DesignError(f"--{flag.replace('_', '-')} is not available for the N-DOF "
                              f"Moore-Penrose design of {args.model} (use --json)")
    rigid = args.model == RIGID_MODEL
    if rigid and (args.desired not in (None, "rigid") or args.gamma is not None):
        raise DesignError(f"{args.model}: the desired behaviour is the impedance (4.2) "
                          "(rigid); --desired passive/combined and --gamma are for the "
                          "flexible models")
    delta = 0.05 if args.delta is None else args.delta
    ns = parse_spec("1" if args.n is None else args.n, "--n")
    kes = parse_spec("100" if args.ke is None else args.ke, "--ke")
    if args.json not in (None, "-") and not Path(args.json).resolve().parent.is_dir():
        raise DesignError(f"--json: folder of {args.json!r} does not exist")
    desired = "rigid" if rigid else "passive" if args.desired is None else args.desired
    params = arm_params(args)  # --set, --dof; --urdf/--robot: M(q*), G, K_m, ke_shape
    dof = params.pop("dof", None)
    shape = params.pop("ke_shape", None)
    rows, values = [], None
    for nv in ns:
        for kv in kes:
            ke = float(kv) if shape is None else float(kv) * np.asarray(shape, dtype=float)
            if rigid:
                vals, row = _rigid_point(args, delta, float(nv), ke, dof, params)
            else:
                vals, row = _flexible_point(args, delta, float(nv), ke, dof, params, desired)
            values = {k: _mat(v) for k, v in vals.items() if k != "k_e"}
            rows.append({"k_e": float(kv), **row})
    head = {"model": args.model, "method": args.method, "desired": desired, "params": values,
            "delta": float(delta)}
    doc = {**head, **rows[0]} if len(rows) == 1 else [{**head, **row} for row in rows]
    if args.json is not None:
        emit_text(json.dumps(doc, indent=1, allow_nan=False), args.json)
        return
    for row in rows[:50]:
        print(f"n={row['n']:<8.4g} k_e={row['k_e']:<10.6g} K_h {len(row['K_h'])}x"
              f"{len(row['K_h'][0])}  rho closed {row['spectral_radius_closed']:.6g}  desired "
              f"{row['spectral_radius_desired']:.6g}  open {row['spectral_radius_open']:.6g}")
