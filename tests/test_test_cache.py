"""The test session's cache (tests/conftest.py): seeding copies the user's
content-addressed entries without writing the user's cache, and the scheduling groups."""

from __future__ import annotations

import os
import stat

import conftest


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_seed_copies_missing_entries_and_never_writes_the_source(tmp_path):
    src, dest = tmp_path / "user", tmp_path / "test"
    (src / "codegen").mkdir(parents=True)
    (src / "codegen" / "f-abc.so").write_bytes(b"lib")
    (src / "codegen" / "f-abc.json").write_text("{}")
    (src / "codegen" / ".f-abc.so.x.tmp").write_bytes(b"half")  # a writer's temporary
    (src / "ledger").mkdir()
    (src / "ledger" / "d1.json").write_text("[]")
    (src / "other").mkdir()  # not a seeded folder
    (src / "other" / "x").write_text("x")
    (dest / "ledger").mkdir(parents=True)
    (dest / "ledger" / "d1.json").write_text("[1]")  # present: kept as it is
    before = _tree(src)
    mtimes = {p: p.stat().st_mtime_ns for p in src.rglob("*")}
    assert conftest.seed_cache(src, dest) == 2
    assert _tree(src) == before and {p: p.stat().st_mtime_ns for p in src.rglob("*")} == mtimes
    assert _tree(dest) == {"codegen/f-abc.so": b"lib", "codegen/f-abc.json": b"{}",
                           "ledger/d1.json": b"[1]"}
    assert stat.S_IMODE((dest / "codegen").stat().st_mode) == 0o700
    assert conftest.seed_cache(src, dest) == 0  # nothing missing any more
    assert conftest.seed_cache(dest, dest) == 0  # the same folder: nothing to do


def test_session_cache_is_not_the_users(_test_cache):
    from hybrid_opt.runtime.cache import cache_root

    if _test_cache is not None:  # HYBRID_OPT_TEST_CACHE=user opts out
        assert cache_root() == _test_cache == type(_test_cache)(os.environ["HYBRID_OPT_CACHE"])


def test_every_test_has_one_group(request):
    items = request.session.items
    groups = [[m.args[0] for m in i.iter_markers("xdist_group")] for i in items]
    assert all(len(g) == 1 for g in groups)
    files = {i.nodeid.split("::")[0] for i in items}
    by_group = {}
    for item, (g,) in zip(items, groups, strict=True):
        by_group.setdefault(g, set()).add(item.nodeid.split("::")[0])
    # a group spans files only where conftest.SHARED joins them
    assert all(len(f) == 1 or {n.rsplit("/", 1)[-1] for n in f} <= set(conftest.SHARED)
               for f in by_group.values())
    split = [g for g in by_group if "::" in g]
    assert all(g.split("::")[0].rsplit("/", 1)[-1] in conftest.SPLIT for g in split)
    assert len(by_group) >= len(files)
