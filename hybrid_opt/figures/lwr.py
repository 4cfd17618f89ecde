"""The chapter-6 experiment figures of the thesis, in simulation: 6.3-6.16.

The KUKA-DLR LWR joint ``lwr-joint`` at preset ``6.5`` ((6.1)-(6.14): flexible joint,
motor damping, gravity ``g(q) = -73 sin q``) under the impedance (6.7), admittance (6.11)
and hybrid controllers with ``delta = 25 ms``, simulated with :func:`hybrid_opt.simulate`.
Every figure is one row of :data:`SETTINGS` drawn by :func:`_figure`: the joint angle
``q(t)`` in degrees, for a sweep of ``n`` or of ``K_pa``.

The hybrid reset (6.15) is ``qdot_d = u_h + u_p`` with ``u_h = K_h X_i(t_k)`` and
``u_p = K_pa tau_ext`` (6.20).  The simulator's ``k_h`` multiplies the state at the switch
``t_k + (1 - n) delta``, so ``u_h`` is applied in the thesis's switch form (3.94), (6.16):
``k_h = K_switch = K_h expm(-A_i (1 - n) delta)`` with ``A_i`` of the same linear design
model at ``k_e = 0`` (:func:`hybrid_opt.design.moore_penrose.switch_gain`; ``K_switch =
K_h`` at ``n = 1``).  As the thesis does for (6.16) by linearising about the
operating point, ``K_h`` is the Moore-Penrose gain of the *linear* flexible joint
``flexible-1dof-pd`` at the LWR parameters (preset ``6.5``, which ignores ``D_m`` and
gravity), from :func:`hybrid_opt.design.moore_penrose.moore_penrose_gain` with
``desired="passive"`` (6.2) or ``desired="combined"``, ``gamma = (1 - n)^2`` (6.3, (6.21)).
It is designed at ``k_e = 0``: the operating point is the free-space equilibrium, and at
the contact point the force is zero; the environment enters the reset only through
``K_pa`` (the split of (6.15) into a homogeneous ``u_h`` and a forced ``u_p``).

Choices the thesis leaves open (stated in every caption): the step (``q`` starts at 0 and
``q_0 = 10`` degrees; in contact the surface is at ``q = 0`` with zero force, as in the
experiment), the environment stiffnesses :data:`K_SOFT` and :data:`K_HARD` (unilateral
surface), no sensor delay or noise, the run length :data:`DURATION` and the sample time
:data:`DT` (0.5 ms so that ``n delta`` is a whole number of samples for n in steps of 0.1).

Figs 6.4 and 6.11 ("ignoring gravity") repeat the free-space runs of 6.3 and 6.10 with
``gravity_compensation=False``: the thesis applies "the gravity free control in the system
with gravity" (section 6.2; "without gravity compensation", section 6.3), read as every
gravity term of the controller set to zero -- ``g(qbar_l)`` of (6.7), ``g`` inside ``l(q)``
and so inside ``qbar_l`` (6.8)-(6.10), ``(K_m + K_T + K_p) K_m^-1 g(q_d)`` of (6.11) and
hence the reset (6.14) -- while the plant keeps ``g(q) = -73 sin q`` (6.1), (6.5).  Their
captions compare the simulated final angles with the static equilibria of the two laws
(:func:`static_equilibria`).  :data:`UNAVAILABLE` is empty.

Each ``fig_6_X(out_path, *, fast=False)`` writes a PNG and returns ``{"path", "caption",
"facts"}``; ``facts["runs"][label]`` holds the final angle ``q_final_deg``, the
peak-to-peak amplitude over the last :data:`TAIL` s ``tail_pp_deg`` and ``diverged_at``
(metrics of a diverged run are None), and for hybrid runs ``K_h`` and the spectral radius
of the linear design's closed loop ``rho_design`` and ``K_switch`` (the gain passed to the
simulator); the gravity-free figures add
``facts["gravity"]`` (hand-computed static angles, the same runs with compensation, the
hybrid q(T) and mean q_d per settled n).
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import colormaps

from hybrid_opt.design.lwr_experiment import (  # noqa: F401 - the experiment, re-exported
    DELTA,
    DESIGN_MODEL,
    DT,
    DURATION,
    DURATION_NOGRAV,
    K_HARD,
    K_SOFT,
    MODEL,
    PRESET,
    STEP,
    design_gain,
    duration,
    run,
    static_equilibria,
    switch_design_gain,
)
from hybrid_opt.figures import figure_function, save_figure, subplots

#: window (s) at the end of a run over which the steady-state amplitude is measured
TAIL = 0.5
#: a run whose ``|q|`` exceeds this (deg) without blowing up counts as unbounded
UNBOUNDED_DEG = 90.0
#: n sweeps (6.3, 6.6, ...: 1 to 0 in steps of 0.1) and K_pa sweeps (6.5, 6.7, ...)
N_SWEEP = {False: tuple(round(1.0 - 0.1 * k, 1) for k in range(11)), True: (1.0, 0.5, 0.0)}
KPA_SWEEP = {False: (0.005, 0.0, -0.001, -0.002, -0.003, -0.004, -0.005),
             True: (0.005, 0.0, -0.005)}

#: p-p amplitude (deg) over the last TAIL below which a gravity-free hybrid run counts as
#: settled (its sag is reported)
SETTLED_PP_DEG = 1.0
#: figures that cannot be made (id -> why); none since ``gravity_compensation`` exists
UNAVAILABLE: dict[str, str] = {}
#: what "ignoring gravity" means in the simulation (captions of 6.4 and 6.11)
_NOGRAV = ("ignoring gravity: every controller gravity term is zero -- g(qbar_l) in (6.7), "
           "g in l(q) and so in qbar_l (6.8)-(6.10), (K_m + K_T + K_p) K_m^-1 g(q_d) in "
           "(6.11) and so in the reset (6.14) -- while the plant keeps g(q) = -73 sin q "
           "(the thesis's 'gravity free control in the system with gravity'; simulate "
           "option gravity_compensation=False)")

_PASSIVE = "using the passive impedance as the desired behavior"
_COMBINED = ("using a combination of passive impedance and rigid impedance as the desired "
             "behavior")


@dataclass(frozen=True)
class LwrSetting:
    """One figure: environment, desired behaviour, which parameter is swept, thesis text."""

    number: str
    env: str  # "free", "soft", "hard"
    desired: str  # "passive", "combined"
    sweep: str  # "n" or "k_pa"
    fixed: float  # K_pa of an n sweep, n of a K_pa sweep
    thesis: str
    gravity: bool = True  # the controller compensates gravity (False: "ignoring gravity")

    @property
    def k_e(self) -> float:
        """Joint stiffness of the setting's environment (Nm/rad; 0 in free space)."""
        return {"free": 0.0, "soft": K_SOFT, "hard": K_HARD}[self.env]

    @property
    def title(self) -> str:
        """The thesis's figure title for this setting."""
        what = _PASSIVE if self.desired == "passive" else _COMBINED
        if self.env == "free":
            tail = "" if self.gravity else (" ignoring gravity" if self.desired == "passive"
                                            else " while ignoring gravity")
            return (f"Free Space Hybrid Response for Different n values with delta = 25 ms, "
                    f"and {what}{tail}")
        kind = "Soft" if self.env == "soft" else "Hard"
        if self.sweep == "k_pa":
            return (f"{kind} contact position response for delta = 25 ms, n = "
                    f"{self.fixed:g}, and varying K_pa values while {what}")
        return (f"{kind} contact position response for delta = 25 ms, K_pa = {self.fixed:g}, "
                f"and varying n while {what}")


