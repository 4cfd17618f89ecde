"""The continuous switched loop: the one-period map ``A_dis`` (2.28) and the DES
(:mod:`.period_map`), batched and compiled evaluation over grids (:mod:`.kernels`), the
N-DOF batched maps (:mod:`.ndof_rho`) and facts of a stability map (:mod:`.regions`).

May import: ``symbolic``, runtime, numerics, models.
"""
