"""``hybrid-opt design MODEL --method schedule``: the table file, the certificate line, bad
input as one line with exit 2 and nothing written."""

from __future__ import annotations

import json

import numpy as np

from hybrid_opt.adaptive.schedule import load_schedule
from hybrid_opt.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


BASE = ("design", "rigid-1dof-pd", "--method", "schedule", "--preset", "3.26",
        "--ke-range", "0:300", "--cells", "3", "--n", "0.2", "--cell-points", "3",
        "--choose", "map")


def test_schedule_json_and_certificate_line(capsys, tmp_path):
    f = tmp_path / "schedule.json"
    code, out, err = run(capsys, *BASE, "--certify", "--json", str(f))
    assert code == 0, err
    assert "common quadratic Lyapunov function" in out and "no dwell time needed" in out
    s = load_schedule(f, model="rigid-1dof-pd")
    d = json.loads(f.read_text())
    assert d["certified"] is True and d["dwell_periods"] is None and len(d["cells"]) == 3
    assert s.cells[0].n == 0.2
    # the certificate in the file checks by eigenvalues
    from hybrid_opt.adaptive.schedule import schedule_maps

    ti = 1.0 / np.array(d["certificate"]["scaling"])  # P~ is of T^-1 Phi T
    P = ti[:, None] * np.array(d["certificate"]["P"]) * ti[None, :]
    cells, nbs = schedule_maps(s)
    for A in [A for c in cells + nbs for A in c]:
        assert np.linalg.eigvalsh(A.T @ P @ A - P).max() < 0


def test_without_certify_the_table_says_so(capsys, tmp_path):
    code, out, err = run(capsys, *BASE, "--json", "-")
    assert code == 0, err
    d = json.loads(out)
    assert d["certified"] is None and d["dwell_periods"] is None


def test_bad_input_one_line_nothing_written(capsys, tmp_path):
    f = tmp_path / "s.json"
    for extra, match in (
            (("--ke-range", "5:1"), "--ke-range"),
            (("--cells", "0"), "cells"),
            (("--ke-error", "2"), "ke_error"),
            (("--delay", "0.002"), "sample_time"),
            (("--u-max", "3"), "--u-max"),
    ):
        code, out, err = run(capsys, *BASE, *extra, "--json", str(f))
        assert code == 2 and match in err and err.count("\n") == 1, (extra, err)
        assert not f.exists()
    code, _, err = run(capsys, "design", "lwr-joint", "--method", "schedule", "--ke-range",
                       "0:10", "--cells", "2")
    assert code == 2 and "rigid-1dof-pd, flexible-1dof-pd" in err
    code, _, err = run(capsys, "design", "rigid-1dof-pd", "--method", "schedule", "--cells",
                       "2")
    assert code == 2 and "--ke-range" in err
    code, _, err = run(capsys, "design", "rigid-1dof-pd", "--method", "moore-penrose",
                       "--cells", "2")
    assert code == 2 and "--cells is for --method schedule" in err
