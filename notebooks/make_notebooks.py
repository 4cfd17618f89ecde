"""Write the chapter notebooks (ch2 ... ch6) of hybrid-opt with nbformat.

The notebooks are generated, so that they can be reviewed as Python: edit this file and
run ``python notebooks/make_notebooks.py``; the ``.ipynb`` files are written next to it
without outputs or execution counts (``tests/test_notebooks.py`` executes them and checks
that they are what this script writes).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent


def md(text: str):
    return new_markdown_cell(textwrap.dedent(text).strip())


def code(text: str):
    return new_code_cell(textwrap.dedent(text).strip())


# ------------------------------------------------------------------ cells every notebook has
SETUP = """
    import numpy as np  # noqa: F401 (not every chapter uses it)
    import sympy as sp
    from IPython.display import Markdown, display

    from symbolic.errata import counts, ledger
    from symbolic.models import get_derived, get_spec
    from symbolic.numeric import mode_stability, numeric_model

    sp.init_printing(use_latex="mathjax")  # LaTeX for the notebook, no PNG rendering
"""

TABLE_HELPERS = r'''
    def md_table(header, rows):
        """Display rows as a Markdown table (pandas is not installed)."""
        def cell(v):
            return str(v).replace("|", "\\|").replace("\n", " ")
        lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
        lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
        display(Markdown("\n".join(lines)))


    def tt(s):  # code span
        return f"`{s}`"


    def txt(s):  # plain text with Markdown's emphasis characters escaped
        return str(s).replace("*", "\\*").replace("_", "\\_")
'''

SPEC_HELPERS = '''
    def show_params(spec):
        md_table(["name", "symbol", "unit", "rule", "description", "default"],
                 [(tt(p.name), f"${sp.latex(p.symbol)}$", p.unit, p.rule, txt(p.description),
                   "derived" if p.default is None else p.default) for p in spec.params])


    def show_declaration(spec):
        """Plant, laws, reference ODE, environment, states and reset of a ModelSpec."""
        display(Markdown("**Equations of motion** (`expr = 0`)"))
        for eq in spec.eom:
            display(sp.Eq(eq, 0))
        for law in (spec.impedance, spec.admittance):
            display(Markdown(f"**{law.name} law**"))
            for u, expr in zip(spec.control, law.expr, strict=True):
                display(sp.Eq(u, expr))
        display(Markdown("**reference: admittance ODE**"))
        for c, acc in zip(spec.reference.coords, spec.reference.accel, strict=True):
            display(sp.Eq(c.acc, acc))
        for k, v in spec.aux.items():
            display(sp.Eq(k, v))
        env = spec.environment
        if env is None:
            display(Markdown("**environment:** `F_ext` is a measured input"))
        else:
            display(Markdown("**environment**"))
            for f, v in zip(spec.f_ext, env if isinstance(env, list) else [env], strict=True):
                display(sp.Eq(f, v))
        for mode, states in (("impedance", spec.states_i), ("admittance", spec.states_a)):
            display(Markdown(f"**{mode} states**"))
            display(sp.Eq(sp.Matrix([s for s, _ in states]), sp.Matrix([d for _, d in states]),
                          evaluate=False))
        print("reset continuity:", spec.reset.conditions, "  free reset input:", spec.reset.free)
'''

MATRIX_HELPER = '''
    def show_matrices(derived, simplify=True):
        print(f"{derived.id}: states {derived.states}; exact (not a linearisation): "
              f"{derived.exact}")
        for name, mat in derived.matrices.items():
            display(Markdown(f"**{name}**"))
            display(sp.simplify(mat) if simplify else mat)
'''

LEDGER_HELPER = '''
    def show_ledger(models):
        """Summary per printed equation, then every row where printed and derived differ."""
        rows = ledger(tuple(models))
        per_eq = {}
        for r in rows:
            per_eq.setdefault((r.model, r.equation), []).append(r.verdict)
        md_table(["model", "equation", "entries", "agree", "differ"],
                 [(m, f"({eq})", len(v), v.count("agrees"), len(v) - v.count("agrees"))
                  for (m, eq), v in per_eq.items()])
        differ = [r for r in rows if r.verdict != "agrees"]
        display(Markdown(f"**{len(differ)} entries where printed and derived differ**"))
        md_table(["model", "eq.", "entry", "printed", "derived", "verdict", "reason"],
                 [(r.model, f"({r.equation})", tt(r.entry), tt(r.printed), tt(r.derived),
                   r.verdict, txt(r.reason)) for r in differ])
        return rows
'''

STABILITY_HELPER = '''
    def stability_table(cases):
        """cases: (label, mats); one row per mode with mode_stability's verdict."""
        out = []
        for label, mats in cases:
            for mode, s in mode_stability(mats).items():
                re, im = s["slowest_eigenvalue"]
                out.append((label, mode, s["stable"], f"{s['max_real_part']:.4g}",
                            f"{re:.4g} {im:+.4g}j"))
        md_table(["case", "mode", "Hurwitz", "max Re(eig)", "slowest eigenvalue"], out)
