"""Independent check of the reset maps S_ai, B_ai, K_ai and S_ia.

At the impedance -> admittance switch the admittance state ``X_a = S_ai X_i (+ B_ai u)
(+ K_ai F_ext)`` must make the control input continuous: this suite's own impedance law
at ``X_i`` equals its own admittance law at ``X_a`` (F, F_m, tau or tau_m). Where the
thesis also asks for a continuous force derivative (2.23), (4.22), (5.50), dF/dt just
before (along the impedance flow) equals dF/dt just after (along the admittance flow),
both computed with the controller's model (m replaced by m_hat), by the chain rule on
``tests/laws.py``. ``S_ia`` keeps the impedance states. The free reset input u = edot_d
and the measured force enter as their columns say, and a perturbed matrix is caught.
The LWR joint is nonlinear: its reset is the linearisation of (6.14), checked by
central differences of the force jump.
"""

from __future__ import annotations

import laws
import numpy as np
import pytest

RTOL = 1e-9
N_DRAWS = 6


def _cases():
    out = []
    for model in ("rigid-1dof", "rigid-1dof-pd", "rigid-1dof-measured"):
        out += [(model, p, None) for p in laws.PRESETS["rigid"] + ("random0", "random1")]
    for model in laws.FLEXIBLE:
        out += [(model, p, None) for p in laws.PRESETS["flexible"] + ("random0", "random1")]
    for dof in (1, 2, 3):
        out += [("rigid-ndof-linear", p, dof) for p in ("2.34", "random0", "random1")]
    for dof in (1, 2):
        out += [("rigid-ndof-nonlinear", p, dof) for p in ("2.34", "random0", "random1")]
    out.append(("rigid-ndof-nonlinear", "random0", 3))
    return out


def _param(m, p, d):
    # minutes (N = 3 nonlinear) or seconds (random N-DOF sets) to derive: the slow tier
    big = 2 if m == "rigid-ndof-nonlinear" else 3
    slow = (m, d) == ("rigid-ndof-nonlinear", 3) or (
        m.startswith("rigid-ndof") and p.startswith("random") and d >= big)
    return pytest.param(m, p, d, marks=pytest.mark.slow) if slow else (m, p, d)


PLAIN = _cases()
CASES = [_param(*c) for c in PLAIN]
IDS = [f"{m}-{p}" + (f"-dof{d}" if d else "") for m, p, d in PLAIN]
RATE_CASES = [_param(*c) for c in PLAIN if c[0] in laws.RATE_RESET]
RATE_IDS = [i for c, i in zip(PLAIN, IDS, strict=True) if c[0] in laws.RATE_RESET]
FREE_CASES = [_param(*c) for c in PLAIN if c[0] not in laws.RATE_RESET]
FREE_IDS = [i for c, i in zip(PLAIN, IDS, strict=True) if c[0] not in laws.RATE_RESET]


class Case:
    """A model at one parameter set, with this suite's implementation and random draws."""

    def __init__(self, model_id, pset, dof, tag=""):
        self.model_id = model_id
        self.values, self.derived, self.mats = laws.model_case(model_id, pset, dof)
        self.rng = np.random.default_rng(laws.stable_seed("reset", model_id, pset, dof, tag))
        self.impl = laws.implementation(model_id, self.values, dof=dof, rng=self.rng)
        self.names_i = [str(s) for s in self.derived.states["impedance"]]
        self.names_a = [str(s) for s in self.derived.states["admittance"]]
        self.measured = model_id in laws.MEASURED
        self.free = "B_ai" in self.mats

    def draws(self, count=N_DRAWS):
        """(X_i, u, F_ext, instant) tuples; u / F_ext are 0 where the model has none."""
        out = []
        for _ in range(count):
            x_i = self.rng.standard_normal(len(self.names_i))
            u = self.rng.uniform(-3, 3) if self.free else 0.0
            f = self.rng.uniform(-20, 20) if self.measured else 0.0
            inst = None
            if isinstance(self.impl, laws.RigidNNonlinear):
                self.impl.new_instant(self.rng)
                inst = self.impl.instant
            out.append((x_i, u, f, inst))
        return out

    def post(self, x_i, u, f, mats=None):
        m = self.mats if mats is None else mats
        x_a = m["S_ai"] @ x_i
        if "B_ai" in m:
            x_a = x_a + m["B_ai"][:, 0] * u
        if "K_ai" in m:
            x_a = x_a + m["K_ai"][:, 0] * f
        return x_a


