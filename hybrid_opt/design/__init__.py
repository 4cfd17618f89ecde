"""Switching-gain design: the reset input ``edot_d`` as state feedback (thesis 3.5, 5.2).

* :func:`moore_penrose_gain` - ``K_h`` minimising the one-period difference to a desired
  behaviour (3.56)-(3.60), (5.94)-(5.111); :func:`switch_gain` - its form (3.94) on the
  state at the switch, the ``k_h`` of the simulator;
* :func:`eigen_match_gain` - ``K_ei`` placing ``eig(A_dis + B_dis K)`` at ``eig(A_d)``
  (3.55), (5.88), by Ackermann's formula or a CasADi/IPOPT NLP.
* :func:`optimal_gamma` - the weight ``gamma(n)`` of (5.111) by IPOPT, per ``n`` and as a
  smooth law.
* :func:`bounded_gain` - ``K_h`` of (3.57) with a bound on ``|edot_d|`` (cvxpy QP);
* :func:`lyapunov_certificate` - ``V = X^T P X`` of Theorem 2 by SDP, at one ``k_e`` or
  common to a ``k_e`` range (arbitrary switching of ``k_e``).
* :func:`montecarlo_robustness` - ``rho(A_dis)`` under random relative parameter errors.
* :func:`robust_range`, :func:`robust_minimax` - one fixed ``K_h`` (and ``n``, ``delta``) for
  the widest stable ``k_e`` range or the best worst-case tracking, IPOPT, dense-verified.
* :func:`reset_kernels`, :func:`discrete_weights`, :func:`constant_kpa` - the measured-force
  reset ``u_p`` (3.99)-(3.101), (5.151)-(5.154) and its constant-force limit (6.20);
* :func:`optimal_kpa` - ``K_pa`` of (6.20) minimising soft/hard contact tracking in simulation;

:func:`moore_penrose_gain`, :func:`optimal_gamma`, :func:`optimal_kpa` and
:func:`robust_range` take ``sample_time=`` (and ``delay=``) to design on the digital loop's
lifted map ``Phi`` instead (:mod:`hybrid_opt.design.api`).

The gain schedule over ``k_e`` lives in :mod:`hybrid_opt.adaptive`, the C exports of these
designs in :mod:`hybrid_opt.export`, and the designs on the digital loop's lifted map in
:mod:`hybrid_opt.design.digital`.

May import: everything up to :mod:`hybrid_opt.simulate`.
"""

from hybrid_opt.design.api import moore_penrose_gain, optimal_gamma, optimal_kpa, robust_range
from hybrid_opt.design.bounded import BoundedGain, bounded_gain
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.eigen_match import EigenMatchError, EigenMatchGain, eigen_match_gain
from hybrid_opt.design.gamma import GammaSolveError, OptimalGamma
from hybrid_opt.design.kpa import KpaDesign, KpaSolveError
from hybrid_opt.design.lyapunov import lyapunov_certificate, verify_certificate
from hybrid_opt.design.measured_reset import (
    ResetKernels,
    constant_kpa,
    discrete_weights,
    reset_kernels,
    u_p_continuous,
)
from hybrid_opt.design.montecarlo import MonteCarloResult, montecarlo_robustness
from hybrid_opt.design.moore_penrose import (
    MoorePenroseGain,
    UnboundedGainError,
    switch_gain,
)
from hybrid_opt.design.robust import (
    RobustMinimax,
    RobustRange,
    RobustSolveError,
    robust_minimax,
)

__all__ = ["DesignError", "EigenMatchError", "EigenMatchGain", "MoorePenroseGain",
           "UnboundedGainError", "eigen_match_gain", "moore_penrose_gain", "switch_gain",
           "GammaSolveError", "OptimalGamma", "optimal_gamma", "BoundedGain", "bounded_gain",
           "lyapunov_certificate", "verify_certificate", "MonteCarloResult",
           "montecarlo_robustness", "ResetKernels", "reset_kernels", "discrete_weights",
           "constant_kpa", "u_p_continuous", "KpaDesign", "KpaSolveError", "optimal_kpa",
           "RobustRange", "RobustMinimax", "RobustSolveError",
           "robust_range", "robust_minimax"]
