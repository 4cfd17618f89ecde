"""Item 4 of *The controller as it runs*: each design on the digital loop's ``Phi`` beside
the continuous design applied to the same loop, at the thesis's presets, 1 kHz, 0/1/2 ms.

:func:`design_subsection` returns a study-shaped dict (``id``, ``title``, ``status``,
``text``, ``columns``, ``rows``, ``findings``) plus ``points``: one structured fact per
(design, delay) with ``digital`` and ``continuous_applied`` (``spectral_radius``,
``tracking`` and the designed value). The continuous design is computed once per design and
reused for every delay. ``--fast``: the Moore-Penrose rows (rigid, a few seconds); the full
report adds the robust range (its continuous NLP), gamma(n) (flexible) and K_pa (lwr-joint
simulations).
"""

from __future__ import annotations

import math

__all__ = ["design_subsection", "DELAYS", "MP_CASE", "ROBUST_CASE", "GAMMA_CASE",
           "KPA_CASE"]

SAMPLE_TIME = 0.001
DELAYS = (0.0, 0.001, 0.002)
MP_CASE = {"model": "rigid-1dof-pd", "preset": "3.26", "delta": 0.05, "n": 0.5, "k_e": 100.0}
ROBUST_CASE = {"model": "rigid-1dof-pd", "preset": "3.26", "delta": 0.05, "n": 0.5,
               "ke_cap": 1e6, "points": {True: 4, False: 9}}
GAMMA_CASE = {"model": "flexible-1dof-pd", "preset": "5.58", "delta": 0.025, "n": 0.6,
              "k_e": (0.0, 100.0, 1000.0)}
KPA_CASE = {"preset": "6.5", "delta": 0.025, "n": 1.0, "desired": "passive"}


def _side(rho, tracking, **value) -> dict:
    t = None if tracking is None or not math.isfinite(tracking) else float(tracking)
    return {"spectral_radius": float(rho), "tracking": t, **value}


def _mp() -> list[dict]:
    from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain

    c = MP_CASE
    out = []
    for d in DELAYS:
        r = digital_moore_penrose_gain(c["model"], delta=c["delta"], n=c["n"], k_e=c["k_e"],
                                       sample_time=SAMPLE_TIME, delay=d, preset=c["preset"])
        out.append({"design": "moore-penrose", **c, "n": r.n, "delay": d,
                    "digital": _side(r.rho_digital, r.tracking_digital,
                                     K_h=[float(v) for v in r.K_h.ravel()]),
                    "continuous_applied": _side(r.rho_continuous_design,
                                                r.tracking_continuous_design,
                                                K_h=[float(v) for v in r.K_continuous.ravel()]),
                    "rho_continuous_loop": r.rho_continuous_closed})
    return out


def _robust(fast: bool) -> list[dict]:
    from hybrid_opt.design.digital.robust import digital_robust_range
    from hybrid_opt.design.robust import robust_range

    c = ROBUST_CASE
    pts = c["points"][fast]
    cont = robust_range(c["model"], delta=c["delta"], n=[c["n"]], preset=c["preset"],
                        ke_cap=c["ke_cap"], points=pts, executor="serial")
    out = []
    for d in DELAYS:
        r = digital_robust_range(c["model"], delta=c["delta"], n=c["n"],
                                 sample_time=SAMPLE_TIME, delay=d, preset=c["preset"],
                                 ke_cap=c["ke_cap"], points=pts, continuous=cont)
        out.append({"design": "robust", "model": c["model"], "preset": c["preset"],
                    "delta": c["delta"], "n": r.n, "k_e": [0.0, c["ke_cap"]], "delay": d,
                    "digital": _side(r.rho_digital, r.tracking_digital, k_max=r.k_max_digital,
                                     K_h=r.K_h),
                    "continuous_applied": _side(r.rho_continuous_design,
                                                r.tracking_continuous_design,
                                                k_max=r.k_max_continuous_design,
                                                K_h=r.K_continuous),
                    "k_max_continuous_switch_loop": r.k_max_continuous_switch_loop,
                    "k_max_continuous_loop": r.k_max_continuous_loop,
                    "kept_continuous": r.kept_continuous})
    return out


def _gamma() -> list[dict]:
    from hybrid_opt.design.digital.gamma import digital_optimal_gamma
    from hybrid_opt.design.gamma import optimal_gamma

    c = GAMMA_CASE
    cont = optimal_gamma(c["model"], delta=c["delta"], n=[c["n"]], k_e=c["k_e"],
                         preset=c["preset"], executor="serial")
    out = []
    for d in DELAYS:
        r = digital_optimal_gamma(c["model"], delta=c["delta"], n=[c["n"]], k_e=c["k_e"],
                                  sample_time=SAMPLE_TIME, delay=d, preset=c["preset"],
                                  continuous=cont)
        out.append({"design": "gamma", **c, "k_e": list(c["k_e"]), "n": float(r.n[0]),
                    "delay": d,
                    "digital": _side(r.rho_digital[0], r.tracking_digital[0],
                                     gamma=float(r.gamma_digital[0]),
                                     family=r.family[0],
                                     objective=float(r.objective_digital[0]),
                                     feasible=bool(r.feasible[0])),
                    "continuous_applied": _side(r.rho_continuous_design[0],
                                                r.tracking_continuous_design[0],
                                                gamma=float(r.gamma_continuous[0]),
                                                objective=float(
                                                    r.objective_continuous_design[0])),
                    "rho_continuous_loop": float(r.rho_continuous_closed[0])})
    return out


