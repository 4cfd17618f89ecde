"""The simulation figures of the thesis: 2.5-2.12 (2.8), 3.4-3.5 (3.4), 5.3-5.8 (5.1.6).

Every figure is one row of :data:`SETTINGS` drawn by :func:`_figure`: the position x(t)
(the link position for the flexible joint) under the impedance, admittance, hybrid and
ideal controllers, simulated with :func:`hybrid_opt.simulate` at the thesis's settings
(preset, 80 % mass estimate, 2 ms sensor delay, seeded noise on the measured force,
chapter 5 also unmodeled friction). Runs that blow up are truncated at their blow-up
time, drawn up to it and marked (x and a dotted line). When a run of the thesis setting
diverges, a second panel shows the same runs without the sensor delay; a controller that
still diverges there is also run in continuous time without delay and noise (dashed), so
the caption can say which uncertainty the divergence comes from.

Each ``fig_X_Y(out_path, *, fast=False)`` writes a PNG and returns ``{"path", "caption",
"facts"}``; ``facts`` holds, per run, the measured steady-state error against the ideal
response, overshoot, RMS deviation from the ideal, final position and divergence time
(metrics of a diverged run are None, only its ``diverged_at`` counts).

Choices the thesis leaves open: the noise level (:data:`NOISE`, white, std in N on the
measured F_ext, seed :data:`SEED`), the friction of chapter 5 (:data:`FRICTION`), the run
length (:data:`DURATION`) and the "range of n" of Figs 2.8 and 2.12 (:data:`N_RANGE`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from matplotlib import colormaps

import hybrid_opt.simulate as sim
from hybrid_opt.figures import figure_function, save_figure, subplots

SEED = 0
#: std (N) of the white noise on the measured external force ("input noise")
NOISE = 0.5
#: sensor delay on x, xdot and F_ext (2.8: T_d = 2 ms), also used in 3.4 and 5.1.6
DELAY = 0.002
DELTA = 0.05
#: unmodeled (viscous N s/m, Coulomb N) friction on the link in 5.1.6
FRICTION = (1.0, 0.5)
#: a run whose ``|x|`` exceeds this multiple of x_0 without blowing up counts as unbounded
GROWTH = 10.0
#: run length (s): default and fast
DURATION = {False: 2.0, True: 1.0}
#: the "range of n" of Figs 2.8 and 2.12: default and fast
N_RANGE = {False: (0.1, 0.3, 0.5, 0.7, 0.9), True: (0.1, 0.5, 0.9)}

_RIGID = {"model": "rigid-1dof", "preset": "2.34",
          "options": {"m_hat": 0.8, "delay": DELAY, "noise": NOISE}}
_CH3 = {"model": "rigid-1dof", "preset": "2.34",
        "options": {"m_hat": 0.8, "delay": DELAY, "noise": NOISE, "overrides": {"K_p": 1e4}}}
_FLEX = {"model": "flexible-1dof", "preset": "5.58",
         "options": {"m_hat": 0.8 * 3.6, "delay": DELAY, "noise": NOISE, "friction": FRICTION}}

_WHY_2 = ("Why they differ: with K_p = 1e6 and m = 1 the admittance position loop runs at "
          "about 1000 rad/s, and a 2 ms sensor delay (sampled at 1 ms) removes its phase "
          "margin - the loop diverges for any delay >= 1 ms, so only the short impedance "
          "phases keep the hybrid controller alive for small n. The mass error alone only "
          "changes the impedance transient (its static terms do not contain m), so the "
          "impedance controller shows no steady-state error beyond the noise here.")
_WHY_3 = ("Why they differ: with K_p = 1e4 the admittance loop tolerates the 2 ms delay; "
          "its deviation from the ideal (the static position error F_ext / K_p of the "
          "set-point position controller) is of the order of k_e x / K_p = 5 mm, so the "
          "effects the thesis describes are present but small at this scale.")
_WHY_5 = ("Why they differ: at preset 5.58 the admittance mode of flexible-1dof is unstable "
          "even in continuous time (eigenvalues +8.5 +- 46i with the literal reading of the "
          "torque feedback K_T K_m^-1 F), and sampled at 1 ms its stiff motor loop diverges "
          "within about 10 ms; with the 2 ms delay the impedance controller diverges too. "
          "The thesis's curves cannot be reproduced at these settings.")

_SOFT, _STIFF = "Soft contact", "Stiff contact"


@dataclass(frozen=True)
class FigureSetting:
    """One figure: the case, the hybrid n values and what the thesis shows."""

    number: str
    model: str
    preset: str
    k_e: float
    ns: tuple[float, ...] | None  # None: the range N_RANGE
    thesis: str
    why: str
    options: dict = field(default_factory=dict)

    @property
    def contact(self) -> str:
        """The thesis's name of the contact (soft for ``k_e <= 100`` N/m, else stiff)."""
        return _SOFT if self.k_e <= 100 else _STIFF


