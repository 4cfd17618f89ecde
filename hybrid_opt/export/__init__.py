"""Every C generator, one place: the online reset ``u_h + u_p`` (:mod:`~hybrid_opt.export.reset_c`)
and the reset of any design result (:mod:`~hybrid_opt.export.design_reset`), the ``k_e`` estimator
(:mod:`~hybrid_opt.export.estimator`) and the scheduled reset step
(:mod:`~hybrid_opt.export.scheduled`).

May import: everything up to :mod:`hybrid_opt.adaptive` (what it exports).
"""
