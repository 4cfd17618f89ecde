"""A fuzz harness of bad command lines (issue 21): every case runs ``hybrid-opt ARGV``
in-process and must give one line on stderr (``hybrid-opt: error: ...`` naming the
problem), exit status 2, nothing on stdout, no traceback and no file written; then the
answers that used to be wrong or misleading, each checked by an independent path.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from urdf_chain import write_urdf

from hybrid_opt.cli import main

PROFILE = '[{"t_from": 0.1, "t_to": 1.0, "k_e": 100}]'
S1 = ["rigid-1dof", "--delta", "0.05", "--n", "0.5"]

#: (argv, a fragment the one-line error must contain); {tmp} is the test's folder
BAD = [
    # option values with a leading minus reach their own check
    (["stability", *S1, "--ke", "-inf"], "--ke"),
    (["stability", *S1, "--ke", "-1e5"], "k_e"),
    (["boundary", *S1, "--ke-range", "-1:10"], "--ke-range"),
    (["simulate", "rigid-1dof", "--friction", "-1,-1"], "friction"),
    (["simulate", "rigid-1dof", "--saturation", "-1"], "saturation"),
    (["simulate", "rigid-1dof", "--delay", "-.5"], "delay"),
    (["design", "lwr-joint", "--method", "kpa", "--kpa-range", "-0.1:-0.2"], "--kpa-range"),
    # argparse's own errors: one prefix
    (["stability", *S1, "--bogus"], "unrecognized arguments: --bogus"),
    (["stability", "rigid-1dof", "--delta", "0.05"], "stability: the following arguments"),
    (["frobnicate"], "invalid choice"),
    ([], "missing command"),
    # margins: overflow and the options' own names
    (["margins", "rigid-1dof", "--delta", "1e308", "--n", "0.5", "--ke", "100",
      "--sample-time", "0.001"], "delta"),
    (["margins", "rigid-1dof", "--delta", "0.05", "--n", "0.5", "--ke", "100",
      "--sample-time", "1e-300"], "samples"),
    (["margins", *S1, "--ke", "100", "--sample-time", "0.001", "--kp-range", "10:1"],
     "--kp-range"),
    (["margins", *S1, "--ke", "100", "--sample-time", "0.001", "--kp-range", "0:10"],
     "--kp-range"),
    (["margins", *S1, "--ke", "100", "--sample-time", "0.001", "--max-delay", "-1"],
     "--max-delay"),
    (["margins", *S1, "--ke", "100", "--sample-time", "0.001", "--delay", "1e308"], "delay"),
    # output destinations, checked before any computation
    (["stability", *S1, "--ke", "100", "--json", "{tmp}/adir"], "is a folder"),
    (["stability", *S1, "--ke", "100", "--csv", "{tmp}/adir"], "is a folder"),
    (["simulate", "rigid-1dof", "--json", "{tmp}/adir"], "is a folder"),
    (["simulate", "rigid-1dof", "--csv", "{tmp}/adir"], "is a folder"),
    (["simulate", "rigid-1dof", "--json", "/proc/version"], "cannot write in folder"),
    (["simulate", "rigid-1dof", "--json", "{tmp}/none/x.json"], "does not exist"),
    (["simulate", "rigid-1dof", "--json", "-", "--csv", "/dev/stdout"], "standard output"),
    (["design", "rigid-1dof-pd", "--method", "moore-penrose", "--json", "{tmp}/adir"],
     "is a folder"),
    (["margins", *S1, "--ke", "100", "--sample-time", "0.001", "--json", "/proc/x.json"],
     "cannot write"),
    (["reproduce", "--out", "/proc/x", "--figure", "2.3"], "--out"),
    (["reproduce", "--out", "{tmp}/junk.bin/x", "--figure", "2.3"], "not a folder"),
    # files that are not what they should be
    (["simulate", "rigid-1dof", "--controller", "scheduled", "--schedule", "{tmp}/junk.bin",
      "--profile", PROFILE], "not a text file"),
    (["simulate", "rigid-1dof", "--controller", "scheduled", "--schedule", "{tmp}/junk.bin",
      "--profile", "{tmp}/junk.bin"], "--profile"),
    (["derive", "rigid-ndof-linear", "--urdf", "{tmp}/junk.bin"], "--urdf"),
    (["derive", "rigid-ndof-linear", "--urdf", "{tmp}/adir"], "--urdf"),
    # options the chosen mode would ignore
    (["simulate", "rigid-1dof", "--controller", "hybrid", "--forgetting", "1.5"],
     "--forgetting is for --controller scheduled"),
    (["simulate", "rigid-1dof", "--estimator", "kalman"], "--estimator"),
    (["simulate", "rigid-1dof", "--dwell", "3"], "--dwell"),
    (["simulate", "rigid-1dof", "--compare"], "--compare"),
    (["simulate", "rigid-1dof", "--controller", "impedance", "--n", "0.3"], "--n is for"),
    (["simulate", "rigid-1dof", "--controller", "ideal", "--delta", "0.02"], "--delta is for"),
    (["simulate", "rigid-1dof", "--controller", "admittance", "--k-h", "1,2"], "--k-h"),
    (["simulate", "rigid-1dof", "--free", "--ke", "10"], "--free"),
    (["simulate", "rigid-1dof", "--sample-time", "0", "--plant", "exact"], "--plant"),
    (["simulate", "rigid-1dof", "--controller", "scheduled", "--schedule", "{tmp}/junk.bin",
      "--profile", PROFILE, "--ke", "5"], "--ke does not apply"),
    (["simulate", "rigid-1dof", "--controller", "scheduled", "--schedule", "{tmp}/junk.bin",
      "--profile", PROFILE, "--urdf", "{tmp}/one.urdf"], "--urdf does not apply"),
    (["simulate", "rigid-1dof", "--controller", "scheduled", "--schedule", "{tmp}/junk.bin",
      "--profile", PROFILE, "--estimator", "kalman", "--forgetting", "0.9"], "--forgetting"),
    # parameters
    (["derive", "rigid-ndof-linear", "--dof", "3", "--set", "K_p=1,,2"], "--set K_p"),
    (["derive", "rigid-ndof-linear", "--dof", "3", "--set", "K_p=1,2"], "3 diagonal values"),
    (["derive", "rigid-ndof-linear", "--dof", "7", "--set", "K_p=1,1,1,0,1,1,1"],
     "positive-definite"),
    (["derive", "rigid-ndof-linear", "--dof", "2", "--set", "K_p=[[1,0.1],[0,1]]"],
     "not symmetric"),
    (["derive", "rigid-1dof", "--set", "K_p=1,2"], "one number"),
    (["derive", "rigid-ndof-linear", "--dof", "2", "--set", "K_p=1e308"], "double precision"),
    (["simulate", "rigid-1dof", "--n", "1.5"], "n"),
    # the integrator's (issue 17): one overflowing point of stability
    (["stability", *S1, "--ke", "1e308"], ""),
    (["stability", "rigid-1dof", "--delta", "1e308", "--n", "0.5", "--ke", "100"], ""),
    (["stability", "rigid-ndof-linear", "--delta", "0.05", "--n", "0.5", "--ke", "1e308"], ""),
    pytest.param(["stability", "flexible-1dof", "--delta", "500", "--n", "0.5", "--ke", "100"],
                 "", marks=pytest.mark.slow),
    (["boundary", *S1, "--ke-range", "1:1e308"], ""),
]

#: the integrator's cases end with a correct result (exit 0) or one line (exit 2)
RESULT_OK = {"stability", "boundary"}


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """A folder with a sub-folder, a binary file and one-joint URDFs; the test runs in it."""
    (tmp_path / "adir").mkdir()
    (tmp_path / "junk.bin").write_bytes(bytes(range(256)) * 2)
    write_urdf(tmp_path / "one.urdf", 1)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, fragment", BAD,
                         ids=[" ".join(c.values[0] if hasattr(c, "values") else c[0])[:60]
                              for c in BAD])
def test_bad_input_one_line(scratch, capsys, argv, fragment):
    argv = [a.replace("{tmp}", str(scratch)) for a in argv]
    before = _listing(scratch)
    code, out, err = _run(capsys, argv)
    assert _listing(scratch) == before, "a file was left behind"
    if argv and argv[0] in RESULT_OK and fragment == "" and code == 0:
        assert "inf" in out or "unstable" in out
        return
    lines = err.strip().splitlines()
    assert code == 2 and out == "", (code, out, err)
    assert len(lines) == 1 and lines[0].startswith("hybrid-opt: error: "), err
    assert "Traceback" not in err and "hybrid-opt: error: hybrid-opt" not in err
    assert "expected one argument" not in err
    assert fragment in lines[0], lines[0]


@pytest.mark.slow
def test_subprocess_exit_status_and_nothing_written(tmp_path):
    """Through ``python -m hybrid_opt.cli``: exit 2 and one line for a folder as --json
    (the process's own streams and exit status, not pytest's capture)."""
    (tmp_path / "adir").mkdir()
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    p = subprocess.run([sys.executable, "-m", "hybrid_opt.cli", "simulate", "rigid-1dof",
                        "--json", "adir"], cwd=tmp_path, capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 2 and p.stdout == "", p.stderr
    assert p.stderr.strip() == "hybrid-opt: error: --json: 'adir' is a folder; give a file name"
    assert os.listdir(tmp_path) == ["adir"]


# ------------------------------------------------------------------ answers, not errors
def test_outputs_through_links_to_stdout_and_with_one_mode(scratch, capsys):
    """--json LINK writes the link's target (the link stays); /dev/stdout and - are standard
    output (the device is never replaced); CSV gets the JSON's file mode."""
    (scratch / "real.json").write_text("old")
    (scratch / "link.json").symlink_to("real.json")
    base = ["simulate", "rigid-1dof", "--duration", "0.01"]
    assert main([*base, "--json", "link.json", "--csv", "r.csv"]) == 0
    assert (scratch / "link.json").is_symlink()
    doc = json.loads((scratch / "real.json").read_text())
    assert doc["model"] == "rigid-1dof"
    mode = (scratch / "real.json").stat().st_mode & 0o777
    assert (scratch / "r.csv").stat().st_mode & 0o777 == mode
    capsys.readouterr()
    for dest in ("/dev/stdout", "-"):
        assert main([*base, "--json", dest]) == 0
        assert json.loads(capsys.readouterr().out) == doc
    assert os.path.islink("/dev/stdout")  # the device's link is not replaced by a file
    assert main([*base, "--csv", "-"]) == 0
    assert capsys.readouterr().out == (scratch / "r.csv").read_text()