def _row(number, base, k_e, ns, thesis, why):
    return FigureSetting(number, base["model"], base["preset"], k_e, ns, thesis, why,
                         base["options"])


SETTINGS: dict[str, FigureSetting] = {s.number: s for s in [
    _row("2.5", _RIGID, 100.0, (0.9,), "admittance, hybrid and ideal responses lie close "
         "together; the impedance response lags and keeps a steady-state error.", _WHY_2),
    _row("2.6", _RIGID, 100.0, (0.1,), "the hybrid response closely follows the impedance "
         "response.", _WHY_2),
    _row("2.7", _RIGID, 100.0, (0.5,), "the hybrid response lies midway between the "
         "impedance and admittance responses.", _WHY_2),
    _row("2.8", _RIGID, 100.0, None, "the hybrid response moves from the impedance to the "
         "admittance response as n grows, like an n-weighted average.", _WHY_2),
    _row("2.9", _RIGID, 1000.0, (0.9,), "hybrid and admittance responses are close, but "
         "the admittance controller does not reach the desired response.", _WHY_2),
    _row("2.10", _RIGID, 1000.0, (0.1,), "the hybrid response closely follows the impedance "
         "response.", _WHY_2),
    _row("2.11", _RIGID, 1000.0, (0.5,), "the hybrid response lies midway between the "
         "impedance and admittance responses.", _WHY_2),
    _row("2.12", _RIGID, 1000.0, None, "the hybrid response moves from the impedance to "
         "the admittance response as n grows.", _WHY_2),
    _row("3.4", _CH3, 100.0, (0.9,), "the hybrid response no longer approximates the "
         "admittance response and has a steady-state error; the admittance response no "
         "longer follows the ideal one.", _WHY_3),
    _row("3.5", _CH3, 100.0, (0.5,), "the hybrid response is not an average of impedance "
         "and admittance; it has a larger steady-state error than the impedance "
         "controller.", _WHY_3),
    _row("5.3", _FLEX, 100.0, (0.1,), "the hybrid response is almost identical to the "
         "passive impedance response.", _WHY_5),
    _row("5.4", _FLEX, 100.0, (0.5,), "raising n to 0.5 moves the hybrid response toward "
         "the admittance response and improves it.", _WHY_5),
    _row("5.5", _FLEX, 100.0, (0.9,), "the hybrid response approaches but does not reach "
         "the admittance response (flexibility of the inner position loop).", _WHY_5),
    _row("5.6", _FLEX, 1000.0, (0.1,), "the hybrid response is almost identical to the "
         "passive impedance response.", _WHY_5),
    _row("5.7", _FLEX, 1000.0, (0.5,), "the hybrid response shifts toward the admittance "
         "response.", _WHY_5),
    _row("5.8", _FLEX, 1000.0, (0.9,), "the hybrid response is closer to the admittance "
         "response, a deviation remains.", _WHY_5),
]}

_METRICS = ("steady_state_error", "overshoot_percent", "rms_vs_ideal", "final_position")


def _runs(s: FigureSetting, fast: bool) -> list[tuple[str, str, float]]:
    """(label, controller, n) of the figure's runs."""
    ns = N_RANGE[fast] if s.ns is None else s.ns
    out = [("ideal", "ideal", 0.5), ("impedance", "impedance", 0.5),
           ("admittance", "admittance", 0.5)]
    return out + [(f"hybrid n = {n:g}", "hybrid", n) for n in ns]


def _simulate(s: FigureSetting, controller: str, n: float, fast: bool, **change):
    opts = dict(s.options) | change
    return sim.simulate(s.model, controller=controller, n=n, delta=DELTA, k_e=s.k_e,
                        duration=DURATION[fast], preset=s.preset, seed=SEED,
                        on_diverge="truncate", **opts)


def _facts(r) -> dict:
    div = r.diverged_at
    out = {k: (None if div is not None or r.metrics[k] is None else float(r.metrics[k]))
           for k in _METRICS}
    grows = div is None and float(np.max(np.abs(r.states["x"]))) > GROWTH * r.params["x0"]
    return out | {"diverged_at": div, "unbounded": grows}


