"""run_map (serial / pool / Dask) and the Monte Carlo robustness sweep built on it."""

import json
import operator
import time

import numpy as np
import pytest

from hybrid_opt import montecarlo_robustness
from hybrid_opt.cli import main
from hybrid_opt.design import DesignError
from hybrid_opt.runtime.executor import ExecutorError, run_map

MC = dict(delta=0.05, n=[0.3, 0.7], k_e=[100.0, 1e4], samples=8, preset="2.33")


def _same(a, b):
    assert np.array_equal(a.rho, b.rho) and np.array_equal(a.errors, b.errors)
    assert a.to_dict() == b.to_dict()


@pytest.mark.slow
def test_run_map_order_and_task_forms():
    tasks = [(i, 10 - i) for i in range(10)]
    assert run_map(operator.sub, tasks, executor="serial") == [2 * i - 10 for i in range(10)]
    assert run_map(operator.sub, tasks, executor="pool", workers=2) == [2 * i - 10
                                                                        for i in range(10)]
    assert run_map(dict, [{"a": 1}, {"b": 2}], executor="serial") == [{"a": 1}, {"b": 2}]
    with pytest.raises(ExecutorError, match="executor must be one of"):
        run_map(abs, [1], executor="threads")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """One local Dask cluster (one worker process) for this file's Dask tests: each start
    costs a scheduler and worker processes importing the package.  The workers inherit
    os.environ when they start: the CasADi VM and a private cache, as vm_env."""
    distributed = pytest.importorskip("distributed")
    mp = pytest.MonkeyPatch()
    mp.setenv("HYBRID_OPT_CACHE", str(tmp_path_factory.mktemp("dask") / "cache"))
    mp.setenv("HYBRID_OPT_NO_COMPILE", "1")
    try:
        with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                      dashboard_address=None) as c:
            mp.undo()
            yield c
    finally:
        mp.undo()


@pytest.mark.slow
def test_serial_pool_dask_identical(vm_env, cluster):
    serial = montecarlo_robustness("rigid-1dof", executor="serial", seed=7, **MC)
    assert serial.rho.shape == (8, 2, 2) and serial.spread == {"K_p": 0.1, "m_hat": 0.2}
    assert serial.stable_fraction.shape == (2, 2)
    assert np.all((serial.stable_fraction >= 0) & (serial.stable_fraction <= 1))
    assert np.all(serial.rho_max >= serial.rho_mean)
    pool = montecarlo_robustness("rigid-1dof", executor="pool", workers=2, seed=7, **MC)
    _same(serial, pool)
    dask = montecarlo_robustness("rigid-1dof", executor="dask",
                                 scheduler=cluster.scheduler_address, seed=7, **MC)
    _same(serial, dask)


def test_reproducible_from_seed(vm_env):
    a = montecarlo_robustness("rigid-1dof", executor="serial", seed=1, **MC)
    b = montecarlo_robustness("rigid-1dof", executor="serial", seed=1, **MC)
    c = montecarlo_robustness("rigid-1dof", executor="serial", seed=2, **MC)
    _same(a, b)
    assert not np.array_equal(a.rho, c.rho) and not np.array_equal(a.errors, c.errors)
    # a sample's draw depends only on (seed, index): a prefix of a longer run
    d = montecarlo_robustness("rigid-1dof", executor="serial", seed=1,
                              **{**MC, "samples": 11})
    assert np.array_equal(d.rho[:8], a.rho) and np.array_equal(d.errors[:8], a.errors)
    assert np.all(np.abs(a.errors[:, 0]) <= 0.1) and np.all(np.abs(a.errors[:, 1]) <= 0.2)


def test_spread_is_validated(vm_env):
    with pytest.raises(DesignError, match="not a parameter"):
        montecarlo_robustness("rigid-1dof", executor="serial", spread={"K_q": 0.1}, **MC)
    with pytest.raises(DesignError, match=r"\[0, 1\)"):
        montecarlo_robustness("rigid-1dof", executor="serial", spread={"K_p": 1.5}, **MC)
    zero = montecarlo_robustness("rigid-1dof", executor="serial", spread={"K_p": 0.0}, **MC)
    assert np.all(zero.rho == zero.rho[0])  # no error: every sample is the nominal map


@pytest.mark.slow
def test_bad_scheduler_is_one_line_error_quickly(capsys):
    pytest.importorskip("distributed")
    t = time.perf_counter()
    with pytest.raises(ExecutorError, match="cannot reach the Dask scheduler") as exc:
        run_map(abs, [1], executor="dask", scheduler="tcp://127.0.0.1:9", timeout=1.0)
    assert "\n" not in str(exc.value)
    code = main(["design", "rigid-1dof", "--method", "montecarlo", "--samples", "2",
                 "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Dask scheduler" in err
    assert time.perf_counter() - t < 20


def test_cli_json(vm_env, capsys):
    code = main(["design", "rigid-1dof", "--preset", "2.33", "--method", "montecarlo",
                 "--n", "0.3,0.7", "--ke", "100,1e4", "--samples", "8", "--seed", "7",
                 "--workers", "1", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    doc = json.loads(out)
    ref = montecarlo_robustness("rigid-1dof", executor="serial", seed=7, **MC)
    assert doc == json.loads(json.dumps(ref.to_dict()))
    assert {"model", "params", "delta", "n", "k_e", "stable_fraction", "rho_mean", "rho_max",
            "samples", "seed"} <= set(doc)
    assert main(["design", "rigid-1dof", "--method", "moore-penrose", "--samples", "3"]) == 2


@pytest.mark.slow
def test_gamma_grid_and_robust_sweep_identical_serial_pool_dask(vm_env, cluster):
    """The per-n NLPs of optimal_gamma and a robust sweep give the same numbers anywhere."""
    from hybrid_opt.design import optimal_gamma, robust_range
    from hybrid_opt.design.robust import to_json

    kw = dict(delta=0.025, n=[0.3, 0.6], k_e=(0.0, 100.0), degree=1)
    rk = dict(n=[0.4, 0.6], points=8, ke_cap=1e5, preset="2.33", delta=0.05)
    serial = optimal_gamma(executor="serial", **kw)
    pool = optimal_gamma(executor="pool", workers=2, **kw)
    rr_serial = to_json(robust_range("rigid-1dof", executor="serial", **rk))
    dask = optimal_gamma(executor="dask", scheduler=cluster.scheduler_address, **kw)
    rr_dask = to_json(robust_range("rigid-1dof", executor="dask",
                                   scheduler=cluster.scheduler_address, **rk))
    for other in (pool, dask):
        for name in ("gamma", "objective", "spectral_radius", "fit_coefficients"):
            assert np.array_equal(getattr(serial, name), getattr(other, name)), name
    assert rr_serial == rr_dask and len(rr_serial["starts"]) == 2
