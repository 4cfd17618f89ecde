"""The ``hybrid-opt`` command line: a thin layer over Python calls.

Every error a user can cause is a :class:`~symbolic.errors.HybridOptError`; it is
printed as one line on stderr with exit status 2, never a traceback, and nothing is
written before the inputs have all been checked.

One module per command (``models``, ``derive``, ``check``, ``simulate``, ``stability``
with ``boundary``, ``margins``, ``design`` with one module per method, ``validate``,
``reproduce``);
each parses its options, calls the public API and prints.  No module outside this
package imports it.

May import: everything.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from hybrid_opt.cli import (
    check,
    derive,
    margins,
    models,
    reproduce,
    simulate,
    stability,
    validate,
)
from hybrid_opt.cli import design as design_cmd
from hybrid_opt.cli._args import Parser, SpecError, UsageError, parse_range, parse_set, parse_spec
from symbolic.errors import HybridOptError
from symbolic.presets import get_preset

__all__ = ["build_parser", "main", "UsageError", "SpecError", "parse_set", "parse_spec",
           "parse_range"]

COMMANDS = ("models", "derive", "check", "stability", "boundary", "margins", "simulate",
            "design", "validate", "reproduce")


def build_parser() -> Parser:
    """The ``hybrid-opt`` parser with every sub-command registered."""
    p = Parser(prog="hybrid-opt", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", parser_class=Parser)
    models.add_parser(sub)
    derive.add_parser(sub)
    check.add_parser(sub)
    simulate.add_parser(sub)
    stability.add_parsers(sub)
    margins.add_parser(sub)
    design_cmd.add_parser(sub)
    validate.add_parser(sub)
    reproduce.add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hybrid-opt ARGV``; exit status 0, or 2 after a one-line error on stderr."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError(f"missing command; choose one of: {', '.join(COMMANDS)}")
        if getattr(args, "preset", None) is not None:
            get_preset(args.preset, getattr(args, "model", None))
        args.func(args)
    except HybridOptError as exc:
        print(f"hybrid-opt: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0