SETTINGS: dict[str, LwrSetting] = {s.number: s for s in [
    LwrSetting("6.3", "free", "passive", "n", 0.0,
               "little deviation between the passive impedance controlled system and the "
               "hybrid system for all n (gravity feedback tuned for the impedance "
               "controller)."),
    LwrSetting("6.4", "free", "passive", "n", 0.0,
               "with gravity not considered, a large steady-state error under the passive "
               "impedance controller and virtually none under the admittance controller; "
               "the hybrid error lies between the two and decreases as n increases, but "
               "the hybrid controller does not closely approximate the admittance one "
               "(ascribed to position-gain limits from torque limits and noise).",
               gravity=False),
    LwrSetting("6.5", "soft", "passive", "k_pa", 1.0,
               "a small change of the steady state as K_pa varies; as K_pa decreases the "
               "response converges faster."),
    LwrSetting("6.6", "soft", "passive", "n", 0.005,
               "a small change of the steady state with n; convergence gets noticeably "
               "faster as n decreases; large overshoot and oscillation for small n."),
    LwrSetting("6.7", "hard", "passive", "k_pa", 1.0,
               "a slight variation of the mean steady state; for smaller K_pa no steady "
               "state is reached, a high-frequency vibration about a mean value instead."),
    LwrSetting("6.8", "hard", "passive", "n", 0.005,
               "n changes the steady-state behaviour and can produce persistent "
               "excitation; the response resembles the passive impedance one as n -> 0."),
    LwrSetting("6.9", "hard", "passive", "n", -0.005,
               "as Fig. 6.8: n changes the steady state, persistent excitation possible, "
               "closer to passive impedance as n -> 0."),
    LwrSetting("6.10", "free", "combined", "n", 0.0,
               "the transient changes with n (small n close to passive impedance, large n "
               "close to admittance); the steady state of the hybrid controller hardly "
               "varies with n and differs from the admittance one."),
    LwrSetting("6.11", "free", "combined", "n", 0.0,
               "without gravity compensation a large change of the steady state with n: "
               "equal to the passive impedance one at n = 0 and approaching the admittance "
               "one as n -> 1, but never reaching it (ascribed to low position gains "
               "constrained by the hardware).", gravity=False),
    LwrSetting("6.12", "soft", "combined", "k_pa", 1.0,
               "the steady state and the rate of convergence change with K_pa."),
    LwrSetting("6.13", "soft", "combined", "n", 0.005,
               "steady state and transient vary noticeably with n: as n decreases the "
               "steady-state position decreases and convergence gets faster, except a jump "
               "from n = 0.1 to n = 0 (higher steady state, much slower)."),
    LwrSetting("6.14", "hard", "combined", "k_pa", 1.0,
               "high-frequency vibration increases as K_pa decreases and persists, no "
               "steady state is reached."),
    LwrSetting("6.15", "hard", "combined", "n", 0.005,
               "the steady state changes drastically from n = 0.2 to 0.1; the "
               "high-frequency vibration decreases as n decreases."),
    LwrSetting("6.16", "hard", "combined", "n", -0.005,
               "the large steady-state change occurs from n = 0.3 to 0.2; the "
               "high-frequency vibration is larger for larger n."),
]}


