"""Sweeps report an infeasible point as a row (feasible false, reason, best rho) and go on;
a run that does not fit in memory is refused in one line (issue 14 item 6)."""

import json

import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import GammaSolveError, optimal_gamma
from hybrid_opt.simulate import simulate
from hybrid_opt.simulate.options import SimulationInputError
from hybrid_opt.simulate.schedule import MAX_OUTPUT_BYTES, output_bytes

GAMMA = dict(delta=0.05, k_e=(100.0, 1000.0), preset="5.58", executor="serial")


@pytest.fixture(scope="module")
def sweep():
    return optimal_gamma("flexible-1dof-pd", n=(0.5, 0.8), **GAMMA)


def test_gamma_infeasible_point_is_a_row(sweep):
    assert list(sweep.feasible) == [True, False]
    assert sweep.reason[0] is None and "n=0.8: no gamma" in sweep.reason[1]
    # the best rho reached at n = 0.8 is above 1 (the reason of the infeasibility)
    assert sweep.spectral_radius[1] > 1.0 > sweep.spectral_radius[0]
    alone = optimal_gamma("flexible-1dof-pd", n=(0.5,), **GAMMA)
    assert alone.gamma[0] == pytest.approx(sweep.gamma[0], abs=1e-9)  # unaffected


def test_gamma_sweep_with_no_feasible_point_raises():
    with pytest.raises(GammaSolveError, match="n=0.8"):
        optimal_gamma("flexible-1dof-pd", n=(0.8,), **GAMMA)


def test_gain_grid_with_an_infeasible_point(tmp_path, capsys):
    out = tmp_path / "g.json"
    argv = ["design", "flexible-1dof-pd", "--preset", "5.58", "--method", "bounded",
            "--u-max", "1", "--n", "0,0.5", "--ke", "100"]
    assert main([*argv, "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert rows[0]["feasible"] is False and "n = 0" in rows[0]["reason"]
    assert "feasible" not in rows[1] and np.isfinite(rows[1]["spectral_radius_closed"])
    argv[argv.index("0,0.5")] = "0"
    assert main(argv) == 2  # the only point fails: the one-line error
    assert "use n > 0" in capsys.readouterr().err


def test_output_size_estimate_and_refusal(capsys):
    assert output_bytes(10**6, 2) == 8 * 36 * (10**6 + 1)
    with pytest.raises(SimulationInputError, match="limit"):
        simulate("rigid-1dof-pd", duration=1e9, dt=0.001)
    assert main(["simulate", "rigid-1dof-pd", "--duration", "1e9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "288 TB" in err and "--duration" in err
    # just under the limit is accepted by the check (not run here)
    assert output_bytes(MAX_OUTPUT_BYTES // (8 * 36) - 2, 2) <= MAX_OUTPUT_BYTES


def test_gamma_export_skips_the_infeasible_point(sweep, tmp_path):
    from hybrid_opt.design.reset_export import export_points_c, gamma_gains

    gains = gamma_gains(sweep, preset="5.58")
    assert [(g.n, g.k_e) for g in gains] == [(0.5, 100.0), (0.5, 1000.0)]
    assert all(g.gamma == pytest.approx(sweep.gamma[0]) for g in gains)
    export_points_c(gains, tmp_path / "c", method="gamma")
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["n=0.5_ke=100",
                                                                  "n=0.5_ke=1000"]
