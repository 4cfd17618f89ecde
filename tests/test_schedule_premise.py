"""The premise of scheduling (issue 20 item 2): a fixed gain that is stable in free space and
unstable in contact, and the schedule staying stable there.

``rigid-1dof-pd`` at preset 2.33 (K_p = 1e6), 1 kHz, no delay: every hybrid gain is stable
in free space and goes unstable on stiff contact (n = 0.4 from about 6e4 N/m).  The schedule
is the one ``design_schedule(..., ke_range=(0, 1e5), cells=6, sample_time=0.001,
preset="2.33")`` gives by default (its table, literal here, so no test designs one): the
free-space gains n = 0.4 (the Moore-Penrose design at 824 N/m) in cells 0-4 and impedance
control in [1.47e4, 1e5] N/m.  Checked two ways: the lifted one-period maps (spectral
radius: the fixed gain unstable on a 8e4 N/m wall, the wall cell stable) and sampled runs
on that wall, where the one-sided contact turns the instability into chatter (the link
bounces off) rather than divergence, and the schedule, whose lookup lags one period,
improves on the fixed gain without removing the chatter.
"""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.adaptive.compare import make_estimator
from hybrid_opt.adaptive.profile import parse_profile
from hybrid_opt.adaptive.runner import FixedGains, scenario_params, scenario_run
from hybrid_opt.adaptive.schedule import GainSelector, applied_maps, schedule_from_dict

PARAMS = {"m": 1.0, "m_hat": 1.0, "M_theta": 1.0, "D_theta": 14.0, "K_theta": 100.0,
          "K_p": 1e6, "K_d": 1400.0}
EDGES = [0.0, 5.812932045400119, 45.41604305523986, 315.2293471517153, 2153.4490529058803,
         14677.114992724413, 1e5]
K_H = [-19.64008454103079, 0.36335258384005087]
K_SW = [0.012766834189445575, 1.0003484410089676]
WALL = 8e4


def _schedule():
    cells = [{"ke_lo": EDGES[j], "ke_hi": EDGES[j + 1], "n": 0.4, "k_h": K_H,
              "k_switch": K_SW} for j in range(5)]
    cells.append({"ke_lo": EDGES[5], "ke_hi": EDGES[6], "n": 0.0, "k_h": [0.0, 0.0],
                  "k_switch": [0.0, 0.0]})
    return schedule_from_dict({"model": "rigid-1dof-pd", "params": PARAMS, "desired": "rigid",
                               "delta": 0.05, "sample_time": 0.001, "delay": 0.0,
                               "ke_range": [0.0, 1e5], "ke_error": 0.1, "cells": cells,
                               "certified": None, "dwell_periods": None})


def _rho(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


@pytest.mark.slow
def test_free_space_gain_unstable_in_contact_and_the_schedule_stable():
    s = _schedule()
    free, wall = applied_maps(s, 0, [0.0, 1e3, WALL])[0::2], applied_maps(s, 5, [WALL])[0]
    assert _rho(free[0]) < 1 < _rho(free[1])  # stable in free space, unstable on the wall
    assert _rho(wall) < 1  # the cell the estimate selects there is stable
    # sampled runs (raw simulation, not the maps): onto the wall with 0.05 N noise
    prof = parse_profile([{"x_from": 0.9, "x_to": 2.0, "k_e": WALL}])
    p = scenario_params("rigid-1dof-pd", None, PARAMS)
    kw = dict(controller="hybrid", delta=0.05, duration=1.0, noise=0.05, p=p)
    fixed = scenario_run("rigid-1dof-pd", prof, FixedGains(0.4, tuple(K_SW)),
                         make_estimator(noise=0.05), **kw)
    sched = scenario_run("rigid-1dof-pd", prof, GainSelector(s), make_estimator(noise=0.05),
                         **kw)
    imp = scenario_run("rigid-1dof-pd", prof, None, make_estimator(noise=0.05),
                       **{**kw, "controller": "impedance"})
    late = {name: float(np.nanmax(np.abs((r.x - r.x_ideal)[-300:])))
            for name, r in (("fixed", fixed), ("sched", sched), ("imp", imp))}
    # the one-sided wall bounds the instability: the fixed gain chatters on the wall (it
    # keeps bouncing off: its late error is ~10x impedance's) instead of diverging
    assert fixed.metrics["stable"] and late["fixed"] > 5 * late["imp"]
    assert np.mean(fixed.k_true[-300:] > 0) < 0.5
    # the schedule uses the wall cell and tracks better than the fixed gain, but its lookup
    # lags a period, so each bounce starts under the free-space gains: it chatters too
    assert 5 in set(sched.cell[np.isfinite(sched.x)].astype(int))
    assert sched.metrics["rms"] < fixed.metrics["rms"] and late["sched"] < late["fixed"]
