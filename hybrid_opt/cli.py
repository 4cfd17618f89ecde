"""The ``hybrid-opt`` command line: a thin layer over Python calls.

Every error a user can cause is a :class:`~symbolic.errors.HybridOptError`; it is
printed as one line on stderr with exit status 2, never a traceback, and nothing is
written before the inputs have all been checked.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import sympy as sp

import symbolic
from hybrid_opt.cache import atomic_write_text, cache_dir, emit_text, key
from symbolic.errata import LedgerRow, counts, ledger
from symbolic.errors import HybridOptError
from symbolic.models import MODELS, NDOF, check_model_id, get_derived, get_spec
from symbolic.numeric import mode_stability, numeric_model, resolve
from symbolic.presets import PRESETS, get_preset


class UsageError(HybridOptError):
    """A malformed command line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (not argparse's usage dump)
        raise UsageError(f"{self.prog}: {message}")


def parse_set(items: Sequence[str] | None) -> dict[str, object]:
    """``NAME=VALUE`` pairs; VALUE is a number or a JSON list (a matrix for N-DOF models)."""
    out: dict[str, object] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise UsageError(f"--set expects NAME=VALUE, got {item!r}")
        text = text.strip()
        try:
            value = json.loads(text) if text.startswith("[") else float(text)
        except ValueError:
            raise UsageError(f"--set {name}: {text!r} is not a number") from None
        if isinstance(value, list):
            try:
                value = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise UsageError(f"--set {name}: {text!r} is not a numeric matrix") from None
        out[name] = value
    return out


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, float | int):
        return float(v)
    return v


# ---------------------------------------------------------------- commands
def cmd_models(args) -> None:
    rows = []
    for model_id in MODELS:
        spec = get_spec(model_id)
        derived_states = (
            {"convex": [str(x) for x, _ in spec.states_a]} if spec.convex else {
                "impedance": [str(x) for x, _ in spec.states_i],
                "admittance": [str(x) for x, _ in spec.states_a],
            }
        )
        defaults = resolve(spec)
        rows.append({
            "id": model_id,
            "section": spec.section,
            "title": spec.title,
            "states": derived_states,
            "parameters": [
                {"name": p.name, "unit": p.unit, "rule": p.rule, "description": p.description,
                 "default": _jsonable(defaults[p.name]), "derived_default": p.derived is not None}
                for p in spec.params
            ],
            "presets": [name for name, pre in PRESETS.items() if model_id in pre.models],
            "dof": "parameter (--dof, default 2)" if model_id in NDOF else 1,
        })
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    for r in rows:
        print(f"{r['id']:<24} thesis {r['section']:<8} {r['title']}")
        for mode, states in r["states"].items():
            print(f"    states {mode + ':':<11} {', '.join(states)}")
        params = ", ".join(
            f"{p['name']}={'I*' if r['id'] in NDOF else ''}{p['default']:g} {p['unit']}"
            if not isinstance(p["default"], list) else f"{p['name']} {p['unit']}"
            for p in r["parameters"]
        )
        print(f"    parameters: {params}")
        print(f"    presets: {', '.join(r['presets']) or '-'}")


def _symbolic_output(model_id: str, dof: int | None, fmt: str) -> str:
    derived = get_derived(model_id, dof)
    mats = derived.matrices
    if fmt == "json":
        return json.dumps({
            "model": model_id,
            "params": {p.name: str(p.symbol) for p in derived.spec.params},
            "states": {k: [str(s) for s in v] for k, v in derived.states.items()},
            "matrices": {k: [[str(e) for e in row] for row in v.tolist()]
                         for k, v in mats.items()},
            "exact": derived.exact,
        }, indent=2)
    if fmt == "latex":
        return "\n\n".join(f"{_latex_name(k)} = {sp.latex(v)}" for k, v in mats.items())
    return "\n\n".join(f"{k} =\n{sp.pretty(v, wrap_line=False, use_unicode=False)}"
                       for k, v in mats.items())


def _latex_name(name: str) -> str:
    head, _, tail = name.partition("_")
    return f"{head}_{{\\mathrm{{{tail}}}}}" if tail else head


