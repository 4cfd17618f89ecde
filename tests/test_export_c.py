"""C export of the online reset u_h + u_p (3.93), (5.151), (6.15), (6.20)."""

import json

import casadi as ca
import numpy as np
import pytest

from hybrid_opt.design.measured_reset import (
    discrete_weights,
    homogeneous_gain,
    online_reset,
    reset_kernels,
)
from hybrid_opt.export.reset_c import (
    ExportError,
    build_harness,
    export_reset_c,
    reset_functions,
    run_harness,
)
from hybrid_opt.runtime.codegen import find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def design():
    k = reset_kernels("flexible-1dof-measured", delta=0.025, n=0.5, preset="6.5", m_hat=3.0)
    return homogeneous_gain(k).ravel(), discrete_weights(k, 0.0005)


def test_casadi_functions_equal_the_numpy_reset(design):
    K_h, w = design
    par, baked = reset_functions(K_h, w)
    x = np.linspace(-0.1, 0.2, K_h.size)
    f = np.cos(np.arange(w.size))
    uh, up = online_reset(K_h, w, x, f)
    u_b = [float(v) for v in baked(x, f)]
    u_p = [float(v) for v in par(x, f, K_h, w)]
    np.testing.assert_allclose(u_b, [uh + up, uh, up], rtol=1e-14)
    np.testing.assert_allclose(u_p, u_b, rtol=1e-14)


@needs_cc
def test_generated_c_compiles_runs_and_is_fast(design, tmp_path):
    K_h, w = design
    files = export_reset_c(tmp_path / "c", K_h, w, meta={"note": "test"})
    assert {f.name for f in files} == {"hybrid_reset.c", "hybrid_reset.h", "main.c",
                                       "hybrid_reset_params.h", "Makefile",
                                       "hybrid_reset.json"}
    meta = json.loads((tmp_path / "c" / "hybrid_reset.json").read_text())
    out = run_harness(build_harness(tmp_path / "c"), calls=20_000)
    exp = meta["expected"]
    assert out["u"] == pytest.approx(exp["u"], rel=1e-13)
    assert out["u_h"] == pytest.approx(exp["u_h"], rel=1e-13)
    assert out["u_p"] == pytest.approx(exp["u_p"], rel=1e-13, abs=1e-18)
    assert out["u_param"] == pytest.approx(exp["u"], rel=1e-13)
    # 26 weights + 4 gains: tens of ns; the worst case is OS noise on a shared machine, the
    # 99.9 % quantile is the code's (target: well under 10 us)
    assert out["median_ns"] < 1_000 and out["p999_ns"] < 10_000


def test_export_is_atomic_on_error(design, tmp_path, monkeypatch):
    K_h, w = design
    dest = tmp_path / "c"

    def boom(self, prefix):
        raise OSError("disk full")

    monkeypatch.setattr(ca.CodeGenerator, "generate", boom)
    with pytest.raises(ExportError, match="disk full"):
        export_reset_c(dest, K_h, w)
    assert list(tmp_path.iterdir()) == []  # no folder, no temporary left behind


def test_export_into_existing_folder_replaces_only_its_files(design, tmp_path):
    K_h, w = design
    dest = tmp_path / "c"
    dest.mkdir()
    (dest / "keep.txt").write_text("mine")
    (dest / "main.c").write_text("old")
    export_reset_c(dest, K_h, w)
    assert (dest / "keep.txt").read_text() == "mine"
    assert "clock_gettime" in (dest / "main.c").read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["c"]


@pytest.mark.parametrize("args,msg", [
    (([1.0, np.nan], [1.0]), "finite"), (([], [1.0]), "non-empty"),
    (([1.0], [1.0], "not-an-id"), "C identifier"),
])
def test_bad_gains_are_export_errors(args, msg, tmp_path):
    K_h, w, *name = args
    with pytest.raises(ExportError, match=msg):
        export_reset_c(tmp_path / "c", K_h, w, **({"name": name[0]} if name else {}))
    assert list(tmp_path.iterdir()) == []


def test_export_refuses_a_file_and_a_missing_parent(design, tmp_path):
    K_h, w = design
    (tmp_path / "f").write_text("x")
    with pytest.raises(ExportError, match="not a folder"):
        export_reset_c(tmp_path / "f", K_h, w)
    with pytest.raises(ExportError, match="parent folder"):
        export_reset_c(tmp_path / "no" / "c", K_h, w)
