"""The continuous switched loop: the one-period map ``A_dis`` (2.28) and the DES
(:mod:`~hybrid_opt.continuous.period_map`), batched and compiled evaluation over grids
(:mod:`~hybrid_opt.continuous.kernels`), the N-DOF batched maps
(:mod:`~hybrid_opt.continuous.ndof_rho`) and facts of a stability map
(:mod:`~hybrid_opt.continuous.regions`).

May import: ``symbolic``, runtime, numerics, models.
"""
