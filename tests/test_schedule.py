"""Gain schedule over k_e (hybrid_opt.adaptive.schedule): the applied maps, the JSON table and
its bad files, the certificate verified independently, a perturbed schedule refused."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from hybrid_opt.adaptive.schedule import (
    GainSelector,
    ScheduleError,
    applied_maps,
    cell_grid,
    certify_schedule,
    design_schedule,
    load_schedule,
    save_schedule,
    schedule_from_dict,
    schedule_maps,
    tracking,
)
from hybrid_opt.design.gamma import tracking_error
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from hybrid_opt.digital import lifted

MODEL, PRESET, DELTA = "rigid-1dof-pd", "3.26", 0.05


@pytest.fixture(scope="module")
def sched():
    """Three cells on [0, 300]: a common certificate, with the estimator's error."""
    return design_schedule(MODEL, choose="map", ke_range=(0, 300), cells=3, delta=DELTA,
                           preset=PRESET, cell_points=3, ke_error=0.1, n_grid=(0.2, 0.6, 1.0))


@pytest.fixture(scope="module")
def dwell_sched():
    """Five cells on [0, 1000]: no common certificate, a dwell time."""
    return design_schedule(MODEL, choose="map", ke_range=(0, 1000), cells=5, delta=DELTA,
                           preset=PRESET, cell_points=2, ke_error=0.0, n_grid=(0.2,))


def rho(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def test_applied_map_is_the_closed_loop_at_the_design_point(sched):
    for j, c in enumerate(sched.cells):
        g = moore_penrose_gain(MODEL, delta=DELTA, n=c.n, k_e=c.ke_design, preset=PRESET)
        np.testing.assert_allclose(g.K_switch.ravel(), c.k_switch, rtol=1e-12)
        (A,) = applied_maps(sched, j, [c.ke_design])
        np.testing.assert_allclose(A, g.A_closed, rtol=1e-9, atol=1e-12)
    # off the design point the applied (K_switch) map is not A_dis + B_dis K_h(k_design):
    c = sched.cells[-1]
    (A,) = applied_maps(sched, 2, [c.ke_hi])
    g = moore_penrose_gain(MODEL, delta=DELTA, n=c.n, k_e=c.ke_hi, preset=PRESET)
    wrong = g.A_dis + np.outer(g.B_dis, c.k_h)
    assert np.abs(A - wrong).max() > 1e-6


def test_applied_map_against_the_sampled_loop_as_ts_goes_to_zero(sched):
    # independent path: the lifted map of the raw sampled laws with K_switch at the reset
    c = sched.cells[1]
    k = c.ke_hi * 1.1  # off the design point
    (A,) = applied_maps(sched, 1, [k])
    errs = []
    for ts in (0.005, 0.001):
        lm = lifted.lifted_map(MODEL, delta=DELTA, n=c.n, k_e=k, sample_time=ts,
                               preset=PRESET, k_h=c.k_switch)
        errs.append(abs(lm.spectral_radius - rho(A)))
    assert errs[1] < errs[0] and errs[1] < 5e-3


def test_numpy_tracking_equals_the_casadi_one(sched):
    (A,) = applied_maps(sched, 1, [300.0])
    Ad = np.array([[0.9, 0.02], [-1.0, 0.5]])
    x0 = np.eye(2)
    assert tracking(A, Ad, x0, 20) == pytest.approx(float(tracking_error(ca.DM(A), Ad, x0, 20)),
                                                    rel=1e-12)


def test_cells_tile_the_range_and_lookup_is_piecewise_constant(sched):
    e = sched.edges
    assert e[0] == 0 and e[-1] == 300 and np.all(np.diff(e) > 0)
    for j, c in enumerate(sched.cells):
        for k in (c.ke_lo, 0.5 * (c.ke_lo + c.ke_hi)):
            n, K = sched.gains_at(k)
            assert n == c.n and np.array_equal(K.ravel(), c.k_switch)
            assert sched.gains_at(k).cell == j
    assert sched.gains_at(300).cell == 2 and sched.gains_at(5e4).cell == 2
    with pytest.raises(ScheduleError):
        sched.gains_at(float("nan"))
    with pytest.raises(ScheduleError):
        sched.gains_at(-1.0)


def test_json_round_trip(sched, tmp_path):
    f = tmp_path / "s.json"
    save_schedule(sched, f)
    d = json.loads(f.read_text())
    for key in ("model", "params", "delta", "sample_time", "delay", "ke_range", "cells",
                "certified", "dwell_periods"):
        assert key in d
    assert {"ke_lo", "ke_hi", "n", "k_h", "k_switch", "k_pa"} <= set(d["cells"][0])
    s2 = load_schedule(f, model=MODEL)
    assert s2.to_dict() == sched.to_dict()
    # the stored params reproduce the maps of the preset
    a, _ = schedule_maps(s2)
    b, _ = schedule_maps(sched, preset=PRESET)
    np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-12)


