"""The compiled spectral-radius kernel (hybrid_opt.numerics.rho_kernel) against numpy/scipy
eigvals."""

import hashlib
import json
import warnings

import numpy as np
import pytest
import scipy.linalg as sl

from hybrid_opt.numerics import rho_kernel
from hybrid_opt.numerics.rho_kernel import reset_kernel, spectral_radius, spectral_radius_kernel
from hybrid_opt.runtime.codegen import NoCompilerWarning, find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def ref(M):
    return np.abs(np.linalg.eigvals(M)).max(axis=-1)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One private cache for the module: the kernel is built once here."""
    mp = pytest.MonkeyPatch()
    mp.setenv("HYBRID_OPT_CACHE", str(tmp_path_factory.mktemp("rho-cache")))
    mp.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    reset_kernel()
    yield
    reset_kernel()
    mp.undo()


def orth(rng, n):
    return np.linalg.qr(rng.standard_normal((n, n)))[0]


@needs_cc
@pytest.mark.parametrize("n", [2, 3, 4, 5, 7, 10, 14, 17, 24])
def test_random_matches_numpy(cache, n):
    rng = np.random.default_rng(n)
    M = rng.standard_normal((200, n, n)) * rng.uniform(0.1, 10, (200, 1, 1))
    rho, flag = spectral_radius_kernel(M)
    ok = flag == 0
    assert ok.mean() > 0.95
    np.testing.assert_allclose(rho[ok], ref(M[ok]), rtol=1e-12)
    np.testing.assert_allclose(spectral_radius(M), ref(M), rtol=1e-12)
    # scipy as a second reference on a few
    for A, r in zip(M[:5], rho[:5], strict=True):
        assert abs(r - np.abs(sl.eigvals(A)).max()) <= 1e-12 * r


@needs_cc
@pytest.mark.parametrize("n", [2, 6, 12, 24])
def test_huge_dynamic_range(cache, n):
    """K_p = 1e6 next to 1, and diagonal similarities over 12 decades (balancing)."""
    rng = np.random.default_rng(100 + n)
    out, want = [], []
    for _ in range(20):
        h = n // 2 or 1
        K = np.diag(rng.uniform(1, 1e6, h))
        A = np.zeros((n, n))
        A[:h, n - h:] = np.eye(h)
        A[n - h:, :h] = -K
        A[n - h:, n - h:] = -np.diag(rng.uniform(1, 1e3, h))
        A += 1e-3 * rng.standard_normal((n, n))
        D = np.logspace(-6, 6, n)
        B = (A * D[:, None]) / D[None, :]
        out += [A, B]
        want += [ref(A), ref(A)]
    M = np.array(out)
    rho, flag = spectral_radius_kernel(M)
    ok = flag == 0
    assert ok.mean() > 0.9
    np.testing.assert_allclose(rho[ok], np.array(want)[ok], rtol=1e-11)
    np.testing.assert_allclose(spectral_radius(M), ref(M), rtol=1e-11)


@needs_cc
@pytest.mark.parametrize("n", [2, 5, 14])
def test_defective_and_nearly_repeated_are_recomputed(cache, n):
    rng = np.random.default_rng(7 + n)
    Q = orth(rng, n)
    J = np.diag(rng.uniform(-0.3, 0.3, n))
    J[0, 0] = J[1, 1] = 0.9
    J[0, 1] = 1.0  # a Jordan block at the dominant eigenvalue
    near = np.diag(np.r_[0.9, 0.9 * (1 + 1e-9), rng.uniform(-0.3, 0.3, n - 2)])
    M = np.array([Q @ J @ Q.T, Q @ near @ Q.T, J])
    rho, flag = spectral_radius_kernel(M)
    assert np.all(flag == 2)  # guard: clustered dominant eigenvalue
    got = spectral_radius(M)
    np.testing.assert_array_equal(got, ref(M))  # numpy's own value there


@needs_cc
def test_separated_complex_pair_and_early_stop_accepted(cache):
    """A dominant complex pair is not a cluster; one dominant eigenvalue stops QR early."""
    rng = np.random.default_rng(3)
    n = 12
    Q = orth(rng, n)
    T = np.diag(rng.uniform(-0.05, 0.05, n))
    T[:2, :2] = [[0.6, 0.5], [-0.5, 0.6]]
    T += np.triu(0.01 * rng.standard_normal((n, n)), 2)  # keeps the 2 x 2 block
    D = np.diag(np.r_[5.0, rng.uniform(-0.01, 0.01, n - 1)])
    M = np.array([Q @ T @ Q.T, Q @ D @ Q.T])
    rho, flag = spectral_radius_kernel(M)
    np.testing.assert_array_equal(flag, 0)
    np.testing.assert_allclose(rho, ref(M), rtol=1e-13)
    assert abs(rho[0] - np.hypot(0.6, 0.5)) < 1e-12


@needs_cc
def test_guard_can_fail(cache, monkeypatch):
    """Without the recomputation, the defective case would differ from numpy (>1e-9)."""
    J = np.array([[0.9, 1.0, 0], [0, 0.9, 1.0], [0, 0, 0.9]]) + 1e-14 * np.eye(3)[::-1]
    rho, flag = spectral_radius_kernel(J[None])
    assert flag[0] == 2
    monkeypatch.setattr(rho_kernel, "GAP", 0.0)
    rho0, flag0 = spectral_radius_kernel(J[None])
    assert flag0[0] == 0  # accepted without the gap test: the guard is what catches it


@needs_cc
def test_stack_shapes_and_size_one(cache):
    rng = np.random.default_rng(0)
    M = rng.standard_normal((3, 4, 6, 6))
    assert spectral_radius(M).shape == (3, 4)
    np.testing.assert_allclose(spectral_radius(M), ref(M), rtol=1e-12)
    np.testing.assert_array_equal(spectral_radius(np.array([[[-2.0]]])), [2.0])
    np.testing.assert_array_equal(spectral_radius(np.zeros((2, 3, 3))), [0.0, 0.0])


@needs_cc
def test_cache_entry_is_checked(cache):
    """The library is loaded only if its sidecar records its hash; else it is rebuilt."""
    from hybrid_opt.runtime.cache import atomic_write_bytes, cache_dir

    assert rho_kernel.kernel() is not None
    libs = sorted(cache_dir("kernels").glob("rho_kernel-*.so"))
    assert len(libs) == 1
    lib = libs[0]
    atomic_write_bytes(lib, lib.read_bytes() + b"tampered")  # new file: the loaded one stays
    reset_kernel()
    assert rho_kernel.kernel() is not None  # rebuilt, not loaded
    meta = json.loads(lib.with_suffix(".json").read_text())
    assert meta["lib_sha256"] == hashlib.sha256(lib.read_bytes()).hexdigest()
    assert not lib.read_bytes().endswith(b"tampered")


def test_no_compile_falls_back_with_one_warning(vm_env):
    reset_kernel()
    M = np.random.default_rng(1).standard_normal((5, 8, 8))
    with pytest.warns(NoCompilerWarning, match="HYBRID_OPT_NO_COMPILE"):
        got = spectral_radius(M)
    np.testing.assert_array_equal(got, ref(M))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectral_radius(M)  # one warning per process, not per call
    reset_kernel()


def test_no_compiler_falls_back(monkeypatch, tmp_path):
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path))
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    reset_kernel()
    M = np.random.default_rng(2).standard_normal((4, 5, 5))
    with pytest.warns(NoCompilerWarning, match="no C compiler"):
        np.testing.assert_array_equal(spectral_radius(M), ref(M))
    reset_kernel()


def test_failing_compiler_falls_back(monkeypatch, tmp_path):
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path))
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    monkeypatch.setenv("CC", "false")
    reset_kernel()
    M = np.random.default_rng(3).standard_normal((4, 5, 5))
    with pytest.warns(NoCompilerWarning, match="failed"):
        np.testing.assert_array_equal(spectral_radius(M), ref(M))
    reset_kernel()


@needs_cc
def test_period_map_rho_against_scipy(cache):
    """rho of A_dis at N = 7 through the grid path (kernel) against two scipy expm + eigvals."""
    from hybrid_opt.continuous.ndof_rho import rho_grid
    from hybrid_opt.models.ndof.resolve import ke_family

    rng = np.random.default_rng(12)
    N = 7

    def spd(scale):
        q = orth(rng, N)
        return (q * rng.uniform(scale / 3, 3 * scale, N)) @ q.T

    p = {"M": spd(1.0), "C": spd(0.5), "M_theta": spd(1.0), "D_theta": spd(20.0),
         "K_theta": spd(100.0), "K_p": spd(1e6)}
    p = {k: (v + v.T) / 2 for k, v in p.items()}
    fam = ke_family("rigid-ndof-linear", dof=N, overrides=p)
    ns, kes = np.linspace(0, 1, 5), np.geomspace(1, 1e6, 4)
    R = rho_grid(fam, 0.05, ns, kes)
    for i, n in enumerate(ns):
        for j, s in enumerate(kes):
            m = fam.at(s)
            A = m["S_ia"] @ sl.expm(m["A_a"] * n * 0.05) @ m["S_ai"] @ sl.expm(
                m["A_i"] * (1 - n) * 0.05)
            r = np.abs(sl.eigvals(A)).max()
            assert abs(R[i, j] - r) <= 1e-9 * r


def test_native_build_is_keyed_on_the_cpu_and_falls_back_to_portable(tmp_path, monkeypatch):
    """The kernel is built with NATIVE for this CPU (its sidecar records the flags); with a
    compiler that refuses the native flags (a wrapper script as CC) the portable build is
    used, with the same rho."""
    cc = find_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    assert len(rho_kernel.cpu_id()) == 16 and rho_kernel.cpu_id() == rho_kernel.cpu_id()
    M = np.random.default_rng(4).standard_normal((50, 9, 9))
    want = np.abs(np.linalg.eigvals(M)).max(axis=1)
    for folder, compiler, flags in (("c", cc, {*rho_kernel.NATIVE, *rho_kernel.CFLAGS}),
                                    ("d", None, set(rho_kernel.CFLAGS))):
        if compiler is None:  # a compiler without -march=native
            compiler = tmp_path / "old-cc"
            compiler.write_text(f'#!/bin/sh\ncase "$*" in *-march=native*) echo "error: '
                                f"unrecognized command-line option '-march=native'\" >&2; "
                                f'exit 1;; esac\nexec {cc} "$@"\n')
            compiler.chmod(0o755)
        monkeypatch.setenv("CC", str(compiler))
        monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / folder))
        reset_kernel()
        got = spectral_radius(M)
        (side,) = (tmp_path / folder / "kernels").glob("*.json")
        assert set(json.loads(side.read_text())["cflags"]) == flags
        np.testing.assert_allclose(got, want, rtol=1e-12)
    reset_kernel()