def _summary(label: str, f: dict) -> str:
    if f["diverged_at"] is not None:
        return f"{label} diverges at t = {f['diverged_at']:.3g} s"
    if f["unbounded"]:
        return (f"{label} grows without bound (x(T) = {f['final_position']:.3g} m, no "
                "blow-up within the run)")
    over = f["overshoot_percent"]
    return (f"{label}: x(T) = {f['final_position']:.4g} m, steady-state error "
            f"{f['steady_state_error']:+.2g} m, overshoot "
            f"{'undefined' if over is None else f'{over:.3g} %'}, "
            f"rms vs ideal {f['rms_vs_ideal']:.2g} m")


def _style(label: str, k: int, count: int) -> dict:
    if label == "ideal":
        return {"color": "k", "linestyle": "--", "linewidth": 1.6}
    if label == "impedance":
        return {"color": "tab:blue", "linewidth": 1.6}
    if label == "admittance":
        return {"color": "tab:orange", "linewidth": 1.6}
    if count == 1:
        return {"color": "tab:green", "linewidth": 1.6}
    return {"color": colormaps["viridis"](0.15 + 0.7 * k / max(count - 1, 1)), "linewidth": 1.3}


def _draw(ax, curves: list[tuple[str, object, dict]], title: str, ylabel: str) -> None:
    """Plot the curves; diverged ones end in an x at their blow-up time (clipped)."""
    good = [r.states["x"] for _, r, _ in curves if r.diverged_at is None]
    allx = np.concatenate(good) if good else np.concatenate(
        [r.states["x"] for _, r, _ in curves])
    lo, hi = float(np.min(allx)), float(np.max(allx))
    pad = 0.1 * max(hi - lo, 0.1)
    lo, hi = lo - pad, hi + pad
    for label, r, style in curves:
        name = label
        if r.diverged_at is not None:
            name = f"{label} (diverges at {r.diverged_at:.3g} s)"
        thin = {"linewidth": 0.9, "alpha": 0.6} if r.diverged_at is not None else {}
        ax.plot(r.t, r.states["x"], label=name, **(style | thin))
        if r.diverged_at is not None:
            y_end = float(np.clip(r.states["x"][-1], lo, hi))
            ax.axvline(r.diverged_at, color=style["color"], linestyle=":", linewidth=1)
            ax.plot([r.diverged_at], [y_end], marker="x", markersize=9, mew=2,
                    color=style["color"])
    ax.set_ylim(lo, hi)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def _figure(number: str, out_path, *, fast: bool = False, overrides: dict | None = None
            ) -> dict:
    """The generic figure: runs, plot, facts and caption of ``SETTINGS[number]``
    (``overrides``: parameter values replacing the setting's, e.g. a lower ``K_p``)."""
    s = SETTINGS[number]
    if overrides:
        s = replace(s, options=s.options | {"overrides": s.options.get("overrides", {})
                                            | dict(overrides)})
    runs = _runs(s, fast)
    main = {label: _simulate(s, c, n, fast) for label, c, n in runs}
    facts = {"runs": {label: _facts(r) for label, r in main.items()}}
    count = len(runs) - 3
    styles = {label: _style(label, k - 3, count) for k, (label, _, _) in enumerate(runs)}
    diverged = any(r.diverged_at is not None for r in main.values())

    nodelay, continuous = {}, {}
    if diverged:
        nodelay = {label: _simulate(s, c, n, fast, delay=0.0) for label, c, n in runs}
        facts["no_delay"] = {label: _facts(r) for label, r in nodelay.items()}
        for label, c, n in runs:
            if nodelay[label].diverged_at is not None:
                continuous[label] = _simulate(s, c, n, fast, delay=0.0, noise=0.0,
                                              sample_time=0.0)
        if continuous:
            facts["continuous_no_delay_no_noise"] = {
                label: _facts(r) for label, r in continuous.items()}

    flexible = s.model.startswith("flexible")
    ylabel = "link position x (m)" if flexible else "position x (m)"
    ns_text = ("a range of n" if s.ns is None else f"n = {s.ns[0]:g}")
    headline = f"{s.contact} position response for delta = {DELTA * 1e3:g} ms and {ns_text}"
    case = (f"{s.model}, preset {s.preset}"
            + (", K_p = 1e4 N/m" if "overrides" in SETTINGS[number].options else "")
            + "".join(f", {k} = {v:.4g}" for k, v in (overrides or {}).items())
            + f", k_e = {s.k_e:g} N/m, m_hat = 80 % m, {DELAY * 1e3:g} ms delay, "
            f"noise {NOISE:g} N (seed {SEED})"
            + (f", friction {FRICTION[0]:g} N s/m + {FRICTION[1]:g} N" if flexible else ""))

    fig, axes = subplots(1, 2 if diverged else 1, figsize=(12, 4.6) if diverged
                             else (7, 4.6), squeeze=False)
    # with overrides the runs are not the thesis's setting: the panel names what changed
    setting = ("thesis setting" if not overrides else "thesis setting but " + ", ".join(
        f"{k} = {v:.3g}" for k, v in overrides.items()))
    _draw(axes[0, 0], [(label, r, styles[label]) for label, r in main.items()],
          f"(a) {setting} ({DELAY * 1e3:g} ms delay)" if diverged else setting, ylabel)
    if diverged:
        curves = [(label, r, styles[label]) for label, r in nodelay.items()]
        curves += [(f"{label}, continuous, no noise", r, styles[label] | {"linestyle": "-."})
                   for label, r in continuous.items()]
        _draw(axes[0, 1], curves, "(b) same without sensor delay"
              + ("; dash-dot: continuous, no noise" if continuous else ""), ylabel)
    fig.suptitle(f"Figure {number}: {headline}\n{case}", fontsize=11 if diverged else 9)
    fig.tight_layout()
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out_path)

    simulated = "; ".join(_summary(k, v) for k, v in facts["runs"].items() if k != "ideal")
    parts = [f"Figure {number}: {headline} ({case}).",
             f"Thesis: {s.thesis}",
             "Simulation: " + simulated + "."]
    if diverged:
        parts.append("Without the sensor delay: " + "; ".join(
            _summary(k, v) for k, v in facts["no_delay"].items() if k != "ideal") + ".")
        if continuous:
            parts.append("In continuous time without delay and noise: " + "; ".join(
                _summary(k, v) for k, v in facts["continuous_no_delay_no_noise"].items())
                + ".")
        parts.append(s.why)
    elif s.why:
        parts.append(s.why)
    findings = {"thesis": s.thesis.strip(), "simulation": simulated.strip().rstrip("."),
                "why": s.why.strip() or None}
    return {"path": str(out_path), "caption": " ".join(parts), "facts": facts,
            "findings": findings}


