"""Adaptive hybrid control: the online ``k_e`` estimator (:mod:`.estimator`), stiffness
profiles (:mod:`.profile`), the gain schedule over ``k_e`` with its certificate or dwell
time (:mod:`.schedule`, :mod:`.switching`), the choice of each cell's gains on the sampled
loop (:mod:`.tune`), the per-sample scheduled step (:mod:`.step`) and scenario runs
(:mod:`.runner`), the comparison against fixed gains (:mod:`.compare`), the scenario
library (:mod:`.scenarios`) and the estimator study (:mod:`.estimator_study`).

May import: everything up to :mod:`hybrid_opt.design` (the gains it tabulates).
"""
