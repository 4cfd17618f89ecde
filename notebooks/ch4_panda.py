# ---
# jupyter:
#   jupytext:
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
# # Chapter 4 on a real arm: the Franka Panda from its URDF
#
# The N-DOF models of chapter 4 (`rigid-ndof-linear`, (4.1)-(4.30); `rigid-ndof-nonlinear`,
# (4.35)-(4.68)) with the joint-space parameters of the 7-DOF Franka Panda, built by
# `hybrid_opt.models.robots` from the URDF shipped by `example-robot-data` (the optional extra:
# `pip install -e '.[robots]'`), fingers locked at 0:
#
# * **configuration** `q*` = the `default` state of the Panda's SRDF,
#   `(0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4)` rad: elbow up, tool pointing down;
# * **contact**: the tool frame `panda_hand_tcp` touches a horizontal surface of stiffness
#   `k_e` along world z, `K = diag(0, 0, k_e)`, mapped to joint space as
#   `k_e J_z^T J_z` at `q*` (`J` the frame Jacobian, `LOCAL_WORLD_ALIGNED`): a rank-one
#   joint stiffness, not the `k_e I` of the thesis;
# * **linear model**: `M = M(q*)` (pinocchio's `crba`), `C = 0` (Coriolis at rest),
#   `G = dg/dq (q*)`; `C` and `G` cancel from (4.3), (4.5), so the closed loop depends on
#   the arm through `M(q*)` and `k_e` only;
# * **gains**: `K_p = 1e4 I` N m/rad, `K_d = 1.4 (M # K_p)`, `M_theta = I`,
#   `K_theta = 100 I`, `D_theta = 1.4 (M_theta # K_theta)` (the defaults' rule);
#   period `delta = 0.05` s.
#
# It shows a stability map over `(n, k_e)`, a Moore-Penrose `K_h` in the sense of (3.58)
# with the reset of (4.21) keeping `edot_d` free, and a simulated hybrid contact of the
# nonlinear Panda (its full `M(q)`, `C(q, qdot)`, `g(q)` as the plant).

# %%
import time

import matplotlib.pyplot as plt
import numpy as np
import scipy.linalg

from hybrid_opt.analysis.stability import analyse_point, stability_map
from hybrid_opt.models.robots import PANDA_Q, arm_parameters, panda

t_start = time.perf_counter()
arm = panda()
lin = arm_parameters("rigid-ndof-linear", arm, PANDA_Q, (0.0, 0.0, 1.0))  # K = diag(0,0,1)
q_star = lin.q
J = arm.jacobian(q_star)
print("joints:", ", ".join(arm.joint_names))
print("tool position at q* (m):", np.round(arm.ee_position(q_star), 4))
print("eigenvalues of M(q*) (kg m^2):", np.round(np.linalg.eigvalsh(lin.overrides["M"]), 4))
print("J_z (m/rad):", np.round(J[2], 4))
print("rank of J_z^T J_z:", np.linalg.matrix_rank(lin.ke_shape, tol=1e-9))

# %% [markdown]
# ## Stability map over `(n, k_e)`
#
# Spectral radius of the one-period map `A_dis = S_ia expm(A_a n delta) S_ai
# expm(A_i (1 - n) delta)` (4.33), Theorem 2: stable iff `rho < 1`. The stiffness axis
# multiplies the contact shape: `k_e(joint) = k_e J_z^T J_z`.

# %%
DELTA = 0.05
GAINS = {"K_p": 1e4, "K_theta": 100.0, "M_theta": 1.0}
params = dict(lin.overrides) | GAINS | {"dof": arm.dof, "ke_shape": lin.ke_shape}
ns = np.linspace(0.0, 1.0, 41)
kes = np.logspace(1, 7, 41)
t0 = time.perf_counter()
R = stability_map("rigid-ndof-linear", delta=DELTA, n=ns, k_e=kes, **params)
print(f"{R.size} points in {time.perf_counter() - t0:.1f} s; stable: {(R < 1).sum()}")

