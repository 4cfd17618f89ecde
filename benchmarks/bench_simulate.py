"""Benchmark (on demand): the mapaccum simulator against solve_ivp run per control step.

5 s at 1 ms with a 2 ms sensor delay: hybrid rigid-1dof (preset 3.26, m_hat = 0.8 m; the
K_p = 1e6 loop of 2.34 does not survive any delay) and flexible-1dof (5.58, impedance:
its admittance mode is unstable at these gains, see the report); and 5 s of lwr-joint
(6.5, hybrid, no delay). The baseline evaluates the same CasADi laws from Python and
integrates plant + reference with ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8) over
every control step. Run: ``python benchmarks/bench_simulate.py``.

``simulate`` is timed after one warm-up call (kernels built and compiled, or loaded from the
disk cache, as every later call in a session reuses them): "repeat" is the same call again
(parameter-dependent values memoised too), "new params" clears those memos before each
call, as a parameter sweep would see (rest state, substep eigenvalues, exact
discretisation and the ideal run recomputed; the compiled kernel reused).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from hybrid_opt.simulate import model_laws, simulate
from hybrid_opt.simulate.options import Options
from hybrid_opt.simulate.run import _grid, _initial_plant, _values, clear_memos


def baseline(model: str, controller: str, preset: str, overrides: dict, duration: float,
             delay: float, **kw) -> tuple[float, float]:
    """(seconds, final x) of the naive loop: Python controller, solve_ivp per sample."""
    o = Options(controller=controller, duration=duration, delay=delay, **kw)
    laws = model_laws(model)
    _, p, _ = _values(laws, model, o, preset, overrides)
    g = _grid(o, laws)
    nz = laws.nz
    z = _initial_plant(laws, p, o.x_init)
    w = np.array([o.x_init, 0.0])
    buf = [np.concatenate([z, [-o.k_e * (z[0] - o.env_rest)]])] * g["delay"]
    t0 = time.perf_counter()
    for k in range(g["steps"]):
        now = np.concatenate([z, [-o.k_e * (z[0] - o.env_rest)]])
        buf.append(now)
        meas = buf.pop(0)
        zm, fm = meas[:nz], meas[nz]
        mode = g["mode"][k]
        if g["reset"][k]:
            w = np.array(laws.reset(zm, fm, np.zeros(laws.n_free), o.k_e, p)).ravel()
        u = float(laws.law_a(zm, w, fm, p) if mode else laws.law_i(zm, fm, p))

        def rhs(_t, y, u=u, fm=fm, mode=mode):
            zz, ww = y[:nz], y[nz:]
            f = -o.k_e * (zz[0] - o.env_rest)
            dz = np.array(laws.plant(zz, u, f, p)).ravel()
            dw = mode * np.array(laws.reference(ww, fm, p)).ravel()
            return np.concatenate([dz, dw])

        sol = solve_ivp(rhs, (0.0, o.dt), np.concatenate([z, w]), rtol=1e-8, atol=1e-10)
        z, w = sol.y[:nz, -1], sol.y[nz:, -1]
    return time.perf_counter() - t0, float(z[0])


def timed(fn, repeat: int = 5, before=None) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        if before is not None:
            before()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    # flexible-1dof at 5.58 is unstable sampled at 1 ms with a 2 ms delay in either mode
    cases = [("rigid-1dof", "hybrid", "3.26", dict(m_hat=0.8), 0.002),
             ("flexible-1dof", "impedance", "5.58", {}, 0.0)]
    for model, controller, preset, extra, delay in cases:
        kw = dict(controller=controller, n=0.5, delta=0.05, k_e=100.0, duration=5.0,
                  preset=preset, delay=delay) | extra
        simulate(model, **kw)  # build once (as every later call in a session reuses it)
        fast, r = timed(lambda kw=kw, model=model: simulate(model, **kw))
        cold, _ = timed(lambda kw=kw, model=model: simulate(model, **kw), before=clear_memos)
        slow, x_end = baseline(model, controller, preset, extra, 5.0, delay, n=0.5,
                               delta=0.05, k_e=100.0)
        print(f"{model:<14} {controller:<9} 5 s @ 1 ms, delay {delay * 1e3:g} ms: "
              f"solve_ivp per step {slow:6.2f} s; simulate repeat {fast * 1e3:6.2f} ms "
              f"(ratio {slow / fast:5.0f}x), new params {cold * 1e3:6.2f} ms "
              f"(ratio {slow / cold:5.0f}x)  (final x {r.states['x'][-1]:.6f} vs {x_end:.6f})")
    kw = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=5.0, preset="6.5")
    simulate("lwr-joint", **kw)
    fast, r = timed(lambda: simulate("lwr-joint", **kw))
    cold, _ = timed(lambda: simulate("lwr-joint", **kw), before=clear_memos)
    print(f"lwr-joint      hybrid    5 s @ 1 ms: simulate repeat {fast * 1e3:.2f} ms, "
          f"new params {cold * 1e3:.2f} ms (final q {r.states['q'][-1]:.6f})")


if __name__ == "__main__":
    main()
