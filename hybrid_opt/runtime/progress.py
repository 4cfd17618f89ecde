"""Progress bars of long computations: one :class:`Progress` on tqdm, written to stderr.

A bar is shown only when it is asked for (``enabled=True``) or, by default, when stderr is
a terminal and progress output is not switched off for the process (:func:`quiet`, the
CLI's ``--quiet``).  Redirected or captured output so never sees a bar, and nothing here
changes any result.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Iterator
from contextvars import ContextVar
from typing import TextIO, TypeVar

__all__ = ["Progress", "track", "quiet", "is_enabled"]

T = TypeVar("T")

#: False inside :func:`quiet` (the ``--quiet`` option): no bar unless enabled explicitly
_ALLOWED: ContextVar[bool] = ContextVar("hybrid_opt_progress_allowed", default=True)


def is_enabled(enabled: bool | None = None, stream: TextIO | None = None) -> bool:
    """Whether a bar is shown: ``enabled`` if given, else stderr (``stream``) is a terminal
    and progress output is not switched off by :func:`quiet`.

    Parameters
    ----------
    enabled : bool, optional
        An explicit choice (wins over everything).
    stream : file, optional
        The bar's stream (default stderr).
    """
    if enabled is not None:
        return bool(enabled)
    if not _ALLOWED.get():
        return False
    stream = stream or sys.stderr
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


@contextlib.contextmanager
def quiet(on: bool = True) -> Iterator[None]:
    """Within the block, no bar is shown unless asked for explicitly (``on=False``: no-op)."""
    token = _ALLOWED.set(False) if on else None
    try:
        yield
    finally:
        if token is not None:
            _ALLOWED.reset(token)


class Progress:
    """A counted bar ``desc [i/total] label`` on stderr (tqdm), or nothing when disabled.

    Parameters
    ----------
    total : int
        Number of steps.
    desc : str
        Name of the computation (``boundary``, ``reproduce``).
    enabled : bool, optional
        Force the bar on or off; default :func:`is_enabled`.
    stream : file, optional
        Where the bar goes (default stderr).
    min_total : int
        No bar for fewer steps than this (a single step has nothing to show).
    """

    def __init__(self, total: int, desc: str, *, enabled: bool | None = None,
                 stream: TextIO | None = None, min_total: int = 1):
        self.stream = stream or sys.stderr
        self.enabled = is_enabled(enabled, self.stream) and total >= min_total
        self._bar = None
        if self.enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, file=self.stream, leave=True,
                             dynamic_ncols=True, mininterval=0.2)

    def step(self, label: str | None = None, count: int = 1) -> None:
        """Advance by ``count``; ``label`` names the step (shown after the counter).

        Parameters
        ----------
        label : str, optional
            Name of the step just done (shown after the counter).
        count : int
            Steps to advance.
        """
        if self._bar is not None:
            if label is not None:
                self._bar.set_postfix_str(label, refresh=False)
            self._bar.update(count)

    def finish(self) -> None:
        """Close the bar (its last state stays on the terminal)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    close = finish

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.finish()


def track(items: Iterable[T], desc: str, *, total: int | None = None,
          enabled: bool | None = None, min_total: int = 2) -> Iterator[T]:
    """Iterate over ``items`` with a :class:`Progress` bar (shown as for :func:`is_enabled`).

    Parameters
    ----------
    items : iterable
        What to iterate over.
    desc : str
        Name of the computation on the bar.
    total : int, optional
        Number of items (default ``len(items)``; 0 if it has none).
    enabled : bool, optional
        Force the bar on or off (:func:`is_enabled`).
    min_total : int
        No bar for fewer items (default 2: one item has nothing to show).
    """
    if total is None:
        try:
            total = len(items)  # type: ignore[arg-type]
        except TypeError:
            total = 0
    with Progress(total, desc, enabled=enabled, min_total=min_total) as bar:
        for item in items:
            yield item
            bar.step()
