"""Scenarios (issue 13 item 4): the sampled loop on a stiffness profile with gains chosen
per period (:mod:`hybrid_opt.adaptive.runner`), the scheduled hybrid with online
estimation against fixed gains (:mod:`hybrid_opt.adaptive.compare`), and the CLI.

The schedules are literal tables (the cells of ``design rigid-1dof-pd --method schedule
--ke-range 0:10000 --cells 4 --delta 0.05`` without / with ``--sample-time 0.001 --delay
0.001``, then issue 13's sampled-loop tuning with noise 0.1 N), so no test designs one."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hybrid_opt.adaptive.compare import compare_scenario, default_profiles, make_estimator
from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.runner import SUBSTEPS, FixedGains, scenario_params, scenario_run
from hybrid_opt.adaptive.schedule import schedule_from_dict
from hybrid_opt.cli import main
from hybrid_opt.simulate import simulate

MODEL = "rigid-1dof-pd"
PARAMS = {"m": 1.0, "m_hat": 1.0, "M_theta": 1.0, "D_theta": 14.0, "K_theta": 100.0,
          "K_p": 1e6, "K_d": 1400.0}
EDGES = (0.0, 9.00024999062555, 99.00499987500629, 999.0749990625397, 10000.0)
#: (n, K_switch) per cell
DESIGNED = [(0.8, [0.0014530392, 1.0000973456]), (0.6, [0.0019353896, 1.0001102153]),
            (0.2, [0.0061374051, 1.0001361365]), (0.2, [0.0434421178, 1.0005168503])]
TUNED = [(1.0, [0.0019916609, 1.0001243823]), (1.0, [0.0019916609, 1.0001243823]),
         (0.6, [0.0061350229, 1.0002526988]), (0.2, [0.0061374051, 1.0001361365])]
LIFTED_D1 = [(0.4, [0.0014484135, 1.0000965211]), (0.4, [0.0019066573, 1.0001047032]),
             (0.2, [0.0061374051, 1.0001361365]), (0.2, [0.0434421178, 1.0005168503])]
TUNED_D1 = [(0.2, [0.001446197, 1.0000961757])] * 4


def table(cells, *, delay=0.0, sample_time=None, model=MODEL) -> dict:
    return {"format": "hybrid-opt-schedule/1", "model": model, "params": PARAMS,
            "desired": "rigid", "delta": 0.05, "sample_time": sample_time, "delay": delay,
            "ke_range": [0.0, 1e4], "ke_error": 0.1, "certified": None, "dwell_periods": None,
            "cells": [{"ke_lo": EDGES[j], "ke_hi": EDGES[j + 1], "n": n, "k_h": k,
                       "k_switch": k} for j, (n, k) in enumerate(cells)]}


def schedule(cells, **kw):
    return schedule_from_dict(table(cells, **kw))


P = scenario_params(MODEL, None, PARAMS)


def one(profile, n, k, *, delay=0.0, duration=0.5, noise=0.0):
    return scenario_run(MODEL, parse_profile(profile), FixedGains(n, tuple(k)),
                        make_estimator(), controller="hybrid", duration=duration,
                        delay=delay, noise=noise, p=P)


# ----------------------------------------------------------------------------- the step

def test_profile_step_is_the_simulator_loop():
    """Free space and a one-segment surface: the scenario step reproduces
    :func:`hybrid_opt.simulate.simulate`'s sampled loop (its own step, integrator and
    substeps) - and a surface 1 % stiffer does not."""
    n, k = TUNED_D1[0]
    far = [{"x_from": 50.0, "x_to": 60.0, "k_e": 0.0}]
    for prof, env in ((far, dict(environment="free")),
                      ([{"x_from": 0.5, "x_to": 100.0, "k_e": 1000.0}],
                       dict(environment="surface", surface=0.5, k_e=1000.0))):
        mine = one(prof, n, k, delay=0.001)
        ref = simulate(MODEL, controller="hybrid", n=n, delta=0.05, duration=0.5,
                       k_h=tuple(k), delay=0.001, overrides=PARAMS, metrics=False, plant="rk",
                       substeps=SUBSTEPS, method="dp5",
                       **env)
        assert np.max(np.abs(mine.x - ref.states["x"])) < 1e-6 * max(1, np.ptp(ref.states["x"]))
    stiffer = one([{"x_from": 0.5, "x_to": 100.0, "k_e": 1010.0}], n, k, delay=0.001)
    assert np.max(np.abs(stiffer.x - ref.states["x"])) > 1e-4


def test_t_profile_of_one_step_is_the_x_surface():
    """A ``t`` profile constant over the run is the ``x`` surface at the same place."""
    n, k = TUNED[2]
    a = one([{"t_from": 0.0, "t_to": 10.0, "k_e": 2000.0}], n, k, duration=0.3)
    b = scenario_run(MODEL, parse_profile([{"x_from": 0.9, "x_to": 1e3, "k_e": 2000.0}]),
                     FixedGains(n, tuple(k)), make_estimator(), controller="hybrid",
                     duration=0.3, p=P, surface=0.5)
    c = scenario_run(MODEL, parse_profile([{"t_from": 0.0, "t_to": 10.0, "k_e": 2000.0}]),
                     FixedGains(n, tuple(k)), make_estimator(), controller="hybrid",
                     duration=0.3, p=P, surface=0.9)
    assert np.max(np.abs(b.x - c.x)) < 1e-12
    assert np.max(np.abs(a.x - c.x)) > 1e-3  # the surface position matters


# ----------------------------------------------------------------------------- properties

def test_estimate_converges_within_a_few_periods_of_contact():
    """Noise 0.1 N, the steps profile: contact detected within 5 ms, the estimate within
    20 % of the true k_e within 3 periods of the stiffness step (the period's lookup then
    has it)."""
    cmp = compare_scenario(MODEL, parse_profile(default_profiles()["steps"]),
                           schedule(TUNED), controllers=("scheduled",), duration=1.0,
                           noise=0.1)
    m = cmp.runs[0].metrics
    assert m["detect_time"] <= 0.005 and m["converge_periods"] <= 3
    r = cmp.runs[0]
    soft = (r.t > 0.45) & (r.t < 0.7)
    assert np.all(np.abs(r.k_hat[soft] / 300.0 - 1) < 0.05)
    assert np.all(r.cell[soft] == 2)  # 300 N/m lies in cell 2: the lookup follows


@pytest.mark.parametrize("name", ["layered", "steps"])
def test_scheduled_tracks_as_well_as_the_best_fixed_n_with_model_error(name):
    """m_hat 10 % high, noise 0.1 N: the scheduled hybrid tracks the desired impedance at
    least as well as the best fixed n of its table (and is stable)."""
    cmp = compare_scenario(MODEL, parse_profile(default_profiles()[name]), schedule(TUNED),
                           controllers=("fixed", "scheduled"), duration=1.5, noise=0.1,
                           m_hat=1.1)
    best = cmp.best_fixed()
    sch = cmp.run("scheduled")
    assert sch.metrics["stable"]
    assert sch.metrics["rms"] <= best.metrics["rms"]


def test_scheduled_stable_where_free_space_gain_fails_in_contact():
    """Delay 1 ms: the lifted-map design's free-space gain (n = 0.4, lifted rho 0.46) is
    stable in free space and not on the layered surface; the sampled-loop tuned schedule is
    stable on it (and on a time-stepped one)."""
    free = one([{"x_from": 50.0, "x_to": 60.0, "k_e": 0.0}], *LIFTED_D1[0], delay=0.001,
               duration=1.0, noise=0.1)
    contact = one(default_profiles()["layered"], *LIFTED_D1[0], delay=0.001, duration=1.0,
                  noise=0.1)
    assert free.metrics["stable"] and not contact.metrics["stable"]
    for name in ("layered", "steps"):
        cmp = compare_scenario(MODEL, parse_profile(default_profiles()[name]),
                               schedule(TUNED_D1, delay=0.001, sample_time=0.001),
                               controllers=("scheduled",), duration=1.0, noise=0.1,
                               delay=0.001)
        assert cmp.runs[0].metrics["stable"], name


# ----------------------------------------------------------------------------- CLI

def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def sched_file(tmp_path):
    f = tmp_path / "schedule.json"
    f.write_text(json.dumps(table(TUNED)))
    return f


def test_cli_scheduled_json(capsys, tmp_path, sched_file):
    prof = tmp_path / "p.json"
    prof.write_text(json.dumps(default_profiles()["steps"]))
    out_f = tmp_path / "out.json"
    code, out, err = run(capsys, "simulate", MODEL, "--controller", "scheduled", "--schedule",
                         str(sched_file), "--profile", str(prof), "--duration", "0.5",
                         "--noise", "0.1", "--json", str(out_f))
    assert code == 0, err
    d = json.loads(out_f.read_text())
    assert [r["label"] for r in d["rows"]] == ["scheduled"] and d["rows"][0]["stable"]
    code, out, err = run(capsys, "simulate", MODEL, "--controller", "scheduled", "--schedule",
                         str(sched_file), "--profile", json.dumps(default_profiles()["layered"]),
                         "--duration", "0.3", "--compare")
    assert code == 0, err
    assert "scheduled" in out and "admittance" in out and "hybrid n=0.6 (cell 2)" in out


BAD_PROFILES = {
    '{"x_from": 0, "x_to": 1, "k_e": 5}': "non-empty JSON list",
    '[{"x_from": 0.9, "x_to": 1.0, "k_e": 5}, {"x_from": 0.95, "x_to": 1.2, "k_e": 5}]':
        "overlaps",
    '[{"x_from": 0.9, "x_to": 1.0, "k_e": 5}, {"x_from": 0.5, "x_to": 0.6, "k_e": 5}]':
        "not sorted",
    '[{"t_from": 0.1, "t_to": 1.0, "k_e": -5}]': "negative stiffness",
    "[1, 2]": "not an object",
}


@pytest.mark.parametrize("profile", list(BAD_PROFILES))
def test_cli_bad_profile_one_line(capsys, sched_file, profile):
    code, out, err = run(capsys, "simulate", MODEL, "--controller", "scheduled", "--schedule",
                         str(sched_file), "--profile", profile)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and BAD_PROFILES[profile] in err


def test_cli_bad_schedule_and_forgetting_one_line(capsys, tmp_path, sched_file):
    prof = json.dumps(default_profiles()["steps"])
    other = tmp_path / "flex.json"
    d = table(TUNED)
    d["model"] = "flexible-1dof-pd"
    other.write_text(json.dumps(d))
    gap = tmp_path / "gap.json"
    d = table(TUNED)
    d["cells"] = d["cells"][:2] + d["cells"][3:]
    gap.write_text(json.dumps(d))
    cases = [(("--schedule", str(other)), "flexible-1dof-pd"),
             (("--schedule", str(gap)), "missing cells"),
             (("--schedule", str(sched_file), "--forgetting", "0"), "(0, 1]"),
             (("--schedule", str(sched_file), "--forgetting", "1.5"), "(0, 1]"),
             (("--schedule", str(tmp_path / "none.json")), "cannot read")]
    for extra, msg in cases:
        code, out, err = run(capsys, "simulate", MODEL, "--controller", "scheduled",
                             "--profile", prof, *extra)
        assert code == 2 and out == "", (extra, err)
        assert len(err.strip().splitlines()) == 1 and msg in err, (extra, err)
    code, out, err = run(capsys, "simulate", "flexible-1dof-pd", "--controller", "scheduled",
                         "--profile", prof, "--schedule", str(sched_file))
    assert code == 2 and "schedule file is for model rigid-1dof-pd" in err


def test_lwr_joint_runs_a_flexible_schedule():
    """``lwr-joint`` with a ``flexible-1dof-pd`` schedule at preset 6.5 (its linear design
    model): the scheduled run is stable and detects the contact; a rigid schedule is
    refused."""
    flex = {"format": "hybrid-opt-schedule/1", "model": "flexible-1dof-pd",
            "params": {"m": 3.6, "m_hat": 3.6, "B": 1.5308, "B_theta": 0.3401777777777778,
                       "K_m": 24000.0, "K_p": 6732.78, "K_d": 292.09, "K_T": -0.402,
                       "K_S": -0.00446, "M_theta": 3.6, "D_theta": 26.563132345414385,
                       "K_theta": 100.0},
            "desired": "combined", "delta": 0.025, "sample_time": None, "delay": 0.0,
            "ke_range": [0.0, 1e4], "ke_error": 0.1, "certified": None, "dwell_periods": None,
            "cells": [{"ke_lo": 0.0, "ke_hi": 99.00499987500625, "n": 0.6,
                       "k_h": [0, 0, 0, 0], "k_switch": [960.46, 5.7712, -964.92, -6.0156]},
                      {"ke_lo": 99.00499987500625, "ke_hi": 1e4, "n": 0.6,
                       "k_h": [0, 0, 0, 0], "k_switch": [962.63, 6.02, -970.44, -6.226]}]}
    cmp = compare_scenario("lwr-joint", parse_profile(default_profiles()["steps"]),
                           schedule_from_dict(flex), controllers=("scheduled",), duration=1.0,
                           noise=0.1)
    m = cmp.runs[0].metrics
    assert m["stable"] and m["detect_time"] <= 0.01 and m["rms"] < 0.1
    with pytest.raises(Exception, match="needs a flexible-1dof-pd schedule"):
        compare_scenario("lwr-joint", parse_profile(default_profiles()["steps"]),
                         schedule(TUNED), duration=0.1)


@pytest.mark.slow
def test_sampled_choice_keeps_impedance_where_the_hybrid_fails_with_a_mass_error():
    """One stiff cell [3343, 5e4] N/m, 2 ms delay, m_hat 20 % off: the cell's hybrid gain
    (n = 0.2) is unstable at 5e4 N/m with m_hat = 0.8 m; impedance control (always a
    candidate of the sampled choice) is stable at the cell's points and all three masses,
    so it wins."""
    from hybrid_opt.adaptive.tune import Candidate, select_gains

    p_low = scenario_params(MODEL, None, PARAMS, m_hat=0.8)
    hybrid = scenario_run(MODEL, parse_profile([{"x_from": 0.5, "x_to": 100.0, "k_e": 5e4}]),
                          FixedGains(0.2, (0.056046, 1.0022)), make_estimator(),
                          controller="hybrid", duration=0.6, delay=0.002, noise=0.2, p=p_low)
    assert not hybrid.metrics["stable"]
    own = [[Candidate(0.2, (0.056046, 1.0022), (0.056046, 1.0022), None, "n=0.2")]]
    chosen, report = select_gains(MODEL, PARAMS, [3343.0, 5e4], own, delta=0.05, dt=0.001,
                                  delay=0.002, noise=0.2, mass_error=0.2)
    assert chosen[0].n == 0.0 and chosen[0].k_switch == (0.0, 0.0)
    assert report[0]["chosen"] == "impedance"
    free = report[0]["free_space"]
    assert all(np.isfinite(b) for b in free["best"]) and np.isfinite(free["ratio"])
