"""The hybrid loop as numbers: a model resolved at a preset and parameters.

The SymPy -> CasADi bridge (:mod:`.bridge`), the resolved loop every algorithm takes
(:mod:`.loop`), the validation of ``delta``, ``n``, ``k_e`` (:mod:`.inputs`), the N-DOF
matrix route (:mod:`.ndof`), arms from a URDF (:mod:`.robots`) and python-control
state-space objects (:mod:`.interop`).

May import: ``symbolic``, :mod:`hybrid_opt.runtime`, :mod:`hybrid_opt.numerics`.
"""
