"""hybrid-opt: derive, analyse and tune hybrid impedance/admittance controllers.

The symbolic models live in :mod:`symbolic`; this package holds the numerics (CasADi
matrix exponential, code generation) and the command line.
"""

from symbolic.errors import HybridOptError
from symbolic.numeric import mode_stability, numeric_model, resolve

from . import simulate  # the subpackage, callable as hybrid_opt.simulate(model, ...)
from .design import eigen_match_gain, moore_penrose_gain
from .design.bounded import bounded_gain as bounded_gain  # re-export
from .design.gamma import optimal_gamma as optimal_gamma  # re-export
from .design.lyapunov import lyapunov_certificate as lyapunov_certificate  # re-export
from .design.montecarlo import montecarlo_robustness as montecarlo_robustness  # re-export
from .stability import analyse_point, boundary, max_real_part, spectral_radius, stability_map

__all__ = ["HybridOptError", "mode_stability", "numeric_model", "resolve", "simulate",
           "spectral_radius", "stability_map", "boundary", "analyse_point", "max_real_part",
           "moore_penrose_gain", "eigen_match_gain"]
__version__ = "0.1.0"
