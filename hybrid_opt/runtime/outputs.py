"""The user's output files (``--json F``, ``--csv F``, ``--plot F``, ``reproduce --out``):
checked before any computation, written atomically after it.

* :func:`output_problem` / :func:`folder_problem`: why a destination cannot be written (a
  folder, a missing or read-only folder, ``/proc``), found before the computation by
  creating and removing a probe file where the output will go;
* :func:`write_output`: the file written through a symbolic link (the link stays), into an
  existing device or pipe in place (``/dev/null``, ``/dev/stderr``: never replaced), else
  atomically with the user's file mode; ``-`` and ``/dev/stdout`` are standard output, for
  the caller to print (:func:`is_stdout`);
* :func:`temporary_prefix` / :func:`remove_stale_temporaries`: temporaries named with the
  writer's process id, so that those of a killed run (``kill -9``) are removed by the next
  writer to the same folder while those of a running one are kept.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
import tempfile
from pathlib import Path

from hybrid_opt.runtime.cache import atomic_write_bytes

__all__ = ["STDOUT", "is_stdout", "output_problem", "folder_problem", "write_output",
           "temporary_prefix", "remove_stale_temporaries"]

#: destinations that mean standard output
STDOUT = ("-", "/dev/stdout")


def is_stdout(path: str | os.PathLike[str] | None) -> bool:
    """Whether ``path`` means standard output (``-`` or ``/dev/stdout``)."""
    return path is not None and os.fspath(path) in STDOUT


def _target(path: str | os.PathLike[str]) -> Path:
    """``path`` with every symbolic link resolved (a dangling link: the file it names)."""
    return Path(os.path.realpath(os.fspath(path)))


def _probe(folder: Path) -> str | None:
    """Why no new file can be made in the existing folder ``folder`` (None: it can)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=temporary_prefix("probe"),
                                   suffix=".tmp")
    except OSError as exc:
        return f"cannot write in folder {str(folder)!r} ({exc.strerror or exc})"
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return None


def output_problem(path: str | os.PathLike[str]) -> str | None:
    """Why the output file ``path`` cannot be written, or None.

    Parameters
    ----------
    path : path-like
        Destination (``-`` and ``/dev/stdout``: standard output, always fine).

    Returns
    -------
    str or None
        ``"is a folder"``, ``"folder of ... does not exist"``, ``"cannot write in folder
        ..."``, ``"... is not writable"``; None if it can be written.
    """
    if is_stdout(path):
        return None
    dest = _target(path)
    if dest.is_dir():
        return f"{os.fspath(path)!r} is a folder; give a file name"
    if dest.exists() and not dest.is_file():  # a device or a pipe: written in place
        return None if os.access(dest, os.W_OK) else f"{os.fspath(path)!r} is not writable"
    if not dest.parent.is_dir():
        return f"folder of {os.fspath(path)!r} does not exist"
    return _probe(dest.parent)


def folder_problem(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` cannot be made (or used) as an output folder, or None: the nearest
    existing ancestor must be a folder in which files can be made."""
    p = Path(os.path.abspath(os.fspath(path)))
    for q in (p, *p.parents):
        if q.exists():
            if not q.is_dir():
                return f"{str(q)!r} exists and is not a folder"
            return _probe(q)
    return None  # unreachable: "/" exists


def temporary_prefix(name: str) -> str:
    """The prefix of a temporary file for ``name`` made by this process: ``.NAME.PID.``."""
    return f".{name}.{os.getpid()}."


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process, or no permission to ask: keep its files
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike[str], name: str) -> int:
    """Remove the temporaries ``.NAME.PID.*`` in ``folder`` whose writer is no longer
    running (a killed run's); return how many were removed.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder of the output file (an unreadable folder removes nothing).
    name : str
        The output file's name ``NAME``; temporaries of this process are kept.
    """
    pattern = re.compile(rf"^\.{re.escape(name)}\.(\d+)\.")
    removed = 0
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return 0
    for entry in entries:
        m = pattern.match(entry.name)
        if m is None or int(m.group(1)) == os.getpid() or _alive(int(m.group(1))):
            continue
        with contextlib.suppress(OSError):
            if entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                removed += 1
    return removed


def write_output(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write an output file: through symbolic links, in place into a device or a pipe,
    else atomically (a temporary in the same folder, then :func:`os.replace`) with the
    user's file mode (``0o666`` less the umask).

    Parameters
    ----------
    path : path-like
        Destination (not standard output: the caller prints, :func:`is_stdout`).
    data : bytes or str
        Content (text is UTF-8 encoded).

    Returns
    -------
    pathlib.Path
        The file written (a link's target).
    """
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    dest = _target(path)
    try:
        mode = dest.stat().st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
        with open(dest, "wb") as fh:  # /dev/null, /dev/stderr, a FIFO: never replaced
            fh.write(raw)
        return dest
    remove_stale_temporaries(dest.parent, dest.name)
    return atomic_write_bytes(dest, raw, shared=True, prefix=temporary_prefix(dest.name))
