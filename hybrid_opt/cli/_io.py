"""Output of the command modules: text to stdout or a file (written after every computation:
through symbolic links, in place into devices, else atomically with the user's file mode,
:func:`hybrid_opt.runtime.outputs.write_output`), and plain JSON values of numpy data."""

from __future__ import annotations

import numpy as np

from hybrid_opt.runtime.outputs import is_stdout, write_output

__all__ = ["emit_text", "write_plot", "jsonable", "plain_number", "print_exported"]


def emit_text(text: str, dest: str | None, *, newline: bool = True) -> None:
    """A command's output (JSON, CSV): printed when ``dest`` is None, ``-`` or
    ``/dev/stdout``, else written as a file (:func:`~hybrid_opt.runtime.outputs.write_output`;
    its folder was checked before the computation, :func:`hybrid_opt.cli._args.check_outputs`).
    """
    end = "\n" if newline else ""
    if dest is None or is_stdout(dest):
        print(text, end=end)
    else:
        write_output(dest, text + end)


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