def _kpa() -> list[dict]:
    from hybrid_opt.design.digital.kpa import digital_kpa
    from hybrid_opt.design.kpa import optimal_kpa

    c = KPA_CASE
    cont = optimal_kpa(desired=c["desired"], n=c["n"], delta=c["delta"], preset=c["preset"])
    out = []
    for d in DELAYS:
        r = digital_kpa(desired=c["desired"], n=c["n"], delta=c["delta"], preset=c["preset"],
                        sample_time=SAMPLE_TIME, delay=d, continuous=cont)
        out.append({"design": "kpa", "model": "lwr-joint", **c,
                    "k_e": list(r.environments.values()), "delay": d,
                    "digital": _side(r.digital["spectral_radius"], r.digital["tracking"],
                                     k_pa=r.digital["k_pa"]),
                    "continuous_applied": _side(r.continuous_applied["spectral_radius"],
                                                r.continuous_applied["tracking"],
                                                k_pa=r.continuous_applied["k_pa"])})
    return out


def _value(p: dict, side: str) -> str:
    s = p[side]
    if "gamma" in s:
        on = f" ({s['family']} gains)" if s.get("family") == "continuous" else ""
        return f"gamma {s['gamma']:.3g}{on}, J {s['objective']:.3g}"
    if "k_pa" in s:
        return f"K_pa {s['k_pa']:+.3g}"
    if "k_max" in s:
        return f"k_max {s['k_max']:.3g}"
    return "K_h [" + ", ".join(f"{v:.3g}" for v in s["K_h"]) + "]"


def _t(v) -> str:
    return "diverges" if v is None else f"{v:.3g}"


def design_subsection(fast: bool) -> dict:
    """The design rows (module doc); a design that fails is one finding, not a lost
    section."""
    points, failed = [], []
    steps = [("moore-penrose", _mp)]
    if not fast:
        steps += [("robust", lambda: _robust(fast)), ("gamma", _gamma), ("kpa", _kpa)]
    for name, step in steps:
        try:
            points += step()
        except Exception as exc:  # noqa: BLE001 - one failed design must not lose the rest
            failed.append(f"{name}: {type(exc).__name__}: {exc}")
    rows = [[p["design"], p["model"], f"{p['delay'] * 1e3:g}", _value(p, "digital"),
             f"{p['digital']['spectral_radius']:.4g}", _t(p["digital"]["tracking"]),
             _value(p, "continuous_applied"),
             f"{p['continuous_applied']['spectral_radius']:.4g}",
             _t(p["continuous_applied"]["tracking"])] for p in points]
    findings = [f"Design on the digital loop ({p['design']}, {p['model']}, 1 kHz, "
                f"{p['delay'] * 1e3:g} ms): the continuous design applied to Phi has rho "
                f"{p['continuous_applied']['spectral_radius']:.3g} (unstable), the design on "
                f"Phi {p['digital']['spectral_radius']:.3g}."
                for p in points if p["continuous_applied"]["spectral_radius"] >= 1
                > p["digital"]["spectral_radius"]]
    findings += [f"Design on the digital loop ({p['design']}, {p['model']}, 1 kHz, "
                 f"{p['delay'] * 1e3:g} ms): no {p['design']} design on Phi is stable - the "
                 f"best reaches rho {p['digital']['spectral_radius']:.3g} (the continuous "
                 f"design applied: {p['continuous_applied']['spectral_radius']:.3g})."
                 for p in points if p["digital"]["spectral_radius"] >= 1]
    findings += [f"Design on the digital loop failed: {f}" for f in failed]
    text = ("Each design computed on Phi (the gain the controller applies at its reset "
            "sample to the delayed measurements) beside the continuous design applied to the "
            "same digital loop, at T_s = 1 ms with 0, 1 and 2 ms delay. Moore-Penrose: "
            f"{MP_CASE['model']} preset {MP_CASE['preset']}, delta {MP_CASE['delta']:g} s, n "
            f"{MP_CASE['n']:g}, k_e {MP_CASE['k_e']:g} N/m; tracking = one-period error "
            "relative to the desired map.")
    if not fast:
        text += (" Robust: the widest [0, k_max] (N/m, cap "
                 f"{ROBUST_CASE['ke_cap']:g}) of one gain, rho = the largest rho(Phi) on [0, "
                 "k_max of the digital design], tracking at k_e = 0; the continuous gain in "
                 "the switch form it is applied in (3.94), both columns on Phi (its range on "
                 "A_dis in the same form is the point's k_max_continuous_switch_loop)."
                 f" gamma(n): {GAMMA_CASE['model']} preset {GAMMA_CASE['preset']}, delta "
                 f"{GAMMA_CASE['delta']:g} s, n {GAMMA_CASE['n']:g}, rho the largest over k_e "
                 "= 0, 100, 1000 N/m, J the design's objective on Phi (tracking + gain penalty), "
                 "minimised over the line of the Moore-Penrose gains on Phi and the line of "
                 "the continuous gains at the reset sample (it holds the continuous design: "
                 "'(continuous gains)' where the optimum lies there), tracking its tracking "
                 "term. K_pa: "
                 "lwr-joint preset 6.5, n = 1; rho the largest rho(Phi) over soft and hard "
                 "bilateral contact, tracking the simulated J with the 1 kHz, delayed "
                 "controller (diverges: a run diverged).")
    else:
        text += " --fast: the robust, gamma(n) and K_pa rows are in the full report."
    text += (" Rerun: hybrid-opt design MODEL --method moore-penrose|gamma|kpa|robust "
             "--sample-time 0.001 --delay 0.002 --json.")
    return {"id": "digital-design", "title": "Designs on the digital loop", "status": "ok",
            "text": text,
            "columns": ["design", "model", "delay (ms)", "on Phi", "rho(Phi)", "tracking",
                        "continuous design", "rho(Phi)", "tracking"],
            "rows": rows, "points": points, "findings": findings}
