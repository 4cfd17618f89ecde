"""``--dof N`` on the CLI and rho of A_dis at N = 7, 10 against an independent scipy computation.

The matrices printed by ``derive --dof N --format json`` (random SPD parameters) give
``A_dis = S_ia expm(A_a n delta) S_ai expm(A_i (1 - n) delta)`` (2.28) by
``scipy.linalg.expm``; its spectral radius must equal the one ``stability --dof N`` prints
(single point: the full A_dis; a grid: the batched, rank-reduced evaluator).
"""

from __future__ import annotations

import json

import laws
import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.cli import main

DELTA = 0.05


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _sets(dof: int, seed: int) -> list[str]:
    rng = np.random.default_rng(seed)
    mats = {"M": laws.spd(rng, dof, 0.5, 3.0), "C": laws.spd(rng, dof, 0.1, 2.0),
            "M_theta": laws.spd(rng, dof, 0.3, 3.0), "K_theta": laws.spd(rng, dof, 50, 500),
            "D_theta": laws.spd(rng, dof, 5, 60), "K_p": laws.spd(rng, dof, 1e4, 1e6)}
    out = []
    for k, v in mats.items():
        out += ["--set", f"{k}={json.dumps(v.tolist())}"]
    return out


def _scipy_rho(doc: dict, n: float) -> float:
    m = {k: np.array(v, dtype=float) for k, v in doc["matrices"].items()}
    a_dis = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * DELTA) @ m["S_ai"]
             @ scipy.linalg.expm(m["A_i"] * (1 - n) * DELTA))
    return float(np.abs(np.linalg.eigvals(a_dis)).max())


@pytest.mark.parametrize("dof", [7, 10])
def test_rho_against_scipy_from_derive(capsys, dof):
    sets = _sets(dof, dof)
    kes = (30.0, 3e4)
    docs = {}
    for ke in kes:
        code, out, err = run(capsys, "derive", "rigid-ndof-linear", "--dof", str(dof),
                             "--format", "json", "--set", f"k_e={ke}", *sets)
        assert code == 0, err
        docs[ke] = json.loads(out)
        assert np.array(docs[ke]["matrices"]["A_a"]).shape == (4 * dof, 4 * dof)
    ns = np.linspace(0.0, 1.0, 5)
    code, out, err = run(capsys, "stability", "rigid-ndof-linear", "--dof", str(dof),
                         "--delta", str(DELTA), "--n", "0:1:5", "--ke", "30,3e4", "--json",
                         *sets)
    assert code == 0, err
    rows = json.loads(out)["points"]
    assert len(rows) == ns.size * len(kes)
    for r in rows:
        want = _scipy_rho(docs[r["k_e"]], r["n"])
        assert r["spectral_radius"] == pytest.approx(want, rel=1e-9)
    code, out, err = run(capsys, "stability", "rigid-ndof-linear", "--dof", str(dof),
                         "--delta", str(DELTA), "--n", "0.3", "--ke", "3e4", "--json", *sets)
    assert code == 0, err
    point = json.loads(out)["points"][0]
    assert point["spectral_radius"] == pytest.approx(_scipy_rho(docs[3e4], 0.3), rel=1e-10)
    # the check can fail: a different n gives a different rho
    assert abs(_scipy_rho(docs[3e4], 0.35) / point["spectral_radius"] - 1) > 1e-6


def test_boundary_at_dof_7_against_scipy():
    """The critical k_e at N = 7 separates rho < 1 from rho > 1 by scipy on derived matrices."""
    from hybrid_opt.analysis.stability import boundary
    from hybrid_opt.models.ndof.resolve import matrix_model

    (b,) = boundary("rigid-ndof-linear", delta=DELTA, n=0.5, dof=7, ke_range=(1.0, 1e6),
                    points_per_decade=20)
    crit = b.critical_ke
    assert crit is not None and 1e3 < crit < 1e6
    for factor, stable in ((1 - 1e-6, True), (1 + 1e-6, False)):
        doc = {"matrices": matrix_model("rigid-ndof-linear", dof=7,
                                        k_e=crit * factor).matrices}
        assert (_scipy_rho(doc, 0.5) < 1) == stable


@pytest.mark.parametrize("argv, needle", [
    (["derive", "rigid-ndof-linear", "--dof", "13"], "1..12"),
    (["derive", "rigid-ndof-linear", "--dof", "0"], "1..12"),
    (["derive", "rigid-ndof-linear", "--dof", "8", "--symbolic"], "limited to dof <= 6"),
    (["derive", "rigid-1dof", "--dof", "3"], "N-DOF models only"),
    (["stability", "rigid-1dof", "--dof", "2", "--delta", "0.05", "--n", "0.5", "--ke", "1"],
     "N-DOF models only"),
    (["boundary", "rigid-ndof-linear", "--dof", "20", "--delta", "0.05", "--n", "0.5"],
     "1..12"),
    (["design", "rigid-1dof-pd", "--method", "moore-penrose", "--dof", "3"],
     "N-DOF models only"),
])
def test_bad_dof_one_line(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert needle in err and len(err.strip().splitlines()) == 1
