"""Numerical primitives with no model knowledge: the differentiable matrix exponential
(:mod:`.expm`), closed-form spectral radii of small matrices (:mod:`.spectral`) and the
compiled QR kernel for stacks of spectral radii (:mod:`.rho_kernel`).

May import: :mod:`hybrid_opt.runtime`; of ``symbolic`` only its error base class.
"""
