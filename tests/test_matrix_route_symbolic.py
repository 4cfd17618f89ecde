"""The matrix route (hybrid_opt.models.ndof.route) against the symbolic route at N = 1, 2, 3.

Every matrix equals the symbolic engine's (:func:`symbolic.numeric.numeric_model`, exact
rational arithmetic at the random parameters of ``tests/laws.py``) to 1e-12 relative, and
the state names agree.
"""

from __future__ import annotations

import laws
import numpy as np
import pytest

from hybrid_opt.models.ndof.resolve import matrix_model

SYMBOLIC = [("rigid-ndof-linear", "random0", 1), ("rigid-ndof-linear", "random1", 2),
            ("rigid-ndof-linear", "random0", 3), ("rigid-ndof-nonlinear", "random0", 1),
            ("rigid-ndof-nonlinear", "random1", 2)]


@pytest.mark.parametrize(("model_id", "pset", "dof"), SYMBOLIC)
def test_equals_symbolic_route(model_id, pset, dof):
    values, derived, mats = laws.model_case(model_id, pset, dof)
    mm = matrix_model(model_id, dof=dof, overrides=values)
    assert mm.state_names("impedance") == derived.state_names("impedance")
    assert mm.state_names("admittance") == derived.state_names("admittance")
    for k, want in mats.items():
        got = mm.matrices[k]
        assert got.shape == want.shape, k
        scale = max(1.0, float(np.abs(want).max()))
        assert np.abs(got - want).max() <= 1e-12 * scale, k
