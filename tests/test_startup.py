"""Startup (issue 21): ``import hybrid_opt`` loads none of the heavy libraries; the public
names still resolve (on first use)."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("casadi", "sympy", "scipy", "matplotlib", "cvxpy", "pinocchio")


def _loaded(code: str) -> list[str]:
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps([m for m in {list(HEAVY)!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_import_loads_no_heavy_library():
    assert _loaded("import hybrid_opt") == []


def test_the_probe_sees_a_heavy_import():
    assert _loaded("import hybrid_opt\nhybrid_opt.spectral_radius") != []


def test_every_public_name_resolves():
    import hybrid_opt

    assert set(hybrid_opt.__all__) == set(dir(hybrid_opt)) & set(hybrid_opt.__all__)
    for name in hybrid_opt.__all__:
        assert getattr(hybrid_opt, name) is not None, name
    assert callable(hybrid_opt.simulate)


def test_help_loads_no_heavy_library():
    code = ("import sys\nfrom hybrid_opt.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass")
    assert _loaded(code) == []


def test_the_command_list_matches_the_commands():
    """``hybrid-opt --help`` lists each command with the help its own module registers."""
    from hybrid_opt.cli import COMMAND_TABLE, build_parser

    def helps(parser):
        (sub,) = [a for a in parser._actions if a.dest == "command"]
        return {a.dest: a.help for a in sub._choices_actions}

    full, short = helps(build_parser()), helps(build_parser(""))
    assert full == short == {name: text for name, (_, text) in COMMAND_TABLE.items()}
