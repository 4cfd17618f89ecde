"""CLI of the digital loop: ``stability``/``boundary`` with ``--sample-time``/``--delay`` and
``margins``; JSON keys, whole-sample n, one-line errors that leave nothing behind."""

import json
import re

import pytest

from hybrid_opt.cli import main
from hybrid_opt.digital.lifted import lifted_map

BASE = ("--delta", "0.05", "--preset", "3.26")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_stability_sampled_json_gives_the_n_used(capsys):
    code, out, err = run(capsys, "stability", "rigid-1dof", *BASE, "--n", "0.505,0.3",
                         "--ke", "100,1000", "--sample-time", "0.001", "--delay", "0.002",
                         "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert (doc["analysis"], doc["sample_time"], doc["delay"]) == ("sampled", 0.001, 0.002)
    assert [p["n"] for p in doc["points"]] == [0.5, 0.5, 0.3, 0.3]
    want = lifted_map("rigid-1dof", delta=0.05, n=0.3, k_e=1000.0, sample_time=0.001,
                      delay=0.002, preset="3.26").spectral_radius
    assert doc["points"][3]["spectral_radius"] == want
    code, out, _ = run(capsys, "stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "100",
                       "--json")
    doc = json.loads(out)
    assert (doc["analysis"], doc["sample_time"], doc["delay"]) == ("continuous", None, None)
    assert "spectral_radius" in doc["points"][0]


def test_boundary_sampled_json(capsys):
    code, out, err = run(capsys, "boundary", "rigid-1dof", *BASE, "--n", "0.5",
                         "--ke-range", "1000:10000", "--sample-time", "0.001", "--delay",
                         "0.002", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["analysis"] == "sampled" and doc["delay"] == 0.002
    (res,) = doc["results"]
    assert res["n"] == 0.5 and res["critical_ke"] == pytest.approx(3742.28276, rel=1e-8)


def test_margins_json(capsys, tmp_path):
    path = tmp_path / "m.json"
    code, out, err = run(capsys, "margins", "rigid-1dof", "--preset", "2.34", "--delta",
                         "0.05", "--n", "0.5", "--ke", "100", "--sample-time", "0.001",
                         "--delay", "0.002", "--json", str(path))
    assert code == 0, err
    doc = json.loads(path.read_text())
    assert set(doc) == {"model", "params", "delta", "sample_time", "delay", "points"}
    (p,) = doc["points"]
    for key in ("n", "k_e", "critical_delay", "critical_gain", "gain_crossings",
                "max_sample_time", "continuous_spectral_radius", "sampled_spectral_radius"):
        assert key in p
    # 2.34 (K_p = 1e6): the continuous loop is stable, the digital one with 2 ms is not
    assert p["continuous_spectral_radius"] < 1 < p["sampled_spectral_radius"]
    assert p["critical_delay"] == 0.0 and p["first_unstable_delay"] == 0.001


@pytest.mark.parametrize("argv, msg", [
    (("stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--delay", "0.002"),
     "--delay needs --sample-time"),
    (("stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0"),
     "--sample-time must be > 0"),
    (("stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0.003"),
     "not a whole number of samples"),
    (("boundary", "rigid-1dof", *BASE, "--n", "0.5", "--sample-time", "0.001", "--delay",
      "-0.001"), "delay must be >= 0"),
    (("stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0.001",
      "--delay", "0.0005"), "not a whole number of samples"),
    (("stability", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0.001",
      "--delay", "100"), "would need|need about"),
    (("stability", "rigid-1dof", *BASE, "--n", "0:1:100000", "--ke", "1:10:100000",
      "--sample-time", "0.001"), "GiB"),
    (("margins", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--delay", "0.001"),
     "--sample-time"),
    (("margins", "lwr-joint", "--delta", "0.05", "--n", "0.5", "--ke", "1",
      "--sample-time", "0.001"), "omit --ke"),
    (("margins", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0.001",
      "--dof", "2"), "--dof applies to the N-DOF models only"),
    (("margins", "rigid-ndof-linear", "--delta", "0.05", "--n", "0.5", "--ke", "1",
      "--sample-time", "0.001", "--q", "0,0"), "--q needs --urdf FILE or --robot"),
    (("margins", "rigid-1dof", *BASE, "--n", "0.5", "--ke", "1", "--sample-time", "0.001",
      "--robot", "panda"), "--urdf/--robot apply to"),
])
def test_bad_input_one_line_exit_2(capsys, tmp_path, argv, msg):
    out_file = tmp_path / "out.json"
    code, out, err = run(capsys, *argv, "--json", str(out_file))
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert re.search(msg, err), err
    assert not out_file.exists()


@pytest.mark.slow
def test_margins_of_an_arm_json_is_the_api_point(capsys):
    from hybrid_opt.analysis.margins import margins

    code, out, err = run(capsys, "margins", "rigid-ndof-linear", "--dof", "2", "--set",
                         "K_p=3e4", "--delta", "0.05", "--n", "0.2", "--ke", "1e4",
                         "--sample-time", "0.001", "--delay", "0.001", "--kp-range",
                         "10:100", "--json")
    assert code == 0, err
    doc = json.loads(out)
    (p,) = doc["points"]
    assert p["gain_variable"] == "K_p scale" and p["dof"] == 2
    assert doc["params"]["K_p"] == [[3e4, 0.0], [0.0, 3e4]]
    want = margins("rigid-ndof-linear", dof=2, K_p=3e4, delta=0.05, n=0.2, k_e=1e4,
                   sample_time=1e-3, delay=1e-3, kp_range=(10, 100)).as_dict()
    assert p == want
    code, out, err = run(capsys, "margins", "rigid-ndof-linear", "--dof", "2", "--set",
                         "K_p=3e4", "--delta", "0.05", "--n", "0.2", "--ke", "1e4",
                         "--sample-time", "0.001", "--delay", "0.001", "--kp-range",
                         "10:100")
    assert code == 0 and f"critical K_p scale={want['critical_gain']:.6g}" in out