fig, ax = plt.subplots(figsize=(6, 4.5))
im = ax.pcolormesh(ns, kes, np.log10(R.T), shading="nearest", cmap="coolwarm", vmin=-1, vmax=1)
ax.contour(ns, kes, R.T, levels=[1.0], colors="k")
ax.set_yscale("log")
ax.set_xlabel("n (admittance fraction)")
ax.set_ylabel("k_e along z [N/m]")
ax.set_title("Panda, rigid-ndof-linear: log10 rho(A_dis)")
fig.colorbar(im, ax=ax)
plt.show()

# %% [markdown]
# **Check.** One point of the map against scipy: the matrices of the model at that `k_e`
# (through the library, at `k_e = 1e5 J_z^T J_z`), the period map by two
# `scipy.linalg.expm` and its eigenvalues.

# %%
from hybrid_opt.models.ndof.resolve import matrix_model  # noqa: E402

n_chk, ke_chk = 0.5, 1e5
mm = matrix_model("rigid-ndof-linear", dof=arm.dof, overrides=dict(lin.overrides) | GAINS,
                  k_e=ke_chk * lin.ke_shape)
m = mm.matrices
A_dis = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n_chk * DELTA) @ m["S_ai"]
         @ scipy.linalg.expm(m["A_i"] * (1 - n_chk) * DELTA))
rho_scipy = np.abs(np.linalg.eigvals(A_dis)).max()
rho_lib = analyse_point("rigid-ndof-linear", delta=DELTA, n=n_chk, k_e=ke_chk,
                        **params).spectral_radius
print(f"rho at n = {n_chk}, k_e = {ke_chk:g}: library {rho_lib:.12f}, scipy {rho_scipy:.12f}")
assert abs(rho_lib - rho_scipy) < 1e-9 * max(1.0, rho_scipy)

# %% [markdown]
# ## A Moore-Penrose switching gain `K_h`
#
# Chapter 4 resets both `e_d` and `edot_d` by continuity of `tau` and `dtau/dt`
# (4.21)-(4.22). As in chapter 3 (3.56)-(3.60) we keep the first, the continuity of the
# torque (4.21), and leave `edot_d` free: `edot_d = K_h X_i(t_k)`. The reset becomes
# `X_a = S_ai' X_i + B_ai u` with `S_ai'` the rows of `S_ai` for `(e, edot, e_d)` and zero
# rows for `edot_d`, `B_ai` the selector of `edot_d`. Over one period `X(t_k + delta) =
# (A_dis' + B_dis K_h) X(t_k)` with `A_dis' = S_ia E_a S_ai' E_i`, `B_dis = S_ia E_a B_ai`
# (3.47). The desired behaviour is the impedance (4.2) with the environment on `(e, edot)`:
# `A_des` is the `(e, edot)` block of `A_i` (the impedance law cancels the plant exactly),
# and `K_h = pinv(W B_dis) (expm(A_des delta) W - W A_dis')` with `W = [I 0]` (5.109).

# %%
from hybrid_opt.models.ndof.resolve import ke_family  # noqa: E402

N = arm.dof
fam = ke_family("rigid-ndof-linear", dof=N, overrides=dict(lin.overrides) | GAINS,
                ke_shape=lin.ke_shape)  # the matrices as base + k_e * slope
names = fam.state_names["impedance"]
free = [names.index(f"edot_d_{j + 1}") for j in range(N)]
B_ai = np.zeros((4 * N, N))
B_ai[free, np.arange(N)] = 1.0
W = np.eye(4 * N)[: 2 * N]


def rho_of(a):
    return np.abs(np.linalg.eigvals(a)).max()


def moore_penrose(n, k_e):
    """K_h and the period maps at (n, k_e): (3.47), (3.58) with W = [I 0] (5.109)."""
    m = fam.at(k_e)
    E_a = scipy.linalg.expm(m["A_a"] * n * DELTA)
    E_i = scipy.linalg.expm(m["A_i"] * (1 - n) * DELTA)
    S_ai_free = m["S_ai"].copy()
    S_ai_free[free] = 0.0  # edot_d is the designer's; e_d keeps (4.21)
    A_dis = m["S_ia"] @ E_a @ m["S_ai"] @ E_i
    A_free = m["S_ia"] @ E_a @ S_ai_free @ E_i
    B_dis = m["S_ia"] @ E_a @ B_ai
    A_des = m["A_i"][: 2 * N, : 2 * N]
    assert np.allclose(m["A_i"][: 2 * N, 2 * N:], 0.0)  # the plant block ignores the reference
    target = scipy.linalg.expm(A_des * DELTA) @ W
    K_h = np.linalg.lstsq(W @ B_dis, target - W @ A_free, rcond=None)[0]
    return dict(K_h=K_h, A_dis=A_dis, A_free=A_free, A_closed=A_free + B_dis @ K_h,
                desired=scipy.linalg.expm(A_des * DELTA), target=target)


