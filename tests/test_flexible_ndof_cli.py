"""CLI of the N-DOF flexible arm: design (Moore-Penrose, N x 4N gains) and simulate."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("hybrid_opt.models.ndof.resolve")

from hybrid_opt.cli import main  # noqa: E402
from hybrid_opt.design.arms.flexible import flexible_ndof_gain  # noqa: E402


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_design_json(capsys):
    code, out, err = run(capsys, "design", "flexible-ndof-linear", "--method", "moore-penrose",
                         "--delta", "0.01", "--n", "0.5", "--ke", "300", "--desired", "rigid",
                         "--json")
    assert code == 0, err
    doc = json.loads(out)
    K = np.array(doc["K_h"])
    assert K.shape == (2, 8) and np.array(doc["K_switch"]).shape == (2, 8)
    ref = flexible_ndof_gain(delta=0.01, n=0.5, k_e=300.0, desired="rigid", dof=2)
    np.testing.assert_allclose(K, ref.K_h, rtol=1e-12)


@pytest.mark.parametrize(("argv", "match"), [
    (["--method", "moore-penrose", "--n", "0"], "n must be > 0"),
    (["--method", "eigen-match"], "not available for flexible-ndof-linear"),
    (["--method", "moore-penrose", "--desired", "soft"], "desired must be one of"),
])
def test_design_bad_input_is_one_line(capsys, argv, match):
    code, out, err = run(capsys, "design", "flexible-ndof-linear", *argv)
    assert code == 2 and out == ""
    assert match in err and err.count("\n") == 1


def test_simulate_json(capsys):
    code, out, err = run(capsys, "simulate", "flexible-ndof-nonlinear", "--n", "0.5",
                         "--delta", "0.002", "--ke", "1000", "--duration", "0.01", "--dt",
                         "1e-4", "--sample-time", "0", "--preset", "6.5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["model"] == "flexible-ndof-nonlinear" and "metrics" in doc
    code, out, err = run(capsys, "simulate", "flexible-ndof-nonlinear", "--noise", "0.1",
                         "--duration", "0.01", "--sample-time", "0")
    assert code == 2 and "option noise is not available" in err and err.count("\n") == 1
