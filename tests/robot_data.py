"""Whether example-robot-data (the Panda's URDF, the ``[robots]`` extra; CI's ``[test]`` does
not install it) is here, and the mark that skips a test without it."""

from __future__ import annotations

import importlib.metadata

import pytest


def has_example_robot_data() -> bool:
    """True where the example-robot-data distribution is installed."""
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


#: skip a test that needs the Panda's URDF
needs_panda = pytest.mark.skipif(not has_example_robot_data(),
                                 reason="example-robot-data is not installed "
                                        "(pip install -e '.[robots]')")