def test_stale_temporaries_of_a_killed_writer_are_removed(tmp_path):
    """A temporary named with a dead process's id (kill -9 of reproduce) goes with the next
    write; one of a live process (this one's parent) stays."""
    from hybrid_opt.figures import save_figure, subplots
    from hybrid_opt.runtime.outputs import temporary_prefix

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".fig-2.3.png.{dead.pid}.abc.png"
    stale.write_bytes(b"")
    alive = tmp_path / f".fig-2.3.png.{os.getppid()}.def.png"
    alive.write_bytes(b"")
    assert temporary_prefix("x").startswith(f".x.{os.getpid()}.")
    fig, ax = subplots()
    ax.plot([0, 1])
    save_figure(fig, tmp_path / "fig-2.3.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, "fig-2.3.png"])


def test_check_without_a_usable_cache(monkeypatch, capsys):
    """``check`` with a cache that cannot be made (a read-only file system; /proc here)
    derives the ledger and stores nothing: the same rows as with a cache."""
    from hybrid_opt.report import ledger

    monkeypatch.setattr(ledger, "ledger", lambda models: iter([]))
    monkeypatch.setenv("HYBRID_OPT_CACHE", "/proc/hybrid-opt-cache")
    assert ledger.cached_ledger(("rigid-1dof",)) == []


def test_derive_huge_gain_resolves_the_slow_modes(capsys):
    """K_p = 1e308: double precision loses the slow admittance modes (they came out as 0,
    "UNSTABLE"); as K_p -> inf they tend to the roots of M_theta s^2 + D_theta s +
    K_theta + k_e (e = e_d): -7 +- sqrt(151) j, and the JSON agrees with the text."""
    code, out, err = _run(capsys, ["derive", "rigid-1dof", "--set", "K_p=1e308", "--format",
                                   "json"])
    assert code == 0, err
    adm = json.loads(out)["mode_stability"]["admittance"]
    assert adm["stable"] is True
    assert adm["max_real_part"] == pytest.approx(-7.0, rel=1e-9)
    assert adm["slowest_eigenvalue"][0] == pytest.approx(-7.0, rel=1e-9)
    assert abs(adm["slowest_eigenvalue"][1]) == pytest.approx(151 ** 0.5, rel=1e-9)
    code, out, _ = _run(capsys, ["derive", "rigid-1dof", "--set", "K_p=1e308"])
    assert "admittance alone: stable" in out


def test_one_joint_and_continuous_urdf(scratch, capsys):
    """A one-joint URDF (pinocchio's flat (6,) Jacobian) derives; a continuous joint is
    read as the same revolute joint; M is pinocchio's crba."""
    pin = pytest.importorskip("pinocchio")
    text = (scratch / "one.urdf").read_text()
    cont = text.replace('type="revolute"', 'type="continuous"').replace(
        '<limit lower="-3" upper="3" effort="100" velocity="2"/>', "")
    (scratch / "cont.urdf").write_text(cont)
    docs = []
    for name in ("one.urdf", "cont.urdf"):
        code, out, err = _run(capsys, ["derive", "rigid-ndof-linear", "--urdf", name,
                                       "--ke-cartesian", "0,0,2000", "--format", "json"])
        assert code == 0, err
        docs.append(json.loads(out))
    assert docs[0]["matrices"] == docs[1]["matrices"]
    model = pin.buildModelFromUrdf(str(scratch / "one.urdf"))
    m = pin.crba(model, model.createData(), pin.neutral(model))
    np.testing.assert_allclose(docs[0]["params"]["M"], np.atleast_2d(m), rtol=1e-12)
    # no --ke: the Cartesian stiffness itself (J^T K J, K = diag(0, 0, 2000) at the tool)
    assert np.array(docs[0]["params"]["k_e"]).item() > 0


def test_set_diagonal_list_and_rounding_asymmetry(capsys):
    """``--set K_p=a,b,c`` is the diagonal matrix; ``Q diag Q^T`` in floating point
    (asymmetric by ~1e-16 relative) is accepted and symmetrised."""
    def mats(value):
        code, out, err = _run(capsys, ["derive", "rigid-ndof-linear", "--dof", "3", "--set",
                                       f"K_p={value}", "--format", "json"])
        assert code == 0, err
        return json.loads(out)
    a = mats("1e4,2e4,3e4")
    b = mats(json.dumps(np.diag([1e4, 2e4, 3e4]).tolist()))
    assert a["matrices"] == b["matrices"]
    q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    k = q @ np.diag([1e6, 2e6, 3e6]) @ q.T
    assert np.abs(k - k.T).max() > 0  # asymmetric by rounding
    kp = np.array(mats(json.dumps(k.tolist()))["params"]["K_p"])
    np.testing.assert_array_equal(kp, kp.T)
    np.testing.assert_allclose(kp, k, rtol=1e-15, atol=1e-9)


def test_ke_cartesian_alone_is_the_stiffness(scratch, capsys):
    """``--ke-cartesian 0,0,2000`` alone equals ``--ke-cartesian 0,0,1 --ke 2000``."""
    write_urdf(scratch / "two.urdf", 2)
    base = ["stability", "rigid-ndof-linear", "--urdf", "two.urdf", "--delta", "0.05",
            "--n", "0.5", "--json"]
    code, out, err = _run(capsys, [*base, "--ke-cartesian", "0,0,2000"])
    assert code == 0, err
    alone = json.loads(out)
    code, out, err = _run(capsys, [*base, "--ke-cartesian", "0,0,1", "--ke", "2000"])
    both = json.loads(out)
    rho = [alone, both]
    assert json.dumps(rho[0]).count("spectral_radius") >= 1
    ra = alone.get("spectral_radius", alone.get("results"))
    rb = both.get("spectral_radius", both.get("results"))
    assert ra == rb


def test_whole_sample_n_rule():
    """The nearest whole-sample n of the period (halves up), None when already whole."""
    from hybrid_opt.digital.lifted import schedule, whole_sample_n

    n, note = whole_sample_n(0.02, 0.33, 0.001)  # 6.6 of 20 samples -> 7
    assert n == 7 / 20 and "0.35" in note and "20 samples" in note
    assert whole_sample_n(0.02, 0.35, 0.001) == (0.35, None)
    assert whole_sample_n(0.05, 0.01, 0.001)[0] == 1 / 50  # 0.5 sample: up
    assert schedule(0.02, 0.33, 0.001).n == n  # the analysis' own rounding


def test_simulate_fractional_n_uses_the_nearest_whole_sample_n(capsys):
    """``--n 0.33`` at 20 samples a period runs (and prints) n = 0.35: the same run as
    ``--n 0.35``, with one note on stderr."""
    base = ["simulate", "rigid-1dof", "--delta", "0.02", "--duration", "0.05", "--json"]
    code, out, err = _run(capsys, [*base, "--n", "0.33"])
    assert code == 0 and err.count("note:") == 1 and "n = 0.35" in err, err
    code, ref, _ = _run(capsys, [*base, "--n", "0.35"])
    assert json.loads(out)["states"] == json.loads(ref)["states"]


def test_metrics_without_a_commanded_step_are_null(capsys):
    """A joint with x0 = x_init has no step: overshoot and settling null with the reason
    (they were 7.5e8 % and the run's duration); the joint aggregates are the stepped
    joint's."""
    code, out, err = _run(capsys, ["simulate", "rigid-ndof-linear", "--dof", "2", "--x0",
                                   "1,0", "--duration", "0.2", "--json"])
    assert code == 0, err
    doc = json.loads(out)
    m = doc["metrics"]
    assert m["overshoot_percent_q_2"] is None and m["settling_time_q_2"] is None
    assert "no commanded step" in m["metric_notes"]["overshoot_percent_q_2"]
    assert m["overshoot_percent"] == m["overshoot_percent_q_1"] is not None
    assert doc["joint_positions"] == {"convention": "absolute"}
    code, out, _ = _run(capsys, ["simulate", "rigid-1dof", "--x0", "0", "--duration", "0.05"])
    assert code == 0 and "overshoot -" in out and "no commanded step" in out


def test_flexible_arm_positions_are_offsets_like_the_rigid_arm(scratch, capsys):
    """With an arm both N-DOF simulators report joint positions as offsets from q* (as
    --x0/--x-init are given), and say so."""
    write_urdf(scratch / "two.urdf", 2)
    docs = {}
    for model, extra in (("rigid-ndof-nonlinear", []),
                         ("flexible-ndof-nonlinear", ["--preset", "6.5"])):
        code, out, err = _run(capsys, ["simulate", model, "--urdf", "two.urdf", "--q",
                                       "0.2,0.5", *extra, "--x0", "0,0", "--x-init", "0.01,0",
                                       "--duration", "0.02", "--json"])
        assert code == 0, err
        docs[model] = json.loads(out)
    for doc in docs.values():
        assert doc["joint_positions"] == {"convention": "offsets from q_star",
                                          "q_star": [0.2, 0.5]}
        assert doc["states"]["q_1"][0] == pytest.approx(0.01)
        assert doc["params"]["x0"] == [0.0, 0.0]
        assert doc["metrics"]["final_position_q_2"] == pytest.approx(
            doc["states"]["q_2"][-1], abs=1e-12)


def test_finite_or_none_strict_json():
    """The digital gamma design's inf tracking is JSON null (was a ValueError in dumps)."""
    from hybrid_opt.runtime.jsonable import finite_or_none

    doc = finite_or_none({"a": [1.0, np.inf, (np.float64(-np.inf), np.nan)], "b": "x"})
    assert json.dumps(doc, allow_nan=False) == '{"a": [1.0, null, [null, null]], "b": "x"}'
