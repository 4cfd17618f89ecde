"""Switching-gain design: the reset input ``edot_d`` as state feedback (thesis 3.5, 5.2).

* :func:`moore_penrose_gain` - ``K_h`` minimising the one-period difference to a desired
  behaviour (3.56)-(3.60), (5.94)-(5.111);
* :func:`eigen_match_gain` - ``K_ei`` placing ``eig(A_dis + B_dis K)`` at ``eig(A_d)``
  (3.55), (5.88), by Ackermann's formula or a CasADi/IPOPT NLP.
* :func:`optimal_gamma` - the weight ``gamma(n)`` of (5.111) by IPOPT, per ``n`` and as a
  smooth law.
* :func:`bounded_gain` - ``K_h`` of (3.57) with a bound on ``|edot_d|`` (cvxpy QP);
* :func:`lyapunov_certificate` - ``V = X^T P X`` of Theorem 2 by SDP, at one ``k_e`` or
  common to a ``k_e`` range (arbitrary switching of ``k_e``).
* :func:`montecarlo_robustness` - ``rho(A_dis)`` under random relative parameter errors.
"""

from hybrid_opt.design._common import DesignError
from hybrid_opt.design.bounded import BoundedGain, bounded_gain
from hybrid_opt.design.eigen_match import EigenMatchError, EigenMatchGain, eigen_match_gain
from hybrid_opt.design.gamma import GammaSolveError, OptimalGamma, optimal_gamma
from hybrid_opt.design.lyapunov import lyapunov_certificate, verify_certificate
from hybrid_opt.design.montecarlo import MonteCarloResult, montecarlo_robustness
from hybrid_opt.design.moore_penrose import (
    MoorePenroseGain,
    UnboundedGainError,
    moore_penrose_gain,
)

__all__ = ["DesignError", "EigenMatchError", "EigenMatchGain", "MoorePenroseGain",
           "UnboundedGainError", "eigen_match_gain", "moore_penrose_gain",
           "GammaSolveError", "OptimalGamma", "optimal_gamma", "BoundedGain", "bounded_gain",
           "lyapunov_certificate", "verify_certificate", "MonteCarloResult",
           "montecarlo_robustness"]
