"""Per-user cache folder and small, safe file helpers.

The cache lives in ``$HYBRID_OPT_CACHE`` if that is set, else in
``$XDG_CACHE_HOME/hybrid-opt``, else in ``~/.cache/hybrid-opt``.  Folders are
owner-only (``0o700``).  Files are written atomically (temporary file in the
same folder, then :func:`os.replace`), so a reader sees either the old or the
new content, never a partial file, and a file that is in use (for example a
loaded shared library) is never modified in place.  Nothing is ever pickled or
evaluated: entries are plain bytes or text whose integrity callers check with
:func:`key`-style digests.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["cache_root", "cache_dir", "atomic_write_bytes", "atomic_write_text", "key"]

_MODE = 0o700


def cache_root() -> Path:
    """Root of the cache folder (not created).

    Returns
    -------
    pathlib.Path
        ``$HYBRID_OPT_CACHE``, else ``$XDG_CACHE_HOME/hybrid-opt``, else
        ``~/.cache/hybrid-opt`` (empty variables count as unset).
    """
    env = os.environ.get("HYBRID_OPT_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        return Path(xdg).expanduser() / "hybrid-opt"
    return Path.home() / ".cache" / "hybrid-opt"


def _ensure_private_dir(path: Path) -> None:
    """Create ``path`` if needed and make it owner-only; refuse folders of other users."""
    try:
        path.mkdir(mode=_MODE)
    except FileExistsError:
        pass
    st = path.stat()
    if not stat.S_ISDIR(st.st_mode):
        raise NotADirectoryError(f"cache path {path} is not a directory")
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise PermissionError(f"cache folder {path} is not owned by the current user")
    if stat.S_IMODE(st.st_mode) != _MODE:
        os.chmod(path, _MODE)


def cache_dir(sub: str = "") -> Path:
    """Return the (created) cache folder, or a sub-folder of it.

    Parameters
    ----------
    sub : str, optional
        Relative sub-folder such as ``"codegen"`` or ``"a/b"``; ``..`` and
        absolute paths are rejected.

    Returns
    -------
    pathlib.Path
        Existing folder.  The root and every level down to ``sub`` are owned by
        the current user with mode ``0o700``; the parents of the root are
        created with default permissions if missing.

    Raises
    ------
    ValueError
        If ``sub`` is absolute or contains ``..``.
    PermissionError
        If a cache folder belongs to another user.
    """
    rel = Path(sub)
    if rel.is_absolute() or ".." in rel.parts:
        raise ValueError(f"cache sub-folder must be a relative path without '..', got {sub!r}")
    root = cache_root()
    root.parent.mkdir(parents=True, exist_ok=True)
    path = root
    _ensure_private_dir(path)
    for part in rel.parts:
        path = path / part
        _ensure_private_dir(path)
    return path


def user_mode() -> int:
    """The mode a new file of the user gets: ``0o666`` less the process umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *,
                       shared: bool = False, prefix: str | None = None) -> Path:
    """Write ``data`` to ``path`` atomically.

    The data goes to a temporary file (mode ``0o600``) in the same folder, is
    flushed to disk and then moved over ``path`` with :func:`os.replace`.

    Parameters
    ----------
    path : path-like
        Destination; its folder must exist.
    data : bytes
        Content.
    shared : bool, optional
        Give the file the user's usual mode (:func:`user_mode`) instead of ``0o600``:
        for outputs (figures, JSON, reports), not for the private cache.
    prefix : str, optional
        Name prefix of the temporary file (default ``.NAME.``).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    dest = Path(path)
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=prefix or f".{dest.name}.",
                               suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if shared:
            os.chmod(tmp, user_mode())
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return dest


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8", *,
                      shared: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`).

    Parameters
    ----------
    path : path-like
        Destination; its folder must exist.
    text : str
        Content.
    encoding : str, optional
        Text encoding, UTF-8 by default.
    shared : bool, optional
        See :func:`atomic_write_bytes`.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write_bytes(path, text.encode(encoding), shared=shared)


def key(*parts: str | bytes) -> str:
    """SHA-256 hex digest identifying a sequence of strings/bytes.

    Each part is length-prefixed, so ``key("ab", "c") != key("a", "bc")``; a
    ``str`` part is UTF-8 encoded and tagged so that ``key("x") != key(b"x")``.

    Parameters
    ----------
    *parts : str or bytes
        Pieces of the identity (serialized function, compiler, flags, ...).

    Returns
    -------
    str
        64 hexadecimal characters.

    Raises
    ------
    TypeError
        If a part is neither ``str`` nor ``bytes``.
    """
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, str):
            tag, raw = b"s", part.encode("utf-8")
        elif isinstance(part, bytes | bytearray | memoryview):
            tag, raw = b"b", bytes(part)
        else:
            raise TypeError(f"key parts must be str or bytes, got {type(part).__name__}")
        h.update(tag + len(raw).to_bytes(8, "little") + raw)
    return h.hexdigest()
