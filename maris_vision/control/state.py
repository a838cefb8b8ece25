"""What the objectives see at one control tick: the configuration and the tick's inputs."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.configuration import Configuration

log = logging.getLogger(__name__)


@dataclass
class ControlState:
    """One tick's inputs: the configuration (updated for this tick), object estimate, grasp goal, seabed height, dt.

    Objectives read frame poses and Jacobians from `configuration`, which computed them once for the tick.
    """

    configuration: Configuration
    T_world_obj: NDArray[np.float64] | None = None
    T_world_grasp_goal: NDArray[np.float64] | None = None
    seabed_z: float = 0.0
    dt: float = 0.05

    def __post_init__(self) -> None:
        # Never drive on bad data: a non-finite estimate counts as no estimate (the mission then searches).
        for name in ("T_world_obj", "T_world_grasp_goal"):
            T = getattr(self, name)
            if T is not None and not np.isfinite(T).all():
                log.warning("non-finite %s ignored", name)
                setattr(self, name, None)