n_mp, ke_mp = 0.7, 1e5
d = moore_penrose(n_mp, ke_mp)
print(f"at n = {n_mp}, k_e = {ke_mp:g} N/m:")
for k, label in (("A_dis", "A_dis, reset (4.21)-(4.22)"), ("A_free", "edot_d = 0"),
                 ("A_closed", "A_dis' + B_dis K_h"), ("desired", "expm(A_des delta)")):
    print(f"  rho {label:<28} {rho_of(d[k]):.6f}")
print(f"  K_h: {d['K_h'].shape}, largest entry {np.abs(d['K_h']).max():.3g}; "
      f"|W A_closed - A_d W| = {np.abs(W @ d['A_closed'] - d['target']).max():.3g}")

# the same over a coarser grid: where does K_h stabilise what (4.21)-(4.22) does not?
ns_mp, kes_mp = np.linspace(0.05, 0.95, 19), np.logspace(1, 7, 19)
R_mp = np.array([[rho_of(moore_penrose(nv, kv)["A_closed"]) for kv in kes_mp]
                 for nv in ns_mp])
R_open = stability_map("rigid-ndof-linear", delta=DELTA, n=ns_mp, k_e=kes_mp, **params)
print(f"stable points of {R_mp.size}: reset (4.21)-(4.22) {(R_open < 1).sum()}, "
      f"Moore-Penrose K_h {(R_mp < 1).sum()}, both {((R_open < 1) & (R_mp < 1)).sum()}")
fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
for ax, R_, title in ((axes[0], R_open, "reset (4.21)-(4.22)"),
                      (axes[1], R_mp, "Moore-Penrose K_h")):
    im = ax.pcolormesh(ns_mp, kes_mp, np.log10(R_.T), shading="nearest", cmap="coolwarm",
                       vmin=-1, vmax=1)
    ax.contour(ns_mp, kes_mp, R_.T, levels=[1.0], colors="k")
    ax.set_yscale("log")
    ax.set_xlabel("n")
    ax.set_title(title)
axes[0].set_ylabel("k_e along z [N/m]")
fig.colorbar(im, ax=axes, label="log10 rho")
plt.show()


# %% [markdown]
# ## A simulated hybrid contact
#
# The nonlinear model (4.35) with the Panda's own `M(q)`, `C(q, qdot)`, `g(q)` as the plant
# and the computed-torque laws (4.37), (4.39), (4.41) with the same functions. The joint
# coordinates of the run are offsets from `q*`; the surface is at the tool's height at `q*`
# (`env_rest = 0`, `k_e = 5000 N/m` along z), and the virtual trajectory `q_0` pushes the
# tool 1 cm into it, `q_0 = J_z^+ (-0.01)`. By (4.45) the error to the ideal response `r`
# converges; the contact force along z is `F_z = -k_e J_z (q - q*)` (linearised).

# %%
from hybrid_opt.simulate import simulate  # noqa: E402

KE_SIM = 5000.0
nl = arm_parameters("rigid-ndof-nonlinear", arm, PANDA_Q, (0.0, 0.0, 1.0))
q0 = np.linalg.pinv(J[2:3]) @ np.array([-0.01])
run = dict(n=0.5, delta=DELTA, k_e=KE_SIM, duration=0.6, dt=0.001, preset=None,
           overrides={"K_p": 1e4}, dof=N, arm=nl.plant, ke_shape=nl.ke_shape, x0=q0,
           x_init=0.0, env_rest=0.0)
