"""The designs' one call (issue 17 item 2): ``sample_time=None`` designs on ``A_dis``, a
number on ``Phi``; the same result as the algorithm called directly."""

from __future__ import annotations

import numpy as np
import pytest

import hybrid_opt
from hybrid_opt.design import moore_penrose_gain
from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain
from hybrid_opt.design.moore_penrose import moore_penrose_gain as continuous_gain
from hybrid_opt.digital.lifted import LiftedInputError

KW = {"delta": 0.05, "n": 0.5, "k_e": 100.0, "preset": "3.26"}


def test_continuous_and_digital_designs_are_one_call():
    assert hybrid_opt.moore_penrose_gain is moore_penrose_gain
    np.testing.assert_array_equal(moore_penrose_gain("rigid-1dof-pd", **KW).K_h,
                                  continuous_gain("rigid-1dof-pd", **KW).K_h)
    got = moore_penrose_gain("rigid-1dof-pd", sample_time=0.001, delay=0.001, **KW)
    want = digital_moore_penrose_gain("rigid-1dof-pd", sample_time=0.001, delay=0.001, **KW)
    assert got.to_dict() == want.to_dict()


def test_a_delay_needs_a_sample_time():
    with pytest.raises(LiftedInputError, match="delay needs sample_time"):
        moore_penrose_gain("rigid-1dof-pd", delay=0.001, **KW)
