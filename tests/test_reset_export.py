"""``--export-c`` for every design with a reset (design/reset_export.py): the generated C
against the Python reset on several states and forces, and the least-squares optimality of
the measured-force reset u_h + u_p (3.93), (5.151)-(5.154) checked on the one-period map."""

import json
import subprocess

import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, moore_penrose_gain
from hybrid_opt.design.measured_reset import (
    constant_kpa,
    desired_response,
    online_reset,
    period_response,
    reset_kernels,
)
from hybrid_opt.export.design_reset import (
    export_design_c,
    export_points_c,
    measured_reset_gain,
    reset_of,
)
from hybrid_opt.export.reset_c import ExportError
from hybrid_opt.runtime.codegen import find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

#: reads "x[NX] f[NF]" lines on stdin, prints "u u_h u_p" per line (the baked variant)
DRIVER = r"""#include <stdio.h>
#include "hybrid_reset.h"
#include "hybrid_reset_params.h"
int main(void) {
  casadi_real x[NX], f[NF], u[3];
  const casadi_real* arg[hybrid_reset_baked_SZ_ARG > 2 ? hybrid_reset_baked_SZ_ARG : 2];
  casadi_real* res[3] = {&u[0], &u[1], &u[2]};
  casadi_int iw[1 + hybrid_reset_baked_SZ_IW];
  casadi_real w[1 + hybrid_reset_baked_SZ_W];
  for (;;) {
    for (int i = 0; i < NX; ++i) if (scanf("%lf", &x[i]) != 1) return 0;
    for (int i = 0; i < NF; ++i) if (scanf("%lf", &f[i]) != 1) return 1;
    arg[0] = x; arg[1] = f;
    if (hybrid_reset_baked(arg, res, iw, w, 0)) return 2;
    printf("%.17g %.17g %.17g\n", u[0], u[1], u[2]);
  }
}
"""

MEASURED = dict(delta=0.025, n=0.5, preset="5.58")


@pytest.fixture(scope="module")
def measured():
    return measured_reset_gain("flexible-1dof-measured", k_e=1000.0, **MEASURED)


def run_c(folder, xs, fs):
    cc = find_compiler()
    (folder / "driver.c").write_text(DRIVER)
    exe = folder / "driver"
    subprocess.run([cc, "-O2", "-o", str(exe), "driver.c", "hybrid_reset.c", "-lm"],
                   cwd=folder, check=True, capture_output=True)
    lines = "\n".join(" ".join(f"{v:.17g}" for v in (*x, *f)) for x, f in zip(xs, fs, strict=True))
    out = subprocess.run([str(exe)], input=lines + "\n", capture_output=True, text=True,
                         check=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])


def states(nx, nf, count=4):
    rng = np.random.default_rng(7)
    return rng.normal(0, 0.02, (count, nx)), rng.normal(-5, 2, (count, nf))


def test_measured_weights_sum_to_the_constant_force_gain(measured):
    kern = reset_kernels("flexible-1dof-measured", **MEASURED)
    # the weights and K_pa (6.19)-(6.20) are computed by different integrals
    assert measured.weights.sum() == pytest.approx(constant_kpa(kern), rel=1e-9)
    assert measured.weights.size == round(0.5 * 0.025 / 0.0005) + 1


def test_measured_reset_is_the_least_squares_input(measured):
    """For a constant force the causal reset is exact: u = K_h x + w.F minimises
    |X_des - X_i|(t_k + delta) over u on the one-period map (independent path)."""
    kern = reset_kernels("flexible-1dof-measured", **MEASURED)
    xs, fs = states(4, 1, 3)
    for x, (F,) in zip(xs, fs, strict=True):
        X0 = period_response(kern, x, 0.0, [F])
        G = period_response(kern, x, 1.0, [F]) - X0
        (_, W, Xd), = desired_response(kern, x, [F])
        u_star = float((np.linalg.pinv((W @ G).reshape(-1, 1)) @ (Xd - W @ X0))[0])
        uh, up = online_reset(measured.K_h, measured.weights, x,
                              np.full(measured.weights.size, F))
        assert uh + up == pytest.approx(u_star, rel=1e-8)
        # perturbed reset (K_h scaled) is not optimal: the check can fail
        assert 1.01 * uh + up != pytest.approx(u_star, rel=1e-6)


