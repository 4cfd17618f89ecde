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
# # Chapter 4 — N-DOF rigid joint models
#
# * **4.1 Linear N-DOF** (`rigid-ndof-linear`) — $M\ddot q + C\dot q + Gq =
#   \tau + \tau_{ext}$ (4.1), impedance law (4.3), admittance law and reference
#   (4.5)-(4.6), spring (4.10), states $(e, \dot e, e_d, \dot e_d)$ in both modes
#   (4.16); $A_i$ (4.19), $A_a$ (4.20), $S_{ai}$ (4.23)-(4.28), $S_{ia}$ (4.30);
# * **4.2 Non-linear N-DOF** (`rigid-ndof-nonlinear`) — $M(q)\ddot q +
#   C(q,\dot q)\dot q + G(q) = \tau + \tau_{ext}$ (4.35), computed-torque
#   impedance (4.37) and admittance (4.39) with reference (4.41), spring (4.44),
#   errors relative to the solution $r$ of (4.45); $A_i$ (4.49), $A_a$
#   (4.52)-(4.56), $S_{ai}$ (4.64), $S_{ia}$ (4.66).
#
# Parameters are $N\times N$ matrices of entry symbols. Symbolically this
# notebook derives $N = 1$ only (the nonlinear $N = 2$ derivation takes minutes);
# $N = 2, 3$ are evaluated with `numeric_model` at random symmetric
# positive-definite matrices.

# %% [markdown]
# Setup: the display helpers (`show_params`, `show_declaration`, `show_matrices`,
# `show_ledger`, `stability_table`, ...) are in `hybrid_opt.report.notebook`.

# %%
import numpy as np
import sympy as sp
from IPython.display import Markdown, display

from hybrid_opt.report.notebook import (
    check_ledger,
    show_declaration,
    show_ledger,
    show_matrices,
    show_params,
    stability_table,
)
from symbolic.models import get_derived, get_spec
from symbolic.numeric import numeric_model

sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering

# %%
MODELS = ("rigid-ndof-linear", "rigid-ndof-nonlinear")

# %% [markdown]
# ## The declarations ($N = 1$)

# %%
for model in MODELS:
    spec = get_spec(model, dof=1)
    display(Markdown(f"### `{model}`"))
    show_params(spec)
    show_declaration(spec)

# %% [markdown]
# For $N = 2$ the plant of (4.35) carries the unknown functions $M_{ij}(q)$,
# $C_{ij}(q, \dot q)$, $G_i(q)$:

# %%
sp.Matrix(get_spec("rigid-ndof-nonlinear", dof=2).eom)

# %% [markdown]
# ## The derived matrices ($N = 1$)

# %%
lin = get_derived("rigid-ndof-linear", 1)
nonlin = get_derived("rigid-ndof-nonlinear", 1)
show_matrices(lin)

# %%
show_matrices(nonlin)

# %% [markdown]
# ## $N = 1$ reduces to chapter 2
#
# The $(e, \dot e)$ block of the linear model's $A_i$ is the `rigid-1dof` $A_i$
# (exact mass estimate), once the $1\times 1$ parameter matrices are renamed to the
# scalar parameters ($M \to m$).

# %%
rigid = get_derived("rigid-1dof")
scalar = {p.name: p.symbol for p in rigid.spec.params}
rename = {p.symbol[0, 0]: scalar["m" if p.name == "M" else p.name]
          for p in lin.spec.params if p.name in scalar or p.name == "M"}
block = lin.matrices["A_i"][:2, :2].xreplace(rename)
a_i = rigid.matrices["A_i"].subs(scalar["m_hat"], scalar["m"])
display(sp.simplify(block))
assert sp.simplify(block - a_i) == sp.zeros(2, 2)

# %% [markdown]
# ## $M(q)$, $C$, $G$ cancel from the error dynamics
#
# The declaration of the nonlinear model is full of function applications; none
# survives in its matrices, and neither do $r$, $q_0$ or $q_{ext}$: the matrices
# depend on the parameters only.

# %%
nl_spec = nonlin.spec
plant = sp.Matrix(nl_spec.eom).atoms(sp.Function)
print("functions in the plant:", sorted(map(str, plant)))
params = set().union(*(p.symbol.free_symbols for p in nl_spec.params))
for name, mat in nonlin.matrices.items():
    assert mat.atoms(sp.Function) == set(), name
    assert mat.free_symbols <= params, (name, mat.free_symbols - params)
print("functions in the matrices: none;",
      "free symbols:", sorted(map(str, set().union(*(
          mat.free_symbols for mat in nonlin.matrices.values())))))

