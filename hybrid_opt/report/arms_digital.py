"""The report study *The Panda as it runs*: the 7-DOF arm's stability map, continuous beside
the digital loop at 1 kHz (issue 18 item 5).

``rigid-ndof-linear`` with the Franka Panda's joint-space parameters at its ``default``
pose (:func:`hybrid_opt.models.robots.panda`, example-robot-data), ``K_p = 1e4 I``, the
contact a stiffness along world z at the tool frame (``k_e J_z^T J_z``), ``delta = 50 ms``:
``rho`` over ``(n, k_e)`` of the continuous ``A_dis`` (2.28) and of the digital loop's
``Phi`` (:mod:`hybrid_opt.digital.arms`: ZOH at ``T_s = 1 ms``, sensor delay of 0, 1 and
2 samples), and the critical-delay map (the largest delay ``D`` such that every delay
``0 .. D`` samples is stable, up to a cap). The text counts where the continuous map is
optimistic (it calls a point stable that the digital loop is not) and gives the issue's
point. Without example-robot-data the study is *skipped* with the reason.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hybrid_opt.analysis.stability import stability_map
from hybrid_opt.figures import save_figure
from hybrid_opt.figures.arms_digital import arm_digital_figure
from hybrid_opt.models.robots import RobotInputError, arm_parameters, panda

__all__ = ["arms_digital_study", "panda_digital_maps", "MODEL", "K_P", "SAMPLE_TIME",
           "DELAYS", "POINT"]

MODEL = "rigid-ndof-linear"
K_P = 1e4
DELTA = 0.05
SAMPLE_TIME = 1e-3
#: the delays of the side-by-side maps (samples)
DELAYS = (0, 1, 2)
#: (n, k_e) grid and the critical-delay cap (samples), full and fast
GRID = {False: (np.linspace(0.0, 1.0, 21), np.geomspace(1e2, 1e7, 21), 10),
        True: (np.array([0.2, 0.7]), np.array([1e4, 1e6]), 2)}
#: the issue's point: continuous rho 0.804, the 1 kHz simulation grows
POINT = (0.7, 1e6)


def panda_parameters() -> dict:
    """The keywords of the Panda's ``rigid-ndof-linear`` at ``K_p = 1e4 I``, contact along
    z (raises :class:`~hybrid_opt.models.robots.RobotInputError` without
    example-robot-data or pinocchio)."""
    setup = arm_parameters(MODEL, panda(), None, np.array([0.0, 0.0, 1.0]))
    return {**setup.overrides, **setup.defaults, "ke_shape": setup.ke_shape,
            "dof": setup.dof, "K_p": K_P}


def panda_digital_maps(n, k_e, delay_cap: int, params: dict | None = None) -> dict:
    """``rho`` maps on ``n x k_e``: ``continuous``, ``digital`` (``{d: map}`` for
    ``d = 0 .. max(delay_cap, DELAYS)``), ``critical`` (samples; -1: unstable at d = 0),
    ``n_used`` (the whole-sample n of the digital rows).

    Parameters
    ----------
    n : array_like
        The ``n`` values of the grid.
    k_e : array_like
        Stiffnesses along z (N/m) of the grid.
    delay_cap : int
        The largest delay (samples of 1 ms) searched for the critical delay.
    params : dict or None
        The Panda's model parameters (None: :func:`panda_parameters`).
    """
    p = panda_parameters() if params is None else params
    cont = np.asarray(stability_map(MODEL, delta=DELTA, n=n, k_e=k_e, **p).rho)
    dig, n_used = {}, None
    for d in range(max(delay_cap, max(DELAYS)) + 1):
        m = stability_map(MODEL, delta=DELTA, n=n, k_e=k_e, sample_time=SAMPLE_TIME,
                          delay=d * SAMPLE_TIME, **p)
        dig[d], n_used = np.asarray(m.rho), np.asarray(m.n)
    crit = np.full(cont.shape, delay_cap, dtype=int)
    for d in range(delay_cap, -1, -1):  # the first unstable delay, minus one
        crit[~(dig[d] < 1)] = d - 1
    return {"continuous": cont, "digital": dig, "critical": crit, "n_used": n_used}


def _edge(row: np.ndarray, ke: np.ndarray) -> str:
    """The largest k_e of the grid up to which the row is stable from its low end."""
    ok = row < 1
    if not ok[0]:
        return "unstable"
    k = int(np.argmin(ok)) if not ok.all() else ok.size
    return f"{ke[k - 1]:.3g}"


def arms_digital_study(out_dir: Path, fast: bool) -> dict:
    """The Panda as it runs: continuous and digital (1 kHz, 0/1/2 ms) stability maps.

    Parameters
    ----------
    out_dir : pathlib.Path
        Directory the study's figure is written to.
    fast : bool
        The coarse grid of ``reproduce --fast``.
    """
    title = "The Panda as it runs: continuous and digital stability maps (1 kHz)"
    try:
        params = panda_parameters()
    except RobotInputError as exc:
        return {"id": "arms-digital", "title": title, "status": "skipped",
                "reason": str(exc), "columns": [], "rows": [], "findings": []}
    ns, kes, cap = GRID[fast]
    maps = panda_digital_maps(ns, kes, cap, params)
    cont, dig = maps["continuous"], maps["digital"]
    total = cont.size
    stable_c = cont < 1
    counts = []
    for d in DELAYS:
        opt = stable_c & ~(dig[d] < 1)
        counts.append((d, int((dig[d] < 1).sum()), int(opt.sum()),
                       kes[opt.any(axis=0)].min() if opt.any() else None))
    pn, pk = POINT
    pt_c = float(stability_map(MODEL, delta=DELTA, n=pn, k_e=pk, **params).rho[0, 0])
    pt_d = [float(stability_map(MODEL, delta=DELTA, n=pn, k_e=pk, sample_time=SAMPLE_TIME,
                                delay=d * SAMPLE_TIME, **params).rho[0, 0]) for d in DELAYS]
    findings = [
        f"The continuous map calls {int(stable_c.sum())} of {total} grid points stable; the "
        "digital loop at 1 kHz " + "; ".join(
            f"with {d} ms delay {s} stable (the continuous map optimistic at {o} point"
            + ("s" if o != 1 else "")
            + (f", the softest at k_e = {k:.3g} N/m" if k is not None else "") + ")"
            for d, s, o, k in counts) + ".",
        f"At n = {pn:g}, k_e = {pk:g} N/m along z: rho(A_dis) = {pt_c:.4g} (stable) but "
        "rho(Phi) = " + ", ".join(f"{r:.4g} ({d} ms)" for d, r in zip(DELAYS, pt_d,
                                                                       strict=True))
        + ": the 1 kHz loop diverges where the continuous analysis promises convergence.",
        f"Critical delay (largest D with every delay 0..D samples stable, cap {cap}): "
        f"{int((maps['critical'] >= 2).sum())} of {total} points survive the thesis's 2 ms, "
        f"{int((maps['critical'] < 0).sum())} are unstable without delay.",
    ]
    name = "study-arms-digital.png"
    fig = arm_digital_figure(ns, kes, cont, {d: dig[d] for d in DELAYS}, maps["critical"],
                             title=f"Panda ({MODEL}, K_p = {K_P:g} I, contact along z), "
                                   f"delta = {DELTA * 1e3:g} ms, T_s = 1 ms", delay_cap=cap)
    save_figure(fig, out_dir / name)
    rows = []
    for i, nv in enumerate(ns):
        rows.append([f"{nv:.3g}", _edge(cont[i], kes)]
                    + [_edge(dig[d][i], kes) for d in DELAYS]
                    + [str(int(maps["critical"][i, 0]))])
    text = (f"The 7-DOF Franka Panda (example-robot-data, default pose, tool frame "
            f"panda_hand_tcp) as {MODEL} with K_p = {K_P:g} I and a contact of stiffness "
            f"k_e along world z (k_e J_z^T J_z), delta = {DELTA * 1e3:g} ms, on a "
            f"{ns.size} x {kes.size} grid of (n, k_e in [{kes[0]:.3g}, {kes[-1]:.3g}] N/m). "
            "Left: rho(A_dis) of the continuous analysis; then rho(Phi) of the digital loop "
            "(hybrid_opt.digital.arms: zero-order hold at 1 ms, position, velocity and force "
            "delayed by 0, 1, 2 samples, reset from the delayed measurement); right: the "
            "critical delay. " + " ".join(findings) + " Table: per n, the largest k_e of "
            "the grid up to which the loop is stable from the softest contact, and the "
            f"critical delay at the softest, k_e = {kes[0]:.3g} N/m (samples).")
    return {"id": "arms-digital", "title": title, "text": text, "figure": name,
            "columns": ["n", "continuous", *[f"digital {d} ms" for d in DELAYS],
                        "critical delay (softest k_e)"],
            "rows": rows, "findings": findings,
            "point": {"n": pn, "k_e": pk, "continuous": pt_c,
                      "digital": dict(zip(DELAYS, pt_d, strict=True))}}
