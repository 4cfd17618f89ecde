"""The project's one exception base class (docs/architecture.rst, Conventions).

Every error a user can cause is a :class:`HybridOptError`; the CLI turns it into
one line on stderr and exit status 2.
"""


class HybridOptError(Exception):
    """Base class of every error hybrid-opt raises on bad input."""
