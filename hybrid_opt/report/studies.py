"""The design studies of the ``reproduce`` report: results beyond the thesis's figures.

Each study is a function ``study(out_dir, fast) -> dict`` with keys ``id``, ``title``,
``text`` (what was computed and how to rerun it), ``columns`` and ``rows`` (a table of
strings), optionally ``figure`` (a file name in ``out_dir``, written atomically) and
``findings`` (sentences for the report's disagreement section).  :func:`studies_section`
runs them in order; a study that raises is reported as failed, the others still run.

Every number comes from a call of the package's API made here, never from the thesis text.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from hybrid_opt.figures import save_figure

__all__ = ["STUDIES", "studies_section"]


def _save(fig, out_dir: Path, name: str) -> str:
    """Write a study's figure to ``out_dir/name``; its file name."""
    save_figure(fig, out_dir / name)
    return name


def _f(v: float, fmt: str = ".4g") -> str:
    return format(float(v), fmt)


# ---------------------------------------------------------------- gamma(n), (5.111)
GAMMA_N = {False: np.round(np.linspace(0.1, 1.0, 10), 10), True: np.array([0.1, 0.3, 0.5,
                                                                          0.7, 1.0])}


def gamma_study(out_dir: Path, fast: bool) -> dict:
    """Optimal weight gamma(n) of (5.111) against the thesis's (1 - n)^2 of (6.21)."""
    from hybrid_opt.design import optimal_gamma
    from hybrid_opt.figures.designs import gamma_figure

    r = optimal_gamma(n=GAMMA_N[fast])
    rows = [[_f(n, "g"), _f(g), _f(j), _f(r.spectral_radius[i]), _f(gt), _f(jt),
             _f(r.spectral_radius_thesis[i]), _f(100 * (1 - j / jt), ".1f")]
            for i, (n, g, j, gt, jt) in enumerate(zip(r.n, r.gamma, r.objective,
                                                     r.gamma_thesis, r.objective_thesis_gamma,
                                                     strict=True))]
    name = _save(gamma_figure(r), out_dir, "study-gamma.png")
    unstable = [f"n = {n:g} (rho = {rho:.3g})" for n, rho in zip(r.n, r.spectral_radius_thesis,
                                                                 strict=True) if rho >= 1]
    findings = []
    if unstable:
        findings.append("With the thesis's gamma = (1 - n)^2 (6.21) the one-period map of "
                        f"{r.model} (delta = {r.delta * 1e3:g} ms) is unstable at "
                        + ", ".join(unstable) + "; the optimal gamma keeps rho <= "
                        f"{1 - r.settings['margin']:g}.")
    sim_rows = _gamma_simulations(r, GAMMA_SIM_N[fast])
    text = (f"{r.model}, default parameters, delta = {r.delta * 1e3:g} ms, J summed over k_e = "
            + ", ".join(f"{k:g}" for k in r.k_e) + f" N/m, {r.settings['periods']} periods, gain "
            f"penalty {r.settings['weight']:g}; constraint rho <= 1 - {r.settings['margin']:g}. "
            "Rerun: hybrid-opt design flexible-1dof-pd --method gamma. The rows marked (sim) "
            "simulate the hybrid loop (continuous-time laws, 1 s step from rest, the combined "
            "gain as the switch-time gain of (3.94)) and give the RMS of x - x_ideal for the "
            "optimal gamma (J opt column) and for (1 - n)^2 (J thesis column).")
    return {"id": "gamma", "title": "Optimal weight gamma(n) of (5.111) against (1 - n)^2",
            "text": text, "figure": name,
            "columns": ["n", "gamma opt", "J opt", "rho opt", "(1-n)^2", "J thesis",
                        "rho thesis", "J lower by %"],
            "rows": rows + sim_rows, "findings": findings}


#: n of the simulated comparison of the gamma study (full report, --fast)
GAMMA_SIM_N = {False: (0.3, 0.5, 0.7, 1.0), True: (0.5, 1.0)}
GAMMA_SIM_KE = (0.0, 1000.0)