@needs_cc
def test_measured_c_equals_python_on_several_states(measured, tmp_path):
    export_design_c(measured, tmp_path / "c", method="moore-penrose")
    xs, fs = states(4, measured.weights.size)
    got = run_c(tmp_path / "c", xs, fs)
    for row, x, f in zip(got, xs, fs, strict=True):
        uh, up = online_reset(measured.K_h, measured.weights, x, f)
        np.testing.assert_allclose(row, [uh + up, uh, up], rtol=1e-12, atol=1e-15)
    meta = json.loads((tmp_path / "c" / "hybrid_reset.json").read_text())
    assert meta["model"] == "flexible-1dof-measured" and meta["nf"] == 26


@needs_cc
def test_pd_gain_c_equals_k_x(tmp_path):
    r = moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=0.5, k_e=1000.0, preset="5.58")
    export_design_c(r, tmp_path / "c")
    xs, _ = states(4, 1)
    got = run_c(tmp_path / "c", xs, np.ones((4, 1)))  # force weight 0: F is ignored
    np.testing.assert_allclose(got[:, 0], xs @ r.K_h.ravel(), rtol=1e-12)
    np.testing.assert_allclose(got[:, 2], 0.0)


def test_grid_is_one_subfolder_per_point(tmp_path):
    rs = [moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=n, k_e=k, preset="5.58")
          for n in (0.4, 0.6) for k in (100.0, 1000.0)]
    export_points_c(rs, tmp_path / "g", method="moore-penrose")
    names = sorted(p.name for p in (tmp_path / "g").iterdir())
    assert names == ["n=0.4_ke=100", "n=0.4_ke=1000", "n=0.6_ke=100", "n=0.6_ke=1000"]
    meta = json.loads((tmp_path / "g" / "n=0.6_ke=100" / "hybrid_reset.json").read_text())
    assert meta["K_h"] == pytest.approx(rs[2].K_h.ravel().tolist())


def test_result_without_reset_is_one_line_error():
    class RobustRange:  # a robust design of a model without reset input has K_h None
        K_h = None
    with pytest.raises(ExportError, match="no reset gain"):
        reset_of(RobustRange())
    with pytest.raises(ExportError, match="no online reset"):
        reset_of(object())


@pytest.mark.parametrize("argv", [
    ["design", "flexible-1dof-measured", "--method", "moore-penrose", "--preset", "5.58",
     "--delta", "0.025", "--n", "0.5", "--ke", "1000"],
    ["design", "flexible-1dof-pd", "--method", "eigen-match", "--preset", "5.58",
     "--delta", "0.025", "--n", "0.5", "--ke", "100,1000"],
])
def test_cli_export_c(tmp_path, capsys, argv):
    out = tmp_path / "c"
    assert main([*argv, "--export-c", str(out), "--json", str(tmp_path / "r.json")]) == 0
    files = {p.relative_to(out).as_posix() for p in out.rglob("hybrid_reset.c")}
    assert files == ({"hybrid_reset.c"} if "measured" in argv[1] else
                     {"n=0.5_ke=100/hybrid_reset.c", "n=0.5_ke=1000/hybrid_reset.c"})
    capsys.readouterr()
    assert main([*argv, "--export-c", str(tmp_path / "t")]) == 0  # the text says what it wrote
    last = capsys.readouterr().out.splitlines()[-1]
    count = len([p for p in (tmp_path / "t").rglob("*") if p.is_file()])
    assert last == f"C files: {count} in {tmp_path / 't'}" and count >= 6


def test_cli_refusals(tmp_path, capsys):
    assert main(["design", "flexible-1dof-pd", "--method", "lyapunov", "--export-c",
                 str(tmp_path / "c")]) == 2
    assert "--export-c is for --method" in capsys.readouterr().err
    assert main(["design", "flexible-1dof-pd", "--method", "moore-penrose", "--dt",
                 "0.001"]) == 2
    assert "--dt is for" in capsys.readouterr().err
    assert main(["design", "flexible-1dof-measured", "--method", "eigen-match"]) == 2
    assert "take --method moore-penrose" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
    with pytest.raises(DesignError):
        measured_reset_gain("flexible-1dof-measured", delta=0.025, n=0.5, dt=0.0007)


@pytest.mark.parametrize("command", [["stability", "--delta", "0.05", "--n", "0.5"],
                                     ["boundary", "--delta", "0.05", "--n", "0.5"],
                                     ["design", "--method", "moore-penrose"]])
def test_dof_with_an_unknown_model_names_the_model(command, capsys):
    assert main([command[0], "rigid-ndof", *command[1:], "--dof", "3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown model 'rigid-ndof'" in err
    assert "rigid-ndof-linear" in err  # the valid ids are listed
