"""The report section *The controller as it runs*: the thesis's claims on the digital loop.

:func:`digital_section` returns a dict shaped like a design study (``id``, ``title``,
``text``, ``columns``, ``rows``, ``figure``, ``findings``, ``status``) plus ``points``:
the structured facts per thesis simulation figure of 2.8 and 5.1.6 (2 ms sensor delay in
the thesis), computed with :func:`hybrid_opt.analysis.margins.margins` at 1 kHz; and ``claims``:
the digital stability figures' structured ``findings``; ``designs``: each design on the
digital loop beside the continuous one (:mod:`hybrid_opt.report.digital_designs`). One
figure that the thesis's setting cannot reproduce is redrawn with
:func:`hybrid_opt.figures.simulation.redraw` at a ``K_p`` inside the largest
stable gain at 2 ms. Every number is computed here; nothing is parsed from captions.
"""

from __future__ import annotations

from pathlib import Path

from hybrid_opt.analysis.margins import margins
from hybrid_opt.report.digital_designs import design_subsection

__all__ = ["digital_section", "mass_sentence", "CONVENTION", "POINTS", "SAMPLE_TIME",
           "THESIS_DELAY", "KP_RANGE"]

SAMPLE_TIME = 0.001
THESIS_DELAY = 0.002
DELTA = 0.05
#: K_p search range of the margins (N/m)
KP_RANGE = (10.0, 1e7)
#: (figures, model, preset, n, k_e) of the delayed simulation figures (Figs 2.8, 2.12 run
#: the n of 2.5-2.7 and more; their rows are those n)
POINTS = (
    (("2.5", "2.8"), "rigid-1dof", "2.34", 0.9, 100.0),
    (("2.6", "2.8"), "rigid-1dof", "2.34", 0.1, 100.0),
    (("2.7", "2.8"), "rigid-1dof", "2.34", 0.5, 100.0),
    (("2.9", "2.12"), "rigid-1dof", "2.34", 0.9, 1000.0),
    (("2.10", "2.12"), "rigid-1dof", "2.34", 0.1, 1000.0),
    (("2.11", "2.12"), "rigid-1dof", "2.34", 0.5, 1000.0),
    (("5.3",), "flexible-1dof", "5.58", 0.1, 100.0),
    (("5.4",), "flexible-1dof", "5.58", 0.5, 100.0),
    (("5.5",), "flexible-1dof", "5.58", 0.9, 100.0),
    (("5.6",), "flexible-1dof", "5.58", 0.1, 1000.0),
    (("5.7",), "flexible-1dof", "5.58", 0.5, 1000.0),
    (("5.8",), "flexible-1dof", "5.58", 0.9, 1000.0),
)
#: the figure redrawn at the largest stable K_p (times :data:`REDRAW_FACTOR`)
REDRAW, REDRAW_FACTOR = "2.7", 0.8

#: the convention of :mod:`hybrid_opt.digital.lifted` (its module docstring), for the reader
CONVENTION = (
    "Convention of the digital loop (hybrid_opt.digital.lifted): samples t_k = k T_s, a period "
    "delta = P T_s starts at a sample; its first P - P_a samples are impedance, its last "
    "P_a = round(n P) admittance (maps use this whole-sample n). At each sample the "
    "controller measures position, velocity and the contact force F_ext = -k_e (x - x_rest); "
    "all three are delayed by d whole samples (it uses y_(k-d)). At the first admittance "
    "sample of each period the reference (x_d, xdot_d) is reset from the delayed "
    "measurements by the model's continuity conditions (admittance command = impedance "
    "command; for rigid-1dof and flexible-1dof also its rate, with the force rate "
    "-k_e xdot_(k-d) from the true k_e; for the PD, measured and lwr-joint models the free "
    "input is xdot_d = K_h X_i + K_pa F). The sample's law on y_(k-d) gives the command u_k; "
    "u_k and the force reading F_(k-d) are held over the sample (zero-order hold); the plant "
    "advances exactly under the held u_k; in admittance samples the reference ODE advances "
    "exactly under the held force, in impedance samples the reference is held. Phi = "
    "A_adm^(P_a - 1) R A_imp^(P - P_a); the loop is stable iff rho(Phi) < 1."
)


