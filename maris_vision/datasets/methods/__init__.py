"""Methods `maris eval` can run, by name; the tracker also takes ablation switches."""

from __future__ import annotations

from collections.abc import Callable

from maris_vision.datasets.methods.base import Method
from maris_vision.errors import MarisError


def _icp_baseline(switches: dict[str, bool]) -> Method:
    from maris_vision.datasets.methods.icp_baseline import IcpBaseline  # open3d loads only when used

    if switches:
        raise MarisError(f"icp-baseline has no switches, got {sorted(switches)}")
    return IcpBaseline()


def _tracker(switches: dict[str, bool]) -> Method:
    from maris_vision.datasets.methods.tracker_method import TrackerMethod  # torch loads only when used

    return TrackerMethod.with_switches(**switches)


DEFAULT_METHOD = "tracker"
METHODS: dict[str, Callable[[dict[str, bool]], Method]] = {"tracker": _tracker, "icp-baseline": _icp_baseline}


def make_method(name: str, switches: dict[str, bool] | None = None) -> Method:
    """A fresh instance of a registered method, with its switches (the tracker's: `perception.tracker.SWITCHES`)."""
    if name not in METHODS:
        raise MarisError(f"unknown method {name!r}; known: {sorted(METHODS)}")
    return METHODS[name](dict(switches or {}))
