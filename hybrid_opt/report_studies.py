"""The design studies of the ``reproduce`` report: results beyond the thesis's figures.

Each study is a function ``study(out_dir, fast) -> dict`` with keys ``id``, ``title``,
``text`` (what was computed and how to rerun it), ``columns`` and ``rows`` (a table of
strings), optionally ``figure`` (a file name in ``out_dir``, written atomically) and
``findings`` (sentences for the report's disagreement section).  :func:`studies_section`
runs them in order; a study that raises is reported as failed, the others still run.

Every number comes from a call of the package's API made here, never from the thesis text.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = ["STUDIES", "studies_section", "save_figure"]


def save_figure(fig, out_dir: Path, name: str) -> str:
    """Write a matplotlib figure to ``out_dir/name`` through a temporary file; its name."""
    import matplotlib.pyplot as plt

    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=f".{name}.", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, out_dir / name)
    finally:
        plt.close(fig)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    return name


def _f(v: float, fmt: str = ".4g") -> str:
    return format(float(v), fmt)


# ---------------------------------------------------------------- gamma(n), (5.111)
GAMMA_N = {False: np.round(np.linspace(0.1, 1.0, 10), 10), True: np.array([0.1, 0.3, 0.5,
                                                                          0.7, 1.0])}


def gamma_study(out_dir: Path, fast: bool) -> dict:
    """Optimal weight gamma(n) of (5.111) against the thesis's (1 - n)^2 of (6.21)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybrid_opt.design import optimal_gamma

    r = optimal_gamma(n=GAMMA_N[fast])
    rows = [[_f(n, "g"), _f(g), _f(j), _f(r.spectral_radius[i]), _f(gt), _f(jt),
             _f(r.spectral_radius_thesis[i]), _f(100 * (1 - j / jt), ".1f")]
            for i, (n, g, j, gt, jt) in enumerate(zip(r.n, r.gamma, r.objective,
                                                     r.gamma_thesis, r.objective_thesis_gamma,
                                                     strict=True))]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    nn = np.linspace(0, 1, 201)
    from hybrid_opt.design.gamma import fit_law

    a1.plot(r.n, r.gamma, "o", label="optimal gamma (IPOPT, per n)")
    a1.plot(nn, np.clip(fit_law(r.fit_coefficients, nn), 0, 1), "-", label="smooth law fit")
    a1.plot(nn, (1 - nn) ** 2, "--", label="thesis (1 - n)^2 (6.21)")
    a1.set(xlabel="n", ylabel="gamma", title="weight gamma(n) of (5.111)")
    a1.legend(fontsize=8)
    a2.semilogy(r.n, r.objective, "o-", label="optimal gamma")
    a2.semilogy(r.n, r.objective_thesis_gamma, "s--", label="gamma = (1 - n)^2")
    a2.set(xlabel="n", ylabel="objective J", title="tracking objective (lower is better)")
    a2.legend(fontsize=8)
    fig.tight_layout()
    name = save_figure(fig, out_dir, "study-gamma.png")
    unstable = [f"n = {n:g} (rho = {rho:.3g})" for n, rho in zip(r.n, r.spectral_radius_thesis,
                                                                 strict=True) if rho >= 1]
    findings = []
    if unstable:
        findings.append("With the thesis's gamma = (1 - n)^2 (6.21) the one-period map of "
                        f"{r.model} (delta = {r.delta * 1e3:g} ms) is unstable at "
                        + ", ".join(unstable) + "; the optimal gamma keeps rho <= "
                        f"{1 - r.settings['margin']:g}.")
    text = (f"{r.model}, default parameters, delta = {r.delta * 1e3:g} ms, J summed over k_e = "
            + ", ".join(f"{k:g}" for k in r.k_e) + f" N/m, {r.settings['periods']} periods, gain "
            f"penalty {r.settings['weight']:g}; constraint rho <= 1 - {r.settings['margin']:g}. "
            "Rerun: hybrid-opt design flexible-1dof-pd --method gamma.")
    return {"id": "gamma", "title": "Optimal weight gamma(n) of (5.111) against (1 - n)^2",
            "text": text, "figure": name,
            "columns": ["n", "gamma opt", "J opt", "rho opt", "(1-n)^2", "J thesis",
                        "rho thesis", "J lower by %"],
            "rows": rows, "findings": findings}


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
    from hybrid_opt.design.kpa import optimal_kpa, plot_kpa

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
    from hybrid_opt.figures.design_figures import robust_figure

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
    name = save_figure(robust_figure(r), out_dir, "study-robust.png")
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
    from hybrid_opt.figures.design_figures import certificate_figure, certificate_map

    c = LYAP_CASE
    ns = [0.1, 0.3, 0.5, 0.7, 0.9] if fast else [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    cm = certificate_map(c["model"], delta=c["delta"], n=ns, preset=c["preset"],
                         ke_range=(10.0, 1e6), executor="serial" if fast else "pool")
    name = save_figure(certificate_figure(cm), out_dir, "study-certificate.png")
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
STUDIES: tuple[Callable[[Path, bool], dict], ...] = (gamma_study, lyapunov_study, kpa_study,
                                                     robust_study, certificate_study)


def studies_section(out_dir: Path, fast: bool, progress=None,
                    studies: tuple[Callable[[Path, bool], dict], ...] = STUDIES) -> list[dict]:
    """Run every study; a failing one becomes ``{"id", "title", "status": "failed", ...}``."""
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
