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
# # Chapter 7 — adaptive hybrid control (the thesis's future work)
#
# The thesis closes: "a method of adaptive approximation of the external stiffness is
# also included as a future research goal". This notebook closes the loop on the
# digital controller of `rigid-1dof-pd` (1 kHz, zero-order hold):
#
# * **estimation** — recursive least squares with forgetting on
#   $F_{ext} = -k_e(x - x_c)$ ((2.35) about an unknown contact point) and a Kalman
#   filter, with contact detection by hysteresis (`hybrid_opt.adaptive.estimator`);
# * **the schedule** — the Moore-Penrose switching gain (3.58), applied on the state at
#   the switch (3.94), tabulated over $k_e$ cells with one $n$ per cell
#   (`hybrid_opt.adaptive.schedule`), its certificate (common quadratic Lyapunov function
#   or dwell time), and each cell's $n$ re-chosen on the sampled loop
#   (`hybrid_opt.adaptive.tune`, the default design);
# * **scenarios** — free space, a soft then a hard surface, release: the scheduled
#   hybrid with the estimator against impedance (2.7), admittance (2.9) and the hybrid
#   (2.13) at every fixed $n$ of the table (`hybrid_opt.adaptive.compare`).

# %%
from hybrid_opt.adaptive.compare import compare_scenario, default_profiles
from hybrid_opt.adaptive.estimator_study import convergence_table
from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.schedule import design_schedule
from hybrid_opt.figures.scenarios import scenario_figure
from hybrid_opt.report.notebook import figure_dir, md_table, show_plot

FIG_DIR = figure_dir()  # the CasADi VM (no C compile); PNGs to a temporary folder

# %% [markdown]
# ## Estimator convergence
# Plant-free contact signals (approach, contact, release), seeded noise on force and
# position, delays in whole samples; detection and convergence time (to 10 %), bias and
# 99th-percentile error in the second half of the contact.

# %%
rows = convergence_table(k_e=(1000.0,), source="synthetic", methods=("rls-affine", "kalman"),
                         noise=((0.1, 1e-5), (0.5, 1e-4)), delays=((0, 0), (2, 2)), seeds=1)
md_table(["method", "noise F (N)", "delay x/F", "detect (ms)", "converge (ms)", "bias (%)",
          "p99 (%)"],
         [(r["method"], r["noise_f"], f"{r['delay_x']}/{r['delay_f']}",
           f"{r['detect_s'] * 1e3:.3g}", f"{r['converge_s'] * 1e3:.3g}",
           f"{100 * r['bias']:.3g}", f"{100 * r['p99']:.3g}") for r in rows])

# %% [markdown]
# ## The schedule and its certificate
# Two cells over $k_e \in [0, 10^4]$ N/m, $n \in \{0.2, 1\}$, $\delta = 50$ ms; the
# certificate covers the cells' $k_e$ grids and the estimator's 10 % error.

# %%
sched = design_schedule("rigid-1dof-pd", ke_range=(0.0, 1e4), cells=2, delta=0.05,
                        n_grid=(0.2, 1.0), cell_points=3, certify=True, choose="map")
cert = sched.certificate
print(f"certificate: {cert['kind']}; certified {sched.certified}, dwell periods "
      f"{sched.dwell_periods}; nominal {cert['nominal']}")

# %% [markdown]
# The default design chooses each cell's gains on the sampled loop: simulated impacts on a
# surface of the cell's end stiffnesses; the Moore-Penrose designs of the cell and of free
# space, the previous cell's gains and impedance control ($n = 0$) are tried, the fewest
# unstable runs and then the least worst RMS ratio to the best against the desired
# impedance win (`hybrid_opt.adaptive.tune`).

# %%
tuned = design_schedule("rigid-1dof-pd", ke_range=(0.0, 1e4), cells=2, delta=0.05,
                        n_grid=(0.2, 1.0), cell_points=3, certify=False, sample_time=0.001,
                        noise=0.1)
md_table(["cell", "k_e from", "to", "n (continuous J)", "n (sampled loop)", "K_switch"],
         [(j, f"{c.ke_lo:.4g}", f"{c.ke_hi:.4g}", c.n, t.n,
           ", ".join(f"{v:.4g}" for v in t.k_switch))
          for j, (c, t) in enumerate(zip(sched.cells, tuned.cells, strict=True))])

# %% [markdown]
# ## Scenarios
# A layered surface (1 cm at 300 N/m over 8000 N/m, along $x$) and a surface whose
# stiffness steps in time (free, 300 N/m, 8000 N/m, release); force noise 0.1 N and the
# controller's mass 10 % high ($\hat m = 1.1$). RMS of $x - x_{ideal}$ against the
# desired impedance (2.2) on the same profile.

# %%
cmps = [compare_scenario("rigid-1dof-pd", parse_profile(p), tuned, duration=1.0, noise=0.1,
                         m_hat=1.1) for p in default_profiles().values()]
for name, cmp in zip(default_profiles(), cmps, strict=True):
    print(name)
    md_table(["controller", "rms", "peak F (N)", "steady", "detect (ms)", "stable"],
             [(r["label"], f"{r['rms']:.3g}", f"{r['peak_force']:.4g}",
               f"{r['steady_error']:.3g}", f"{r['detect_time'] * 1e3:.3g}", r["stable"])
              for r in cmp.rows()])

# %% [markdown]
# Top: link position against the desired impedance; bottom: the estimate against the
# true local stiffness and the scheduled $n$ per period.

# %%
png = show_plot(scenario_figure(cmps, titles=list(default_profiles())), FIG_DIR, "scenarios.png")

# %% [markdown]
# The claim of the section, checked: in each scenario every controller stays stable and
# the scheduled hybrid tracks the desired impedance at least as well as the best
# fixed-$n$ hybrid of its own table (within 1 %).

# %%
for name, cmp in zip(default_profiles(), cmps, strict=True):
    best = cmp.best_fixed()
    sched_rms = cmp.run("scheduled").metrics["rms"]
    assert all(r["stable"] for r in cmp.rows()), name
    assert best is not None and sched_rms <= 1.01 * best.metrics["rms"], (
        name, sched_rms, best.metrics["rms"])
    print(f"{name}: scheduled rms {sched_rms:.4g}, best fixed ({best.label}) "
          f"{best.metrics['rms']:.4g}")