# %% [markdown]
# ## $N = 2, 3$ at random SPD matrices
#
# Both impedance laws place the $(e, \dot e)$ dynamics at the desired impedance
# with the spring: the $(\dot e, e)$ block of $A_i$ is
# $-M_\theta^{-1}(K_\theta + k_e)$ and the $(\dot e, \dot e)$ block
# $-M_\theta^{-1}D_\theta$ — written here with numpy, against the derivation.
# The remaining parameters take preset (2.33) and the defaults.

# %%
rng = np.random.default_rng(4)

def spd(n, scale):
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T / n + np.eye(n))

def case(model, n):
    p = {"M_theta": spd(n, 1), "D_theta": spd(n, 30), "K_theta": spd(n, 100),
         "k_e": spd(n, 100)}
    if model == "rigid-ndof-linear":
        p["M"] = spd(n, 1)
    _, _, mats = numeric_model(model, preset="2.33", overrides=p, dof=n)
    return p, mats


# %%
cases = {(model, n): case(model, n) for model, n in
         [("rigid-ndof-linear", 2), ("rigid-ndof-linear", 3),
          ("rigid-ndof-nonlinear", 2)]}
for (_model, n), (p, mats) in cases.items():
    inv = np.linalg.inv(p["M_theta"])
    A_i = mats["A_i"]
    assert A_i.shape == (4 * n, 4 * n)
    assert np.allclose(A_i[n:2 * n, :n], -inv @ (p["K_theta"] + p["k_e"]))
    assert np.allclose(A_i[n:2 * n, n:2 * n], -inv @ p["D_theta"])
stability_table([(f"{model}, N = {n}", mats)
                 for (model, n), (_, mats) in cases.items()])

# %% [markdown]
# (The nonlinear model at $N = 3$ works the same way but its derivation takes about
# half a minute, so it is left out to keep this notebook fast.)

# %% [markdown]
# ## Check against the thesis: the errata ledger
#
# Every matrix entry the thesis prints for the chapter-4 models, compared
# with the derivation (`symbolic.errata.ledger`). Each entry where they differ
# carries a verdict (`thesis-typo`, `ocr-artefact`) and the reason we know which side
# is right; `unexplained` would mean a difference nobody has accounted for.

# %%
rows = show_ledger(MODELS)

# %%
total = check_ledger(MODELS, rows)
assert "unexplained" not in total, total

# %% [markdown]
# For the N-DOF rows the printed block formula and the derived block are compared
# exactly at random rational SPD matrices ($N = 1, 2, 3$ linear; $N = 1, 2$
# nonlinear); the `derived` column shows the $N = 1$ entry.

# %% [markdown]
# ## Simulation (the thesis has no chapter-4 figures)
#
# The hybrid controller on a planar two-link arm, `rigid-ndof-nonlinear` with
# $M(q)$, $C(q, \dot q)$, $G(q)$ of point masses at the link ends, through
# `hybrid_opt.simulate`: by (4.45) the computed-torque laws cancel the arm's
# dynamics, so with the laws evaluated continuously the joint trajectories do not
# depend on the arm's masses and lengths; sampled with a zero-order hold (as on a
# robot) the cancellation holds only at the samples.

# %%
import os

# The simulation runs through CasADi: use its virtual machine, no C compile.
os.environ["HYBRID_OPT_NO_COMPILE"] = "1"

# %%
import matplotlib.pyplot as plt

from hybrid_opt import simulate

kw = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=1.5,
          x0=(1.0, 0.5), dof=2)
heavier = {"m_1": 3.0, "l_2": 0.8}
for sample_time in (0.0, 0.001):  # laws in continuous time; sampled at 1 kHz
    a = simulate("rigid-ndof-nonlinear", sample_time=sample_time, **kw)
    b = simulate("rigid-ndof-nonlinear", sample_time=sample_time,
                 overrides=heavier, **kw)
    diff = max(abs(a.states[q] - b.states[q]).max() for q in ("q_1", "q_2"))
    print(f"sample time {sample_time * 1e3:g} ms: largest difference between the "
          f"two arms {diff:.2e} rad")
    if sample_time == 0.0:
        light = a
        assert diff < 1e-9  # exact cancellation (4.45)
    else:
        assert 1e-6 < diff < 1e-2  # held torques: cancelled at the samples only
ideal = simulate("rigid-ndof-nonlinear", **{**kw, "controller": "ideal"})

fig, ax = plt.subplots(figsize=(7, 3.5))
for q in ("q_1", "q_2"):
    ax.plot(light.t, light.states[q], label=f"hybrid {q}")
    ax.plot(ideal.t, ideal.states[q], "--", label=f"ideal {q}")
ax.set(xlabel="t (s)", ylabel="joint angle (rad)",
       title="rigid-ndof-nonlinear, 2-link arm, n = 0.5, delta = 50 ms")
ax.legend(fontsize=8)
plt.show()
