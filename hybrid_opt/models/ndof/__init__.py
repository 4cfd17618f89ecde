"""The N-DOF matrix route (chapter 4, 5.1.7): closed-loop matrices by linear algebra on the
laws (:mod:`.route`), the rigid (:mod:`.rigid`) and flexible-joint (:mod:`.flexible`)
arms declared for it, and their resolution into families affine in ``k_e``
(:mod:`.resolve`).

May import: as :mod:`hybrid_opt.models`.
"""
