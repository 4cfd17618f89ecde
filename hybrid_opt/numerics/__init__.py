"""Numerical primitives with no model knowledge: the differentiable matrix exponential
(:mod:`~hybrid_opt.numerics.expm`), closed-form spectral radii of small matrices
(:mod:`~hybrid_opt.numerics.spectral`) and the compiled QR kernel for stacks of spectral radii
(:mod:`~hybrid_opt.numerics.rho_kernel`).

May import: :mod:`hybrid_opt.runtime`; of ``symbolic`` only its error base class.
"""
