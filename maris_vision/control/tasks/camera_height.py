"""Camera height: the cameras' altitude over the seabed stays within a band (inequality).

Keeping the cameras high enough keeps the hull's skids (0.24 m below the cameras when level) off
the floor and the view wide; not too high keeps the object within stereo range.
"""

from __future__ import annotations

import numpy as np

from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState


class CameraHeight(InequalityObjective):
    """z_cam − seabed_z in [min_height, max_height] (world z up)."""

    dim = 1

    def __init__(self, min_height: float = 0.75, max_height: float = 3.0, band: float = 0.15, gain: float = 0.5, max_rate: float = 0.15,
                 frame: str = "cam_left") -> None:  # fmt: skip
        super().__init__("camera_height", min_height, max_height, band, gain, max_rate)
        self.frame = frame

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = altitude of the camera; J = the z row of its linear Jacobian."""
        altitude = state.configuration.T_world(self.frame)[2, 3] - state.seabed_z
        return self.terms(np.array([altitude]), state.configuration.jacobian(self.frame)[2:3])
