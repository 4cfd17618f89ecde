"""Writing simulation results: JSON documents and CSV tables (the plot of a run is
:func:`hybrid_opt.figures.runs.plot_runs`)."""

from __future__ import annotations

import json
from pathlib import Path

from hybrid_opt.runtime.cache import atomic_write_text
from hybrid_opt.simulate.result import SimulationResult


def to_json(results: list[SimulationResult], *, single: bool) -> str:
    """The CLI's JSON: one document, or a list of them for ``--controller all``.

    Parameters
    ----------
    results : list of SimulationResult
        The runs, each written by :meth:`SimulationResult.as_dict`.
    single : bool
        Write the first run's document alone instead of a list.
    """
    docs = [r.as_dict() for r in results]
    return json.dumps(docs[0] if single else docs)


def to_csv(results: list[SimulationResult]) -> str:
    """One row per time: ``t``, then ``<controller>_<signal>`` columns, force and command.

    Runs of different lengths (a truncated diverging run) leave their cells empty.
    """
    cols: list[tuple[str, object]] = []
    for r in results:
        for name, arr in r.states.items():
            cols.append((f"{r.controller}_{name}", arr))
        for name, arr in (("force", r.force), ("control", r.control)):
            if arr.ndim == 2:  # N-DOF: one column per joint, <signal>_<joint>
                cols += [(f"{r.controller}_{name}_{j + 1}", a) for j, a in enumerate(arr)]
            else:
                cols.append((f"{r.controller}_{name}", arr))
    longest = max(results, key=lambda r: len(r.t))
    lines = [",".join(["t"] + [c for c, _ in cols])]
    for i, t in enumerate(longest.t):
        row = [repr(float(t))]
        row += [repr(float(a[i])) if i < len(a) else "" for _, a in cols]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (the folder must exist).

    Parameters
    ----------
    path : str or Path
        File to write.
    text : str
        Its content.
    """
    atomic_write_text(path, text)
