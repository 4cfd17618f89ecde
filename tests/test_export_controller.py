"""The whole digital controller as C (hybrid_opt.export.controller, .sil, ``hybrid-opt export``).

Independent paths: the SIL run is compared with the Python run of the simulator (its own
compiled step, not the emitted C); the integration example's plant is the closed-form
harmonic oscillator in C, its decay compared with ``rho(Phi)`` from
:func:`hybrid_opt.digital.lifted.lifted_map`; the reference filter of ``hc_skip`` with
``expm`` of the reference ODE's matrices (scipy).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.cli import main
from hybrid_opt.digital.lifted import lifted_map
from hybrid_opt.digital.steps import reference_linearisation
from hybrid_opt.export.controller import controller_export, write_library
from hybrid_opt.export.reset_c import ExportError
from hybrid_opt.export.sil import load_library, simulate_c
from hybrid_opt.runtime.codegen import find_compiler
from hybrid_opt.simulate import simulate

CC = find_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")
STRICT = ("-Wall", "-Wextra", "-Werror", "-std=c99", "-pedantic")
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "c_integration" / "mass_spring.c"

#: model -> (simulate / export options) of a stable loop with a sensor delay (rho(Phi) < 1)
SIL_CASES = {
    "rigid-1dof": dict(delay=5e-4),
    "rigid-1dof-pd": dict(delay=5e-4, k_h=(1e-3, 0.5), k_pa=1e-3),
    "rigid-1dof-measured": dict(delay=5e-4, k_h=(0.0, 0.0), k_pa=1e-3),
    "flexible-1dof-pd": dict(delay=1e-3, preset="6.5", k_h=(0.0,) * 4, k_pa=5e-4),
    "flexible-1dof-measured": dict(delay=5e-4, preset="6.5"),
    "lwr-joint": dict(delay=1e-3, k_e=0.0, x_init=0.1, k_h=(0.0, 0.1, 0.0, 0.0)),
    "rigid-ndof-linear": dict(delay=5e-4, dof=2),
}


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))


def _compile(folder: Path, *extra: str) -> None:
    proc = subprocess.run([CC, *STRICT, "-O2", "-c", "hybrid_controller.c", "-o", "hc.o",
                           *extra], cwd=folder, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr


# ------------------------------------------------------------------------------------
# the library compiles cleanly, and says what it is
# ------------------------------------------------------------------------------------


@needs_cc
@pytest.mark.parametrize("model, kw", [
    ("rigid-1dof", {}), ("rigid-1dof-pd", {"design": "moore-penrose"}),
    ("rigid-1dof-measured", {"k_h": (0.1, 0.2), "k_pa": 0.01}), ("flexible-1dof", {}),
    ("flexible-1dof-pd", {"preset": "6.5"}), ("flexible-1dof-measured", {"preset": "6.5"}),
    ("lwr-joint", {"k_e": 0.0, "saturation": 50.0}), ("rigid-ndof-linear", {"dof": 3}),
])
def test_strict_c99(tmp_path, model, kw):
    ce = controller_export(model, sample_time=1e-3, delta=0.05, n=0.5, **kw)
    write_library(ce, tmp_path / "hc")
    _compile(tmp_path / "hc")
    header = (tmp_path / "hc" / "hybrid_controller.h").read_text()
    assert f'#define HC_MODEL "{model}"' in header
    assert "#define HC_PERIOD_SAMPLES 50" in header
    assert "hc_step(hc_state_t* state, const hc_measurement_t* measurement" in header


def test_header_records_the_design(tmp_path):
    ce = controller_export("rigid-1dof-pd", sample_time=5e-4, delta=0.05, n=0.3,
                           delay=5e-4, design="moore-penrose", k_e=200.0)
    files = write_library(ce, tmp_path / "hc")
    header = files[0].read_text()
    meta = json.loads(files[2].read_text())
    ref = lifted_map("rigid-1dof-pd", delta=0.05, n=0.3, k_e=200.0, sample_time=5e-4,
                     delay=5e-4, k_h=meta["k_h"])
    rho = float(re.search(r"#define HC_RHO_PHI (\S+)", header).group(1))
    assert rho == pytest.approx(ref.spectral_radius, rel=1e-12)
    assert "#define HC_IMPEDANCE_SAMPLES 70" in header  # n = 0.3 of 100 samples
    assert "#define HC_DELAY_SAMPLES 1" in header
    assert "#define HC_K_E 200.0" in header
    assert '#define HC_VERSION "' in header and "moore-penrose" in header
    assert meta["k_h"] and len(meta["k_h"]) == 2
    kh = [float(v) for v in re.search(r"#define HC_K_H \{(.*)\}", header).group(1).split(",")]
    assert kh == meta["k_h"]


# ------------------------------------------------------------------------------------
# software in the loop: the C controller equals the Python one
# ------------------------------------------------------------------------------------


@needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("model", sorted(SIL_CASES))
def test_sil_equals_python(model):
    kw = dict(n=0.5, delta=0.05, duration=10.0, dt=5e-4, sample_time=5e-4, noise=0.5,
              seed=7, metrics=False) | SIL_CASES[model]
    a = simulate(model, **kw)
    b = simulate_c(model, **kw)
    assert a.t.size == b.t.size == 20001 and a.diverged_at is None
    for name, x in a.states.items():
        assert _rel(x, b.states[name]) <= 1e-12, name
    assert _rel(a.control, b.control) <= 1e-12
    assert np.array_equal(a.mode, b.mode)
    # the noise and the delay matter: a run without them differs
    c = simulate(model, **(kw | {"noise": 0.0}))
    assert _rel(a.control, c.control) > 1e-6


@needs_cc
def test_sil_flexible_1dof_short():
    """flexible-1dof has no stable point at these sample times: 0.2 s of it."""
    kw = dict(n=0.5, delta=0.01, duration=0.2, dt=1e-4, sample_time=1e-4, delay=1e-4,
              noise=0.1, preset="5.58", metrics=False)
    a, b = simulate("flexible-1dof", **kw), simulate_c("flexible-1dof", **kw)
    for name, x in a.states.items():
        assert _rel(x, b.states[name]) <= 1e-12, name


@needs_cc
def test_cli_controller_impl(capsys):
    args = ["simulate", "rigid-1dof-pd", "--sample-time", "5e-4", "--dt", "5e-4", "--delay",
            "5e-4", "--k-h", "0,0", "--duration", "0.5", "--noise", "0.2", "--json"]
    assert main(args) == 0
    py = json.loads(capsys.readouterr().out)
    assert main(args + ["--controller-impl", "c"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert _rel(np.array(py["states"]["x"]), np.array(c["states"]["x"])) <= 1e-12
    assert main(args[:-1] + ["--controller-impl", "c", "--dt", "1e-4"]) == 2
    assert "--dt equal to --sample-time" in capsys.readouterr().err


# ------------------------------------------------------------------------------------
# the contract: saturation, sensor offset, missed samples, bad measurements
# ------------------------------------------------------------------------------------


@needs_cc
def test_params_skip_and_bad_measurement():
    ts = 1e-3
    ce = controller_export("rigid-1dof-pd", sample_time=ts, delta=0.01, n=0.5,
                           k_h=(0.0, 0.0))
    lib = load_library(ce)
    assert lib.default_params()[0] == math.inf
    y = np.array([0.2, 0.1, -5.0])
    ref = load_library(ce, force_offset=1.5)  # the offset is subtracted from the force
    st_a, u_a, *_ = lib.step(y - [0, 0, 1.5])
    st_b, u_b, *_ = ref.step(y)
    assert st_a == st_b == 0 and u_a[0] == u_b[0]
    sat = load_library(ce, saturation=abs(u_a[0]) / 2)
    assert sat.step(y)[1][0] == pytest.approx(math.copysign(abs(u_a[0]) / 2, u_a[0]))
    with pytest.raises(ExportError):
        load_library(ce, saturation=0.0)
    # a non-finite measurement: refused, the held command stays, the clock does not move
    phase = lib.out.phase
    st, u, *_ = lib.step([math.nan, 0.0, 0.0])
    assert st == -2 and u[0] == u_a[0] and lib.state.phase == phase + 1
    # missed samples: the clock and the reference filter advance under the held force
    lib.reset()
    for _ in range(5):  # impedance samples 0..4, then the reset sample 5
        assert lib.step(y)[3] == 0
    st, u, w, adm, rst = lib.step(y)
    assert (adm, rst) == (1, 1)
    lib.skip(2)  # samples 6, 7 missed
    p = np.array(list(ce.meta["params"].values()))  # the parameter vector, in order
    a, b, c0 = (np.array(m, dtype=float) for m in reference_linearisation("rigid-1dof-pd")(p))
    aug = np.zeros((3, 3))
    aug[:2, :2], aug[:2, 2] = a, (b * y[2] + c0).ravel()
    w_expected = (scipy.linalg.expm(aug * 2 * ts) @ np.append(w, 1.0))[:2]
    assert np.allclose(lib.state.reference[:], w_expected, rtol=1e-12, atol=1e-15)
    assert lib.state.phase == 8
    lib.skip(2)  # samples 8, 9: end of the period
    assert lib.step(y)[3:] == (0, 0) and lib.state.phase == 1
    lib.skip(4)  # samples 1..4 of the impedance, then the reset sample 5 is missed too
    lib.skip(1)
    assert lib.state.pending_reset == 1
    assert lib.step(y)[3:] == (1, 1)  # reset at the next sample of the admittance phase


# ------------------------------------------------------------------------------------
# the integration example: C program, C plant, decay at rho(Phi)
# ------------------------------------------------------------------------------------


@needs_cc
def test_example_decays_at_rho(tmp_path):
    out = tmp_path / "hc"
    assert main(["export", "rigid-1dof-pd", "--design", "moore-penrose", "--sample-time",
                 "0.001", "--n", "0.5", "--delta", "0.05", "--ke", "100", "--out",
                 str(out)]) == 0
    exe = tmp_path / "mass_spring"
    proc = subprocess.run([CC, *STRICT, "-O2", f"-I{out}", str(EXAMPLE),
                           str(out / "hybrid_controller.c"), "-lm", "-o", str(exe)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    run = subprocess.run([str(exe), "70"], capture_output=True, text=True, check=True)
    rows = np.array([[float(v) for v in ln.split()] for ln in run.stdout.splitlines()
                     if ln and not ln.startswith("#")])
    change = rows[:, 4]
    meta = json.loads((out / "hybrid_controller.json").read_text())
    rho = lifted_map("rigid-1dof-pd", delta=0.05, n=0.5, k_e=100.0, sample_time=0.001,
                     k_h=meta["k_h"]).spectral_radius
    # the envelope (largest change over 6 periods) from periods 15-20 to 55-60
    early, late = change[14:20].max(), change[54:60].max()
    assert (late / early) ** (1 / 40) == pytest.approx(rho, rel=0.03)
    assert rows[-1, 2] == pytest.approx(rows[-2, 2], abs=1e-8)  # converged


# ------------------------------------------------------------------------------------
# bad input: one line, exit 2, nothing written
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("args, needle", [
    (["rigid-1dof-pd", "--sample-time", "3e-4"], "whole multiple of sample_time"),
    (["rigid-ndof-nonlinear", "--sample-time", "1e-3"], "controller exporter writes"),
    (["rigid-1dof", "--sample-time", "1e-3", "--k-h", "1,2"], "no free reset input"),
    (["lwr-joint", "--sample-time", "1e-3", "--design", "moore-penrose"], "moore-penrose"),
    (["rigid-ndof-linear", "--sample-time", "1e-3", "--dof", "13"], "1..12"),
    (["rigid-1dof-pd", "--sample-time", "1e-3", "--saturation", "-1"], "saturation"),
])
def test_bad_input(tmp_path, capsys, args, needle):
    out = tmp_path / "hc"
    assert main(["export", *args, "--n", "0.5", "--delta", "0.05", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_out_folder_not_empty(tmp_path, capsys):
    out = tmp_path / "hc"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    base = ["export", "rigid-1dof", "--sample-time", "1e-3", "--n", "0.5", "--delta", "0.05",
            "--out", str(out)]
    assert main(base) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert main(base + ["--force"]) == 0
    assert (out / "hybrid_controller.c").is_file() and (out / "keep.txt").is_file()
