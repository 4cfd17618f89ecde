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

Seeding (``stable`` only, ``HYBRID_OPT_TEST_SEED=0`` turns it off): at session start the
content-addressed artefacts of the user's cache (``codegen/`` and ``kernels/`` compiled
libraries with their sidecars, ``bridge/`` serialised CasADi functions) are *copied* into
the test cache where it lacks them; the user's cache is only read.  That is sound because
each entry's name is a digest of everything that determines it (the serialised CasADi
function or the kernel source, compiler, flags and CasADi version; the derived matrices,
parameter names, bridge source and CasADi version; for ``ledger/`` every source file of
``symbolic`` and the SymPy version) and the loaders check it (the sidecar's key and the
library's SHA-256, the function's signature; a ledger that does not parse is rebuilt): a
test asks for an entry by the digest of what it needs now, so a stale or foreign entry is
never found.  CI runs ``hybrid-opt reproduce --fast`` first, so a fresh clone's suite
starts with the compiled simulators, CasADi functions and ledger that command built.

Scheduling (``-n 2``, ``--dist loadgroup``): every test is put in the ``xdist_group`` of
its file (what ``--dist loadfile`` did: module fixtures are computed once), except the
files in :data:`SPLIT`, whose tests are groups of their own (independent and each heavy),
and the files of :data:`SHARED`, joined in one group (they share a derivation); the groups
are sent to the workers heaviest first (:data:`COST`, measured CPU seconds), so that no
heavy file starts last and runs on one worker while the other idles.