def _maker(number: str):
    return figure_function(_figure, number)


fig_2_5 = _maker("2.5")
fig_2_6 = _maker("2.6")
fig_2_7 = _maker("2.7")
fig_2_8 = _maker("2.8")
fig_2_9 = _maker("2.9")
fig_2_10 = _maker("2.10")
fig_2_11 = _maker("2.11")
fig_2_12 = _maker("2.12")
fig_3_4 = _maker("3.4")
fig_3_5 = _maker("3.5")
fig_5_3 = _maker("5.3")
fig_5_4 = _maker("5.4")
fig_5_5 = _maker("5.5")
fig_5_6 = _maker("5.6")
fig_5_7 = _maker("5.7")
fig_5_8 = _maker("5.8")

FIGURES = {
    "2.5": fig_2_5, "2.6": fig_2_6, "2.7": fig_2_7, "2.8": fig_2_8, "2.9": fig_2_9,
    "2.10": fig_2_10, "2.11": fig_2_11, "2.12": fig_2_12, "3.4": fig_3_4, "3.5": fig_3_5,
    "5.3": fig_5_3, "5.4": fig_5_4, "5.5": fig_5_5, "5.6": fig_5_6, "5.7": fig_5_7,
    "5.8": fig_5_8,
}

#: the thesis's caption and what it shows; the simulated numbers are in each result
CAPTIONS = {
    k: (f"Figure {k}: {s.contact} position response for delta = 50 ms and "
        + ("a range of n values" if s.ns is None else f"n = {s.ns[0]:g}")
        + (", K_p = 10000 N/m" if k.startswith("3.") else "") + f". Thesis: {s.thesis}")
    for k, s in SETTINGS.items()
}


def redraw(number: str, out_path, *, fast: bool = False, overrides: dict) -> dict:
    """Figure ``number`` of :data:`SETTINGS` drawn with parameter ``overrides`` (e.g. the
    largest ``K_p`` the digital loop survives); returns what the figure functions return.

    Parameters
    ----------
    number : str
        A figure of :data:`SETTINGS`.
    out_path : str or Path
        PNG to write.
    fast : bool
        Shorter runs.
    overrides : dict
        Parameter values replacing the setting's (``{"K_p": 3e5}``).
    """
    if number not in SETTINGS:
        raise KeyError(number)
    return _figure(number, out_path, fast=fast, overrides=overrides)


def make_all(out_dir, *, fast: bool = False) -> dict[str, dict]:
    """All figures as ``fig_<number>.png`` in ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Folder of the PNGs.
    fast : bool
        The figures' fast mode.
    """
    out = Path(out_dir)
    return {k: f(out / f"fig_{k.replace('.', '_')}.png", fast=fast) for k, f in FIGURES.items()}
