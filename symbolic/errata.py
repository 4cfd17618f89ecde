"""The errata ledger: every printed matrix entry against the derivation.

For each :class:`~symbolic.printed.PrintedEntry` the printed expression is read with
the chapter's notation (``M`` is the mass ``m`` in chapters 3 and 5, ``B_d`` is
``B_theta``, ``K_c`` is (5.16), ``D_c = D_theta``; an undefined ``M_d`` in chapters 2,
3 and 5 is the admittance inertia ``M_theta``) and compared with the derived entry at
``m_hat = m`` (the thesis has no model error in its matrices):

* 1-DOF models: exact symbolic comparison (``cancel`` of the difference);
* N-DOF models (block formulas over noncommuting matrices): the printed block and the
  derived block evaluated exactly at random rational symmetric positive-definite
  matrices for N = 1, 2, 3 — a nonzero difference anywhere is a proof that they differ.

Every entry where printed and derived differ needs a verdict (``thesis-typo`` or
``ocr-artefact``) with the reason we know which side is right; those live in
:data:`symbolic.errata_reasons.REASONS`. An entry that differs without a recorded
reason is reported as ``unexplained`` so that it cannot slip through.
"""

from __future__ import annotations

import random
from dataclasses import asdict, dataclass
from functools import cache

import sympy as sp

from .engine import derive, is_zero
from .errata_reasons import ALIAS_NOTES, MISSING, REASONS
from .models import get_derived, get_spec
from .models.flexible import K_C
from .numeric import specialise
from .printed import PRINTED, PrintedEntry

NAMES = ["m", "M", "M_theta", "M_d", "D_theta", "K_theta", "K_p", "K_d", "k_e", "K_e", "K_m",
         "K_T", "K_S", "K_c", "D_c", "B", "B_d", "B_theta", "n", "D_m"]


@dataclass(frozen=True)
class LedgerRow:
    """One entry of the errata ledger: a printed matrix entry against the derivation,
    with the verdict (``agrees``, ``thesis-typo``, ``ocr-artefact``, ``unexplained``) and
    the reason.
    """
    model: str
    equation: str
    entry: str
    printed: str
    derived: str
    verdict: str
    reason: str

    def as_dict(self) -> dict:
        """The row as a plain dict (the ``check --json`` entry)."""
        return asdict(self)


def _derived_matrix_name(e: PrintedEntry) -> str:
    if e.matrix == "A_des" and e.model.startswith("flexible"):
        return "A_des_rigid_block" if e.equation == "5.100" else "A_des_passive"
    return e.matrix


def _scalar_table(model_id: str) -> dict[str, sp.Expr]:
    """Printed symbol -> model expression for a 1-DOF model."""
    spec = get_spec(model_id)
    sym = {p.name: p.symbol for p in spec.params}
    table = {name: sp.Symbol(name) for name in NAMES}
    table.update({k: v for k, v in sym.items()})
    table.update({"M": sym["m"], "K_e": sym["k_e"], "M_d": sym["M_theta"]})
    if "B_theta" in sym:
        table.update({"B_d": sym["B_theta"], "K_c": K_C, "D_c": sym["D_theta"]})
    return table


#: names of a printed reset relation (2.22)-(2.23) (an entry with ``col = 0``)
RESET_NAMES = ("e", "edot", "F_i", "Fdot_i", "F_ext", "F_1")


def _reset_form(model_id: str, text: str) -> sp.Expr:
    """A printed reset relation such as (2.22), ``e + (F_i + K_d edot)/K_p``, as a linear
    form in ``e, edot`` at the switch: ``F_i`` from (2.7) (``xddot_0 = 0``), ``F_ext =
    -k_e e`` (2.14), ``eddot = (F_i + F_ext)/m`` (2.5), ``Fdot_i`` its time derivative along
    the impedance phase; ``F_1`` (printed in (2.23)) is read as ``F_i``."""
    t = _scalar_table(model_id)
    e, ed, edd = sp.symbols("e edot eddot")
    m, Mt, Dt, Kt, ke = (t[k] for k in ("m", "M_theta", "D_theta", "K_theta", "k_e"))
    f_ext, fdot_ext = -ke * e, -ke * ed
    f_i = (m / Mt - 1) * f_ext - m / Mt * (Dt * ed + Kt * e)  # (2.7)
    fdot_i = (m / Mt - 1) * fdot_ext - m / Mt * (Dt * edd + Kt * ed)
    names = {"e": e, "edot": ed, "F_i": f_i, "Fdot_i": fdot_i, "F_ext": f_ext, "F_1": f_i}
    form = sp.sympify(text, locals={**t, **names}).xreplace({edd: (f_i + f_ext) / m})
    return sp.expand(form)


def _exact_scalar(model_id: str, e: PrintedEntry) -> tuple[sp.Expr, sp.Expr]:
    derived = get_derived(model_id)
    spec = derived.spec
    mat = derived.matrices[_derived_matrix_name(e)]
    est = {p.symbol: spec.param("m").symbol for p in spec.params if p.name == "m_hat"}
    if e.col == 0:  # a whole row as a relation in the state (2.22)-(2.23)
        x = sp.Matrix(sp.symbols("e edot"))
        d = sp.expand((mat[e.row - 1, :].xreplace(est) @ x)[0, 0])
        return _reset_form(model_id, e.printed), d
    d = sp.cancel(mat[e.row - 1, e.col - 1].xreplace(est))
    printed = sp.sympify(e.printed, locals=_scalar_table(model_id))
    return printed, d


