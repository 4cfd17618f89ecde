"""The report study *Adaptive hybrid control* (issue 13): the thesis's future work, run.

:func:`adaptive_study` (one of :data:`hybrid_opt.report.studies.STUDIES`) computes, with
the package's API and nothing typed in:

1. estimator convergence (:func:`hybrid_opt.adaptive.estimator_study.convergence_table`,
   plant-free contact signals, seeded noise and delay): detection and convergence time,
   bias, 99th-percentile error;
2. the gain schedule of ``rigid-1dof-pd`` over ``k_e`` in [0, 1e4] N/m
   (:func:`hybrid_opt.adaptive.schedule.design_schedule`, continuous map, with
   :func:`~hybrid_opt.adaptive.schedule.certify_schedule`: common certificate, dwell time or
   none) by the continuous-map rule (``choose="map"``) and the default table, each cell's
   gains chosen on the 1 kHz sampled loop (:func:`hybrid_opt.adaptive.tune.select_gains`);
3. the scenarios (:func:`hybrid_opt.adaptive.compare.compare_scenario` on
   :func:`~hybrid_opt.adaptive.compare.default_profiles`: a layered surface and a surface
   whose stiffness steps in time, free -> soft -> hard -> release), force noise 0.1 N and
   ``m_hat`` 10 % high: impedance, admittance, every fixed-n hybrid of the table and the
   scheduled hybrid with the RLS estimator, and the scenario figure
   (:func:`hybrid_opt.figures.scenarios.scenario_figure`);
4. the scenario library (:mod:`hybrid_opt.adaptive.scenarios`) at preset 3.26 with a
   schedule designed for a 1 ms delay: scheduled RMS, the best fixed controller of the same
   table, their ratio and impedance's, as rows and a figure
   (:func:`hybrid_opt.figures.scenarios.library_figure`).

``--fast`` uses a 2-cell table with ``n`` in {0.2, 1}, fewer estimator rows, 1.2 s
scenarios and three library scenarios with a 2-cell schedule.
"""

from __future__ import annotations

import math
from pathlib import Path

from hybrid_opt.figures import save_figure

__all__ = ["adaptive_study", "SETTINGS"]

#: per mode (fast?): table cells, n grid, cell points, scenario duration, estimator rows
SETTINGS = {
    True: {"cells": 2, "n_grid": (0.2, 1.0), "cell_points": 3, "duration": 1.2,
           "k_e": (1000.0,), "noise": ((0.1, 1e-5), (0.5, 1e-4)), "delays": ((0, 0), (2, 2)),
           "methods": ("rls-affine", "kalman"), "seeds": 1, "lib_cells": 2,
           "library": ("steps", "wall", "sponge")},
    False: {"cells": 4, "n_grid": (0.2, 0.4, 0.6, 0.8, 1.0), "cell_points": 5,
            "duration": 1.5, "k_e": (1000.0, 5000.0), "noise": ((0.1, 1e-5), (0.5, 1e-4)),
            "delays": ((0, 0), (2, 2)), "methods": ("rls-affine", "rls-rate", "kalman"),
            "seeds": 3, "lib_cells": 8, "library": None},
}
MODEL = "rigid-1dof-pd"
#: the scenario library's schedule: preset, k_e range, the delay it is designed for
LIB_PRESET = "3.26"
LIB_KE_RANGE = (0.0, 5e4)
LIB_DELAY = 0.001
KE_RANGE = (0.0, 1e4)
DELTA = 0.05
NOISE = 0.1
M_HAT = 1.1


