"""Shared test fixtures."""

import pytest


@pytest.fixture
def vm_env(monkeypatch, tmp_path):
    """A private cache folder and the CasADi VM instead of compiled C (fast, no gcc runs)."""
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")


