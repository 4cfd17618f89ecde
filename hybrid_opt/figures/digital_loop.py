"""The stability figures of the digital loop: Figs 2.3 and 2.4 at 1 kHz with sensor delay,
a critical-delay map over (n, k_e) and a stability map over (K_p, delay) at (2.34).

The continuous figures (:mod:`hybrid_opt.figures.stability`) idealise the
controller (``rho(A_dis)`` of (2.28)). Here the same planes are drawn for the controller as
it runs: sampled at ``T_s`` = :data:`SAMPLE_TIME`, sensor delay ``d`` whole samples on
``x, xdot, F_ext`` (the thesis's 2.8 setting is 2 ms), zero-order hold, reset at the first
admittance sample from the delayed measurements; ``rho(Phi)`` of the lifted one-period map
(:mod:`hybrid_opt.digital.lifted`, its docstring states the convention) decides stability. A map
over n uses the whole-sample n (``round(n P) / P``, ``P = delta / T_s``).

Each ``fig_*(out_path, *, fast=False)`` writes a PNG and returns ``{"path", "caption",
"facts", "findings"}`` like the continuous figures; the numbers come from
:func:`hybrid_opt.analysis.stability.stability_map` (``sample_time=``, ``delay=``) and
:mod:`hybrid_opt.analysis.delay_maps`; nothing measured is typed in.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hybrid_opt.analysis.delay_maps import (
    critical_delay_map,
    gain_delay_crossings,
    gain_delay_map,
)
from hybrid_opt.analysis.stability import stability_map
from hybrid_opt.continuous import regions
from hybrid_opt.figures import save_figure, subplots
from hybrid_opt.figures.stability import (
    COLOURS,
    DELTAS_2_3,
    DELTAS_2_4,
    KE_FAST,
    KE_FINE,
    KE_HI,
    KE_LO,
    N_FAST,
    N_FINE,
)

__all__ = ["FIGURES", "CAPTIONS", "SAMPLE_TIME", "DELAYS", "POINT_2_34", "fig_2_3_digital",
           "fig_2_4_digital", "fig_delay_map", "fig_gain_delay_map", "whole_sample_edges",
           "whole_sample_n", "boundary_maps"]

#: controller sample time (s): 1 kHz, the LWR / Franka / iiwa rate
SAMPLE_TIME = 0.001
#: sensor delays (s) drawn: none, one and two samples (2.8 uses 2 ms)
DELAYS = (0.0, 0.001, 0.002)
#: the thesis's (2.34) operating point of Figs 2.5-2.8: rigid-1dof, delta = 50 ms
POINT_2_34 = {"model": "rigid-1dof", "preset": "2.34", "delta": 0.05, "n": 0.5, "k_e": 100.0}
#: grids (n points, k_e points): default and fast, those of the continuous figures (one
#: compiled grid kernel serves both)
GRID = {False: (N_FINE, KE_FINE), True: (N_FAST, KE_FAST)}
#: k_e points of the sampled maps, default and fast (their n: the whole-sample n of each
#: delta, :func:`whole_sample_n`; the continuous boundary is drawn on :data:`GRID`)
SAMPLED_KE = {False: 201, True: 41}
#: deltas drawn in the fast variant
FAST_DELTAS = {"2.3": (0.010, 0.060), "2.4": (0.010, 0.040)}
#: critical-delay map: cap (s) and grid, default and fast
DELAY_CAP = {False: 0.010, True: 0.003}
DELAY_GRID = {False: (51, 101), True: (11, 21)}
#: gain-delay map: K_p range (N/m), points, delays (samples)
KP_RANGE = (1e3, 1e7)
KP_POINTS = {False: 161, True: 21}
GAIN_DELAYS = {False: tuple(range(0, 11)), True: (0, 1, 2, 3)}
#: scan density (points per decade) of the exact crossings, default and fast
KP_PER_DECADE = {False: 40, True: 20}

_MODEL, _PRESET = "rigid-1dof", "2.33"

CAPTIONS = {
    "2.3-digital": (
        "Fig. 2.3 for the digital loop - rho(Phi) = 1 of rigid-1dof at (2.33), sampled at 1 kHz "
        "with 0, 1 and 2 ms sensor delay (one panel each, solid, on the whole-sample n = k/P "
        "the loop runs; its stable side shaded), over the continuous boundary rho(A_dis) = 1 "
        "(dashed). The text claims the stable region grows as delta decreases."
    ),
    "2.4-digital": (
        "Fig. 2.4 for the digital loop - as Fig. 2.3 digital for delta = 10-40 ms. The text "
        "claims that at some k_e the largest stable n does not belong to the smallest delta."
    ),
    "2.34-delay": (
        "Critical delay of the digital loop over (n, k_e): rigid-1dof at (2.34) (K_p = 1e6), "
        "delta = 50 ms, 1 kHz: the largest sensor delay such that every whole-sample delay up "
        "to it is stable (grey: unstable without delay). The thesis simulates this point with "
        "a 2 ms delay and claims stable, well-behaved responses (2.8)."
    ),
    "2.34-gain-delay": (
        "Stability of the digital loop over (K_p, delay) at the (2.34) point (rigid-1dof, "
        "n = 0.5, k_e = 100 N/m, delta = 50 ms, 1 kHz), K_d = 1.4 sqrt(K_p m): log10 rho(Phi) "
        "per whole-sample delay (one row each, blue stable), the exact rho = 1 crossings of "
        "each row black. The thesis uses K_p = 1e6 with a 2 ms delay."
    ),
}


def save(fig, out_path) -> str:
    """Write ``fig`` to ``out_path`` (its folder created); the path."""
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, out, dpi=120, bbox_inches="tight")


def _findings(number: str, measured: str) -> dict:
    cap = CAPTIONS[number]
    i = cap.find("The text claims")
    if i < 0:
        i = cap.find("The thesis")
    return {"claim": cap[i:].strip() if i >= 0 else "", "measured": measured.strip()}


def _grid(fast: bool):
    nn, nk = GRID[fast]
    return np.linspace(0.0, 1.0, nn), np.geomspace(KE_LO, KE_HI, nk)


def _ms(v: float) -> str:
    return f"{v * 1e3:.0f}ms"


def _axes(ax, title: str) -> None:
    ax.set_yscale("log")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(KE_LO, KE_HI)
    ax.set_xlabel("admittance fraction n (-)")
    ax.set_ylabel("$k_e$ (N/m)")
    ax.set_title(title, fontsize=10)


def whole_sample_n(delta: float) -> np.ndarray:
    """The admittance fractions the digital loop runs at period ``delta``: ``k / P`` for
    ``k = 0 .. P``, ``P = delta / T_s`` (:data:`SAMPLE_TIME`)."""
    P = round(delta / SAMPLE_TIME)
    return np.arange(P + 1) / P


@lru_cache(maxsize=64)
def _sampled(delta: float, delay: float, fast: bool) -> np.ndarray:
    ke = np.geomspace(KE_LO, KE_HI, SAMPLED_KE[fast])
    return stability_map(_MODEL, delta=delta, n=whole_sample_n(delta), k_e=ke, preset=_PRESET,
                         sample_time=SAMPLE_TIME, delay=delay)


def boundary_maps(deltas, fast: bool) -> dict:
    """Continuous and sampled maps of rigid-1dof at (2.33) for each delta and delay.

    The continuous maps are on :data:`GRID`; the sampled ones on the whole-sample n of
    each delta (:func:`whole_sample_n`, the only n the loop runs: a map over a finer n
    grid would repeat rows at n it does not run) and the k_e of :data:`SAMPLED_KE`,
    shared by Figs 2.3 and 2.4 digital.

    Parameters
    ----------
    deltas : sequence of float
        Periods (s), whole numbers of samples.
    fast : bool
        The coarse grids.

    Returns
    -------
    dict
        ``n``, ``k_e`` (continuous grid), ``continuous`` (delta -> rho), ``sampled``
        ((delta, delay) -> rho on ``n_sampled[delta] x k_e_sampled``).
    """
    n, ke = _grid(fast)
    cont = {d: stability_map(_MODEL, delta=d, n=n, k_e=ke, preset=_PRESET) for d in deltas}
    samp = {(d, t): _sampled(d, t, fast) for d in deltas for t in DELAYS}
    kes = np.geomspace(KE_LO, KE_HI, SAMPLED_KE[fast])
    return {"n": n, "k_e": ke, "continuous": cont, "sampled": samp,
            "n_sampled": {d: whole_sample_n(d) for d in deltas}, "k_e_sampled": kes}


def _boundary_figure(num: str, deltas, out_path, fast: bool):
    maps = boundary_maps(deltas, fast)
    n, ke = maps["n"], maps["k_e"]
    fig, axes = subplots(1, len(DELAYS), figsize=(5.0 * len(DELAYS), 4.6), sharey=True)
    for ax, t in zip(axes, DELAYS, strict=True):
        handles = []
        for d, c in zip(deltas, COLOURS, strict=False):
            ax.contour(n, ke, maps["continuous"][d].T, levels=[1.0], colors=[c],
                       linewidths=0.9, linestyles="--")
            r, ns = maps["sampled"][(d, t)], maps["n_sampled"][d]
            stable = r < 1
            if stable.any():  # the stable side (rho < 1, as the contour), in its colour
                ax.contourf(ns, maps["k_e_sampled"], np.minimum(r, 2.0).T, levels=[0.0, 1.0],
                            colors=[c], alpha=0.12)
            drawn = stable.any() and not stable.all()
            if drawn:
                ax.contour(ns, maps["k_e_sampled"], r.T, levels=[1.0], colors=[c],
                           linewidths=1.4)
            where = "" if drawn else (" (all stable)" if stable.all() else " (all unstable)")
            handles.append(Line2D([], [], color=c, linewidth=1.4,
                                  label=f"$\\delta$ = {d * 1e3:.0f} ms{where}"))
        handles += [Line2D([], [], color="0.3", linewidth=1.4, label="sampled rho(Phi) = 1"),
                    Line2D([], [], color="0.3", linewidth=0.9, ls="--",
                           label="continuous rho(A_dis) = 1 (2.28)"),
                    Patch(facecolor="0.3", alpha=0.12, label="stable (sampled)")]
        _axes(ax, f"Fig. {num} digital: 1 kHz, delay {t * 1e3:.0f} ms")
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    return maps, fig


def _fractions(maps, deltas) -> tuple[dict, dict]:
    cont = {_ms(d): regions.area(maps["continuous"][d] < 1) for d in deltas}
    samp = {_ms(t): {_ms(d): regions.area(maps["sampled"][(d, t)] < 1) for d in deltas}
            for t in DELAYS}
    return cont, samp


def _grows(fr: dict, deltas) -> bool:
    ds = sorted(deltas)
    return all(fr[_ms(a)] > fr[_ms(b)] for a, b in zip(ds, ds[1:], strict=False))


def fig_2_3_digital(out_path, *, fast: bool = False) -> dict:
    """Fig. 2.3 redrawn for the digital loop (1 kHz, delay 0, 1, 2 ms).

    Facts: the stable fraction of the window per delay and delta, continuous beside, and
    whether it still grows as delta decreases (the claim of 2.7).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid and two deltas.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    deltas = FAST_DELTAS["2.3"] if fast else DELTAS_2_3
    maps, fig = _boundary_figure("2.3", deltas, out_path, fast)
    cont, samp = _fractions(maps, deltas)
    grows = {t: _grows(fr, deltas) for t, fr in samp.items()}
    facts = {"model": _MODEL, "preset": _PRESET, "sample_time": SAMPLE_TIME,
             "delays_s": list(DELAYS), "deltas_s": list(deltas),
             "stable_fraction_continuous": cont, "stable_fraction_sampled": samp,
             "stable_region_grows_as_delta_decreases_continuous": _grows(cont, deltas),
             "stable_region_grows_as_delta_decreases_sampled": grows,
             "grid": [int(maps["n"].size), int(maps["k_e"].size)],
             "grid_sampled": {_ms(d): [int(v.size), int(maps["k_e_sampled"].size)]
                              for d, v in maps["n_sampled"].items()}}
    parts = [f"delay {t}: " + ", ".join(f"{d} {v:.3f}" for d, v in fr.items())
             + f" (grows as delta decreases: {'yes' if grows[t] else 'no'})"
             for t, fr in samp.items()]
    measured = ("Measured stable fraction of the window, continuous: "
                + ", ".join(f"{d} {v:.3f}" for d, v in cont.items()) + "; sampled at 1 kHz, "
                + "; ".join(parts) + ".")
    return {"path": save(fig, out_path), "caption": f"{CAPTIONS['2.3-digital']} {measured}",
            "facts": facts, "findings": _findings("2.3-digital", measured)}


