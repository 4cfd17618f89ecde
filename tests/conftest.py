"""Shared test fixtures.

Caches: the tests never write the user's ``~/.cache/hybrid-opt``.  An autouse session
fixture points ``HYBRID_OPT_CACHE`` (inherited by the CLI and notebook subprocesses) at

* ``HYBRID_OPT_TEST_CACHE=stable`` (default): one folder per checkout,
  ``<rootdir>/.pytest_cache/hybrid-opt``, kept between sessions so that the derived models
  and compiled kernels are built once, not in every session;
* ``HYBRID_OPT_TEST_CACHE=session``: a fresh folder of this session (cold: every model is
  derived and compiled again);
* ``HYBRID_OPT_TEST_CACHE=user``: opt out, use whatever ``HYBRID_OPT_CACHE`` /
  ``XDG_CACHE_HOME`` / ``~/.cache`` say.

Matplotlib draws with the Agg backend in the test process (the package never chooses a
backend itself).
"""

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

CACHE_MODES = ("stable", "session", "user")


@pytest.fixture(scope="session", autouse=True)
def _test_cache(tmp_path_factory, pytestconfig):
    """``HYBRID_OPT_CACHE`` for the whole session (module doc)."""
    mode = os.environ.get("HYBRID_OPT_TEST_CACHE", "stable") or "stable"
    if mode not in CACHE_MODES:
        raise pytest.UsageError(f"HYBRID_OPT_TEST_CACHE must be one of {', '.join(CACHE_MODES)}"
                                f", got {mode!r}")
    if mode == "user":
        yield None
        return
    if mode == "session":
        path = tmp_path_factory.getbasetemp() / "hybrid-opt-cache"
    else:
        path = Path(pytestconfig.rootpath) / ".pytest_cache" / "hybrid-opt"
    path.mkdir(parents=True, exist_ok=True, mode=0o700)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HYBRID_OPT_CACHE", str(path))
        yield path


@pytest.fixture
def vm_env(monkeypatch, tmp_path):
    """A private cache folder and the CasADi VM instead of compiled C (fast, no gcc runs)."""
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")
