"""Progress bars (:mod:`hybrid_opt.runtime.progress`): shown on a terminal or when asked for, silent
otherwise and under ``--quiet``; results never depend on them."""

import io
import json
import sys

import pytest

from hybrid_opt.cli import main
from hybrid_opt.runtime.executor import run_map
from hybrid_opt.runtime.progress import Progress, is_enabled, quiet, track

pytestmark = pytest.mark.usefixtures("vm_env")


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _square(x):
    return x * x


def test_silent_unless_terminal_or_asked():
    plain, tty = io.StringIO(), Tty()
    assert not is_enabled(None, plain) and is_enabled(None, tty)
    with Progress(3, "job", stream=plain) as bar:
        for _ in range(3):
            bar.step("x")
    assert plain.getvalue() == ""
    with Progress(3, "job", stream=tty) as bar:
        for i in range(3):
            bar.step(f"step {i}")
    assert "job" in tty.getvalue() and "3/3" in tty.getvalue()
    with quiet():  # --quiet: not even on a terminal, unless forced
        assert not is_enabled(None, tty) and is_enabled(True, plain)
    assert is_enabled(None, tty)


def test_track_and_run_map_results_unchanged(monkeypatch):
    tty = Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert list(track(range(4), "items")) == [0, 1, 2, 3]
    assert run_map(_square, [1, 2, 3], executor="serial", desc="squares") == [1, 4, 9]
    text = tty.getvalue()
    assert "items" in text and "4/4" in text and "squares" in text and "3/3" in text
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert run_map(_square, [1, 2, 3], executor="serial") == [1, 4, 9]
    assert sys.stderr.getvalue() == ""


def test_boundary_progress_is_only_output(monkeypatch):
    from hybrid_opt.analysis.stability import boundary

    kw = dict(delta=0.05, n=[0.2, 0.3], ke_range=(1.0, 1e3), points_per_decade=20,
              preset="2.33")
    monkeypatch.setattr(sys, "stderr", Tty())
    shown = boundary("rigid-1dof", progress=True, **kw)
    assert "boundary" in sys.stderr.getvalue()
    monkeypatch.setattr(sys, "stderr", Tty())
    silent = boundary("rigid-1dof", progress=False, **kw)
    assert sys.stderr.getvalue() == ""
    assert [b.crossings for b in shown] == [b.crossings for b in silent]


@pytest.mark.parametrize("extra, bar", [([], True), (["--quiet"], False)])
def test_design_grid_bar_on_a_terminal_and_quiet(monkeypatch, capsys, extra, bar):
    argv = ["design", "rigid-1dof-pd", "--method", "moore-penrose", "--n", "0.5,1", "--ke",
            "100", "--preset", "3.26", "--json", *extra]
    capsys.readouterr()
    tty = Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert len(json.loads(out)) == 2
    assert ("design moore-penrose" in tty.getvalue()) is bar
