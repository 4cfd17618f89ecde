"""Writing simulation results: JSON documents, CSV tables and plots (files written atomically)."""

from __future__ import annotations

import json
from pathlib import Path

from hybrid_opt.cache import atomic_write_text

from .run import SimulationResult


def to_json(results: list[SimulationResult], *, single: bool) -> str:
    """The CLI's JSON: one document, or a list of them for ``--controller all``."""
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


def plot(results: list[SimulationResult], path: str | Path, title: str | None = None) -> None:
    """Link position of every run against time, saved atomically (format from the suffix).

    N-DOF runs (``force`` of shape ``(N, steps + 1)``) plot every joint position.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    joints = results[0].force.shape[0] if results[0].force.ndim == 2 else 1
    links = list(results[0].states)[:joints]
    for r in results:
        style = "--" if r.controller == "ideal" else "-"
        for link in links:
            label = r.controller if joints == 1 else f"{r.controller} {link}"
            ax.plot(r.t, r.states[link], style, label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(", ".join(links))
    ax.set_title(title or f"{results[0].model}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    from hybrid_opt.figures import save_figure

    save_figure(fig, path, dpi=100)


def write_text(path: str | Path, text: str) -> None:
    atomic_write_text(path, text)