def _gamma_simulations(r, ns) -> list[list[str]]:
    """Rows: RMS of x - x_ideal in simulation, optimal gamma against (1 - n)^2.

    The hybrid controller with the combined gain (5.111) as the switch-time gain (3.94),
    laws evaluated in continuous time (``sample_time=0``): at the default parameters the
    admittance loop's fastest eigenvalue (about -1e4 1/s) makes a 1-2 kHz zero-order hold
    unstable by itself, whatever gamma.
    """
    from hybrid_opt.design import moore_penrose_gain
    from hybrid_opt.simulate import simulate
    from symbolic.errors import HybridOptError

    rows = []
    for n in ns:
        i = int(np.argmin(np.abs(r.n - n)))
        if abs(r.n[i] - n) > 1e-9:
            continue
        cells = {}
        for label, g in (("opt", r.gamma[i]), ("thesis", r.gamma_thesis[i])):
            for ke in GAMMA_SIM_KE:
                mp = moore_penrose_gain(r.model, delta=r.delta, n=float(n), k_e=float(ke),
                                        desired="combined", gamma=float(g))
                try:
                    run = simulate(r.model, controller="hybrid", n=float(n), delta=r.delta,
                                   k_e=ke, duration=1.0, dt=0.0005, sample_time=0.0,
                                   k_h=mp.K_switch)
                    cells[label, ke] = _f(run.metrics["rms_vs_ideal"])
                except HybridOptError as exc:
                    at = str(exc).split(" at t = ")[-1].split(" ")[0] if " at t = " in str(
                        exc) else "?"
                    cells[label, ke] = f"diverges at {at} s"
        rows.append([f"{n:g} (sim)", "RMS vs ideal, k_e = " + " / ".join(
            f"{k:g}" for k in GAMMA_SIM_KE) + ":", " / ".join(cells["opt", k]
                                                         for k in GAMMA_SIM_KE),
                     "", "", "", " / ".join(cells["thesis", k] for k in GAMMA_SIM_KE), ""])
    return rows


# ---------------------------------------------------------------- Lyapunov certificates
LYAP_CASE = {"model": "rigid-1dof-pd", "preset": "3.26", "delta": 0.05, "n": 0.5,
             "gain": "moore-penrose"}
LYAP_POINTS = (100.0, 1e3, 3e4)
LYAP_RANGES = ((0.0, 500.0), (0.0, 1e3))


def lyapunov_study(out_dir: Path, fast: bool) -> dict:
    """Point and common quadratic certificates (Theorem 2) for rigid-1dof-pd at 3.26."""
    from hybrid_opt.design import lyapunov_certificate

    c = LYAP_CASE
    rows = []
    for ke in LYAP_POINTS:
        r = lyapunov_certificate(c["model"], delta=c["delta"], n=c["n"], k_e=ke,
                                 preset=c["preset"], gain=c["gain"])
        rows.append([f"{ke:g}", "point", _f(r["spectral_radius"]),
                     "yes" if r["certified"] else "no", _f(r["margin"]) if r["margin"]
                     is not None else "-"])
    for lo, hi in LYAP_RANGES:
        r = lyapunov_certificate(c["model"], delta=c["delta"], n=c["n"], k_e=(lo, hi),
                                 preset=c["preset"], gain=c["gain"])
        rows.append([f"[{lo:g}, {hi:g}]", f"common P, {len(r['k_e'])} grid values",
                     _f(r["spectral_radius_max"]), "yes" if r["certified"] else "no",
                     _f(r["margin"]) if r["margin"] is not None else "-"])
    text = (f"{c['model']}, preset {c['preset']}, delta = {c['delta'] * 1e3:g} ms, n = "
            f"{c['n']:g}, closed loop A_dis + B_dis K_h with the Moore-Penrose K_h (3.58). A "
            "certificate P > 0 with A^T P A - P < 0 is solved as an SDP (cvxpy) and accepted only "
            "if numpy's eigenvalues pass with a margin; a common P over a k_e range also "
            "certifies arbitrary switching of k_e between periods. Rerun: hybrid-opt design "
            "rigid-1dof-pd --preset 3.26 --method lyapunov --n 0.5 --ke-range 0:1000 "
            "--gain moore-penrose.")
    return {"id": "lyapunov", "title": "Lyapunov certificates (Theorem 2)", "text": text,
            "columns": ["k_e (N/m)", "kind", "max rho", "certified", "margin"], "rows": rows,
            "findings": []}