def whole_sample_edges(deltas, delay: float, ke) -> np.ndarray:
    """``n_edge(k_e)`` per delta (rows): the largest n with ``[0, n]`` stable on the digital
    loop, over the whole-sample ``n = k / P`` of ``delta = P T_s`` (the only n the loop
    runs: exact in n, no n-grid resolution), -inf where n = 0 is unstable. The per-sample
    maps do not depend on delta or n: built once per ``k_e``
    (:func:`hybrid_opt.digital.lifted.step_stack`).

    Parameters
    ----------
    deltas : sequence of float
        Periods (s), whole numbers of samples.
    delay : float
        Sensor delay (s), whole samples.
    ke : array_like
        Stiffnesses (N/m).
    """
    from hybrid_opt.digital import lifted

    lp = lifted.sampled_loop(_MODEL, _PRESET)
    d = lifted.delay_samples(delay, SAMPLE_TIME)
    steps = lifted.step_stack(lp, list(np.asarray(ke, dtype=float)), SAMPLE_TIME, d)
    out = []
    for delta in deltas:
        P = round(delta / SAMPLE_TIME)
        ns = np.arange(P + 1) / P
        st = np.array([lifted.loop_rho(lifted.period_map(*steps, sch), lp.laws, d, sch)
                       for sch in (lifted.schedule(delta, v, SAMPLE_TIME, delay) for v in ns)])
        out.append(regions.n_edge(st < 1, ns))
    return np.array(out)


