"""Matrix entries exactly as printed in the thesis, for entry-by-entry comparison.

``PRINTED`` is the concatenation of the per-chapter lists ``CH2`` ... ``CH6``.  Every entry of
every transcribed matrix is present (zeros and ones too); named scalars (``s11``, ``A_a1``,
``S_11``, ...) appear once, under their thesis label, at their full-matrix position.  The
expressions are transcribed as printed, errors included: they are check data, never numbers.

Every ``printed`` string parses with both commutative and noncommutative symbol tables::

    import sympy
    from symbolic.printed import PRINTED

    names = {"m", "M", "M_theta", "M_d", "D_theta", "K_theta", "K_p", "K_d", "k_e", "K_e",
             "K_m", "K_T", "K_S", "K_c", "D_c", "B", "B_d", "B_theta", "n", "D_m", "I"}
    for commutative in (True, False):
        table = {s: sympy.Symbol(s, commutative=commutative) for s in names}
        for e in PRINTED:
            sympy.sympify(e.printed, locals=table)
"""

from symbolic.printed.ch2 import CH2
from symbolic.printed.ch3 import CH3
from symbolic.printed.ch4 import CH4
from symbolic.printed.ch5 import CH5
from symbolic.printed.ch6 import CH6
from symbolic.printed.entry import PrintedEntry

PRINTED: list[PrintedEntry] = [*CH2, *CH3, *CH4, *CH5, *CH6]

__all__ = ["CH2", "CH3", "CH4", "CH5", "CH6", "PRINTED", "PrintedEntry"]