def mass_sentence(points) -> str:
    """What the linear analysis assumes of the mass estimate: ``m_hat / m`` of each
    (model, preset) in ``points`` (dicts with ``model`` and ``preset``), from the resolved
    parameters (:func:`symbolic.numeric.resolve`; a preset that prints no ``m_hat`` gets
    the derived ``m_hat = m``), and what the analysis leaves out.

    Parameters
    ----------
    points : iterable of dict
        The table's rows, each with ``"model"`` and ``"preset"``.

    Returns
    -------
    str
        One sentence for the section's text.
    """
    from symbolic.models import get_spec
    from symbolic.numeric import resolve

    parts = []
    for model, preset in dict.fromkeys((p["model"], p["preset"]) for p in points):
        v = resolve(get_spec(model), preset)
        ratio = float(v["m_hat"]) / float(v["m"])
        parts.append(f"{model} at {preset}: m_hat = m" if ratio == 1.0 else
                     f"{model} at {preset}: m_hat = {ratio:.3g} m, the thesis's "
                     f"{ratio:.0%} estimate")
    return ("The linear analysis uses each preset's mass estimate (" + "; ".join(parts)
            + ") but neither noise nor friction (the thesis's simulations add noise and, in "
            "chapter 5, friction).")


def _f(v, fmt: str = ".3g") -> str:
    return "-" if v is None else format(float(v), fmt)


def _point(figs, model, preset, n, k_e, fast: bool) -> dict:
    m = margins(model, delta=DELTA, n=n, k_e=k_e, sample_time=SAMPLE_TIME, delay=THESIS_DELAY,
                preset=preset, max_delay=0.005 if fast else 0.010,
                kp_points_per_decade=10 if fast else 40, kp_range=KP_RANGE)
    return {"figures": list(figs), "model": model, "preset": preset, "n": m.n, "k_e": k_e,
            "k_p": m.k_p, "sample_time": SAMPLE_TIME, "delay": THESIS_DELAY,
            "continuous_spectral_radius": m.continuous_spectral_radius,
            "sampled_spectral_radius": m.sampled_spectral_radius,
            "reproducible": bool(m.sampled_spectral_radius < 1),
            "critical_delay": m.critical_delay, "critical_delay_capped": m.delay_capped,
            "largest_stable_k_p": m.critical_gain if m.sampled_spectral_radius >= 1
            else m.largest_stable_gain,
            # the search ends at kp_range[1]: a gain stable up to there is a lower bound
            "largest_stable_k_p_capped": m.sampled_spectral_radius < 1
            and m.largest_stable_gain is not None
            and m.largest_stable_gain >= m.kp_range[1] * (1 - 1e-12),
            "kp_range": list(m.kp_range)}


def _verdict(p: dict) -> str:
    if p["reproducible"]:
        return "stable at the thesis setting"
    if p["largest_stable_k_p"] is not None:
        return f"reproducible for K_p <= {p['largest_stable_k_p']:.3g} N/m at 2 ms"
    if p["continuous_spectral_radius"] >= 1:
        return "unstable even in continuous time"
    return f"no stable K_p in [{KP_RANGE[0]:g}, {KP_RANGE[1]:g}] N/m at 2 ms"


