"""The report study *The Panda as it runs* (hybrid_opt.report.arms_digital): its fast grid
against lifted_map point by point (rho and the critical delay), the issue's point, and the
skip without example-robot-data."""

from __future__ import annotations

import pytest
from robot_data import needs_panda

from hybrid_opt.report import arms_digital


@needs_panda
@pytest.mark.slow
def test_fast_study_against_lifted_map(tmp_path):
    pytest.importorskip("pinocchio")
    from hybrid_opt.digital.lifted import lifted_map

    st = arms_digital.arms_digital_study(tmp_path, True)
    assert st["id"] == "arms-digital" and (tmp_path / st["figure"]).is_file()
    pt = st["point"]
    assert pt["continuous"] < 1 < pt["digital"][0]  # the continuous map is optimistic here
    ns, kes, cap = arms_digital.GRID[True]
    p = arms_digital.panda_parameters()
    maps = arms_digital.panda_digital_maps(ns, kes, cap, p)
    for i, nv in enumerate(ns):
        for j, kv in enumerate(kes):
            rho = [lifted_map(arms_digital.MODEL, delta=arms_digital.DELTA, n=nv, k_e=kv,
                              sample_time=1e-3, delay=d * 1e-3, **p).spectral_radius
                   for d in range(cap + 1)]
            assert maps["digital"][0][i, j] == pytest.approx(rho[0], rel=1e-9)
            first_bad = next((d for d, r in enumerate(rho) if not r < 1), cap + 1)
            assert maps["critical"][i, j] == min(first_bad - 1, cap)
    assert pt["digital"][0] == pytest.approx(
        lifted_map(arms_digital.MODEL, delta=0.05, n=0.7, k_e=1e6, sample_time=1e-3,
                   **p).spectral_radius, rel=1e-9)
    assert len(st["rows"]) == ns.size and "optimistic" in st["text"]


def test_skipped_without_the_robot(monkeypatch, tmp_path):
    from hybrid_opt.models.robots import RobotInputError

    def missing():
        raise RobotInputError("example-robot-data is not installed")

    monkeypatch.setattr(arms_digital, "panda_parameters", missing)
    st = arms_digital.arms_digital_study(tmp_path, True)
    assert st["status"] == "skipped" and "example-robot-data" in st["reason"]
    assert not any(tmp_path.iterdir())
