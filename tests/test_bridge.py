"""SymPy -> CasADi bridge and the one-period map against a scipy.linalg.expm reference."""


import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sl
import sympy as sp

from hybrid_opt.continuous.period_map import period_function
from hybrid_opt.models import bridge
from hybrid_opt.models.bridge import BridgeError, model_function, sympy_to_casadi
from symbolic.numeric import numeric_model

pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def test_walk_translates_supported_nodes_exactly():
    x, y = sp.symbols("x y", positive=True)
    e = sp.sin(x) * sp.cos(y) + sp.sqrt(x) / y**3 + sp.Rational(1, 3) * x**-2 + sp.Float(0.25)
    X, Y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [X, Y], [sympy_to_casadi(e, {x: X, y: Y})])
    ref = float(e.subs({x: 0.7, y: 1.3}).evalf(30))
    assert float(f(0.7, 1.3)) == pytest.approx(ref, rel=1e-15)


@pytest.mark.parametrize("bad", [sp.Piecewise((1, sp.Symbol("x") > 0), (0, True)),
                                 sp.tan(sp.Symbol("x")), sp.Symbol("z")])
def test_walk_fails_loudly(bad):
    x = sp.Symbol("x")
    with pytest.raises(BridgeError):
        sympy_to_casadi(bad, {x: ca.SX.sym("x")})


@pytest.mark.slow
def test_disk_cache_is_used_and_a_corrupt_entry_is_rebuilt(tmp_path):
    bridge.model_function.cache_clear()
    mf = model_function("rigid-1dof")
    files = list((tmp_path / "cache" / "bridge").glob("rigid-1dof-*.casadi"))
    assert len(files) == 1
    files[0].write_text("garbage, not a casadi function")
    bridge.model_function.cache_clear()
    mf2 = model_function("rigid-1dof")
    p = np.arange(1.0, 9.0)
    for k in mf.matrix_names:
        np.testing.assert_array_equal(mf.matrices(p)[k], mf2.matrices(p)[k])
    assert files[0].read_text() != "garbage, not a casadi function"
    bridge.model_function.cache_clear()


def _reference(mats, delta, n):
    Ea = sl.expm(mats["A_a"] * n * delta)
    return mats["S_ia"] @ Ea @ mats["S_ai"] @ sl.expm(mats["A_i"] * (1 - n) * delta)


CASES = [("rigid-1dof", "2.33"), ("rigid-1dof", "2.34"), ("rigid-1dof", "3.26"),
         ("rigid-1dof-pd", "2.33"), ("rigid-1dof-measured", "3.26"),
         ("flexible-1dof", "5.58"), ("flexible-1dof-pd", "5.58")]


@pytest.mark.parametrize("model,preset", CASES)
def test_A_dis_matches_scipy_expm(model, preset):
    rng = np.random.default_rng(7)
    mf = model_function(model)
    per = period_function(mf)
    worst = 0.0
    for _ in range(12):
        ke = 10 ** rng.uniform(0, 7)
        delta = 10 ** rng.uniform(-3, -1)
        n = rng.uniform(0, 1)
        values, _, mats = numeric_model(model, preset=preset, overrides={"k_e": ke})
        p = [float(values[name]) for name in mf.param_names]
        A_dis = np.array(per(p, delta, n)[0])
        ref = _reference(mats, delta, n)
        worst = max(worst, np.linalg.norm(A_dis - ref) / np.linalg.norm(ref))
    assert worst < 1e-12, worst