# ---------------------------------------------------------------- N-DOF (block) comparisons
def _random_spd(rng: random.Random, n: int) -> sp.Matrix:
    low = sp.Matrix(n, n, lambda i, j: sp.Rational(rng.randint(-9, 9), rng.randint(1, 7))
                    if j <= i else 0)
    return low * low.T + sp.eye(n) * sp.Rational(rng.randint(1, 9), rng.randint(1, 5))


def _random_values(model_id: str, n: int, seed: int) -> dict[str, sp.Matrix]:
    rng = random.Random(seed)
    spec = get_spec(model_id, n)
    out = {}
    for p in spec.params:
        if p.rule == "real":  # G: any matrix
            out[p.name] = sp.Matrix(n, n, lambda i, j: sp.Rational(rng.randint(-9, 9), 5))
        else:
            out[p.name] = _random_spd(rng, n)
    return out


@cache
def _derived_at(model_id: str, n: int, seed: int):
    spec = get_spec(model_id, n)
    vals = _random_values(model_id, n, seed)
    subs = {}
    for p in spec.params:
        for i in range(n):
            for j in range(n):
                subs[p.symbol[i, j]] = vals[p.name][i, j]
    return vals, derive(specialise(spec, subs)).matrices


def eval_block(expr: sp.Expr, mats: dict[str, sp.Matrix], n: int) -> sp.Matrix:
    """Evaluate a printed block formula (noncommuting symbols) on explicit matrices.

    Parameters
    ----------
    expr : sympy.Expr
        The printed formula, in noncommuting matrix symbols (``I`` the identity).
    mats : dict
        Symbol name -> explicit ``n x n`` matrix.
    n : int
        Matrix size.
    """
    if expr.is_Number:
        return sp.eye(n) * expr
    if expr.is_Symbol:
        if expr.name == "I":
            return sp.eye(n)
        return mats[expr.name]
    if expr.is_Add:
        return sum((eval_block(a, mats, n) for a in expr.args), sp.zeros(n))
    if expr.is_Mul:
        out = sp.eye(n)
        for a in expr.args:  # SymPy keeps noncommutative factors in order
            out = out * eval_block(a, mats, n)
        return out
    if expr.is_Pow and expr.exp.is_Integer:
        base = eval_block(expr.base, mats, n)
        return base ** int(expr.exp)
    raise ValueError(f"cannot evaluate block expression {expr}")


def _block_table() -> dict[str, sp.Symbol]:
    return {name: sp.Symbol(name, commutative=False) for name in NAMES + ["I"]}


def _block_compare(e: PrintedEntry) -> tuple[bool, str]:
    """(agree, derived block as text at N = 1) for a chapter-4 entry."""
    printed = sp.sympify(e.printed, locals=_block_table())
    agree = True
    points = ((1, 1), (2, 2), (3, 3)) if e.model == "rigid-ndof-linear" else ((1, 1), (2, 2))
    for n, seed in points:
        vals, mats = _derived_at(e.model, n, seed)
        local = dict(vals)
        if e.model == "rigid-ndof-linear":
            local["M_d"] = vals["M_theta"]  # the undefined M_d of (4.3), (4.8)
        blk = mats[e.matrix][(e.row - 1) * n:e.row * n, (e.col - 1) * n:e.col * n]
        if eval_block(printed, local, n) != blk:
            agree = False
            break
    d1 = get_derived(e.model, 1).matrices[e.matrix][e.row - 1, e.col - 1]
    return agree, str(sp.simplify(d1)) + "  (N = 1; entries _11)"


# ---------------------------------------------------------------- the ledger
def _verdict(e: PrintedEntry, agree: bool) -> tuple[str, str]:
    key = (e.model, e.equation, e.entry)
    if agree:
        return "agrees", ALIAS_NOTES.get(key, "printed equals derived")
    if key in REASONS:
        return REASONS[key]
    return "unexplained", "printed and derived differ and no reason is recorded"


@cache
def ledger(models: tuple[str, ...] | None = None) -> tuple[LedgerRow, ...]:
    """The ledger rows for ``models`` (all models with printed matrices if None)."""
    rows = []
    for e in PRINTED:
        if models and e.model not in models:
            continue
        if e.model.startswith("rigid-ndof"):
            agree, derived = _block_compare(e)
        else:
            printed, d = _exact_scalar(e.model, e)
            agree = is_zero(printed - d)
            derived = str(d)
        verdict, reason = _verdict(e, agree)
        rows.append(LedgerRow(e.model, e.equation, e.entry, e.printed, derived, verdict, reason))
    for (model, eq, entry), (matrix, r, c, verdict, reason) in MISSING.items():
        if not models or model in models:
            derived = str(get_derived(model).matrices[matrix][r - 1, c - 1])
            row = LedgerRow(model, eq, entry, "(not printed)", derived, verdict, reason)
            # beside the printed rows of the same equation
            last = max((i for i, x in enumerate(rows) if (x.model, x.equation) == (model, eq)),
                       default=len(rows) - 1)
            rows.insert(last + 1, row)
    return tuple(rows)


def counts(rows) -> dict[str, int]:
    """Number of ledger rows per verdict."""
    out: dict[str, int] = {}
    for r in rows:
        out[r.verdict] = out.get(r.verdict, 0) + 1
    return out
