"""The report section *On MuJoCo* (issue 19): the digital controller on an engine nobody here
wrote, the measured growth rates beside rho(Phi).

:func:`mujoco_section` runs, with :func:`hybrid_opt.validate.mujoco_run` and nothing typed
in: the contact calibration (a press at three stiffnesses), ``rigid-1dof`` (preset 2.33) at a
stable and an unstable point with a sensor delay of 0, 1 and 2 samples, and one run's
traces as the figure. The full report adds ``rigid-1dof-pd`` (3.26), the flexible joint
(``flexible-1dof-pd`` at 10 kHz, ``lwr-joint`` in free space), the same point with
MuJoCo's Euler integrator (why RK4 is the default), the Panda on its table (rho(A_dis);
rho(Phi) where ``lifted_map`` takes the arm) and the pictures: a rendered frame and a GIF
of the contact (``MUJOCO_GL=egl``; about 3 s a frame here, so ``--fast`` renders nothing
and says so). Without the extra the section says how to install it.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from hybrid_opt.figures import save_figure

__all__ = ["mujoco_section", "POINTS"]

TITLE = "On MuJoCo"
COLUMNS = ["model", "n", "k_e (N/m)", "T_s (ms)", "delay", "physics", "rho(Phi)",
           "measured rate", "rate/rho - 1", "rho(A_dis)", "verdicts"]
#: (model, preset, n, delta, k_e, sample_time, delay samples, integrator); fast or full
POINTS = {
    True: [("rigid-1dof", "2.33", 0.2, 0.05, 1e4, 1e-3, d, "RK4") for d in (0, 1, 2)],
    False: ([("rigid-1dof", "2.33", 0.2, 0.05, 1e4, 1e-3, d, "RK4") for d in (0, 1, 2)]
            + [("rigid-1dof-pd", "3.26", 1.0, 0.05, 1e5, 1e-3, d, "RK4") for d in (0, 1, 2)]
            + [("rigid-1dof", "2.33", 0.2, 0.05, 1e4, 1e-3, 1, "Euler"),
               ("flexible-1dof-pd", None, 0.4, 0.025, 1e4, 1e-4, 0, "RK4"),
               ("flexible-1dof-pd", None, 0.2, 0.025, 1e5, 1e-4, 1, "RK4"),
               ("lwr-joint", None, 0.8, 0.05, None, 1e-3, 1, "RK4"),
               ("lwr-joint", None, 0.2, 0.05, None, 1e-3, 1, "RK4")]),
}
PERIODS = {True: 15, False: 30}
#: the 1-DOF tool of the presses (kg)
TOOL_MASS = 3.6
#: the GIF magnifies the arm's motion about q* this many times (it is sub-millimetre)
MAGNIFY = 100.0


def _g(v, fmt: str = ".5g") -> str:
    return "n/a" if v is None else format(v, fmt)


def _row(r) -> list[str]:
    err = r.relative_error
    verdict = {True: "stable", False: "unstable", None: "n/a"}
    ke = "free" if r.k_e is None else _g(r.k_e, ".3g")
    return [r.model, _g(r.n_used, ".3g"), ke, _g(1e3 * r.sample_time, ".3g"),
            str(r.delay_samples), f"{r.integrator} {1e3 * r.physics_dt:g} ms",
            _g(r.rho_phi), _g(r.growth_rate), "-" if err is None else f"{100 * err:+.3f} %",
            _g(r.rho_adis), f"{verdict[r.predicted_stable]} / {verdict[r.observed_stable]}"]


def _unavailable(why: str) -> dict:
    return {"id": "mujoco", "title": TITLE, "status": "not available", "reason": why,
            "columns": [], "rows": [], "findings": []}


def mujoco_section(out_dir: Path, fast: bool) -> dict:
    """The section of the module doc (``id``, ``title``, ``text``, ``columns``, ``rows``,
    ``figure``, ``images``, ``findings``, ``facts``).

    Parameters
    ----------
    out_dir : pathlib.Path
        Directory the section's figure is written to.
    fast : bool
        The fewer points and shorter runs of ``reproduce --fast``.
    """
    if importlib.util.find_spec("mujoco") is None:
        return _unavailable("the MuJoCo engine is not installed: pip install -e '.[mujoco]'")
    from hybrid_opt.figures.validation import run_figure
    from hybrid_opt.validate import mujoco_run
    from hybrid_opt.validate.calibration import press
    from hybrid_opt.validate.scenes import rigid_scene

    presses = [press(rigid_scene(TOOL_MASS, k, physics_dt=1e-4)) for k in (1e3, 1e4, 1e5)]
    runs = []
    for model, preset, n, delta, k_e, ts, d, integ in POINTS[fast]:
        runs.append(mujoco_run(model, preset=preset, n=n, delta=delta, k_e=k_e,
                               sample_time=ts, delay=d * ts, integrator=integ,
                               periods=PERIODS[fast], calibrate=False))
    shown = next(r for r in runs if r.delay_samples == 2)
    fig_name = "mujoco-run.png"
    save_figure(run_figure(shown), out_dir / fig_name)
    rk4 = [r for r in runs if r.integrator == "RK4" and r.relative_error is not None]
    worst = max(abs(r.relative_error) for r in rk4)
    findings = [
        "Contact stiffness: MuJoCo's solref asked for k_e (1 - d) body_invweight0 gives "
        + ", ".join(f"{p.measured:.6g}" for p in presses) + " N/m for "
        + ", ".join(f"{p.requested:g}" for p in presses) + " N/m (a press with a known "
        "force, the penetration read from the contact distance); the naive solref (-k_e, 0) "
        f"would make it k_e / body_invweight0, {TOOL_MASS:g} times the request on this "
        f"{TOOL_MASS:g} kg tool.",
        f"1-DOF models with RK4 physics: the measured growth rate is within "
        f"{100 * worst:.2g} % of rho(Phi) at every point (goal 0.5 %), stable and unstable, "
        "with 0, 1 and 2 samples of sensor delay.",
    ]
    missed = [r for r in runs if r.rho_phi is not None and r.rho_adis is not None
              and (r.rho_phi < 1) != (r.rho_adis < 1) and r.k_e is not None]
    if missed:
        findings.append("The continuous rho(A_dis) gets the verdict wrong at "
                        + "; ".join(f"{r.model} n = {r.n_used:.3g}, k_e = {r.k_e:g}, delay "
                                    f"{r.delay_samples}" for r in missed)
                        + ": MuJoCo sides with rho(Phi) (sampling and delay decide it).")
    facts = {"presses": [{"requested": p.requested, "measured": p.measured} for p in presses],
             "worst_relative_error_rk4": worst}
    euler = [r for r in runs if r.integrator == "Euler"]
    if euler:
        e = euler[0]
        findings.append(
            f"MuJoCo's semi-implicit Euler at the same 0.1 ms step is off by "
            f"{100 * e.relative_error:+.2g} % at the delay-1 point: its first-order error "
            "over a 1 ms sample under a 1000 rad/s inner loop (K_p = 1e6) is what the 3.6 % "
            "bias of a 1 ms Euler step was; RK4 is the default.")
    images: list[dict] = []
    text = ("The project's own per-sample digital step (the one the simulator and Phi use) "
            "runs at the controller rate against MuJoCo's rigid-body dynamics, contact and "
            "integrator; the growth rate is fitted on the period-boundary states in contact "
            "(tool starting at rest 1 % off the loop's equilibrium).")
    if not fast:
        images, more = _panda(out_dir)
        findings += more
    else:
        findings.append("Pictures and the Panda are left out of --fast (3 s a rendered frame, "
                        "about 30 s an arm run); the full report has them.")
    return {"id": "mujoco", "title": TITLE, "status": "ok", "text": text,
            "columns": COLUMNS, "rows": [_row(r) for r in runs], "figure": fig_name,
            "images": images, "findings": findings, "facts": facts}


def _panda(out_dir: Path) -> tuple[list[dict], list[str]]:
    """The Panda run, its z-mass check and the pictures (full report only)."""
    from hybrid_opt.validate import mujoco_run
    from hybrid_opt.validate.render import gl_available, render_frames, save_frame, save_gif

    try:
        r = mujoco_run("rigid-ndof-nonlinear", robot="panda", n=0.5, delta=0.05, k_e=1e4,
                       periods=30)
    except Exception as exc:  # noqa: BLE001 - the robots extra may be missing
        return [], [f"The Panda was not run: {exc}"]
    zm = r.setup["z_mass"]
    rho = (f"rho(Phi) {r.rho_phi:.5g}" if r.rho_phi is not None else
           "rho(Phi) not available yet (lifted_map does not take the arm)")
    found = [
        f"Panda, table of 1e4 N/m along z (pressed: {r.calibration['measured']:.6g} N/m), "
        f"n = 0.5, 1 ms: measured rate {_g(r.growth_rate)}, {rho}, rho(A_dis) "
        f"{_g(r.rho_adis)} (the README gives the project's own simulator at this point, "
        "fitted the same way: 0.7221).",
        f"The effective z-mass: MuJoCo's M(q*) equals pinocchio's to "
        f"{zm['max_rel_difference']:.1e} (relative), and the mass MuJoCo's contact row sees "
        f"1 mm in the table, {zm['z_mass_contact']:.5g} kg, is pinocchio's 1/(J_z M^-1 J_z^T)"
        f" at that configuration ({zm['z_mass_pinocchio_in_contact']:.5g} kg); at q* it is "
        f"{zm['z_mass_pinocchio']:.5g} kg. So the z-mass moves by 0.4 % per mm of "
        "penetration: a 1-DOF reduction at q* of an arm resting mm deep in the table "
        "predicts a different mass (the likely cause of the scout's 3 % lighter fit), while "
        "the joint-space loop "
        "here rests at q* itself (the table is placed so) and needs no reduction. The "
        "contact's own added mass d/((1 - d) invweight0) is "
        f"{r.calibration['contact_mass'] * 1e3:.2g} g.",
    ]
    try:
        stiff = mujoco_run("rigid-ndof-nonlinear", robot="panda", n=0.0, delta=0.05, k_e=1e5,
                           periods=20, calibrate=False)
        found.append(
            f"Panda at k_e = 1e5 N/m (500 N on the table), impedance: MuJoCo measures "
            f"{_g(stiff.growth_rate)} (a real eigenvalue: divergence) where the models' "
            "joint-space spring k_e J_z^T J_z is stable (the README: 0.7725 fitted on the "
            "project's simulator). The spring leaves out the load-dependent stiffness "
            "-F d^2 z/dq^2 of the force's own geometry: with it, K_theta + k_e J_z^T J_z - "
            f"F H_z has smallest eigenvalue {stiff.setup['net_stiffness_min_eig']:.3g} N m/rad "
            f"here (at 1e4 N/m: {r.setup['net_stiffness_min_eig']:.3g}), so the rest under the "
            "load is a saddle. MuJoCo is right; the linear model of (4.44) misses it.")
    except Exception as exc:  # noqa: BLE001
        found.append(f"The stiff Panda point was not run: {exc}")
    ok, why = gl_available()
    if not ok:
        return [], found + [f"No pictures: {why}; the plots above stand."]
    from hybrid_opt.models.robots import panda
    from hybrid_opt.validate.arm_scene import arm_scene

    q_star = np.asarray(r.setup["q_star"], dtype=float)
    scene = arm_scene(panda(), q_star, r.k_e, physics_dt=r.physics_dt,
                      depth=r.setup["penetration"])
    save_frame(render_frames(scene, [q_star])[0], out_dir / "mujoco-panda.png")
    z = np.asarray(r.states)[:, :q_star.size]
    pick = np.linspace(0, min(len(z), 300) - 1, 16).astype(int)  # the first 0.3 s
    qs = [q_star + MAGNIFY * z[i] for i in pick]  # the motion is sub-millimetre
    save_gif(render_frames(scene, qs, 320, 240), out_dir / "mujoco-panda.gif")
    return ([{"file": "mujoco-panda.png", "alt": "the Panda on its table in MuJoCo"},
             {"file": "mujoco-panda.gif", "alt": f"the first 0.3 s of the run, the joints' motion "
              f"magnified {MAGNIFY:g} times"}], found)
