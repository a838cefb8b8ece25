"""Horizontal attitude: vehicle roll and pitch near zero (inequality on the tilt of the vehicle's z axis)."""

from __future__ import annotations

import math

import numpy as np

from maris_vision.control.linalg import clip_scalar, cross
from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState
from maris_vision.control.system import VEHICLE_ANGULAR, Y_DIM

_E3 = np.array([0.0, 0.0, 1.0])


class HorizontalAttitude(InequalityObjective):
    """Angle between vehicle z and world z below `max_tilt`."""

    dim = 1

    def __init__(self, max_tilt: float = np.deg2rad(2.5), band: float = np.deg2rad(2.0), gain: float = 2.0, max_rate: float = 0.15) -> None:
        super().__init__("horizontal_attitude", -np.inf, max_tilt, band, gain, max_rate)

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = tilt (rad); ẋ = −(z_v × e3)·ω_world / sin(tilt), ω_world = R ω_body."""
        R = state.configuration.R_world_vehicle
        z = R[:, 2]
        cos = clip_scalar(float(z[2]), -1.0, 1.0)
        tilt = float(np.arccos(cos))
        J = np.zeros((1, Y_DIM))
        sin = math.sqrt(max(1.0 - cos * cos, 0.0))
        if sin > 1e-9:  # level: the gradient is undefined and the activation zero
            J[0, VEHICLE_ANGULAR] = -(cross(z, _E3) @ R) / sin
        return self.terms(np.array([tilt]), J)
