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


#: the studies in report order
STUDIES: tuple[Callable[[Path, bool], dict], ...] = (gamma_study, lyapunov_study)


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
