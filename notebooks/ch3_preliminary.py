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
# # Chapter 3 — preliminary work on the rigid 1-DOF plant
#
# Models (same plant (2.1), impedance law (2.7), spring (2.14) as chapter 2):
#
# * **3.2 Comparison of additive control** (`rigid-1dof-convex`) — the convex
#   combination $F = nF_a + (1-n)F_i$ (3.20), one LTI system
#   $\dot X = AX$ (3.21)-(3.25);
# * **3.5 Change of switching conditions** (`rigid-1dof-pd`) — PD admittance
#   (3.28); $A_i$ (3.33), $A_a$ (3.36), $S_{ia}$ (3.37); only $F$ is made
#   continuous (3.39), so the reset is $X_a = S_{ai}X_i + B_{ai}\dot e_d$
#   (3.40)-(3.44) with $\dot e_d$ left free; $B_{dis}$ (3.47), the desired
#   behaviour $A_{des}$ (3.51);
# * **3.6 Linear separation of the external force** (`rigid-1dof-measured`) —
#   $F_{ext}$ a measured input: $B_i$ (3.61)-(3.64), $B_a$ (3.65)-(3.68),
#   $X_a = S_{ai}X_i + K_{ai}F_{ext} + B_{ai}\dot e_d$ (3.75)-(3.80),
#   $A_{des}$, $B_{des}$ (3.83)-(3.84).

# %% [markdown]
# Setup: the display helpers (`show_declarations`, `show_derived`, `show_ledger`,
# `stability_table`, ...) are in `hybrid_opt.report.notebook`.

# %%
import sympy as sp

from hybrid_opt.report import notebook as nb
from symbolic.numeric import mode_stability, numeric_model

sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering

# %%
MODELS = ("rigid-1dof-convex", "rigid-1dof-pd", "rigid-1dof-measured")

# %% [markdown]
# ## The declarations
#
# Parameters are those of chapter 2 (the convex model adds `n`); only the laws,
# the environment and the reset differ.

# %%
specs = nb.show_declarations(MODELS)

# %% [markdown]
# ## The derived matrices

# %%
derived = nb.show_derived(MODELS)

# %% [markdown]
# ## Check against the thesis: the errata ledger
#
# Every matrix entry the thesis prints for the chapter-3 models, compared
# with the derivation (`symbolic.errata.ledger`). Each entry where they differ
# carries a verdict (`thesis-typo`, `ocr-artefact`) and the reason we know which side
# is right; `unexplained` would mean a difference nobody has accounted for.

# %%
rows = nb.show_ledger(MODELS)

# %%
total = nb.check_ledger(MODELS, rows)
assert "unexplained" not in total, total

# %% [markdown]
# ## $B_{ai}$ lies in the null space of $S_{ia}$
#
# The remark after (3.47): $B_{dis} = S_{ia}e^{A_a n\delta}B_{ai}$ vanishes at
# $n = 0$ because $S_{ia}B_{ai} = 0$ — the free $\dot e_d$ only enters the
# reference states, which $S_{ia}$ drops.

# %%
for model in ("rigid-1dof-pd", "rigid-1dof-measured"):
    mats = derived[model].matrices
    product = sp.simplify(mats["S_ia"] * mats["B_ai"])
    print(model, "S_ia B_ai =", product.T, " B_ai =", sp.simplify(mats["B_ai"]).T)
    assert product == sp.zeros(2, 1)

# %% [markdown]
# ## Is the convex combination Hurwitz?
#
# At preset (2.33), $n = 0.5$, $k_e = 100$ N/m, then a sweep of $k_e$ and $n$ (the
# plane of Figure 3.1).

# %%
_, _, mats = numeric_model("rigid-1dof-convex", preset="2.33",
                           overrides={"n": 0.5, "k_e": 100})
convex = mode_stability(mats)["convex"]
nb.stability_table([("2.33, n = 0.5, k_e = 100", mats)])
assert convex["stable"]

# %%
sweep = {}
for k_e in (1e2, 1e3, 1e4, 1e5, 1e6, 1e7):
    for n in (0.05, 0.5, 0.95):
        _, _, m_ = numeric_model("rigid-1dof-convex", preset="2.33",
                                 overrides={"n": n, "k_e": k_e})
        sweep[k_e, n] = mode_stability(m_)["convex"]
nb.md_table(["k_e [N/m]", "n", "Hurwitz", "max Re(eig)"],
         [(f"{k:g}", n, s["stable"], f"{s['max_real_part']:.4g}")
          for (k, n), s in sweep.items()])
assert sweep[1e4, 0.5]["stable"] and not sweep[1e5, 0.5]["stable"]
assert not sweep[1e4, 0.05]["stable"] and sweep[1e6, 0.05]["stable"]

# %% [markdown]
# At $n = 0.5$ the convex combination is Hurwitz up to $k_e = 10^4$ N/m and
# unstable from $10^5$ N/m on. The boundary is not monotone in $k_e$: with the
# small weight $n = 0.05$ (close to impedance control) it is unstable at
# $10^4$-$10^5$ N/m yet Hurwitz again at $10^6$-$10^7$ N/m.

# %% [markdown]
# ## Figure 3.1
#
# Where the convex combination (3.20) is Hurwitz in the $(n, k_e)$ plane, through
# `hybrid_opt.figures.stability` on the coarse (`fast=True`) grid.

# %%
FIG_DIR = nb.figure_dir()  # the CasADi VM (no C compile); PNGs to a temporary folder

# %%
fig = nb.show_figure("3.1", FIG_DIR)

# %% [markdown]
# ## The chapter's other figures
#
# Every other Figure 3.x the toolkit reproduces (the same functions as
# `hybrid-opt reproduce --fast`), each with its measured caption: what the thesis
# shows and what the computation shows.
# (The notebook tests set `HYBRID_OPT_NOTEBOOK_FIGURES=listed`: they list these
# figures without drawing them, and the figure tests draw every one.)

# %%
others = nb.show_chapter_figures("3", "3.1", FIG_DIR)
assert others, "no other figures registered for chapter 3"
