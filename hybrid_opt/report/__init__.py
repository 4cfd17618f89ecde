"""``hybrid-opt reproduce``: the report (:mod:`hybrid_opt.report.build`), its studies
(:mod:`hybrid_opt.report.studies`, :mod:`hybrid_opt.report.digital_loop`,
:mod:`hybrid_opt.report.digital_designs`, :mod:`hybrid_opt.report.adaptive`,
:mod:`hybrid_opt.report.arms_digital`: the Panda as it runs), its
rendering as HTML and Markdown (:mod:`hybrid_opt.report.html`), the errata ledger cache
(:mod:`hybrid_opt.report.ledger`) and the chapter notebooks' display helpers
(:mod:`hybrid_opt.report.notebook`).

May import: everything but :mod:`hybrid_opt.cli`.
"""
