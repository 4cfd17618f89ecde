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
# # Chapter 2 — rigid 1-DOF mass: hybrid impedance / admittance (`rigid-1dof`)
#
# Sections of the thesis reproduced here:
#
# * **2.1 Problem statement** — plant $m\ddot x = F + F_{ext}$ (2.1), desired
#   impedance $M_\theta \ddot e + D_\theta \dot e + K_\theta e = F_{ext}$ (2.2)
#   with $e = x - x_0$ (2.3);
# * **2.2 Impedance control** — the law $F_i$ (2.7);
# * **2.3 Admittance control** — the position loop $F_a$ (2.9) tracking the
#   admittance reference (2.10);
# * **2.5 Hybrid framework** — spring environment (2.14), constant $x_0$ (2.15),
#   states (2.17), (2.19)-(2.20), $A_i$ (2.18), $A_a$ (2.21), the reset
#   $X_a = S_{ai} X_i$ from continuity of $F$ and $\dot F$ (2.22)-(2.25), and
#   $S_{ia}$ (2.26);
# * **2.7 Stability of the nominal plant** — the parameters (2.33).
#
# The matrices are derived from the declaration below by `symbolic` (nothing is
# typed in from the thesis), then checked against the printed entries.

# %% [markdown]
# Setup: the display helpers (`show_declarations`, `show_derived`, `show_ledger`,
# `stability_table`, ...) are in `hybrid_opt.report.notebook`.

# %%
import numpy as np
import sympy as sp
from IPython.display import display

from hybrid_opt.report import notebook as nb
from symbolic.numeric import mode_stability, numeric_model

sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering

# %%
MODELS = ("rigid-1dof",)

# %% [markdown]
# ## The declaration
#
# The controller's mass estimate is `m_hat` (the model error of 2.8, preset 2.34);
# everywhere else `m_hat = m`.

# %%
spec = nb.show_declarations(MODELS)["rigid-1dof"]

# %% [markdown]
# ## The derived matrices

# %%
d = nb.show_derived(MODELS)["rigid-1dof"]

# %% [markdown]
# With the exact mass estimate, $A_i$ is the desired impedance (2.18):

# %%
P = {p.name: p.symbol for p in spec.params}
display(sp.simplify(d.matrices["A_i"].subs(P["m_hat"], P["m"])))

# %% [markdown]
# ## Check against the thesis: the errata ledger
#
# Every matrix entry the thesis prints for the chapter-2 models, compared
# with the derivation (`symbolic.errata.ledger`). Each entry where they differ
# carries a verdict (`thesis-typo`, `ocr-artefact`) and the reason we know which side
# is right; `unexplained` would mean a difference nobody has accounted for.

# %%
rows = nb.show_ledger(MODELS)

# %%
total = nb.check_ledger(MODELS, rows)
assert "unexplained" not in total, total

# %% [markdown]
# ## Numbers at preset (2.33), $k_e = 100$ N/m
#
# An independent check: $A_i$ and row 2 of $A_a$ written here from (2.18) and
# (2.21) with the (2.33) values, against the derived matrices evaluated there.

# %%
values, _, mats = numeric_model("rigid-1dof", preset="2.33", overrides={"k_e": 100})
m, K_p, M_theta, K_theta, k_e = 1.0, 1e6, 1.0, 100.0, 100.0  # (2.33)
K_d, D_theta = 1.4 * np.sqrt(K_p * m), 1.4 * np.sqrt(K_theta * M_theta)
A_i = np.array([[0, 1], [-(K_theta + k_e) / M_theta, -D_theta / M_theta]])
assert np.allclose(A_i, [[0, 1], [-200, -14]])
assert np.allclose(mats["A_i"], A_i)
assert np.allclose(mats["A_a"][1], [-(K_p + k_e) / m, -K_d / m, K_p / m, 0])
mats["A_i"]

# %% [markdown]
# Each mode on its own (not the switched system: that is the DES of 2.6): the
# impedance eigenvalues are the roots of $M_\theta s^2 + D_\theta s + K_\theta +
# k_e$.

# %%
st = mode_stability(mats)
nb.stability_table([("2.33, k_e = 100", mats)])
roots = np.roots([M_theta, D_theta, K_theta + k_e])
eig = np.array([complex(*v) for v in st["impedance"]["eigenvalues"]])
assert np.allclose(np.sort_complex(eig), np.sort_complex(roots))
assert st["impedance"]["stable"] and st["admittance"]["stable"]

# %% [markdown]
# ## Figure 2.3
#
# The stability boundaries $\rho(A_{dis}) = 1$ (2.28) of the switched system in
# the $(n, k_e)$ plane, through `hybrid_opt.figures.stability` on the
# coarse (`fast=True`) grid.

# %%
FIG_DIR = nb.figure_dir()  # the CasADi VM (no C compile); PNGs to a temporary folder

# %%
fig = nb.show_figure("2.3", FIG_DIR)

# %% [markdown]
# ## The chapter's other figures
#
# Every other Figure 2.x the toolkit reproduces (the same functions as
# `hybrid-opt reproduce --fast`), each with its measured caption: what the thesis
# shows and what the computation shows.
# (The notebook tests set `HYBRID_OPT_NOTEBOOK_FIGURES=listed`: they list these
# figures without drawing them, and the figure tests draw every one.)

# %%
others = nb.show_chapter_figures("2", "2.3", FIG_DIR)
assert others, "no other figures registered for chapter 2"
