"""The N-DOF matrix route (chapter 4, 5.1.7): closed-loop matrices by linear algebra on the laws
(:mod:`~hybrid_opt.models.ndof.route`), the rigid (:mod:`~hybrid_opt.models.ndof.rigid`) and
flexible-joint (:mod:`~hybrid_opt.models.ndof.flexible`) arms declared for it, and their resolution
into families affine in ``k_e`` (:mod:`~hybrid_opt.models.ndof.resolve`).

May import: as :mod:`hybrid_opt.models`.
"""
