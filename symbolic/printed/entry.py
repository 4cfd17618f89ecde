"""The record type for one printed matrix entry of the thesis."""

from dataclasses import dataclass


@dataclass(frozen=True)
class PrintedEntry:
    """One entry of a closed-loop matrix exactly as the thesis prints it.

    ``row`` and ``col`` are 1-based positions in the full matrix in the thesis's state order
    (for the N-DOF models of chapter 4: 1-based N x N block positions).  ``printed`` is the
    printed expression in SymPy syntax, transcribed as printed (errors included); it is check
    data and is never used for numbers.
    """

    model: str
    """Model id, e.g. ``"flexible-1dof-pd"``."""
    equation: str
    """Thesis equation number where the expression is printed, e.g. ``"5.53"``."""
    entry: str
    """The thesis's own name for the scalar (``"s21"``, ``"A_a1"``), else ``"A_i[4,3]"``."""
    matrix: str
    """Which derived matrix it sits in: ``"A_i"``, ``"A_a"``, ``"S_ai"``, ``"B_des"``, ..."""
    row: int
    """1-based row (block row for N-DOF models)."""
    col: int
    """1-based column (block column for N-DOF models); 1 for vectors and scalars."""
    printed: str
    """The printed expression in SymPy syntax; ``"0"``, ``"1"`` and ``"I"`` are allowed."""
    note: str = ""
    """Anything odd about how the entry is printed."""
