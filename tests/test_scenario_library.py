"""The scenario library and ``hybrid-opt scenarios`` (issue 20 item 5), the sampled choice of
a schedule's gains (item 1) and the options of ``design --method schedule`` (item 6)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.scenarios import LIBRARY, get_scenario, ratio_row, scenario_names
from hybrid_opt.cli import main

PARAMS = {"m": 1.0, "m_hat": 1.0, "M_theta": 1.0, "D_theta": 14.0, "K_theta": 100.0,
          "K_p": 1e4, "K_d": 140.0}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_library_covers_the_issue():
    assert len(LIBRARY) >= 8 and scenario_names() == list(LIBRARY)
    kinds = {parse_profile(s.profile).kind for s in LIBRARY.values()}
    assert kinds == {"x", "t"}
    assert max(max(seg["k_e"] for seg in s.profile) for s in LIBRARY.values()) >= 5e4
    assert {s.m_hat for s in LIBRARY.values()} >= {0.8, 1.0, 1.2}
    noise = [s.noise for s in LIBRARY.values()]
    assert min(noise) <= 0.05 and max(noise) >= 0.5
    assert {s.delay for s in LIBRARY.values()} == {0.0, 0.001, 0.002}
    ramps = [s for s in LIBRARY.values() if len(s.profile) >= 10]
    assert ramps and all(parse_profile(s.profile) for s in LIBRARY.values())


def test_ratio_row_takes_the_best_of_the_whole_table():
    class Cmp:
        def rows(self):
            return [{"label": "impedance", "rms": 3.0, "stable": True},
                    {"label": "admittance", "rms": 2.0, "stable": True},
                    {"label": "hybrid n=0.4 (cell 0)", "rms": 1.0, "stable": False},
                    {"label": "hybrid n=0.2 (cell 1)", "rms": 2.5, "stable": True},
                    {"label": "scheduled", "rms": 2.1, "stable": True}]

    r = ratio_row("x", Cmp())
    assert r["best_label"] == "admittance" and r["ratio"] == pytest.approx(1.05)
    assert r["impedance"] == 3.0 and r["stable"]


def test_cli_list_and_bad_names_one_line(capsys, tmp_path):
    code, out, _ = run(capsys, "scenarios", "rigid-1dof-pd", "--list")
    assert code == 0 and len(out.strip().splitlines()) == len(LIBRARY)
    assert out.startswith("steps ")
    for argv, match in ((("--only", "steps,nope"), "unknown scenario 'nope'"),
                        (("--schedule", str(tmp_path / "s.json"), "--cells", "3"),
                         "--cells designs a schedule"),
                        (("--schedule", str(tmp_path / "absent.json")), "cannot read")):
        code, out, err = run(capsys, "scenarios", "rigid-1dof-pd", *argv)
        assert code == 2 and match in err and err.count("\n") == 1, (argv, err)
    code, _, err = run(capsys, "scenarios", "rigid-1dof", "--list")
    assert code == 2 and "rigid-1dof-pd" in err


@pytest.mark.slow
def test_cli_runs_a_scenario_with_a_given_schedule(capsys, tmp_path):
    """One gain everywhere: the scheduled controller is that fixed row of the table."""
    cells = [{"ke_lo": lo, "ke_hi": hi, "n": 0.4, "k_h": [0.2523, 1.0101],
              "k_switch": [0.2523, 1.0101]} for lo, hi in ((0.0, 300.0), (300.0, 5e4))]
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"model": "rigid-1dof-pd", "params": PARAMS, "delta": 0.05,
                             "sample_time": 0.001, "delay": 0.0, "ke_range": [0.0, 5e4],
                             "cells": cells, "certified": None, "dwell_periods": None}))
    code, out, err = run(capsys, "scenarios", "rigid-1dof-pd", "--schedule", str(f),
                         "--only", "sponge", "--json", "-")
    assert code == 0, err
    row, = json.loads(out)["rows"]
    assert row["scenario"] == "sponge" and row["best_label"] in (
        "hybrid n=0.4 (cell 0)", "impedance", "admittance")
    fixed = row["best_fixed"]
    assert math.isfinite(row["scheduled"]) and row["ratio"] == pytest.approx(
        row["scheduled"] / fixed)


def test_tune_is_gone_and_choose_is_checked(capsys):
    base = ("design", "rigid-1dof-pd", "--method", "schedule", "--ke-range", "0:300",
            "--cells", "2")
    code, _, err = run(capsys, *base, "--tune", "0.1")
    assert code == 2 and "--tune" in err
    code, _, err = run(capsys, *base, "--choose", "best")
    assert code == 2 and "sampled" in err and "map" in err
    code, _, err = run(capsys, *base, "--choose", "map", "--score-noise", "0.1")
    assert code == 2 and "--score-noise is for --choose sampled" in err
    code, _, err = run(capsys, "design", "rigid-1dof-pd", "--method", "moore-penrose",
                       "--choose", "map")
    assert code == 2 and "--choose" in err


def test_get_scenario():
    assert get_scenario("wall").profile[0]["k_e"] == 5e4
    assert np.isclose(get_scenario("mass-low").m_hat, 0.8)
