"""``hybrid-opt models``: every model with its states, parameters and presets."""

from __future__ import annotations

import json

from hybrid_opt.cli._io import plain_number
from symbolic.models import MODELS, NDOF, get_spec
from symbolic.numeric import resolve
from symbolic.presets import PRESETS

__all__ = ["add_parser", "cmd_models", "model_rows"]


def add_parser(sub) -> None:
    """Register ``models`` on the sub-parsers ``sub``."""
    m = sub.add_parser("models", help="list the models: id, section, states, parameters, presets")
    m.add_argument("--json", action="store_true")
    m.set_defaults(func=cmd_models)


def model_rows() -> list[dict]:
    """One JSON row per model: id, section, title, states, parameters, presets, dof."""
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
                 "default": plain_number(defaults[p.name]),
                 "derived_default": p.derived is not None}
                for p in spec.params
            ],
            "presets": [name for name, pre in PRESETS.items() if model_id in pre.models],
            "dof": "parameter (--dof, default 2)" if model_id in NDOF else 1,
        })
    return rows


def cmd_models(args) -> None:
    """``hybrid-opt models [--json]``."""
    rows = model_rows()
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
