# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 6 — one joint of the KUKA-DLR lightweight arm (`lwr-joint`)
#
# * **6.1 Joint model** — link $m\ddot q + g(q) = \tau + D_mK_m^{-1}\dot\tau +
#   \tau_{ext}$ (6.1), motor $B\ddot\theta + \tau + D_mK_m^{-1}\dot\tau = \tau_m$
#   (6.2), spring $\tau = K_m(\theta - q)$ (6.3), gravity $g(q) = -g_0\sin q$ and the
#   parameters (6.5), desired impedance (6.6);
# * **controllers** — impedance (6.7) with the static link estimate
#   $\bar q_l(\theta) = h_l^{-1}(\theta)$, $h_l(q) = q + K_m^{-1}l(q)$,
#   $l(q) = g(q) - K_\theta(q - q_0)$ (6.8)-(6.10); admittance (6.11) with the
#   reference (6.12) and the gains (6.13);
# * **switching** — reset by continuity of $\tau_m$ (6.14) with $\dot q_d$ free;
#   $\dot q_d = u_h + u_p$ (6.15), $u_h = K_hX_i(t_k)$ designed on the linearised
#   joint (6.16), $u_p = K_{pa}\tau_{ext}$ (6.20), $\gamma = (1 - n)^2$ (6.21)
#   ((6.15)-(6.21)).
#
# The model is nonlinear (gravity, $\bar q_l$): its matrices are the linearisation
# about the free-space equilibrium $q = q_d = q_0$, $\theta = h_l(q_0)$. The
# external torque is a measured input.

# %% [markdown]
# Setup: the display helpers (`show_declarations`, `show_derived`, `show_ledger`,
# `stability_table`, ...) are in `hybrid_opt.report.notebook`.

# %%
import sympy as sp

from hybrid_opt.report import notebook as nb
from symbolic.errata import counts, ledger
from symbolic.numeric import mode_stability, numeric_model

sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering

# %%
MODELS = ("lwr-joint",)

# %% [markdown]
# ## The declaration
#
# `qbar_l` is $\bar q_l$ (6.8), an inverse function: its derivative is
# $1/h_l'(\bar q_l(\theta))$, its value at the equilibrium $q_0$.

# %%
spec = nb.show_declarations(MODELS)["lwr-joint"]

# %% [markdown]
# ## The derived (linearised) matrices, at $q_0 = 0$

# %%
d = nb.show_derived(MODELS, subs={"q_0": 0})["lwr-joint"]

# %% [markdown]
# ## Check against the thesis
#
# The thesis prints no closed-loop matrices for chapter 6 (no $A_i$, $A_a$, $S_{ai}$,
# $S_{ia}$, ...), so the errata ledger has no chapter-6 rows. One printed equation is
# read differently: (6.2) prints $D_m^{-1}K_m\dot\tau$, while the model uses
# $D_mK_m^{-1}\dot\tau$, the dimensionally consistent term that (6.1) has.

# %%
rows = ledger(MODELS)
print("ledger rows for lwr-joint:", len(rows), counts(rows))
assert len(rows) == 0

# %% [markdown]
# ## Stability of each mode at preset (6.5)
#
# Each mode of the linearised joint on its own (not the switched system).

# %%
values, _, mats = numeric_model("lwr-joint", preset="6.5")
st = mode_stability(mats)
nb.stability_table([("lwr-joint, 6.5", mats)])
assert st["impedance"]["stable"] and st["admittance"]["stable"]

# %% [markdown]
# Both modes are Hurwitz at (6.5): the slowest impedance eigenvalue has real part
# about $-3.35$ 1/s, the slowest admittance eigenvalue about $-3.69$ 1/s.

# %% [markdown]
# ## Figure 6.5
#
# Soft contact, $\delta = 25$ ms, $n = 1$, a sweep of $K_{pa}$, with the passive
# impedance as the desired behaviour: simulated through
# `hybrid_opt.figures.lwr` (`fast=True`: fewer $K_{pa}$ values, shorter
# runs).

# %%
FIG_DIR = nb.figure_dir()  # the CasADi VM (no C compile); PNGs to a temporary folder

# %%
fig = nb.show_figure("6.5", FIG_DIR)

# %% [markdown]
# ## The chapter's other figures
#
# Every other Figure 6.x the toolkit reproduces (the same functions as
# `hybrid-opt reproduce --fast`), each with its measured caption: what the thesis
# shows and what the computation shows.
# (The notebook tests set `HYBRID_OPT_NOTEBOOK_FIGURES=listed`: they list these
# figures without drawing them, and the figure tests draw every one.)

# %%
others = nb.show_chapter_figures("6", "6.5", FIG_DIR)
assert others, "no other figures registered for chapter 6"
