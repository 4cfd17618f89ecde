"""The command line's parser class and its two error kinds, in a module that imports no
numerics, so that ``hybrid-opt --help`` starts in a fraction of a second."""

from __future__ import annotations

import argparse
import re

from symbolic.errors import HybridOptError

__all__ = ["UsageError", "SpecError", "Parser"]


class UsageError(HybridOptError):
    """A malformed command line."""


class SpecError(HybridOptError):
    """A malformed SPEC or range."""


#: option values that start with a minus but are values, not options: a negative number
#: (``-1``, ``-1e5``, ``-.5``, ``-inf``, ``-nan``), a list or range starting with one
#: (``-1,-1``, ``-1:10``)
_VALUE_WITH_MINUS = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line (:class:`UsageError`,
    exit 2 through :func:`hybrid_opt.cli.main`), not argparse's usage dump, and that takes
    an option value with a leading minus (``--ke -1e5``, ``--friction -1,-1``,
    ``--ke-range -1:10``) as the value, so that the value itself is checked."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _VALUE_WITH_MINUS

    def error(self, message: str) -> None:
        # main() prints "hybrid-opt: error: "; a sub-command names itself once after it
        where = self.prog.removeprefix("hybrid-opt").strip()
        raise UsageError(f"{where}: {message}" if where else message)