def _bad(d, **change):
    d = json.loads(json.dumps(d))
    d.update(change)
    return d


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(model="flexible-1dof-pd"), "k_h"),
    (lambda d: d["cells"].pop(1), "missing cells"),
    (lambda d: d["cells"].pop(), "missing cells"),
    (lambda d: d["cells"][1].update(ke_lo=d["cells"][1]["ke_lo"] + 1), "missing cells"),
    (lambda d: d["cells"][0].pop("k_switch"), "k_switch"),
    (lambda d: d["cells"][0].update(k_h=[1.0]), "k_h"),
    (lambda d: d["cells"][0].update(n=1.5), "n"),
    (lambda d: d.pop("dwell_periods"), "dwell_periods"),
    (lambda d: d.update(cells=[]), "cells"),
    (lambda d: d.update(dwell_periods=0), "dwell_periods"),
    (lambda d: d.update(model="lwr-joint"), "model"),
])
def test_bad_tables_are_one_line_errors(sched, edit, match):
    d = json.loads(json.dumps(sched.to_dict()))
    edit(d)
    with pytest.raises(ScheduleError, match=match) as e:
        schedule_from_dict(d)
    assert "\n" not in str(e.value)


def test_bad_files(sched, tmp_path):
    f = tmp_path / "s.json"
    save_schedule(sched, f)
    with pytest.raises(ScheduleError, match="for model rigid-1dof-pd, not flexible-1dof-pd"):
        load_schedule(f, model="flexible-1dof-pd")
    f.write_text("{not json")
    with pytest.raises(ScheduleError, match="not JSON"):
        load_schedule(f)
    f.write_text("[1, 2]")
    with pytest.raises(ScheduleError, match="object"):
        load_schedule(f)
    with pytest.raises(ScheduleError, match="cannot read"):
        load_schedule(tmp_path / "absent.json")


def test_bad_requests():
    kw = dict(ke_range=(0, 100), cells=2, delta=DELTA, preset=PRESET, certify=False)
    for change, match in ((dict(ke_range=(10, 5)), "ke_range"), (dict(cells=0), "cells"),
                          (dict(ke_error=1.0), "ke_error"), (dict(delay=0.002), "delay"),
                          (dict(n_grid=(1.5,)), "n_grid"), (dict(cell_points=1), "cell_points")):
        with pytest.raises(ScheduleError, match=match):
            design_schedule(MODEL, **{**kw, **change})
    with pytest.raises(ScheduleError, match="rigid-1dof-pd, flexible-1dof-pd"):
        design_schedule("lwr-joint", **kw)


def _random_products(cells, tau, rng, sequences=50, length=300):
    """Largest log growth rate of products with stays >= tau, a random map per period
    drawn from the current cell (independent of switching.verify_dwell)."""
    worst = -np.inf
    for _ in range(sequences):
        X = np.eye(cells[0][0].shape[0])
        logn, j, stay = 0.0, int(rng.integers(len(cells))), 0
        for _ in range(length):
            if stay >= tau and rng.random() < 0.5:
                j = int((j + rng.integers(1, len(cells))) % len(cells))
                stay = 0
            X = cells[j][int(rng.integers(len(cells[j])))] @ X
            stay += 1
            s = np.linalg.norm(X)
            logn += np.log(s)
            X /= s
        worst = max(worst, logn / length)
    return worst