def _g(v, fmt: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    v = float(v)
    return "-" if math.isnan(v) else ("inf" if math.isinf(v) else format(v, fmt))


def _certificate_text(s) -> str:
    c = s.certificate or {}
    kind = c.get("kind")
    nom = c.get("nominal") or {}
    if kind == "common":
        head = "a common quadratic certificate holds (arbitrary switching, no dwell time)"
    elif kind == "dwell":
        head = f"no common certificate; dwell time {s.dwell_periods} periods"
    else:
        head = "neither a common certificate nor a dwell time was found"
    held = ("common" if nom.get("certified") else
            f"dwell {nom['dwell_periods']}" if nom.get("dwell_periods") else "none")
    return f"{head} with the estimator's {100 * s.ke_error:g} % error (nominal: {held})"


def adaptive_study(out_dir: Path, fast: bool) -> dict:
    """The study of the module doc: ``id``, ``title``, ``text``, ``columns``, ``rows``,
    ``figure``, ``findings`` and the structured ``facts``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Directory the study's figure is written to.
    fast : bool
        The reduced settings of ``reproduce --fast`` (fewer cells, seeds, shorter runs).
    """
    from hybrid_opt.adaptive.compare import compare_scenario, default_profiles
    from hybrid_opt.adaptive.estimator_study import convergence_table
    from hybrid_opt.adaptive.profile import parse_profile
    from hybrid_opt.adaptive.scenarios import ratio_row, run_library
    from hybrid_opt.adaptive.schedule import design_schedule
    from hybrid_opt.figures.scenarios import scenario_figure

    st = SETTINGS[fast]
    conv = convergence_table(k_e=st["k_e"], source="synthetic", methods=st["methods"],
                             noise=st["noise"], delays=st["delays"], seeds=st["seeds"])
    sched = design_schedule(MODEL, ke_range=KE_RANGE, cells=st["cells"], delta=DELTA,
                            n_grid=st["n_grid"], cell_points=st["cell_points"], certify=True,
                            choose="map")
    tuned = design_schedule(MODEL, ke_range=KE_RANGE, cells=st["cells"], delta=DELTA,
                            n_grid=st["n_grid"], cell_points=st["cell_points"], certify=False,
                            sample_time=0.001, noise=NOISE)
    tune_report = [{"rms": c.tracking} for c in tuned.cells]
    cmps = {name: compare_scenario(MODEL, parse_profile(prof), tuned, duration=st["duration"],
                                   noise=NOISE, m_hat=M_HAT)
            for name, prof in default_profiles().items()}
    rows = []
    for r in conv:
        rows.append(["estimator", f"{r['method']}, k_e {r['k_e']:g}",
                     f"noise {r['noise_f']:g} N, delay {r['delay_x']}/{r['delay_f']} samples",
                     f"detect {_g(r['detect_s'] * 1e3)} ms", f"converge "
                     f"{_g(r['converge_s'] * 1e3)} ms", f"bias {_g(100 * r['bias'])} %",
                     f"p99 {_g(100 * r['p99'])} %"])
    for j, (c, t) in enumerate(zip(sched.cells, tuned.cells, strict=True)):
        rows.append(["schedule", f"cell {j}: k_e {c.ke_lo:.4g}-{c.ke_hi:.4g}",
                     f"n designed {c.n:g} (J {_g(c.tracking)})", f"n tuned {t.n:g}",
                     f"K_switch {', '.join(f'{v:.4g}' for v in t.k_switch)}",
                     f"sampled rms {_g(tune_report[j]['rms'])}", f"rho {_g(c.rho_max)}"])
    facts = {"certificate": {"certified": sched.certified, "dwell_periods": sched.dwell_periods,
                             "kind": (sched.certificate or {}).get("kind")},
             "scenarios": {}, "convergence": conv}
    findings = []
    for name, cmp in cmps.items():
        for row in cmp.rows():
            rows.append([f"scenario {name}", row["label"], f"rms {_g(row['rms'])}",
                         f"peak F {_g(row['peak_force'], '.4g')} N",
                         f"steady {_g(row['steady_error'])}",
                         f"detect {_g(row['detect_time'] * 1e3)} ms",
                         f"stable {_g(row['stable'])}"])
        sch, best = cmp.run("scheduled"), cmp.best_fixed()
        facts["scenarios"][name] = {"rows": cmp.rows(), "best_fixed": None if best is None
                                    else best.label}
        rr = ratio_row(name, cmp)
        if math.isfinite(rr["best_fixed"]):
            verdict = "within 5 % of" if rr["ratio"] <= 1.05 else "worse than"
            findings.append(
                f"Scenario {name} ({MODEL}, noise {NOISE:g} N, m_hat {M_HAT:g} m): the "
                f"scheduled hybrid with the RLS estimator tracks the desired impedance "
                f"{verdict} the best controller of its table ({rr['best_label']}): RMS "
                f"{rr['scheduled']:.3g} against {rr['best_fixed']:.3g}; contact detected "
                f"after {sch.metrics['detect_time'] * 1e3:.3g} ms.")
    # the scenario library (issue 20): preset 3.26 (K_p = 1e4, stable with a delay), one
    # schedule designed for the library's middle delay, every scenario with --compare
    lib_sched = design_schedule(MODEL, ke_range=LIB_KE_RANGE, cells=st["lib_cells"],
                                delta=DELTA, n_grid=st["n_grid"], certify=False,
                                sample_time=0.001, delay=LIB_DELAY, preset=LIB_PRESET)
    lib = [r for r, _ in run_library(MODEL, lib_sched, st["library"])]
    for r in lib:
        rows.append(["library", r["scenario"], f"scheduled {_g(r['scheduled'])}",
                     f"best fixed {_g(r['best_fixed'])} ({r['best_label']})",
                     f"ratio {_g(r['ratio'])}", f"impedance {_g(r['impedance'])}",
                     f"stable {_g(r['stable'])}"])
    wins = sum(r["ratio"] <= 1.05 and r["scheduled"] <= r["impedance"] for r in lib)
    facts["library"] = {"rows": lib, "wins": wins, "schedule_cells": [
        {"n": c.n, "origin": c.origin} for c in lib_sched.cells]}
    findings.append(
        f"Scenario library ({LIB_PRESET}, a {len(lib_sched.cells)}-cell schedule designed "
        f"for a {LIB_DELAY * 1e3:g} ms delay): the scheduled controller is within 5 % of the "
        f"best fixed controller of its --compare table and not worse than impedance in "
        f"{wins} of {len(lib)} scenarios.")
    moved = [(j, c.n, t.n) for j, (c, t) in enumerate(zip(sched.cells, tuned.cells,
                                                           strict=True)) if c.n != t.n]
    if moved:
        findings.append(
            "The schedule's n chosen by the continuous-map tracking J is not the best on the "
            "1 kHz sampled loop: " + "; ".join(f"cell {j} n {a:g} -> {b:g}" for j, a, b
                                                in moved)
            + " (chosen by sampled impacts, hybrid_opt.adaptive.tune, the default).")
    findings.append(f"Certificate of the {len(sched.cells)}-cell schedule: "
                    f"{_certificate_text(sched)}.")
    fig = scenario_figure(list(cmps.values()),
                          titles=[f"{name} profile, noise {NOISE:g} N, m_hat {M_HAT:g}"
                                  for name in cmps], library=lib,
                          library_title=f"scenario library, {MODEL} at {LIB_PRESET}: "
                                        "scheduled vs the best fixed controller")
    name = "study-adaptive.png"
    save_figure(fig, out_dir / name)
    text = (f"{MODEL} at its defaults, delta = {DELTA * 1e3:g} ms, 1 kHz sampling. Rows "
            "'estimator': RLS / Kalman on plant-free contact signals (hybrid_opt.adaptive."
            "estimator_study, seeded). Rows 'schedule': the table over k_e in "
            f"[{KE_RANGE[0]:g}, {KE_RANGE[1]:g}] N/m ({len(sched.cells)} cells; "
            f"{_certificate_text(sched)}) by the continuous-map J, and the default design "
            "choosing each cell's gains by sampled impacts at both cell ends (the free-space "
            "designs, the previous cell's gains and impedance control candidates). Rows "
            "'scenario': the layered surface and the time-stepped one (free, soft 300 N/m, "
            f"hard 8000 N/m, release), noise {NOISE:g} N, m_hat {M_HAT:g}; rms of x - "
            "x_ideal (m), peak force in the first 0.1 s of contact. Rerun: hybrid-opt design "
            f"{MODEL} --method schedule --ke-range 0:10000 --cells {len(sched.cells)} "
            f"--sample-time 0.001 --json s.json; hybrid-opt simulate {MODEL} --controller "
            "scheduled --schedule s.json --profile PROFILE --noise 0.1 --m-hat 1.1 --compare.")
    return {"id": "adaptive", "title": "Adaptive hybrid control: estimation, schedule, "
            "scenarios", "text": text, "figure": name,
            "columns": ["part", "case", "a", "b", "c", "d", "e"], "rows": rows,
            "findings": findings, "facts": facts}
