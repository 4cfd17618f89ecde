"""Tests of :mod:`hybrid_opt.runtime.codegen` (C compilation and cache) and
:mod:`hybrid_opt.runtime.cache`."""

from __future__ import annotations

import gc
import json
import os
import stat
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hybrid_opt.numerics.expm import expm_function
from hybrid_opt.runtime import cache, codegen
from hybrid_opt.runtime.codegen import NoCompilerWarning, build_count, compiled, find_compiler

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


@pytest.fixture
def cache_env(tmp_path, monkeypatch):
    """Private cache folder and a clean compile environment; cwd is an empty folder."""
    root = tmp_path / "cache"
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(root))
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    return root


def _small(name: str = "small") -> ca.Function:
    x = ca.SX.sym("x", 3)
    y = ca.SX.sym("y", 2, 2)
    return ca.Function(name, [x, y], [ca.sin(x) * ca.sum1(ca.vec(y)), y @ y + x[0]])


def _entry(root: Path, name: str) -> tuple[Path, Path]:
    (lib,) = (root / "codegen").glob(f"{name}-*.so")
    return lib, lib.with_suffix(".json")


def _replace(path: Path, data: bytes) -> None:
    """Corrupt a file by replacing it (a loaded library must not be modified in place)."""
    tmp = path.with_name(path.name + ".corrupt")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _same(f: ca.Function, g: ca.Function, args) -> None:
    for a, b in zip(f.call(args), g.call(args), strict=True):
        a, b = np.array(a), np.array(b)
        assert np.all(np.abs(a - b) <= 1e-14 * max(1.0, np.abs(a).max()))


# --- compilation -------------------------------------------------------------------------


@needs_cc
@pytest.mark.slow
def test_compiled_expm_equals_vm(cache_env):
    f = expm_function(4)
    g = compiled(f)
    assert g is not f and g.is_a("External") and g.name() == "expm4"
    rng = np.random.default_rng(0)
    for scale in (0.0, 1e-3, 1.0, 10.0, 100.0):
        _same(f, g, [rng.standard_normal((4, 4)) * scale])
    A = np.array([[0, 1, 0, 0], [-(1e6 + 1e4), -1400, 1e6, 0], [0, 0, 0, 1], [-1e4, 0, -100, -14]])
    for t in (0.0, 1e-3, 0.1):
        _same(f, g, [A * t])
    assert list((cache_env / "codegen").glob("expm4-*.json"))


@needs_cc
def test_cache_reuse_does_not_recompile(cache_env):
    f = _small()
    g1 = compiled(f)
    n = build_count()
    lib, side = _entry(cache_env, "small")
    stamp = (lib.stat().st_mtime_ns, side.stat().st_mtime_ns)
    g2 = compiled(_small())  # a new but identical function hits the cache
    assert build_count() == n
    assert (lib.stat().st_mtime_ns, side.stat().st_mtime_ns) == stamp
    args = [np.array([0.1, 0.2, 0.3]), np.array([[1.0, 2.0], [3.0, 4.0]])]
    _same(f, g1, args)
    _same(f, g2, args)
    meta = json.loads(side.read_text())
    assert meta["lib_sha256"] and meta["key"].startswith(lib.stem.split("-")[1])
    assert stat.S_IMODE((cache_env / "codegen").stat().st_mode) == 0o700


@needs_cc
def test_different_function_gets_its_own_entry(cache_env):
    compiled(_small())
    x = ca.SX.sym("x", 3)
    y = ca.SX.sym("y", 2, 2)
    other = ca.Function("small", [x, y], [ca.cos(x), y])  # same name, other body
    n = build_count()
    g = compiled(other)
    assert build_count() == n + 1
    assert len(list((cache_env / "codegen").glob("small-*.so"))) == 2
    _same(other, g, [np.array([0.1, 0.2, 0.3]), np.eye(2)])


@needs_cc
@pytest.mark.parametrize("what", ["lib", "sidecar", "sidecar_key", "sidecar_missing"])
def test_corrupt_entry_is_rebuilt(cache_env, what):
    f = _small()
    g = compiled(f)
    del g
    gc.collect()  # unload the library
    lib, side = _entry(cache_env, "small")
    if what == "lib":
        _replace(lib, b"\x7fELF garbage")
    elif what == "sidecar":
        _replace(side, b"{not json")
    elif what == "sidecar_key":
        meta = json.loads(side.read_text())
        meta["key"] = "0" * 64
        _replace(side, json.dumps(meta).encode())
    else:
        side.unlink()
    n = build_count()
    g = compiled(f)
    assert build_count() == n + 1
    assert g.is_a("External")
    _same(f, g, [np.array([0.5, -0.2, 0.3]), np.array([[1.0, 0.0], [3.0, -4.0]])])
    assert codegen._entry_is_valid(lib, side, json.loads(side.read_text())["key"])
    n = build_count()
    compiled(f)
    assert build_count() == n  # and the rebuilt entry is reused


@needs_cc
def test_no_cache_leaves_no_files(cache_env):
    f = _small()
    g = compiled(f, cache=False)
    assert g.is_a("External")
    _same(f, g, [np.array([0.1, 0.2, 0.3]), np.eye(2)])
    assert not cache_env.exists()


