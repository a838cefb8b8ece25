"""One stereo frame as the live system receives it: raw images and the robot's reported state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class LiveFrame:
    """One frame as the live system receives it."""

    rgb: dict[str, NDArray[np.uint8]]  # raw (distorted) images, 'left' and 'right'
    stamp_ns: int
    joint_names: tuple[str, ...]
    joint_angles: NDArray[np.float64]
    T_world_vehicle_nav: NDArray[np.float64]  # navigation's estimate, not the truth