t0 = time.perf_counter()
hyb = simulate("rigid-ndof-nonlinear", controller="hybrid", **run)
ideal = simulate("rigid-ndof-nonlinear", controller="ideal", **run)
print(f"two runs in {time.perf_counter() - t0:.1f} s")
for k in ("steady_state_error", "rms_vs_ideal", "peak_force", "max_switch_jump"):
    print(f"{k:<20} {hyb.metrics[k]:.4g}")

q_h = np.array([hyb.states[f"q_{j + 1}"] for j in range(N)])
q_i = np.array([ideal.states[f"q_{j + 1}"] for j in range(N)])
fz_h, fz_i = -KE_SIM * (J[2] @ q_h), -KE_SIM * (J[2] @ q_i)
fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
a1.plot(hyb.t, fz_h, label="hybrid (n = 0.5)")
a1.plot(ideal.t, fz_i, "--", label="ideal impedance (4.2)")
# the ideal's equilibrium (4.45): (K_theta + k_e) r = K_theta q_0 (surface at q*)
r_ss = np.linalg.solve(100.0 * np.eye(N) + KE_SIM * nl.ke_shape, 100.0 * q0)
a1.axhline(-KE_SIM * (J[2] @ r_ss), color="0.6", lw=0.8, label="equilibrium of (4.45)")
a1.set_ylabel("F_z [N] (surface on tool)")
a1.legend()
a2.plot(hyb.t, 1e3 * (J[2] @ q_h), label="tool z - z(q*) [mm]")
a2.set_xlabel("t [s]")
a2.set_ylabel("tool z [mm]")
a2.legend()
fig.suptitle("Panda pressing on a surface, k_e = 5000 N/m along z")
plt.show()

# %% [markdown]
# ## The Panda as it runs: the digital loop at 1 kHz
#
# The maps above idealise the controller. A real one samples at `T_s = 1 ms`, holds its
# torque over the sample and sees position, velocity and force a few samples late. The
# lifted one-period map `Phi` of that loop (`hybrid_opt.digital.arms`: zero-order hold,
# delay of `d` whole samples, reset from the delayed measurement) decides stability by
# `rho(Phi) < 1`. Side by side on the same `(n, k_e)` grid: the continuous `rho(A_dis)`,
# `rho(Phi)` at 0, 1 and 2 ms of delay, and the critical delay (the largest `D` with every
# delay `0 .. D` samples stable). `hybrid-opt reproduce` draws the same on a 21 x 21 grid.

# %%
from hybrid_opt.figures.arms_digital import arm_digital_figure  # noqa: E402
from hybrid_opt.report.arms_digital import (  # noqa: E402
    DELAYS,
    panda_digital_maps,
    panda_parameters,
)

t0 = time.perf_counter()
ns_d, kes_d, cap = np.linspace(0.0, 1.0, 11), np.geomspace(1e2, 1e7, 11), 4
pp = panda_parameters()
maps = panda_digital_maps(ns_d, kes_d, cap, pp)
print(f"continuous + {cap + 1} digital maps of {ns_d.size} x {kes_d.size} in "
      f"{time.perf_counter() - t0:.1f} s")
stable_c = maps["continuous"] < 1
for d in DELAYS:
    opt = stable_c & ~(maps["digital"][d] < 1)
    print(f"delay {d} ms: digital stable at {int((maps['digital'][d] < 1).sum())} of "
          f"{stable_c.size} points; the continuous map is optimistic at {int(opt.sum())}")
pt = stability_map("rigid-ndof-linear", delta=DELTA, n=0.7, k_e=1e6, sample_time=1e-3, **pp)
pc = stability_map("rigid-ndof-linear", delta=DELTA, n=0.7, k_e=1e6, **pp)
print(f"n = 0.7, k_e = 1e6 along z: rho(A_dis) = {float(pc.rho[0, 0]):.4f}, "
      f"rho(Phi) at 1 kHz = {float(pt.rho[0, 0]):.4f}")
fig = arm_digital_figure(ns_d, kes_d, maps["continuous"],
                         {d: maps["digital"][d] for d in DELAYS}, maps["critical"],
                         title="Panda, K_p = 1e4 I, contact along z, delta = 50 ms, "
                               "T_s = 1 ms", delay_cap=cap)
fig  # noqa: B018 - the notebook shows the figure

# %%
print(f"notebook total {time.perf_counter() - t_start:.1f} s")
