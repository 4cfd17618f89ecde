"""One call per question about a loop, continuous or digital: the spectral radius and stability maps
(Theorem 2, :mod:`~hybrid_opt.analysis.stability`), boundaries in ``k_e``, the margins of the
digital loop (:mod:`~hybrid_opt.analysis.margins`) and maps over delay and gain
(:mod:`~hybrid_opt.analysis.delay_maps`).

May import: ``symbolic``, runtime, numerics, models, continuous, digital.
"""