def _facts(r) -> dict:
    if r.diverged_at is not None:
        return {"q_final_deg": None, "tail_pp_deg": None, "diverged_at": r.diverged_at,
                "unbounded": True}
    q = np.rad2deg(r.states["q"])
    tail = q[r.t >= r.t[-1] - TAIL]
    return {"q_final_deg": float(q[-1]), "tail_pp_deg": float(tail.max() - tail.min()),
            "diverged_at": None, "unbounded": bool(np.abs(q).max() > UNBOUNDED_DEG)}


def _runs(s: LwrSetting, fast: bool) -> list[tuple[str, str, float, float]]:
    """(label, controller, n, K_pa) of the figure's runs."""
    out = [("impedance", "impedance", 0.0, 0.0), ("admittance", "admittance", 0.0, 0.0)]
    if s.sweep == "n":
        return out + [(f"hybrid n = {n:g}", "hybrid", n, s.fixed) for n in N_SWEEP[fast]]
    return out + [(f"hybrid K_pa = {k:g}", "hybrid", s.fixed, k) for k in KPA_SWEEP[fast]]


def _summary(label: str, f: dict) -> str:
    if f["diverged_at"] is not None:
        return f"{label} diverges at t = {f['diverged_at']:.3g} s"
    if f["unbounded"]:
        return (f"{label} grows beyond {UNBOUNDED_DEG:g} deg (q(T) = {f['q_final_deg']:.3g} "
                "deg, no blow-up within the run)")
    return (f"{label}: q(T) = {f['q_final_deg']:.3g} deg, p-p {f['tail_pp_deg']:.2g} deg "
            f"over the last {TAIL:g} s")