Matplotlib draws with the Agg backend in the test process (the package never chooses a
backend itself).
"""

import os
import tempfile
from pathlib import Path

#: single-threaded BLAS for the whole session, set before numpy loads and inherited by the
#: xdist workers and every subprocess (CLI, notebook kernels, pool workers): the matrices
#: here are small, and two workers' BLAS threads on 2 cores only spin against each other
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in ONE_THREAD.items():
    os.environ.setdefault(_name, _value)
#: CasADi functions compiled only where the cache already holds them (``hybrid-opt
#: reproduce``, run first by CI, builds the heavy simulators; seeded below), the VM for the
#: rest: a one-off function costs a second of gcc and runs in milliseconds on the VM.
#: Tests of compilation itself unset it; ``HYBRID_OPT_NO_COMPILE=0 pytest`` compiles all.
os.environ.setdefault("HYBRID_OPT_NO_COMPILE", "cached")

import matplotlib  # noqa: E402
import pytest  # noqa: E402

from hybrid_opt.runtime.cache import cache_root  # noqa: E402

matplotlib.use("Agg")

CACHE_MODES = ("stable", "session", "user")
#: cache folders copied from the user's cache (content-addressed; module doc)
SEEDED = ("codegen", "kernels", "bridge", "ledger")


def seed_cache(source: Path, dest: Path) -> int:
    """Copy the entries of ``source/<SEEDED>`` that ``dest`` lacks; return how many.

    ``source`` is only read.  Each file is written to a temporary name in its folder and
    renamed (two workers seeding at once both write the same bytes); a library is copied
    before its sidecar, so a reader never sees a sidecar whose library is missing.  Files
    whose names start with a dot (the cache's own temporary files) are skipped.
    """
    if source.resolve() == dest.resolve():
        return 0
    copied = 0
    for sub in SEEDED:
        src = source / sub
        if not src.is_dir():
            continue
        out = dest / sub
        out.mkdir(parents=True, exist_ok=True, mode=0o700)
        files = [f for f in src.iterdir() if f.is_file() and not f.name.startswith(".")]
        for f in sorted(files, key=lambda f: (f.suffix == ".json", f.name)):
            target = out / f.name
            if target.exists():
                continue
            try:
                data = f.read_bytes()
            except OSError:
                continue
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{f.name}.", suffix=".seed")
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, target)
            copied += 1
    return copied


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
    if mode == "stable" and os.environ.get("HYBRID_OPT_TEST_SEED", "1") != "0":
        seed_cache(cache_root(), path)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HYBRID_OPT_CACHE", str(path))
        yield path


@pytest.fixture
def vm_env(monkeypatch, tmp_path):
    """A private cache folder and the CasADi VM instead of compiled C (fast, no gcc runs)."""
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")


# ------------------------------------------------------------------ scheduling (module doc)
#: files whose tests are independent and each heavy: one xdist group per test
SPLIT = frozenset({"test_notebooks.py", "test_golden.py"})
#: files that share an expensive in-process derivation (the symbolic rigid-ndof-nonlinear
#: model at dof 3, about 15 s): one group, so one worker derives it once
SHARED = {"test_raw_laws.py": "symbolic-ndof", "test_resets.py": "symbolic-ndof"}
#: CPU seconds per file, or per ``file::test[id]`` in the :data:`SPLIT` files, measured
#: from ``--durations=0`` of a CI-like run (fresh caches after ``reproduce --fast``,
#: 2026-12-22); what is not listed (under 2 s) counts as 1
COST: dict[str, float] = {
    "test_docs.py": 39,
    "test_validate.py": 60,  # MuJoCo runs; measured with the machine shared (issue 19)
    "test_notebooks.py::test_notebook_executes[ch8_mujoco.py]": 15,
    "test_robust.py": 33,
    "test_golden.py::test_golden[reproduce_fast]": 33,
    "test_raw_laws.py": 28,
    "test_resets.py": 24,
    "test_executor.py": 23,
    "test_notebooks.py::test_notebook_executes[ch5_flexible.py]": 19,
    "test_readme.py": 16,
    "test_panda_notebook.py": 15,
    "test_simulation_figures.py": 13,
    "test_notebooks.py::test_notebook_executes[ch4_ndof.py]": 11,
    "test_design_figures.py": 10,
    "test_reproduce.py": 9,
    "test_stability_figures.py": 8,
    "test_notebooks.py::test_notebook_executes[ch2_rigid_1dof.py]": 7,
    "test_kpa.py": 7,
    "test_errata.py": 7,
    "test_lwr_figures.py": 6,
    "test_gamma.py": 6,
    "test_expm.py": 6,
    "test_notebooks.py::test_notebook_executes[ch6_lwr.py]": 5,
    "test_flexible_ndof.py": 5,
    "test_codegen.py": 5,
    "test_cli.py": 5,
    "test_sweep_feasible.py": 4,
    "test_simulate_ndof.py": 4,
    "test_simulate_cache.py": 4,
    "test_notebooks.py::test_notebook_executes[ch7_adaptive.py]": 4,
    "test_bridge.py": 4,
    "test_simulate_flexible_ndof.py": 3,
    "test_notebooks.py::test_notebook_executes[ch3_preliminary.py]": 3,
    "test_matrix_route_symbolic.py": 3,
    "test_matrix_flexible.py": 3,
    "test_architecture.py": 3,
    "test_stability.py": 2,
    "test_schedule.py": 2,
    "test_scenario.py": 2,
    "test_robots.py": 2,
    "test_lifted.py": 2,
    "test_golden.py::test_golden[design_lyapunov_map_text]": 2,
    "test_flexible_ndof_n1.py": 2,
    "test_digital_design.py": 2,
    "test_cli_stability.py": 2
}


def _file(item: pytest.Item) -> str:
    return item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark each test with its ``xdist_group``; order the groups heaviest first (a stable
    sort: the tests of a group keep their order, and so do groups of equal cost)."""
    groups: dict[str, list[pytest.Item]] = {}
    cost: dict[str, float] = {}
    seen: set[str] = set()
    for item in items:
        file = _file(item)
        if file in SPLIT:
            group = item.nodeid
            cost[group] = COST.get(f"{file}::{item.name}", 1.0)
        else:
            group = SHARED.get(file, file)
            if file not in seen:  # a group's cost: the sum over its files
                seen.add(file)
                cost[group] = cost.get(group, 0.0) + COST.get(file, 1.0)
        groups.setdefault(group, []).append(item)
        item.add_marker(pytest.mark.xdist_group(group))
    items[:] = [item for group in sorted(groups, key=lambda g: -cost[g])
                for item in groups[group]]
