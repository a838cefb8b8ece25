"""Camera distance: the object stays within the stereo rig's useful range (inequality)."""

from __future__ import annotations

import numpy as np

from maris_vision.control.linalg import norm
from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState

_CAMERA = "cam_left"


class CameraDistance(InequalityObjective):
    """Camera-to-object distance in [min_distance, max_distance]; inactive without an object estimate."""

    dim = 1

    def __init__(self, min_distance: float = 0.6, max_distance: float = 2.5, band: float = 0.15, gain: float = 0.5, max_rate: float = 0.2) -> None:
        super().__init__("camera_distance", min_distance, max_distance, band, gain, max_rate)

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = |p_obj − p_cam|; ẋ = −uᵀ ṗ_cam for a static object."""
        if state.T_world_obj is None:
            return ObjectiveTerms.inactive(1)
        d = state.T_world_obj[:3, 3] - state.configuration.T_world(_CAMERA)[:3, 3]
        dist = norm(d)
        J = -(d / dist) @ state.configuration.jacobian(_CAMERA)[:3]
        return self.terms(np.array([dist]), J[None, :])