@needs_cc
def test_cwd_untouched(cache_env):
    compiled(_small("cwd_probe"))
    assert list(Path.cwd().iterdir()) == []


def test_no_compile_env_warns_and_works(cache_env, monkeypatch):
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")
    f = expm_function(2)
    n = build_count()
    with pytest.warns(NoCompilerWarning) as rec:
        g = compiled(f)
    assert len(rec) == 1
    assert g is f and build_count() == n
    A = np.array([[0.0, 1.0], [-100.0, -28.0]]) * 0.01
    assert np.allclose(np.array(g(A)), np.array(f(A)), rtol=0, atol=0)
    assert not cache_env.exists()


def test_missing_compiler_warns(cache_env, monkeypatch):
    monkeypatch.setenv("CC", "hybrid-opt-no-such-compiler")
    assert find_compiler() is None
    f = _small()
    with pytest.warns(NoCompilerWarning, match="no C compiler"):
        assert compiled(f) is f


def test_failing_compiler_warns(cache_env, monkeypatch, tmp_path):
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\necho 'fake compiler error' >&2\nexit 1\n")
    fake.chmod(0o700)
    monkeypatch.setenv("CC", str(fake))
    f = _small()
    with pytest.warns(NoCompilerWarning, match="fake compiler error"):
        g = compiled(f)
    assert g is f
    assert list((cache_env / "codegen").glob("*.so")) == []


def test_warning_class():
    assert issubclass(NoCompilerWarning, RuntimeWarning)


# --- cache helpers -----------------------------------------------------------------------


def test_cache_dir_locations(tmp_path, monkeypatch):
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "explicit"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("HYBRID_OPT_CACHE")
    assert cache.cache_dir("a/b") == tmp_path / "xdg" / "hybrid-opt" / "a" / "b"
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "hybrid-opt"
    for d in (tmp_path / "xdg" / "hybrid-opt", tmp_path / "xdg" / "hybrid-opt" / "a" / "b"):
        assert d.is_dir() and stat.S_IMODE(d.stat().st_mode) == 0o700
    assert stat.S_IMODE((tmp_path / "home" / ".cache" / "hybrid-opt").stat().st_mode) == 0o700


def test_cache_dir_tightens_permissions_and_rejects_escapes(tmp_path, monkeypatch):
    root = tmp_path / "c"
    root.mkdir(mode=0o777)
    root.chmod(0o777)
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(root))
    assert stat.S_IMODE(cache.cache_dir().stat().st_mode) == 0o700
    for bad in ("../x", "/etc", "a/../../b"):
        with pytest.raises(ValueError):
            cache.cache_dir(bad)
    (root / "file").write_text("x")
    with pytest.raises(NotADirectoryError):
        cache.cache_dir("file")


def test_atomic_writes(tmp_path):
    p = tmp_path / "f.bin"
    assert cache.atomic_write_bytes(p, b"one") == p
    cache.atomic_write_bytes(p, b"two")
    assert p.read_bytes() == b"two"
    cache.atomic_write_text(tmp_path / "t.txt", "héllo\n")
    assert (tmp_path / "t.txt").read_text(encoding="utf-8") == "héllo\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f.bin", "t.txt"]  # no temp left
    ino = p.stat().st_ino
    cache.atomic_write_bytes(p, b"three")
    assert p.stat().st_ino != ino  # replaced, not rewritten in place
    with pytest.raises(FileNotFoundError):
        cache.atomic_write_bytes(tmp_path / "missing" / "f", b"")


def test_key():
    k = cache.key("a", b"b")
    assert k == cache.key("a", b"b") and len(k) == 64 and int(k, 16) >= 0
    assert cache.key("ab", "c") != cache.key("a", "bc")
    assert cache.key("x") != cache.key(b"x")
    assert cache.key() != cache.key("")
    with pytest.raises(TypeError):
        cache.key(1)  # type: ignore[arg-type]


@needs_cc
def test_cached_mode_loads_what_the_cache_holds_and_never_compiles(cache_env, monkeypatch):
    """``HYBRID_OPT_NO_COMPILE=cached`` (the test suite's default): an empty cache gives the
    VM with a warning and no build; once the library is built (default mode) it is loaded
    from the cache, again without a build, and gives the same numbers."""
    fun = _small("cached_mode")
    args = [np.arange(3.0), np.eye(2)]
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "cached")
    assert codegen.compile_mode() == "cached"
    before = build_count()
    with pytest.warns(NoCompilerWarning, match="cached and 'cached_mode' is not in the cache"):
        vm = compiled(fun)
    assert vm is fun and build_count() == before
    assert not list((cache_env / "codegen").glob("cached_mode-*.so"))
    monkeypatch.delenv("HYBRID_OPT_NO_COMPILE")
    compiled(fun)
    assert build_count() == before + 1
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "cached")
    loaded = compiled(fun)
    assert build_count() == before + 1 and loaded is not fun
    _same(fun, loaded, args)
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")
    assert codegen.compile_mode() == "never"
