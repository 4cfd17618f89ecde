"""The scenario figure: scheduled hybrid with online estimation against fixed gains.

:func:`scenario_figure` draws, per scenario (:class:`hybrid_opt.adaptive.compare.
ScenarioComparison`) a column: on top the link position of the scheduled controller, the
best fixed-n hybrid, impedance and admittance against the desired impedance (2.2) on the
same profile; below the estimate ``k_hat`` against the true local stiffness, and the
scheduled ``n`` per period on a second axis.
"""

from __future__ import annotations

import numpy as np

from hybrid_opt.figures import subplots

__all__ = ["scenario_figure", "library_figure"]


def _label(r) -> str:
    m = r.metrics
    rms = "diverged" if not np.isfinite(m["rms"]) else f"rms {m['rms']:.2g}"
    return f"{r.label} ({rms}{'' if m['stable'] else ', unstable'})"


def scenario_figure(comparisons, titles=None, library=None, library_title=None):
    """One column per comparison (module doc), and with ``library`` (rows of
    :func:`hybrid_opt.adaptive.scenarios.run_library`) a bottom row with the library's bars
    (:func:`library_figure`); returns the matplotlib figure.

    Parameters
    ----------
    comparisons : list of ScenarioComparison
        One per column (:func:`hybrid_opt.adaptive.compare.compare_scenario`).
    titles : list of str, optional
        Column titles.
    library : list of dict, optional
        Rows of :func:`hybrid_opt.adaptive.scenarios.run_library` for the bottom row.
    library_title : str, optional
        Title of the library row.
    """
    comparisons = list(comparisons)
    extra = library is not None
    fig, axes = subplots(2 + extra, len(comparisons),
                         figsize=(5.2 * len(comparisons), 6.4 + 3.6 * extra), squeeze=False)
    for j, cmp in enumerate(comparisons):
        top, bot = axes[0, j], axes[1, j]
        sch = cmp.run("scheduled")
        top.plot(sch.t, sch.x_ideal, "k--", lw=1.2, label="desired impedance (2.2)")
        shown = [sch]
        best = cmp.best_fixed()
        if best is not None:
            shown.append(best)
        shown += [r for r in cmp.runs if r.label in ("impedance", "admittance")]
        for r in shown:
            ok = np.isfinite(r.x)
            top.plot(r.t[ok], r.x[ok], lw=1.6 if r is sch else 0.9, label=_label(r))
        lo = np.nanmin(sch.x_ideal)
        hi = np.nanmax(sch.x_ideal)
        pad = 0.15 * (hi - lo)
        top.set_ylim(lo - pad, hi + pad)
        top.set(ylabel="x (m)", title=(titles[j] if titles else f"{cmp.profile.kind} profile"))
        top.legend(fontsize=7, loc="lower right")
        bot.plot(sch.t, sch.k_true, "k-", lw=1.0, label="true local k_e")
        bot.plot(sch.t, sch.k_hat, "C0-", lw=1.0, label="estimate k_hat (per sample)")
        bot.set(xlabel="t (s)", ylabel="k_e (N/m)")
        ax2 = bot.twinx()
        ax2.step(sch.t, sch.n, "C3-", where="post", lw=1.0, label="scheduled n")
        ax2.set_ylim(-0.05, 1.05)
        ax2.set_ylabel("n", color="C3")
        h1, l1 = bot.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        bot.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper right")
    if extra:
        for ax in axes[2]:
            ax.remove()
        _library_axes(fig.add_subplot(3, 1, 3), list(library), library_title)
    fig.tight_layout()
    return fig




def _library_axes(ax, rows, title: str | None = None) -> None:
    x = np.arange(len(rows))
    w = 0.27

    def val(v):
        return v if np.isfinite(v) else np.nan

    ax.bar(x - w, [val(r["scheduled"]) for r in rows], w, label="scheduled")
    ax.bar(x, [val(r["best_fixed"]) for r in rows], w, label="best fixed of the table")
    ax.bar(x + w, [val(r["impedance"]) for r in rows], w, label="impedance")
    ax.set_yscale("log")
    ax.set_xticks(x, [r["scenario"] for r in rows], rotation=30, ha="right")
    ax.set_ylabel("RMS of x - x_ideal (m)")
    ax2 = ax.twinx()
    ax2.plot(x, [val(r["ratio"]) for r in rows], "kD", label="ratio scheduled / best")
    ax2.axhline(1.05, color="k", lw=0.8, ls=":")
    ax2.set_ylabel("ratio")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    if title:
        ax.set_title(title)


def library_figure(rows, title: str | None = None):
    """The scenario library (:func:`hybrid_opt.adaptive.scenarios.run_library` rows): per
    scenario the RMS of the scheduled controller, of the best fixed controller of the same
    table and of impedance (log scale), and their ratio on a second axis.

    Parameters
    ----------
    rows : iterable of dict
        The :func:`~hybrid_opt.adaptive.scenarios.ratio_row` rows, one per scenario.
    title : str or None
        The axes' title (None: none).
    """
    rows = list(rows)
    fig, ax = subplots(1, 1, figsize=(max(6.0, 0.9 * len(rows) + 2), 4.2))
    _library_axes(ax, rows, title)
    fig.tight_layout()
    return fig
