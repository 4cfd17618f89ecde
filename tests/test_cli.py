"""End-to-end checks of the command line: schemas, exit codes, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from hybrid_opt.cli import main
from symbolic.models import MODELS
from symbolic.presets import PRESETS


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_models_json_lists_every_model(capsys):
    code, out, _ = run(capsys, "models", "--json")
    assert code == 0
    rows = json.loads(out)
    assert [r["id"] for r in rows] == list(MODELS)
    rigid = rows[0]
    names = [p["name"] for p in rigid["parameters"]]
    assert names == ["m", "m_hat", "M_theta", "D_theta", "K_theta", "K_p", "K_d", "k_e"]
    assert rigid["states"]["admittance"] == ["e", "edot", "e_d", "edot_d"]


@pytest.mark.parametrize("model", [m for m in MODELS if m != "rigid-ndof-nonlinear"])
@pytest.mark.slow
def test_derive_json_with_each_fitting_preset(capsys, model):
    for preset in [p for p, v in PRESETS.items() if model in v.models]:
        code, out, err = run(capsys, "derive", model, "--preset", preset, "--format", "json")
        assert code == 0, err
        doc = json.loads(out)
        assert set(doc) >= {"model", "params", "states", "matrices", "mode_stability"}
        mats = doc["matrices"]
        key = "A" if model.endswith("convex") else "A_i"
        assert np.all(np.isfinite(np.array(mats[key])))
        if key == "A_i":
            n_i, n_a = len(doc["states"]["impedance"]), len(doc["states"]["admittance"])
            assert np.array(mats["S_ai"]).shape == (n_a, n_i)
            assert np.array(mats["S_ia"]).shape == (n_i, n_a)


def test_derive_rigid_numbers_with_m_not_m_theta(capsys):
    code, out, _ = run(capsys, "derive", "rigid-1dof", "--set", "m=2", "--set", "M_theta=0.5",
                       "--set", "K_p=1e4", "--format", "json")
    doc = json.loads(out)
    p = doc["params"]
    assert p["K_d"] == pytest.approx(1.4 * (1e4 * 2) ** 0.5)  # derived default follows m
    a_i = np.array(doc["matrices"]["A_i"])
    # independent: the desired impedance (2.2) with the spring (2.14)
    np.testing.assert_allclose(a_i, [[0, 1], [-(100 + 100) / 0.5, -p["D_theta"] / 0.5]])
    s = np.array(doc["matrices"]["S_ai"])
    r = 2 / 0.5
    s11 = 1 - 100 / 1e4 * (r - 1) - 100 / 1e4 * r  # (2.25) s11, which agrees
    assert s[2, 0] == pytest.approx(s11)


def test_derive_ndof_matrix_parameters(capsys):
    code, out, err = run(capsys, "derive", "rigid-ndof-linear", "--dof", "2", "--set",
                         "M=[[2, 0.3], [0.3, 1]]", "--format", "json")
    assert code == 0, err
    doc = json.loads(out)
    assert np.array(doc["matrices"]["A_a"]).shape == (8, 8)


def test_symbolic_derive_text_and_latex(capsys):
    code, out, _ = run(capsys, "derive", "rigid-1dof", "--symbolic", "--format", "latex")
    assert code == 0 and "\\frac" in out
    code, out, _ = run(capsys, "derive", "rigid-1dof-pd", "--symbolic", "--format", "json")
    assert json.loads(out)["matrices"]["B_ai"][2] == ["-K_d/K_p"]


@pytest.mark.slow
def test_check_json_schema_and_counts(capsys):
    code, out, _ = run(capsys, "check", "rigid-1dof", "--json")
    rows = json.loads(out)
    assert {r["verdict"] for r in rows} <= {"agrees", "thesis-typo", "ocr-artefact"}
    assert set(rows[0]) == {"model", "equation", "entry", "printed", "derived", "verdict",
                            "reason"}
    code, out, _ = run(capsys, "check")
    assert "thesis-typo" in out.splitlines()[-1]


@pytest.mark.parametrize("argv, needle", [
    (["derive", "nope"], "valid models"),
    (["derive", "rigid-1dof", "--set", "m=-1"], "m must be > 0"),
    (["derive", "rigid-1dof", "--set", "K_p=0"], "K_p must be > 0"),
    (["derive", "rigid-1dof", "--set", "bogus=1"], "parameters: m, m_hat"),
    (["derive", "rigid-1dof", "--set", "m=abc"], "not a number"),
    (["derive", "rigid-1dof", "--set", "m"], "NAME=VALUE"),
    (["derive", "rigid-1dof", "--preset", "9.9"], "valid presets"),
    (["derive", "rigid-1dof", "--preset", "5.58"], "presets for it"),
    (["derive", "rigid-ndof-linear", "--set", "M=[[1,2],[2,1]]"], "positive-definite"),
    (["derive", "flexible-1dof", "--set", "K_m=50"], "K_m must exceed K_theta"),
    (["check", "nope"], "valid models"),
    ([], "missing command"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


@pytest.mark.slow
def test_console_script_exit_status():
    proc = subprocess.run([sys.executable, "-m", "hybrid_opt.cli", "derive", "nope"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_ledger_cache_is_reused_and_rebuilt_when_corrupt(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path))
    _, first, _ = run(capsys, "check", "rigid-1dof-pd", "--json")
    files = list(tmp_path.rglob("*.json"))
    assert len(files) == 1
    _, second, _ = run(capsys, "check", "rigid-1dof-pd", "--json")
    assert second == first
    files[0].write_text("{ not json")
    _, third, _ = run(capsys, "check", "rigid-1dof-pd", "--json")
    assert third == first and json.loads(files[0].read_text())
