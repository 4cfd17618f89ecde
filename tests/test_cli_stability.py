"""`hybrid-opt stability` / `boundary`: schemas, SPEC parsing, one-line errors, nothing written."""

import json

import numpy as np
import pytest

from hybrid_opt.cli import SpecError, main, parse_range, parse_spec

pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_parse_spec_forms():
    assert parse_spec("0.5").tolist() == [0.5]
    assert parse_spec("0, 0.5,1").tolist() == [0, 0.5, 1]
    np.testing.assert_allclose(parse_spec("0:1:5"), np.linspace(0, 1, 5))
    np.testing.assert_allclose(parse_spec("1:1e4:5:log"), [1, 10, 100, 1e3, 1e4])
    assert parse_range("0:10") == (0.0, 10.0)


@pytest.mark.parametrize("bad", ["", " ", "1,,2", "a", "0:1", "0:1:x", "0:1:0", "0:1:5:lin",
                                 "0:10:3:log", "nan", "1:2:3:4"])
def test_parse_spec_rejects(bad):
    with pytest.raises(SpecError):
        parse_spec(bad)


def test_single_point_json(capsys):
    code, out, err = run(capsys, "stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5",
                         "--ke", "1e4", "--preset", "2.33", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert set(doc) == {"model", "params", "delta", "analysis", "sample_time", "delay", "points"}
    assert doc["analysis"] == "continuous"
    (pt,) = doc["points"]
    assert {"n", "k_e", "spectral_radius", "stable", "eig_A_dis", "eig_A_eq"} <= set(pt)
    assert max(np.hypot(*z) for z in pt["eig_A_dis"]) == pytest.approx(pt["spectral_radius"])


def test_grid_json_file_and_csv(capsys, tmp_path):
    j, c = tmp_path / "m.json", tmp_path / "m.csv"
    code, _, err = run(capsys, "stability", "rigid-1dof", "--delta", "0.05", "--n", "0:1:4",
                       "--ke", "1:1e6:3:log", "--preset", "2.33", "--json", str(j),
                       "--csv", str(c))
    assert code == 0, err
    doc = json.loads(j.read_text())
    assert len(doc["points"]) == 12
    assert len(c.read_text().strip().splitlines()) == 13


@pytest.mark.slow
def test_boundary_json(capsys):
    code, out, err = run(capsys, "boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.5,1",
                         "--ke-range", "1:1e6", "--preset", "2.33", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert set(doc) == {"model", "params", "delta", "analysis", "sample_time", "delay",
                        "ke_range", "results"}
    r = doc["results"][0]
    assert set(r) == {"n", "critical_ke", "crossings", "stable_intervals"}
    assert r["critical_ke"] == pytest.approx(22355.72, rel=1e-5)


@pytest.mark.parametrize("argv", [
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "", "--ke", "1"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "1.5", "--ke", "1"],
    ["stability", "rigid-1dof", "--delta", "0", "--n", "0.5", "--ke", "1"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5", "--ke", "-3"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0:1:x", "--ke", "1"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0:1:100000", "--ke",
     "1:1e7:100000:log"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5", "--ke", "1", "--set", "q=1"],
    ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.5", "--ke-range", "5:1"],
    ["boundary", "rigid-1dof", "--delta", "-1", "--n", "0.5"],
])
def test_bad_input_one_line_exit_2_nothing_written(capsys, tmp_path, argv):
    out_file = tmp_path / "out.json"
    code, out, err = run(capsys, *argv, "--json", str(out_file))
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("hybrid-opt: error:")
    assert not out_file.exists()
    assert list(tmp_path.glob("*.tmp")) == [] and list(tmp_path.glob(".*")) == []


@pytest.mark.slow
def test_lwr_joint_needs_no_ke_and_others_do(capsys):
    from hybrid_opt.analysis.stability import spectral_radius
    from hybrid_opt.cli import main

    assert main(["stability", "lwr-joint", "--delta", "0.025", "--n", "0,0.5", "--preset", "6.5",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    rho = spectral_radius("lwr-joint", delta=0.025, n=0.5, k_e=None, preset="6.5")
    assert [p["k_e"] for p in doc["points"]] == [None, None]
    assert doc["points"][1]["spectral_radius"] == pytest.approx(rho, rel=1e-12)
    assert main(["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5"]) == 2
    assert "--ke is required" in capsys.readouterr().err
