"""The digital loop as a model of the controller, below both the analysis and the simulator.

The control laws of a :class:`symbolic.model.ModelSpec` as CasADi functions
(:mod:`.laws`), the per-sample step of the sampled, delayed loop (:mod:`.steps`), its
exact zero-order-hold discretisation (:mod:`.discretise`) and the fixed-step integrators
(:mod:`.integrators`).  The lifted period map (:mod:`hybrid_opt.digital.lifted`) is the Jacobian
of the same step the simulator (:mod:`hybrid_opt.simulate`) runs, so one definition
serves both (docs/architecture.rst, Numerics).

May import: ``symbolic``, runtime, numerics, models, continuous.
"""