def fig_2_4_digital(out_path, *, fast: bool = False) -> dict:
    """Fig. 2.4 redrawn for the digital loop: does a larger delta reach a larger n_edge?

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid, deltas 10 and 40 ms.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``.
    """
    deltas = FAST_DELTAS["2.4"] if fast else DELTAS_2_4
    maps, fig = _boundary_figure("2.4", deltas, out_path, fast)
    n, ke = maps["n"], maps["k_e"]
    cont, samp = _fractions(maps, deltas)
    kes = maps["k_e_sampled"]
    lead, where, example = {}, {}, {}
    for t in DELAYS:
        edges = whole_sample_edges(DELTAS_2_4, t, kes)
        ref = edges[0]
        which = ~np.isinf(ref) & (edges[1:].max(axis=0) > ref)
        lead[_ms(t)] = float(which.mean())
        where[_ms(t)] = [float(kes[which].min()), float(kes[which].max())] if which.any() \
            else None
        if which.any():
            j = int(np.flatnonzero(which)[0])
            i = int(np.argmax(edges[1:, j])) + 1
            example[_ms(t)] = {"k_e": float(kes[j]), "delta_s": DELTAS_2_4[i],
                               "n_edge": float(edges[i, j]), "n_edge_10ms": float(ref[j])}
    facts = {"model": _MODEL, "preset": _PRESET, "sample_time": SAMPLE_TIME,
             "delays_s": list(DELAYS), "deltas_s": list(deltas),
             "stable_fraction_continuous": cont, "stable_fraction_sampled": samp,
             "fraction_of_ke_where_smallest_delta_not_largest_n": lead,
             "ke_range_where_smallest_delta_not_largest_n": where, "example": example,
             "n_edge_grid": "the whole-sample n = k/P of each delta (exact in n)",
             "n_edge_deltas_s": list(DELTAS_2_4),
             "n_edge_ke_points": int(kes.size),
             "grid": [int(n.size), int(ke.size)],
             "grid_sampled": {_ms(d): [int(v.size), int(maps["k_e_sampled"].size)]
                              for d, v in maps["n_sampled"].items()}}
    parts = []
    for t, v in lead.items():
        e = example.get(t)
        parts.append(f"delay {t} {v:.1%}" + (
            f" (k_e {where[t][0]:.3g}-{where[t][1]:.3g} N/m; e.g. at {e['k_e']:.3g} N/m "
            f"n_edge {e['n_edge']:.3g} for {e['delta_s'] * 1e3:.0f} ms against "
            f"{e['n_edge_10ms']:.3g} for 10 ms)" if e else ""))
    grid = (f"measured on {kes.size} k_e values ({KE_LO:g}-{KE_HI:g} N/m) with the whole-sample "
            "n of each delta, so exact in n, comparing delta = "
            + ", ".join(f"{d * 1e3:.0f}" for d in DELTAS_2_4) + " ms"
            + (" (the --fast figure draws 10 and 40 ms only)" if fast else ""))
    measured = (f"Share of the k_e grid where a larger delta reaches a larger n_edge than 10 "
                f"ms at 1 kHz, {grid}: " + "; ".join(parts)
                + ". Stable fractions (10 ms): continuous "
                f"{cont[_ms(deltas[0])]:.3f}, sampled "
                + ", ".join(f"delay {t} {fr[_ms(deltas[0])]:.3f}" for t, fr in samp.items())
                + ".")
    return {"path": save(fig, out_path), "caption": f"{CAPTIONS['2.4-digital']} {measured}",
            "facts": facts, "findings": _findings("2.4-digital", measured)}


