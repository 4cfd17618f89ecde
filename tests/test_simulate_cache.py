"""The simulator's kernel cache: identical results to the pre-cache implementation, kernels
built once per configuration and reused across parameter values and durations, compiled
kernels loaded from the disk cache, the ideal run only for the metrics, the VM fallback."""

import warnings

import numpy as np
import pytest

from hybrid_opt.digital.steps import ideal_step, sampled_step
from hybrid_opt.runtime import codegen
from hybrid_opt.runtime.codegen import NoCompilerWarning, find_compiler
from hybrid_opt.simulate import kernels, simulate
from hybrid_opt.simulate import run as run_mod

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

CASES = {
    "rigid_exact_delay": ("rigid-1dof", dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                          duration=0.5, preset="3.26", delay=0.002, m_hat=0.8)),
    "rigid_noise": ("rigid-1dof", dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                    duration=0.2, preset="3.26", noise=0.5, noise_states=1e-4, delay=0.002,
                    seed=3)),
    "flexible_impedance": ("flexible-1dof", dict(controller="impedance", k_e=100.0,
                           duration=0.5, preset="5.58")),
    "lwr_hybrid": ("lwr-joint", dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                   duration=0.3, preset="6.5")),
    "pd_continuous": ("rigid-1dof-pd", dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                      duration=0.3, preset="2.34", sample_time=0, dt=1e-4)),
    "pd_surface_friction": ("rigid-1dof-pd", dict(controller="hybrid", n=0.5, delta=0.05,
                            k_e=1000.0, duration=0.4, preset="2.34", environment="surface",
                            surface=0.3, friction=(0.5, 0.2), saturation=50.0,
                            k_h=(1.0, 0.5), k_pa=0.01)),
    "ideal": ("rigid-1dof", dict(controller="ideal", k_e=100.0, duration=1.0, preset="2.34")),
    "admittance_trunc": ("flexible-1dof", dict(controller="admittance", k_e=100.0,
                         duration=3.0, preset="5.58", on_diverge="truncate")),
}

