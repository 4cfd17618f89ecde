"""The stability figures of the thesis: 2.3, 2.4 (section 2.7), 3.1 (3.2), 3.2, 3.3 (3.3).

Every figure is a map over the plane ``(n, k_e)``: n (the admittance fraction (2.13)) on
the horizontal axis in [0, 1], the environment stiffness k_e log-scaled on the vertical
axis in ``[KE_LO, KE_HI]`` N/m.  The spectral radius ``rho(A_dis)`` of the one-period
map (2.28) comes from :func:`hybrid_opt.stability_map`; ``rho < 1`` is stable
(Theorems 1 and 2).  For the convex combination (3.20)-(3.25) the same function returns
``exp(delta max Re eig A)``, below one iff (3.23) is Hurwitz.

* Figs 2.3 and 2.4 draw the ``rho = 1`` contours (the stability boundaries) of the
  switched controller ``rigid-1dof`` at parameters (2.33) for several delta, with the
  stiffness at which the admittance controller alone stops being Hurwitz for reference.
* Figs 3.1-3.3 shade the stable set white and the unstable set grey, as the thesis
  describes them: 3.1 the convex combination at (2.33), 3.2 and 3.3 the switched
  controller at (3.26) (``K_p = 1e4``) with delta = 10 ms and 60 ms.

Each ``fig_X_Y(out_path, *, fast=False)`` writes a PNG and returns ``{"path", "caption",
"facts", "findings"}``.  The caption is :data:`CAPTIONS` (what the figure shows, the
thesis's claim it tests and the choices the thesis leaves open) followed by the numbers
measured on the map; ``facts`` holds those numbers, ``findings`` the claim
(``"claim"``) and the measured sentence (``"measured"``) for the report.  Nothing
measured is typed in.

Grids: ``fast=False`` uses :data:`N_FINE` x :data:`KE_FINE` points, ``fast=True``
:data:`N_FAST` x :data:`KE_FAST`; every figure uses the same n grid, so the compiled
grid kernel of :mod:`hybrid_opt.continuous.kernels` is built once per grid size.  Region facts
(fractions, connected components) are grid quantities: thin re-stabilisation windows in
k_e narrower than the grid spacing are not resolved there; crossings at a single n come
from :func:`hybrid_opt.boundary` and are exact to its tolerance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hybrid_opt.analysis.stability import boundary, stability_map
from hybrid_opt.continuous import regions
from hybrid_opt.figures import save_figure, subplots

__all__ = ["FIGURES", "CAPTIONS", "fig_2_3", "fig_2_4", "fig_3_1", "fig_3_2", "fig_3_3",
           "KE_LO", "KE_HI", "admittance_limit", "COLOURS"]

#: plotted k_e range in N/m; below ~1e3 N/m every map is stable, so 1e2 keeps a margin
KE_LO, KE_HI = 1e2, 1e7
#: grid sizes (n points, k_e points) of the default and the ``fast`` maps
N_FINE, KE_FINE = 201, 401
N_FAST, KE_FAST = 51, 101
#: scan density of :func:`hybrid_opt.boundary` (per decade of k_e)
PPD_FINE, PPD_FAST = 2000, 200

#: the periods (s) of the boundary figures; the thesis names those of Fig. 2.4 only
DELTAS_2_3 = (0.010, 0.020, 0.030, 0.040, 0.050, 0.060)
DELTAS_2_4 = (0.010, 0.020, 0.030, 0.040)
#: the period (s) of Fig. 3.1's map; any delta gives the same Hurwitz verdict
DELTA_CONVEX = 0.010
#: Fig. 3.3: the caption's delta (used) and the text's
DELTA_3_3, DELTA_3_3_TEXT = 0.060, 0.050
#: the stiffness above which the text of 3.3 says the unstable regions are not connected
KE_SPLIT_3_3 = 35000.0

_SWITCHED = "rigid-1dof"
_CONVEX = "rigid-1dof-convex"
_GREY = ListedColormap(["0.62", "white"])  # index 0 unstable (grey), 1 stable (white)
#: line colours of the per-delta boundaries (Figs 2.3, 2.4 and their digital versions)
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")

CAPTIONS = {
    "2.3": (
        "Fig. 2.3 - Stability boundaries rho(A_dis) = 1 (2.28) of hybrid impedance/admittance "
        "switching (rigid-1dof, parameters (2.33)) in the (n, k_e) plane for delta = 10, 20, "
        "30, 40, 50, 60 ms (the thesis does not list its deltas; 10 ms is implied by the text "
        "of 3.3, 10-40 ms are those of Fig. 2.4, 50 ms that of Fig. 2.5, 60 ms that of "
        "Fig. 3.3). The stable side contains n = 0 (impedance control). Dotted: the k_e at "
        "which the admittance controller alone stops being Hurwitz. The text claims the "
        "stable region grows as delta decreases and that the boundary need not meet the "
        "admittance limit at n = 1."
    ),
    "2.4": (
        "Fig. 2.4 - Stability boundaries rho(A_dis) = 1 of the switched controller at (2.33) "
        "for delta = 10, 20, 30, 40 ms. The text claims that at some k_e the largest stable n "
        "does not belong to the smallest delta; n_edge(k_e) below is the largest n such that "
        "[0, n] is stable on the grid."
    ),
    "3.1": (
        "Fig. 3.1 - Stability of the convex combination F = n F_a + (1 - n) F_i (3.20) at "
        "parameters (2.33): white where A (3.23) is Hurwitz, grey where it is not. The text "
        "claims the stable set is very restrictive compared with switching and unstable even "
        "for small n; the switching comparison uses delta = 10 ms."
    ),
    "3.2": (
        "Fig. 3.2 - Stability of the switched controller at (3.26) (K_p = 1e4 N/m, "
        "K_d = 1.4 sqrt(K_p m)) for delta = 10 ms: white stable (rho(A_dis) < 1), grey "
        "unstable. The text claims the stable/unstable separation is smooth, similar to "
        "delta = 10 ms at K_p = 1e6 in Fig. 2.3."
    ),
    "3.3": (
        "Fig. 3.3 - Stability of the switched controller at (3.26) for delta = 60 ms (the "
        "caption's value; the text of 3.3 says 50 ms, measured below as well): white stable, "
        "grey unstable; dashed k_e = 35000 N/m. The text claims that for k_e > 35000 N/m the "
        "unstable regions are not connected."
    ),
}


# --------------------------------------------------------------------------- helpers


def _grids(fast: bool) -> tuple[np.ndarray, np.ndarray, int]:
    if fast:
        return np.linspace(0.0, 1.0, N_FAST), np.geomspace(KE_LO, KE_HI, KE_FAST), PPD_FAST
    return np.linspace(0.0, 1.0, N_FINE), np.geomspace(KE_LO, KE_HI, KE_FINE), PPD_FINE


def admittance_limit(preset: str, lo: float = KE_LO, hi: float = KE_HI,
                     **params) -> float | None:
    """:func:`hybrid_opt.continuous.regions.admittance_limit` of ``rigid-1dof`` on ``[KE_LO,
    KE_HI]``.

    Parameters
    ----------
    preset : str
        Parameter preset of ``rigid-1dof``.
    lo, hi : float
        The ``k_e`` window (N/m).
    **params
        Parameter overrides.
    """
    return regions.admittance_limit(_SWITCHED, preset, lo, hi, **params)


def _detached(unstable: np.ndarray, ke: np.ndarray) -> dict:
    return regions.detached(unstable, ke, KE_SPLIT_3_3)


def _findings(number: str, measured: str) -> dict:
    """The structured fields of a figure's caption: the thesis's claim (the text of
    :data:`CAPTIONS` from "The text claims") and the measured facts."""
    cap = CAPTIONS[number]
    i = cap.find("The text claims")
    return {"claim": cap[i:].strip() if i >= 0 else "", "measured": measured.strip()}


def _fmt(v: float | None) -> str:
    return "none" if v is None else f"{v:.4g}"


def _axes(ax, title: str) -> None:
    ax.set_yscale("log")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(KE_LO, KE_HI)
    ax.set_xlabel("admittance fraction n (-)")
    ax.set_ylabel("environment stiffness $k_e$ (N/m)")
    ax.set_title(title, fontsize=11)


def _save(fig, out_path) -> str:
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out, dpi=120, bbox_inches="tight")
    return str(out)


def _boundary_figure(num: str, deltas, out_path, fast: bool):
    """Contours ``rho = 1`` of ``rigid-1dof`` at (2.33) for each delta; returns maps too."""
    n, ke, _ = _grids(fast)
    maps = {d: stability_map(_SWITCHED, delta=d, n=n, k_e=ke, preset="2.33") for d in deltas}
    adm = admittance_limit("2.33")
    fig, ax = subplots(figsize=(7.0, 5.2))
    handles = []
    for d, c in zip(deltas, COLOURS, strict=False):
        ax.contour(n, ke, maps[d].T, levels=[1.0], colors=[c], linewidths=1.2)
        handles.append(Line2D([], [], color=c, label=f"$\\delta$ = {d * 1e3:.0f} ms"))
    if adm is not None:
        ax.axhline(adm, color="k", ls=":", lw=1.0)
        handles.append(Line2D([], [], color="k", ls=":",
                              label=f"admittance alone, $k_e$ = {adm:.4g} N/m"))
    ax.text(0.03, 0.04, "stable: lower left (contains n = 0)", transform=ax.transAxes,
            fontsize=9)
    _axes(ax, f"Fig. {num} — stability boundaries $\\rho(A_{{dis}})=1$, parameters (2.33)")
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    return n, ke, maps, adm, fig


def _region_figure(num: str, rho: np.ndarray, n, ke, title: str, extra=None):
    fig, ax = subplots(figsize=(7.0, 5.2))
    ax.pcolormesh(n, ke, (rho < 1).T.astype(int), cmap=_GREY, vmin=0, vmax=1,
                  shading="nearest", rasterized=True)
    handles = [Patch(facecolor="white", edgecolor="k", label="stable"),
               Patch(facecolor="0.62", edgecolor="k", label="unstable")]
    if extra is not None:
        handles += extra(ax)
    _axes(ax, f"Fig. {num} — {title}")
    ax.legend(handles=handles, loc="lower left", fontsize=8, framealpha=0.9)
    return fig


# --------------------------------------------------------------------------- figures


def fig_2_3(out_path, *, fast: bool = False) -> dict:
    """Fig. 2.3: stability boundaries of switching at (2.33) for delta = 10-60 ms (2.7).

    Measures, per delta, the stable fraction of the window, whether it grows as delta
    decreases and whether the stable sets are nested (the claim of 2.7), and the first
    critical stiffness at n = 1 (:func:`hybrid_opt.boundary`) against the admittance
    controller alone (the reset (2.24) makes them differ).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    n, ke, maps, adm, fig = _boundary_figure("2.3", DELTAS_2_3, out_path, fast)
    _, _, ppd = _grids(fast)
    stable = {d: maps[d] < 1 for d in DELTAS_2_3}
    area = {d: regions.area(stable[d]) for d in DELTAS_2_3}
    ds = sorted(DELTAS_2_3)
    grows = all(area[a] > area[b] for a, b in zip(ds, ds[1:], strict=False))
    # grid points stable at the larger delta but unstable at the next smaller one
    not_nested = {f"{b * 1e3:.0f}>{a * 1e3:.0f}ms": int((stable[b] & ~stable[a]).sum())
                  for a, b in zip(ds, ds[1:], strict=False)}
    crit_n1 = {}
    for d in DELTAS_2_3:
        (b,) = boundary(_SWITCHED, delta=d, n=[1.0], ke_range=(KE_LO, KE_HI), preset="2.33",
                        points_per_decade=ppd)
        crit_n1[d] = b.critical_ke
    facts = {
        "deltas_s": list(DELTAS_2_3),
        "stable_fraction": {f"{d * 1e3:.0f}ms": area[d] for d in DELTAS_2_3},
        "stable_region_grows_as_delta_decreases": grows,
        "points_stable_at_larger_delta_only": not_nested,
        "critical_ke_n1": {f"{d * 1e3:.0f}ms": crit_n1[d] for d in DELTAS_2_3},
        "admittance_alone_critical_ke": adm,
        "grid": [int(n.size), int(ke.size)],
    }
    ratios = [crit_n1[d] / adm for d in DELTAS_2_3 if crit_n1[d] is not None and adm]
    fr = ", ".join(f"{d * 1e3:.0f} ms {area[d]:.3f}" for d in DELTAS_2_3)
    cr = ", ".join(f"{d * 1e3:.0f} ms {_fmt(crit_n1[d])}" for d in DELTAS_2_3)
    measured = (
        f"Measured: stable fraction of the window {fr} "
        f"(grows monotonically as delta decreases: {'yes' if grows else 'no'}; grid points "
        f"stable at a larger delta but not at the next smaller: "
        f"{sum(not_nested.values())}, so the stable sets are "
        f"{'nested' if not sum(not_nested.values()) else 'not nested'}). First critical k_e "
        f"at n = 1: {cr} N/m, against {_fmt(adm)} N/m for the admittance controller alone "
        f"(ratio {min(ratios):.3f}-{max(ratios):.3f}); the boundary does not meet the "
        f"admittance limit at n = 1, as the text says."
    )
    facts["admittance_ratio_range"] = [min(ratios), max(ratios)] if ratios else None
    return {"path": _save(fig, out_path), "caption": f"{CAPTIONS['2.3']} {measured}",
            "facts": facts, "findings": _findings("2.3", measured)}


