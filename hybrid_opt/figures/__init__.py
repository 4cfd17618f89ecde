"""Figures of the thesis reproduced with the project's tools, and the one way they are saved.

One module per subject: stability maps (:mod:`hybrid_opt.figures.stability`,
:mod:`hybrid_opt.figures.maps`), the digital loop
(:mod:`hybrid_opt.figures.digital_loop`), simulations
(:mod:`hybrid_opt.figures.simulation`, :mod:`hybrid_opt.figures.runs`), the LWR
experiment (:mod:`hybrid_opt.figures.lwr`), designs (:mod:`hybrid_opt.figures.designs`,
:mod:`hybrid_opt.figures.digital_designs`) and scenarios
(:mod:`hybrid_opt.figures.scenarios`).

May import: everything up to the API facade (never :mod:`hybrid_opt.report` or the CLI).
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

from symbolic.errors import HybridOptError


class PlotPathError(HybridOptError):
    """A plot destination whose folder does not exist or whose format is unknown."""


def plot_formats() -> list[str]:
    """File extensions matplotlib can write (``png``, ``pdf``, ``svg``, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    return sorted(FigureCanvasAgg(Figure()).get_supported_filetypes())


def check_plot_path(path: str | os.PathLike[str], flag: str = "--plot") -> None:
    """Check a plot destination before any computation: folder exists, format known.

    Parameters
    ----------
    path : str or os.PathLike
        The image file to be written; its extension is the format.
    flag : str
        The option named in the error message (``--plot``, ``--out`` ...).

    Raises
    ------
    PlotPathError
        The folder does not exist, or the extension is not one of :func:`plot_formats`.
    """
    p = Path(path)
    if not p.resolve().parent.is_dir():
        raise PlotPathError(f"{flag}: folder of {str(path)!r} does not exist")
    fmt = p.suffix.lstrip(".").lower()
    if fmt not in plot_formats():
        raise PlotPathError(f"{flag}: unknown image format {p.suffix or '(none)'!r} of "
                            f"{str(path)!r}; use one of {', '.join(plot_formats())}")


def subplots(nrows: int = 1, ncols: int = 1, **kw):
    """``(figure, axes)`` like ``matplotlib.pyplot.subplots``, without pyplot.

    The figure is a plain :class:`matplotlib.figure.Figure`: no backend is chosen and no
    pyplot state is touched (a notebook's or an application's backend stays as it is);
    :func:`save_figure` writes it in any format of :func:`plot_formats`.  ``figsize``,
    ``dpi``, ``layout`` and ``constrained_layout`` go to the figure, the rest to
    :meth:`matplotlib.figure.Figure.subplots`.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes.
    **kw
        Figure options (above) and :meth:`~matplotlib.figure.Figure.subplots` options
        (``sharex``, ``squeeze`` ...).
    """
    from matplotlib.figure import Figure

    fig_kw = {k: kw.pop(k) for k in ("figsize", "dpi", "layout", "constrained_layout")
              if k in kw}
    fig = Figure(**fig_kw)
    return fig, fig.subplots(nrows, ncols, **kw)


def save_figure(fig, path: str | os.PathLike[str], *, dpi: int = 110, **savefig) -> str:
    """Write a matplotlib figure to ``path`` atomically, with the user's file mode; close it.

    The format follows the extension (checked by :func:`check_plot_path`).  Returns the
    path as a string.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards if pyplot made it).
    path : str or os.PathLike
        Destination; the extension is the format.
    dpi : int
        Resolution of raster formats (dots per inch).
    **savefig
        Further options of :meth:`matplotlib.figure.Figure.savefig`.
    """
    from hybrid_opt.runtime.outputs import write_output

    check_plot_path(path, "figure path")
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format=Path(path).suffix.lstrip(".").lower(), dpi=dpi, **savefig)
    finally:
        pyplot = sys.modules.get("matplotlib.pyplot")
        if pyplot is not None:  # a figure made with pyplot (not by :func:`subplots`)
            pyplot.close(fig)
    write_output(path, buf.getvalue())  # atomically; a killed run's temporary removed
    return str(path)


def figure_function(figure, number: str):
    """``fig_N_M(out_path, *, fast=False)``: one thesis figure drawn by a generic ``figure``.

    ``figure(number, out_path, fast=fast)`` draws from a per-figure settings table and
    returns ``{"path", "caption", "facts"}``.

    Parameters
    ----------
    figure : callable
        The generic drawer, ``figure(number, out_path, fast=...) -> dict``.
    number : str
        Thesis figure number, ``"5.12"``; names the function ``fig_5_12``.
    """

    def make(out_path, *, fast: bool = False) -> dict:
        return figure(number, out_path, fast=fast)

    make.__name__ = "fig_" + number.replace(".", "_")
    make.__doc__ = f"Figure {number} of the thesis (see :data:`SETTINGS`); writes ``out_path``."
    return make
