"""The ``hybrid-opt`` command line: a thin layer over Python calls.

Every error a user can cause is a :class:`~symbolic.errors.HybridOptError`; it is
printed as one line on stderr with exit status 2, never a traceback, and nothing is
written before the inputs have all been checked.

One module per command (``models``, ``derive``, ``check``, ``simulate``, ``stability``
with ``boundary``, ``margins``, ``design`` with one module per method, ``export``,
``scenarios``, ``validate``, ``reproduce``); each parses its options, calls the public API
and prints.  No module outside this package imports it.  Only the module of the command
run is imported (:data:`COMMAND_TABLE`), so ``hybrid-opt --help`` loads none of the
numerics.

May import: everything.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from hybrid_opt.cli._parser import Parser, SpecError, UsageError
from symbolic.errors import HybridOptError

__all__ = ["build_parser", "main", "UsageError", "SpecError", "parse_set", "parse_spec",
           "parse_range"]


def __getattr__(name: str):
    """The SPEC parsers, re-exported on first use (they need numpy)."""
    if name in ("parse_set", "parse_spec", "parse_range"):
        from hybrid_opt.cli import _args

        return getattr(_args, name)
    raise AttributeError(f"module 'hybrid_opt.cli' has no attribute {name!r}")

#: command -> (the module that registers its parser, its line in ``hybrid-opt --help``)
COMMAND_TABLE = {
    "models": ("models", "list the models: id, section, states, parameters, presets"),
    "derive": ("derive", "derive a model's closed-loop matrices and reset maps"),
    "check": ("check", "the errata ledger: printed against derived, per entry"),
    "simulate": ("simulate", "time simulation of the actual control laws on the plant"),
    "stability": ("stability", "spectral radius of the one-period map on an n x k_e grid"),
    "boundary": ("stability", "every stability crossing in k_e, per n"),
    "margins": ("margins", "critical delay, critical gain and largest sample time of the "
                           "digital loop"),
    "design": ("design", "switching gains K_h (Moore-Penrose) or K_ei (eigenvalues)"),
    "export": ("export", "the whole digital controller as C99 (hybrid_controller.h/.c): "
                         "hc_init, hc_step, hc_reset"),
    "scenarios": ("scenarios", "the scenario library: scheduled against the best fixed "
                               "controller on each profile"),
    "validate": ("validate", "run the digital controller on MuJoCo and compare the "
                             "measured growth rate with rho(Phi)"),
    "reproduce": ("reproduce", "regenerate the thesis figures and write a report "
                               "(index.html, report.md)"),
}
#: the commands in the order the "missing command" message names them
COMMANDS = ("models", "derive", "check", "stability", "boundary", "margins", "simulate",
            "design", "export", "scenarios", "validate", "reproduce")


def _command_module(name: str):
    module = importlib.import_module(f"hybrid_opt.cli.{COMMAND_TABLE[name][0]}")
    return module


def _register(sub, module) -> None:
    (module.add_parsers if hasattr(module, "add_parsers") else module.add_parser)(sub)


def build_parser(command: str | None = None) -> Parser:
    """The ``hybrid-opt`` parser: every sub-command registered, or only ``command`` (its
    module is the only one imported, so that one command starts fast).

    ``command=""`` gives the command list alone (``hybrid-opt --help``): each command a
    one-line entry, no module imported.
    """
    p = Parser(prog="hybrid-opt", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", parser_class=Parser)
    if command == "":
        for name, (_, text) in COMMAND_TABLE.items():
            sub.add_parser(name, help=text)
        return p
    names = tuple(COMMAND_TABLE) if command is None else (command,)
    done = set()
    for name in names:
        module = _command_module(name)
        if module.__name__ not in done:
            _register(sub, module)
            done.add(module.__name__)
    return p


def _command_of(argv: Sequence[str]) -> str:
    """The command word of ``argv`` if it names a command, else ``""``."""
    word = next((a for a in argv if not a.startswith("-")), "")
    return word if word in COMMAND_TABLE else ""


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hybrid-opt ARGV``; exit status 0, or 2 after a one-line error on stderr."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser(_command_of(argv)).parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError(f"missing command; choose one of: {', '.join(COMMANDS)}")
        if getattr(args, "preset", None) is not None:
            from symbolic.presets import get_preset

            get_preset(args.preset, getattr(args, "model", None))
        from hybrid_opt.cli.robot import cartesian_ke_default

        cartesian_ke_default(args)
        args.func(args)
    except HybridOptError as exc:
        print(f"hybrid-opt: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0
