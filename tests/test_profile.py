"""Stiffness profiles (hybrid_opt.adaptive.profile): parsing, validation, k_e(x) / k_e(t), force."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.integrate

from hybrid_opt.adaptive.profile import ProfileError, load_profile, parse_profile
from symbolic.errors import HybridOptError

LAYERS = [{"x_from": 0.5, "x_to": 0.52, "k_e": 500}, {"x_from": 0.52, "x_to": 0.55, "k_e": 5000},
          {"x_from": 0.56, "x_to": 0.6, "k_e": 2e4}]
STEPS = [{"t_from": 0.0, "t_to": 0.4, "k_e": 0}, {"t_from": 0.4, "t_to": 0.7, "k_e": 1000},
         {"t_from": 0.7, "t_to": 1.0, "k_e": 8000}]


def test_x_profile_stiffness_and_gaps():
    p = parse_profile(json.dumps(LAYERS))
    assert p.kind == "x"
    np.testing.assert_array_equal(p.stiffness([0.4, 0.5, 0.51, 0.52, 0.555, 0.56, 0.6, 0.7]),
                                  [0, 500, 500, 5000, 0, 2e4, 0, 0])  # half-open [from, to)
    assert p.stiffness(0.53) == 5000.0 and isinstance(p.stiffness(0.53), float)
    assert parse_profile(p.to_list()).to_list() == p.to_list()


def test_x_profile_force_is_the_integral_of_the_stiffness():
    p = parse_profile(LAYERS)
    for x in (0.49, 0.5, 0.505, 0.52, 0.54, 0.555, 0.58, 0.65):
        ref = -scipy.integrate.quad(lambda s: p.stiffness(s), 0.5, max(x, 0.5),
                                    points=[0.52, 0.55, 0.56], limit=200)[0]
        assert p.force(x) == pytest.approx(ref, rel=1e-9, abs=1e-9)
    xs = np.linspace(0.45, 0.65, 2001)
    F = p.force(xs)
    assert np.all(np.diff(F) <= 1e-12)  # pushing further never pulls
    # slope -k_e(x) away from the breakpoints (a different layering fails this)
    mid = 0.5 * (xs[1:] + xs[:-1])
    ok = np.all(np.abs(mid[:, None] - np.array([0.5, 0.52, 0.55, 0.56, 0.6])) > 2e-4, axis=1)
    np.testing.assert_allclose(np.diff(F)[ok] / np.diff(xs)[ok], -p.stiffness(mid[ok]),
                               rtol=1e-6, atol=1e-6)


def test_t_profile_steps_in_time():
    p = parse_profile(STEPS)
    assert p.kind == "t"
    np.testing.assert_array_equal(p.stiffness([0.1, 0.4, 0.69, 0.7, 1.0]), [0, 1000, 1000, 8000, 0])
    np.testing.assert_allclose(p.force([0.51, 0.51, 0.49], t=[0.5, 0.8, 0.8], surface=0.5),
                               [-10.0, -80.0, 0.0])
    with pytest.raises(ProfileError, match="needs the time t and the surface"):
        p.force(0.51)


def test_touching_segments_and_load(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(STEPS))
    assert load_profile(path).to_list() == parse_profile(STEPS).to_list()


@pytest.mark.parametrize("data, text", [
    ({"x_from": 0, "x_to": 1, "k_e": 1}, "must be a non-empty JSON list of segments"),
    ([], "must be a non-empty JSON list"),
    ("[1, 2", "profile: not JSON"),
    ([3], "segment 0 is not an object"),
    ([{"x_from": 0, "x_to": 1}], "segment 0 has keys"),
    ([{"x_from": 0, "x_to": 1, "k_e": 1, "c": 2}], "segment 0 has keys"),
    ([{"x_from": 0, "x_to": 1, "k_e": 1}, {"t_from": 1, "t_to": 2, "k_e": 1}],
     "segment 1 is a t segment in a x profile"),
    ([{"x_from": 0, "x_to": 1, "k_e": -5}], "segment 0 has a negative stiffness k_e=-5"),
    ([{"x_from": 0, "x_to": 0, "k_e": 5}], "segment 0 needs x_from < x_to"),
    ([{"x_from": 0, "x_to": 1, "k_e": "5"}], "segment 0 k_e must be a number"),
    ([{"x_from": 0, "x_to": 1, "k_e": True}], "segment 0 k_e must be a number"),
    ([{"x_from": 0, "x_to": 1, "k_e": 1}, {"x_from": 0.5, "x_to": 2, "k_e": 1}],
     "segment 1 overlaps segment 0"),
    ([{"t_from": 1, "t_to": 2, "k_e": 1}, {"t_from": 0, "t_to": 0.5, "k_e": 1}],
     "segments are not sorted"),
    ('[{"x_from": 0, "x_to": Infinity, "k_e": 1}]', "segment 0 x_to must be finite"),
])
def test_bad_profiles_are_one_line(data, text):
    with pytest.raises(ProfileError) as exc:
        parse_profile(data)
    assert isinstance(exc.value, HybridOptError)
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ProfileError, match="cannot read") as exc:
        load_profile(tmp_path / "absent.json")
    assert "\n" not in str(exc.value)
