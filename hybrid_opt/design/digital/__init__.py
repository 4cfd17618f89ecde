"""Designs on the digital loop's lifted map ``Phi``: Moore-Penrose ``K_h``
(:mod:`hybrid_opt.design.digital.moore_penrose`), optimal ``gamma(n)``
(:mod:`hybrid_opt.design.digital.gamma`), ``K_pa`` (:mod:`hybrid_opt.design.digital.kpa`)
and the widest stable ``k_e`` range (:mod:`hybrid_opt.design.digital.robust`), each
beside the continuous design applied to ``Phi``; the arms' Moore-Penrose ``K_h``
(``rigid-ndof-linear``, ``flexible-ndof-linear``: :mod:`hybrid_opt.design.digital.arm_gain`).

May import: as :mod:`hybrid_opt.design`.
"""
