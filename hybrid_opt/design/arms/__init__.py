"""Moore-Penrose switching gains of the N-DOF arms: rigid (:mod:`~hybrid_opt.design.arms.rigid`,
chapter 4) and flexible-joint (:mod:`~hybrid_opt.design.arms.flexible`, 5.1.7).

May import: as :mod:`hybrid_opt.design`.
"""