def digital_section(out_dir: Path, fast: bool, figures: list[dict] | None = None) -> dict:
    """The section *The controller as it runs* (module doc).

    Parameters
    ----------
    out_dir : Path
        Report folder; the redrawn figure is written there.
    fast : bool
        Coarser margin searches and the figures' fast mode.
    figures : list of dict, optional
        The report's figure entries; those of kind ``"digital"`` give ``claims``.

    Returns
    -------
    dict
    """
    from hybrid_opt.figures.simulation import redraw

    # --fast: the rigid rows only (the flexible loop's compile alone costs ~10 s)
    points = [_point(*pt, fast) for pt in POINTS if not (fast and pt[1] != "rigid-1dof")]
    rows = [[", ".join(p["figures"]), p["model"], f"{p['n']:g}", f"{p['k_e']:g}",
             _f(p["continuous_spectral_radius"]), _f(p["sampled_spectral_radius"]),
             "none" if p["critical_delay"] is None else
             (">= " if p["critical_delay_capped"] else "") + f"{p['critical_delay'] * 1e3:.0f}",
             (">= " if p["largest_stable_k_p_capped"] else "") + _f(p["largest_stable_k_p"]),
             _verdict(p)] for p in points]
    claims = [{"figure": f["number"], **(f.get("findings") or {})} for f in figures or ()
              if f.get("kind") == "digital" and f.get("status") == "ok"]
    target = next(p for p in points if REDRAW in p["figures"])
    figure, redrawn = None, None
    if not target["reproducible"] and target["largest_stable_k_p"]:
        kp = REDRAW_FACTOR * target["largest_stable_k_p"]
        name = f"digital-fig-{REDRAW}.png"
        res = redraw(REDRAW, out_dir / name, fast=fast, overrides={"K_p": kp})
        figure = name
        runs = res["facts"]["runs"]
        redrawn = {"figure": REDRAW, "k_p": kp, "path": name,
                   "diverged": [k for k, v in runs.items() if v.get("diverged_at") is not None]}
    findings = []
    bad = [p for p in points if not p["reproducible"]]
    if bad:
        findings.append(
            "At 1 kHz with the thesis's 2 ms sensor delay the linear digital loop is unstable "
            "for Figs " + ", ".join(sorted({f for p in bad for f in p["figures"]},
                                           key=lambda s: tuple(map(int, s.split(".")))))
            + " (rho(Phi) up to " + f"{max(p['sampled_spectral_radius'] for p in bad):.3g}"
            + "), although the continuous analysis calls the rigid points stable.")
    text = (CONVENTION + " " + mass_sentence(points) + " Table: per delayed simulation "
            "figure of the thesis (K_p of the preset, delta = 50 ms, T_s = 1 ms, delay 2 ms) "
            "the continuous rho(A_dis), rho(Phi), the critical delay (largest stable delay at "
            "the preset gain, ms) and the largest stable K_p at 2 ms "
            "(hybrid_opt.analysis.margins; K_d follows K_p by the model's rule; '>=' where "
            "K_p is stable up to the end of the search range "
            f"[{KP_RANGE[0]:g}, {KP_RANGE[1]:g}] N/m)."
            + (" --fast: chapter-5 rows omitted (full report has them)." if fast else "")
            + " Rerun one row: hybrid-opt margins rigid-1dof --preset 2.34 --delta 0.05 "
            "--n 0.5 --ke 100 --sample-time 0.001 --delay 0.002.")
    if redrawn:
        text += (f" The figure: Fig. {REDRAW} redrawn with the thesis's simulation settings "
                 f"(2 ms delay, noise, 80 % mass) at K_p = {redrawn['k_p']:.3g} N/m "
                 f"({REDRAW_FACTOR:g} x the largest stable K_p at 2 ms); diverging runs: "
                 + (", ".join(redrawn["diverged"]) or "none") + ".")
    for c in claims:
        text += f" Fig. {c['figure']}: {c.get('measured', '')}"
    designs = design_subsection(fast)  # item 4: the designs on Phi
    return {"id": "digital", "title": "The controller as it runs", "status": "ok",
            "text": text, "figure": figure, "designs": designs,
            "columns": ["figures", "model", "n", "k_e (N/m)", "rho continuous",
                        "rho(Phi) 1 kHz, 2 ms", "critical delay (ms)",
                        "largest stable K_p at 2 ms (N/m)", "verdict"],
            "rows": rows, "points": points, "claims": claims, "redrawn": redrawn,
            "findings": findings}
