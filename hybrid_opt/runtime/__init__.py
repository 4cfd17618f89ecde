"""Runtime services with no model knowledge: the per-user cache, C code generation and
loading, the executors (serial, process pool, Dask), progress bars and JSON helpers.

May import: nothing of ``hybrid_opt`` outside this package; of ``symbolic`` only its
error base class (:mod:`symbolic.errors`).
"""
