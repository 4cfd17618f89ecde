"""The chapter-6 experiment figures of the thesis, in simulation: 6.3, 6.5-6.10, 6.12-6.16.

The KUKA-DLR LWR joint ``lwr-joint`` at preset ``6.5`` ((6.1)-(6.14): flexible joint,
motor damping, gravity ``g(q) = -73 sin q``) under the impedance (6.7), admittance (6.11)
and hybrid controllers with ``delta = 25 ms``, simulated with :func:`hybrid_opt.simulate`.
Every figure is one row of :data:`SETTINGS` drawn by :func:`_figure`: the joint angle
``q(t)`` in degrees, for a sweep of ``n`` or of ``K_pa``.

The hybrid reset (6.15) is ``qdot_d = u_h + u_p`` with ``u_h = K_h X_i(t_k)`` and
``u_p = K_pa tau_ext`` (6.20).  As the thesis does for (6.16) by linearising about the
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

Not made: Figs 6.4 and 6.11 ("ignoring gravity": controller gravity terms zero, plant
gravity kept).  ``lwr-joint`` has one gravity amplitude ``g_0`` shared by plant and
controller, so the simulator cannot do this without a change to its code
(:data:`UNAVAILABLE`).

Each ``fig_6_X(out_path, *, fast=False)`` writes a PNG and returns ``{"path", "caption",
"facts"}``; ``facts["runs"][label]`` holds the final angle ``q_final_deg``, the
peak-to-peak amplitude over the last :data:`TAIL` s ``tail_pp_deg`` and ``diverged_at``
(metrics of a diverged run are None), and for hybrid runs ``K_h`` and the spectral radius
of the linear design's closed loop ``rho_design``.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import matplotlib

from hybrid_opt.figures import figure_function

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hybrid_opt.simulate as sim  # noqa: E402
from hybrid_opt.design.moore_penrose import moore_penrose_gain  # noqa: E402

MODEL, PRESET, DESIGN_MODEL = "lwr-joint", "6.5", "flexible-1dof-pd"
DELTA = 0.025
#: commanded step (rad): q_0 = 10 degrees from q = 0
STEP = float(np.deg2rad(10.0))
#: environment stiffness (Nm/rad) of the padded ("soft") and bare ("hard") surface
K_SOFT, K_HARD = 500.0, 5.0e4
#: controller sample time = integration step (s)
DT = 0.0005
#: run length (s): default and fast
DURATION = {False: 3.0, True: 2.0}
#: window (s) at the end of a run over which the steady-state amplitude is measured
TAIL = 0.5
#: a run whose |q| exceeds this (deg) without blowing up counts as unbounded
UNBOUNDED_DEG = 90.0
#: n sweeps (6.3, 6.6, ...: 1 to 0 in steps of 0.1) and K_pa sweeps (6.5, 6.7, ...)
N_SWEEP = {False: tuple(round(1.0 - 0.1 * k, 1) for k in range(11)), True: (1.0, 0.5, 0.0)}
KPA_SWEEP = {False: (0.005, 0.0, -0.001, -0.002, -0.003, -0.004, -0.005),
             True: (0.005, 0.0, -0.005)}

_NOGRAV = ("not made: 'ignoring gravity' needs the controller's gravity terms g(.) set to "
           "zero while the plant keeps g(q) = -73 sin q; lwr-joint has one g_0 for plant "
           "and controller, so the simulator cannot do this without a code change")
UNAVAILABLE = {"6.4": _NOGRAV, "6.11": _NOGRAV}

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

    @property
    def k_e(self) -> float:
        return {"free": 0.0, "soft": K_SOFT, "hard": K_HARD}[self.env]

    @property
    def title(self) -> str:
        what = _PASSIVE if self.desired == "passive" else _COMBINED
        if self.env == "free":
            return (f"Free Space Hybrid Response for Different n values with delta = 25 ms, "
                    f"and {what}")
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


@lru_cache(maxsize=256)
def design_gain(desired: str, n: float) -> tuple[tuple[float, ...], float]:
    """``(K_h, rho(A_closed))`` of the linear flexible joint at preset 6.5, ``k_e = 0``."""
    g = moore_penrose_gain(DESIGN_MODEL, delta=DELTA, n=n, k_e=0.0, desired=desired,
                           preset=PRESET)
    return tuple(float(v) for v in g.K_h.ravel()), float(g.spectral_radius_closed)


def run(env: str, controller: str, *, n: float = 0.0, k_pa: float = 0.0,
        desired: str = "passive", fast: bool = False):
    """One simulated run of a figure (``controller`` "hybrid" uses :func:`design_gain`)."""
    k_e = {"free": 0.0, "soft": K_SOFT, "hard": K_HARD}[env]
    where = {"environment": "free"} if env == "free" else {"environment": "surface",
                                                           "surface": 0.0}
    extra = {}
    if controller == "hybrid":
        extra = {"k_h": design_gain(desired, n)[0], "k_pa": k_pa}
    return sim.simulate(MODEL, controller=controller, n=n, delta=DELTA, k_e=k_e,
                        duration=DURATION[fast], dt=DT, sample_time=DT, preset=PRESET,
                        x0=STEP, x_init=0.0, on_diverge="truncate", metrics=False,
                        **where, **extra)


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
            f"noise, T = {DURATION[fast]:g} s")


def _figure(number: str, out_path, *, fast: bool = False) -> dict:
    """The generic figure: runs, plot, facts and caption of ``SETTINGS[number]``."""
    s = SETTINGS[number]
    runs = _runs(s, fast)
    results, facts = {}, {}
    for label, c, n, kpa in runs:
        r = run(s.env, c, n=n, k_pa=kpa, desired=s.desired, fast=fast)
        results[label] = r
        facts[label] = _facts(r) | {"controller": c, "n": n, "k_pa": kpa}
        if c == "hybrid":
            kh, rho = design_gain(s.desired, n)
            facts[label] |= {"K_h": list(kh), "rho_design": rho}

    fig, ax = plt.subplots(figsize=(8, 5))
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
            style = {"color": plt.cm.viridis(0.05 + 0.85 * (k - 2) / max(count - 1, 1)),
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
    fig.savefig(out_path, dpi=110)
    plt.close(fig)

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
              "as the thesis does in (6.16) by linearisation; u_p = K_pa tau_ext (6.20).")
    if unstable:
        design += (" The linear design's closed loop is unstable (rho >= 1) for "
                   + ", ".join(unstable) + ".")
    parts = [f"Figure {number}: {title} ({_case(s, fast)}).",
             f"Thesis: {s.thesis}",
             "Simulation: " + "; ".join(_summary(k, v) for k, v in facts.items()) + "."
             + trend + design]
    return {"path": str(out_path), "caption": " ".join(parts), "facts": {"runs": facts}}


def _maker(number: str):
    return figure_function(_figure, number)


fig_6_3 = _maker("6.3")
fig_6_5 = _maker("6.5")
fig_6_6 = _maker("6.6")
fig_6_7 = _maker("6.7")
fig_6_8 = _maker("6.8")
fig_6_9 = _maker("6.9")
fig_6_10 = _maker("6.10")
fig_6_12 = _maker("6.12")
fig_6_13 = _maker("6.13")
fig_6_14 = _maker("6.14")
fig_6_15 = _maker("6.15")
fig_6_16 = _maker("6.16")

FIGURES = {
    "6.3": fig_6_3, "6.5": fig_6_5, "6.6": fig_6_6, "6.7": fig_6_7, "6.8": fig_6_8,
    "6.9": fig_6_9, "6.10": fig_6_10, "6.12": fig_6_12, "6.13": fig_6_13, "6.14": fig_6_14,
    "6.15": fig_6_15, "6.16": fig_6_16,
}

#: the thesis's caption and what it shows; the simulated numbers are in each result
CAPTIONS = {k: f"Figure {k}: {s.title}. Thesis: {s.thesis}" for k, s in SETTINGS.items()}


def make_all(out_dir, *, fast: bool = False) -> dict[str, dict]:
    """All figures as ``fig_<number>.png`` in ``out_dir``."""
    out = Path(out_dir)
    return {k: f(out / f"fig_{k.replace('.', '_')}.png", fast=fast) for k, f in FIGURES.items()}
