"""``hybrid-opt reproduce``: every figure the toolkit covers, with the ledger, the stability
boundaries and the design results, as ``index.html`` and ``report.md`` in one folder.

:func:`reproduce` checks its inputs (figure ids, output folder) before anything is
written, then regenerates the figures from the registries
:data:`hybrid_opt.figures.simulation.FIGURES` and
:data:`hybrid_opt.figures.stability.FIGURES` (each written as ``fig-<number>.png``
through a temporary file in the folder and :func:`os.replace`), computes the other
sections and writes the two report files atomically.  Rendering is in
:mod:`hybrid_opt.report.html`.

Nothing the report says about the thesis is typed in here: the disagreements are read
from the figure results (their captions and ``facts``), from
:func:`symbolic.numeric.mode_stability` and from the errata ledger.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hybrid_opt.runtime.progress import Progress
from symbolic.errors import HybridOptError

__all__ = ["ReproduceError", "STABILITY_IDS", "DEFAULT_OUT", "SECTIONS", "FIGURE_SECTIONS",
           "registries", "valid_ids", "reproduce"]

#: the figures of :mod:`hybrid_opt.figures.stability` (listed "not available" if the
#: module cannot be imported)
STABILITY_IDS = ("2.3", "2.4", "3.1", "3.2", "3.3")
DEFAULT_OUT = "hybrid-opt-report"

#: stability boundary tables: rigid-1dof at preset 2.33
BOUNDARY_MODEL, BOUNDARY_PRESET = "rigid-1dof", "2.33"
BOUNDARY_DELTAS = (0.010, 0.020, 0.030, 0.040, 0.050)
BOUNDARY_N = {False: 11, True: 5}
BOUNDARY_KE_RANGE = (1.0, 1e7)

#: design points: (model, preset, desired, delta, k_e); n in DESIGN_N
DESIGN_CASES = (
    ("rigid-1dof-pd", "3.26", None, 0.05, 100.0),
    ("flexible-1dof-pd", None, "passive", 0.025, 100.0),
)
DESIGN_N = (0.0, 0.5, 1.0)

#: the model/preset whose modes alone are reported in the disagreement section
MODE_CHECKS = (("flexible-1dof", "5.58"),)


class ReproduceError(HybridOptError):
    """Bad input to ``reproduce`` (an unknown figure id, an unusable output folder)."""


def _key(number: str) -> tuple:
    """Thesis order; a suffixed id (``2.3-digital``) sorts after the figure it redraws."""
    parts = number.replace("-", ".", 1).split(".")
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p) for p in parts)


@dataclass
class Registry:
    """The figure functions and thesis captions, and the figures that cannot be made."""

    figures: dict[str, Callable] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    kinds: dict[str, str] = field(default_factory=dict)
    unavailable: dict[str, str] = field(default_factory=dict)  # id -> why

    @property
    def ids(self) -> list[str]:
        return sorted(set(self.figures) | set(self.unavailable), key=_key)


def registries() -> Registry:
    """The figure registries; the stability figures are "not available" if not importable."""
    from hybrid_opt.figures import lwr as lwrf
    from hybrid_opt.figures import simulation as simf

    reg = Registry()
    for module in (simf, lwrf):  # chapters 2, 3, 5 and the chapter-6 joint in simulation
        for k, f in module.FIGURES.items():
            reg.figures[k], reg.kinds[k] = f, "simulation"
            reg.captions[k] = module.CAPTIONS.get(k, "")
    reg.unavailable.update(lwrf.UNAVAILABLE)
    try:
        stabf = importlib.import_module("hybrid_opt.figures.stability")
    except (ImportError, SyntaxError) as exc:
        why = f"not available: hybrid_opt.figures.stability cannot be imported ({exc})"
        for k in STABILITY_IDS:
            reg.unavailable[k] = why
        return reg
    from hybrid_opt.figures import digital_loop as digf

    for k, f in digf.FIGURES.items():
        reg.figures[k], reg.kinds[k], reg.captions[k] = f, "digital", digf.CAPTIONS[k]
    funcs = getattr(stabf, "FIGURES", {})
    caps = getattr(stabf, "CAPTIONS", {})
    for k in STABILITY_IDS:
        if k in funcs:
            reg.figures[k], reg.captions[k], reg.kinds[k] = funcs[k], caps.get(k, ""), "stability"
        else:
            reg.unavailable[k] = "not available: not in stability_figures.FIGURES yet"
    for k, f in funcs.items():
        if k not in reg.figures:
            reg.figures[k], reg.captions[k], reg.kinds[k] = f, caps.get(k, ""), "stability"
    return reg


def valid_ids(reg: Registry | None = None) -> list[str]:
    """Every figure id ``--figure`` accepts, in thesis order."""
    return (reg or registries()).ids


# ---------------------------------------------------------------- sections
def _make_figure(number: str, func: Callable, out_dir: Path, fast: bool) -> dict:
    """Render into a temporary file in ``out_dir`` and move it to ``fig-<number>.png``."""
    from hybrid_opt.runtime.outputs import remove_stale_temporaries, temporary_prefix

    dest = out_dir / f"fig-{number}.png"
    remove_stale_temporaries(out_dir, dest.name)  # a killed run's (kill -9) temporary
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=temporary_prefix(dest.name),
                               suffix=".png")
    os.close(fd)
    t0 = time.monotonic()
    try:
        result = func(tmp, fast=fast)
        os.replace(tmp, dest)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    return {"path": dest.name, "caption": str(result.get("caption", "")),
            "facts": result.get("facts", {}), "findings": result.get("findings") or {},
            "seconds": time.monotonic() - t0}


def figures_section(reg: Registry, ids: Sequence[str], out_dir: Path, fast: bool,
                    progress: Progress) -> list[dict]:
    """One entry per requested figure: ``status`` "ok", "not available" or "failed"."""
    out = []
    for k in ids:
        entry = {"number": k, "kind": reg.kinds.get(k, "stability"),
                 "thesis_caption": reg.captions.get(k, "")}
        if k in reg.unavailable:
            entry |= {"status": "not available", "reason": reg.unavailable[k]}
        else:
            progress.step(f"figure {k}")
            try:
                entry |= {"status": "ok"} | _make_figure(k, reg.figures[k], out_dir, fast)
            except Exception as exc:  # noqa: BLE001 - one broken figure must not lose the rest
                entry |= {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
        out.append(entry)
    return out


def ledger_section() -> dict:
    from hybrid_opt.report.ledger import cached_ledger
    from symbolic.errata import counts

    rows = cached_ledger(None)
    return {"counts": dict(sorted(counts(rows).items())), "total": len(rows),
            "agreeing": sum(r.verdict == "agrees" for r in rows),
            "disagreeing": [r.as_dict() for r in rows if r.verdict != "agrees"]}


def boundary_section(fast: bool, progress: Progress) -> dict:
    from hybrid_opt.analysis.stability import boundary

    ns = np.linspace(0.0, 1.0, BOUNDARY_N[fast])
    tables = []
    for delta in BOUNDARY_DELTAS:
        progress.step(f"boundary delta = {delta * 1e3:g} ms")
        rows = []
        for nv in ns:  # one n per call: boundary's own progress bar stays silent
            (b,) = boundary(BOUNDARY_MODEL, delta=delta, n=[float(nv)],
                            ke_range=BOUNDARY_KE_RANGE, preset=BOUNDARY_PRESET)
            rows.append({"n": float(b.n), "critical_ke": b.critical_ke,
                         "crossings": len(b.crossings),
                         "stable_intervals": [list(map(float, iv)) for iv in b.stable_intervals]})
        tables.append({"delta": delta, "rows": rows})
    return {"model": BOUNDARY_MODEL, "preset": BOUNDARY_PRESET, "ke_range": BOUNDARY_KE_RANGE,
            "tables": tables}


def design_section(progress: Progress) -> list[dict]:
    from hybrid_opt.design import moore_penrose_gain

    out = []
    for model, preset, desired, delta, k_e in DESIGN_CASES:
        progress.step(f"design {model}")
        rows = []
        for nv in DESIGN_N:
            try:
                r = moore_penrose_gain(model, delta=delta, n=nv, k_e=k_e, desired=desired,
                                       preset=preset)
            except HybridOptError as exc:
                rows.append({"n": nv, "error": str(exc)})
                continue
            rows.append({"n": nv, "K_h": [float(v) for v in np.ravel(r.K_h)],
                         "rho_closed": r.spectral_radius_closed,
                         "rho_open": r.spectral_radius_open,
                         "rho_desired": r.spectral_radius_desired, "limit": r.limit,
                         "desired": r.desired})
        chosen = next((r["desired"] for r in rows if "desired" in r), desired or "default")
        out.append({"model": model, "preset": preset, "desired": chosen,
                    "delta": delta, "k_e": k_e, "rows": rows})
    return out


def mode_section() -> list[dict]:
    from symbolic.numeric import mode_stability, numeric_model

    out = []
    for model, preset in MODE_CHECKS:
        stab = mode_stability(numeric_model(model, preset=preset)[2])
        out.append({"model": model, "preset": preset, "modes": stab})
    return out


# ---------------------------------------------------------------- disagreements
def _run_text(label: str, f: dict) -> str | None:
    if f.get("diverged_at") is not None:
        return f"{label} diverges at t = {f['diverged_at']:.3g} s"
    if f.get("unbounded"):
        return f"{label} grows without bound"
    return None


def _simulation_finding(fig: dict) -> dict | None:
    """The toolkit's finding of a simulation figure, from its structured ``findings``
    (``thesis``, ``simulation``, ``why``) and ``facts``."""
    facts, said = fig.get("facts") or {}, fig.get("findings") or {}
    runs = facts.get("runs", {})
    bad = [t for k, v in runs.items() if (t := _run_text(k, v))]
    still = [t for k, v in facts.get("no_delay", {}).items() if (t := _run_text(k, v))]
    cont = [t for k, v in facts.get("continuous_no_delay_no_noise", {}).items()
            if (t := _run_text(k, v))]
    parts = []
    if bad:
        parts.append("under the thesis's setting (2 ms sensor delay): " + "; ".join(bad))
        parts.append("without the delay: " + ("; ".join(still) if still else
                                                "every run stays bounded"))
        if facts.get("continuous_no_delay_no_noise"):
            parts.append("in continuous time without delay and noise: "
                         + ("; ".join(cont) if cont else "every run stays bounded"))
    elif said.get("simulation"):
        parts.append(said["simulation"])
    if not parts:
        return None
    return {"figure": fig["number"], "thesis": said.get("thesis") or "",
            "toolkit": "; ".join(parts) + ".", "why": said.get("why") or None}


def _stability_finding(fig: dict) -> dict | None:
    """The claim a stability figure tests and what it measured (its ``findings``)."""
    said = fig.get("findings") or {}
    if not said.get("measured"):
        return None
    return {"figure": fig["number"], "thesis": said.get("claim") or "",
            "toolkit": said["measured"], "why": None}


def disagreements(figures: list[dict], ledger: dict, modes: list[dict],
                  studies: Sequence[dict] = ()) -> dict:
    """What the figures, mode checks, design studies and ledger state against the thesis."""
    sim = [f for f in figures if f["status"] == "ok" and f["kind"] == "simulation"]
    stab = [f for f in figures if f["status"] == "ok" and f["kind"] != "simulation"]
    sim_find = [x for f in sim if (x := _simulation_finding(f))]
    whys: dict[str, list[str]] = {}
    for x in sim_find:
        if x["why"]:
            whys.setdefault(x["why"], []).append(x["figure"])
    mode_find = []
    for m in modes:
        for mode, s in m["modes"].items():
            if s["stable"]:
                continue
            ev = s["slowest_eigenvalue"]
            mode_find.append({
                "model": m["model"], "preset": m["preset"], "mode": mode, "stable": s["stable"],
                "text": (f"{m['model']} at preset {m['preset']}: the {mode} mode alone is "
                         f"{'stable' if s['stable'] else 'UNSTABLE (not Hurwitz)'}; largest "
                         f"real part {s['max_real_part']:.6g}, slowest eigenvalue "
                         f"{ev[0]:.6g}{ev[1]:+.6g}j")})
    wrong = {k: v for k, v in ledger["counts"].items() if k != "agrees"}
    ledger_text = (f"{sum(wrong.values())} of {ledger['total']} printed matrix entries differ "
                   "from the derivation ("
                   + ", ".join(f"{k}: {v}" for k, v in wrong.items()) + ")") if wrong else None
    return {"simulation": sim_find, "why": [{"text": w, "figures": fs} for w, fs in whys.items()],
            "stability": [x for f in stab if (x := _stability_finding(f))],
            "modes": mode_find, "ledger": ledger_text,
            "design": [{"study": st["title"], "text": t} for st in studies
                       for t in st.get("findings", [])]}


# ---------------------------------------------------------------- driver
def _select(reg: Registry, figures: Iterable[str] | None) -> list[str]:
    valid = reg.ids
    if not figures:
        return valid
    wanted = list(dict.fromkeys(str(f).strip() for f in figures))
    unknown = [f for f in wanted if f not in valid]
    if unknown:
        raise ReproduceError(f"unknown figure id(s) {', '.join(unknown)}; valid ids: "
                             + ", ".join(valid))
    return sorted(wanted, key=_key)


def _check_out(out: Path) -> None:
    from hybrid_opt.runtime.outputs import folder_problem

    problem = folder_problem(out)
    if problem is not None:
        raise ReproduceError(f"--out: {problem}")


#: the report's computed sections besides the figures; a run with ``figures`` builds
#: :data:`FIGURE_SECTIONS` only, unless ``sections`` names more
SECTIONS = ("ledger", "modes", "boundaries", "design", "studies", "digital", "mujoco")
FIGURE_SECTIONS = ("ledger", "modes")


def _sections(figures, sections) -> set[str]:
    if sections is None:
        return set(FIGURE_SECTIONS if figures else SECTIONS)
    wanted = {str(s) for s in sections}
    unknown = sorted(wanted - set(SECTIONS))
    if unknown:
        raise ReproduceError(f"unknown section(s) {', '.join(unknown)}; valid: "
                             + ", ".join(SECTIONS))
    return wanted


def reproduce(figures: Iterable[str] | None = None, out: str | os.PathLike = DEFAULT_OUT, *,
              fast: bool = False, progress: bool | None = None,
              sections: Iterable[str] | None = None) -> dict:
    """Regenerate the figures and write ``index.html`` and ``report.md`` into ``out``.

    Parameters
    ----------
    figures : iterable of str, optional
        Figure numbers (e.g. ``"5.3"``); None or empty: every figure of the registries.
    out : path-like
        Output folder, created if missing.
    fast : bool
        The figure functions' fast mode and a coarser n grid for the boundary tables.
    progress : bool, optional
        Show one progress bar on stderr; default: only if stderr is a terminal. The
        computations inside never draw bars of their own (they run under
        :func:`hybrid_opt.runtime.progress.quiet`), so ``False`` means no bar at all.
    sections : iterable of str, optional
        Which of :data:`SECTIONS` to compute; default: all of them for the whole report,
        only :data:`FIGURE_SECTIONS` (the cached ledger and the mode checks) when
        ``figures`` are given: a figure needs no design study. A section left out is
        named in the report.

    Returns
    -------
    dict
        The report data (``figures``, ``ledger``, ``boundaries``, ``design``, ``studies``,
        ``digital``, ``mujoco`` (the section *On MuJoCo*, :mod:`hybrid_opt.report.mujoco`),
        ``modes``, ``disagreements``, ``omitted``, ``files``, ``seconds``).

    Raises
    ------
    ReproduceError
        An unknown figure id or section, or an unusable output folder (nothing is written).
    """
    from hybrid_opt.report import digital_loop as report_digital
    from hybrid_opt.report import studies as report_studies
    from hybrid_opt.report.arms_digital import arms_digital_study
    from hybrid_opt.report.html import render_html, render_markdown
    from hybrid_opt.runtime.outputs import write_output
    from hybrid_opt.runtime.progress import quiet

    t0 = time.monotonic()
    reg = registries()
    ids = _select(reg, figures)
    todo_sections = _sections(figures, sections)
    out_dir = Path(out)
    _check_out(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReproduceError(f"--out: cannot make folder {str(out_dir)!r} "
                             f"({exc.strerror or exc})") from None
    todo = sum(k not in reg.unavailable for k in ids)
    study_list = (*report_studies.STUDIES, arms_digital_study)  # + the Panda as it runs
    has = todo_sections.__contains__
    bar = Progress(todo + has("ledger") + has("digital") + has("mujoco")
                   + has("boundaries") * len(BOUNDARY_DELTAS)
                   + has("design") * len(DESIGN_CASES)
                   + has("studies") * len(study_list), "reproduce",
                   enabled=progress)
    with quiet():  # one bar: the figures, studies and executors inside draw none
        figs = figures_section(reg, ids, out_dir, fast, bar)
        led = {"counts": {}, "total": 0, "agreeing": 0, "disagreeing": []}
        if has("ledger"):
            bar.step("errata ledger")
            led = ledger_section()
        bounds = boundary_section(fast, bar) if has("boundaries") else None
        design = design_section(bar) if has("design") else []
        studies = (report_studies.studies_section(out_dir, fast, bar, study_list)
                   if has("studies") else [])
        digital = None
        if has("digital"):
            bar.step("the controller as it runs")
            try:
                digital = report_digital.digital_section(out_dir, fast, figs)
            except Exception as exc:  # noqa: BLE001 - the section must not lose the report
                digital = {"id": "digital", "title": "The controller as it runs",
                           "status": "failed", "reason": f"{type(exc).__name__}: {exc}",
                           "columns": [], "rows": [], "findings": []}
        on_mujoco = None
        if has("mujoco"):
            bar.step("on MuJoCo")
            from hybrid_opt.report.mujoco import mujoco_section

            try:
                on_mujoco = mujoco_section(out_dir, fast)
            except Exception as exc:  # noqa: BLE001 - the section must not lose the report
                on_mujoco = {"id": "mujoco", "title": "On MuJoCo", "status": "failed",
                             "reason": f"{type(exc).__name__}: {exc}", "columns": [],
                             "rows": [], "findings": []}
        bar.finish()
        modes = mode_section() if has("modes") else []
    data = {"fast": fast, "figures": figs, "ledger": led, "boundaries": bounds,
            "design": design, "studies": studies, "digital": digital, "mujoco": on_mujoco,
            "modes": modes,
            "omitted": [s for s in SECTIONS if s not in todo_sections],
            "disagreements": disagreements(figs, led, modes, studies)}
    data["seconds"] = time.monotonic() - t0
    files = {"index.html": render_html(data), "report.md": render_markdown(data)}
    for name, text in files.items():
        write_output(out_dir / name, text)
    study_files = [out_dir / st["figure"] for st in [*studies, digital or {}, on_mujoco or {}]
                   if st.get("figure")]
    study_files += [out_dir / im["file"] for im in (on_mujoco or {}).get("images", [])]
    data["files"] = [str(out_dir / f["path"]) for f in figs if f["status"] == "ok"]
    data["files"] += [str(p) for p in study_files] + [str(out_dir / name) for name in files]
    return data