def cmd_derive(args) -> None:
    check_model_id(args.model)
    overrides = parse_set(args.set)
    dof = args.dof
    if args.symbolic and (args.preset or overrides):
        raise UsageError("--symbolic cannot be combined with --preset or --set")
    if args.symbolic:
        print(_symbolic_output(args.model, dof, args.format))
        return
    values, derived, mats = numeric_model(args.model, preset=args.preset,
                                          overrides=overrides, dof=dof)
    stability = mode_stability(mats)
    if args.format == "json":
        print(json.dumps({
            "model": args.model,
            "params": {k: _jsonable(v) for k, v in values.items()},
            "states": {k: derived.state_names(k) for k in derived.states},
            "matrices": {k: v.tolist() for k, v in mats.items()},
            "mode_stability": stability,
            "exact": derived.exact,
        }, indent=2))
        return
    if args.format == "latex":
        print("\n\n".join(f"{_latex_name(k)} = {sp.latex(sp.Matrix(v).evalf(6))}"
                          for k, v in mats.items()))
        return
    print(f"{args.model} at " + ", ".join(
        f"{k}={v:g}" if not isinstance(v, np.ndarray) else f"{k}={v.tolist()}"
        for k, v in values.items()))
    for k in derived.states:
        print(f"states ({k}): {', '.join(derived.state_names(k))}")
    with np.printoptions(precision=6, suppress=False, linewidth=150):
        for k, v in mats.items():
            print(f"\n{k} =\n{v}")
    print()
    for mode, s in stability.items():
        slow, fast = s["slowest_eigenvalue"], s["fastest_eigenvalue"]
        print(f"{mode:<10} alone: {'stable' if s['stable'] else 'UNSTABLE'}; slowest eigenvalue "
              f"{slow[0]:.6g}{slow[1]:+.6g}j, fastest {fast[0]:.6g}{fast[1]:+.6g}j")


def cached_ledger(models: tuple[str, ...] | None):
    """The ledger, cached on disk under a hash of every source file of ``symbolic``.

    The cache holds plain JSON (parsed, never evaluated); a corrupt entry is rebuilt.
    """
    sources = sorted(Path(symbolic.__file__).parent.rglob("*.py"))
    digest = key(*(p.read_bytes() for p in sources), repr(models))
    path = cache_dir("ledger") / f"{digest}.json"
    try:
        return [LedgerRow(**row) for row in json.loads(path.read_text())]
    except (OSError, ValueError, TypeError):
        rows = list(ledger(models))
        atomic_write_text(path, json.dumps([r.as_dict() for r in rows]))
        return rows


def cmd_check(args) -> None:
    for m in args.models:
        check_model_id(m)
    rows = cached_ledger(tuple(args.models) if args.models else None)
    if args.json:
        print(json.dumps([r.as_dict() for r in rows], indent=2))
        return
    w = {"model": 22, "equation": 8, "entry": 12, "verdict": 12}
    print(f"{'model':<{w['model']}} {'eq.':<{w['equation']}} {'entry':<{w['entry']}} "
          f"{'verdict':<{w['verdict']}} reason")
    for r in rows:
        print(f"{r.model:<{w['model']}} {r.equation:<{w['equation']}} {r.entry:<{w['entry']}} "
              f"{r.verdict:<{w['verdict']}} {r.reason}")
        if r.verdict != "agrees":
            print(f"{'':<{w['model'] + w['equation'] + 2}}printed: {r.printed}")
            print(f"{'':<{w['model'] + w['equation'] + 2}}derived: {r.derived}")
    c = counts(rows)
    print("\n" + ", ".join(f"{k}: {v}" for k, v in sorted(c.items())) + f" ({len(rows)} entries)")


def _add_simulate_parser(sub) -> None:
    """The ``simulate`` subcommand's arguments (DESIGN §4)."""
    s = sub.add_parser("simulate", help="time simulation of the actual control laws on the plant")
    s.add_argument("model")
    s.add_argument("--controller", default="hybrid",
                   choices=["hybrid", "impedance", "admittance", "ideal", "all"])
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
    s.add_argument("--dof", type=int, help="number of joints of the N-DOF models (default 2)")
    s.add_argument("--x0", type=_number_or_list,
                   help="equilibrium x_0 (default 1); N-DOF: one value or one per joint")
    s.add_argument("--x-init", type=_number_or_list, default=0.0)
    s.add_argument("--no-gravity-compensation", action="store_true",
                   help="controller ignores gravity, plant keeps it (lwr-joint; Figs 6.4, 6.11)")
    env = s.add_mutually_exclusive_group()
    env.add_argument("--env-rest", type=_number_or_list,
                     help="spring F_ext = -k_e (x - REST) (default 0)")
    env.add_argument("--surface", type=float, help="unilateral spring surface at Q")
    env.add_argument("--free", action="store_true", help="no environment")
    s.add_argument("--json", nargs="?", const="-", metavar="F")
    s.add_argument("--csv", metavar="F")
    s.add_argument("--plot", metavar="F")
    s.set_defaults(func=cmd_simulate)


def _number_or_list(text: str) -> float | tuple[float, ...]:
    """A number, or comma-separated numbers (one per joint of an N-DOF model)."""
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expects a number or comma-separated numbers, "
                                         f"got {text!r}") from None
    return vals[0] if len(vals) == 1 else vals


def _numbers(text: str | None, flag: str, count: int | None = None) -> tuple[float, ...]:
    if text is None:
        return ()
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"{flag} expects comma-separated numbers, got {text!r}") from None
    if count is not None and len(vals) != count:
        raise UsageError(f"{flag} expects {count} comma-separated numbers, got {text!r}")
    return vals


