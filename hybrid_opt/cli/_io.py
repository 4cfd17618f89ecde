"""Output of the command modules: text to stdout or a file (written atomically, after every
computation), and plain JSON values of numpy data."""

from __future__ import annotations

import numpy as np

from hybrid_opt.runtime.cache import atomic_write_text

__all__ = ["emit_text", "write_plot", "jsonable", "plain_number", "print_exported"]


def emit_text(text: str, dest: str | None) -> None:
    """A command's output: printed when ``dest`` is None or ``-``, else written atomically."""
    if dest is None or dest == "-":
        print(text)
    else:
        atomic_write_text(dest, text + "\n", shared=True)


def plain_number(v):
    """An array as nested lists, any real number as a float, anything else unchanged."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, float | int):
        return float(v)
    return v


def jsonable(v):
    """Arrays, numpy scalars, dicts, lists and tuples made JSON values, recursively."""
    if isinstance(v, np.ndarray):
        return v.astype(float).tolist()
    if isinstance(v, np.floating | np.integer):
        return float(v)
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [jsonable(x) for x in v]
    return v


def write_plot(args, name: str, *data) -> None:
    """``--plot F``: draw ``hybrid_opt.figures.designs.<name>(*data)`` and write it
    atomically (after the computation)."""
    if getattr(args, "plot", None) is None:
        return
    from hybrid_opt.figures import designs as design_figures

    design_figures.save_figure(getattr(design_figures, name)(*data), args.plot)


def print_exported(files, out_dir: str) -> None:
    """The text output's last line after ``--export-c DIR``: how many C files went where."""
    print(f"C files: {len(files)} in {out_dir}")
