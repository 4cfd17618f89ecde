"""The hybrid loop as numbers: a model resolved at a preset and parameters.

The SymPy -> CasADi bridge (:mod:`~hybrid_opt.models.bridge`), the resolved loop every algorithm
takes (:mod:`~hybrid_opt.models.loop`), the validation of ``delta``, ``n``, ``k_e``
(:mod:`~hybrid_opt.models.inputs`), the N-DOF matrix route (:mod:`~hybrid_opt.models.ndof`), arms
from a URDF (:mod:`~hybrid_opt.models.robots`) and python-control state-space objects
(:mod:`~hybrid_opt.models.interop`).

May import: ``symbolic``, :mod:`hybrid_opt.runtime`, :mod:`hybrid_opt.numerics`.
"""
