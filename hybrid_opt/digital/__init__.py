"""The digital loop as a model of the controller, below both the analysis and the simulator.

The control laws of a :class:`symbolic.model.ModelSpec` as CasADi functions
(:mod:`~hybrid_opt.digital.laws`), the per-sample step of the sampled, delayed loop
(:mod:`~hybrid_opt.digital.steps`), its exact zero-order-hold discretisation
(:mod:`~hybrid_opt.digital.discretise`) and the fixed-step integrators
(:mod:`~hybrid_opt.digital.integrators`).  The lifted period map (:mod:`hybrid_opt.digital.lifted`)
is the Jacobian of the same step the simulator (:mod:`hybrid_opt.simulate`) runs, so one definition
serves both (docs/architecture.rst, Numerics).

May import: ``symbolic``, runtime, numerics, models, continuous.
"""
