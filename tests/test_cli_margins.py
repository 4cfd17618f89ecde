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
])
def test_bad_input_one_line_exit_2(capsys, tmp_path, argv, msg):
    out_file = tmp_path / "out.json"
    code, out, err = run(capsys, *argv, "--json", str(out_file))
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert re.search(msg, err), err
    assert not out_file.exists()
