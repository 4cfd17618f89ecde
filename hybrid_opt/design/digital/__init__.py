"""Designs on the digital loop's lifted map ``Phi``: Moore-Penrose ``K_h``
(:mod:`.moore_penrose`), optimal ``gamma(n)`` (:mod:`.gamma`), ``K_pa`` (:mod:`.kpa`) and
the widest stable ``k_e`` range (:mod:`.robust`), each beside the continuous design
applied to ``Phi``.

May import: as :mod:`hybrid_opt.design`.
"""