# Recorded with the implementation before the kernel cache (mapaccum over the whole run,
# built per call, CasADi VM): samples at t_1, t_{N/3}, t_{2N/3}, t_N and three metrics.
GOLDEN = {
    "rigid_exact_delay": {
        "len": 501,
        "x": (3.9999666667777766e-05, 0.48975476020494685, 0.5665583553788163, 0.479952416680526),
        "xdot": (0.0799986666733333, 2.5133005086601514, -0.7431028043751361, -0.09124040275096273),
        "x_d": (0.0, 0.4811019330328487, 0.5630399472434129, 0.4840090411494606),
        "xdot_d": (0.0, 2.648219387161031, -0.7887495010690124, -0.03964074838959132),
        "control": (80.0, 22.17104273143687, 53.0346140065106, 52.88304792390697),
        "force": (-0.003999966666777777, -48.97547602049468, -56.65583553788163, -47.9952416680526),
        "metrics": {"steady_state_error": -0.006287085303140816, "rms_vs_ideal":
            0.011308139389152738, "max_switch_jump": 12.624531797676191},
    },
    "rigid_noise": {
        "len": 201,
        "x": (4.999958333472221e-05, 0.16028650258403374, 0.41093942380763876, 0.5583573240433122),
        "xdot": (0.09999833334166663, 3.803992673951713, 3.1949883675528077, 1.249504292402831),
        "x_d": (0.0, 0.14286689729319885, 0.45154773645849516, 0.5769139405479706),
        "xdot_d": (0.0, 3.7591233702271403, 2.9125101662462725, 0.9395408253229518),
        "control": (100.0, 31.96474282896468, 16.269580254671894, 27.320461132940835),
        "force": (-0.004999958333472221, -16.028650258403374, -41.09394238076388,
            -55.83573240433122),
        "metrics": {"steady_state_error": 0.0071710298731166855, "rms_vs_ideal":
            0.0056203025486778945, "max_switch_jump": 3.2398088268445377},
    },
    "flexible_impedance": {
        "len": 501,
        "x": (7.443280044542904e-08, 0.231402189981233, 0.5297606720613219, 0.6158838860483303),
        "y": (0.00014608386696636304, 0.23251595391834662, 0.5307390882352033, 0.617794264148028),
        "xdot": (0.00029762942995622795, 2.093451837908098, 1.2069482866347219,
            -0.07225373584937336),
        "ydot": (0.29181788367325, 2.1182234257618417, 1.2126115753624467, -0.0666196228563166),
        "control": (405.42557310245394, 33.492699125300646, 8.01122416473585, 33.57967482478361),
        "force": (-7.443280044542904e-06, -23.1402189981233, -52.97606720613219,
            -61.588388604833035),
        "metrics": {"steady_state_error": 0.01198014873647979, "rms_vs_ideal": 0.008745333581762414,
            "max_switch_jump": 0.0},
    },
    "lwr_hybrid": {
        "len": 301,
        "q": (2.458625378969629e-07, 0.10315559907476375, 0.27788354667642434, 0.42341956826912786),
        "theta": (0.00014747095860330472, 0.10176176999075698, 0.2756152823856981,
            0.42157075142644185),
        "qdot": (0.0008184651354837993, 1.5414048524284663, 1.6467857891169457, 1.1296907614340537),
        "thetadot": (0.2941735182164897, 1.4918829654676233, 1.5268298929853994, 1.029673732593065),
        "q_d": (0.0, 0.141928513667008, 0.32604640454602335, 0.4615919462047833),
        "qdot_d": (0.0, 0.49412036107368723, 0.26656550835793474, 0.08318553070166261),
        "control": (405.6209849250224, 312.2736868606114, 246.2917792387358, -61.053856066646176),
        "force": (-2.4586253789696288e-05, -10.315559907476375, -27.788354667642434,
            -42.341956826912785),
        "metrics": {"steady_state_error": -0.04896560104459852, "rms_vs_ideal": 0.02460391642418491,
            "max_switch_jump": 347.3279572905026},
    },
    "pd_continuous": {
        "len": 3001,
        "x": (4.997912823474737e-07, 0.1660957580731297, 0.30526221515389906, 0.3864228245354595),
        "xdot": (0.00999373829093165, 1.8065320451748534, 1.0535392644183097, 0.6144007284330381),
        "x_d": (0.0, 0.166169176737419, 0.30532587148472407, 0.38648078756252663),
        "xdot_d": (0.0, 1.805379936788177, 1.0528673740939374, 0.6140088969039684),
        "control": (99.87480862313171, 60.76906483604795, 56.28138017626509, 57.45309192363019),
        "force": (-4.997912823474737e-05, -16.60957580731297, -30.526221515389906,
            -38.64228245354595),
        "metrics": {"steady_state_error": -0.1628026198337571, "rms_vs_ideal": 0.19235554546563097,
            "max_switch_jump": 14.454131221094912},
    },
    "pd_surface_friction": {
        "len": 401,
        "x": (2.491407517240181e-05, 0.15825846957106934, 0.34264797243482287, 0.3247090008486316),
        "xdot": (0.049805772129080474, 1.744288994381131, 0.733651910220991, -0.25538638592316404),
        "x_d": (0.0, 0.14996648555513614, 0.32571896621156854, 0.3278893577828931),
        "xdot_d": (0.0, 0.9511423479814969, 1.5646989729667466, 0.9880867687325869),
        "control": (50.0, -50.0, 50.0, 50.0),
        "force": (-0.0, -0.0, -42.647972434822876, -24.70900084863159),
        "metrics": {"steady_state_error": -0.026743711829727623, "rms_vs_ideal":
            0.13997189297954557, "max_switch_jump": 100.0},
    },
    "ideal": {
        "len": 1001,
        "x": (6.217388485654827e-05, 0.5258837137778185, 0.502214202959529, 0.4998177843680907),
        "xdot": (0.1240216368178374, -0.6653062471200664, 0.012699422427865821,
            0.003346812474970236),
        "control": (0.0, 0.0, 0.0, 0.0),
        "force": (-0.006217388485654826, -52.588371377781854, -50.2214202959529,
            -49.98177843680907),
        "metrics": {"steady_state_error": 0.0, "rms_vs_ideal": 0.0, "max_switch_jump": 0.0},
    },
    "admittance_trunc": {
        "len": 11,
        "x": (0.0, 9.935735074979319e-09, 2.6368214612235266e-06, -0.0016196971620506678),
        "y": (0.0, -7.925387185264376e-06, -0.08942399864031039, 73.99047231444254),
        "xdot": (0.0, 2.459314596232377e-06, -0.10755816248348182, 89.34678513871259),
        "ydot": (0.0, -0.02497671123336709, -221.32581468155368, 183051.56025071195),
        "x_d": (1.3727325757893661e-05, 0.00012300504460362898, 0.0006638257582317166,
            0.0013458007190627673),
        "xdot_d": (0.027424566214839203, 0.0817332441890264, 0.18820097675553393,
            0.2661803451631917),
        "control": (7.016333888607035, 458.21128963013007, 3523332.620237744, -2913784186.4683747),
        "force": (-0.0, -9.93573507497932e-07, -0.00026368214612235266, 0.16196971620506678),
        "metrics": {"steady_state_error": -0.0029651925931313584, "rms_vs_ideal":
            0.001012142964782684, "max_switch_jump": 0.0},
    },
}


