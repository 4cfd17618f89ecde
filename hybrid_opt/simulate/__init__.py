"""Time simulation of the actual impedance, admittance and hybrid control laws.

:func:`simulate` runs a controller on a model's plant (docs/architecture.rst, Conventions, thesis
2.8, 3.4,
5.1.6, chapter 6), continuously (laws inside the integrator, ``sample_time=0``) or
sampled with zero-order hold (default 1 ms), and returns a :class:`SimulationResult`.

The package itself is callable, ``hybrid_opt.simulate(model, ...)`` is
:func:`simulate`, so that the function and the subpackage share one name without
shadowing each other (``import hybrid_opt.simulate as sim`` still gives the package).

May import: ``symbolic``, runtime, numerics, models, continuous, digital, analysis.
"""

import sys
import types

from hybrid_opt.digital.laws import SUPPORTED, UnsupportedModelError, model_laws
from hybrid_opt.simulate.api import simulate
from hybrid_opt.simulate.options import Options, SimulationDivergedError, SimulationInputError
from hybrid_opt.simulate.result import SimulationResult

__all__ = [
    "SUPPORTED",
    "Options",
    "SimulationDivergedError",
    "SimulationInputError",
    "SimulationResult",
    "UnsupportedModelError",
    "model_laws",
    "simulate",
]


class _CallableModule(types.ModuleType):
    """This package, callable as :func:`simulate`."""

    def __call__(self, *args, **kwargs) -> SimulationResult:
        return simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