def _case(s: LwrSetting, fast: bool) -> str:
    env = ("free space" if s.env == "free" else
           f"{s.env} unilateral surface at q = 0, k_e = {s.k_e:g} Nm/rad (chosen; not given "
           "in the thesis)")
    want = ("passive desired behaviour" if s.desired == "passive"
            else "combined desired behaviour, gamma = (1 - n)^2")
    return (f"{MODEL}, preset {PRESET}, step q: 0 -> {np.rad2deg(STEP):g} deg, {env}, "
            f"{want}, delta = {DELTA * 1e3:g} ms, sample time {DT * 1e3:g} ms, no delay or "
            f"noise, T = {duration(s.gravity, fast):g} s"
            + ("" if s.gravity else "; controller gravity terms zero, plant keeps "
               "g(q) = -73 sin q"))


def _figure(number: str, out_path, *, fast: bool = False) -> dict:
    """The generic figure: runs, plot, facts and caption of ``SETTINGS[number]``."""
    s = SETTINGS[number]
    runs = _runs(s, fast)
    results, facts = {}, {}
    for label, c, n, kpa in runs:
        r = run(s.env, c, n=n, k_pa=kpa, desired=s.desired, fast=fast, gravity=s.gravity)
        results[label] = r
        facts[label] = _facts(r) | {"controller": c, "n": n, "k_pa": kpa}
        if c == "hybrid":
            kh, rho = design_gain(s.desired, n)
            facts[label] |= {"K_h": list(kh), "K_switch": list(switch_design_gain(s.desired, n)),
                             "rho_design": rho}

    fig, ax = subplots(figsize=(8, 5))
    good = [np.rad2deg(r.states["q"]) for k, r in results.items() if not facts[k]["unbounded"]]
    allq = np.concatenate(good) if good else np.rad2deg(
        np.concatenate([r.states["q"] for r in results.values()]))
    lo, hi = float(allq.min()), float(allq.max())
    pad = 0.08 * max(hi - lo, 1e-3)
    lo, hi = lo - pad, hi + pad
    count = len(runs) - 2
    for k, (label, c, _, _) in enumerate(runs):
        r = results[label]
        q = np.rad2deg(r.states["q"])
        if c == "impedance":
            style = {"color": "tab:blue", "linewidth": 2.0, "linestyle": "--"}
        elif c == "admittance":
            style = {"color": "tab:orange", "linewidth": 2.0, "linestyle": "--"}
        else:
            style = {"color": colormaps["viridis"](0.05 + 0.85 * (k - 2) / max(count - 1, 1)),
                     "linewidth": 1.1}
        name = label
        if r.diverged_at is not None:
            name += f" (diverges at {r.diverged_at:.3g} s)"
        elif facts[label]["unbounded"]:
            name += " (unbounded)"
        ax.plot(r.t, q, label=name, **style)
        if r.diverged_at is not None:
            ax.plot([r.diverged_at], [float(np.clip(q[-1], lo, hi))], marker="x",
                    markersize=9, mew=2, color=style["color"])
    ax.set_ylim(lo, hi)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("joint angle q (deg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best", ncol=2 if count > 6 else 1)
    title = s.title
    head = textwrap.fill(f"Figure {number}: {title}", 110)
    fig.suptitle(head + "\n" + textwrap.fill(_case(s, fast), 130), fontsize=8)
    fig.tight_layout()
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out_path)

    hybrid = {k: v for k, v in facts.items() if v["controller"] == "hybrid"}
    alive = {k: v for k, v in hybrid.items() if not v["unbounded"]}
    trend = ""
    if alive:
        finals = [v["q_final_deg"] for v in alive.values()]
        worst = max(alive, key=lambda k: alive[k]["tail_pp_deg"])
        trend = (f" Over the bounded hybrid runs q(T) spans {min(finals):.3g} to {max(finals):.3g} "
                 f"deg; the largest p-p amplitude over the last {TAIL:g} s is "
                 f"{alive[worst]['tail_pp_deg']:.2g} deg ({worst}).")
    unstable = [k for k, v in hybrid.items() if v["rho_design"] >= 1.0]
    design = (f" K_h: Moore-Penrose gain of the linear flexible joint {DESIGN_MODEL} at the "
              f"LWR parameters (preset {PRESET}, no D_m or gravity, k_e = 0), "
              f"desired='{s.desired}', used as the LWR's u_h gain about the operating point "
              "as the thesis does in (6.16) by linearisation, applied at the switch as "
              "K_h expm(-A_i (1 - n) delta) X_i(t_k + (1 - n) delta) (3.94), (6.16); "
              "u_p = K_pa tau_ext (6.20).")
    if unstable:
        design += (" The linear design's closed loop is unstable (rho >= 1) for "
                   + ", ".join(unstable) + ".")
    if s.env == "free":  # the design's k_e = 0 is the environment: rho should predict
        bad = {k for k, v in hybrid.items() if v["unbounded"]}
        if bad == set(unstable):
            design += (" In free space (the design's k_e = 0) the unbounded hybrid runs are "
                       "exactly those with rho >= 1" + ("" if bad else " (none)") + ".")
        else:
            odd = [f"{k} unbounded with rho < 1" for k in hybrid if k in bad
                   and k not in unstable]
            odd += [f"{k} bounded with rho >= 1 (p-p {hybrid[k]['tail_pp_deg']:.2g} deg over "
                    f"the last {TAIL:g} s)" for k in unstable if k not in bad]
            design += " In free space (the design's k_e = 0): " + "; ".join(odd) + "."
    out = {"runs": facts}
    sag = ""
    if not s.gravity:
        sag, out["gravity"] = _gravity_text(s, results, facts, fast)
    simulated = ("; ".join(_summary(k, v) for k, v in facts.items()) + "." + trend + sag
                 + design)
    parts = [f"Figure {number}: {title} ({_case(s, fast)}).",
             f"Thesis: {s.thesis}",
             "Simulation: " + simulated]
    findings = {"thesis": s.thesis.strip(), "simulation": simulated.strip().rstrip("."),
                "why": None}
    return {"path": str(out_path), "caption": " ".join(parts), "facts": out,
            "findings": findings}