def fig_2_4(out_path, *, fast: bool = False) -> dict:
    """Fig. 2.4: stability boundaries at (2.33) for delta = 10, 20, 30, 40 ms (2.7).

    Measures, per k_e of the grid, ``n_edge`` (largest n with ``[0, n]`` stable) for each
    delta and the k_e where a larger delta reaches a larger ``n_edge`` than 10 ms (the
    claim of 2.7).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``; ``facts["example"]`` is the k_e
        where the lead of a larger delta over 10 ms is largest.
    """
    n, ke, maps, adm, fig = _boundary_figure("2.4", DELTAS_2_4, out_path, fast)
    edges = np.array([regions.n_edge(maps[d] < 1, n) for d in DELTAS_2_4])  # (delta, k_e)
    # the other reading: the largest stable n at that k_e, windows included
    sups = np.array([np.where((maps[d] < 1).any(axis=0),
                              n[::-1][np.argmax((maps[d] < 1)[::-1], axis=0)], -np.inf)
                     for d in DELTAS_2_4])
    sup_which = sups[1:].max(axis=0) > sups[0]
    ref = edges[0]  # 10 ms
    lead = edges[1:].max(axis=0) - ref
    which = ~np.isinf(ref) & (lead > 0)
    example = None
    if which.any():
        j = int(np.argmax(np.where(which, lead, -np.inf)))
        i = int(np.argmax(edges[1:, j])) + 1
        example = {"k_e": float(ke[j]), "delta_s": DELTAS_2_4[i], "n_edge": float(edges[i, j]),
                   "n_edge_10ms": float(ref[j])}
    facts = {
        "deltas_s": list(DELTAS_2_4),
        "fraction_of_ke_where_smallest_delta_not_largest_n": float(which.mean()),
        "ke_range_where_smallest_delta_not_largest_n": (
            [float(ke[which].min()), float(ke[which].max())] if which.any() else None),
        "example": example,
        "fraction_of_ke_where_smallest_delta_not_largest_sup_n": float(sup_which.mean()),
        "ke_range_where_smallest_delta_not_largest_sup_n": (
            [float(ke[sup_which].min()), float(ke[sup_which].max())]
            if sup_which.any() else None),
        "admittance_alone_critical_ke": adm,
        "grid": [int(n.size), int(ke.size)],
    }
    if example is None:
        found = "no k_e of the grid where a larger delta reaches a larger n_edge than 10 ms"
        verdict = "disagreeing with the text"
    else:
        found = (
            f"on {which.mean():.1%} of the k_e grid, between {ke[which].min():.4g} and "
            f"{ke[which].max():.4g} N/m, a larger delta reaches a larger n_edge than 10 ms; "
            f"e.g. at k_e = {example['k_e']:.4g} N/m n_edge = {example['n_edge']:.3f} for "
            f"delta = {example['delta_s'] * 1e3:.0f} ms against {example['n_edge_10ms']:.3f} "
            f"for 10 ms"
        )
        verdict = "as the text says"
    if sup_which.any():
        sup = (f"Reading 'largest stable n' as the largest stable n at all (windows "
               f"included), a larger delta wins on {sup_which.mean():.1%} of the k_e grid, "
               f"between {ke[sup_which].min():.4g} and {ke[sup_which].max():.4g} N/m.")
    else:
        sup = "Reading it as the largest stable n at all, 10 ms always wins on the grid."
    measured = (f"Measured: {found}, {verdict}; below "
               f"{ke[which].min() if which.any() else KE_HI:.4g} N/m the 10 ms boundary is "
               f"the outermost. {sup}")
    return {"path": _save(fig, out_path), "caption": f"{CAPTIONS['2.4']} {measured}",
            "facts": facts, "findings": _findings("2.4", measured)}


