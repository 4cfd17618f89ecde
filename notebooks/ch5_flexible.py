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
# # Chapter 5 — flexible joint, 1 DOF
#
# * **5.1 Linear 1-DOF model** (`flexible-1dof`) — link $M\ddot x = F + F_{ext}$
#   (5.1), motor $B\ddot y + F = F_m$ (5.2), spring $F = K_m(y - x)$ (5.3); the
#   passive impedance law (5.5) with $K_c$ (5.16) and $D_c = D_\theta$ (5.21); the
#   admittance law with torque feedback (5.24) and reference (5.28); spring
#   environment (5.33); $A_i$ (5.39)-(5.40), $A_a$ (5.43)-(5.48), $S_{ai}$
#   (5.51)-(5.53), $S_{ia}$ (5.54); parameters (5.58);
# * **5.2 Change of switching conditions** (`flexible-1dof-pd`) — PD admittance
#   (5.60), reset by $F_m$ continuity with $\dot e_d$ free (5.77)-(5.81); the
#   desired behaviours of 5.2.2: passive impedance $A_{des}$ (5.89), rigid impedance
#   (5.99)-(5.100), $C = [I\ 0]$ (5.105);
# * **5.3 Linear separation of the external force** (`flexible-1dof-measured`) —
#   $F_{ext}$ measured: (5.114)-(5.137).
#
# The thesis's $M$ is the link inertia `m` and its $B_d$ the normalised actuator
# inertia `B_theta`.

# %% [markdown]
# Setup: the display helpers (`show_declarations`, `show_derived`, `show_ledger`,
# `stability_table`, ...) are in `hybrid_opt.report.notebook`.

# %%
import numpy as np
import sympy as sp
from IPython.display import Markdown, display

from hybrid_opt.report import notebook as nb
from symbolic.numeric import mode_stability, numeric_model

sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering

# %%
MODELS = ("flexible-1dof", "flexible-1dof-pd", "flexible-1dof-measured")

# %% [markdown]
# ## The declarations

# %%
specs = nb.show_declarations(MODELS)

# %% [markdown]
# ## The derived matrices

# %%
derived = nb.show_derived(MODELS)

# %% [markdown]
# ## Passive stiffness and damping, desired behaviours
#
# $K_c$ is solved from the static balances (5.13)-(5.15), $D_c$ from (5.20) as
# $K_m \to \infty$; here they are compared with (5.16) and (5.21) as printed, and
# the rigid desired block with (5.100).

# %%
mats = derived["flexible-1dof"].matrices
P = {p.name: p.symbol for p in derived["flexible-1dof"].spec.params}
K_c, D_c = mats["K_c"][0], mats["D_c"][0]
display(sp.Eq(sp.Symbol("K_c"), K_c), sp.Eq(sp.Symbol("D_c"), D_c))
assert sp.simplify(K_c - 1 / (1 / P["K_theta"] - 1 / P["K_m"])) == 0  # (5.16)
assert D_c == P["D_theta"]  # (5.21)

# %%
A_des1 = sp.Matrix([[0, 1], [-(P["K_theta"] + P["k_e"]) / P["M_theta"],
                             -P["D_theta"] / P["M_theta"]]])  # (5.100)
assert sp.simplify(mats["A_des_rigid_block"] - A_des1) == sp.zeros(2, 2)
assert mats["A_des_rigid"] == sp.diag(A_des1, sp.zeros(2))  # (5.99)
display(Markdown("**A_des_passive** (5.89)"), sp.simplify(mats["A_des_passive"]))
display(Markdown("**A_des_rigid** (5.99)"), mats["A_des_rigid"])

# %% [markdown]
# ## Check against the thesis: the errata ledger
#
# Every matrix entry the thesis prints for the chapter-5 models, compared
# with the derivation (`symbolic.errata.ledger`). Each entry where they differ
# carries a verdict (`thesis-typo`, `ocr-artefact`) and the reason we know which side
# is right; `unexplained` would mean a difference nobody has accounted for.

# %%
rows = nb.show_ledger(MODELS)

# %%
total = nb.check_ledger(MODELS, rows)
assert "unexplained" not in total, total

# %% [markdown]
# ## Stability of each mode at the presets
#
# Preset (5.58) is the flexible joint of the simulations in 5.1.6, preset (6.5) the
# LWR joint of chapter 6. $K_c$ at (5.58) is $(1/100 - 1/22000)^{-1}$ N/m.

# %%
values, _, m558 = numeric_model("flexible-1dof", preset="5.58")
assert np.isclose(m558["K_c"][0, 0], 1 / (1 / 100 - 1 / 22000))
assert np.isclose(m558["D_c"][0, 0], values["D_theta"])
cases = [(f"{model}, {preset}", numeric_model(model, preset=preset)[2])
         for preset in ("5.58", "6.5") for model in MODELS]
nb.stability_table(cases)
for label, mats in cases:
    st = mode_stability(mats)
    assert st["impedance"]["stable"], label
    assert st["admittance"]["stable"] == label.endswith("6.5"), label

# %%
st = mode_stability(m558)
print("flexible-1dof at 5.58, admittance-mode eigenvalues:")
for re, im in st["admittance"]["eigenvalues"]:
    print(f"  {re:12.4f} {im:+12.4f}j")
assert st["impedance"]["stable"] and not st["admittance"]["stable"]
assert 8 < st["admittance"]["max_real_part"] < 9

# %% [markdown]
# With the printed (5.58) gains, read as the model reads (5.24)
# ($K_T K_m^{-1}F = K_T(y - x)$), the admittance mode of `flexible-1dof` alone is
# **not** Hurwitz: a complex pair has a positive real part (about $+8.5$ 1/s at
# $\pm 46$ rad/s), and likewise for the PD and measured variants. The impedance mode is
# stable, and both modes are stable with the chapter-6 gains of preset (6.5). The
# thesis shows admittance-controlled responses at these values (Figures 5.3-5.8)
# and reports no instability.
#
# Which gain does it? Without the torque-rate feedback ($K_S = 0$) the mode is
# Hurwitz:

# %%
_, _, no_ks = numeric_model("flexible-1dof", preset="5.58", overrides={"K_S": 0})
nb.stability_table([("5.58, K_S = 0", no_ks)])
assert mode_stability(no_ks)["admittance"]["stable"]

# %% [markdown]
# ## Figure 5.6
#
# The stiff-contact position response at $\delta = 50$ ms, $n = 0.1$, simulated
# through `hybrid_opt.figures.simulation` (`fast=True`: shorter runs).

# %%
FIG_DIR = nb.figure_dir()  # the CasADi VM (no C compile); PNGs to a temporary folder

# %%
fig = nb.show_figure("5.6", FIG_DIR)

# %% [markdown]
# ## The chapter's other figures
#
# Every other Figure 5.x the toolkit reproduces (the same functions as
# `hybrid-opt reproduce --fast`), each with its measured caption: what the thesis
# shows and what the computation shows.
# (The notebook tests set `HYBRID_OPT_NOTEBOOK_FIGURES=listed`: they list these
# figures without drawing them, and the figure tests draw every one.)

# %%
others = nb.show_chapter_figures("5", "5.6", FIG_DIR)
assert others, "no other figures registered for chapter 5"