def fig_delay_map(out_path, *, fast: bool = False) -> dict:
    """Critical-delay map over (n, k_e) at (2.34), delta = 50 ms, 1 kHz.

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Coarse grid, 4 ms cap.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``; ``facts["probe"]`` the critical delay
        at the grid point nearest the (2.34) point.
    """
    p = POINT_2_34
    nn, nk = DELAY_GRID[fast]
    m = critical_delay_map(p["model"], delta=p["delta"], n=np.linspace(0.0, 1.0, nn),
                           k_e=np.geomspace(KE_LO, KE_HI, nk), sample_time=SAMPLE_TIME,
                           max_delay=DELAY_CAP[fast], preset=p["preset"])
    cap_ms = int(round(m.max_delay / SAMPLE_TIME))
    levels = np.arange(-1.5, cap_ms + 1.0)
    colours = ["0.6"] + [colormaps["viridis"](v) for v in np.linspace(0, 1, cap_ms + 1)]
    cmap = ListedColormap(colours)
    data = np.where(np.isnan(m.critical_delay), -1.0, m.critical_delay / SAMPLE_TIME)
    fig, ax = subplots(figsize=(7.0, 5.2))
    mesh = ax.pcolormesh(m.n_used, m.k_e, data.T, cmap=cmap,
                         norm=BoundaryNorm(levels, cmap.N), shading="nearest", rasterized=True)
    cb = fig.colorbar(mesh, ax=ax, ticks=np.arange(-1, cap_ms + 1))
    cb.ax.set_yticklabels(["unstable"] + [f"{k} ms" for k in range(cap_ms)]
                          + [f">= {cap_ms} ms"])
    ax.plot([p["n"]], [p["k_e"]], "r*", ms=10)
    _axes(ax, "critical sensor delay, rigid-1dof (2.34), $\\delta$ = 50 ms, 1 kHz")
    i = int(np.argmin(abs(m.n_used - p["n"])))
    j = int(np.argmin(abs(np.log(m.k_e / p["k_e"]))))
    probe = {"n": float(m.n_used[i]), "k_e": float(m.k_e[j]),
             "critical_delay": None if np.isnan(m.critical_delay[i, j])
             else float(m.critical_delay[i, j])}
    stable0 = ~np.isnan(m.critical_delay)
    share = {f"{k}ms": float(((m.critical_delay >= k * SAMPLE_TIME) & stable0).mean())
             for k in range(cap_ms + 1)}
    facts = {"model": p["model"], "preset": p["preset"], "delta": p["delta"],
             "sample_time": SAMPLE_TIME, "max_delay": m.max_delay,
             "share_stable_up_to_delay": share, "share_capped": float(m.capped.mean()),
             "probe": probe, "grid": [int(m.n.size), int(m.k_e.size)]}
    pd = probe["critical_delay"]
    measured = ("Measured share of the grid stable for every delay up to: "
                + ", ".join(f"{k} {v:.3f}" for k, v in share.items())
                + f"; at n = {probe['n']:.2f}, k_e = {probe['k_e']:.4g} N/m the critical "
                "delay is " + ("none (unstable without delay)" if pd is None
                               else f"{pd * 1e3:.0f} ms")
                + (", so the thesis's 2 ms is beyond it." if pd is None or pd < 0.002
                   else ", so the thesis's 2 ms is within it."))
    return {"path": save(fig, out_path), "caption": f"{CAPTIONS['2.34-delay']} {measured}",
            "facts": facts, "findings": _findings("2.34-delay", measured)}