'''


def ledger_cells(chapter: int) -> list:
    return [
        md(
            f"""
            ## Check against the thesis: the errata ledger

            Every matrix entry the thesis prints for the chapter-{chapter} models, compared
            with the derivation (`symbolic.errata.ledger`). Each entry where they differ
            carries a verdict (`thesis-typo`, `ocr-artefact`) and the reason we know which side
            is right; `unexplained` would mean a difference nobody has accounted for.
            """
        ),
        code("rows = show_ledger(MODELS)"),
        code(
            """
            for model in MODELS:
                print(f"{model:24s}", counts([r for r in rows if r.model == model]))
            total = counts(rows)
            print(f"{'all':24s}", total)
            assert "unexplained" not in total, total
            """
        ),
    ]


def common(models: tuple[str, ...]) -> list:
    """Fresh setup and helper cells, then the chapter's model ids as ``MODELS``."""
    helpers = [SETUP, TABLE_HELPERS, SPEC_HELPERS, MATRIX_HELPER, LEDGER_HELPER,
               STABILITY_HELPER]
    intro = md("Setup and display helpers (the same cells in every chapter notebook).")
    return [intro] + [code(h) for h in helpers] + [code(f"MODELS = {models!r}")]


# ------------------------------------------------------------------ one figure per chapter
FIGURE_ENV = """
    import os
    import tempfile

    # The figures simulate through CasADi: use its virtual machine, no C compile (a VM
    # without a compiler, and no compile time during the notebook tests).
    os.environ["HYBRID_OPT_NO_COMPILE"] = "1"
    # PNGs go to a temporary folder, so running the notebook leaves no files in the repo.
    FIG_DIR = tempfile.mkdtemp()
"""


def figure_cells(module: str, number: str, intro: str) -> list:
    """Reproduce Figure ``number`` through ``hybrid_opt.figures.<module>`` (fast grid)."""
    png = f"fig-{number}.png"
    return [
        md(intro),
        code(FIGURE_ENV),
        code(
            f"""
            from IPython.display import Image

            from hybrid_opt.figures.{module} import FIGURES

            r = FIGURES["{number}"](os.path.join(FIG_DIR, "{png}"), fast=True)
            display(Image(os.path.join(FIG_DIR, "{png}")))
            print(r["caption"])
            """
        ),
    ]


def chapter_figures_cells(chapter: str, shown: str) -> list:
    """Every other figure of ``chapter`` the toolkit covers, through the report's registry."""
    return [
        md(f"""
            ## The chapter's other figures

            Every other Figure {chapter}.x the toolkit reproduces (the same functions as
            `hybrid-opt reproduce --fast`), each with its measured caption: what the thesis
            shows and what the computation shows.
            """),
        code(
            f"""
            from hybrid_opt.report import registries

            reg = registries()
            others = [k for k in reg.ids if k.split(".")[0] == "{chapter}" and k != "{shown}"]
            for k in others:
                if k in reg.unavailable:
                    print(f"Figure {{k}}: {{reg.unavailable[k]}}")
                    continue
                png = os.path.join(FIG_DIR, f"fig-{{k}}.png")
                r = reg.figures[k](png, fast=True)
                display(Image(png))
                print(f"Figure {{k}}. {{r['caption']}}")
            assert others, "no other figures registered for chapter {chapter}"
            """
        ),
    ]


# ------------------------------------------------------------------ chapter 2
def ch2() -> list:
    return [
        md(
            """
            # Chapter 2 — rigid 1-DOF mass: hybrid impedance / admittance (`rigid-1dof`)

            Sections of the thesis reproduced here:

            * **2.1 Problem statement** — plant $m\\ddot x = F + F_{ext}$ (2.1), desired
              impedance $M_\\theta \\ddot e + D_\\theta \\dot e + K_\\theta e = F_{ext}$ (2.2)
              with $e = x - x_0$ (2.3);
            * **2.2 Impedance control** — the law $F_i$ (2.7);
            * **2.3 Admittance control** — the position loop $F_a$ (2.9) tracking the
              admittance reference (2.10);
            * **2.5 Hybrid framework** — spring environment (2.14), constant $x_0$ (2.15),
              states (2.17), (2.19)-(2.20), $A_i$ (2.18), $A_a$ (2.21), the reset
              $X_a = S_{ai} X_i$ from continuity of $F$ and $\\dot F$ (2.22)-(2.25), and
              $S_{ia}$ (2.26);
            * **2.7 Stability of the nominal plant** — the parameters (2.33).

            The matrices are derived from the declaration below by `symbolic` (nothing is
            typed in from the thesis), then checked against the printed entries.
            """
        ),
        *common(("rigid-1dof",)),
        md(
            """
            ## The declaration

            The controller's mass estimate is `m_hat` (the model error of 2.8, preset 2.34);
            everywhere else `m_hat = m`.
            """
        ),
        code('spec = get_spec("rigid-1dof")\nshow_params(spec)'),
        code("show_declaration(spec)"),
        md("## The derived matrices"),
        code('d = get_derived("rigid-1dof")\nshow_matrices(d)'),
        md("With the exact mass estimate, $A_i$ is the desired impedance (2.18):"),
        code(
            """
            P = {p.name: p.symbol for p in spec.params}
            display(sp.simplify(d.matrices["A_i"].subs(P["m_hat"], P["m"])))
            """
        ),
        *ledger_cells(2),
        md(
            """
            ## Numbers at preset (2.33), $k_e = 100$ N/m

            An independent check: $A_i$ and row 2 of $A_a$ written here from (2.18) and
            (2.21) with the (2.33) values, against the derived matrices evaluated there.
            """
        ),
        code(
            """
            values, _, mats = numeric_model("rigid-1dof", preset="2.33", overrides={"k_e": 100})
            m, K_p, M_theta, K_theta, k_e = 1.0, 1e6, 1.0, 100.0, 100.0  # (2.33)
            K_d, D_theta = 1.4 * np.sqrt(K_p * m), 1.4 * np.sqrt(K_theta * M_theta)
            A_i = np.array([[0, 1], [-(K_theta + k_e) / M_theta, -D_theta / M_theta]])
            assert np.allclose(A_i, [[0, 1], [-200, -14]])
            assert np.allclose(mats["A_i"], A_i)
            assert np.allclose(mats["A_a"][1], [-(K_p + k_e) / m, -K_d / m, K_p / m, 0])
            mats["A_i"]
            """
        ),
        md(
            """
            Each mode on its own (not the switched system: that is the DES of 2.6): the
            impedance eigenvalues are the roots of $M_\\theta s^2 + D_\\theta s + K_\\theta +
            k_e$.
            """
        ),
        code(
            """
            st = mode_stability(mats)
            stability_table([("2.33, k_e = 100", mats)])
            roots = np.roots([M_theta, D_theta, K_theta + k_e])
            eig = np.array([complex(*v) for v in st["impedance"]["eigenvalues"]])
            assert np.allclose(np.sort_complex(eig), np.sort_complex(roots))
            assert st["impedance"]["stable"] and st["admittance"]["stable"]
            """
        ),
        *figure_cells("stability_figures", "2.3", """
            ## Figure 2.3

            The stability boundaries $\\rho(A_{dis}) = 1$ (2.28) of the switched system in
            the $(n, k_e)$ plane, through `hybrid_opt.figures.stability_figures` on the
            coarse (`fast=True`) grid.
            """),
        *chapter_figures_cells("2", "2.3"),
    ]


# ------------------------------------------------------------------ chapter 3
CH3_MODELS = ("rigid-1dof-convex", "rigid-1dof-pd", "rigid-1dof-measured")


def declarations_and_matrices() -> list:
    """Cells showing every model's declaration, then its derived matrices (chapters 3, 5)."""
    return [
            code(
                """
                for model in MODELS:
                    display(Markdown(f"### `{model}`"))
                    show_declaration(get_spec(model))
                """
            ),
            md("## The derived matrices"),
            code(
                """
                derived = {model: get_derived(model) for model in MODELS}
                for model, d in derived.items():
                    display(Markdown(f"### `{model}`"))
                    show_matrices(d)
                """
            ),
    ]


def ch3() -> list:
    return [
        md(
            """
            # Chapter 3 — preliminary work on the rigid 1-DOF plant

            Models (same plant (2.1), impedance law (2.7), spring (2.14) as chapter 2):

            * **3.2 Comparison of additive control** (`rigid-1dof-convex`) — the convex
              combination $F = nF_a + (1-n)F_i$ (3.20), one LTI system
              $\\dot X = AX$ (3.21)-(3.25);
            * **3.5 Change of switching conditions** (`rigid-1dof-pd`) — PD admittance
              (3.28); $A_i$ (3.33), $A_a$ (3.36), $S_{ia}$ (3.37); only $F$ is made
              continuous (3.39), so the reset is $X_a = S_{ai}X_i + B_{ai}\\dot e_d$
              (3.40)-(3.44) with $\\dot e_d$ left free; $B_{dis}$ (3.47), the desired
              behaviour $A_{des}$ (3.51);
            * **3.6 Linear separation of the external force** (`rigid-1dof-measured`) —
              $F_{ext}$ a measured input: $B_i$ (3.61)-(3.64), $B_a$ (3.65)-(3.68),
              $X_a = S_{ai}X_i + K_{ai}F_{ext} + B_{ai}\\dot e_d$ (3.75)-(3.80),
              $A_{des}$, $B_{des}$ (3.83)-(3.84).
            """
        ),
        *common(CH3_MODELS),
        md(
            """
            ## The declarations

            Parameters are those of chapter 2 (the convex model adds `n`); only the laws,
            the environment and the reset differ.
            """
        ),
        code('show_params(get_spec("rigid-1dof-convex"))'),
        *declarations_and_matrices(),
        *ledger_cells(3),
        md(
            """
            ## $B_{ai}$ lies in the null space of $S_{ia}$

            The remark after (3.47): $B_{dis} = S_{ia}e^{A_a n\\delta}B_{ai}$ vanishes at
            $n = 0$ because $S_{ia}B_{ai} = 0$ — the free $\\dot e_d$ only enters the
            reference states, which $S_{ia}$ drops.
            """
        ),
        code(
            """
            for model in ("rigid-1dof-pd", "rigid-1dof-measured"):
                mats = derived[model].matrices
                product = sp.simplify(mats["S_ia"] * mats["B_ai"])
                print(model, "S_ia B_ai =", product.T, " B_ai =", sp.simplify(mats["B_ai"]).T)
                assert product == sp.zeros(2, 1)
            """
        ),
        md(
            """
            ## Is the convex combination Hurwitz?

            At preset (2.33), $n = 0.5$, $k_e = 100$ N/m, then a sweep of $k_e$ and $n$ (the
            plane of Figure 3.1).
            """
        ),
        code(
            """
            _, _, mats = numeric_model("rigid-1dof-convex", preset="2.33",
                                       overrides={"n": 0.5, "k_e": 100})
            convex = mode_stability(mats)["convex"]
            stability_table([("2.33, n = 0.5, k_e = 100", mats)])
            assert convex["stable"]
            """
        ),
        code(
            """
            sweep = {}
            for k_e in (1e2, 1e3, 1e4, 1e5, 1e6, 1e7):
                for n in (0.05, 0.5, 0.95):
                    _, _, m_ = numeric_model("rigid-1dof-convex", preset="2.33",
                                             overrides={"n": n, "k_e": k_e})
                    sweep[k_e, n] = mode_stability(m_)["convex"]
            md_table(["k_e [N/m]", "n", "Hurwitz", "max Re(eig)"],
                     [(f"{k:g}", n, s["stable"], f"{s['max_real_part']:.4g}")
                      for (k, n), s in sweep.items()])
            assert sweep[1e4, 0.5]["stable"] and not sweep[1e5, 0.5]["stable"]
            assert not sweep[1e4, 0.05]["stable"] and sweep[1e6, 0.05]["stable"]
            """
        ),
        md(
            """
            At $n = 0.5$ the convex combination is Hurwitz up to $k_e = 10^4$ N/m and
            unstable from $10^5$ N/m on. The boundary is not monotone in $k_e$: with the
            small weight $n = 0.05$ (close to impedance control) it is unstable at
            $10^4$-$10^5$ N/m yet Hurwitz again at $10^6$-$10^7$ N/m.
            """
        ),
        *figure_cells("stability_figures", "3.1", """
            ## Figure 3.1

            Where the convex combination (3.20) is Hurwitz in the $(n, k_e)$ plane, through
            `hybrid_opt.figures.stability_figures` on the coarse (`fast=True`) grid.
            """),
        *chapter_figures_cells("3", "3.1"),
    ]


# ------------------------------------------------------------------ chapter 4
NDOF = ("rigid-ndof-linear", "rigid-ndof-nonlinear")


def ch4() -> list:
    return [
        md(
            """
            # Chapter 4 — N-DOF rigid joint models

            * **4.1 Linear N-DOF** (`rigid-ndof-linear`) — $M\\ddot q + C\\dot q + Gq =
              \\tau + \\tau_{ext}$ (4.1), impedance law (4.3), admittance law and reference
              (4.5)-(4.6), spring (4.10), states $(e, \\dot e, e_d, \\dot e_d)$ in both modes
              (4.16); $A_i$ (4.19), $A_a$ (4.20), $S_{ai}$ (4.23)-(4.28), $S_{ia}$ (4.30);
            * **4.2 Non-linear N-DOF** (`rigid-ndof-nonlinear`) — $M(q)\\ddot q +
              C(q,\\dot q)\\dot q + G(q) = \\tau + \\tau_{ext}$ (4.35), computed-torque
              impedance (4.37) and admittance (4.39) with reference (4.41), spring (4.44),
              errors relative to the solution $r$ of (4.45); $A_i$ (4.49), $A_a$
              (4.52)-(4.56), $S_{ai}$ (4.64), $S_{ia}$ (4.66).

            Parameters are $N\\times N$ matrices of entry symbols. Symbolically this
            notebook derives $N = 1$ only (the nonlinear $N = 2$ derivation takes minutes);
            $N = 2, 3$ are evaluated with `numeric_model` at random symmetric
            positive-definite matrices.
            """
        ),
        *common(NDOF),
        md("## The declarations ($N = 1$)"),
        code(
            """
            for model in MODELS:
                spec = get_spec(model, dof=1)
                display(Markdown(f"### `{model}`"))
                show_params(spec)
                show_declaration(spec)
            """
        ),
        md(
            """
            For $N = 2$ the plant of (4.35) carries the unknown functions $M_{ij}(q)$,
            $C_{ij}(q, \\dot q)$, $G_i(q)$:
            """
        ),
        code('sp.Matrix(get_spec("rigid-ndof-nonlinear", dof=2).eom)'),
        md("## The derived matrices ($N = 1$)"),
        code(
            """
            lin = get_derived("rigid-ndof-linear", 1)
            nonlin = get_derived("rigid-ndof-nonlinear", 1)
            show_matrices(lin)
            """
        ),
        code("show_matrices(nonlin)"),
        md(
            """
            ## $N = 1$ reduces to chapter 2

            The $(e, \\dot e)$ block of the linear model's $A_i$ is the `rigid-1dof` $A_i$
            (exact mass estimate), once the $1\\times 1$ parameter matrices are renamed to the
            scalar parameters ($M \\to m$).
            """
        ),
        code(
            """
            rigid = get_derived("rigid-1dof")
            scalar = {p.name: p.symbol for p in rigid.spec.params}
            rename = {p.symbol[0, 0]: scalar["m" if p.name == "M" else p.name]
                      for p in lin.spec.params if p.name in scalar or p.name == "M"}
            block = lin.matrices["A_i"][:2, :2].xreplace(rename)
            a_i = rigid.matrices["A_i"].subs(scalar["m_hat"], scalar["m"])
            display(sp.simplify(block))
            assert sp.simplify(block - a_i) == sp.zeros(2, 2)
            """
        ),
        md(
            """
            ## $M(q)$, $C$, $G$ cancel from the error dynamics

            The declaration of the nonlinear model is full of function applications; none
            survives in its matrices, and neither do $r$, $q_0$ or $q_{ext}$: the matrices
            depend on the parameters only.
            """
        ),
        code(
            """
            nl_spec = nonlin.spec
            plant = sp.Matrix(nl_spec.eom).atoms(sp.Function)
            print("functions in the plant:", sorted(map(str, plant)))
            params = set().union(*(p.symbol.free_symbols for p in nl_spec.params))
            for name, mat in nonlin.matrices.items():
                assert mat.atoms(sp.Function) == set(), name
                assert mat.free_symbols <= params, (name, mat.free_symbols - params)
            print("functions in the matrices: none;",
                  "free symbols:", sorted(map(str, set().union(*(
                      mat.free_symbols for mat in nonlin.matrices.values())))))
            """
        ),
        md(
            """
            ## $N = 2, 3$ at random SPD matrices

            Both impedance laws place the $(e, \\dot e)$ dynamics at the desired impedance
            with the spring: the $(\\dot e, e)$ block of $A_i$ is
            $-M_\\theta^{-1}(K_\\theta + k_e)$ and the $(\\dot e, \\dot e)$ block
            $-M_\\theta^{-1}D_\\theta$ — written here with numpy, against the derivation.
            The remaining parameters take preset (2.33) and the defaults.
            """
        ),
        code(
            """
            rng = np.random.default_rng(4)

            def spd(n, scale):
                a = rng.normal(size=(n, n))
                return scale * (a @ a.T / n + np.eye(n))

            def case(model, n):
                p = {"M_theta": spd(n, 1), "D_theta": spd(n, 30), "K_theta": spd(n, 100),
                     "k_e": spd(n, 100)}
                if model == "rigid-ndof-linear":
                    p["M"] = spd(n, 1)
                _, _, mats = numeric_model(model, preset="2.33", overrides=p, dof=n)
                return p, mats
            """
        ),
        code(
            """
            cases = {(model, n): case(model, n) for model, n in
                     [("rigid-ndof-linear", 2), ("rigid-ndof-linear", 3),
                      ("rigid-ndof-nonlinear", 2)]}
            for (_model, n), (p, mats) in cases.items():
                inv = np.linalg.inv(p["M_theta"])
                A_i = mats["A_i"]
                assert A_i.shape == (4 * n, 4 * n)
                assert np.allclose(A_i[n:2 * n, :n], -inv @ (p["K_theta"] + p["k_e"]))
                assert np.allclose(A_i[n:2 * n, n:2 * n], -inv @ p["D_theta"])
            stability_table([(f"{model}, N = {n}", mats)
                             for (model, n), (_, mats) in cases.items()])
            """
        ),
        md(
            """
            (The nonlinear model at $N = 3$ works the same way but its derivation takes about
            half a minute, so it is left out to keep this notebook fast.)
            """
        ),
        *ledger_cells(4),
        md(
            """
            For the N-DOF rows the printed block formula and the derived block are compared
            exactly at random rational SPD matrices ($N = 1, 2, 3$ linear; $N = 1, 2$
            nonlinear); the `derived` column shows the $N = 1$ entry.
            """
        ),
        md(
            """
            ## Simulation (the thesis has no chapter-4 figures)

            The hybrid controller on a planar two-link arm, `rigid-ndof-nonlinear` with
            $M(q)$, $C(q, \\dot q)$, $G(q)$ of point masses at the link ends, through
            `hybrid_opt.simulate`: by (4.45) the computed-torque laws cancel the arm's
            dynamics, so with the laws evaluated continuously the joint trajectories do not
            depend on the arm's masses and lengths; sampled with a zero-order hold (as on a
            robot) the cancellation holds only at the samples.
            """
        ),
        code(FIGURE_ENV),
        code(
            """
            import matplotlib.pyplot as plt

            from hybrid_opt import simulate

            kw = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=1.5,
                      x0=(1.0, 0.5), dof=2)
            heavier = {"m_1": 3.0, "l_2": 0.8}
            for sample_time in (0.0, 0.001):  # laws in continuous time; sampled at 1 kHz
                a = simulate("rigid-ndof-nonlinear", sample_time=sample_time, **kw)
                b = simulate("rigid-ndof-nonlinear", sample_time=sample_time,
                             overrides=heavier, **kw)
                diff = max(abs(a.states[q] - b.states[q]).max() for q in ("q_1", "q_2"))
                print(f"sample time {sample_time * 1e3:g} ms: largest difference between the "
                      f"two arms {diff:.2e} rad")
                if sample_time == 0.0:
                    light = a
                    assert diff < 1e-9  # exact cancellation (4.45)
                else:
                    assert 1e-6 < diff < 1e-2  # held torques: cancelled at the samples only
            ideal = simulate("rigid-ndof-nonlinear", **{**kw, "controller": "ideal"})

            fig, ax = plt.subplots(figsize=(7, 3.5))
            for q in ("q_1", "q_2"):
                ax.plot(light.t, light.states[q], label=f"hybrid {q}")
                ax.plot(ideal.t, ideal.states[q], "--", label=f"ideal {q}")
            ax.set(xlabel="t (s)", ylabel="joint angle (rad)",
                   title="rigid-ndof-nonlinear, 2-link arm, n = 0.5, delta = 50 ms")
            ax.legend(fontsize=8)
            plt.show()
            """
        ),
    ]


# ------------------------------------------------------------------ chapter 5
FLEX = ("flexible-1dof", "flexible-1dof-pd", "flexible-1dof-measured")


def ch5() -> list:
    return [
        md(
            """
            # Chapter 5 — flexible joint, 1 DOF

            * **5.1 Linear 1-DOF model** (`flexible-1dof`) — link $M\\ddot x = F + F_{ext}$
              (5.1), motor $B\\ddot y + F = F_m$ (5.2), spring $F = K_m(y - x)$ (5.3); the
              passive impedance law (5.5) with $K_c$ (5.16) and $D_c = D_\\theta$ (5.21); the
              admittance law with torque feedback (5.24) and reference (5.28); spring
              environment (5.33); $A_i$ (5.39)-(5.40), $A_a$ (5.43)-(5.48), $S_{ai}$
              (5.51)-(5.53), $S_{ia}$ (5.54); parameters (5.58);
            * **5.2 Change of switching conditions** (`flexible-1dof-pd`) — PD admittance
              (5.60), reset by $F_m$ continuity with $\\dot e_d$ free (5.77)-(5.81); the
              desired behaviours of 5.2.2: passive impedance $A_{des}$ (5.89), rigid impedance
              (5.99)-(5.100), $C = [I\\ 0]$ (5.105);
            * **5.3 Linear separation of the external force** (`flexible-1dof-measured`) —
              $F_{ext}$ measured: (5.114)-(5.137).

            The thesis's $M$ is the link inertia `m` and its $B_d$ the normalised actuator
            inertia `B_theta`.
            """
        ),
        *common(FLEX),
        md("## The declarations"),
        code('show_params(get_spec("flexible-1dof"))'),
        *declarations_and_matrices(),
        md(
            """
            ## Passive stiffness and damping, desired behaviours

            $K_c$ is solved from the static balances (5.13)-(5.15), $D_c$ from (5.20) as
            $K_m \\to \\infty$; here they are compared with (5.16) and (5.21) as printed, and
            the rigid desired block with (5.100).
            """
        ),
        code(
            """
            mats = derived["flexible-1dof"].matrices
            P = {p.name: p.symbol for p in derived["flexible-1dof"].spec.params}
            K_c, D_c = mats["K_c"][0], mats["D_c"][0]
            display(sp.Eq(sp.Symbol("K_c"), K_c), sp.Eq(sp.Symbol("D_c"), D_c))
            assert sp.simplify(K_c - 1 / (1 / P["K_theta"] - 1 / P["K_m"])) == 0  # (5.16)
            assert D_c == P["D_theta"]  # (5.21)
            """
        ),
        code(
            """
            A_des1 = sp.Matrix([[0, 1], [-(P["K_theta"] + P["k_e"]) / P["M_theta"],
                                         -P["D_theta"] / P["M_theta"]]])  # (5.100)
            assert sp.simplify(mats["A_des_rigid_block"] - A_des1) == sp.zeros(2, 2)
            assert mats["A_des_rigid"] == sp.diag(A_des1, sp.zeros(2))  # (5.99)
            display(Markdown("**A_des_passive** (5.89)"), sp.simplify(mats["A_des_passive"]))
            display(Markdown("**A_des_rigid** (5.99)"), mats["A_des_rigid"])
            """
        ),
        *ledger_cells(5),
        md(
            """
            ## Stability of each mode at the presets

            Preset (5.58) is the flexible joint of the simulations in 5.1.6, preset (6.5) the
            LWR joint of chapter 6. $K_c$ at (5.58) is $(1/100 - 1/22000)^{-1}$ N/m.
            """
        ),
        code(
            """
            values, _, m558 = numeric_model("flexible-1dof", preset="5.58")
            assert np.isclose(m558["K_c"][0, 0], 1 / (1 / 100 - 1 / 22000))
            assert np.isclose(m558["D_c"][0, 0], values["D_theta"])
            cases = [(f"{model}, {preset}", numeric_model(model, preset=preset)[2])
                     for preset in ("5.58", "6.5") for model in MODELS]
            stability_table(cases)
            for label, mats in cases:
                st = mode_stability(mats)
                assert st["impedance"]["stable"], label
                assert st["admittance"]["stable"] == label.endswith("6.5"), label
            """
        ),
        code(
            """
            st = mode_stability(m558)
            print("flexible-1dof at 5.58, admittance-mode eigenvalues:")
            for re, im in st["admittance"]["eigenvalues"]:
                print(f"  {re:12.4f} {im:+12.4f}j")
            assert st["impedance"]["stable"] and not st["admittance"]["stable"]
            assert 8 < st["admittance"]["max_real_part"] < 9
            """
        ),
        md(
            """
            With the printed (5.58) gains, read as the model reads (5.24)
            ($K_T K_m^{-1}F = K_T(y - x)$), the admittance mode of `flexible-1dof` alone is
            **not** Hurwitz: a complex pair has a positive real part (about $+8.5$ 1/s at
            $\\pm 46$ rad/s), and likewise for the PD and measured variants. The impedance mode is
            stable, and both modes are stable with the chapter-6 gains of preset (6.5). The
            thesis shows admittance-controlled responses at these values (Figures 5.3-5.8)
            and reports no instability.

            Which gain does it? Without the torque-rate feedback ($K_S = 0$) the mode is
            Hurwitz:
            """
        ),
        code(
            """
            _, _, no_ks = numeric_model("flexible-1dof", preset="5.58", overrides={"K_S": 0})
            stability_table([("5.58, K_S = 0", no_ks)])
            assert mode_stability(no_ks)["admittance"]["stable"]
            """
        ),
        *figure_cells("simulation_figures", "5.6", """
            ## Figure 5.6

            The stiff-contact position response at $\\delta = 50$ ms, $n = 0.1$, simulated
            through `hybrid_opt.figures.simulation_figures` (`fast=True`: shorter runs).
            """),
        *chapter_figures_cells("5", "5.6"),
    ]


# ------------------------------------------------------------------ chapter 6
def ch6() -> list:
    return [
        md(
            """
            # Chapter 6 — one joint of the KUKA-DLR lightweight arm (`lwr-joint`)

            * **6.1 Joint model** — link $m\\ddot q + g(q) = \\tau + D_mK_m^{-1}\\dot\\tau +
              \\tau_{ext}$ (6.1), motor $B\\ddot\\theta + \\tau + D_mK_m^{-1}\\dot\\tau = \\tau_m$
              (6.2), spring $\\tau = K_m(\\theta - q)$ (6.3), gravity $g(q) = -g_0\\sin q$ and the
              parameters (6.5), desired impedance (6.6);
            * **controllers** — impedance (6.7) with the static link estimate
              $\\bar q_l(\\theta) = h_l^{-1}(\\theta)$, $h_l(q) = q + K_m^{-1}l(q)$,
              $l(q) = g(q) - K_\\theta(q - q_0)$ (6.8)-(6.10); admittance (6.11) with the
              reference (6.12) and the gains (6.13);
            * **switching** — reset by continuity of $\\tau_m$ (6.14) with $\\dot q_d$ free;
              $\\dot q_d = u_h + u_p$ (6.15), $u_h = K_hX_i(t_k)$ designed on the linearised
              joint (6.16), $u_p = K_{pa}\\tau_{ext}$ (6.20), $\\gamma = (1 - n)^2$ (6.21)
              ((6.15)-(6.21)).

            The model is nonlinear (gravity, $\\bar q_l$): its matrices are the linearisation
            about the free-space equilibrium $q = q_d = q_0$, $\\theta = h_l(q_0)$. The
            external torque is a measured input.
            """
        ),
        *common(("lwr-joint",)),
        md(
            """
            ## The declaration

            `qbar_l` is $\\bar q_l$ (6.8), an inverse function: its derivative is
            $1/h_l'(\\bar q_l(\\theta))$, its value at the equilibrium $q_0$.
            """
        ),
        code('spec = get_spec("lwr-joint")\nshow_params(spec)'),
        code("show_declaration(spec)"),
        md("## The derived (linearised) matrices, at $q_0 = 0$"),
        code(
            """
            d = get_derived("lwr-joint")
            P = {p.name: p.symbol for p in d.spec.params}
            print(f"{d.id}: states {d.states}; exact (not a linearisation): {d.exact}")
            for name, mat in d.matrices.items():
                display(Markdown(f"**{name}**"))
                display(sp.simplify(mat.subs(P["q_0"], 0)))
            """
        ),
        md(
            """
            ## Check against the thesis

            The thesis prints no closed-loop matrices for chapter 6 (no $A_i$, $A_a$, $S_{ai}$,
            $S_{ia}$, ...), so the errata ledger has no chapter-6 rows. One printed equation is
            read differently: (6.2) prints $D_m^{-1}K_m\\dot\\tau$, while the model uses
            $D_mK_m^{-1}\\dot\\tau$, the dimensionally consistent term that (6.1) has.
            """
        ),
        code(
            """
            rows = ledger(MODELS)
            print("ledger rows for lwr-joint:", len(rows), counts(rows))
            assert len(rows) == 0
            """
        ),
        md(
            """
            ## Stability of each mode at preset (6.5)

            Each mode of the linearised joint on its own (not the switched system).
            """
        ),
        code(
            """
            values, _, mats = numeric_model("lwr-joint", preset="6.5")
            st = mode_stability(mats)
            stability_table([("lwr-joint, 6.5", mats)])
            assert st["impedance"]["stable"] and st["admittance"]["stable"]
            """
        ),
        md(
            """
            Both modes are Hurwitz at (6.5): the slowest impedance eigenvalue has real part
            about $-3.35$ 1/s, the slowest admittance eigenvalue about $-3.69$ 1/s.
            """
        ),
        *figure_cells("lwr_figures", "6.5", """
            ## Figure 6.5

            Soft contact, $\\delta = 25$ ms, $n = 1$, a sweep of $K_{pa}$, with the passive
            impedance as the desired behaviour: simulated through
            `hybrid_opt.figures.lwr_figures` (`fast=True`: fewer $K_{pa}$ values, shorter
            runs).
            """),
        *chapter_figures_cells("6", "6.5"),
    ]


NOTEBOOKS = {
    "ch2_rigid_1dof.ipynb": ch2,
    "ch3_preliminary.ipynb": ch3,
    "ch4_ndof.ipynb": ch4,
    "ch5_flexible.ipynb": ch5,
    "ch6_lwr.ipynb": ch6,
}


def build() -> dict[str, nbformat.NotebookNode]:
    """The notebooks, by file name, without outputs; cell ids are stable."""
    out = {}
    for name, cells in NOTEBOOKS.items():
        nb = new_notebook(cells=cells())
        stem = name.removesuffix(".ipynb")
        for i, cell in enumerate(nb.cells):
            cell.id = f"{stem}-{i:02d}"
        nb.metadata = {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
        }
        nbformat.validate(nb)
        out[name] = nb
    return out


def main() -> None:
    for name, nb in build().items():
        nbformat.write(nb, HERE / name)
        print("wrote", HERE / name)


if __name__ == "__main__":
    main()