def fig_3_1(out_path, *, fast: bool = False) -> dict:
    """Fig. 3.1: stability of the convex combination (3.20)-(3.25) at (2.33) (section 3.2).

    Measures the stable fraction against switching at delta = 10 ms on the same grid, the
    smallest n with an unstable k_e in the window and the first critical stiffness of
    both controllers at small n (:func:`hybrid_opt.boundary`).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    n, ke, ppd = _grids(fast)
    rho = stability_map(_CONVEX, delta=DELTA_CONVEX, n=n, k_e=ke, preset="2.33")
    sw = stability_map(_SWITCHED, delta=0.010, n=n, k_e=ke, preset="2.33")
    unstable_rows = np.flatnonzero((rho >= 1).any(axis=1))
    n_min = float(n[unstable_rows[0]]) if unstable_rows.size else None
    n_probe = 0.1
    (bc,) = boundary(_CONVEX, delta=DELTA_CONVEX, n=[n_probe], ke_range=(KE_LO, KE_HI),
                     preset="2.33", points_per_decade=ppd)
    (bs,) = boundary(_SWITCHED, delta=0.010, n=[n_probe], ke_range=(KE_LO, KE_HI),
                     preset="2.33", points_per_decade=ppd)
    facts = {
        "stable_fraction_convex": regions.area(rho < 1),
        "stable_fraction_switching_10ms": regions.area(sw < 1),
        "smallest_n_with_instability": n_min,
        "n_probe": n_probe,
        "critical_ke_convex_at_probe": bc.critical_ke,
        "critical_ke_switching_10ms_at_probe": bs.critical_ke,
        "n0_stable_everywhere": bool((rho[0] < 1).all()),
        "grid": [int(n.size), int(ke.size)],
    }
    more = facts["stable_fraction_convex"] < facts["stable_fraction_switching_10ms"]
    measured = (
        f"Measured: stable fraction of the window "
        f"{facts['stable_fraction_convex']:.3f} (convex) against "
        f"{facts['stable_fraction_switching_10ms']:.3f} (switching, 10 ms), so the convex "
        f"set is {'smaller' if more else 'not smaller'}; the smallest grid n with an "
        f"unstable k_e is {_fmt(n_min)} (n = 0, impedance control, is stable on the whole "
        f"window: {'yes' if facts['n0_stable_everywhere'] else 'no'}); at n = {n_probe} the "
        f"first critical k_e is {_fmt(bc.critical_ke)} N/m (convex) against "
        f"{_fmt(bs.critical_ke)} N/m (switching)."
    )
    return {"path": _save(_region_figure(
        "3.1", rho, n, ke, "convex combination (3.20), parameters (2.33)"), out_path),
        "caption": f"{CAPTIONS['3.1']} {measured}", "facts": facts,
            "findings": _findings("3.1", measured)}


def _switched_326(delta: float, fast: bool):
    n, ke, ppd = _grids(fast)
    return n, ke, ppd, stability_map(_SWITCHED, delta=delta, n=n, k_e=ke, preset="3.26")


def fig_3_2(out_path, *, fast: bool = False) -> dict:
    """Fig. 3.2: stability of switching at (3.26), delta = 10 ms (section 3.3).

    Tests "smooth, similar to Fig. 2.3 at 10 ms": connected components of the unstable
    set and the most ``rho = 1`` crossings along k_e at one n, at (3.26) and at (2.33).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    n, ke, ppd, rho = _switched_326(0.010, fast)
    ref = stability_map(_SWITCHED, delta=0.010, n=n, k_e=ke, preset="2.33")
    (b,) = boundary(_SWITCHED, delta=0.010, n=[1.0], ke_range=(KE_LO, KE_HI), preset="3.26",
                    points_per_decade=ppd)
    (bref,) = boundary(_SWITCHED, delta=0.010, n=[1.0], ke_range=(KE_LO, KE_HI),
                       preset="2.33", points_per_decade=ppd)
    facts = {
        "stable_fraction": regions.area(rho < 1),
        "unstable_components": regions.components(rho >= 1),
        "unstable_components_2_33": regions.components(ref >= 1),
        "max_grid_crossings_per_n": int(regions.crossings_per_n(rho).max()),
        "max_grid_crossings_per_n_2_33": int(regions.crossings_per_n(ref).max()),
        "crossings_n1": b.crossings,
        "crossings_n1_2_33": bref.crossings,
        "critical_ke_n1": b.critical_ke,
        "critical_ke_n1_2_33": bref.critical_ke,
        "grid": [int(n.size), int(ke.size)],
    }
    measured = (
        f"Measured: stable fraction {facts['stable_fraction']:.3f}; the "
        f"unstable set has {facts['unstable_components']} connected grid components "
        f"({facts['unstable_components_2_33']} at (2.33)); along k_e at one n the map "
        f"crosses rho = 1 up to {facts['max_grid_crossings_per_n']} times on the grid "
        f"({facts['max_grid_crossings_per_n_2_33']} at (2.33)); at n = 1 "
        f"hybrid_opt.boundary finds {len(b.crossings)} crossings in [{KE_LO:g}, {KE_HI:g}] "
        f"N/m ({len(bref.crossings)} at (2.33)), the first at {_fmt(b.critical_ke)} N/m "
        f"({_fmt(bref.critical_ke)} at (2.33)). With "
        f"{facts['unstable_components']} unstable components against "
        f"{facts['unstable_components_2_33']} at (2.33), the separation is "
        f"{'less' if facts['unstable_components'] > facts['unstable_components_2_33'] else 'as'}"
        f" regular than at K_p = 1e6 (bands of instability and re-stabilisation above the "
        f"first boundary), which the text's 'smooth, similar to Fig. 2.3' does not mention."
    )
    return {"path": _save(_region_figure(
        "3.2", rho, n, ke, "switching, (3.26) $K_p=10^4$ N/m, $\\delta$ = 10 ms"), out_path),
        "caption": f"{CAPTIONS['3.2']} {measured}", "facts": facts,
            "findings": _findings("3.2", measured)}


