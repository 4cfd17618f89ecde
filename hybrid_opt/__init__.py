"""hybrid-opt: derive, analyse and tune hybrid impedance/admittance controllers.

The symbolic models live in :mod:`symbolic`; this package holds the numerics (CasADi
matrix exponential, one-period map, stability), the simulator, the gain design, the
figures, the report and the command line.  One function per task is exported here.

The names are imported on first use (PEP 562), so that ``import hybrid_opt`` and the
command line's ``--help`` stay fast: CasADi, SymPy, SciPy and matplotlib load only when a
computation needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: public name -> the module that defines it
_EXPORTS = {
    "HybridOptError": "symbolic.errors",
    "mode_stability": "symbolic.numeric",
    "numeric_model": "symbolic.numeric",
    "resolve": "symbolic.numeric",
    "simulate": "hybrid_opt.simulate",  # the callable subpackage itself
    "design_schedule": "hybrid_opt.adaptive.schedule",
    "margins": "hybrid_opt.analysis.margins",
    "analyse_point": "hybrid_opt.analysis.stability",
    "boundary": "hybrid_opt.analysis.stability",
    "max_real_part": "hybrid_opt.analysis.stability",
    "spectral_radius": "hybrid_opt.analysis.stability",
    "stability_map": "hybrid_opt.analysis.stability",
    "lifted_map": "hybrid_opt.digital.lifted",
    "export_reset_c": "hybrid_opt.export.reset_c",
    "Loop": "hybrid_opt.models.loop",
    "loop": "hybrid_opt.models.loop",
    "mujoco_run": "hybrid_opt.validate",
    **{name: "hybrid_opt.design" for name in (
        "bounded_gain", "eigen_match_gain", "lyapunov_certificate", "montecarlo_robustness",
        "moore_penrose_gain", "optimal_gamma", "optimal_kpa", "reset_kernels",
        "robust_minimax", "robust_range", "switch_gain")},
}

__all__ = ["HybridOptError", "mode_stability", "numeric_model", "resolve", "simulate",
           "spectral_radius", "stability_map", "boundary", "analyse_point", "max_real_part",
           "moore_penrose_gain", "switch_gain", "eigen_match_gain", "optimal_gamma",
           "bounded_gain", "lyapunov_certificate", "montecarlo_robustness", "optimal_kpa",
           "reset_kernels", "export_reset_c", "robust_range", "robust_minimax", "Loop", "loop",
           "lifted_map", "margins", "design_schedule", "mujoco_run"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """Import a public name on first use and keep it (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hybrid_opt' has no attribute {name!r}")
    mod = importlib.import_module(module)
    value = mod if module == "hybrid_opt." + name else getattr(mod, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # the same names for type checkers and the import-graph test
    from hybrid_opt import simulate
    from hybrid_opt.adaptive.schedule import design_schedule
    from hybrid_opt.analysis.margins import margins
    from hybrid_opt.analysis.stability import (
        analyse_point,
        boundary,
        max_real_part,
        spectral_radius,
        stability_map,
    )
    from hybrid_opt.design import (
        bounded_gain,
        eigen_match_gain,
        lyapunov_certificate,
        montecarlo_robustness,
        moore_penrose_gain,
        optimal_gamma,
        optimal_kpa,
        reset_kernels,
        robust_minimax,
        robust_range,
        switch_gain,
    )
    from hybrid_opt.digital.lifted import lifted_map
    from hybrid_opt.export.reset_c import export_reset_c
    from hybrid_opt.models.loop import Loop, loop
    from hybrid_opt.validate import mujoco_run
    from symbolic.errors import HybridOptError
    from symbolic.numeric import mode_stability, numeric_model, resolve
