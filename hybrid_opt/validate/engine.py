"""The MuJoCo engine behind :mod:`hybrid_opt.validate`: the optional import and its errors.

MuJoCo (PyPI ``mujoco``, Apache-2.0) is an optional extra: ``pip install -e '.[mujoco]'``.
Every entry point of :mod:`hybrid_opt.validate` imports it through :func:`require_mujoco`,
so a missing extra is one line naming the install command, never a traceback.
"""

from __future__ import annotations

import os

from symbolic.errors import HybridOptError

__all__ = ["INSTALL_HINT", "ValidateInputError", "MuJoCoMissingError", "require_mujoco",
           "gl_backend"]

#: how to get the optional extra
INSTALL_HINT = "pip install -e '.[mujoco]'"


class ValidateInputError(HybridOptError):
    """An input the MuJoCo validation cannot use (a model it does not cover, a stiffness
    the tool cannot hold, a grid it cannot run)."""


class MuJoCoMissingError(ValidateInputError):
    """The optional extra ``mujoco`` is not installed."""


def require_mujoco():
    """The ``mujoco`` module, or :class:`MuJoCoMissingError` with the install command."""
    gl_backend()  # the renderer's backend is read when mujoco is first imported
    try:
        import mujoco
    except ImportError:
        raise MuJoCoMissingError(f"validate --engine mujoco needs the MuJoCo engine (PyPI "
                                 f"mujoco); install the optional extra: {INSTALL_HINT}") from None
    return mujoco


def gl_backend() -> str:
    """The OpenGL backend MuJoCo's renderer will use (``MUJOCO_GL``, default ``egl``: the
    headless one that works here; set it before ``mujoco`` is first imported)."""
    return os.environ.setdefault("MUJOCO_GL", "egl")