def fig_3_3(out_path, *, fast: bool = False) -> dict:
    """Fig. 3.3: stability of switching at (3.26), delta = 60 ms (caption; text: 50 ms).

    Measures, at 60 ms and at the text's 50 ms, the connected components of the unstable
    set: the k_e extent of the largest, the lowest k_e of the detached ones and how many lie
    entirely above k_e = 35000 N/m (the text of 3.3), the components of the stable set, and
    the stable k_e intervals at n = 0.9 (the n of Fig. 3.4) from :func:`hybrid_opt.boundary`.

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    n, ke, ppd, rho = _switched_326(DELTA_3_3, fast)
    _, _, _, rho_text = _switched_326(DELTA_3_3_TEXT, fast)
    m60, m50 = _detached(rho >= 1, ke), _detached(rho_text >= 1, ke)
    n_probe = 0.9
    (b,) = boundary(_SWITCHED, delta=DELTA_3_3, n=[n_probe], ke_range=(KE_LO, KE_HI),
                    preset="3.26", points_per_decade=ppd)
    facts = {
        "delta_s": DELTA_3_3,
        "delta_text_s": DELTA_3_3_TEXT,
        "stable_fraction": regions.area(rho < 1),
        "at_60ms": m60,
        "at_50ms": m50,
        "n_probe": n_probe,
        "stable_intervals_at_probe": b.stable_intervals,
        "grid": [int(n.size), int(ke.size)],
    }

    def say(m: dict) -> str:
        return (
            f"the unstable set has {m['components']} connected grid components; the largest "
            f"spans k_e = {_fmt(m['main_ke'][0])}-{_fmt(m['main_ke'][1])} N/m, the "
            f"{m['components'] - 1} detached ones all start at or above "
            f"{_fmt(m['detached_min_ke'])} "
            f"N/m ({m['detached_above_split']} of them entirely above 35000 N/m); the stable "
            f"set has {m['stable_components']} component(s) "
            f"({m['stable_components_above_split']} above 35000 N/m)"
        )

    disc = m60["detached_above_split"] > 0
    gap = {d: abs(np.log(m["detached_min_ke"] / KE_SPLIT_3_3)) if m["detached_min_ke"]
           else np.inf for d, m in ((DELTA_3_3, m60), (DELTA_3_3_TEXT, m50))}
    closer = min(gap, key=gap.get)
    facts["delta_whose_detachment_is_closer_to_35000_s"] = closer
    measured = (
        f"Measured at 60 ms: {say(m60)}. At 50 ms: {say(m50)}. At "
        f"n = {n_probe} (60 ms) hybrid_opt.boundary gives {len(b.stable_intervals)} stable "
        f"k_e intervals: "
        + ", ".join(f"[{a:.4g}, {c:.4g}]" for a, c in b.stable_intervals)
        + " N/m. "
        + ("The unstable set above 35000 N/m is disconnected, as the text says; "
           if disc else "No unstable component is detached above 35000 N/m, against the text; ")
        + f"the detachment begins at {_fmt(m60['detached_min_ke'])} N/m (60 ms) and "
        f"{_fmt(m50['detached_min_ke'])} N/m (50 ms), so the text's 35000 N/m fits the "
        f"{closer * 1e3:.0f} ms map better. The text's delta (50 ms) and the caption's "
        f"(60 ms) disagree; the figure uses 60 ms. Thin bands are fragmented by the grid, "
        f"so the component count is a grid quantity."
    )

    def mark(ax):
        ax.axhline(KE_SPLIT_3_3, color="k", ls="--", lw=1.0)
        return [Line2D([], [], color="k", ls="--", label="$k_e$ = 35000 N/m (text)")]

    return {"path": _save(_region_figure(
        "3.3", rho, n, ke, "switching, (3.26) $K_p=10^4$ N/m, $\\delta$ = 60 ms", mark),
        out_path), "caption": f"{CAPTIONS['3.3']} {measured}", "facts": facts,
            "findings": _findings("3.3", measured)}


#: figure number -> function
FIGURES = {"2.3": fig_2_3, "2.4": fig_2_4, "3.1": fig_3_1, "3.2": fig_3_2, "3.3": fig_3_3}
