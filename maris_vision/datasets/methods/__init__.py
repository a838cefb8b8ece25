"""Methods `maris eval` can run, by name."""

from __future__ import annotations

from collections.abc import Callable

from maris_vision.datasets.methods.base import Method
from maris_vision.errors import MarisError


def _icp_baseline() -> Method:
    from maris_vision.datasets.methods.icp_baseline import IcpBaseline  # open3d loads only when used

    return IcpBaseline()


METHODS: dict[str, Callable[[], Method]] = {"icp-baseline": _icp_baseline}


def make_method(name: str) -> Method:
    """A fresh instance of a registered method."""
    if name not in METHODS:
        raise MarisError(f"unknown method {name!r}; known: {sorted(METHODS)}")
    return METHODS[name]()