#: the sampled hybrid / admittance runs integrate the reference exactly under the held force
#: since issue 11 (``digital.discretise``); the goldens used dp5 substeps, which agree to
#: about 1e-11 relative: these cases are checked to 1e-9, the others to 1e-12
EXACT_REFERENCE = {"rigid_exact_delay", "rigid_noise", "lwr_hybrid", "pd_surface_friction",
                   "admittance_trunc"}


def _check_golden(name: str, r) -> None:
    g = GOLDEN[name]
    tol = 1e-9 if name in EXACT_REFERENCE else 1e-12
    n = g["len"]
    assert len(r.t) == n
    idx = sorted({1, n // 3, (2 * n) // 3, n - 1})
    arrays = dict(r.states) | {"control": r.control, "force": r.force}
    assert set(arrays) == set(g) - {"len", "metrics"}
    for key, arr in arrays.items():
        want = np.array(g[key])
        scale = max(np.max(np.abs(want)), 1e-300)
        np.testing.assert_allclose(arr[idx], want, rtol=tol, atol=tol * scale,
                                   err_msg=f"{name}: {key}")
    for key, want in g["metrics"].items():
        assert r.metrics[key] == pytest.approx(want, rel=tol, abs=1e-15), f"{name}: {key}"


@pytest.fixture
def cc_env(monkeypatch, tmp_path):
    """A private cache folder with compilation allowed; no kernel memoised in the process."""
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    kernels.clear()
    yield tmp_path / "cache"
    kernels.clear()


@pytest.mark.filterwarnings("ignore::hybrid_opt.runtime.codegen.NoCompilerWarning")
@pytest.mark.parametrize("name", sorted(CASES))
def test_vm_results_match_the_pre_cache_implementation(vm_env, name):
    model, kw = CASES[name]
    run_mod.clear_memos()
    first = simulate(model, **kw)
    _check_golden(name, first)
    again = simulate(model, **kw)  # memoised kernel and parameter values
    _check_golden(name, again)
    for key, arr in first.states.items():
        assert np.array_equal(arr, again.states[key])


@needs_cc
@pytest.mark.slow
def test_compiled_results_match_and_load_from_the_disk_cache(cc_env):
    names = ("rigid_exact_delay", "lwr_hybrid", "pd_continuous")
    built = codegen.build_count()
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoCompilerWarning)
        for name in names:
            model, kw = CASES[name]
            _check_golden(name, simulate(model, **kw))
        assert codegen.build_count() > built
        assert any(cc_env.rglob("*_chunk*.so"))
        kernels.clear()  # a new process: the libraries come from the disk cache
        built = codegen.build_count()
        for name in names:
            model, kw = CASES[name]
            _check_golden(name, simulate(model, **kw))
        assert codegen.build_count() == built


@pytest.mark.filterwarnings("ignore::hybrid_opt.runtime.codegen.NoCompilerWarning")
def test_chunked_kernel_equals_one_mapaccum_over_the_run(vm_env):
    steps = 2 * kernels.CHUNK + 37
    step = sampled_step("rigid-1dof", 1e-3, 2, "dp5", 2, False)
    rng = np.random.default_rng(1)
    X0 = np.concatenate([[0.1, 0.0, 0.0, 0.0, 0.0, 0.0], rng.normal(size=6) * 1e-3])
    c = np.zeros((steps, step.nnz_in(1)))
    c[:, 0] = (np.arange(steps) // 25) % 2
    c[:, 1] = (np.arange(steps) % 50) == 25
    c[:, 2] = 1.0
    c[:, 3:] = rng.normal(size=(steps, step.nnz_in(1) - 3)) * 1e-4
    p = np.array([1.0, 10.0, 100.0, 1e4, 200.0, 0.8, 100.0, 1.0, 1.0])[:step.nnz_in(2)]
    s = np.zeros(step.nnz_in(3))
    s[0], s[6] = 100.0, np.inf
    e = np.zeros(step.nnz_in(4))
    e[-8:] = [1.0, 0.0, 1e-3, 1.0, 0.0, 0.0, 0.0, 0.0]  # reference [Phi_r, Gamma_r]
    Xs, Ys = kernels.Accumulator(step, mapped=True, compile_c=False).run(X0, (p, s, e), c)
    Xr, Yr = step.mapaccum("whole", steps)(X0, c.T, p, s, e)
    assert np.array_equal(Xs.T, np.array(Xr)) and np.array_equal(Ys.T, np.array(Yr))
    ideal = ideal_step("rigid-1dof", 1e-3, 1, "dp5")
    Xi, _ = kernels.Accumulator(ideal, mapped=False, compile_c=False).run(
        np.array([0.0, 0.0]), (p, s), n=steps)
    Xir, _ = ideal.mapaccum("whole", steps)([0.0, 0.0], p, s)
    assert np.array_equal(Xi.T, np.array(Xir))


@pytest.mark.filterwarnings("ignore::hybrid_opt.runtime.codegen.NoCompilerWarning")
def test_kernels_are_reused_across_parameter_values_and_durations(vm_env):
    kw = dict(controller="hybrid", n=0.5, delta=0.05, preset="3.26", delay=0.002)
    kernels.clear()
    a = simulate("rigid-1dof", k_e=100.0, duration=0.2, m_hat=0.8, metrics=False, **kw)
    built = kernels._accumulator.cache_info().misses
    b = simulate("rigid-1dof", k_e=150.0, duration=0.7, m_hat=0.7, metrics=False, **kw)
    c = simulate("rigid-1dof", k_e=100.0, duration=0.2, m_hat=0.8, metrics=False,
                 overrides={"K_p": 2e4}, **kw)
    assert kernels._accumulator.cache_info().misses == built  # parameters are inputs
    assert len(b.t) == 701 and not np.allclose(a.states["x"], b.states["x"][:201])
    assert not np.allclose(a.states["x"], c.states["x"])
    simulate("rigid-1dof", k_e=100.0, duration=0.2, m_hat=0.8, metrics=False,
             **(kw | {"delay": 0.003}))  # the delay sets the state size: a new kernel
    assert kernels._accumulator.cache_info().misses == built + 1


@pytest.mark.filterwarnings("ignore::hybrid_opt.runtime.codegen.NoCompilerWarning")
def test_ideal_run_only_for_the_metrics_and_memoised(vm_env):
    kw = dict(controller="hybrid", k_e=100.0, duration=0.3, preset="3.26", m_hat=0.8)
    run_mod.clear_memos()
    bare = simulate("rigid-1dof", metrics=False, **kw)
    assert bare.metrics == {} and run_mod._ideal.cache_info().currsize == 0
    full = simulate("rigid-1dof", **kw)
    assert run_mod._ideal.cache_info().misses == 1
    again = simulate("rigid-1dof", **kw)
    assert run_mod._ideal.cache_info().hits == 1 and again.metrics == full.metrics
    assert np.array_equal(bare.states["x"], full.states["x"])
    assert set(full.metrics) >= {"steady_state_error", "rms_vs_ideal"}


@pytest.mark.filterwarnings("ignore::hybrid_opt.runtime.codegen.NoCompilerWarning")
def test_ideal_result_does_not_alias_the_memo(vm_env):
    kw = dict(controller="ideal", k_e=100.0, duration=0.2, preset="2.34")
    first = simulate("rigid-1dof", **kw)
    keep = first.states["x"].copy()
    first.states["x"][:] = 0.0
    first.states["xdot"][:] = 0.0
    assert np.array_equal(simulate("rigid-1dof", **kw).states["x"], keep)


def test_vm_fallback_warns_once_per_kernel(vm_env):
    kw = dict(controller="hybrid", k_e=100.0, duration=0.1, preset="3.26", m_hat=0.8)
    kernels.clear()
    with pytest.warns(NoCompilerWarning, match="HYBRID_OPT_NO_COMPILE"):
        simulate("rigid-1dof", **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoCompilerWarning)
        simulate("rigid-1dof", **kw)
        simulate("rigid-1dof", **(kw | {"k_e": 300.0}))