def _gravity_text(s: LwrSetting, results: dict, facts: dict,
                  fast: bool) -> tuple[str, dict]:
    """Caption sentences and facts of a gravity-free figure (6.4, 6.11): static sag by hand
    (:func:`static_equilibria`) against the simulated q(T), every run repeated with gravity
    compensation (not drawn), the hybrid trend in n and where the reset puts q_d."""
    hand = {k: float(np.rad2deg(v))
            for k, v in static_equilibria(results["impedance"].params).items()}
    step = float(np.rad2deg(STEP))
    comp = {label: _facts(run(s.env, v["controller"], n=v["n"], k_pa=v["k_pa"],
                              desired=s.desired, fast=fast, gravity=True,
                              length=duration(s.gravity, fast)))
            | {"controller": v["controller"]} for label, v in facts.items()}
    sim_q = {k: facts[k]["q_final_deg"] for k in ("impedance", "admittance")}
    settled = {k for k, v in facts.items() if v["controller"] == "hybrid"
               and not v["unbounded"] and v["tail_pp_deg"] < SETTLED_PP_DEG}
    hyb = {facts[k]["n"]: facts[k]["q_final_deg"] for k in settled}
    qd = {}
    for label, v in facts.items():
        if label in settled:
            r = results[label]
            qd[v["n"]] = float(np.rad2deg(r.states["q_d"][r.t >= r.t[-1] - TAIL].mean()))
    info = {"meaning": _NOGRAV, "static_deg": hand, "q_final_deg": sim_q,
            "compensated": comp, "hybrid_q_final_deg": {f"{n:g}": hyb[n] for n in sorted(hyb)},
            "hybrid_q_d_tail_mean_deg": {f"{n:g}": qd[n] for n in sorted(qd)}}
    text = (f" Meaning taken: {_NOGRAV}. Steady-state sag q - q_0 (q_0 = {step:g} deg): "
            f"impedance {_fmt(sim_q['impedance'], step)} simulated vs "
            f"{hand['impedance'] - step:.4g} deg at its static equilibrium K_theta (q - q_0) "
            f"= g_0 sin q; admittance {_fmt(sim_q['admittance'], step)} vs "
            f"{hand['admittance'] - step:.3g} deg by hand (q - q_0 = g_0 sin q ((1 + "
            "K_T/K_m)/K_p + 1/K_m)); the same runs with gravity compensation (not drawn) "
            f"sag {_fmt(comp['impedance']['q_final_deg'], step)} (impedance) and "
            f"{_fmt(comp['admittance']['q_final_deg'], step)} (admittance).")
    bad = [k for k, v in facts.items() if v["controller"] == "hybrid" and v["unbounded"]]
    if bad:
        same = [k for k in bad if comp[k]["unbounded"]]
        text += (f" Unbounded hybrid runs: {', '.join(bad)}; with gravity compensation "
                 + (f"{', '.join(same)} are unbounded too (the K_h design, not the gravity "
                    "option)" if same else "none of them is")
                 + ("" if len(same) in (0, len(bad)) else
                    f", {', '.join(k for k in bad if k not in same)} bounded") + ".")
    if len(hyb) >= 2:
        ns = sorted(hyb)
        qs = [hyb[n] for n in ns]
        mono = all(b <= a + 1e-6 for a, b in zip(qs, qs[1:], strict=False))
        text += (f" Hybrid sag (runs settled to p-p < {SETTLED_PP_DEG:g} deg over the last "
                 f"{TAIL:g} s): {hyb[ns[0]] - step:.3g} deg at n = {ns[0]:g} to "
                 f"{hyb[ns[-1]] - step:.3g} deg at n = {ns[-1]:g}, "
                 + ("decreasing monotonically as n increases" if mono else
                    "not monotonic in n (" + ", ".join(f"n = {n:g}: {hyb[n] - step:.3g}"
                                                       for n in ns) + " deg)")
                 + ".")
        ok = [abs(v["q_final_deg"] - step) for k, v in comp.items()
              if v["controller"] == "hybrid" and not v["unbounded"]]
        if ok:
            text += (f" With compensation the bounded hybrid runs end within {max(ok):.2g} "
                     "deg of q_0.")
        info["hybrid_monotone_in_n"] = mono
        top = ns[-1]
        far = hyb[top] - step > 2.0 * abs(sim_q["admittance"] - step)
        if far:
            text += (" Unlike the thesis's explanation (position-gain limits), here the "
                     "gains are those of (6.13) and the cause is the reset: at n = "
                     f"{top:g} the reference sits at q_d = {qd[top]:.3g} deg (mean over the "
                     f"last {TAIL:g} s), not at q_0, because each reset (6.14) makes the "
                     "admittance command equal the gravity-free impedance command, and "
                     "within n delta <= 25 ms the reference ODE (6.12) cannot relax back to "
                     "q_0; so the hybrid sag stays well above the admittance's.")
    return text, info