def cmd_simulate(args) -> None:
    from hybrid_opt.simulate import simulate
    from hybrid_opt.simulate.output import plot, to_csv, to_json

    check_model_id(args.model)
    overrides = parse_set(args.set)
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
        options["friction"] = _numbers(args.friction, "--friction", 2)
    if args.saturation is not None:
        options["saturation"] = args.saturation
    if args.k_h is not None:
        options["k_h"] = _numbers(args.k_h, "--k-h")
    if args.free:
        options["environment"] = "free"
    elif args.surface is not None:
        options |= {"environment": "surface", "surface": args.surface}
    elif args.env_rest is not None:
        options["env_rest"] = args.env_rest
    for flag, path in (("--json", args.json), ("--csv", args.csv), ("--plot", args.plot)):
        if path not in (None, "-") and not Path(path).resolve().parent.is_dir():
            raise UsageError(f"{flag}: folder of {path!r} does not exist")
    if args.plot:
        from hybrid_opt.figures import check_plot_path

        check_plot_path(args.plot)
    controllers = (["hybrid", "impedance", "admittance", "ideal"] if args.controller == "all"
                   else [args.controller])
    runs = []
    for c in controllers:  # every run first: nothing is written on an error
        runs.append(simulate(args.model, controller=c, n=args.n, delta=args.delta, k_e=args.ke,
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
        atomic_write_text(args.csv, to_csv(runs))
    if args.plot:
        plot(runs, args.plot)
    if args.json is None:
        for r in runs:
            m = r.metrics
            print(f"{r.controller:<11} final {m['final_position']:.6g}  ss error vs ideal "
                  f"{m['steady_state_error']:.3g}  overshoot {m['overshoot_percent']:.3g} %  "
                  f"settling {m['settling_time']:.4g} s  rms vs ideal {m['rms_vs_ideal']:.3g}  "
                  f"peak force {m['peak_force']:.4g}  max switch jump "
                  f"{m['max_switch_jump']:.4g}")


def _add_design_parser(sub) -> None:
    from hybrid_opt.design.cli import add_parser

    add_parser(sub)


def _add_reproduce_parser(sub) -> None:
    """``reproduce``: every figure, the ledger, boundaries and designs as one report."""
    r = sub.add_parser("reproduce", help="regenerate the thesis figures and write a report "
                                         "(index.html, report.md)")
    r.add_argument("--figure", action="append", metavar="ID",
                   help="figure number, e.g. 5.3 (repeatable; default: every figure)")
    r.add_argument("--out", default="hybrid-opt-report", metavar="DIR",
                   help="output folder (default ./hybrid-opt-report; created if missing)")
    r.add_argument("--fast", action="store_true", help="coarser grids and shorter runs")
    r.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args) -> None:
    from hybrid_opt.report import ReproduceError, reproduce

    data = reproduce(args.figure, args.out, fast=args.fast)
    bad = [f for f in data["figures"] if f["status"] != "ok"]
    for f in bad:
        print(f"hybrid-opt: note: figure {f['number']} {f['status']}: {f['reason']}",
              file=sys.stderr)
    print(f"wrote {Path(args.out) / 'index.html'} and {Path(args.out) / 'report.md'} "
          f"({len(data['figures']) - len(bad)} figure(s), {data['seconds']:.0f} s)")
    failed = [f["number"] for f in bad if f["status"] == "failed"]
    if failed:
        raise ReproduceError(f"figure(s) {', '.join(failed)} failed; the report lists why")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="hybrid-opt", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    m = sub.add_parser("models", help="list the models: id, section, states, parameters, presets")
    m.add_argument("--json", action="store_true")
    m.set_defaults(func=cmd_models)

    d = sub.add_parser("derive", help="derive a model's closed-loop matrices and reset maps")
    d.add_argument("model")
    d.add_argument("--preset", choices=None)
    d.add_argument("--set", action="append", metavar="NAME=VALUE")
    d.add_argument("--dof", type=int, help="number of joints of the N-DOF models (default 2)")
    d.add_argument("--format", choices=["text", "latex", "json"], default="text")
    d.add_argument("--symbolic", action="store_true",
                   help="SymPy expressions instead of numbers (slow for N-DOF with dof > 2)")
    d.set_defaults(func=cmd_derive)

    c = sub.add_parser("check", help="the errata ledger: printed against derived, per entry")
    c.add_argument("models", nargs="*")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_check)
    _add_simulate_parser(sub)
    from hybrid_opt.cli_stability import add_parsers as _add_stability_parsers

    _add_stability_parsers(sub)
    from hybrid_opt.cli_margins import add_parser as _add_margins_parser

    _add_margins_parser(sub)
    _add_design_parser(sub)
    _add_reproduce_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError("missing command; choose one of: models, derive, check, stability, "
                             "boundary, margins, simulate, design, reproduce")
        if getattr(args, "preset", None) is not None:
            get_preset(args.preset, getattr(args, "model", None))
        args.func(args)
    except HybridOptError as exc:
        print(f"hybrid-opt: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
