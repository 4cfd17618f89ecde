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
# # Chapter 8 — validated on a physics engine nobody here wrote (MuJoCo)
#
# Every stability claim of the toolkit is otherwise checked against its own plant models.
# Here the controller's own per-sample digital step (`hybrid_opt.digital.steps.
# sampled_step`, the one the simulator and the lifted map Φ are built from) runs at the
# controller rate against MuJoCo: its rigid-body dynamics, its soft contact, its
# integrator. The per-period growth rate of the error is fitted on the period-boundary
# states in contact and set beside ρ(Φ) and the continuous ρ(A_dis).
#
# Needs the optional extra `[mujoco]` (`pip install -e '.[mujoco]'`).

# %%
import numpy as np

from hybrid_opt.digital.lifted import lifted_map
from hybrid_opt.figures.validation import run_figure
from hybrid_opt.report.notebook import figure_dir, show_plot
from hybrid_opt.validate import mujoco_run
from hybrid_opt.validate.calibration import press
from hybrid_opt.validate.scenes import rigid_scene

FIG_DIR = figure_dir()  # PNGs to a temporary folder

# %% [markdown]
# ## The contact stiffness in N/m
#
# MuJoCo's `solref = (-s, -b)` is not a spring of `s` N/m: along the contact normal the
# static stiffness is `s / ((1 - d) Â)` with `d` the `solimp` impedance and `Â` the tool's
# `body_invweight0`. The scene asks for `s = k_e (1 - d) Â`; a press with a known force
# and the penetration read from MuJoCo's contact distance checks it.

# %%
for k_e in (1e3, 1e4, 1e5):
    p = press(rigid_scene(3.6, k_e, physics_dt=1e-4))
    print(f"requested {k_e:8.0f} N/m  measured {p.measured:12.6f} N/m  ({100 * p.error:+.1e} %)")
    assert p.ok

# %% [markdown]
# ## A stable and an unstable point, with 0, 1 and 2 samples of sensor delay
#
# `rigid-1dof` at preset 2.33, n = 0.2, k_e = 10⁴ N/m, 1 kHz, MuJoCo's RK4 at 0.1 ms.
# The delay is the controller's own FIFO; two samples of it make the loop unstable, which
# ρ(Φ) predicts and ρ(A_dis) (no sampling, no delay) cannot.

# %%
runs = []
for d in (0, 1, 2):
    r = mujoco_run("rigid-1dof", preset="2.33", n=0.2, delta=0.05, k_e=1e4,
                   delay=d * 1e-3, periods=20, calibrate=False)
    runs.append(r)
    print(f"delay {d}: rho(Phi) {r.rho_phi:.6f}  measured {r.growth_rate:.6f}  "
          f"({100 * r.relative_error:+.3f} %)  rho(A_dis) {r.rho_adis:.4f}")
    assert abs(r.relative_error) < 5e-3
    ref = lifted_map("rigid-1dof", preset="2.33", n=0.2, delta=0.05, k_e=1e4,
                     sample_time=1e-3, delay=d * 1e-3).spectral_radius
    assert r.rho_phi == ref and r.observed_stable == (ref < 1)

# %%
png = show_plot(run_figure(runs[2]), FIG_DIR, "ch8-run.png")

# %% [markdown]
# ## The flexible joint
#
# A link and a motor body coupled by a tendon of stiffness K_m, the contact on the link;
# `flexible-1dof-pd` is only stable at this gain set with a fast controller: 10 kHz, MuJoCo
# at 10 µs.

# %%
r = mujoco_run("flexible-1dof-pd", n=0.4, delta=0.025, k_e=1e4, sample_time=1e-4,
               periods=10, calibrate=False)
print(f"rho(Phi) {r.rho_phi:.6f}  measured {r.growth_rate:.6f}  ({100 * r.relative_error:+.3f} %)")
assert abs(r.relative_error) < 2e-2

# %% [markdown]
# ## The Panda
#
# `hybrid-opt validate rigid-ndof-nonlinear --robot panda --n 0.5 --ke 1e4` runs the
# joint-space hybrid law with the arm's M(q), C(q, q̇), g(q) against the Panda loaded from
# example-robot-data's URDF through `mujoco.MjSpec` (the `[robots]` extra; about 30 s a run,
# so it is not run here). The scene's mass matrix is pinocchio's to rounding:

# %%
import importlib.util

if importlib.util.find_spec("pinocchio") is not None:
    try:
        from hybrid_opt.models.robots import PANDA_Q, panda
        from hybrid_opt.validate.arm_scene import arm_scene, inertia_check

        scene = arm_scene(panda(), PANDA_Q, 1e4, physics_dt=1e-4, depth=0.005)
        print(inertia_check(scene, np.array(PANDA_Q)))
    except Exception as exc:  # the robots extra may be missing
        print("the Panda is not available here:", exc)
