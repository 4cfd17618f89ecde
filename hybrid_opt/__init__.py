"""hybrid-opt: derive, analyse and tune hybrid impedance/admittance controllers.

The symbolic models live in :mod:`symbolic`; this package holds the numerics (CasADi
matrix exponential, code generation) and the command line.
"""

from symbolic.errors import HybridOptError
from symbolic.numeric import mode_stability, numeric_model, resolve

from . import simulate  # the subpackage, callable as hybrid_opt.simulate(model, ...)

__all__ = ["HybridOptError", "mode_stability", "numeric_model", "resolve", "simulate"]
__version__ = "0.1.0"