def _compare(before, after, what, label, rtol=RTOL):
    before, after = np.array(before, dtype=float), np.array(after, dtype=float)
    scale = max(np.abs(before).max(), np.abs(after).max(), 1e-300)
    err = np.abs(after - before)
    if err.max() > rtol * scale:
        k = np.unravel_index(np.argmax(err), err.shape)
        raise AssertionError(f"{label}: {what} not continuous at the reset: before "
                             f"{before[k]!r}, after {after[k]!r} (scale {scale:g})")


def check_reset(case: Case, draws, mats=None, *, rate: bool | None = None, label=""):
    """Assert force (and, for the rate-reset models, force-rate) continuity."""
    impl = case.impl
    rate = case.model_id in laws.RATE_RESET if rate is None else rate
    f_b, f_a, r_b, r_a = [], [], [], []
    for x_i, u, f, inst in draws:
        if inst is not None:
            impl.instant = inst
        x_a = case.post(x_i, u, f, mats)
        fe = f if case.measured else None
        f_b.append(impl.force_i(x_i, fe))
        f_a.append(impl.force_a(x_a, fe))
        if rate:
            r_b.append(impl.force_rate_i(x_i))
            r_a.append(impl.force_rate_a(x_a))
    _compare(f_b, f_a, "control force", label or case.model_id)
    if rate:
        _compare(r_b, r_a, "control force rate", label or case.model_id)


def _reset_rows(names_a):
    return [j for j, s in enumerate(names_a) if s.startswith(("e_d", "edot_d"))]


@pytest.mark.parametrize(("model_id", "pset", "dof"), CASES, ids=IDS)
def test_force_continuity(model_id, pset, dof):
    case = Case(model_id, pset, dof)
    check_reset(case, case.draws(), rate=False)


@pytest.mark.parametrize(("model_id", "pset", "dof"), RATE_CASES, ids=RATE_IDS)
def test_force_rate_continuity(model_id, pset, dof):
    """dF/dt along the impedance flow = dF/dt along the admittance flow (m -> m_hat)."""
    case = Case(model_id, pset, dof)
    check_reset(case, case.draws(), rate=True)


@pytest.mark.parametrize(("model_id", "pset", "dof"), CASES, ids=IDS)
def test_reset_structure(model_id, pset, dof):
    """S_ia keeps the impedance states; S_ai keeps the plant states and sets the others."""
    case = Case(model_id, pset, dof)
    m, ni, na = case.mats, len(case.names_i), len(case.names_a)
    assert m["S_ai"].shape == (na, ni) and m["S_ia"].shape == (ni, na)
    for i, name in enumerate(case.names_i):  # S_ia: the impedance state of the same name
        np.testing.assert_array_equal(m["S_ia"][i], np.eye(na)[case.names_a.index(name)])
    reset = _reset_rows(case.names_a)
    if model_id in laws.NDOF:
        assert len(reset) == 2 * dof
    else:
        assert reset == [na - 2, na - 1]
    extra = [m[k] for k in ("B_ai", "K_ai") if k in m]
    for j, name in enumerate(case.names_a):
        if j in reset:
            continue
        np.testing.assert_array_equal(m["S_ai"][j], np.eye(ni)[case.names_i.index(name)])
        for col in extra:
            assert col[j, 0] == 0
    if model_id in laws.NDOF:  # the running reference is discarded at the reset
        cols = _reset_rows(case.names_i)
        np.testing.assert_array_equal(m["S_ai"][:, cols], 0)
    if case.free:  # edot_d is the free input itself
        j = case.names_a.index("edot_d")
        np.testing.assert_array_equal(m["S_ai"][j], 0)
        assert m["B_ai"][j, 0] == 1
        if "K_ai" in m:
            assert m["K_ai"][j, 0] == 0
    assert ("K_ai" in m) == case.measured


