"""Every C generator, one place: the online reset ``u_h + u_p`` (:mod:`.reset_c`) and the
reset of any design result (:mod:`.design_reset`), the ``k_e`` estimator
(:mod:`.estimator`) and the scheduled reset step (:mod:`.scheduled`).

May import: everything up to :mod:`hybrid_opt.adaptive` (what it exports).
"""