# ---------------------------------------------------------------- K_pa, (6.20)
def kpa_study(out_dir: Path, fast: bool) -> dict:
    """K_pa of (6.20) by a bounded search on simulated soft and hard contact (lwr-joint)."""
    from hybrid_opt.design.kpa import optimal_kpa
    from hybrid_opt.figures.designs import plot_kpa

    rows, findings, figure = [], [], None
    for desired in ("passive",) if fast else ("passive", "combined"):
        r = optimal_kpa(desired=desired)
        if figure is None:
            figure = "study-kpa.png"
            plot_kpa(r, out_dir / figure)

        def row(label, d, desired=desired):
            return [desired, label, _f(d["k_pa"], "+.4g"), _f(d["objective"]),
                    _f(d["rms_deg"]["soft"]), _f(d["rms_deg"]["hard"])]

        rows.append(row("optimum (bounded search)", {"k_pa": r.k_pa, "objective": r.objective,
                                                     "rms_deg": r.rms_deg}))
        rows.append(row("kernel constant-force gain (6.20)", r.model))
        rows += [row("thesis sweep value", t) for t in r.thesis]
        best = min(r.thesis, key=lambda t: t["objective"])
        if r.objective < best["objective"]:
            findings.append(
                f"K_pa (desired {desired}): the optimum {r.k_pa:+.4g} gives J = "
                f"{r.objective:.4g}, below the best value of the thesis's hand sweep "
                f"({best['k_pa']:+.4g}, J = {best['objective']:.4g}) and far below its "
                f"constant-force kernel gain ({r.model['k_pa']:+.4g}, J = "
                f"{r.model['objective']:.4g}).")
    env = ", ".join(f"{k} {v:g} Nm/rad" for k, v in r.environments.items())
    text = ("lwr-joint, preset 6.5, n = 1, delta = 25 ms: a 10 degree step into a unilateral "
            f"surface ({env}); J is the root mean square over the two contacts of the RMS "
            "deviation of q from the desired impedance, relative to its static penetration. "
            "Rerun: hybrid-opt design lwr-joint --method kpa --plot kpa.png "
            "[--export-c DIR].")
    return {"id": "kpa", "title": "Measured-force reset gain K_pa (6.20)", "text": text,
            "figure": figure, "columns": ["desired", "K_pa from", "K_pa", "J", "RMS soft (deg)",
                                          "RMS hard (deg)"], "rows": rows,
            "findings": findings}


# ---------------------------------------------------------------- robust design
ROBUST_CASE = {"model": "rigid-1dof-pd", "preset": "3.26", "delta": 0.05}


def robust_study(out_dir: Path, fast: bool) -> dict:
    """Widest stable k_e range and minimax tracking with one fixed reset gain (beyond)."""
    from hybrid_opt.design.robust import robust_minimax, robust_range
    from hybrid_opt.figures.designs import robust_figure

    c, ex = ROBUST_CASE, "serial" if fast else "pool"
    r = robust_range(c["model"], delta=c["delta"], n=[0.5, 0.4, 0.3], preset=c["preset"],
                     ke_cap=1e6, executor=ex)
    b = r.baseline
    rows = [["widest range", f"thesis: Moore-Penrose K_h (3.58) scheduled on k_e, n = "
             f"{b['n']:g}", f"[0, {b['k_max']:.4g}]", "-"],
            ["widest range", f"thesis gain fixed at k_e = 0, n = {b['n']:g}",
             f"[0, {b['k_max_fixed']:.4g}]", "-"],
            ["widest range", f"robust: n = {r.n:.3g}, K_h = [" + ", ".join(
                f"{v:.4g}" for v in r.K_h) + "]", f"[0, {r.k_max:.4g}]"
             + (" (search cap)" if r.at_cap else ""), f"x{r.widening:.3g}"]]
    name = _save(robust_figure(r), out_dir, "study-robust.png")
    findings = [f"{c['model']} (preset {c['preset']}): the thesis's Moore-Penrose gain at n = "
                f"{b['n']:g} is stable only for k_e in [0, {b['k_max']:.4g}] N/m; one fixed gain "
                f"with n = {r.n:.3g} is stable on [0, {r.k_max:.4g}] (x{r.widening:.3g}, "
                f"verified on {len(r.k_e_fine)} points)."]
    if not fast:
        m = robust_minimax(c["model"], delta=c["delta"], n=[0.5, 0.9], preset=c["preset"],
                           ke_range=(0.0, 1e4), n_bounds=(0.05, 1.0), executor=ex)
        mb, obj = m.baseline, "minimax J, k_e in [0, 1e4]"
        rows.append([obj, f"thesis K_h scheduled on the true k_e, n = {mb['n']:g}", "-",
                     _f(mb["worst_fine"])])
        rows.append([obj, "thesis K_h fixed (best single design k_e)", "-",
                     _f(mb["worst_fixed_fine"])])
        rows.append([obj, f"robust: n = {m.n:.3g}, K_h = ["
                     + ", ".join(f"{v:.4g}" for v in m.K_h) + "]", "-", _f(m.worst_fine)])
    text = (f"{c['model']}, preset {c['preset']}, delta = {c['delta'] * 1e3:g} ms. IPOPT "
            "chooses n and one fixed K_h to maximise the stable interval [0, k_max] "
            "(rho <= 0.99 on a k_e grid, free-space tracking kept), then the whole interval "
            "is checked on a 10x finer grid; several starting n run through the executor "
            "(process pool or --scheduler). Rerun: hybrid-opt design rigid-1dof-pd --preset "
            "3.26 --method robust --n 0.5,0.4,0.3 --ke-range 0:1e6 --plot robust.png.")
    return {"id": "robust", "title": "Robust design: widest stable k_e range", "text": text,
            "figure": name, "columns": ["objective", "design", "stable k_e (N/m)",
                                        "widening / worst J"], "rows": rows,
            "findings": findings}