@pytest.mark.parametrize(("model_id", "pset", "dof"), FREE_CASES, ids=FREE_IDS)
def test_free_input_and_measured_force_columns(model_id, pset, dof):
    """Force continuity for any u (and any F_ext); B_ai / K_ai are needed for it."""
    case = Case(model_id, pset, dof)
    us = (-250.0, -1.0, 0.0, 0.37, 40.0)
    fs = (-80.0, 0.0, 5.5) if case.measured else (0.0,)
    for x_i, _, _, inst in case.draws(3):
        check_reset(case, [(x_i, u, f, inst) for u in us for f in fs])
        base = case.post(x_i, 0.0, 0.0)
        np.testing.assert_allclose(case.post(x_i, 1.0, 0.0) - base, case.mats["B_ai"][:, 0],
                                   rtol=1e-12, atol=1e-12)
    # dropping the e_d entry of B_ai (setting edot_d = u only) breaks continuity
    wrong = dict(case.mats)
    wrong["B_ai"] = case.mats["B_ai"].copy()
    wrong["B_ai"][case.names_a.index("e_d"), 0] = 0.0
    draws = [(x, 5.0, f, inst) for x, _, f, inst in case.draws(3)]
    with pytest.raises(AssertionError, match="not continuous"):
        check_reset(case, draws, wrong)
    if case.measured and abs(case.mats["K_ai"][case.names_a.index("e_d"), 0]) > 1e-12:
        wrong = dict(case.mats)
        wrong["K_ai"] = np.zeros_like(case.mats["K_ai"])
        draws = [(x, u, 30.0, inst) for x, u, _, inst in case.draws(3)]
        with pytest.raises(AssertionError, match="not continuous"):
            check_reset(case, draws, wrong)


@pytest.mark.parametrize(("model_id", "pset", "dof"), [
    ("rigid-1dof", "random0", None), ("rigid-1dof-pd", "2.34", None),
    ("rigid-1dof-measured", "random1", None), ("flexible-1dof", "5.58", None),
    ("flexible-1dof-pd", "random0", None), ("flexible-1dof-measured", "6.5", None),
    ("rigid-ndof-linear", "random0", 2), ("rigid-ndof-nonlinear", "random1", 2),
])
def test_wrong_reset_is_detected(model_id, pset, dof):
    """Each reset row's largest S_ai entry, perturbed by 1e-3 relative, is caught."""
    case = Case(model_id, pset, dof, tag="mutant")
    draws = case.draws()
    check_reset(case, draws)  # the derived maps pass on these draws
    for j in _reset_rows(case.names_a):
        row = case.mats["S_ai"][j]
        if not np.any(row):
            continue  # edot_d of the free-input models: set by u alone
        k = int(np.argmax(np.abs(row)))
        wrong = dict(case.mats)
        wrong["S_ai"] = case.mats["S_ai"].copy()
        wrong["S_ai"][j, k] *= 1 + 1e-3
        with pytest.raises(AssertionError, match="not continuous"):
            check_reset(case, draws, wrong, label=f"S_ai[{j},{k}]")
        if model_id in P_ADMITTANCE and case.names_a[j].startswith("edot_d"):
            # the P admittance laws (2.9), (4.5), (5.24) do not read xdot_d: only the
            # force-rate condition sees this row
            check_reset(case, draws, wrong, rate=False)
            with pytest.raises(AssertionError, match="control force rate"):
                check_reset(case, draws, wrong, rate=True)