@pytest.mark.parametrize("name", ["sched", "dwell_sched"])
def test_certificate_verified_independently(name, request):
    sched = request.getfixturevalue(name)
    assert sched.certified is (name == "sched")
    cells, nbs = schedule_maps(sched)
    allc = [c + n for c, n in zip(cells, nbs, strict=True)]
    assert all(rho(A) < 1 for c in allc for A in c)  # every map alone
    cert = sched.certificate
    assert cert["with_estimator_error"] is (sched.ke_error > 0)
    assert cert["maps"] == sum(len(c) for c in allc)
    if sched.certified:
        assert sched.dwell_periods is None and cert["kind"] == "common"
        ti = 1.0 / np.array(cert["scaling"])  # P in the maps' own coordinates: T^-1 P~ T^-1
        P = ti[:, None] * np.array(cert["P"]) * ti[None, :]
        assert np.linalg.eigvalsh(P).min() > 0
        for c in allc:
            for A in c:
                assert np.linalg.eigvalsh(A.T @ P @ A - P).max() < 0
        assert cert["fine_grid"]["verified"] is True
        for j, c in enumerate(sched.cells):  # between the grid points too
            for A in applied_maps(sched, j, cell_grid(c.ke_lo, c.ke_hi, 9)):
                assert np.linalg.eigvalsh(A.T @ P @ A - P).max() < 0
    else:
        tau = sched.dwell_periods
        assert tau is not None and cert["kind"] == "dwell"
        for i in range(len(allc)):  # periodic switching with stays tau
            for j in range(len(allc)):
                if i != j:
                    for Ai in allc[i]:
                        for Aj in allc[j]:
                            M = np.linalg.matrix_power(Ai, tau) @ np.linalg.matrix_power(Aj,
                                                                                         tau)
                            assert rho(M) < 1
    tau = sched.dwell_periods or 1
    assert _random_products(allc, tau, np.random.default_rng(3)) < 0


def test_perturbed_schedule_is_uncertified(sched):
    bad = list(sched.cells)
    c = bad[1]
    # scale the gain until the cell's own map is unstable somewhere in the cell
    for f in (5.0, 20.0, 100.0, -50.0):
        kb = tuple(f * v for v in c.k_switch)
        trial = dataclasses.replace(sched, ke_error=0.0, cells=tuple(bad[:1] + [dataclasses.replace(
            c, k_switch=kb)] + bad[2:]))
        maps = applied_maps(trial, 1, cell_grid(c.ke_lo, c.ke_hi, sched.cell_points))
        if max(rho(A) for A in maps) >= 1:
            break
    else:
        pytest.fail("no unstable perturbation found")
    out = certify_schedule(trial)
    assert out.certified is False and out.dwell_periods is None
    assert out.certificate["kind"] == "none"
    assert out.certificate["dwell"]["rates"][1] is None  # the perturbed cell has none


def test_selector_holds_cells_for_the_dwell_time(sched):
    sel = GainSelector(sched, dwell_periods=4)
    seq = [0.0, 200.0, 200.0, 0.0, 200.0, 200.0, 200.0, 200.0, 0.0]
    cells = [sel.update(k).cell for k in seq]
    changes = [i for i in range(1, len(cells)) if cells[i] != cells[i - 1]]
    assert all(b - a >= 4 for a, b in zip(changes, changes[1:], strict=False))
    assert cells[0] == 0 and 2 in cells


def test_sampled_schedule_uses_the_lifted_map():
    s = design_schedule(MODEL, choose="map", ke_range=(0, 200), cells=1, delta=DELTA,
                        preset=PRESET,
                        cell_points=2, ke_error=0.0, n_grid=(0.5,), sample_time=0.005,
                        delay=0.005)
    c = s.cells[0]
    assert c.n == 0.5 and s.sample_time == 0.005
    (A,) = applied_maps(s, 0, [200.0])
    lm = lifted.lifted_map(MODEL, delta=DELTA, n=c.n, k_e=200.0, sample_time=0.005,
                           delay=0.005, preset=PRESET, k_h=c.k_switch)
    assert A.shape == (lm.active.size,) * 2
    assert rho(A) == pytest.approx(lm.spectral_radius, rel=1e-9)
    assert s.certified is True and s.dwell_periods is None


