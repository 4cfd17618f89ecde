"""hybrid-opt: derive, analyse and tune hybrid impedance/admittance controllers.

The symbolic models live in :mod:`symbolic`; this package holds the numerics (CasADi
matrix exponential, one-period map, stability), the simulator, the gain design, the
figures, the report and the command line.  One function per task is exported here.
"""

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

__all__ = ["HybridOptError", "mode_stability", "numeric_model", "resolve", "simulate",
           "spectral_radius", "stability_map", "boundary", "analyse_point", "max_real_part",
           "moore_penrose_gain", "switch_gain", "eigen_match_gain", "optimal_gamma",
           "bounded_gain", "lyapunov_certificate", "montecarlo_robustness", "optimal_kpa",
           "reset_kernels", "export_reset_c", "robust_range", "robust_minimax", "Loop", "loop",
           "lifted_map", "margins", "design_schedule", "mujoco_run"]
__version__ = "0.1.0"