P_ADMITTANCE = ("rigid-1dof", "rigid-ndof-linear", "flexible-1dof")


@pytest.mark.parametrize("pset", ["2.34", "random0"])
def test_rate_reset_uses_controller_model(pset):
    """With m_hat != m, the true plant's dF/dt jumps: the reset is the controller's."""
    case = Case("rigid-1dof", pset, None)
    assert case.values["m_hat"] != case.values["m"]
    impl = case.impl
    jumps = []
    for x_i, *_ in case.draws():
        x_a = case.post(x_i, 0.0, 0.0)
        true_i = laws.directional(impl.force_i, x_i, impl.xdot_i(x_i))
        true_a = laws.directional(impl.force_a, x_a, impl.xdot_a(x_a))
        jumps.append(abs(true_a[0] - true_i[0]) / max(abs(true_i[0]), abs(true_a[0])))
    assert max(jumps) > 1e-3


# -- the nonlinear LWR joint: the reset is the linearisation of (6.14) --------------------


def _lwr_jump_slope(impl, mats, x_i, u, f, h=1e-5):
    """d/ds [tau_a(s X_a) - tau_i(s X_i, s F_ext)] at s = 0, central differences."""

    def jump(s):
        x_a = mats["S_ai"] @ x_i + mats["B_ai"][:, 0] * u + mats["K_ai"][:, 0] * f
        return impl.force_a(s * x_a, s * f)[0] - impl.force_i(s * x_i, s * f)[0]

    def slope_i(s):
        return impl.force_i(s * x_i, s * f)[0]

    return (jump(h) - jump(-h)) / (2 * h), (slope_i(h) - slope_i(-h)) / (2 * h)


def check_lwr_reset(impl, mats, draws, rtol=1e-9):
    slopes, scales = [], []
    for x_i, u, f in draws:
        d, s = _lwr_jump_slope(impl, mats, x_i, u, f)
        slopes.append(d)
        scales.append(abs(s))
    scale = max(scales)
    if max(map(abs, slopes)) > rtol * scale:
        raise AssertionError(f"lwr: tau_m not continuous to first order: slopes {slopes}, "
                             f"scale {scale:g}")


@pytest.mark.parametrize("pset", ["6.5", "random0", "random1"])
def test_lwr_reset_first_order(pset):
    values, derived, mats = laws.model_case("lwr-joint", pset)
    impl = laws.implementation("lwr-joint", values)
    names_a = [str(s) for s in derived.states["admittance"]]
    assert names_a == impl.states_a
    # the equilibrium: q_d = q_0 solves (6.14) exactly there
    assert abs(impl.force_a(np.zeros(6), 0.0)[0] - impl.force_i(np.zeros(4), 0.0)[0]) < 1e-9
    rng = np.random.default_rng(laws.stable_seed("lwr reset", pset))
    draws = [(rng.standard_normal(4), rng.uniform(-3, 3), rng.uniform(-20, 20))
             for _ in range(N_DRAWS)]
    check_lwr_reset(impl, mats, draws)
    # any u, any tau_ext
    x_i = rng.standard_normal(4)
    check_lwr_reset(impl, mats, [(x_i, u, f) for u in (-50.0, 0.0, 2.0) for f in (-9.0, 0, 30)])
    np.testing.assert_array_equal(mats["S_ia"], np.eye(4, 6))
    # perturbed entries are caught
    for key, (j, k) in (("S_ai", (4, int(np.argmax(np.abs(mats["S_ai"][4]))))),
                        ("B_ai", (4, 0)), ("K_ai", (4, 0))):
        if mats[key][j, k] == 0:
            continue
        wrong = dict(mats)
        wrong[key] = mats[key].copy()
        wrong[key][j, k] *= 1 + 1e-3
        with pytest.raises(AssertionError, match="first order"):
            check_lwr_reset(impl, wrong, draws)