def _fmt(q: float | None, step: float) -> str:
    return "unbounded" if q is None else f"{q - step:.4g} deg"


def _maker(number: str):
    return figure_function(_figure, number)


fig_6_3 = _maker("6.3")
fig_6_4 = _maker("6.4")
fig_6_5 = _maker("6.5")
fig_6_6 = _maker("6.6")
fig_6_7 = _maker("6.7")
fig_6_8 = _maker("6.8")
fig_6_9 = _maker("6.9")
fig_6_10 = _maker("6.10")
fig_6_11 = _maker("6.11")
fig_6_12 = _maker("6.12")
fig_6_13 = _maker("6.13")
fig_6_14 = _maker("6.14")
fig_6_15 = _maker("6.15")
fig_6_16 = _maker("6.16")

FIGURES = {
    "6.3": fig_6_3, "6.4": fig_6_4, "6.5": fig_6_5, "6.6": fig_6_6, "6.7": fig_6_7,
    "6.8": fig_6_8, "6.9": fig_6_9, "6.10": fig_6_10, "6.11": fig_6_11, "6.12": fig_6_12,
    "6.13": fig_6_13, "6.14": fig_6_14, "6.15": fig_6_15, "6.16": fig_6_16,
}

#: the thesis's caption and what it shows; the simulated numbers are in each result
CAPTIONS = {k: f"Figure {k}: {s.title}. Thesis: {s.thesis}" for k, s in SETTINGS.items()}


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
