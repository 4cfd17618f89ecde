"""Adaptive hybrid control: the online ``k_e`` estimator
(:mod:`hybrid_opt.adaptive.estimator`), stiffness profiles
(:mod:`hybrid_opt.adaptive.profile`), the gain schedule over ``k_e`` with its certificate
or dwell time (:mod:`hybrid_opt.adaptive.schedule`,
:mod:`hybrid_opt.adaptive.switching`), the choice of each cell's gains on the sampled loop
(:mod:`hybrid_opt.adaptive.tune`), the per-sample scheduled step
(:mod:`hybrid_opt.adaptive.step`) and scenario runs (:mod:`hybrid_opt.adaptive.runner`),
the comparison against fixed gains (:mod:`hybrid_opt.adaptive.compare`), the scenario
library (:mod:`hybrid_opt.adaptive.scenarios`) and the estimator study
(:mod:`hybrid_opt.adaptive.estimator_study`).

May import: everything up to :mod:`hybrid_opt.design` (the gains it tabulates).
"""