def _numpy_only_check(d: dict) -> str:
    """Verify a schedule's certificate from its JSON alone, with numpy (issue 20 item 4): the
    maps, ``P`` / ``P_j``, rates and ``mu`` are all in the file."""
    cert = d["certificate"]
    maps = [[np.array(A) for A in cell] for cell in cert["cell_maps"]]
    if cert["kind"] == "common":
        P = np.array(cert["P"])
        assert np.linalg.eigvalsh(P).min() > 0
        for A in (A for cell in maps for A in cell):
            assert np.linalg.eigvalsh(A.T @ P @ A - P).max() < 0
        return "common"
    assert cert["kind"] == "dwell"
    dw = cert["dwell"]
    Ps = [np.array(P) for P in dw["P"]]
    for P, rate, cell in zip(Ps, dw["rates"], maps, strict=True):
        L = np.linalg.cholesky(P)  # |A|_P = |L^T A L^-T|_2
        worst = max(np.linalg.norm(L.T @ A @ np.linalg.inv(L.T), 2) for A in cell)
        assert worst <= rate * (1 + 1e-9) and rate < 1
    m = len(Ps)
    mu_ij = np.ones((m, m))
    for i in range(m):
        for j in range(m):
            if i != j:  # V_i <= mu_ij V_j
                mu_ij[i, j] = np.linalg.eigvals(np.linalg.solve(Ps[j], Ps[i])).real.max()
    np.testing.assert_allclose(mu_ij, np.array(dw["mu_ij"]), rtol=1e-6)
    mu = float(mu_ij.max())
    tau = d["dwell_periods"]
    # a stay of >= tau periods in cell j then a switch: V shrinks by mu_ij rate_j^(2 tau) < 1
    for j in range(m):
        assert mu_ij[:, j].max() * dw["rates"][j] ** (2 * tau) < 1
    lam = max(dw["rates"])
    assert dw["closed_form"] == (1 if mu <= 1 else int(np.floor(np.log(mu) / (-2 * np.log(lam))))
                                 + 1)
    return "dwell"


@pytest.mark.parametrize("name", ["sched", "dwell_sched"])
def test_certificate_checks_with_numpy_from_the_json_alone(name, request, tmp_path):
    f = tmp_path / "s.json"
    save_schedule(request.getfixturevalue(name), f)
    kind = _numpy_only_check(json.loads(f.read_text()))
    assert kind == ("common" if name == "sched" else "dwell")


def test_no_common_certificate_confirmed_by_eigenvalues():
    """Two Schur maps whose product is not: no common P can exist, and none is solved for."""
    from hybrid_opt.adaptive.switching import common_certificate, no_common_certificate

    A = np.array([[0.0, 2.0], [0.0, 0.0]]) + 0.5 * np.eye(2)
    B = np.array([[0.0, 0.0], [2.0, 0.0]]) + 0.5 * np.eye(2)
    assert rho(A) < 1 and rho(B) < 1 and rho(A @ B) > 1
    assert "product of maps" in no_common_certificate([A, B])
    out = common_certificate([A, B])
    assert out["solver"] == "eigenvalues" and not out["certified"]
    assert no_common_certificate([0.5 * np.eye(2), 0.4 * np.eye(2)]) is None


def test_selector_follows_the_estimate_by_default_and_changes_at_once(dwell_sched):
    """The certificate's dwell time is a condition on the environment; the selector does not
    hold gains for it unless asked, and a dwell asked for starts full (the first contact is
    taken at once, not dwell periods after t = 0)."""
    assert dwell_sched.dwell_periods is not None and dwell_sched.dwell_periods > 1
    seq = [0.0, 0.0, 500.0, 0.0, 900.0]
    want = [dwell_sched.cell_index(k) for k in seq]
    assert [GainSelector(dwell_sched).update(k).cell for k in seq[:1]] == want[:1]
    sel = GainSelector(dwell_sched)
    assert [sel.update(k).cell for k in seq] == want
    sel = GainSelector(dwell_sched, dwell_periods=3)
    cells = [sel.update(k).cell for k in seq]
    assert cells[2] == want[2] and cells[3] == want[2] and cells[4] == want[2]
