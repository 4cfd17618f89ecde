"""``hybrid-opt reproduce``: the report (:mod:`.build`), its studies (:mod:`.studies`,
:mod:`.digital_loop`, :mod:`.digital_designs`, :mod:`.adaptive`), its rendering as HTML and
Markdown (:mod:`.html`), the errata ledger cache (:mod:`.ledger`) and the chapter
notebooks' display helpers (:mod:`.notebook`).

May import: everything but :mod:`hybrid_opt.cli`.
"""
