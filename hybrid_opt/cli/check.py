"""``hybrid-opt check``: the errata ledger, printed against derived, per entry."""

from __future__ import annotations

import json

from hybrid_opt.report.ledger import cached_ledger
from symbolic.errata import counts
from symbolic.models import check_model_id

__all__ = ["add_parser", "cmd_check"]


def add_parser(sub) -> None:
    """Register ``check`` on the sub-parsers ``sub``."""
    c = sub.add_parser("check", help="the errata ledger: printed against derived, per entry")
    c.add_argument("models", nargs="*")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_check)


def cmd_check(args) -> None:
    """``hybrid-opt check [MODEL ...] [--json]``: one line per ledger entry and the counts."""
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
