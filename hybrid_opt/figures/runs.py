"""The plot of simulation runs (``hybrid-opt simulate --plot``)."""

from __future__ import annotations

from pathlib import Path

from hybrid_opt.figures import save_figure, subplots
from hybrid_opt.simulate import SimulationResult

__all__ = ["plot_runs"]


def plot_runs(results: list[SimulationResult], path: str | Path, title: str | None = None) -> None:
    """Link position of every run against time, saved atomically (format from the suffix).

    N-DOF runs (``force`` of shape ``(N, steps + 1)``) plot every joint position.

    Parameters
    ----------
    results : list of SimulationResult
        The runs (:func:`hybrid_opt.simulate.simulate`).
    path : str or Path
        Destination file.
    title : str, optional
        Figure title.
    """
    fig, ax = subplots(figsize=(7, 4))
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
    save_figure(fig, path, dpi=100)