def fig_gain_delay_map(out_path, *, fast: bool = False) -> dict:
    """Stability map over (K_p, delay) at the (2.34) point.

    The delay is a whole number of samples, so the map is drawn as one row per delay (no
    contour interpolated through fractional delays) and each row's exact ``rho(Phi) = 1``
    crossings in ``K_p`` are marked (:func:`hybrid_opt.analysis.delay_maps.gain_delay_crossings`).

    Parameters
    ----------
    out_path : str or Path
        PNG to write.
    fast : bool
        Fewer gains and delays.

    Returns
    -------
    dict
        ``{"path", "caption", "facts", "findings"}``; ``facts["critical_k_p"]`` per delay is
        the exact first stable -> unstable crossing from the low end of :data:`KP_RANGE`,
        ``facts["crossings"]`` every crossing, ``facts["largest_stable_k_p"]`` the largest
        grid K_p below which every grid K_p is stable.
    """
    p = POINT_2_34
    delays = [k * SAMPLE_TIME for k in GAIN_DELAYS[fast]]
    g = gain_delay_map(p["model"], delta=p["delta"], n=p["n"], k_e=p["k_e"],
                       sample_time=SAMPLE_TIME, k_p=np.geomspace(*KP_RANGE, KP_POINTS[fast]),
                       delays=delays, preset=p["preset"])
    exact = gain_delay_crossings(p["model"], delta=p["delta"], n=p["n"], k_e=p["k_e"],
                                 sample_time=SAMPLE_TIME, delays=delays, kp_range=KP_RANGE,
                                 preset=p["preset"], points_per_decade=KP_PER_DECADE[fast])
    rho = g.spectral_radius
    fig, ax = subplots(figsize=(7.0, 5.0))
    lg = np.log10(np.maximum(rho, 1e-300))
    ms = g.delay * 1e3
    # centred on rho = 1 with each side stretched to its own range (the stable side is
    # close to 1 here: a symmetric scale would show it white)
    norm = TwoSlopeNorm(0.0, vmin=min(float(lg.min()), -1e-3), vmax=min(max(float(lg.max()),
                                                                            1e-3), 2.0))
    mesh = ax.pcolormesh(g.k_p, ms, lg.T, cmap="RdBu_r", norm=norm, shading="nearest",
                         rasterized=True)
    for y in ms[:-1] + 0.5 * np.diff(ms):  # the rows are the only delays the loop runs
        ax.axhline(y, color="w", linewidth=0.6)
    half = 0.5 * (ms[1] - ms[0]) if ms.size > 1 else 0.5
    for y, c in zip(ms, exact, strict=True):
        for k in c.crossings:
            ax.plot([k, k], [y - half, y + half], color="k", linewidth=1.6)
    ax.plot([], [], color="k", linewidth=1.6, label="exact crossing rho(Phi) = 1")
    ax.plot([1e6], [2.0], "k*", ms=10, label="thesis: $K_p$ = 1e6, 2 ms")
    fig.colorbar(mesh, ax=ax, label="log10 rho(Phi) (blue: stable)")
    ax.set_xscale("log")
    ax.set_xlim(*KP_RANGE)
    ax.set_xlabel("$K_p$ (N/m), $K_d$ = 1.4 sqrt($K_p$ m)")
    ax.set_ylabel("sensor delay (ms, whole samples)")
    ax.set_yticks(ms)
    ax.set_title("rigid-1dof (2.34), n = 0.5, $k_e$ = 100 N/m, $\\delta$ = 50 ms, 1 kHz",
                 fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    largest = {}
    for j, t in enumerate(g.delay):
        ok = rho[:, j] < 1
        k = int(np.argmin(ok)) if not ok.all() else ok.size
        largest[_ms(t)] = float(g.k_p[k - 1]) if k > 0 else None
    critical = {_ms(c.delay): c.critical_gain for c in exact}
    facts = {"model": p["model"], "preset": p["preset"], "n": g.n_used, "k_e": g.k_e,
             "delta": p["delta"], "sample_time": SAMPLE_TIME, "k_p_range": list(KP_RANGE),
             "delays_s": [float(v) for v in g.delay], "largest_stable_k_p": largest,
             "critical_k_p": critical,
             "crossings": {_ms(c.delay): c.crossings for c in exact},
             "stable_intervals": {_ms(c.delay): c.stable_intervals for c in exact},
             "stable_at_range_end": {_ms(c.delay): c.capped for c in exact},
             "rho_at_thesis_gain": {_ms(t): float(rho[int(np.argmin(abs(np.log(g.k_p / 1e6)))),
                                                     j]) for j, t in enumerate(g.delay)},
             "grid": [int(g.k_p.size), int(g.delay.size)]}

    def crit(c) -> str:
        if c.critical_gain is None:
            return (f">= {KP_RANGE[1]:g}" if c.capped else "none") + " N/m"
        more = len(c.crossings) - 1
        return f"{c.critical_gain:.3g} N/m" + (f" (then {more} more crossing(s): "
                                               + ", ".join(f"{v:.3g}" for v in
                                                           c.crossings[1:]) + ")"
                                               if more else "")

    measured = ("Measured exact critical K_p (first rho(Phi) = 1 crossing from "
                f"{KP_RANGE[0]:g} N/m): "
                + ", ".join(f"delay {_ms(c.delay)} {crit(c)}" for c in exact)
                + "; rho at K_p = 1e6: "
                + ", ".join(f"{t} {v:.3g}" for t, v in facts["rho_at_thesis_gain"].items())
                + ".")
    return {"path": save(fig, out_path), "caption": f"{CAPTIONS['2.34-gain-delay']} {measured}",
            "facts": facts, "findings": _findings("2.34-gain-delay", measured)}


#: figure id -> function (ids sort after the thesis figure they redraw)
FIGURES = {"2.3-digital": fig_2_3_digital, "2.4-digital": fig_2_4_digital,
           "2.34-delay": fig_delay_map, "2.34-gain-delay": fig_gain_delay_map}
