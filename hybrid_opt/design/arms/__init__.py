"""Moore-Penrose switching gains of the N-DOF arms: rigid (:mod:`.rigid`, chapter 4) and
flexible-joint (:mod:`.flexible`, 5.1.7).

May import: as :mod:`hybrid_opt.design`.
"""