def certificate_study(out_dir: Path, fast: bool) -> dict:
    """Where one common quadratic Lyapunov function exists, against rho < 1, over n."""
    from hybrid_opt.design.certificate_map import certificate_map
    from hybrid_opt.figures.designs import certificate_figure

    c = LYAP_CASE
    ns = [0.1, 0.3, 0.5, 0.7, 0.9] if fast else [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    cm = certificate_map(c["model"], delta=c["delta"], n=ns, preset=c["preset"],
                         ke_range=(10.0, 1e6), executor="serial" if fast else "pool")
    name = _save(certificate_figure(cm), out_dir, "study-certificate.png")
    rows = [[_f(n, "g"), _f(kc), _f(kr)] for n, kc, kr in zip(cm.n, cm.k_cert, cm.k_rho,
                                                             strict=True)]
    text = (f"{c['model']}, preset {c['preset']}, delta = {c['delta'] * 1e3:g} ms, no reset "
            "gain: per n, the largest k such that one P certifies every k_e in [0, k] (SDP, "
            "bisection on k), against the first k_e where rho(A_dis) >= 1. A common "
            "certificate also covers k_e switching between periods (free space, soft, hard "
            "contact), which rho at a fixed k_e does not; where it is far below the rho line "
            "the quadratic certificate is conservative, not the loop unstable. Rerun: "
            "hybrid-opt design rigid-1dof-pd --preset 3.26 --method lyapunov --n 0.1:0.9:5 "
            "--ke-range 10:1e6 --plot cert.png.")
    return {"id": "certificate", "title": "Common Lyapunov certificate over k_e",
            "text": text, "figure": name,
            "columns": ["n", "certified on [0, k], k (N/m)", "first rho >= 1 (N/m)"],
            "rows": rows, "findings": []}


#: the studies in report order
def adaptive_study(out_dir: Path, fast: bool) -> dict:
    """Adaptive hybrid control (issue 13): :func:`hybrid_opt.report.adaptive.adaptive_study`."""
    from hybrid_opt.report.adaptive import adaptive_study as study

    return study(out_dir, fast)


STUDIES: tuple[Callable[[Path, bool], dict], ...] = (gamma_study, lyapunov_study, kpa_study,
                                                     robust_study, certificate_study,
                                                     adaptive_study)


def studies_section(out_dir: Path, fast: bool, progress=None,
                    studies: tuple[Callable[[Path, bool], dict], ...] = STUDIES) -> list[dict]:
    """Run every study; a failing one becomes ``{"id", "title", "status": "failed", ...}``.

    Parameters
    ----------
    out_dir : Path
        Report folder (the studies' figures go there).
    fast : bool
        The studies' fast mode.
    progress : hybrid_opt.runtime.progress.Progress, optional
        The report's bar, stepped once per study.
    studies : tuple of callable
        The studies to run (default :data:`STUDIES`).
    """
    out = []
    for study in studies:
        name = study.__name__.removesuffix("_study")
        if progress is not None:
            progress.step(f"study {name}")
        try:
            out.append({"status": "ok", **study(out_dir, fast)})
        except Exception as exc:  # noqa: BLE001 - one broken study must not lose the report
            out.append({"id": name, "title": (study.__doc__ or name).strip().splitlines()[0],
                        "status": "failed", "reason": f"{type(exc).__name__}: {exc}",
                        "columns": [], "rows": [], "findings": []})
    return out
