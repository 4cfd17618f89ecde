"""Golden outputs of the command line, captured before the issue-14 refactor.

Each case runs ``hybrid-opt ARGV`` in-process (``main``) and compares exit status, stdout
and stderr with ``tests/golden/<name>.json``: JSON documents key by key with floats to
1e-9 relative (timings stripped), text line by line with the numbers in it to 1e-9
relative and everything else exact.  Regenerate with ``HYBRID_OPT_GOLDEN_UPDATE=1``
(only for a deliberate change of behaviour).
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import pytest

from hybrid_opt.cli import main

GOLDEN = Path(__file__).parent / "golden"
UPDATE = os.environ.get("HYBRID_OPT_GOLDEN_UPDATE") == "1"
RTOL = 1e-9
ATOL = 1e-12
#: keys whose values are wall-clock times (never compared)
TIMING_KEYS = {"seconds", "elapsed", "wall_time", "solve_time", "time_s", "t_wall"}

PT = ["--preset", "2.33"]
PD = ["--preset", "3.26"]
CASES = {
    # models, derive, check
    "models_json": ["models", "--json"],
    "models_text": ["models"],
    "derive_rigid_json": ["derive", "rigid-1dof", *PT, "--format", "json"],
    "derive_rigid_text": ["derive", "rigid-1dof", *PT],
    "derive_flexible_pd_json": ["derive", "flexible-1dof-pd", "--preset", "5.58",
                                "--format", "json"],
    "derive_pd_symbolic_json": ["derive", "rigid-1dof-pd", "--symbolic", "--format", "json"],
    "derive_ndof_json": ["derive", "rigid-ndof-linear", "--dof", "2", "--set",
                         "M=[[2,0.3],[0.3,1]]", "--format", "json"],
    "check_rigid_json": ["check", "rigid-1dof", "--json"],
    "check_rigid_text": ["check", "rigid-1dof"],
    # stability, boundary
    "stability_grid_json": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.2",
                            "--ke", "1:1e7:5:log", *PT, "--json"],
    "stability_grid_text": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.2,0.6",
                            "--ke", "1:1e7:5:log", *PT],
    "stability_point_json": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5",
                             "--ke", "100", *PT, "--json"],
    "stability_lwr_json": ["stability", "lwr-joint", "--delta", "0.025", "--n", "0.2,0.8",
                           "--preset", "6.5", "--json"],
    "boundary_json": ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.2", *PT,
                      "--json"],
    "boundary_text": ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.2,0.5", *PT],
    "stability_files": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.2:0.8:3",
                        "--ke", "1:1e5:4:log", *PT, "--json", "{tmp}/s.json", "--csv",
                        "{tmp}/s.csv", "--plot", "{tmp}/s.png"],
    "boundary_plot": ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.2,0.4", *PT,
                      "--ke-range", "1:1e6", "--plot", "{tmp}/b.png"],
    # simulate
    "simulate_hybrid_json": ["simulate", "rigid-1dof", "--controller", "hybrid", "--n", "0.5",
                             "--delta", "0.05", "--ke", "100", "--duration", "0.3",
                             "--preset", "2.34", "--json"],
    "simulate_all_text": ["simulate", "rigid-1dof", "--controller", "all", "--n", "0.5",
                          "--delta", "0.05", "--ke", "100", "--duration", "0.5",
                          "--preset", "2.34"],
    "simulate_ndof_json": ["simulate", "rigid-ndof-nonlinear", "--dof", "2", "--controller",
                           "hybrid", "--n", "0.5", "--delta", "0.05", "--ke", "100",
                           "--x0", "1,0.5", "--duration", "0.1", "--json"],
    "simulate_files": ["simulate", "rigid-1dof", "--controller", "all", "--n", "0.5",
                       "--delta", "0.05", "--ke", "100", "--duration", "0.2", "--preset",
                       "2.34", "--csv", "{tmp}/r.csv", "--plot", "{tmp}/r.png", "--json",
                       "{tmp}/r.json"],
    # design
    "design_mp_json": ["design", "rigid-1dof-pd", "--method", "moore-penrose", "--delta",
                       "0.05", "--n", "1", "--ke", "100", *PD, "--json"],
    "design_mp_grid_text": ["design", "rigid-1dof-pd", "--method", "moore-penrose",
                            "--n", "0.5,1", "--ke", "100,1000", *PD],
    "design_em_json": ["design", "rigid-1dof-pd", "--method", "eigen-match", "--n", "0.5",
                       "--ke", "100,1000", *PD, "--json"],
    "design_bounded_json": ["design", "rigid-1dof-pd", "--method", "bounded", "--u-max", "5",
                            "--n", "0.5", "--ke", "100", *PD, "--json"],
    "design_gamma_json": ["design", "flexible-1dof-pd", "--method", "gamma", "--n",
                          "0.3,0.7", "--ke", "0,100", "--workers", "1", "--json"],
    "design_gamma_text": ["design", "flexible-1dof-pd", "--method", "gamma", "--n",
                          "0.5", "--ke", "100", "--workers", "1"],
    "design_lyapunov_point_json": ["design", "rigid-1dof", "--method", "lyapunov", "--delta",
                                   "0.05", "--n", "0.5", "--ke", "100", *PT, "--json"],
    "design_lyapunov_point_text": ["design", "rigid-1dof", "--method", "lyapunov", "--delta",
                                   "0.05", "--n", "0.5", "--ke", "100", *PT],
    "design_lyapunov_range_json": ["design", "rigid-1dof-pd", *PD, "--method", "lyapunov",
                                   "--n", "0.5", "--ke-range", "0:500:5", "--gain",
                                   "moore-penrose", "--json"],
    "design_lyapunov_map_json": ["design", "rigid-1dof-pd", *PD, "--method", "lyapunov",
                                 "--n", "0.5", "--ke-range", "10:1e4", "--workers", "1",
                                 "--plot", "{tmp}/cert.png", "--json"],
    "design_lyapunov_map_text": ["design", "rigid-1dof-pd", *PD, "--method", "lyapunov",
                                 "--n", "0.3,0.6", "--ke-range", "10:1e4", "--workers", "1",
                                 "--plot", "{tmp}/cert.png"],
    "design_mp_plot_json": ["design", "rigid-1dof-pd", "--method", "moore-penrose",
                            "--n", "0.5", "--ke", "10,100,1000", *PD, "--plot",
                            "{tmp}/g.png", "--json", "{tmp}/g.json"],
    "design_montecarlo_json": ["design", "rigid-1dof", "--method", "montecarlo", "--delta",
                               "0.05", "--n", "0.2,0.5", "--ke", "100,1e4", *PT, "--samples",
                               "10", "--seed", "1", "--workers", "1", "--json"],
    "design_montecarlo_text": ["design", "rigid-1dof", "--method", "montecarlo", "--n", "0.5",
                               "--ke", "100", *PT, "--samples", "5", "--workers", "1"],
    "design_kpa_json": ["design", "lwr-joint", "--method", "kpa", "--json", "--plot",
                        "{tmp}/k.png", "--export-c", "{tmp}/c"],
    "design_kpa_text": ["design", "lwr-joint", "--method", "kpa", "--kpa-range=-0.005:0.005",
                        "--export-c", "{tmp}/c"],
    "design_robust_minimax_json": ["design", "rigid-1dof-pd", *PD, "--method", "robust",
                                   "--objective", "minimax", "--n", "0.5", "--ke-range",
                                   "0:1000", "--workers", "1", "--json"],
    "design_robust_minimax_text": ["design", "rigid-1dof-pd", *PD, "--method", "robust",
                                   "--objective", "minimax", "--n", "0.5", "--ke-range",
                                   "0:1000", "--workers", "1"],
    "reproduce_fast": ["reproduce", "--fast", "--figure", "2.4", "--sections", "all", "--out",
                       "{tmp}/rep"],
    # errors: one line on stderr, exit 2 (messages byte-identical through the refactor)
    "err_no_command": [],
    "err_design_method": ["design", "rigid-1dof", "--method", "nope"],
    "err_design_export_c": ["design", "rigid-1dof", "--method", "moore-penrose",
                            "--export-c", "x"],
    "err_design_objective": ["design", "rigid-1dof", "--method", "gamma", "--objective",
                             "range"],
    "err_design_kpa_range": ["design", "rigid-1dof", "--method", "gamma", "--kpa-range",
                             "0:1"],
    "err_design_samples": ["design", "rigid-1dof", "--method", "bounded", "--samples", "3"],
    "err_design_scheduler": ["design", "rigid-1dof", "--method", "moore-penrose",
                             "--workers", "2"],
    "err_design_u_max": ["design", "rigid-1dof", "--method", "moore-penrose", "--u-max",
                         "3"],
    "err_design_bounded": ["design", "rigid-1dof", "--method", "bounded"],
    "err_design_bounded_gain": ["design", "rigid-1dof", "--method", "bounded", "--u-max",
                                "3", "--gain", "none"],
    "err_design_delta": ["design", "rigid-1dof", "--method", "moore-penrose", "--delta",
                         "-1"],
    "err_design_grid": ["design", "rigid-1dof", "--method", "moore-penrose", "--n",
                        "0:1:1000", "--ke", "1:10:1000"],
    "err_design_gamma_weight": ["design", "rigid-1dof-pd", "--method", "moore-penrose",
                                "--gamma", "0.5"],
    "err_design_em_combined": ["design", "flexible-1dof-pd", "--method", "eigen-match",
                               "--desired", "combined"],
    "err_design_gamma_desired": ["design", "flexible-1dof-pd", "--method", "gamma",
                                 "--desired", "passive"],
    "err_design_json_folder": ["design", "rigid-1dof", "--method", "moore-penrose",
                               "--json", "/nonexistent/x.json"],
    "err_lyapunov_desired": ["design", "rigid-1dof", "--method", "lyapunov", "--desired",
                             "rigid"],
    "err_lyapunov_both": ["design", "rigid-1dof", "--method", "lyapunov", "--ke", "1",
                          "--ke-range", "0:5"],
    "err_lyapunov_range": ["design", "rigid-1dof", "--method", "lyapunov", "--ke-range",
                           "0:5:1"],
    "err_lyapunov_n": ["design", "rigid-1dof", "--method", "lyapunov", "--n", "0.1,0.2"],
    "err_lyapunov_plot": ["design", "rigid-1dof", "--method", "lyapunov", "--plot", "x.png",
                          "--ke", "100"],
    "err_lyapunov_plot_lo": ["design", "rigid-1dof", "--method", "lyapunov", "--plot",
                             "x.png", "--ke-range", "0:100"],
    "err_montecarlo_gain": ["design", "rigid-1dof", "--method", "montecarlo", "--gain",
                            "none"],
    "err_montecarlo_delta": ["design", "rigid-1dof", "--method", "montecarlo", "--delta",
                             "0"],
    "err_kpa_model": ["design", "rigid-1dof", "--method", "kpa"],
    "err_kpa_option": ["design", "lwr-joint", "--method", "kpa", "--workers", "2"],
    "err_kpa_delta": ["design", "lwr-joint", "--method", "kpa", "--delta", "-1"],
    "err_kpa_ke": ["design", "lwr-joint", "--method", "kpa", "--ke", "-5"],
    "err_kpa_range": ["design", "lwr-joint", "--method", "kpa", "--kpa-range", "x"],
    "err_kpa_dt": ["design", "lwr-joint", "--method", "kpa", "--dt", "0"],
    "err_kpa_set": ["design", "lwr-joint", "--method", "kpa", "--set", "q_0=1"],
    "err_kpa_export": ["design", "lwr-joint", "--method", "kpa", "--export-c",
                       "/nonexistent/c"],
    "err_robust_ke": ["design", "rigid-1dof", "--method", "robust", "--ke", "100"],
    "err_robust_objective": ["design", "rigid-1dof", "--method", "robust", "--objective",
                             "x"],
    "err_robust_range": ["design", "rigid-1dof", "--method", "robust", "--ke-range", "5:10"],
    "err_robust_pair": ["design", "rigid-1dof", "--method", "robust", "--n-bounds", "x"],
    "err_robust_delta_bounds": ["design", "rigid-1dof", "--method", "robust",
                                "--delta-bounds", "0:0.1"],
    "err_robust_n": ["design", "rigid-1dof", "--method", "robust", "--n", "0:1:65"],
    "err_robust_folder": ["design", "rigid-1dof", "--method", "robust", "--json",
                          "/nonexistent/x.json"],
    "err_stability_delta": ["stability", "rigid-1dof", "--delta", "0", "--n", "0.5",
                            "--ke", "1"],
    "err_stability_spec": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0:1:x",
                           "--ke", "1"],
    "err_stability_plot_ke": ["stability", "lwr-joint", "--delta", "0.05", "--n", "0.5",
                              "--plot", "x.png"],
    "err_stability_needs_ke": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5"],
    "err_stability_folder": ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5",
                             "--ke", "1", "--csv", "/nonexistent/x.csv"],
    "err_boundary_range": ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0.5",
                           "--ke-range", "5:1"],
    "err_boundary_n": ["boundary", "rigid-1dof", "--delta", "0.05", "--n", "0:1:10001"],
    "err_simulate_dof": ["simulate", "rigid-1dof", "--dof", "2"],
    "err_simulate_friction": ["simulate", "rigid-1dof", "--friction", "1"],
    "err_simulate_folder": ["simulate", "rigid-1dof", "--csv", "/nonexistent/x.csv"],
    "err_derive_symbolic": ["derive", "rigid-1dof", "--symbolic", "--preset", "2.33"],
    "err_set": ["derive", "rigid-1dof", "--set", "m"],
    "err_reproduce_figure": ["reproduce", "--figure", "9.9", "--out", "/nonexistent/r"],
    "err_argparse": ["stability", "rigid-1dof"],
}


#: cases of more than ~10 s (a whole simulated K_pa search, the robust NLP twice)
SLOW = {"design_kpa_json", "design_kpa_text", "design_robust_minimax_text", "reproduce_fast",
        "design_lyapunov_map_text", "design_lyapunov_map_json"}
#: files of these kinds are compared (as JSON or text); others only have to exist
TEXT_FILES = {".json", ".csv", ".c", ".h", ".md"}


def _strip(doc):
    if isinstance(doc, dict):
        return {k: _strip(v) for k, v in doc.items() if k not in TIMING_KEYS}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def _parse(text: str):
    try:
        return {"json": _strip(json.loads(text))}
    except ValueError:
        return {"text": text}


def _close(a: float, b: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL)


#: values that depend on the solver build, not on the project's code: IPOPT's iteration
#: count (the same optimum is reached in 43 or 48 iterations with another MUMPS/BLAS) is
#: checked to be a count, not compared; the coarse K_pa scan runs far into unstable gains
#: (objectives up to 300, nearly divergent runs), whose values move by up to 6 % with the
#: CasADi/numpy versions: compared at 10 % (the optimum and every other number at RTOL)
ITERATIONS = re.compile(r"(\.iterations$)|(\(\d+ iterations\))")
LOOSE = {re.compile(r"design_kpa_json\.scan\.objective\[\d+\]$"): 0.1}


def _compare(got, want, where: str) -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict), where
        assert list(got) == list(want), f"{where}: keys {list(got)} != {list(want)}"
        for k in want:
            _compare(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{where}: length"
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _compare(g, w, f"{where}[{i}]")
    elif isinstance(want, float | int) and not isinstance(want, bool):
        assert isinstance(got, float | int) and not isinstance(got, bool), where
        if ITERATIONS.search(where):
            assert isinstance(got, int) and got >= 0, where
            return
        rtol = next((r for pat, r in LOOSE.items() if pat.match(where)), RTOL)
        assert math.isclose(float(got), float(want), rel_tol=rtol, abs_tol=ATOL) \
            or _close(float(got), float(want)), f"{where}: {got!r} != {want!r}"
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _compare_text(got: str, want: str, where: str) -> None:
    gl, wl = got.splitlines(), want.splitlines()
    assert len(gl) == len(wl), f"{where}: {len(gl)} lines, want {len(wl)}"
    for i, (g, w) in enumerate(zip(gl, wl, strict=True)):
        g, w = (ITERATIONS.sub("(N iterations)", line) for line in (g, w))
        if g == w:
            continue
        assert _NUM.split(g) == _NUM.split(w), f"{where} line {i + 1}:\n{g}\n{w}"
        for a, b in zip(_NUM.findall(g), _NUM.findall(w), strict=True):
            assert _close(float(a), float(b)), f"{where} line {i + 1}:\n{g}\n{w}"


_TIMING_LINE = re.compile(r"(\d+(?:\.\d+)?) ?s\b")


def _untime(text: str) -> str:
    """Seconds in a report or message (``12 s``, ``0.5 s``) replaced by ``T s``."""
    return _TIMING_LINE.sub("T s", text)


def _run(capsys, argv: list[str], tmp: Path) -> dict:
    real = [a.replace("{tmp}", str(tmp)) for a in argv]
    code = main(real)
    out, err = capsys.readouterr()
    out, err = out.replace(str(tmp), "{tmp}"), err.replace(str(tmp), "{tmp}")
    files = {}
    for f in sorted(p for p in tmp.rglob("*") if p.is_file()):
        rel = f.relative_to(tmp).as_posix()
        if f.suffix in TEXT_FILES:
            text = f.read_text().replace(str(tmp), "{tmp}")
            files[rel] = _parse(_untime(text) if f.suffix == ".md" else text)
        else:
            files[rel] = {"exists": f.stat().st_size > 0}
    if argv and argv[0] == "reproduce":
        out = _untime(out)
    return {"argv": argv, "code": code, "stdout": _parse(out), "stderr": err, "files": files}


def _compare_doc(got: dict, want: dict, where: str) -> None:
    if "json" in want:
        assert "json" in got, f"{where}: not JSON: {got}"
        _compare(got["json"], want["json"], where)
    elif "text" in want:
        assert "text" in got, where
        _compare_text(got["text"], want["text"], where)
    else:
        assert got == want, where


def _case(name: str):
    marks = [pytest.mark.slow] if name in SLOW else []
    return pytest.param(name, marks=marks, id=name)


@pytest.mark.parametrize("name", [_case(k) for k in CASES])
def test_golden(name, capsys, monkeypatch, tmp_path):
    """One case, run as a user runs it: compiled kernels (built once per checkout in the
    session's test cache, conftest, and shared with every other test that needs them; with
    no compiler the CasADi VM, same numbers to far below RTOL)."""
    monkeypatch.chdir(tmp_path)  # relative outputs (never written on error) land here
    if name == "reproduce_fast":  # the Panda study needs example-robot-data, an optional
        # extra that CI does not install: the golden report has it skipped everywhere (its
        # content is tested by tests/test_arms_digital_report.py where the robot is there)
        from hybrid_opt.models.robots import RobotInputError
        from hybrid_opt.report import arms_digital

        def no_robot():
            raise RobotInputError("example-robot-data: not used by the golden report")

        monkeypatch.setattr(arms_digital, "panda_parameters", no_robot)
    got = _run(capsys, CASES[name], tmp_path)
    path = GOLDEN / f"{name}.json"
    if UPDATE:
        GOLDEN.mkdir(exist_ok=True)
        path.write_text(json.dumps(got, indent=1, allow_nan=True) + "\n")
        return
    want = json.loads(path.read_text())
    assert got["code"] == want["code"], got["stderr"]
    assert got["stderr"] == want["stderr"]
    _compare_doc(got["stdout"], want["stdout"], name)
    assert list(got["files"]) == list(want["files"]), name
    for rel, doc in want["files"].items():
        _compare_doc(got["files"][rel], doc, f"{name}:{rel}")
